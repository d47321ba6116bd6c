"""Duration error against a fine reference as the grid grows: ours (both integrators) and toppra.

    python scripts/convergence.py [--examples example1 multi_arc ...] [--grids 25 50 100 200 ...]

Constant limits +/-T on every example's joint path (so that toppra solves the same problem). The
reference is our duration on ``--reference-grid`` points with the default integrator; errors
are relative, |d - ref| / ref.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from redundant_toc.compare import constant_parts
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import BobrowOptions
from redundant_toc.timing.toppra_adapter import solve_toppra

EXAMPLES = ["example1", "example2", "multi_arc", "multi_line", "multi_circle"]


def ours(parts, n: int, integrator: str) -> tuple[float, float]:
    t0 = time.perf_counter()
    dyn = compute_path_dynamics(parts.robot, parts.joint_path,
                                np.linspace(0.0, parts.joint_path.length, n))
    d = solve_bobrow(PhasePlane.from_constraints(parts.constraints, dyn),
                     BobrowOptions(integrator=integrator)).duration_s
    return d, time.perf_counter() - t0


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--examples", nargs="+", default=EXAMPLES)
    parser.add_argument("--grids", type=int, nargs="+", default=[25, 50, 100, 200, 500, 1000, 2000, 5000])
    parser.add_argument("--reference-grid", type=int, default=10000)
    parser.add_argument("--integrators", nargs="+", default=["dop853", "bulirsch_stoer"])
    args = parser.parse_args(argv)
    for name in args.examples:
        problem = load_problem(name)
        parts = constant_parts(build(problem))
        ref, _ = ours(parts, args.reference_grid, "dop853")
        print(f"\n{problem.name} ({name}): reference {ref:.10f} s (ours, {args.reference_grid} points)")
        head = "| grid points | " + " | ".join(f"ours {i} error | ours {i} time (ms)"
                                             for i in args.integrators)
        print(head + " | toppra error | toppra time (ms) |")
        print("|---:|" + "---:|---:|" * len(args.integrators) + "---:|---:|")
        for n in args.grids:
            cells = []
            for integrator in args.integrators:
                d, t = ours(parts, n, integrator)
                cells += [f"{abs(d - ref) / ref:.1e}", f"{t * 1e3:.1f}"]
            res = solve_toppra(parts.robot, parts.joint_path, parts.constraints, n)
            cells += [f"{abs(res.duration_s - ref) / ref:.1e}", f"{res.solve_time_s * 1e3:.1f}"]
            print(f"| {n} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
