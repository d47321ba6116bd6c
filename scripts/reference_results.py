"""Durations and switch points of the reference examples, ours beside toppra.

For examples 1 and 2 (docs/theory.md §12) with both torque-limit kinds: our duration and switch
(s, t), and, for constant limits, toppra's duration on the same joint path at several grid sizes.

    python scripts/reference_results.py [--grid-points 1000] [--toppra-grids 1000 2000 8000]
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from redundant_toc.compare import constant_parts
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve
from redundant_toc.timing.toppra_adapter import solve_toppra


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=["example1", "example2"])
    parser.add_argument("--grid-points", type=int, default=1000)
    parser.add_argument("--toppra-grids", type=int, nargs="+", default=[1000, 2000, 8000])
    args = parser.parse_args(argv)
    print("| example | torque limits | bobrow duration (s) | switch s (m) | switch t (s) | "
          + " | ".join(f"toppra N={n} (s)" for n in args.toppra_grids) + " |")
    print("|---|---|---|---|---|" + "---|" * len(args.toppra_grids))
    for name in args.examples:
        problem = load_problem(name)
        parts = build(problem)
        for kind in ("velocity_dependent", "constant"):
            kparts = parts if kind == "velocity_dependent" else constant_parts(parts)
            sol = solve(replace(problem, limits_kind=kind), grid_points=args.grid_points,
                        parts=kparts)
            (sw,) = sol.report.switches
            cells = []
            for n in args.toppra_grids:
                if kind == "constant":
                    run = solve_toppra(kparts.robot, kparts.joint_path, kparts.constraints, n)
                    cells.append(f"{run.duration_s:.6f}")
                else:
                    cells.append("n/a")
            print(f"| {problem.name} | {kind} | {sol.report.duration_s:.6f} | {sw['s_m']:.6f} | "
                  f"{sw['t_s']:.6f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
