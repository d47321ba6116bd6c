"""The summary of a solved problem, as ``solve`` and ``demo`` print it."""

from __future__ import annotations

from .text import _fmt_rate, _fmt_vec, _text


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
    from ..obstacles.clearance import format_clearance

    clearance = format_clearance(report)
    if clearance:
        lines.append(clearance)
    return "\n".join(lines)


#: default sampling rate of ``solve --trajectory``, Hz
