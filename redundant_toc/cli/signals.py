"""SIGTERM and SIGHUP as exceptions, so that a run cleans up on its way out."""

from __future__ import annotations

import contextlib
import signal
import threading


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived; raised in the main thread so that every cleanup runs.

    Args:
        signum: the signal number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def _signals_as_exceptions():
    """Turn SIGTERM and SIGHUP into :class:`Terminated` while a command runs (main thread
    only; a signal ignored from the start, as under ``nohup``, stays ignored). SIGINT is
    Python's KeyboardInterrupt already."""
    installed = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) is not signal.SIG_IGN:
                installed[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in installed.items():
            signal.signal(sig, handler)
