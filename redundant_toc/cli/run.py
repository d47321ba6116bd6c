"""Running a parsed command: one line and an exit code for every failure, standard output checked."""

from __future__ import annotations

import contextlib
import errno
import gc
import os
import signal
import sys
from collections.abc import Sequence

from ..errors import EXIT_BAD_INPUT, EXIT_INTERNAL, OutputError, RedundantTocError
from ..progress import set_quiet
from .parser import build_parser
from .signals import Terminated, _signals_as_exceptions
from .text import _os_error, one_line


def _error(text: str) -> None:
    """Print ``text`` as one line on standard error (see :func:`one_line`)."""
    if sys.stderr is None:  # closed when the command started (2>&-): nowhere to say it
        return
    with contextlib.suppress(OSError, ValueError):
        print(one_line(text), file=sys.stderr, flush=True)


def _drop_stdout() -> None:
    """Point standard output at /dev/null, so that what it could not take is not retried (with
    a second message) when the interpreter flushes it at exit."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _flush_stdout() -> None:
    """Flush standard output.

    Raises:
        OutputError: it cannot take the output (a full disk, a closed descriptor).
    """
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except (OSError, ValueError) as exc:
        _drop_stdout()
        why = getattr(exc, "strerror", None) or exc
        raise OutputError(f"cannot write to standard output: {why}") from None


class _CheckedStdout:
    """Standard output whose write errors (a full disk, an I/O error) are
    :class:`OutputError`s; a reader that closed early (``| head``) stays a BrokenPipeError."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def _call(self, method: str, *args):
        try:
            return getattr(self._stream, method)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            _drop_stdout()
            raise OutputError(f"cannot write to standard output: {exc.strerror or exc}") from None

    def write(self, text: str) -> int:
        return self._call("write", text)

    def flush(self) -> None:
        self._call("flush")

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


@contextlib.contextmanager
def _checked_stdout():
    """Run with :class:`_CheckedStdout` as ``sys.stdout`` (left None if it is closed)."""
    stream = sys.stdout
    if stream is None:
        yield
        return
    sys.stdout = _CheckedStdout(stream)
    try:
        yield
    finally:
        sys.stdout = stream


def _escape_unencodable() -> None:
    """Make standard output and standard error write what their encoding cannot take as
    backslash escapes (``Gr\\xf6\\xdfe``) instead of failing: under ``LANG=C`` without
    Python's UTF-8 mode (or ``PYTHONIOENCODING=ascii``) a problem's name or a path that is not
    ASCII would otherwise end the command with a UnicodeEncodeError. Everything the command line
    prints goes through these two streams."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)  # a TextIOWrapper's (not a test's)
        if reconfigure is not None:
            with contextlib.suppress(ValueError, OSError):
                reconfigure(errors="backslashreplace")


def _run(args) -> int:
    """Run a parsed command; every failure is one line on standard error and an exit code."""
    try:
        if sys.stdout is None:  # closed when the command started (>&-): Python set it to None
            raise OutputError("cannot write to standard output: it is closed; redirect it to a "
                              "file or to /dev/null")
        code = args.run(args)
        _flush_stdout()
        return code
    except RedundantTocError as exc:
        _error(f"error: {exc}")
        code = exc.exit_code
    except KeyboardInterrupt:
        _error("interrupted")
        code = 130
    except Terminated as exc:
        _error(f"terminated ({signal.Signals(exc.signum).name})")
        code = 128 + exc.signum
    except BrokenPipeError:  # output piped into a reader that closed early (| head)
        sys.stderr.close()
        return 0
    except Exception as exc:
        code = _failure(args, exc)
    with contextlib.suppress(OSError, ValueError, OutputError, AttributeError):
        sys.stdout.flush()
        return code
    _drop_stdout()
    return code


#: what a failed allocation says where it is not a MemoryError: a shared library that cannot
#: be mapped (ImportError), a thread that cannot get its stack
_NO_MEMORY = ("failed to map segment", "cannot allocate memory", "can't start new thread")


def _out_of_memory(exc: BaseException) -> bool:
    """Whether ``exc`` is the operating system refusing memory (``ulimit -v``, a full machine)."""
    if isinstance(exc, MemoryError) or getattr(exc, "errno", None) == errno.ENOMEM:
        return True
    return isinstance(exc, (ImportError, RuntimeError)) and any(
        text in str(exc).lower() for text in _NO_MEMORY)


def _failure(args, exc: Exception) -> int:
    """Say in one line why the command failed outside the library's own errors; the exit code.

    Out of memory and an input or output the operating system refuses are exit 2, with what to
    change; anything else is a bug: exit 4, its traceback printed only when asked (--debug).
    """
    if _out_of_memory(exc):
        what = f": {exc}" if str(exc) and not isinstance(exc, MemoryError) else ""
        _error(f"error: out of memory ({type(exc).__name__}{what}): the run needs more than "
               f"this process may use; raise the limit (ulimit -v) or lower [solver] grid_points")
        return EXIT_BAD_INPUT
    if isinstance(exc, OSError):  # an input or output the operating system refuses: bad input
        _error(f"error: {_os_error(exc)}")
        return EXIT_BAD_INPUT
    debug = getattr(args, "debug", False)
    _error(f"internal error: {type(exc).__name__}: {exc} (please report it with the "
           f"problem file{'' if debug else ' and the output of --debug'})")
    if debug:
        import traceback

        with contextlib.suppress(OSError, ValueError):
            traceback.print_exception(exc, file=sys.stderr)
    return EXIT_INTERNAL


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``redundant-toc``; returns the exit code.

    Exit codes: 0 done, 2 bad input (an OS error on an input or output among them), 3
    infeasible, 4 internal error, 130 interrupted (Ctrl-C), 128 + n after signal n (SIGTERM,
    SIGHUP).
    """
    _escape_unencodable()
    parser = build_parser()
    args = parser.parse_args(argv)
    set_quiet(getattr(args, "quiet", False))
    with _signals_as_exceptions(), _checked_stdout():
        code = _run(args)
    # the command is done and its outputs are closed: spare the interpreter's exit a garbage
    # collection over the objects of the imported libraries
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(main())
