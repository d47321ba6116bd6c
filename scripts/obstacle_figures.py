"""Clearance and time-optimal duration of a problem under each redundancy resolution.

For every method (pseudoinverse, inverse_function, null_space) the problem's joint path is built
and timed with the problem's torque limits (ours), then with constant limits +/-T by ours and by
toppra on the same joint path. Obstacles are the problem's; ``inverse_function:auto`` drops their
weights, powers and beta so that they are found. A refused method is printed with its error.

    python scripts/obstacle_figures.py example3
    python scripts/obstacle_figures.py two_obstacles --methods null_space,inverse_function:auto
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from redundant_toc.compare import constant_parts
from redundant_toc.errors import RedundantTocError
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve

METHODS = ("pseudoinverse", "inverse_function", "null_space")


def figures(problem, method: str, toppra_grid: int, grid_points=None) -> dict:
    """One method's clearance and durations (a dict; ``error`` set when refused)."""
    base, _, variant = method.partition(":")
    obstacles = problem.obstacles
    if variant == "auto":
        obstacles = tuple(replace(o, weights=None, powers=None, beta=None) for o in obstacles)
    prob = replace(problem, resolution_method=base, obstacles=obstacles)
    try:
        parts = build(prob)
        ours = solve(prob, parts=parts, grid_points=grid_points).report
        const = replace(prob, limits_kind="constant")
        cparts = constant_parts(parts)
        ours_c = solve(const, parts=cparts, solver="bobrow", grid_points=grid_points).report
        theirs_c = solve(const, parts=cparts, solver="toppra", grid_points=toppra_grid).report
    except RedundantTocError as exc:
        return {"method": method, "error": f"{type(exc).__name__}: {exc}"}
    return {
        "method": method,
        "clearance_by_link_m": ours.clearance_by_link_m,
        "min_clearance_m": ours.min_clearance_m,
        "duration_s": ours.duration_s,
        "constant_bobrow_s": ours_c.duration_s,
        "constant_toppra_s": theirs_c.duration_s,
        "max_path_error_m": ours.max_path_error_m,
        "resolve_time_s": parts.resolve_time_s,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problem", help="problem file or shipped example name")
    parser.add_argument("--methods", default=",".join(METHODS),
                        help="comma-separated methods; inverse_function:auto finds the constants")
    parser.add_argument("--toppra-grid", type=int, default=2000, help="toppra grid points")
    parser.add_argument("--grid-points", type=int, help="our grid points (default: the problem's)")
    args = parser.parse_args(argv)
    problem = load_problem(args.problem)
    print(f"{problem.name}: clearance per link (m), durations (s); constant limits +/-T: ours "
          f"vs toppra ({args.toppra_grid} points)")
    for method in args.methods.split(","):
        row = figures(problem, method, args.toppra_grid, args.grid_points)
        if "error" in row:
            print(f"  {method:22s} refused: {row['error']}")
            continue
        links = row["clearance_by_link_m"]
        links_text = "-" if links is None else ", ".join(f"{x:.4f}" for x in links)
        rel = abs(row["constant_bobrow_s"] / row["constant_toppra_s"] - 1.0) * 100.0
        print(
            f"  {method:22s} clearance [{links_text}]  t_f {row['duration_s']:.5f}  constant: "
            f"ours {row['constant_bobrow_s']:.5f}, toppra {row['constant_toppra_s']:.5f} "
            f"({rel:.3f} %)  path error {row['max_path_error_m']:.1e} m"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
