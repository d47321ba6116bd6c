"""The Panda examples at the Panda's own limits: ours beside toppra, the bounds, gravity's share.

For each Panda example problem (example-robot-data's Panda, the URDF's effort and velocity
limits, gravity acting): our duration on the example's grid, toppra's on the same joint path at
several grid sizes (effort plus velocity limits), our solve time (path dynamics plus the
time-optimal solve, median of ``--repeats``), the largest torque and joint-velocity ratios at
1 kHz (1.0 = at the bound) and the holding torque's share of the torque budget, the largest over
the path and the joints of |g_i(q)| / effort_i.

    python scripts/panda_results.py [--examples panda_line ...] [--toppra-grids 4000 16000]
"""

from __future__ import annotations

import argparse
import statistics

from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve

EXAMPLES = ["panda_line", "panda_arc", "panda_waypoints", "panda_pose", "panda_joint_waypoints",
            "panda_obstacle"]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--grid-points", type=int, default=None,
                        help="our grid (default: each example's)")
    parser.add_argument("--toppra-grids", type=int, nargs="+", default=[4000, 16000])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print("| example | task | grid | ours (s) | "
          + " | ".join(f"toppra {n} (s)" for n in args.toppra_grids)
          + " | solve (ms) | max torque ratio | max velocity ratio | holding share | switches |")
    print("|---|---|---:|---:|" + "---:|" * len(args.toppra_grids) + "---:|---:|---:|---:|---:|")
    for name in args.examples:
        problem = load_problem(name)
        parts = build(problem)
        runs = [solve(problem, grid_points=args.grid_points, parts=parts)
                for _ in range(max(args.repeats, 1))]
        report = runs[0].report
        ours = report.duration_s
        cells = []
        for n in args.toppra_grids:
            peer = solve(problem, solver="toppra", grid_points=n, parts=parts).report.duration_s
            cells.append(f"{peer:.6f} ({(peer - ours) / ours:+.1e})")
        solve_ms = 1e3 * statistics.median(r.report.solve_time_s for r in runs)
        task = report.task
        print(f"| {name} | {task} | {report.grid_points} | {ours:.6f} | " + " | ".join(cells)
              + f" | {solve_ms:.0f} | {report.max_torque_ratio:.6f} | "
              f"{report.max_velocity_ratio:.6f} | {report.holding_torque_ratio:.3f} | "
              f"{len(report.switches)} |")


if __name__ == "__main__":
    main()
