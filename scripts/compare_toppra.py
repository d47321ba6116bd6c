"""Speed at equal accuracy: ours against toppra on the same joint path and the same RNEA.

    python scripts/compare_toppra.py [--examples ...] [--target 1e-4] [--repeats 5]

For each example (constant limits +/-T): the reference duration is ours on 10000 grid points;
each solver's grid is the smallest in its ladder whose duration is within ``--target`` (relative)
of the reference; both are then timed at that grid (median of ``--repeats`` runs in this process,
path dynamics included for both).
"""

from __future__ import annotations

import argparse
import os
import platform

from redundant_toc.compare import constant_parts, run_bobrow, run_toppra
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build

EXAMPLES = ["example1", "example2", "multi_arc", "multi_line", "multi_circle"]
OURS_LADDER = [10, 15, 20, 30, 50, 70, 100, 150, 200, 300, 500, 1000]
TOPPRA_LADDER = [100, 200, 500, 1000, 1500, 2000, 3000, 4000, 6000, 8000, 12000, 16000, 24000]


def first_within(run, ladder, ref, target):
    for n in ladder:
        r = run(n)
        if abs(r.duration_s - ref) / ref <= target:
            return n
    return None


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--target", type=float, default=1e-4)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--same-grid", type=int, nargs="*", default=[1000],
                        help="also time both solvers on these equal grids")
    args = parser.parse_args(argv)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}; target {args.target:g}, median of {args.repeats}")
    print("| example | ours grid | ours time (ms) | toppra grid | toppra time (ms) | ours / toppra |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in args.examples:
        problem = load_problem(name)
        parts = constant_parts(build(problem))
        ref = run_bobrow(parts, 10000, 1).duration_s
        n_ours = first_within(lambda n: run_bobrow(parts, n, 1), OURS_LADDER, ref, args.target)
        n_top = first_within(lambda n: run_toppra(parts, n, 1), TOPPRA_LADDER, ref, args.target)
        a = run_bobrow(parts, n_ours, args.repeats)
        if n_top is None:
            print(f"| {problem.name} | {n_ours} | {a.solve_time_s * 1e3:.1f} | > {TOPPRA_LADDER[-1]} | - | - |")
            continue
        b = run_toppra(parts, n_top, args.repeats)
        print(f"| {problem.name} | {n_ours} | {a.solve_time_s * 1e3:.1f} | {n_top} | "
              f"{b.solve_time_s * 1e3:.1f} | {a.solve_time_s / b.solve_time_s:.3f} |")
    if not args.same_grid:
        return
    print("\nequal grids: | example | grid | ours error | ours time (ms) | toppra error | toppra time (ms) |")
    print("|---|---:|---:|---:|---:|---:|")
    for name in args.examples:
        problem = load_problem(name)
        parts = constant_parts(build(problem))
        ref = run_bobrow(parts, 10000, 1).duration_s
        for n in args.same_grid:
            a, b = run_bobrow(parts, n, args.repeats), run_toppra(parts, n, args.repeats)
            print(f"| {problem.name} | {n} | {abs(a.duration_s - ref) / ref:.1e} | "
                  f"{a.solve_time_s * 1e3:.1f} | {abs(b.duration_s - ref) / ref:.1e} | "
                  f"{b.solve_time_s * 1e3:.1f} |")


if __name__ == "__main__":
    main()
