"""Command line: ``redundant-toc demo | solve | examples``.

Bad input never shows a traceback: a :class:`RedundantTocError` is printed as one line
(``error: ...``) and the process exits with the error's code (2 bad input, 3 infeasible); any
other exception is an internal error (one line, exit code 4).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from typing import Optional, Sequence

from .errors import EXIT_INTERNAL, RedundantTocError
from .output import write_json
from .problem import SOLVERS, load_problem
from .resources import examples_dir


def _fmt_vec(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def format_report(report) -> str:
    """The human summary of a solved problem."""
    lines = [
        f"{report.name}: {report.path}",
        f"  solver            {report.solver} on {report.grid_points} grid points",
        f"  torque limits     {report.torque_limits}",
        f"  duration          {report.duration_s:.6f} s",
    ]
    for k, sw in enumerate(report.switches, 1):
        lines.append(
            f"  switch {k}          s = {sw['s_m']:.6f} m, t = {sw['t_s']:.6f} s, "
            f"sd = {sw['sd_m_per_s']:.4f} m/s ({sw['kind']})"
        )
    if not report.switches:
        lines.append("  switches          none")
    start = f"  start point       {_fmt_vec(report.start_point_m)} m = fk(q0)"
    if report.start_offset_m is not None:
        start += (
            f"; stated start {_fmt_vec(report.stated_start_m)} m is "
            f"{report.start_offset_m:.2e} m away"
        )
    lines += [
        start,
        f"  end point         {_fmt_vec(report.end_point_m)} m",
        f"  initial angles    {_fmt_vec(report.initial_joint_angles_rad)} rad",
        f"  final angles      {_fmt_vec(report.final_joint_angles_rad)} rad",
        f"  max path error    {report.max_path_error_m:.2e} m (1 kHz resampling)",
        f"  max torque ratio  {report.max_torque_ratio:.6f} (1.0 = at the bound; "
        f"bang-bang: min over time of max over joints = {report.min_bang_bang_ratio:.6f})",
        f"  solve time        {report.solve_time_s * 1e3:.1f} ms (dynamics + time-optimal solve; "
        f"joint path {report.resolve_time_s * 1e3:.1f} ms)",
    ]
    return "\n".join(lines)


def _cmd_solve(args) -> int:
    from .pipeline import solve

    problem = load_problem(args.problem)
    solution = solve(problem, solver=args.solver, grid_points=args.grid_points)
    print(format_report(solution.report))
    if args.json:
        write_json(args.json, solution.report.to_dict())
        print(f"  wrote             {args.json}")
    return 0


def _cmd_demo(args) -> int:
    from .pipeline import build, solve

    problem = load_problem(examples_dir() / "example1.toml")
    parts = build(problem)
    solution = solve(problem, parts=parts)
    print(format_report(solution.report))
    # independent check: the same joint path with constant limits, ours against toppra
    const = replace(problem, limits_kind="constant")
    const_parts = replace(parts, limits=_constant_limits(parts))
    ours = solve(const, parts=const_parts, solver="bobrow")
    theirs = solve(const, parts=const_parts, solver="toppra", grid_points=2000)
    rel = abs(ours.report.duration_s - theirs.report.duration_s) / theirs.report.duration_s
    print(
        f"  check (constant limits +/-T): bobrow {ours.report.duration_s:.6f} s, "
        f"toppra (2000 points) {theirs.report.duration_s:.6f} s, difference {rel * 100:.3f} %"
    )
    return 0


def _constant_limits(parts):
    from .torque_limits import ConstantTorqueLimits

    limits = parts.limits
    return ConstantTorqueLimits(getattr(limits, "T", getattr(limits, "tau_max", None)))


def _cmd_compare(args) -> int:
    from .compare import compare

    problem = load_problem(args.problem)
    result = compare(problem, args.bobrow_grid, args.toppra_grid, args.repeats)
    b, t = result["bobrow"], result["toppra"]
    print(f"{result['name']}: {result['limits']} (same joint path, same RNEA)")
    print(f"  {'solver':8s} {'grid':>7s} {'duration (s)':>14s} {'median time (ms)':>17s}")
    for label, r in (("bobrow", b), ("toppra", t)):
        print(
            f"  {label:8s} {r['grid_points']:7d} {r['duration_s']:14.8f} "
            f"{r['solve_time_s'] * 1e3:17.2f}"
        )
    print(
        f"  durations differ by {result['duration_rel_diff'] * 100:.4f} %; "
        f"bobrow takes {result['time_ratio']:.3f} of toppra's time ({b['repeats']} repeats)"
    )
    if args.json:
        write_json(args.json, result)
        print(f"  wrote {args.json}")
    return 0


def _cmd_examples(args) -> int:
    for path in sorted(examples_dir().glob("*.toml")):
        print(f"{path.stem:20s} {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="redundant-toc",
        description="Time-optimal motion of a redundant arm along a Cartesian path.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="solve the reference example 1 and check it against toppra")
    demo.set_defaults(run=_cmd_demo)
    solve = sub.add_parser("solve", help="solve a problem file")
    solve.add_argument("problem", help="problem file (TOML) or a shipped example name")
    solve.add_argument("--json", metavar="OUT.json", help="write the summary as JSON")
    solve.add_argument("--solver", choices=SOLVERS, help="override [solver] method")
    solve.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    solve.set_defaults(run=_cmd_solve)
    comp = sub.add_parser("compare", help="time ours against toppra on the same joint path")
    comp.add_argument("problem", help="problem file (TOML) or a shipped example name")
    comp.add_argument("--json", metavar="OUT.json", help="write the comparison as JSON")
    comp.add_argument("--bobrow-grid", type=int, default=200, help="our grid size (default 200)")
    comp.add_argument("--toppra-grid", type=int, default=2000, help="toppra's grid (default 2000)")
    comp.add_argument("--repeats", type=int, default=5, help="repeats per solver (default 5)")
    comp.set_defaults(run=_cmd_compare)
    examples = sub.add_parser("examples", help="list the shipped example problem files")
    examples.set_defaults(run=_cmd_examples)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``redundant-toc``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except RedundantTocError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: still one line, never a traceback
        print(
            f"internal error: {type(exc).__name__}: {exc} (please report it with the problem file)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
