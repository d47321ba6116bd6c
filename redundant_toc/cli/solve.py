"""``solve`` (and re-timing from a state) and ``stop`` (the fastest stop along the path)."""

from __future__ import annotations

import math
from pathlib import Path

from ..constants import CONTROLLER_RATE_HZ
from ..errors import OptionError
from ..output import write_json
from .outputs import _checked_problem, _file_options, _grid, _outputs, _summary_stream, _wrote
from .summary import format_report
from .text import _fmt_rate, _text


def _cmd_solve(args) -> int:
    from ..io.trajectory_file import check_trajectory_output, write_trajectory

    _grid("--grid-points", args.grid_points)
    rate_hz = CONTROLLER_RATE_HZ if args.rate is None else args.rate
    if args.trajectory:  # refuse a bad extension, folder or rate before minutes of solving
        check_trajectory_output(args.trajectory, rate_hz)
    elif args.rate is not None:
        raise OptionError("--rate applies only with --trajectory OUT.csv|OUT.npz")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True), ("trajectory", "--trajectory", False)]),
        args.package_dir)
    from ..pipeline import solve

    solution = solve(problem, solver=args.solver, grid_points=args.grid_points,
                     from_state=_from_state(args))
    say = _summary_stream(out["json"])
    print(format_report(solution.report), file=say)
    rows = 0
    with _outputs(out):  # both files or neither
        if out["json"] is not None:
            write_json(out["json"], solution.report.to_dict())
        if out["trajectory"] is not None:
            rows = write_trajectory(solution.trajectory, out["trajectory"].given, rate_hz)
    if out["json"] is not None and not out["json"].is_stdout:
        print(_wrote(out["json"]), file=say)
    if out["trajectory"] is not None:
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
    from ..pipeline import solve
    from ..retiming import stop_along_path

    _grid("--grid-points", args.grid_points)
    if not math.isfinite(args.at):
        raise OptionError(f"--at must be a finite time in s; got {args.at}")
    if args.plot is not None and Path(args.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise OptionError(f"--plot writes a figure: give OUT.png, OUT.svg or OUT.pdf; got "
                          f"{_text(args.plot)}")
    problem, out = _checked_problem(args.problem, lambda inputs, _: _file_options(
        args, inputs, [("json", "--json", True), ("plot", "--plot", False)]),
        args.package_dir)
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
    with _outputs(out):  # both files or neither
        if out["json"] is not None:
            write_json(out["json"], stop_dict(solution.report, stop))
        if out["plot"] is not None:
            from ..viz.stop_plot import plot_stop

            plot_stop(stop, out["plot"].given, problem.name, unit)
    if out["json"] is not None and not out["json"].is_stdout:
        print(_wrote(out["json"]), file=say)
    if out["plot"] is not None:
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
