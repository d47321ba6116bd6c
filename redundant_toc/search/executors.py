"""Where the candidates are evaluated: one interface, in this process, a local process pool, or
a Dask distributed cluster.

Every executor maps a function over a list of arguments and returns the results in the order of
the arguments, so the search sees the same values, in the same order, whatever runs them: for a
fixed seed the result does not depend on the number of workers or on the cluster.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import socket
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from concurrent.futures import CancelledError, ProcessPoolExecutor

from ..constants import CONNECT_TIMEOUT_S, MAX_TIMEOUT_S, TASK_TIMEOUT_S
from ..errors import ClusterError, OptionError
from ..subprocesses import IsolatedSpawnContext

#: the scheduler address a Dask client takes: tcp://host:port (or tls://)
_ADDRESS = re.compile(r"^(tcp|tls)://[A-Za-z0-9_.\-\[\]:]+:\d{1,5}$")
#: how often a wait on Dask futures looks at them, s
_POLL_S = 0.05
#: how often it asks the scheduler whether any worker is left, s
_WORKER_CHECK_S = 1.0
#: bytes of a Dask handshake read at most (it is about 100)
_HANDSHAKE_BYTES = 4096
#: how often a pool worker checks that its parent lives, s
_PARENT_CHECK_S = 0.5
#: largest number of local worker processes
MAX_WORKERS = 256


class Executor(ABC):
    """Maps a function over arguments, results in order.

    Attributes:
        kind: "serial", "processes" or "dask", for the summary.   workers: how many run at once.
    """

    kind: str
    workers: int

    @abstractmethod
    def map(self, fn: Callable, items: Sequence) -> list:
        """[fn(item) for item in items], possibly in parallel; the results in order."""

    def close(self) -> None:  # noqa: B027 (a no-op where there are no workers to release)
        """Release the workers."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        return f"{self.kind}, {self.workers} worker(s)"


class SerialExecutor(Executor):
    """In this process, one candidate after the other."""

    kind, workers = "serial", 1

    def map(self, fn, items):
        return [fn(item) for item in items]


def _worker_start() -> None:
    """A pool worker leaves Ctrl-C to its parent, which stops the pool (no worker tracebacks),
    and ends when its parent dies (:func:`_end_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_end_with_parent, args=(os.getppid(),), daemon=True,
                     name="redundant_toc-parent-watch").start()


def _end_with_parent(parent: int) -> None:
    """End this process within :data:`_PARENT_CHECK_S` of its parent's death (a SIGKILLed
    ``optimize`` cannot stop its pool: the orphans would compute on, reparented to init).

    Args:
        parent: the parent's pid when the worker started.
    """
    while os.getppid() == parent:
        time.sleep(_PARENT_CHECK_S)
    os._exit(1)


class ProcessExecutor(Executor):
    """A local pool of ``workers`` processes (concurrent.futures, started with "spawn": a fresh
    interpreter per worker, safe whatever threads this process runs; a script that makes one
    runs it under ``if __name__ == "__main__":``). The workers are isolated from the working
    folder (:class:`~redundant_toc.subprocesses.IsolatedSpawnContext`: a module planted there
    is never imported). The workers ignore Ctrl-C: the parent gets it and shuts the pool
    down."""

    kind = "processes"

    def __init__(self, workers: int) -> None:
        self.workers = int(workers)
        self._pool = ProcessPoolExecutor(self.workers,
                                         mp_context=IsolatedSpawnContext(),
                                         initializer=_worker_start)

    def map(self, fn, items):
        return list(self._pool.map(fn, items))

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """The workers of a Dask distributed cluster, through its scheduler at ``address``.

    Every wait is bounded, so that a scheduler that is not one, or that dies, ends the search in
    one error instead of a hang:

    - at the start, within ``connect_timeout_s``: a TCP connection (refused, unreachable), then
      Dask's handshake (a scheduler speaks first, so an HTTP server or a socket that accepts and
      never answers is refused), then at least one worker (a scheduler without any);
    - during the search: a generation ends with :class:`~redundant_toc.errors.ClusterError` when
      the connection to the scheduler is lost (a killed scheduler), when the cluster has had no
      worker for ``connect_timeout_s`` (its last worker killed), or when no candidate has
      finished for ``task_timeout_s`` (a worker that hangs).

    Args:
        address: ``tcp://HOST:PORT`` (or ``tls://HOST:PORT`` with Dask's TLS settings,
            ``distributed.comm.tls.*``, in its configuration).
        connect_timeout_s: bound of the connection, the handshake and the wait for a worker, s.
        task_timeout_s: longest time without a finished candidate during a generation, s.
        dask_logs: leave Dask's logging as it is (on standard error); False silences the
            loggers of distributed, tornado and asyncio (:func:`_silence_dask`), as the command
            line does without ``--debug``.

    Raises:
        OptionError: ``distributed`` is not installed, the address is malformed, ``tls://``
            without TLS settings, no scheduler answers within ``connect_timeout_s``, what
            answers is not a Dask scheduler, or it has no worker.
    """

    kind = "dask"

    def __init__(self, address: str, connect_timeout_s: float = CONNECT_TIMEOUT_S,
                 task_timeout_s: float = TASK_TIMEOUT_S, dask_logs: bool = True) -> None:
        if not isinstance(address, str) or not _ADDRESS.match(address):
            raise OptionError(
                f"--scheduler takes a Dask scheduler address tcp://HOST:PORT; got {address!r}"
            )
        self.connect_timeout_s = _timeout(connect_timeout_s, "--connect-timeout")
        self.task_timeout_s = _timeout(task_timeout_s, "--task-timeout")
        try:
            import dask.config
            from distributed import Client
        except ImportError:
            raise OptionError(
                "--scheduler needs Dask's distributed package: pip install "
                "'redundant_toc[cluster]'"
            ) from None
        if not dask_logs:
            _silence_dask()
        self.address = address
        scheme, host, port = _split(address)
        if scheme == "tls" and not dask.config.get("distributed.comm.tls.client.cert", None):
            raise OptionError(
                f"--scheduler {address}: tls:// needs Dask's TLS settings (the client's "
                "certificate and key, distributed.comm.tls.client.cert and .key, and the CA, "
                "distributed.comm.tls.ca-file, in the Dask configuration); none are set"
            )
        _probe(address, host, port, self.connect_timeout_s, handshake=scheme == "tcp")
        wait = f"{self.connect_timeout_s}s"
        try:
            with dask.config.set({"distributed.comm.timeouts.connect": wait}):
                self._client = Client(address, timeout=self.connect_timeout_s,
                                      set_as_default=False)
        except Exception as exc:  # noqa: BLE001 (whatever Dask raises, the address is at fault)
            raise OptionError(
                f"cannot connect to the Dask scheduler at {address} within "
                f"{self.connect_timeout_s:g} s ({type(exc).__name__}: {exc})"
            ) from None
        try:
            self._client.wait_for_workers(1, timeout=self.connect_timeout_s)
            self.workers = max(1, sum(self._nthreads().values()))
        except Exception as exc:  # noqa: BLE001 (a time-out, or the scheduler gone meanwhile)
            self.close()
            raise OptionError(
                f"the Dask scheduler at {address} has no worker (none joined within "
                f"{self.connect_timeout_s:g} s, --connect-timeout; {type(exc).__name__}); "
                f"start one: dask worker {address}"
            ) from None

    def _nthreads(self) -> dict:
        """Threads per worker, asked of the scheduler within the connection time-out."""
        return self._client.nthreads(callback_timeout=self.connect_timeout_s)

    def map(self, fn, items):
        futures = self._client.map(fn, list(items), pure=False)
        try:
            return self._collect(futures)
        except ClusterError:
            raise
        except (OSError, CancelledError) as exc:  # CommClosedError is an OSError
            raise ClusterError(
                f"lost the Dask scheduler at {self.address} during the search "
                f"({type(exc).__name__})"
            ) from None
        except Exception as exc:
            if type(exc).__module__.split(".")[0] in ("distributed", "tornado", "asyncio"):
                raise ClusterError(  # KilledWorker: a candidate that killed 3 workers
                    f"the Dask cluster at {self.address} failed the search: "
                    f"{type(exc).__name__}: {exc}"
                ) from None
            raise  # an error of the evaluation itself (a bug): the CLI's internal error
        finally:
            if any(f.status not in ("finished", "error") for f in futures):
                with contextlib.suppress(Exception):  # a scheduler gone: nothing to cancel
                    self._client.cancel(futures, asynchronous=False)

    def _collect(self, futures) -> list:
        """The futures' results in order, each fetched as soon as it is finished (a worker that
        dies later cannot take it along).

        Raises:
            ClusterError: the scheduler is lost, no worker for :attr:`connect_timeout_s`, or no
                future finished for :attr:`task_timeout_s`.
            Exception: a future's own error.
        """
        results: dict[int, object] = {}
        now = time.monotonic()
        progress_at = workers_at = checked_at = now
        while len(results) < len(futures):
            statuses = [f.status for f in futures]
            if "cancelled" in statuses or self._client.status not in ("running", "connecting"):
                raise ClusterError(
                    f"lost the Dask scheduler at {self.address} during the search "
                    f"(client {self._client.status})"
                )
            ready = [k for k, status in enumerate(statuses)
                     if k not in results and status in ("finished", "error")]
            if ready:  # an error is raised here, by gather
                results.update(zip(ready, self._client.gather([futures[k] for k in ready])))
                progress_at = time.monotonic()
                continue
            now = time.monotonic()
            if now - progress_at > self.task_timeout_s:
                raise ClusterError(
                    f"no candidate finished on the Dask cluster at {self.address} for "
                    f"{self.task_timeout_s:g} s (--task-timeout); {len(futures) - len(results)} "
                    f"of {len(futures)} unfinished"
                )
            if now - checked_at >= _WORKER_CHECK_S:
                checked_at = now
                try:
                    alive = bool(self._nthreads())
                except Exception:  # noqa: BLE001 (no answer: the scheduler's loss shows above)
                    alive = True
                if alive:
                    workers_at = now
                elif now - workers_at > self.connect_timeout_s:
                    raise ClusterError(
                        f"the Dask cluster at {self.address} has had no worker for "
                        f"{self.connect_timeout_s:g} s (--connect-timeout): its workers died or "
                        "left during the search"
                    )
            time.sleep(_POLL_S)
        return [results[k] for k in range(len(futures))]

    def close(self) -> None:
        client = getattr(self, "_client", None)
        if client is not None:
            with contextlib.suppress(Exception):  # a scheduler gone: nothing to tell it
                client.close(timeout=self.connect_timeout_s)

    def describe(self) -> str:
        return f"dask at {self.address}, {self.workers} worker thread(s)"


def _silence_dask() -> None:
    """Keep Dask's log records and warnings off standard error: a scheduler lost mid-search
    would otherwise add some 36 lines of its reconnection attempts to the one-line error."""
    import warnings

    roots = ("distributed", "tornado", "asyncio", "bokeh")
    names = [name for name in list(logging.root.manager.loggerDict)
             if name.split(".")[0] in roots]  # Dask's configuration gives some their own handler
    for name in {*roots, *names}:
        log = logging.getLogger(name)
        for handler in list(log.handlers):
            log.removeHandler(handler)
        log.addHandler(logging.NullHandler())
        log.propagate = False
    warnings.filterwarnings("ignore", module=r"distributed(\..*)?$")


def _timeout(value: float, option: str) -> float:
    """A time-out, s, checked: finite and in (0, :data:`MAX_TIMEOUT_S`].

    Raises:
        OptionError: it is not.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not 0 < value <= MAX_TIMEOUT_S:
        raise OptionError(f"{option} must be a number of seconds in (0, {MAX_TIMEOUT_S:g}]; "
                          f"got {value!r}")
    return float(value)


def _split(address: str) -> tuple[str, str, int]:
    """(scheme, host, port) of a checked address; an IPv6 host without its brackets."""
    scheme, rest = address.split("://", 1)
    host, port = rest.rsplit(":", 1)
    return scheme, host.strip("[]"), int(port)


def _probe(address: str, host: str, port: int, timeout_s: float, handshake: bool) -> None:
    """Connect to the scheduler's port and, over plain TCP, read the handshake a Dask scheduler
    sends first (its length prelude, then msgpack naming ``pickle-protocol``), all within
    ``timeout_s`` seconds.

    Raises:
        OptionError: no connection (refused, unreachable, a name that does not resolve), or no
            Dask handshake (an HTTP server, a socket that accepts and never answers).
    """
    deadline = time.monotonic() + timeout_s
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except OSError as exc:
        why = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise OptionError(
            f"no Dask scheduler answers at {address} within {timeout_s:g} s ({why}); start one "
            "(dask scheduler) or check the address"
        ) from None
    with sock:
        if not handshake:
            return
        received = b""
        try:
            while len(received) < _HANDSHAKE_BYTES:
                sock.settimeout(max(1e-3, deadline - time.monotonic()))
                chunk = sock.recv(_HANDSHAKE_BYTES - len(received))
                if not chunk:
                    break
                received += chunk
                if len(received) >= 8 and b"pickle-protocol" in received:
                    return
        except OSError:  # a time-out or a reset: what answers there is no Dask scheduler
            pass
    what = ("it closed the connection" if received == b"" and time.monotonic() < deadline
            else "an HTTP server" if received.startswith(b"HTTP/")
            else f"no Dask handshake within {timeout_s:g} s (--connect-timeout)")
    raise OptionError(
        f"what listens at {address} is not a Dask scheduler ({what}); give the address of a "
        "dask scheduler (its tcp:// port, 8786 by default, not the dashboard)"
    )


def make_executor(workers: int | None = None, scheduler: str | None = None,
                  connect_timeout_s: float | None = None,
                  task_timeout_s: float | None = None, dask_logs: bool = True) -> Executor:
    """The executor of ``--workers K`` (default 1: in this process) or ``--scheduler ADDRESS``.

    Args:
        workers: local processes.   scheduler: a Dask scheduler's address.
        connect_timeout_s: the Dask connection's time-out, s (default :data:`CONNECT_TIMEOUT_S`).
        task_timeout_s: the Dask task time-out, s (default :data:`TASK_TIMEOUT_S`).
        dask_logs: Dask's logging left on standard error (:class:`DaskExecutor`).

    Raises:
        OptionError: both given, K not in [1, :data:`MAX_WORKERS`], a time-out without a
            scheduler, or the scheduler refused (:class:`DaskExecutor`).
    """
    if scheduler is not None:
        if workers is not None:
            raise OptionError("give --workers (a local pool) or --scheduler (a Dask cluster), "
                              "not both")
        return DaskExecutor(scheduler,
                            CONNECT_TIMEOUT_S if connect_timeout_s is None else connect_timeout_s,
                            TASK_TIMEOUT_S if task_timeout_s is None else task_timeout_s,
                            dask_logs)
    if connect_timeout_s is not None or task_timeout_s is not None:
        raise OptionError("--connect-timeout and --task-timeout are for a Dask cluster "
                          "(--scheduler)")
    workers = 1 if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise OptionError(f"--workers must be an integer in [1, {MAX_WORKERS}]; got {workers!r}")
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)
