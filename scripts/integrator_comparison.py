"""What the source's integrator costs and buys: DOP853 against Bulirsch-Stoer on the phase plane.

    python scripts/integrator_comparison.py [--examples example1 example2] [--grid-points 200 1000]
        [--repeats 3] [--rtol 1e-10]

For each example, with constant (+/-T) and velocity-dependent (k qd -/+ T) limits, on each grid:
``solve_bobrow`` with ``integrator="dop853"`` (the default: Runge-Kutta 8(5,3) in time) and with
``integrator="bulirsch_stoer"`` (the source's rational extrapolation of the inverse-Euler step in
s, [4.13]). Printed as a markdown table: the duration, its integration error (against DOP853 at
rtol = 1e-13 on the same grid, i.e. without the grid's own discretization error), the first
switch, the wall time of the solve (best of ``--repeats``; path dynamics and the phase plane are
built beforehand), and the right-hand-side evaluations: calls of ``PhasePlane.limits`` and
``limits_at`` (the integrators' stages, their event functions and the switch-point search; a
vectorized call counts once).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import replace

import numpy as np

from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, make_limits
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import BobrowOptions

INTEGRATORS = ("dop853", "bulirsch_stoer")
LIMIT_KINDS = ("constant", "velocity_dependent")
#: tolerance of the reference solve that measures the integration error
REFERENCE_RTOL = 1e-13


def count_evaluations(plane: PhasePlane) -> list:
    """Wrap the plane's ``limits`` and ``limits_at``; returns [count] (outermost calls only)."""
    count, depth = [0], [0]
    for name in ("limits", "limits_at"):
        inner = getattr(plane, name)

        def counted(*args, inner=inner):
            if depth[0] == 0:
                count[0] += 1
            depth[0] += 1
            try:
                return inner(*args)
            finally:
                depth[0] -= 1

        setattr(plane, name, counted)
    return count


def run(rows, integrator: str, rtol: float, repeats: int):
    """(solution, best wall time in s, evaluations of one solve)."""
    options = BobrowOptions(rtol=rtol, integrator=integrator)
    best = float("inf")
    for _ in range(repeats):
        plane = PhasePlane(rows)
        count = count_evaluations(plane)
        t0 = time.perf_counter()
        sol = solve_bobrow(plane, options)
        best = min(best, time.perf_counter() - t0)
    return sol, best, count[0]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=["example1", "example2"])
    parser.add_argument("--grid-points", type=int, nargs="+", default=[200, 1000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rtol", type=float, default=BobrowOptions().rtol)
    args = parser.parse_args(argv)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}; rtol {args.rtol:g}, best of {args.repeats}")
    print()
    print("| example | torque limits | grid | integrator | duration (s) | "
          "integration error (rel.) | switch s (m) | wall time (ms) | RHS evaluations |")
    print("|---|---|---:|---|---:|---:|---:|---:|---:|")
    for name in args.examples:
        problem = load_problem(name)
        parts = build(problem)
        path = parts.joint_path
        for kind in LIMIT_KINDS:
            limits = make_limits(replace(problem, limits_kind=kind), parts.robot)
            for n in args.grid_points:
                dyn = compute_path_dynamics(parts.robot, path, np.linspace(0.0, path.length, n))
                rows = limits.rows(dyn)
                reference = solve_bobrow(
                    PhasePlane(rows), BobrowOptions(rtol=REFERENCE_RTOL, atol=1e-15)
                ).duration_s
                for integrator in INTEGRATORS:
                    sol, wall, evaluations = run(rows, integrator, args.rtol, args.repeats)
                    rel = (sol.duration_s - reference) / reference
                    switch = sol.switches[0].s_m if sol.switches else float("nan")
                    print(f"| {problem.name} | {kind} | {n} | {integrator} | "
                          f"{sol.duration_s:.10f} | {rel:.1e} | {switch:.10f} | "
                          f"{wall * 1e3:.1f} | {evaluations} |")


if __name__ == "__main__":
    main()
