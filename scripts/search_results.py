"""The time-optimal redundancy search on the shipped examples: given against optimized durations.

For each (example, space): the search with a fixed seed in this process (1 worker), on a local
pool of 2 processes and on a Dask LocalCluster of 2 worker processes on 127.0.0.1 (the same
evaluations each time: the script checks it), each after a warm-up search (the workers' start
and their first load of the arm are not timed), then the winner verified (re-solved on the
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

    cases = []
    for case in args.cases:
        name, space_name = case.split(":")
        problem = load_problem(name)
        settings = replace(problem.search or SearchSettings(), space=space_name,
                           budget=args.budget, seed=args.seed,
                           clearance_margin=args.margin if problem.obstacles else 0.0)
        parts = build(problem)
        cases.append((case, make_space(problem, parts.robot, parts.task_path, settings),
                      settings))
    # each executor in turn over every case, so that the in-process one shares the machine with
    # nothing (the Dask scheduler runs in this process: it is started last); the pool's and the
    # cluster's workers start before the first search, their start-up not timed
    runs: dict[str, list] = {case: [] for case, _, _ in cases}
    executors = [("serial", SerialExecutor)] + ([] if args.no_parallel else [
        ("processes", lambda: ProcessExecutor(2)), ("dask", _dask_executor)])
    for _, make in executors:
        with make() as executor:
            search(cases[0][1], replace(cases[0][2], budget=12), executor)  # warm the workers
            for case, space, settings in cases:
                t0 = time.perf_counter()
                result = search(space, settings, executor)
                runs[case].append((time.perf_counter() - t0, result))
    print(f"{'case':<32}{'dim':>4}{'given (s)':>11}{'best (s)':>11}{'gain':>8}{'evals':>7}"
          f"{'refused':>8}{'1 worker':>10}{'2 procs':>9}{'dask 2':>8}{'same':>6}"
          f"{'ours const':>12}{'toppra':>11}{'diff':>9}{'sim (m)':>10}")
    for case, space, _ in cases:
        walls = [w for w, _ in runs[case]]
        result = runs[case][0][1]
        same = all(r.trace() == result.trace() for _, r in runs[case])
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
    return 0


class _dask_executor:
    """A LocalCluster of 2 worker processes on 127.0.0.1 and its executor, closed together."""

    def __enter__(self):
        from distributed import LocalCluster

        self.cluster = LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                    dashboard_address=None, processes=True)
        self.executor = make_executor(scheduler=self.cluster.scheduler_address)
        return self.executor

    def __exit__(self, *exc):
        self.executor.close()
        self.cluster.close()


if __name__ == "__main__":
    raise SystemExit(main())
