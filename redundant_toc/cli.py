"""Command line: ``redundant-toc demo | solve | stop | compare | simulate | plot | replay |
optimize | examples | inspect``.

Bad input never shows a traceback: a :class:`RedundantTocError` is printed as one line
(``error: ...``) and the process exits with the error's code (2 bad input, 3 infeasible); an
operating-system error on an input or output is bad input too (exit code 2, with the path); any
other exception is an internal error (one line, exit code 4). Every message goes through
:func:`one_line`: control characters and newlines escaped, very long messages cut.

Output options are checked before any work (:mod:`redundant_toc.output`): a target that is
not a regular file, that is an input of the run (the problem file, its URDF), or whose folder
cannot be written is refused with exit code 2 before the problem is solved. ``--json -`` writes
the JSON to standard output (the human summary then goes to standard error). SIGTERM and SIGHUP
are turned into an exception so that temporary files, staged folders and the live viewer's
server are cleaned up; the exit code is then 128 + the signal number.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import math
import os
import re
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path

from . import __version__
from .constants import CONTROLLER_RATE_HZ
from .errors import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    OptionError,
    OutputError,
    RedundantTocError,
)
from .io.problem import SOLVERS, load_problem
from .output import (
    OutputTarget,
    check_distinct,
    check_output_file,
    check_output_folder,
    write_json,
)
from .progress import set_quiet
from .resources import examples_dir
from .search.settings import SPACES


def _fmt_vec(v, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def _fmt_rate(rate_hz: float) -> str:
    return f"{rate_hz / 1e3:g} kHz" if rate_hz >= 1e3 else f"{rate_hz:.4g} Hz"


# ------------------------------------------------------------------ messages and user text
#: longest message printed whole, characters; a longer one keeps its start and its end
MESSAGE_CHARS = 1000
#: longest user value (a name, a path) printed whole in a summary, characters
SHOWN_CHARS = 200

#: characters that would break a line or reach the terminal as controls: C0 and C1 controls,
#: DEL, line and paragraph separators, zero-width and bidirectional controls, and the surrogates
#: that stand for undecodable bytes of a file name
_UNPRINTABLE = re.compile("[\x00-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069"
                          "\ud800-\udfff]")
_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _escape(match: re.Match) -> str:
    ch = match.group()
    code = ord(ch)
    if ch in _ESCAPES:
        return _ESCAPES[ch]
    if 0xDC80 <= code <= 0xDCFF:  # a byte that was not UTF-8 (surrogateescape)
        return f"\\x{code - 0xDC00:02x}"
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def one_line(text, limit: int = MESSAGE_CHARS) -> str:
    """``text`` as one printable line.

    Newlines, carriage returns and tabs become ``\\n``, ``\\r``, ``\\t``; other control
    characters (terminal escape sequences among them), bidirectional controls and undecodable
    bytes become ``\\xNN`` or ``\\uNNNN``. Beyond ``limit`` characters the middle is cut and
    replaced by ``…(N characters cut)…``.
    """
    text = _UNPRINTABLE.sub(_escape, str(text))
    if len(text) > limit:
        tail = limit // 4
        head = limit - tail
        text = f"{text[:head]}…({len(text) - head - tail} characters cut)…{text[-tail:]}"
    return text


def _text(value) -> str:
    """A user value (a problem's name, a path) for a summary line: one line, at most
    :data:`SHOWN_CHARS` characters."""
    text = one_line(value, limit=10 * SHOWN_CHARS)
    if len(text) > SHOWN_CHARS:
        text = f"{text[:SHOWN_CHARS]}…({len(str(value))} characters)"
    return text


def _os_error(exc: OSError) -> str:
    """An operating-system error as a message: what failed, on which path."""
    why = exc.strerror or type(exc).__name__
    if exc.filename is None:
        return why
    name = exc.filename
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    return f"{name}: {why}" + (f" -> {exc.filename2}" if exc.filename2 is not None else "")


# ------------------------------------------------------------------ output options
def _inputs(problem_path: Path, problem=None) -> list[tuple[str, Path | None]]:
    """The run's input files: the problem file and, once it is read, its URDF."""
    found: list[tuple[str, Path | None]] = [("the problem file", problem_path)]
    if problem is not None:
        from .resources import resolve_urdf

        found.append(("the URDF", resolve_urdf(problem.urdf, problem.folder)))
    return found


def _checked_problem(problem_arg, check: Callable):
    """Read a problem file with the run's outputs checked first.

    ``check(inputs, problem)`` checks the output options and returns what it checked; it runs
    before the file is read (``problem`` None: the target against the problem file) and again
    after (against the URDF too, and with the names of the files a folder option will get).

    Returns:
        (problem, what ``check`` returned).

    Raises:
        RedundantTocError: the problem file or an output is refused.
    """
    from .io.problem import resolve_problem_path

    path = resolve_problem_path(problem_arg)
    check(_inputs(path), None)  # a bad output path costs nothing: the file is not even read
    problem = load_problem(path)
    return problem, check(_inputs(path, problem), problem)


def _file_options(args, inputs, options) -> dict[str, OutputTarget | None]:
    """Check the file options ``(attribute, option, stdout allowed)`` that ``args`` sets."""
    targets = {}
    for attr, option, stdout in options:
        given = getattr(args, attr)
        targets[attr] = (None if given is None else
                         check_output_file(given, option, inputs, stdout=stdout))
    check_distinct(list(targets.values()))
    return targets


def _summary_stream(target: OutputTarget | None):
    """Where the human summary goes: standard error when the JSON goes to standard output."""
    return sys.stderr if target is not None and target.is_stdout else sys.stdout


def _wrote(target: OutputTarget, extra: str = "", label: str = "  wrote             ") -> str:
    return f"{label}{_text(target.given)}{extra}{one_line(target.note())}"


def format_timing(report) -> list[str]:
    """Each stage's wall time and the total, as a two-line table (ms)."""
    stages = (("robot", report.load_time_s), ("joint path", report.resolve_time_s),
              ("compiled code", report.compiled_load_time_s),
              ("dynamics+solve", report.solve_time_s), ("check", report.check_time_s),
              ("total", report.total_time_s))
    widths = [max(len(name), 7) + 2 for name, _ in stages]
    head = "".join(f"{name:>{w}}" for (name, _), w in zip(stages, widths))
    values = "".join(f"{1e3 * value:>{w}.1f}" for (_, value), w in zip(stages, widths))
    return [f"  wall time (ms)  {head}", f"                  {values}"]


def format_report(report) -> str:
    """The human summary of a solved problem."""
    third = report.second_order_bound_s is not None
    lines = [
        f"{_text(report.name)}: {report.path}",
        f"  solver            {report.solver}"
        + (" (third order: sequential linear programming, seeded by bobrow)" if third else "")
        + f" on {report.grid_points} grid points"
        + (
            f" (refined from {report.grid_points_requested} to keep the limits)"
            if report.grid_points_requested not in (None, report.grid_points)
            else ""
        ),
        f"  torque limits     {report.torque_limits}",
    ]
    if report.velocity_limits is not None:
        lines.append(f"  velocity limits   {report.velocity_limits}")
    for label, text in (("acceleration", report.acceleration_limits),
                        ("jerk limits", report.jerk_limits),
                        ("torque rate", report.torque_rate_limits)):
        if text is not None:
            lines.append(f"  {label:<17} {text}")
    if report.limits_file is not None:
        lines.append(f"  limits file       {_text(report.limits_file)}; {report.scaling_factors}")
    if report.from_s is not None:
        lines.append(f"  re-timed from     s = {report.from_s:.6f} {report.path_parameter_unit}"
                     f" (the rest of the path, {report.duration_s:.6f} s)")
    if report.start_speed is not None:
        unit = report.path_parameter_unit
        lines.append(f"  boundary speeds   start {report.start_speed:.6g} {unit}/s, end "
                     f"{report.end_speed:.6g} {unit}/s")
    lines.append(f"  duration          {report.duration_s:.6f} s")
    if report.segments is not None:
        how = "stopping at each joint" if report.stop_between else "no stop at the joints"
        lines.append(f"  segments          {len(report.segments)} ({how}):")
        unit = report.path_parameter_unit
        for row in report.segments:
            lines.append(
                f"    {row['segment']:>2} {row['kind']:<9} s = {row['s_start_m']:.4f} .. "
                f"{row['s_end_m']:.4f} {unit}, t = {row['t_start_s']:.6f} .. "
                f"{row['t_end_s']:.6f} s ({row['duration_s']:.6f} s)")
    if third:
        bound = report.second_order_bound_s
        lines.append(f"  second-order bound {bound:.6f} s (bobrow, same velocity, acceleration "
                     f"and torque limits): t_f / bound = {report.duration_s / bound:.5f}")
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
        f"  max torque ratio  {report.max_torque_ratio:.6f} (1.0 = at the bound"
        + (")" if third else f"; bang-bang: min over time of max over all limits = "
           f"{report.min_bang_bang_ratio:.6f})"),
    ]
    if report.max_velocity_ratio is not None:
        lines.append(f"  max velocity ratio {report.max_velocity_ratio:.6f} (largest |qd_i| / v_i)")
    for label, value in (("acceleration", report.max_acceleration_ratio),
                         ("jerk", report.max_jerk_ratio),
                         ("torque rate", report.max_torque_rate_ratio)):
        if value is not None:
            lines.append(f"  max {label} ratio {value:.6f}")
    cc = report.controller_check
    if cc is not None:
        names = {"joint_velocity": "velocity", "joint_acceleration": "acceleration",
                 "joint_jerk": "jerk", "torque": "torque", "torque_rate": "torque rate"}
        seen = ", ".join(f"{names.get(k, k)} {v['max_ratio']:.4f}" for k, v in cc["ratios"].items())
        lines.append(
            f"  controller view   {cc['rows']} rows at {_fmt_rate(cc['rate_hz'])} (t_k = k / rate; "
            f"t_f rounded up to {cc['duration_s']:.6g} s, time scale {cc['time_scale']:.6f}), "
            f"differenced: {seen}")
    lines += [
        *format_timing(report),
    ]
    from .obstacles.clearance import format_clearance

    clearance = format_clearance(report)
    if clearance:
        lines.append(clearance)
    return "\n".join(lines)


#: default sampling rate of ``solve --trajectory``, Hz


def _cmd_solve(args) -> int:
    from .io.trajectory_file import check_trajectory_output, write_trajectory

    _grid("--grid-points", args.grid_points)
    rate_hz = CONTROLLER_RATE_HZ if args.rate is None else args.rate
    if args.trajectory:  # refuse a bad extension, folder or rate before minutes of solving
        check_trajectory_output(args.trajectory, rate_hz)
    elif args.rate is not None:
        raise OptionError("--rate applies only with --trajectory OUT.csv|OUT.npz")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True), ("trajectory", "--trajectory", False)]))
    from .pipeline import solve

    solution = solve(problem, solver=args.solver, grid_points=args.grid_points,
                     from_state=_from_state(args))
    say = _summary_stream(out["json"])
    print(format_report(solution.report), file=say)
    if out["json"] is not None:
        write_json(out["json"].path or "-", solution.report.to_dict())
        if not out["json"].is_stdout:
            print(_wrote(out["json"]), file=say)
    if out["trajectory"] is not None:
        rows = write_trajectory(solution.trajectory, out["trajectory"].given, rate_hz)
        print(_wrote(out["trajectory"], f" ({rows} samples at {rate_hz:g} Hz)"), file=say)
    return 0


def _from_state(args) -> tuple[float, float] | None:
    """``--from-s`` and ``--from-sd`` (both or neither)."""
    if args.from_s is None and args.from_sd is None:
        return None
    if args.from_s is None or args.from_sd is None:
        raise OptionError("--from-s and --from-sd go together: the state (path position s and "
                          "speed sd) to re-time the rest of the path from")
    return args.from_s, args.from_sd


def _cmd_stop(args) -> int:
    from .pipeline import solve
    from .retiming import stop_along_path

    _grid("--grid-points", args.grid_points)
    if not math.isfinite(args.at):
        raise OptionError(f"--at must be a finite time in s; got {args.at}")
    if args.plot is not None and Path(args.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise OptionError(f"--plot writes a figure: give OUT.png, OUT.svg or OUT.pdf; got "
                          f"{_text(args.plot)}")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True), ("plot", "--plot", False)]))
    solution = solve(problem, solver="bobrow", grid_points=args.grid_points)
    result = solution.result
    assert result is not None  # solve always sets it
    if not 0.0 <= args.at <= result.duration_s:
        raise OptionError(f"--at {args.at:g} s is outside the planned motion, [0, "
                          f"{result.duration_s:.6f}] s: a stop is asked for while the arm moves")
    stop = stop_along_path(result, t=args.at)
    unit = solution.report.path_parameter_unit
    say = _summary_stream(out["json"])
    print(format_stop(solution.report, stop, unit), file=say)
    if out["json"] is not None:
        write_json(out["json"].path or "-", stop_dict(solution.report, stop))
        if not out["json"].is_stdout:
            print(_wrote(out["json"]), file=say)
    if out["plot"] is not None:
        from .viz.stop_plot import plot_stop

        plot_stop(stop, out["plot"].given, problem.name, unit)
        print(_wrote(out["plot"]), file=say)
    return 0


def _ratios_text(controller) -> str:
    names = {"joint_velocity": "velocity", "joint_acceleration": "acceleration",
             "joint_jerk": "jerk", "torque": "torque", "torque_rate": "torque rate"}
    return ", ".join(f"{names.get(k, k)} {v:.4f}" for k, v in controller.ratios.items())


def format_stop(report, stop, unit: str = "m") -> str:
    """The human summary of a stop along the path."""
    st = stop.state
    lines = [
        f"{_text(report.name)}: {report.path}",
        f"  planned           {report.duration_s:.6f} s ({report.solver} on "
        f"{report.grid_points} grid points)",
        f"  stop at           t = {st.t_s:.6f} s: s = {st.s_m:.6f} {unit}, sd = "
        f"{st.sd_m_per_s:.6f} {unit}/s",
        f"  stopping time     {stop.stop_time_s:.6f} s (full deceleration along the path)",
        f"  stopping distance {stop.stop_distance_m:.6f} {unit}: at rest at s = "
        f"{stop.s_stop_m:.6f} {unit}",
    ]
    if stop.controller is not None:
        lines.append(f"  limits            max ratio {stop.check.max_ratio():.6f} at "
                     f"{_fmt_rate(stop.controller.rate_hz)}; a controller differencing the "
                     f"stream sees {_ratios_text(stop.controller)}")
    return "\n".join(lines)


def stop_dict(report, stop) -> dict:
    """The JSON of ``redundant-toc stop``."""
    st = stop.state
    out = {
        "name": report.name, "planned_duration_s": report.duration_s,
        "t_s": st.t_s, "s": st.s_m, "sd": st.sd_m_per_s, "sdd": st.sdd_m_per_s2,
        "path_parameter_unit": report.path_parameter_unit,
        "stop_time_s": stop.stop_time_s, "stop_distance": stop.stop_distance_m,
        "s_stop": stop.s_stop_m, "solve_time_s": stop.solve_time_s,
    }
    if stop.controller is not None:
        out["max_ratio"] = stop.check.max_ratio()
        out["controller_check"] = {"rate_hz": stop.controller.rate_hz,
                                   "rows": stop.controller.rows,
                                   "ratios": dict(stop.controller.ratios)}
    return out


#: folder of ``optimize``'s winner problem file and evaluations table when --out is not given
OPTIMIZE_OUTPUT_DIR = "redundant_toc_output"


def _search_options(args) -> dict:
    """The command line's --space, --budget and --seed, checked."""
    from .search.settings import MAX_BUDGET, MAX_SEED

    given = {k: getattr(args, k) for k in ("space", "budget", "seed") if getattr(args, k) is not None}
    if "budget" in given and not 1 <= given["budget"] <= MAX_BUDGET:
        raise OptionError(f"--budget must be in [1, {MAX_BUDGET}]; got {given['budget']}")
    if "seed" in given and not 0 <= given["seed"] <= MAX_SEED:
        raise OptionError(f"--seed must be in [0, {MAX_SEED}]; got {given['seed']}")
    return given


def _optimize_files(problem) -> list[str]:
    stem = Path(problem.source).stem if problem.source is not None else "problem"
    return [f"{stem}_optimized.toml", f"{stem}_evaluations.csv"]


def _cmd_optimize(args) -> int:
    from .search.executors import make_executor
    from .search.settings import SearchSettings

    given = _search_options(args)
    if args.trajectory:  # refuse a bad extension before minutes of searching
        from .io.trajectory_file import check_trajectory_output

        check_trajectory_output(args.trajectory, CONTROLLER_RATE_HZ)

    def check(inputs, problem):
        out = _file_options(args, inputs, [("json", "--json", True),
                                           ("trajectory", "--trajectory", False)])
        if problem is not None:
            names = _optimize_files(problem)
            out["out"] = check_output_folder(args.out, "--out", inputs, names)
            for option in ("json", "trajectory"):
                target = out[option]
                if target is not None and not target.is_stdout and any(
                        Path(target.given).resolve() == (Path(args.out) / n).resolve()
                        for n in names):
                    raise OptionError(
                        f"--{option} {target.given} is a file optimize writes into --out "
                        f"({', '.join(names)}); choose another name")
        return out

    with make_executor(args.workers, args.scheduler) as executor:  # a Dask address: checked now
        problem, out = _checked_problem(args.problem, check)
        from .search.optimize import optimize

        settings = replace(problem.search or SearchSettings(), **given)
        result = optimize(problem, settings, executor)
    from .search.report import (
        evaluations_csv,
        no_winner,
        summary,
        verify_winner,
        winner_toml,
        write_text,
    )

    say = _summary_stream(out["json"])
    folder = Path(out["out"].given)
    toml_name, csv_name = _optimize_files(problem)
    write_text(folder / csv_name, evaluations_csv(result))  # kept even when nothing is feasible
    if result.best is None:
        if out["json"] is not None:
            write_json(out["json"].path or "-", summary(result, None))
        raise no_winner(result)
    verified = verify_winner(result)
    print(format_search(result, verified), file=say)
    write_text(folder / toml_name, winner_toml(result, verified.problem))
    print(f"  wrote             {_text(str(folder / toml_name))} (the winner: redundant-toc "
          f"solve it to reproduce)", file=say)
    print(f"  wrote             {_text(str(folder / csv_name))} ({len(result.evaluations)} "
          f"evaluations)", file=say)
    if out["json"] is not None:
        write_json(out["json"].path or "-", summary(result, verified))
        if not out["json"].is_stdout:
            print(_wrote(out["json"]), file=say)
    if out["trajectory"] is not None:
        from .io.trajectory_file import write_trajectory

        rows = write_trajectory(verified.winner.trajectory, out["trajectory"].given,
                                CONTROLLER_RATE_HZ)
        print(_wrote(out["trajectory"], f" ({rows} samples at {CONTROLLER_RATE_HZ:g} Hz)"),
              file=say)
    return 0


def format_search(result, check) -> str:
    """The human summary of a search and its verified winner."""
    from .search.report import TOPPRA_CHECK_GRID

    space, best = result.space, result.best
    refused = sum(not e.feasible for e in result.evaluations)
    w = check.winner.report
    if check.baseline is not None:
        b = check.baseline.report
        given = f"{b.duration_s:.6f} s ({b.resolution_method} from the given start)"
        gain = f", {100 * (1 - w.duration_s / b.duration_s):.2f} % shorter"
    else:
        given, gain = f"refused ({_text(check.baseline_refusal)})", ""
    which = "the problem as given" if best.given else f"candidate {result.best_index}"
    lines = [
        f"{_text(space.base.name)}: {space.name} search, {space.dim} dimension(s), "
        f"{result.optimizer}, seed {result.settings.seed}",
        f"  evaluated         {len(result.evaluations)} candidates on {result.executor} in "
        f"{result.wall_time_s:.2f} s ({refused} refused"
        + ("" if not refused else ": " + ", ".join(
            f"{n} {name}" for name, n in sorted(result.refusals.items()))) + ")",
        f"  given             {given}",
        *([] if space.base.resolution_method == "pseudoinverse" else [
            "  pseudoinverse     " + (
                f"{check.pseudoinverse.report.duration_s:.6f} s (from the given start)"
                if check.pseudoinverse is not None else
                f"refused ({_text(check.pseudoinverse_refusal)})")]),
        f"  best              {w.duration_s:.6f} s{gain} ({which}; {w.grid_points} grid points, "
        f"{best.duration_s:.6f} s on the search grid of {result.settings.grid_points})",
        f"  initial angles    {_fmt_vec(check.problem.joint_angles)} rad",
        f"  max torque ratio  {w.max_torque_ratio:.6f} (checked at {_fmt_rate(w.check_rate_hz)})",
        f"  check (constant limits +/-T): bobrow {check.constant_ours_s:.6f} s, toppra "
        f"({TOPPRA_CHECK_GRID} points) {check.constant_toppra_s:.6f} s, difference "
        f"{100 * check.toppra_difference:.3f} %",
    ]
    if w.min_clearance_m is not None:
        lines.append(f"  min clearance     {w.min_clearance_m:.4f} m (margin "
                     f"{result.settings.clearance_margin:g} m)")
    if check.simulation is not None:
        sim = check.simulation
        lines.append(f"  simulation        open loop (ABA): max joint error "
                     f"{sim.max_joint_error_rad:.3e} rad, max path deviation "
                     f"{sim.max_path_deviation_m:.3e} m")
    return "\n".join(lines)


def _folder_option(option: str, given, simulation: bool, replay: bool = False) -> Callable:
    """The check of a ``--out DIR`` option: the folder, and every file it will get."""

    def check(inputs, problem):
        files = []
        if problem is not None:
            from .viz.plots import figure_files, file_prefix

            files = figure_files(problem, simulation)
            if replay:
                files.append(f"{file_prefix(problem)}_replay.html")
        return check_output_folder(given, option, inputs, files)

    return check


def _cmd_demo(args) -> int:
    from .compare import constant_parts

    problem, out = _checked_problem(examples_dir() / "example1.toml",
                                    _folder_option("--out", args.out, True, replay=True))
    from .pipeline import build, solve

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
    from .output import staged_folder
    from .simulation import simulate_solution
    from .viz.plots import file_prefix, plot_solution
    from .viz.replay import export_html

    simulation = simulate_solution(solution)
    print(format_simulation(simulation))
    out = Path(target.given)
    name = f"{file_prefix(solution.parts.problem)}_replay.html"
    with staged_folder(out) as stage:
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


def _positive(flag: str, value: float, unit: str = "", maximum: float | None = None) -> None:
    """Refuse a non-finite, non-positive or too large option value."""
    if not (math.isfinite(value) and value > 0.0) or (maximum is not None and value > maximum):
        most = f" and at most {maximum:g}{unit}" if maximum is not None else ""
        raise OptionError(f"{flag} must be positive{most}; got {value}{unit}")


def _grid(flag: str, value: int | None) -> None:
    from .constants import GRID_POINTS_RANGE

    lo, hi = GRID_POINTS_RANGE
    if value is not None and not lo <= value <= hi:
        raise OptionError(f"{flag} must be in [{lo}, {hi}]; got {value}")


def _solve_for(args, check: Callable | None = None):
    """Solve ``args.problem`` once its outputs pass ``check`` (see :func:`_checked_problem`).

    Returns:
        (solution, what ``check`` returned).
    """
    _grid("--grid-points", args.grid_points)
    problem, out = _checked_problem(args.problem, check or (lambda inputs, problem: None))
    from .pipeline import solve

    return solve(problem, grid_points=args.grid_points), out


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
    from .simulation import simulate_solution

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
        write_json(out["json"].path or "-", report.to_dict())
        if not out["json"].is_stdout:
            print(_wrote(out["json"]), file=say)
    return 0


def _cmd_plot(args) -> int:
    from .simulation import simulate_solution
    from .viz.plots import plot_solution

    solution, out = _solve_for(args, _folder_option("--out", args.out, not args.no_simulation))
    # the tracking figure measures the tip against the task path: a joint path has none
    track = not args.no_simulation and solution.parts.task_path is not None
    with _options_named({"max_duration_s": "--no-simulation skips it"}):
        simulation = simulate_solution(solution) if track else None
    files = plot_solution(solution, args.out, simulation)
    print(f"{_text(solution.parts.problem.name)}: wrote {len(files)} files into "
          f"{_text(args.out)}{one_line(out.note())}")
    for path in files:
        print(f"  {_text(path)}")
    if not track and not args.no_simulation:
        print("  no tracking figure: the path is a joint path, with no task path to track")
    return 0


def _cmd_replay(args) -> int:
    import time

    from .viz.replay import ReplayOptions, ReplayServer, export_replay

    if not (args.serve or args.html):
        raise OptionError("replay needs --serve (live viewer) or --html FILE (or both)")
    _positive("--fps", args.fps, " fps", maximum=1000.0)
    stop = args.stop_after
    if stop is not None and not (math.isfinite(stop) and stop >= 0.0):
        raise OptionError(f"--stop-after must be a finite number of seconds >= 0; got {stop}")
    if args.port is not None and not 1 <= args.port <= 65535:
        raise OptionError(f"--port must be in [1, 65535]; got {args.port}")
    def check(inputs, problem):
        files = _file_options(args, inputs, [("html", "--html", False)])
        # the model's meshes and textures are checked before the solve, not after it
        from .resources import resolve_urdf
        from .viz.replay import visual_assets

        if problem is not None:  # the second call, once the problem file is read
            visual_assets(resolve_urdf(problem.urdf, problem.folder), args.foreign_assets)
        return files

    solution, out = _solve_for(args, check)
    options = ReplayOptions(fps=args.fps, foreign_assets=args.foreign_assets)
    name = _text(solution.parts.problem.name)
    if out["html"] is not None:
        path, info = export_replay(solution, out["html"].path, options)
        print(f"{name}: wrote {_text(args.html)} (standalone, {info['html_bytes'] / 1e6:.1f} MB, "
              f"plays offline: open {_text(path.as_uri())}){one_line(out['html'].note())}")
        if info["note"]:  # the frame rate lowered to the cap, meshes drawn as primitives
            print(f"  note: {one_line(info['note'])}")
    if args.serve:
        with ReplayServer(port=args.port) as server:
            info = server.show(solution, options)
            print(f"{name}: meshcat viewer at {server.web_url} (127.0.0.1 only; "
                  f"{info['frames']} frames at {info.get('fps', options.fps):g} fps, looping)")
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
    _grid("--bobrow-grid", args.bobrow_grid)
    _grid("--toppra-grid", args.toppra_grid)
    if not 1 <= args.repeats <= 1000:
        raise OptionError(f"--repeats must be in [1, 1000]; got {args.repeats}")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True)]))
    from .compare import compare

    result = compare(problem, args.bobrow_grid, args.toppra_grid, args.repeats)
    b, t = result["bobrow"], result["toppra"]
    say = _summary_stream(out["json"])
    print(f"{_text(result['name'])}: {result['limits']} (same joint path, same RNEA)", file=say)
    print(f"  {'solver':8s} {'grid':>7s} {'duration (s)':>14s} {'median time (ms)':>17s}",
          file=say)
    for label, r in (("bobrow", b), ("toppra", t)):
        print(
            f"  {label:8s} {r['grid_points']:7d} {r['duration_s']:14.8f} "
            f"{r['solve_time_s'] * 1e3:17.2f}", file=say
        )
    print(
        f"  durations differ by {result['duration_rel_diff'] * 100:.4f} %; "
        f"bobrow takes {result['time_ratio']:.3f} of toppra's time ({b['repeats']} repeats)",
        file=say,
    )
    if out["json"] is not None:
        write_json(out["json"].path or "-", result)
        if not out["json"].is_stdout:
            print(_wrote(out["json"], label="  wrote "), file=say)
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


def _cmd_inspect(args) -> int:
    from .inspection import format_inspection, inspect_target, parse_angles

    q = None if args.q is None else parse_angles(args.q)
    figures = inspect_target(args.target, q)
    print(format_inspection(figures))
    if args.json:
        write_json(args.json, figures.to_dict())
        print(f"  wrote             {args.json}")
    return 0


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
    common.add_argument("--debug", action="store_true",
                        help="on an internal error (exit 4), print its traceback after the "
                             "one-line message")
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
                       help=f"samples per second of --trajectory (default {CONTROLLER_RATE_HZ:g}; "
                       "the last sample is at t_f)")
    solve.add_argument("--from-s", type=float, metavar="S",
                       help="re-time the rest of the path from this path position (with "
                       "--from-sd): the time-optimal motion from that state to the end")
    solve.add_argument("--from-sd", type=float, metavar="SD",
                       help="the path speed at --from-s (path units per second)")
    solve.set_defaults(run=_cmd_solve)
    stop = sub.add_parser("stop", parents=[common], help="the fastest stop along the path from "
                          "the state of the planned motion at a time (a controlled stop that "
                          "keeps to the path)")
    stop.add_argument("problem", help="problem file (TOML) or a shipped example name")
    stop.add_argument("--at", type=float, required=True, metavar="T",
                      help="time on the planned motion at which the stop begins, s")
    stop.add_argument("--json", metavar="OUT.json", help="write the stop as JSON")
    stop.add_argument("--plot", metavar="OUT.png", help="write the braking curve in the phase "
                      "plane beside the planned profile (.png, .svg or .pdf)")
    stop.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    stop.set_defaults(run=_cmd_stop)
    comp = sub.add_parser("compare", parents=[common], help="time ours against toppra on the same joint path")
    comp.add_argument("problem", help="problem file (TOML) or a shipped example name")
    comp.add_argument("--json", metavar="OUT.json", help="write the comparison as JSON")
    comp.add_argument("--bobrow-grid", type=int, default=200, help="our grid size (default 200)")
    comp.add_argument("--toppra-grid", type=int, default=2000, help="toppra's grid (default 2000)")
    comp.add_argument("--repeats", type=int, default=5, help="repeats per solver (default 5)")
    comp.set_defaults(run=_cmd_compare)
    sim = sub.add_parser("simulate", parents=[common], help="drive a simulated arm with the planned torques "
                         "(open loop and with feedback, clipped at the torque limits) and "
                         "measure how it follows the plan; motions up to 120 s")
    sim.add_argument("problem", help="problem file (TOML) or a shipped example name")
    sim.add_argument("--json", metavar="OUT.json", help="write the measured numbers (errors, "
                     "torque saturation) as JSON")
    sim.add_argument("--grid-points", type=int, help="override [solver] grid_points")
    sim.add_argument("--natural-frequency", type=float, default=30.0, metavar="RAD_S",
                     help="omega_n of the feedback, rad/s (default 30)")
    sim.add_argument("--damping", type=float, default=1.0, metavar="ZETA",
                     help="damping ratio of the feedback (default 1, critical)")
    sim.add_argument("--perturb", type=float, default=0.0, metavar="RAD",
                     help="start every joint this far from q0, rad (default 0)")
    sim.set_defaults(run=_cmd_simulate)
    plot = sub.add_parser("plot", parents=[common],
                          help="write the strobe, phase plane, joint, torque and rate figures "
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
    rep.add_argument("--foreign-assets", choices=("refuse", "primitive"), default="refuse",
                     help="a visual mesh or texture outside the model's own folder or package: "
                     "refuse the replay (default) or draw that link's primitive geometry instead")
    rep.set_defaults(run=_cmd_replay)
    opt = sub.add_parser("optimize", parents=[common], help="search the redundancy resolution "
                         "for the shortest time-optimal motion")
    opt.add_argument("problem", help="problem file (TOML) or a shipped example name")
    opt.add_argument("--space", choices=SPACES,
                     help="override search.space (default: the file's, else null_space)")
    opt.add_argument("--budget", type=int, metavar="N", help="candidates to evaluate at most "
                     "(override search.budget, default 200)")
    opt.add_argument("--seed", type=int, help="the optimizer's seed (override search.seed)")
    where = opt.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="K", help="evaluate on K local processes "
                       "(default 1: in this process)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="evaluate on a Dask cluster through its scheduler")
    opt.add_argument("--json", metavar="OUT.json", help="write the search and its winner as JSON")
    opt.add_argument("--out", metavar="DIR", default=OPTIMIZE_OUTPUT_DIR,
                     help="folder of the winner's problem file and the evaluations table "
                     f"(default ./{OPTIMIZE_OUTPUT_DIR})")
    opt.add_argument("--trajectory", metavar="OUT", help="write the winner's trajectory "
                     "(.csv or .npz) at 1 kHz")
    opt.set_defaults(run=_cmd_optimize)

    examples = sub.add_parser("examples", parents=[common], help="list the shipped example problem files")
    examples.set_defaults(run=_cmd_examples)
    insp = sub.add_parser("inspect", parents=[common], help="print an arm's joints, links, "
                          "reach, fk(q) and sigma_min(J), and a problem's path ends and whether "
                          "they are in reach")
    insp.add_argument("target", metavar="ROBOT_OR_PROBLEM", help="shipped model name, URDF "
                      "path, shipped example name or problem file (a name that is both: the "
                      "example)")
    insp.add_argument("--q", nargs="+", metavar="RAD", help="joint angles in rad, one per joint, "
                      "space- or comma-separated (default: the problem's initial angles, or the "
                      "zero configuration)")
    insp.add_argument("--json", metavar="OUT.json", help="write the figures as JSON")
    insp.set_defaults(run=_cmd_inspect)
    return parser


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived; raised in the main thread so that every cleanup runs.

    Args:
        signum: the signal number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def _signals_as_exceptions():
    """Turn SIGTERM and SIGHUP into :class:`Terminated` while a command runs (main thread
    only; a signal ignored from the start, as under ``nohup``, stays ignored). SIGINT is
    Python's KeyboardInterrupt already."""
    installed = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is not None and signal.getsignal(sig) is not signal.SIG_IGN:
                installed[sig] = signal.signal(sig, _raise_terminated)
    try:
        yield
    finally:
        for sig, handler in installed.items():
            signal.signal(sig, handler)


def _error(text: str) -> None:
    """Print ``text`` as one line on standard error (see :func:`one_line`)."""
    with contextlib.suppress(OSError, ValueError):
        print(one_line(text), file=sys.stderr, flush=True)


def _drop_stdout() -> None:
    """Point standard output at /dev/null, so that what it could not take is not retried (with
    a second message) when the interpreter flushes it at exit."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _flush_stdout() -> None:
    """Flush standard output.

    Raises:
        OutputError: it cannot take the output (a full disk, a closed descriptor).
    """
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except (OSError, ValueError) as exc:
        _drop_stdout()
        why = getattr(exc, "strerror", None) or exc
        raise OutputError(f"cannot write to standard output: {why}") from None


class _CheckedStdout:
    """Standard output whose write errors (a full disk, an I/O error) are
    :class:`OutputError`s; a reader that closed early (``| head``) stays a BrokenPipeError."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def _call(self, method: str, *args):
        try:
            return getattr(self._stream, method)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            _drop_stdout()
            raise OutputError(f"cannot write to standard output: {exc.strerror or exc}") from None

    def write(self, text: str) -> int:
        return self._call("write", text)

    def flush(self) -> None:
        self._call("flush")

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


@contextlib.contextmanager
def _checked_stdout():
    """Run with :class:`_CheckedStdout` as ``sys.stdout``."""
    stream = sys.stdout
    sys.stdout = _CheckedStdout(stream)
    try:
        yield
    finally:
        sys.stdout = stream


def _run(args) -> int:
    """Run a parsed command; every failure is one line on standard error and an exit code."""
    try:
        code = args.run(args)
        _flush_stdout()
        return code
    except RedundantTocError as exc:
        _error(f"error: {exc}")
        code = exc.exit_code
    except KeyboardInterrupt:
        _error("interrupted")
        code = 130
    except Terminated as exc:
        _error(f"terminated ({signal.Signals(exc.signum).name})")
        code = 128 + exc.signum
    except BrokenPipeError:  # output piped into a reader that closed early (| head)
        sys.stderr.close()
        return 0
    except OSError as exc:  # an input or output the operating system refuses: bad input
        _error(f"error: {_os_error(exc)}")
        code = EXIT_BAD_INPUT
    except Exception as exc:  # a bug: one line, and the traceback only when asked (--debug)
        _error(f"internal error: {type(exc).__name__}: {exc} (please report it with the "
               f"problem file{'' if getattr(args, 'debug', False) else ' and the output of --debug'})")
        if getattr(args, "debug", False):
            import traceback

            with contextlib.suppress(OSError, ValueError):
                traceback.print_exception(exc, file=sys.stderr)
        code = EXIT_INTERNAL
    with contextlib.suppress(OSError, ValueError, OutputError):
        sys.stdout.flush()
        return code
    _drop_stdout()
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``redundant-toc``; returns the exit code.

    Exit codes: 0 done, 2 bad input (an OS error on an input or output among them), 3
    infeasible, 4 internal error, 130 interrupted (Ctrl-C), 128 + n after signal n (SIGTERM,
    SIGHUP).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    set_quiet(getattr(args, "quiet", False))
    with _signals_as_exceptions(), _checked_stdout():
        code = _run(args)
    # the command is done and its outputs are closed: spare the interpreter's exit a garbage
    # collection over the objects of the imported libraries
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(main())
