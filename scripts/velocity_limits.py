"""Durations under torque plus joint-velocity limits: ours against toppra on the same joint path.

Cases: example 1's line with |qd| <= (0.6, 0.8, 1.2) rad/s (examples/example1_velocity.toml), the
joint-waypoint spline of examples/joint_waypoints.toml, and both again with torque limits alone.
Ours on --grid-points (refined if the 1 kHz check needs it), toppra on each of --toppra-grids.

    python scripts/velocity_limits.py [--grid-points 1000] [--toppra-grids 4000 16000]
"""

from __future__ import annotations

import argparse

import redundant_toc as rt
from redundant_toc.constraints.base import of_type
from redundant_toc.pipeline import build


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=["example1_velocity", "joint_waypoints"])
    parser.add_argument("--grid-points", type=int, default=1000)
    parser.add_argument("--toppra-grids", type=int, nargs="+", default=[4000, 16000])
    args = parser.parse_args(argv)
    head = " ".join(f"{'toppra ' + str(n):>14}" for n in args.toppra_grids)
    print(f"{'case':<34}{'ours (s)':>12} {head}  switch kinds")
    for name in args.examples:
        parts = build(rt.load_problem(name))
        for label, constraints in ((f"{name}", parts.constraints),
                                   (f"{name}, torque only",
                                    of_type(parts.constraints, rt.TorqueLimits))):
            ours = rt.time_optimal(parts.robot, parts.joint_path, constraints, args.grid_points)
            peers = [rt.time_optimal(parts.robot, parts.joint_path, constraints, n,
                                     solver="toppra").duration_s for n in args.toppra_grids]
            kinds = ",".join(sw.kind.value for sw in ours.switches)
            cells = " ".join(f"{d:14.6f}" for d in peers)
            print(f"{label:<34}{ours.duration_s:12.6f} {cells}  {kinds}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
