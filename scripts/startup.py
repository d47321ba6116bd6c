"""Start-up and process costs of the CLI: what a user waits for, beside the floor of the imports.

    python scripts/startup.py [--runs 9] [--search-runs 3] [--wheel]

Prints, each a median of --runs fresh processes in this one run (so the machine's speed drifts
alike for all):

- ``python -c "import numpy, pinocchio"``: the floor any Pinocchio tool pays;
- ``redundant-toc solve example1 --quiet``: the whole process, and its ratio to the floor;
- the first ``solve`` after the package's bytecode is cleared (``__pycache__`` removed: the
  nearest thing to the first run after an install) against the second;
- ``redundant-toc optimize example1_search --space null_space --out ...`` with 1 and 2 workers
  (medians of --search-runs);
- with ``--wheel``: the first ``solve`` after ``pip install`` of the package's wheel into a fresh
  virtual environment (the dependencies from this one's, ``--system-site-packages``) against the
  run after it, over --runs installs (the wheel is built once, with this environment's Cython).

Times are wall clock (``time.perf_counter`` around ``subprocess.run``), in seconds. The child
processes run with bytecode caching on (``PYTHONDONTWRITEBYTECODE`` removed from their
environment, as on a user's machine; pip compiled the dependencies' bytecode when it installed
them, and an editable install writes the package's on its first run).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import redundant_toc

PACKAGE = Path(redundant_toc.__file__).resolve().parent
CLI = [sys.executable, "-m", "redundant_toc.cli"]
#: the children's environment: bytecode cached, as a user's shell has it
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall(cmd: list[str], cwd: str) -> float:
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False, env=ENV)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-500:]}")
    return elapsed


def median_of(cmd: list[str], runs: int, cwd: str) -> tuple[float, float, float]:
    times = [wall(cmd, cwd) for _ in range(runs)]
    return statistics.median(times), min(times), max(times)


def clear_bytecode() -> None:
    for cache in PACKAGE.rglob("__pycache__"):
        shutil.rmtree(cache, ignore_errors=True)


def wheel_runs(work: str, runs: int) -> tuple[list[float], list[float]]:
    """The first and the second ``solve`` after each of ``runs`` installs of the wheel into a
    fresh virtual environment, s."""
    root = Path(work)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(root / "wheels"), str(PACKAGE.parent)], check=True, env=ENV)
    (wheel,) = (root / "wheels").glob("redundant_toc-*.whl")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    python, cli = str(venv / "bin" / "python"), str(venv / "bin" / "redundant-toc")
    first, second = [], []
    for _ in range(runs):
        subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", "--force-reinstall",
                        str(wheel)], check=True, env=ENV)
        where = subprocess.run(  # found, not imported: the first run is the first import
            [python, "-c", "import importlib.util as u; print(u.find_spec('redundant_toc').origin)"],
            cwd=work, capture_output=True, text=True, check=True).stdout
        if not where.startswith(str(venv)):  # an editable install of this environment shadows it
            raise SystemExit(f"the virtual environment imports redundant_toc from {where.strip()}")
        first.append(wall([cli, "solve", "example1", "--quiet"], work))
        second.append(wall([cli, "solve", "example1", "--quiet"], work))
    return first, second


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--search-runs", type=int, default=3)
    parser.add_argument("--wheel", action="store_true",
                        help="also time the first run after installing the wheel")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        solve = CLI + ["solve", "example1", "--quiet"]
        floor = [sys.executable, "-c", "import numpy, pinocchio"]
        wall(solve, work)  # warm the OS's file cache
        rows = []
        # interleaved, so that a drift of the machine's speed falls on both alike
        floor_t, solve_t = [], []
        for _ in range(args.runs):
            floor_t.append(wall(floor, work))
            solve_t.append(wall(solve, work))
        f_med, s_med = statistics.median(floor_t), statistics.median(solve_t)
        rows.append(("python -c 'import numpy, pinocchio'", f_med, min(floor_t), max(floor_t)))
        rows.append(("redundant-toc solve example1", s_med, min(solve_t), max(solve_t)))
        clear_bytecode()
        first = wall(solve, work)
        second = wall(solve, work)
        rows.append(("solve example1, first run (no bytecode)", first, first, first))
        rows.append(("solve example1, the run after it", second, second, second))
        for workers in (1, 2):
            out = str(Path(work) / f"winner{workers}")
            cmd = CLI + ["optimize", "example1_search", "--space", "null_space", "--workers",
                         str(workers), "--out", out, "--quiet"]
            rows.append((f"optimize example1_search --space null_space --workers {workers}",
                         *median_of(cmd, args.search_runs, work)))
        if args.wheel:
            first_t, second_t = wheel_runs(work, args.runs)
            rows.append(("solve example1, first run after pip install of the wheel",
                         statistics.median(first_t), min(first_t), max(first_t)))
            rows.append(("solve example1, the run after it", statistics.median(second_t),
                         min(second_t), max(second_t)))
    print("| command | median (s) | min (s) | max (s) |\n|---|---:|---:|---:|")
    for name, med, lo, hi in rows:
        print(f"| {name} | {med:.3f} | {lo:.3f} | {hi:.3f} |")
    print(f"\nsolve / floor = {s_med / f_med:.2f} (target <= 2)")


if __name__ == "__main__":
    main()
