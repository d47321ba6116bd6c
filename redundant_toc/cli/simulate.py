"""``demo``, ``simulate`` and ``plot``: the commands that solve, simulate and write figures."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

from ..errors import OptionError, RedundantTocError
from ..output import OutputTarget, check_output_folder, write_json
from ..resources import examples_dir
from .outputs import (
    _checked_problem,
    _file_options,
    _outputs,
    _solve_for,
    _summary_stream,
    _wrote,
)
from .summary import format_report
from .text import _text, one_line


def _folder_option(option: str, given, simulation: bool, replay: bool = False) -> Callable:
    """The check of a ``--out DIR`` option: the folder, and every file it will get."""

    def check(inputs, problem):
        files = []
        if problem is not None:
            from ..viz.plots import figure_files, file_prefix

            files = figure_files(problem, simulation)
            if replay:
                files.append(f"{file_prefix(problem)}_replay.html")
        return check_output_folder(given, option, inputs, files)

    return check


def _cmd_demo(args) -> int:
    from ..compare import constant_parts

    problem, out = _checked_problem(examples_dir() / "example1.toml",
                                    _folder_option("--out", args.out, True, replay=True))
    from ..pipeline import build, solve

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
    _write_outputs(solution, out)
    return 0


#: where ``demo`` writes its figures and replay unless told otherwise
DEMO_OUTPUT_DIR = "redundant_toc_output"


def _write_outputs(solution, target: OutputTarget) -> None:
    """Simulate, plot and export the HTML replay of a solution into a checked ``--out`` folder
    (demo), all or nothing."""
    from ..output import staged_folder
    from ..simulation import simulate_solution
    from ..viz.plots import file_prefix, plot_solution
    from ..viz.replay import export_html

    simulation = simulate_solution(solution)
    print(format_simulation(simulation))
    out = Path(target.given)
    name = f"{file_prefix(solution.parts.problem)}_replay.html"
    with _outputs(target), staged_folder(out) as stage:
        files = plot_solution(solution, stage, simulation)
        export_html(solution, stage / name)
    html = out / name
    print(f"  wrote             {len(files) // 2} figures (PNG and SVG) and the replay into "
          f"{_text(out.resolve())}/{one_line(target.note())}")
    print(f"  replay            open {_text(html.resolve().as_uri())} in a browser (plays "
          f"offline)")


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
        f"{report.feedback.max_feedback_torque_nm:.2e} N*m (commanded)"
    )
    lines.append("  torque saturation clipped at the bounds at the simulated (q, qd); "
                 "time beyond a bound, largest excess of the command per joint")
    for label, run in (("open loop", report.open_loop), ("feedback", report.feedback)):
        sat = run.saturation
        text = ("n/a (no torque constraint)" if sat is None else
                f"{sat.saturated_time_s:.3f} s ({100.0 * sat.saturated_fraction:.1f} % of t_f), "
                "excess (" + ", ".join(f"{x:.3g}" for x in sat.max_excess_nm) + ") N*m")
        lines.append(f"    {label:14s}  {text}")
    return "\n".join(lines)


#: largest --natural-frequency, rad/s: K_p = omega_n^2 must stay a float, and a faster loop
#: needs steps of 1/omega_n that no simulation budget covers
MAX_NATURAL_FREQUENCY_RAD_S = 1e4
#: largest --damping (zeta)
MAX_DAMPING_RATIO = 1e3
#: range of --rtol: below, round-off stalls the integration; above, the errors it measures are
#: the integrator's
MIN_RTOL, MAX_RTOL = 1e-13, 1e-3


def _simulation_options(args):
    from ..simulation import FeedbackGains, SimulationOptions

    for option, value, top, unit in (
        ("--natural-frequency", args.natural_frequency, MAX_NATURAL_FREQUENCY_RAD_S, " rad/s"),
        ("--damping", args.damping, MAX_DAMPING_RATIO, ""),
    ):
        if not (math.isfinite(value) and 0.0 < value <= top):
            raise OptionError(f"{option} must be positive, finite and at most {top:g}{unit}; "
                              f"got {value:g}")
    if not (math.isfinite(args.perturb) and abs(args.perturb) <= math.pi):
        raise OptionError(f"--perturb must be within +/-pi rad; got {args.perturb}")
    if not (math.isfinite(args.rtol) and MIN_RTOL <= args.rtol <= MAX_RTOL):
        raise OptionError(f"--rtol must be in [{MIN_RTOL:g}, {MAX_RTOL:g}]; got {args.rtol:g}")
    offset = (args.perturb,) if args.perturb else ()
    return SimulationOptions(
        rtol=args.rtol, atol=args.rtol / 10.0,
        gains=FeedbackGains(args.natural_frequency, args.damping), initial_offset_rad=offset
    )


@contextlib.contextmanager
def _options_named(options: dict[str, str]) -> Iterator[None]:
    """Name the command-line options of the parameters a library error advises changing."""
    try:
        yield
    except RedundantTocError as exc:
        named = [options[p] for p in exc.parameters if p in options]
        if not named:
            raise
        raise exc.advised(f"({', '.join(named)})") from None


def _cmd_simulate(args) -> int:
    from ..simulation import simulate_solution

    options = _simulation_options(args)
    solution, out = _solve_for(args, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True)]))
    with _options_named({"natural_frequency_rad_s": "--natural-frequency"}):
        report = simulate_solution(solution, options)
    say = _summary_stream(out["json"])
    print(f"{_text(report.name)}: {solution.report.path}, t_f = {report.duration_s:.6f} s",
          file=say)
    print(format_simulation(report), file=say)
    if out["json"] is not None:
        with _outputs(out):
            write_json(out["json"], report.to_dict())
        if not out["json"].is_stdout:
            print(_wrote(out["json"]), file=say)
    return 0


def _cmd_plot(args) -> int:
    from ..simulation import simulate_solution
    from ..viz.plots import plot_solution

    solution, out = _solve_for(args, _folder_option("--out", args.out, not args.no_simulation))
    # the tracking figure measures the tip against the task path: a joint path has none
    track = not args.no_simulation and solution.parts.task_path is not None
    with _options_named({"max_duration_s": "--no-simulation skips it"}):
        simulation = simulate_solution(solution) if track else None
    with _outputs(out):
        files = plot_solution(solution, args.out, simulation)
    print(f"{_text(solution.parts.problem.name)}: wrote {len(files)} files into "
          f"{_text(args.out)}{one_line(out.note())}")
    for path in files:
        print(f"  {_text(path)}")
    if not track and not args.no_simulation:
        print("  no tracking figure: the path is a joint path, with no task path to track")
    return 0
