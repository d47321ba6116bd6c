"""``optimize --scheduler`` at things that are not Dask schedulers, or that die (issue 22, class 4).

Real parts only: ``dask scheduler`` and ``dask worker`` started here as subprocesses on 127.0.0.1
at free ports, an HTTP server (``python -m http.server``), a tarpit (a socket that accepts and
never writes), and ``optimize`` itself as a subprocess that is killed, interrupted or left to
fail. Each case asserts one line on standard error (no traceback, no Dask log line), the
documented exit code, and how long the refusal may take (every run has a subprocess time-out:
a hang fails the test instead of stalling the suite).
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import psutil
import pytest

pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
#: a search long enough to be interrupted: 400 candidates, about 20 s on one worker
LONG = ["example1_search", "--space", "null_space", "--budget", "400"]
#: the short connection time-out of these tests, s
CONNECT_S = 2.0


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start(cmd: list[str]) -> subprocess.Popen:
    return subprocess.Popen(cmd, cwd=REPO, env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def _listening(port: int, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as sock:
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.1)
    raise AssertionError(f"nothing listens at 127.0.0.1:{port} after {timeout_s} s")


def _optimize(*args: str, out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "redundant_toc.cli", "optimize", *args,
                             "--out", str(out)], cwd=REPO, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _ends(proc: subprocess.Popen, timeout_s: float) -> tuple[int, str, float]:
    """(exit code, standard error, seconds taken) of ``proc``; killed after ``timeout_s``."""
    t0 = time.monotonic()
    try:
        _, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError(f"optimize still runs after {timeout_s} s: it hangs") from None
    return proc.returncode, err, time.monotonic() - t0


def _one_line(err: str, words: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert words in lines[0], err
    assert "Traceback" not in err and " - distributed." not in err, err  # a Dask log line
    return lines[0]


@pytest.fixture
def scheduler():
    """A ``dask scheduler`` on 127.0.0.1; yields (its process, its address)."""
    port = _free_port()
    proc = _start([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                   "127.0.0.1", "--port", str(port), "--no-dashboard"])
    try:
        _listening(port)
        yield proc, f"tcp://127.0.0.1:{port}"
    finally:
        _stop(proc)


@pytest.fixture
def worker(scheduler):
    """One ``dask worker`` (no nanny: a SIGKILL ends it) of :func:`scheduler`, registered;
    yields (its process, the scheduler's process, the address)."""
    from distributed import Client

    sched, address = scheduler
    proc = _start([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                   "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"])
    try:
        with Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(1, timeout=60)
        yield proc, sched, address
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGCONT)
        _stop(proc)


def _mid_search(address: str, search: subprocess.Popen) -> None:
    """Return once the scheduler has candidates of ``search`` in work (the search started)."""
    from distributed import Client

    with Client(address, timeout=30, set_as_default=False) as client:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and search.poll() is None:
            if any(client.processing().values()):
                time.sleep(0.5)  # a few candidates in
                return
            time.sleep(0.1)
    raise AssertionError(f"the search never reached the cluster (exit {search.poll()})")


# ------------------------------------------------------------------ the options
@pytest.mark.parametrize("args, words", [
    (["--scheduler", "tcp://127.0.0.1:9", "--task-timeout", "0"], "--task-timeout must be"),
    (["--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "nan"], "--connect-timeout must"),
    (["--workers", "2", "--task-timeout", "5"], "are for a Dask cluster (--scheduler)"),
])
def test_bad_time_outs_are_one_line_and_exit_2(tmp_path, args, words):
    code, err, took = _ends(_optimize(*LONG, *args, out=tmp_path / "o"), 60)
    _one_line(err, words)
    assert code == 2, err


# ------------------------------------------------------------------ not a Dask scheduler
@pytest.fixture
def http_server():
    port = _free_port()
    proc = _start([sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1"])
    try:
        _listening(port)
        yield f"tcp://127.0.0.1:{port}"
    finally:
        _stop(proc)


@pytest.fixture
def tarpit():
    """A socket that accepts every connection and never writes a byte."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held: list[socket.socket] = []

    def accept() -> None:
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for conn in held:
        conn.close()


@pytest.mark.parametrize("target, words", [
    ("http_server", "is not a Dask scheduler"),
    ("tarpit", "no Dask handshake within 2 s"),
    ("closed_port", "no Dask scheduler answers"),
    ("tls", "tls:// needs Dask's TLS settings"),
])
def test_what_is_not_a_scheduler_is_refused_in_one_line_and_exit_2(request, tmp_path, target,
                                                                   words):
    address = {"closed_port": lambda: f"tcp://127.0.0.1:{_free_port()}",
               "tls": lambda: f"tls://127.0.0.1:{_free_port()}"}.get(
        target, lambda: request.getfixturevalue(target))()
    run = _optimize(*LONG, "--scheduler", address, "--connect-timeout", str(CONNECT_S),
                    out=tmp_path / "o")
    code, err, took = _ends(run, 60)
    _one_line(err, words)
    assert code == 2, err
    assert took < CONNECT_S + 15  # the interpreter's start and imports, then the time-out


def test_a_scheduler_without_workers_is_refused_in_one_line_and_exit_2(scheduler, tmp_path):
    _, address = scheduler
    run = _optimize(*LONG, "--scheduler", address, "--connect-timeout", str(CONNECT_S),
                    out=tmp_path / "o")
    code, err, took = _ends(run, 60)
    _one_line(err, "has no worker")
    assert code == 2 and took < CONNECT_S + 20, err


# ------------------------------------------------------------------ a cluster that dies
@pytest.mark.parametrize("victim, says", [(0, "has had no worker for 2 s"),
                                          (1, "lost the Dask scheduler")],
                         ids=["the_only_worker", "the_scheduler"])
def test_a_killed_worker_or_scheduler_ends_the_search_in_one_line_and_exit_3(
        worker, tmp_path, victim, says):
    address = worker[2]
    run = _optimize(*LONG, "--scheduler", address, "--connect-timeout", str(CONNECT_S),
                    out=tmp_path / "o")
    _mid_search(address, run)
    os.killpg(worker[victim].pid, signal.SIGKILL)
    code, err, took = _ends(run, 60)
    _one_line(err, says)
    assert code == 3 and took < CONNECT_S + 10, (err, took)


def test_a_worker_killed_while_another_lives_costs_nothing(scheduler):
    """Its candidates run again on the other worker: the same search as in this process."""
    from distributed import Client

    from redundant_toc.io.problem import load_problem
    from redundant_toc.search.executors import make_executor
    from redundant_toc.search.optimize import optimize

    _, address = scheduler
    workers = [_start([sys.executable, "-m", "distributed.cli.dask_worker", address,
                       "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"])
               for _ in range(2)]
    problem = load_problem("example1_search")
    settings = replace(problem.search, space="null_space", budget=20, seed=1)
    killed = threading.Event()

    def kill_when_busy() -> None:
        with Client(address, timeout=30, set_as_default=False) as client:
            while not any(client.processing().values()):
                time.sleep(0.05)
        os.killpg(workers[0].pid, signal.SIGKILL)
        killed.set()

    try:
        with Client(address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)
        threading.Thread(target=kill_when_busy, daemon=True).start()
        with make_executor(scheduler=address, connect_timeout_s=CONNECT_S) as dask:
            on_dask = optimize(problem, settings, dask)
        killed_mid_search = killed.is_set()
    finally:
        for proc in workers:
            _stop(proc)
    assert killed_mid_search
    assert on_dask.trace() == optimize(problem, settings).trace()


def test_a_stalled_worker_ends_the_search_at_the_task_timeout_exit_3(worker, tmp_path):
    """A worker stopped (SIGSTOP) stays connected and counted: only the task time-out ends it
    (counted from the last finished candidate, so up to one candidate before the stop)."""
    proc, _, address = worker
    run = _optimize(*LONG, "--scheduler", address, "--task-timeout", "2", out=tmp_path / "o")
    _mid_search(address, run)
    os.killpg(proc.pid, signal.SIGSTOP)
    code, err, took = _ends(run, 60)
    _one_line(err, "no candidate finished on the Dask cluster")
    assert "for 2 s (--task-timeout)" in err
    assert code == 3 and took < 12, (err, took)


def test_ctrl_c_mid_search_on_dask_is_one_line_and_exit_130(worker, tmp_path):
    _, _, address = worker
    run = _optimize(*LONG, "--scheduler", address, out=tmp_path / "o")
    _mid_search(address, run)
    run.send_signal(signal.SIGINT)
    code, err, took = _ends(run, 60)
    assert _one_line(err, "interrupted") == "interrupted"
    assert code == 130 and took < 10, (err, took)


# ------------------------------------------------------------------ a local pool's orphans
def test_a_sigkilled_optimize_leaves_no_pool_workers(tmp_path):
    run = subprocess.Popen([sys.executable, "-m", "redundant_toc.cli", "optimize", *LONG,
                            "--workers", "2", "--out", str(tmp_path / "o")], cwd=REPO, env=ENV,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(run.pid)
    children: list[psutil.Process] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and sum(
                "--multiprocessing-fork" in c.cmdline() for c in children) < 2:
            time.sleep(0.2)
            children = parent.children(recursive=True)
        assert sum("--multiprocessing-fork" in c.cmdline() for c in children) == 2, \
            "the pool never started"
        time.sleep(1.0)  # the workers busy with candidates
        run.kill()
        run.wait(timeout=30)
        # each worker checks its parent every 0.5 s (once a candidate gives the GIL back), the
        # resource tracker ends with the last of them
        _, alive = psutil.wait_procs(children, timeout=5)
        assert not alive, f"orphans of a SIGKILLed optimize: {[p.pid for p in alive]}"
    finally:
        if run.poll() is None:
            run.kill()
        for proc in children:
            with contextlib.suppress(psutil.Error):
                proc.kill()
