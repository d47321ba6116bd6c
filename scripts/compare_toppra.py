"""Speed against toppra at its best, on the same joint path and constraints, in one process.

    python scripts/compare_toppra.py [--examples ...] [--repeats 7] [--equal-grid 200]

toppra gets what its own users give it (redundant_toc.compare): a SplineInterpolator fitted once,
outside the timing, to our joint path (checked to change its duration by < 1e-6), Pinocchio's
rnea passed directly, its own JointVelocityConstraint; constant torque limits +/-T. Ours is timed
on the same footing: path dynamics (three RNEA calls a grid point) + phase plane + solve; the
evaluation of our joint path on the grid is reported beside. The floor is the three RNEA calls a
grid point alone. All times are medians of --repeats runs in this process.

Tables: (1) the equal grid (--equal-grid points): floor, ours, toppra, the ratios; (2) equal
accuracy: each solver at the smallest grid of its ladder within 1e-4 and within 1e-6 of the
converged duration (ours on --reference-grid points), and the time ratio there.
"""

from __future__ import annotations

import argparse
import os
import platform

from redundant_toc.compare import (
    constant_parts,
    floor_time,
    run_bobrow,
    run_toppra,
    toppra_path,
    toppra_settings,
)
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build

EXAMPLES = ["example1", "example2", "multi_arc", "multi_line", "multi_circle",
            "example1_velocity", "joint_waypoints"]
OURS_LADDER = [10, 15, 20, 30, 50, 70, 100, 150, 200, 300, 500, 1000, 2000]
TOPPRA_LADDER = [100, 200, 500, 1000, 2000, 4000, 8000, 16000, 32000]


def first_within(run, ladder, ref, target):
    """The smallest grid of ``ladder`` whose duration is within ``target`` of ``ref`` and whose
    motion passes the check (within every limit at 1 kHz and at the path's features: a motion
    over its limits is no result, however close its duration)."""
    for n in ladder:
        result = run(n)
        if result.failed is None and abs(result.duration_s - ref) / ref <= target:
            return n
    return None


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--equal-grid", type=int, default=200)
    parser.add_argument("--targets", type=float, nargs="+", default=[1e-4, 1e-6])
    parser.add_argument("--reference-grid", type=int, default=10000)
    parser.add_argument("--toppra-ladder", type=int, nargs="+", default=TOPPRA_LADDER)
    args = parser.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; medians of {args.repeats}; {toppra_settings()}")
    rows, ladders = [], []
    for name in args.examples:
        problem = load_problem(name)
        parts = constant_parts(build(problem))
        tp_path, samples, effect = toppra_path(parts)
        n = args.equal_grid
        floor = floor_time(parts, n, args.repeats)
        ours = run_bobrow(parts, n, args.repeats)
        theirs = run_toppra(parts, n, args.repeats, tp_path)
        fit = "its own spline" if samples is None else f"{samples} samples ({effect:.0e})"
        rows.append((name, floor, ours, theirs, fit))
        ref = run_bobrow(parts, args.reference_grid, 1).duration_s
        for target in args.targets:
            n_ours = first_within(lambda k, parts=parts: run_bobrow(parts, k, 1), OURS_LADDER,
                                  ref, target)
            n_top = first_within(
                lambda k, parts=parts, tp_path=tp_path: run_toppra(parts, k, 1, tp_path),
                args.toppra_ladder, ref, target)
            a = run_bobrow(parts, n_ours, args.repeats) if n_ours else None
            b = run_toppra(parts, n_top, args.repeats, tp_path) if n_top else None
            ladders.append((name, target, n_ours, a, n_top, b))

    print(f"\nequal grid ({args.equal_grid} points), times in ms:\n")
    print("| example | floor (3 RNEA/point) | ours | ours / floor | toppra | ours / toppra | "
          "our joint path on the grid | toppra's path fit |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for name, floor, ours, theirs, fit in rows:
        print(f"| {name} | {floor * 1e3:.2f} | {ours.solve_time_s * 1e3:.2f} | "
              f"{ours.solve_time_s / floor:.1f} | {theirs.solve_time_s * 1e3:.2f} | "
              f"{ours.solve_time_s / theirs.solve_time_s:.2f} | {ours.path_time_s * 1e3:.1f} | "
              f"{fit} |")
    print(f"\nequal accuracy (reference: ours on {args.reference_grid} points), times in ms:\n")
    print("| example | target | ours grid | ours | toppra grid | toppra | ours / toppra |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, target, n_ours, a, n_top, b in ladders:
        ours_cells = f"{n_ours} | {a.solve_time_s * 1e3:.2f}" if a else "- | -"
        top_cells = (f"{n_top} | {b.solve_time_s * 1e3:.1f}" if b
                     else f"> {args.toppra_ladder[-1]} | -")
        ratio = f"{a.solve_time_s / b.solve_time_s:.4f}" if a and b else "-"
        print(f"| {name} | {target:g} | {ours_cells} | {top_cells} | {ratio} |")


if __name__ == "__main__":
    main()
