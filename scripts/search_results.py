"""The time-optimal redundancy search on the shipped examples: given against optimized durations.

For each (example, space): the search with a fixed seed in this process (1 worker), on a local
pool of 2 processes and on a Dask LocalCluster of 2 worker processes on 127.0.0.1 (the same
evaluations each time: the script checks it), then the winner verified (re-solved on the
problem's grid and checked at 1 kHz; its joint path under constant limits by ours and by toppra
on 4000 points; simulated open loop).

    python scripts/search_results.py [--cases example1:start_configuration ...] [--budget 200]
        [--seed 0] [--no-parallel]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build
from redundant_toc.search.executors import (
    ProcessExecutor,
    SerialExecutor,
    make_executor,
)
from redundant_toc.search.optimize import search
from redundant_toc.search.report import verify_winner
from redundant_toc.search.settings import SearchSettings
from redundant_toc.search.spaces import make_space

CASES = [
    "example1:start_configuration", "example1:null_space",
    "example2:start_configuration", "example2:null_space",
    "example3:start_configuration", "example3:obstacle_constants", "example3:null_space",
    "panda_line:null_space", "panda_line:start_configuration",
]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=CASES, metavar="EXAMPLE:SPACE")
    parser.add_argument("--budget", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--margin", type=float, default=0.05,
                        help="clearance margin with obstacles, m (default 0.05)")
    parser.add_argument("--no-parallel", action="store_true",
                        help="only the serial search (no pool, no Dask cluster)")
    args = parser.parse_args(argv)

    cluster = pool = None
    dask = None
    if not args.no_parallel:
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                               dashboard_address=None, processes=True)
        dask = make_executor(scheduler=cluster.scheduler_address)
        pool = ProcessExecutor(2)
    print(f"{'case':<32}{'dim':>4}{'given (s)':>11}{'best (s)':>11}{'gain':>8}{'evals':>7}"
          f"{'refused':>8}{'1 worker':>10}{'2 procs':>9}{'dask 2':>8}{'same':>6}"
          f"{'ours const':>12}{'toppra':>11}{'diff':>9}{'sim (m)':>10}")
    try:
        for case in args.cases:
            name, space_name = case.split(":")
            problem = load_problem(name)
            settings = replace(problem.search or SearchSettings(), space=space_name,
                               budget=args.budget, seed=args.seed,
                               clearance_margin=args.margin if problem.obstacles else 0.0)
            parts = build(problem)
            space = make_space(problem, parts.robot, parts.task_path, settings)
            walls, traces = [], []
            for executor in ([SerialExecutor()] if args.no_parallel else
                             [SerialExecutor(), pool, dask]):
                t0 = time.perf_counter()
                result = search(space, settings, executor)
                walls.append(time.perf_counter() - t0)
                traces.append(result.trace())
            same = all(t == traces[0] for t in traces)
            check = verify_winner(result)
            given = check.baseline.report.duration_s if check.baseline else float("nan")
            best = check.winner.report.duration_s
            refused = sum(not e.feasible for e in result.evaluations)
            wall = "".join(f"{w:>{n}.1f}" for w, n in zip(walls, (10, 9, 8)))
            wall += " " * (27 - len(wall))
            sim = check.simulation.max_path_deviation_m if check.simulation else float("nan")
            print(f"{case:<32}{space.dim:>4}{given:>11.6f}{best:>11.6f}"
                  f"{100 * (1 - best / given):>7.2f}%{len(result.evaluations):>7}{refused:>8}"
                  f"{wall}{'yes' if same else 'NO':>6}{check.constant_ours_s:>12.6f}"
                  f"{check.constant_toppra_s:>11.6f}{100 * check.toppra_difference:>8.3f}%"
                  f"{sim:>10.1e}", flush=True)
    finally:
        for ex in (pool, dask):
            if ex is not None:
                ex.close()
        if cluster is not None:
            cluster.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
