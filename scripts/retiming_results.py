"""Boundary speeds against toppra, and the speed of re-timing and of the fastest stop.

    python scripts/retiming_results.py            # the tables of docs/results/moving-ends.md

1. Boundary speeds: our solver and toppra (its own ``sd_start``, ``sd_end``, on the same joint
   path with a ``SplineInterpolator`` of the path where it has one) under constant limits.
2. Re-timing from mid-path (the state of the optimal profile at t_f / 2) and the fastest stop
   from there, on ``--grid-points`` (200) points: the median of ``--repeats`` calls in one
   process after a warm-up, without the 1 kHz check (as a control loop would call it) and with
   it; the remaining time is compared with the plan's (they must agree).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from third_order_results import machine_speed  # scripts/: the same calibration

import redundant_toc as rt
from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.pipeline import build

#: (example, [(sd_start, sd_end), ...]) for the toppra table
SPEED_CASES = {
    "example2": [(0.3, 0.0), (0.0, 0.3), (0.5, 0.5), (0.9, 0.1)],
    "panda_line": [(0.5, 0.0), (0.0, 1.0), (1.2, 0.8)],
    "panda_arc": [(0.4, 0.4), (0.8, 0.0)],
}


def constraints_of(parts):
    """The problem's constraints, with the reference arm's velocity-dependent torque limits
    made constant (toppra takes only limits linear in sd^2)."""
    cons = list(parts.constraints)
    if parts.problem.limits_kind == "velocity_dependent":
        cons[0] = ConstantTorqueLimits(parts.problem.limits)
    return tuple(cons)


def median_ms(fn, repeats: int) -> float:
    fn()   # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def speeds_table(examples, grid: int, toppra_grid: int) -> None:
    print(f"| example | sd_start | sd_end | ours, {grid} pts (s) | toppra, {toppra_grid} pts (s) "
          f"| ours / toppra − 1 | at rest (s) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in examples:
        parts = build(rt.load_problem(name))
        cons = constraints_of(parts)
        robot, path = parts.robot, parts.joint_path
        rest = rt.time_optimal(robot, path, cons, grid).duration_s
        for sd0, sd1 in SPEED_CASES[name]:
            ours = rt.time_optimal(robot, path, cons, grid, sd_start=sd0, sd_end=sd1)
            theirs = rt.time_optimal(robot, path, cons, toppra_grid, solver="toppra",
                                     sd_start=sd0, sd_end=sd1)
            print(f"| {name} | {sd0:g} | {sd1:g} | {ours.duration_s:.6f} | "
                  f"{theirs.duration_s:.6f} | {ours.duration_s / theirs.duration_s - 1:+.2e} | "
                  f"{rest:.6f} |")


def speed_table(examples, grid: int, repeats: int) -> None:
    print("\n| example | grid | t_f (s) | rest from t_f/2 (s) | − (t_f − t) | re-time, no check "
          "(ms) | re-time, checked (ms) | stop (ms) | stop time (s) | stop distance |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in examples:
        parts = build(rt.load_problem(name))
        result = rt.time_optimal(parts.robot, parts.joint_path, parts.constraints, grid)
        t = 0.5 * result.duration_s
        rest = rt.retime(result, t=t, check=False)
        fast = median_ms(lambda result=result, t=t: rt.retime(result, t=t, check=False), repeats)
        checked = median_ms(lambda result=result, t=t: rt.retime(result, t=t),
                            max(3, repeats // 10))
        stop_ms = median_ms(lambda result=result, t=t: rt.stop_along_path(result, t=t, check=False),
                            repeats)
        stop = rt.stop_along_path(result, t=t)
        unit = "m" if parts.task_path is not None else "rad"
        print(f"| {name} | {grid} | {result.duration_s:.6f} | {rest.duration_s:.6f} | "
              f"{rest.duration_s - (result.duration_s - t):+.1e} | {fast:.2f} | {checked:.1f} | "
              f"{stop_ms:.2f} | {stop.stop_time_s:.6f} | {stop.stop_distance_m:.6f} {unit} |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=list(SPEED_CASES))
    parser.add_argument("--retime-examples", nargs="+", default=["panda_line", "example1"])
    parser.add_argument("--grid-points", type=int, default=1000, help="our grid, toppra table")
    parser.add_argument("--toppra-grid", type=int, default=4000)
    parser.add_argument("--retime-grid", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args(argv)
    speeds_table(args.examples, args.grid_points, args.toppra_grid)
    speed_table(args.retime_examples, args.retime_grid, args.repeats)
    print(f"\nthis machine: python -c \"import numpy, pinocchio\" takes {machine_speed():.2f} s "
          f"(median of 5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
