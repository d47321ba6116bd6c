"""Start-up and process costs of the CLI: what a user waits for, beside the floor of the imports.

    python scripts/startup.py [--runs 9] [--search-runs 3]

Prints, each a median of --runs fresh processes in this one run (so the machine's speed drifts
alike for all):

- ``python -c "import numpy, pinocchio"``: the floor any Pinocchio tool pays;
- ``redundant-toc solve example1 --quiet``: the whole process, and its ratio to the floor;
- the first ``solve`` after the package's bytecode is cleared (``__pycache__`` removed: the
  nearest thing to the first run after an install) against the second;
- ``redundant-toc optimize example1_search --space null_space --out ...`` with 1 and 2 workers
  (medians of --search-runs).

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--search-runs", type=int, default=3)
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
    print("| command | median (s) | min (s) | max (s) |\n|---|---:|---:|---:|")
    for name, med, lo, hi in rows:
        print(f"| {name} | {med:.3f} | {lo:.3f} | {hi:.3f} |")
    print(f"\nsolve / floor = {s_med / f_med:.2f} (target <= 2)")


if __name__ == "__main__":
    main()
