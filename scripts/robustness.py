"""Random problems solved by our solver and by toppra on the same joint path.

    python scripts/robustness.py [--cases 1000] [--first-seed 0] [--ours-grid 1000] [--toppra-grid 2000]

Prints the outcome counts (agree, both refused, disagree, one refused, failure), a histogram of
the relative duration difference, the switch counts, and every case that did not agree.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time

import numpy as np

from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.model.robot import RobotModel
from redundant_toc.testing.random_cases import Outcome, run_case

BINS = [0.0, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3, np.inf]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--ours-grid", type=int, default=1000)
    parser.add_argument("--toppra-grid", type=int, default=2000)
    parser.add_argument("--tolerance", type=float, default=3e-3)
    parser.add_argument("--limits", type=float, nargs="+", default=[50.0, 30.0, 10.0])
    args = parser.parse_args(argv)
    robot = RobotModel("three_link_planar")
    limits = ConstantTorqueLimits(args.limits)
    outcomes = collections.Counter()
    switch_counts = collections.Counter()
    toppra_grids = collections.Counter()
    path_refusals = collections.Counter()
    diffs, bad = [], []
    start = time.perf_counter()
    for k, seed in enumerate(range(args.first_seed, args.first_seed + args.cases), 1):
        res = run_case(robot, seed, limits, args.ours_grid, args.toppra_grid, args.tolerance)
        outcomes[res.outcome.value] += 1
        toppra_grids[res.toppra_grid] += 1
        path_refusals.update(res.path_refusals)
        if res.outcome is Outcome.AGREE:
            diffs.append(res.rel_diff)
            switch_counts[res.switches] += 1
        else:
            bad.append(res)
        if k % 50 == 0:
            print(f"  {k}/{args.cases} cases, {time.perf_counter() - start:.0f} s", file=sys.stderr)
    print(f"{args.cases} cases (seeds {args.first_seed}-{args.first_seed + args.cases - 1}), "
          f"ours on {args.ours_grid} grid points, toppra on {args.toppra_grid}, "
          f"tolerance {args.tolerance:g}, {time.perf_counter() - start:.0f} s")
    for name in [o.value for o in Outcome]:
        print(f"  {name:13s} {outcomes[name]}")
    print("relative duration difference |ours - toppra| / toppra, agreeing cases:")
    hist, _ = np.histogram(diffs, bins=BINS)
    for lo, hi, count in zip(BINS[:-1], BINS[1:], hist):
        print(f"  [{lo:.0e}, {hi:.0e})  {count:5d}  {'#' * int(60 * count / max(1, len(diffs)))}")
    if diffs:
        print(f"  median {np.median(diffs):.2e}, max {np.max(diffs):.2e}")
    print(f"random paths refused before the solvers and redrawn ({sum(path_refusals.values())}): "
          + (", ".join(f"{k}: {v}" for k, v in path_refusals.most_common()) or "none"))
    print("toppra grid that agreed (refined only when 2000 points did not): "
          + ", ".join(f"{n}: {c}" for n, c in sorted(toppra_grids.items())))
    print("switches per agreeing case: " + ", ".join(f"{n}: {c}" for n, c in sorted(switch_counts.items())))
    for res in bad:
        print(f"  seed {res.seed} {res.outcome.value}: {res.description}; ours {res.ours_s:.6f} "
              f"({res.ours_error}); toppra {res.toppra_s:.6f} ({res.toppra_error})")
    return 0 if outcomes[Outcome.DISAGREE.value] + outcomes[Outcome.FAILURE.value] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
