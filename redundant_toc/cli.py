"""Command line: ``redundant-toc demo | solve | compare | simulate | plot | replay | examples``.

Bad input never shows a traceback: a :class:`RedundantTocError` is printed as one line
(``error: ...``) and the process exits with the error's code (2 bad input, 3 infeasible); any
other exception is an internal error (one line, exit code 4).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from typing import Optional, Sequence

from . import __version__
from .errors import EXIT_INTERNAL, OptionError, RedundantTocError
from .io.output import write_json
from .io.problem import SOLVERS, load_problem
from .io.resources import examples_dir
from .progress import set_quiet


def _fmt_vec(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def _fmt_rate(rate_hz: float) -> str:
    return f"{rate_hz / 1e3:g} kHz" if rate_hz >= 1e3 else f"{rate_hz:.4g} Hz"


def format_timing(report) -> list[str]:
    """Each stage's wall time and the total, as a two-line table (ms)."""
    stages = (("robot", report.load_time_s), ("joint path", report.resolve_time_s),
              ("dynamics+solve", report.solve_time_s), ("check", report.check_time_s),
              ("total", report.total_time_s))
    widths = [max(len(name), 7) + 2 for name, _ in stages]
    head = "".join(f"{name:>{w}}" for (name, _), w in zip(stages, widths))
    values = "".join(f"{1e3 * value:>{w}.1f}" for (_, value), w in zip(stages, widths))
    return [f"  wall time (ms)  {head}", f"                  {values}"]


def format_report(report) -> str:
    """The human summary of a solved problem."""
    lines = [
        f"{report.name}: {report.path}",
        f"  solver            {report.solver} on {report.grid_points} grid points"
        + (
            f" (refined from {report.grid_points_requested} to keep the torques within bounds)"
            if report.grid_points_requested not in (None, report.grid_points)
            else ""
        ),
        f"  torque limits     {report.torque_limits}",
    ]
    if report.velocity_limits is not None:
        lines.append(f"  velocity limits   {report.velocity_limits}")
    lines.append(f"  duration          {report.duration_s:.6f} s")
    unit = report.path_parameter_unit
    for k, sw in enumerate(report.switches, 1):
        lines.append(
            f"  switch {k:<2}         s = {sw['s_m']:.6f} {unit}, t = {sw['t_s']:.6f} s, "
            f"sd = {sw['sd_m_per_s']:.4f} {unit}/s ({sw['kind']})"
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
        f"  max path error    {report.max_path_error_m:.2e} m "
        f"({_fmt_rate(report.check_rate_hz)} resampling)" if report.max_path_error_m is not None
        else "  max path error    n/a (a joint path: no task path to follow)",
        f"  max torque ratio  {report.max_torque_ratio:.6f} (1.0 = at the bound; "
        f"bang-bang: min over time of max over all limits = {report.min_bang_bang_ratio:.6f})",
    ]
    if report.max_velocity_ratio is not None:
        lines.append(f"  max velocity ratio {report.max_velocity_ratio:.6f} (largest |qd_i| / v_i)")
    lines += [
        *format_timing(report),
    ]
    from .obstacles.clearance import format_clearance

    clearance = format_clearance(report)
    if clearance:
        lines.append(clearance)
    return "\n".join(lines)


#: default sampling rate of ``solve --trajectory``, Hz
TRAJECTORY_RATE_HZ = 1000.0


def _cmd_solve(args) -> int:
    from .io.trajectory_file import check_trajectory_output, write_trajectory
    from .pipeline import solve

    _grid("--grid-points", args.grid_points)
    rate_hz = TRAJECTORY_RATE_HZ if args.rate is None else args.rate
    if args.trajectory:  # refuse a bad extension, folder or rate before minutes of solving
        check_trajectory_output(args.trajectory, rate_hz)
    elif args.rate is not None:
        raise OptionError("--rate applies only with --trajectory OUT.csv|OUT.npz")
    problem = load_problem(args.problem)
    solution = solve(problem, solver=args.solver, grid_points=args.grid_points)
    print(format_report(solution.report))
    if args.json:
        write_json(args.json, solution.report.to_dict())
        print(f"  wrote             {args.json}")
    if args.trajectory:
        rows = write_trajectory(solution.trajectory, args.trajectory, rate_hz)
        print(f"  wrote             {args.trajectory} ({rows} samples at {rate_hz:g} Hz)")
    return 0


def _cmd_demo(args) -> int:
    from .compare import constant_parts
    from .pipeline import build, solve

    problem = load_problem(examples_dir() / "example1.toml")
    parts = build(problem)
    solution = solve(problem, parts=parts)
    print(format_report(solution.report))
    # independent check: the same joint path with constant limits, ours against toppra
    const = replace(problem, limits_kind="constant")
    const_parts = constant_parts(parts)
    ours = solve(const, parts=const_parts, solver="bobrow")
    theirs = solve(const, parts=const_parts, solver="toppra", grid_points=2000)
    rel = abs(ours.report.duration_s - theirs.report.duration_s) / theirs.report.duration_s
    print(
        f"  check (constant limits +/-T): bobrow {ours.report.duration_s:.6f} s, "
        f"toppra (2000 points) {theirs.report.duration_s:.6f} s, difference {rel * 100:.3f} %"
    )
    _write_outputs(solution, args.out)
    return 0


#: where ``demo`` writes its figures and replay unless told otherwise
DEMO_OUTPUT_DIR = "redundant_toc_output"


def _write_outputs(solution, out_dir) -> None:
    """Simulate, plot and export the HTML replay of a solution into ``out_dir`` (demo)."""
    from pathlib import Path

    from .simulation import simulate_solution
    from .viz.plots import file_prefix, plot_solution
    from .viz.replay import export_html

    simulation = simulate_solution(solution)
    print(format_simulation(simulation))
    out = Path(out_dir)
    files = plot_solution(solution, out, simulation)
    html = export_html(solution, out / f"{file_prefix(solution.parts.problem)}_replay.html")
    print(f"  wrote             {len(files) // 2} figures (PNG and SVG) and the replay into "
          f"{out.resolve()}/")
    print(f"  replay            open {html.resolve().as_uri()} in a browser (plays offline)")


def format_simulation(report) -> str:
    """The human summary of an open-loop and a feedback simulation."""
    gains = report.feedback.gains
    lines = [
        f"  simulation        ABA, {report.method}, from q0 at rest, piecewise at "
        f"{len(report.switch_times_s)} switch time(s)"
        + (f", q0 perturbed by {list(report.initial_offset_rad)} rad"
           if report.initial_offset_rad else ""),
        f"  {'':16s}  {'max joint error':>16s} {'max path deviation':>19s} "
        f"{'final position error':>21s}",
    ]
    for label, run in (("open loop", report.open_loop), ("feedback", report.feedback)):
        lines.append(
            f"    {label:14s}  {run.max_joint_error_rad:12.3e} rad "
            f"{run.max_path_deviation_m:17.3e} m {run.final_position_error_m:19.3e} m"
        )
    lines.append(
        f"  feedback law      tau = tau_plan + M(q)(Kp e + Kd de), omega_n = "
        f"{gains.natural_frequency_rad_s:g} rad/s, zeta = {gains.damping_ratio:g} "
        f"(Kp = {gains.kp:g} 1/s^2, Kd = {gains.kd:g} 1/s); largest correction "
        f"{report.feedback.max_feedback_torque_nm:.2e} N*m"
    )
    return "\n".join(lines)


def _positive(flag: str, value: float, unit: str = "", maximum: Optional[float] = None) -> None:
    """Refuse a non-finite, non-positive or too large option value."""
    if not (math.isfinite(value) and value > 0.0) or (maximum is not None and value > maximum):
        most = f" and at most {maximum:g}{unit}" if maximum is not None else ""
        raise OptionError(f"{flag} must be positive{most}; got {value}{unit}")


def _grid(flag: str, value: Optional[int]) -> None:
    from .io.problem import GRID_POINTS_RANGE

    lo, hi = GRID_POINTS_RANGE
    if value is not None and not lo <= value <= hi:
        raise OptionError(f"{flag} must be in [{lo}, {hi}]; got {value}")


def _solve_for(args):
    from .pipeline import solve

    _grid("--grid-points", args.grid_points)
    problem = load_problem(args.problem)
    return solve(problem, grid_points=args.grid_points)


def _simulation_options(args):
    from .simulation import FeedbackGains, SimulationOptions

    for value in (args.natural_frequency, args.damping):
        if not (math.isfinite(value) and value > 0.0):
            raise OptionError(
                f"--natural-frequency and --damping must be positive and finite; got "
                f"{args.natural_frequency} rad/s and {args.damping}"
            )
    if not (math.isfinite(args.perturb) and abs(args.perturb) <= math.pi):
        raise OptionError(f"--perturb must be within +/-pi rad; got {args.perturb}")
    offset = (args.perturb,) if args.perturb else ()
    return SimulationOptions(
        gains=FeedbackGains(args.natural_frequency, args.damping), initial_offset_rad=offset
    )


def _cmd_simulate(args) -> int:
    from .simulation import simulate_solution

    solution = _solve_for(args)
    report = simulate_solution(solution, _simulation_options(args))
    print(f"{report.name}: {solution.report.path}, t_f = {report.duration_s:.6f} s")
    print(format_simulation(report))
    if args.json:
        write_json(args.json, report.to_dict())
        print(f"  wrote             {args.json}")
    return 0


def _cmd_plot(args) -> int:
    from .simulation import simulate_solution
    from .viz.plots import plot_solution

    solution = _solve_for(args)
    simulation = None if args.no_simulation else simulate_solution(solution)
    files = plot_solution(solution, args.out, simulation)
    print(f"{solution.parts.problem.name}: wrote {len(files)} files into {args.out}")
    for path in files:
        print(f"  {path}")
    return 0


def _cmd_replay(args) -> int:
    import time

    from .viz.replay import ReplayOptions, ReplayServer, export_html

    if not (args.serve or args.html):
        raise OptionError("replay needs --serve (live viewer) or --html FILE (or both)")
    _positive("--fps", args.fps, " fps", maximum=1000.0)
    stop = args.stop_after
    if stop is not None and not (math.isfinite(stop) and stop >= 0.0):
        raise OptionError(f"--stop-after must be a finite number of seconds >= 0; got {stop}")
    if args.port is not None and not 1 <= args.port <= 65535:
        raise OptionError(f"--port must be in [1, 65535]; got {args.port}")
    solution = _solve_for(args)
    options = ReplayOptions(fps=args.fps)
    name = solution.parts.problem.name
    if args.html:
        path = export_html(solution, args.html, options)
        print(f"{name}: wrote {path} (standalone, plays offline: open {path.resolve().as_uri()})")
    if args.serve:
        with ReplayServer(port=args.port) as server:
            info = server.show(solution, options)
            print(f"{name}: meshcat viewer at {server.web_url} (127.0.0.1 only; "
                  f"{info['frames']} frames at {options.fps:g} fps, looping)")
            print("  press Ctrl-C to stop" if args.stop_after is None
                  else f"  stopping after {args.stop_after:g} s", flush=True)
            try:
                deadline = None if args.stop_after is None else time.monotonic() + args.stop_after
                while deadline is None or time.monotonic() < deadline:
                    if server.process.poll() is not None:
                        raise RedundantTocError("the meshcat server exited unexpectedly")
                    time.sleep(0.2)
            except KeyboardInterrupt:
                pass
        print("  viewer stopped")
    return 0


def _cmd_compare(args) -> int:
    from .compare import compare

    _grid("--bobrow-grid", args.bobrow_grid)
    _grid("--toppra-grid", args.toppra_grid)
    if not 1 <= args.repeats <= 1000:
        raise OptionError(f"--repeats must be in [1, 1000]; got {args.repeats}")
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
    paths = sorted(examples_dir().glob("*.toml"))
    width = max((len(p.stem) for p in paths), default=0) + 2
    for path in paths:
        print(f"{path.stem:{width}s}{_description(path)}")
    print(f"\n({len(paths)} examples in {examples_dir()}; solve one with: redundant-toc solve NAME)")
    return 0


def _description(path) -> str:
    """The ``description`` (else ``name``) of a shipped example, for the listing."""
    from .io.problem import tomllib  # tomllib, or tomli before Python 3.11

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return "(unreadable)"
    text = data.get("description") or data.get("name") or ""
    return str(text).replace("\n", " ")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="redundant-toc",
        description="Time-optimal motion of a redundant arm along a Cartesian path.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    # every command takes --quiet (no progress bars), before or after its own arguments
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true",
                        help="no progress bars (they are drawn on a terminal only anyway)")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", parents=[common],
        help="solve the reference example 1, check it against toppra, simulate it, write the "
        "figures and the HTML replay",
    )
    demo.add_argument("--out", metavar="DIR", default=DEMO_OUTPUT_DIR,
                      help="output folder for the figures and the replay "
                      f"(default ./{DEMO_OUTPUT_DIR})")
    demo.set_defaults(run=_cmd_demo)
    solve = sub.add_parser("solve", parents=[common], help="solve a problem file")
    solve.add_argument("problem", help="problem file (TOML) or a shipped example name")
    solve.add_argument("--json", metavar="OUT.json", help="write the summary as JSON")
    solve.add_argument("--solver", choices=SOLVERS, help="override [solver] method")
    solve.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    solve.add_argument("--trajectory", metavar="OUT", help="write the trajectory sampled "
                       "uniformly in time: OUT.csv (columns t,s,sd,sdd,q1..,qd1..,qdd1..,tau1.., "
                       "SI units) or OUT.npz (one array per group, plus joint_names)")
    solve.add_argument("--rate", type=float, metavar="HZ",
                       help=f"samples per second of --trajectory (default {TRAJECTORY_RATE_HZ:g}; "
                       "the last sample is at t_f)")
    solve.set_defaults(run=_cmd_solve)
    comp = sub.add_parser("compare", parents=[common], help="time ours against toppra on the same joint path")
    comp.add_argument("problem", help="problem file (TOML) or a shipped example name")
    comp.add_argument("--json", metavar="OUT.json", help="write the comparison as JSON")
    comp.add_argument("--bobrow-grid", type=int, default=200, help="our grid size (default 200)")
    comp.add_argument("--toppra-grid", type=int, default=2000, help="toppra's grid (default 2000)")
    comp.add_argument("--repeats", type=int, default=5, help="repeats per solver (default 5)")
    comp.set_defaults(run=_cmd_compare)
    sim = sub.add_parser("simulate", parents=[common], help="drive a simulated arm with the planned torques "
                         "(open loop and with feedback) and measure how it follows the plan")
    sim.add_argument("problem", help="problem file (TOML) or a shipped example name")
    sim.add_argument("--json", metavar="OUT.json", help="write the figures as JSON")
    sim.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    sim.add_argument("--natural-frequency", type=float, default=30.0, metavar="RAD_S",
                     help="omega_n of the feedback, rad/s (default 30)")
    sim.add_argument("--damping", type=float, default=1.0, metavar="ZETA",
                     help="damping ratio of the feedback (default 1, critical)")
    sim.add_argument("--perturb", type=float, default=0.0, metavar="RAD",
                     help="start every joint this far from q0, rad (default 0)")
    sim.set_defaults(run=_cmd_simulate)
    plot = sub.add_parser("plot", parents=[common], help="write the strobe, phase plane, joint and torque figures "
                          "(PNG and SVG)")
    plot.add_argument("problem", help="problem file (TOML) or a shipped example name")
    plot.add_argument("--out", metavar="DIR", required=True, help="output folder")
    plot.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    plot.add_argument("--no-simulation", action="store_true",
                      help="skip the simulation and its tracking figure")
    plot.set_defaults(run=_cmd_plot)
    rep = sub.add_parser("replay", parents=[common], help="replay the motion in meshcat: a live viewer on "
                         "127.0.0.1 or a standalone HTML file")
    rep.add_argument("problem", help="problem file (TOML) or a shipped example name")
    rep.add_argument("--serve", action="store_true", help="start a live viewer on 127.0.0.1")
    rep.add_argument("--html", metavar="FILE.html", help="write a standalone HTML replay")
    rep.add_argument("--port", type=int, help="HTTP port of the live viewer (default: from 7000)")
    rep.add_argument("--fps", type=float, default=60.0, help="frames per second (default 60)")
    rep.add_argument("--stop-after", type=float, metavar="SECONDS",
                     help="stop the live viewer after this long (default: at Ctrl-C)")
    rep.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    rep.set_defaults(run=_cmd_replay)
    examples = sub.add_parser("examples", parents=[common], help="list the shipped example problem files")
    examples.set_defaults(run=_cmd_examples)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``redundant-toc``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    set_quiet(getattr(args, "quiet", False))
    try:
        return args.run(args)
    except RedundantTocError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into a reader that closed early (| head)
        sys.stderr.close()
        return 0
    except Exception as exc:  # a bug: still one line, never a traceback
        print(
            f"internal error: {type(exc).__name__}: {exc} (please report it with the problem file)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
