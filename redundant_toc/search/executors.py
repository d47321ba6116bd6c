"""Where the candidates are evaluated: one interface, in this process, a local process pool, or
a Dask distributed cluster.

Every executor maps a function over a list of arguments and returns the results in the order of
the arguments, so the search sees the same values, in the same order, whatever runs them: for a
fixed seed the result does not depend on the number of workers or on the cluster.
"""

from __future__ import annotations

import re
import signal
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

from ..errors import OptionError
from ..subprocesses import IsolatedSpawnContext

#: the scheduler address a Dask client takes: tcp://host:port (or tls://)
_ADDRESS = re.compile(r"^(tcp|tls)://[A-Za-z0-9_.\-\[\]:]+:\d{1,5}$")
#: seconds to wait for a Dask scheduler before giving up
CONNECT_TIMEOUT_S = 10.0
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
    """A pool worker leaves Ctrl-C to its parent, which stops the pool (no worker tracebacks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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

    Raises:
        OptionError: ``distributed`` is not installed, the address is malformed, or no scheduler
            answers there within :data:`CONNECT_TIMEOUT_S`.
    """

    kind = "dask"

    def __init__(self, address: str) -> None:
        if not isinstance(address, str) or not _ADDRESS.match(address):
            raise OptionError(
                f"--scheduler takes a Dask scheduler address tcp://HOST:PORT; got {address!r}"
            )
        try:
            from distributed import Client
        except ImportError:
            raise OptionError(
                "--scheduler needs Dask's distributed package: pip install "
                "'redundant_toc[cluster]'"
            ) from None
        try:
            self._client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise OptionError(
                f"no Dask scheduler answers at {address} within {CONNECT_TIMEOUT_S:g} s "
                f"({type(exc).__name__}); start one (dask scheduler) or check the address"
            ) from None
        self.address = address
        self.workers = max(1, sum(self._client.nthreads().values()))

    def map(self, fn, items):
        futures = self._client.map(fn, list(items), pure=False)
        return self._client.gather(futures)

    def close(self) -> None:
        self._client.close()

    def describe(self) -> str:
        return f"dask at {self.address}, {self.workers} worker thread(s)"


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor of ``--workers K`` (default 1: in this process) or ``--scheduler ADDRESS``.

    Raises:
        OptionError: both given, or K not in [1, :data:`MAX_WORKERS`].
    """
    if scheduler is not None:
        if workers is not None:
            raise OptionError("give --workers (a local pool) or --scheduler (a Dask cluster), "
                              "not both")
        return DaskExecutor(scheduler)
    workers = 1 if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise OptionError(f"--workers must be an integer in [1, {MAX_WORKERS}]; got {workers!r}")
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)
