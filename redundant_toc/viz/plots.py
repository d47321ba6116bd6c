r"""Figures of a solved problem, as the source shows them [Fig. 4.4-4.9, Ch. 6].

* ``strobe``: the arm drawn at equal time intervals along the path, with the path, the tip's
  trace and any obstacles (circle and centre point);
* ``phase_plane``: the forward (full acceleration) and backward (full deceleration) curves, the
  maximum velocity curve and the switch points, in the (s, sd) plane;
* ``joints``: joint angles and velocities against time;
* ``torques``: each joint's torque against time between its (velocity-dependent) bounds;
* ``tracking`` (when a simulation is given): the end effector's deviation from the planned task
  point, open loop and with feedback.

Every figure is written as PNG and SVG, atomically, with a fixed size in pixels
(``FIGURE_SIZES_IN`` times ``DPI``). matplotlib is imported only here, with the Agg backend.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..errors import RedundantTocError
from ..io.output import write_atomic

#: resolution of the PNG files, dots per inch
DPI = 100

#: figure sizes in inches (width, height); the PNGs are these times DPI pixels
FIGURE_SIZES_IN = {
    "strobe": (8.0, 7.0),
    "phase_plane": (8.0, 8.0),
    "joints": (8.0, 7.0),
    "torques": (8.0, 8.0),
    "tracking": (8.0, 5.0),
}

#: file formats written for every figure
FORMATS = ("png", "svg")

#: arm poses drawn in the strobe (equal time intervals, both ends included)
STROBE_POSES = 13

#: time samples per second for the curves against time
CURVE_RATE_HZ = 500.0

#: marker of a switch point in the phase plane, by kind
_SWITCH_MARKERS = {"crossing": "o", "tangent": "^", "discontinuity": "s", "singular": "D"}

#: s samples of the maximum velocity curve
MVC_SAMPLES = 1500

_JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:gray")


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise RedundantTocError(
            "plots need matplotlib; install it with: pip install 'redundant_toc[plots]' "
            "(or pip install matplotlib)"
        ) from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def file_prefix(problem) -> str:
    """Prefix of the output files of a problem: its file's stem, or its name as a slug."""
    if problem.source is not None:
        return Path(problem.source).stem
    return re.sub(r"[^A-Za-z0-9]+", "_", problem.name).strip("_").lower() or "problem"


def _color(j: int) -> str:
    return _JOINT_COLORS[j % len(_JOINT_COLORS)]


def _switch_lines(ax, switches, label: bool = True) -> None:
    for k, sw in enumerate(switches):
        ax.axvline(sw.t_s, color="0.45", lw=0.9, ls=":",
                   label="switch" if (label and k == 0) else None)


def _figure(plt, name: str, **kw):
    return plt.figure(figsize=FIGURE_SIZES_IN[name], dpi=DPI, layout="constrained", **kw)


def strobe_figure(plt, solution, poses: int = STROBE_POSES):
    """The arm at ``poses`` equal time intervals, the path, the tip trace and the obstacles."""
    parts, traj = solution.parts, solution.trajectory
    robot, path = parts.robot, parts.task_path
    # the plane drawn: the first two task axes (x, y for the planar arm)
    ax_x, ax_y = robot.task_axes[:2] if robot.task_dim >= 2 else (0, 1)
    fig = _figure(plt, "strobe")
    ax = fig.add_subplot()
    times = np.linspace(0.0, traj.duration_s, poses)
    sample = traj.sample(times)
    cmap = plt.get_cmap("viridis")
    for k, q in enumerate(sample.q):
        pts = robot.joint_positions(q)
        color = cmap(k / max(poses - 1, 1))
        ax.plot(pts[:, ax_x], pts[:, ax_y], "-", color=color, lw=2.0, alpha=0.85, zorder=2)
        ax.plot(pts[:-1, ax_x], pts[:-1, ax_y], "o", color=color, ms=4, zorder=3)
    base = robot.joint_positions(sample.q[0])[0]
    ax.plot(base[ax_x], base[ax_y], "s", color="0.2", ms=9, zorder=4, label="base")
    s = np.linspace(0.0, path.length, 400)
    r = path.position(s)
    ax.plot(r[:, 0], r[:, 1], "-", color="crimson", lw=3.0, alpha=0.45, zorder=1,
            label=f"task path ({path.length:g} m)")
    tip = robot.fk_many(traj.resample(200.0).q)
    ax.plot(tip[:, 0], tip[:, 1], "--", color="k", lw=1.0, zorder=4, label="tip trace (plan)")
    ax.plot(*r[0], "o", color="crimson", ms=7, zorder=5, label="start")
    ax.plot(*r[-1], "D", color="crimson", ms=7, zorder=5, label="end")
    clearance = getattr(solution.report, "min_clearance_m", None)
    centre_label = "obstacle centre" + (
        f" (min clearance {clearance:.3f} m)" if clearance is not None else "")
    for k, ob in enumerate(parts.obstacles):
        cx, cy = ob.center
        if ob.radius > 0.0:
            ax.add_patch(plt.Circle((cx, cy), ob.radius, color="0.35", alpha=0.35, zorder=1,
                                    label="obstacle" if k == 0 else None))
        ax.plot(cx, cy, "x", color="k", ms=9, mew=2, zorder=5,
                label=centre_label if k == 0 else None)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, traj.duration_s))
    fig.colorbar(sm, ax=ax, label="time t (s)", shrink=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    dt = traj.duration_s / max(poses - 1, 1)
    ax.set_title(f"{parts.problem.name}: end-effector strobe, arm every {dt:.3f} s "
                 f"(t_f = {traj.duration_s:.4f} s)")
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    return fig


def phase_plane_figure(plt, solution):
    """Forward/backward curves, the MVC and the switch points in the (s, sd) plane.

    Top: the whole plane up to the MVC. Bottom: the same, scaled to the curves (the MVC is
    usually several times higher than the time-optimal profile).
    """
    profile = solution.profile
    name = solution.parts.problem.name
    fig = _figure(plt, "phase_plane")
    axes = fig.subplots(2, 1, sharex=True, height_ratios=(1.0, 1.4))
    plane = getattr(profile, "plane", None)
    t = np.linspace(0.0, profile.duration_s, int(profile.duration_s * CURVE_RATE_HZ) + 2)
    s_t, sd_t, _ = profile.sample(t)
    s_f = float(plane.length) if plane is not None else float(s_t.max())
    curves = list(getattr(profile, "curves", ()))
    top = max([float(sd_t.max())] + [float(c.points()[:, 1].max()) for _, c in curves])
    styles = {"max": ("tab:blue", "full-acceleration curve (forward)"),
              "min": ("tab:red", "full-deceleration curve (backward)"),
              "bridge": ("tab:gray", "bridge across a singular point")}
    mvc_top = top
    for ax in axes:
        if plane is not None:
            s = np.linspace(0.0, s_f, MVC_SAMPLES)
            mvc = plane.mvc(s)
            mvc_top = float(np.max(mvc[np.isfinite(mvc)], initial=top))
            ax.plot(s, mvc, "-", color="k", lw=1.8, label="maximum velocity curve (MVC)")
        seen = set()
        for _, curve in curves:
            color, label = styles.get(curve.accel, ("tab:gray", str(curve.accel)))
            pts = curve.points()
            ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=2.0, alpha=0.8,
                    label=None if curve.accel in seen else label)
            seen.add(curve.accel)
        ax.plot(s_t, sd_t, "--", color="0.1", lw=1.0, label="time-optimal profile ṡ(s)")
        kinds = set()
        for sw in profile.switches:
            kind = getattr(sw.kind, "value", str(sw.kind))
            ax.plot(sw.s_m, sw.sd_m_per_s, _SWITCH_MARKERS.get(kind, "o"), color="gold",
                    mec="k", ms=9, zorder=5, label=None if kind in kinds else f"switch ({kind})")
            kinds.add(kind)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel("path speed ṡ (m/s)")
    axes[0].set_ylim(0.0, 1.05 * mvc_top)
    axes[1].set_ylim(0.0, 1.25 * top)
    axes[1].set_xlim(0.0, s_f)
    many = len(profile.switches) > 1
    for k, sw in enumerate(profile.switches):
        text = (f"{k + 1}: t = {sw.t_s:.4f} s" if many else
                f"s = {sw.s_m:.4f} m, ṡ = {sw.sd_m_per_s:.4f} m/s, t = {sw.t_s:.4f} s")
        below = k % 2 == 0  # alternate below/above so that neighbours do not overlap
        axes[1].annotate(text, (sw.s_m, sw.sd_m_per_s), xytext=(0, -14 if below else 14),
                         textcoords="offset points", fontsize=8, ha="center",
                         va="top" if below else "bottom",
                         bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))
    axes[1].set_xlabel("path position s (m)")
    axes[0].set_title(f"{name}: phase plane ({solution.solver}, {solution.grid_points} grid "
                      f"points, t_f = {profile.duration_s:.4f} s)")
    axes[0].legend(loc="upper right", fontsize=8, framealpha=0.9)
    return fig


def joints_figure(plt, solution):
    """Joint angles and velocities against time."""
    traj = solution.trajectory
    robot = solution.parts.robot
    sample = traj.resample(CURVE_RATE_HZ)
    fig = _figure(plt, "joints")
    axes = fig.subplots(2, 1, sharex=True)
    names = robot.joints.names
    for j in range(robot.nq):
        axes[0].plot(sample.t, sample.q[:, j], color=_color(j), lw=1.6, label=f"{names[j]}")
        axes[1].plot(sample.t, sample.qd[:, j], color=_color(j), lw=1.6, label=f"{names[j]}")
    for ax in axes:
        _switch_lines(ax, traj.switches)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[0].set_ylabel("joint angle q (rad)")
    axes[1].set_ylabel("joint velocity q̇ (rad/s)")
    axes[1].set_xlabel("time t (s)")
    axes[0].set_title(f"{solution.parts.problem.name}: joint angles and velocities "
                      f"(t_f = {traj.duration_s:.4f} s)")
    return fig


def torques_figure(plt, solution):
    """Each joint's torque between its bounds tau_min(q, qd), tau_max(q, qd)."""
    traj = solution.trajectory
    robot = solution.parts.robot
    sample = traj.resample(CURVE_RATE_HZ)
    fig = _figure(plt, "torques")
    axes = np.atleast_1d(fig.subplots(robot.nq, 1, sharex=True))
    for j, ax in enumerate(axes):
        c = _color(j)
        ax.fill_between(sample.t, sample.tau_min[:, j], sample.tau_max[:, j], color=c,
                        alpha=0.12, lw=0)
        ax.plot(sample.t, sample.tau_max[:, j], "--", color="k", lw=1.0,
                label="bounds τ_min(q, q̇), τ_max(q, q̇)" if j == 0 else None)
        ax.plot(sample.t, sample.tau_min[:, j], "--", color="k", lw=1.0)
        ax.plot(sample.t, sample.tau[:, j], "-", color=c, lw=1.8,
                label=f"planned torque τ{j + 1} ({robot.joints.names[j]})")
        _switch_lines(ax, traj.switches, label=j == 0)
        ax.grid(True, alpha=0.3)
        ax.margins(y=0.12)
        ax.set_ylabel(f"τ{j + 1} (N·m)")
    axes[-1].set_xlabel("time t (s)")
    fig.suptitle(f"{solution.parts.problem.name}: joint torques and their bounds\n"
                 f"{solution.parts.limits.describe()}", fontsize=10)
    handles, labels = [], []
    for ax in axes:
        h, l = ax.get_legend_handles_labels()
        handles += h
        labels += l
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8)
    return fig


def tracking_figure(plt, solution, simulation):
    """End-effector deviation from the planned point, open loop and with feedback."""
    fig = _figure(plt, "tracking")
    ax = fig.add_subplot()
    floor = 1e-15  # m: keeps exact zeros visible on the log axis
    for run, color in ((simulation.open_loop, "tab:red"), (simulation.feedback, "tab:blue")):
        label = ("open loop" if run.gains is None else
                 f"feedback (ω_n = {run.gains.natural_frequency_rad_s:g} rad/s, "
                 f"ζ = {run.gains.damping_ratio:g})")
        ax.semilogy(run.t, np.maximum(run.path_deviation_m, floor), color=color, lw=1.4,
                    label=f"{label}: max {run.max_path_deviation_m:.2e} m")
    _switch_lines(ax, solution.trajectory.switches)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("|fk(q_sim(t)) − r(s(t))| (m)")
    offset = getattr(simulation, "initial_offset_rad", ())
    what = f", q0 perturbed by {list(offset)} rad" if len(offset) else ""
    ax.set_title(f"{solution.parts.problem.name}: simulated end effector against the plan "
                 f"(ABA, {simulation.method}){what}", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    return fig


def save_figure(fig, out_dir: Path, stem: str, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write ``fig`` as ``out_dir/stem.<format>`` for each format, atomically."""
    written = []
    for fmt in formats:
        target = Path(out_dir) / f"{stem}.{fmt}"
        write_atomic(target, lambda tmp, fmt=fmt: fig.savefig(tmp, format=fmt, dpi=DPI))
        written.append(target)
    return written


def plot_solution(
    solution,
    out_dir: str | Path,
    simulation=None,
    formats: Sequence[str] = FORMATS,
    prefix: Optional[str] = None,
) -> list[Path]:
    """Write every figure of a solved problem into ``out_dir``.

    Args:
        solution: a :class:`~.pipeline.Solution`.
        out_dir: output folder (created if missing).
        simulation: a :class:`~.simulation.SimulationReport` for the tracking figure, or None.
        formats: file formats, e.g. ("png", "svg").
        prefix: file name prefix (default: the problem file's stem).

    Returns:
        The files written, ``<prefix>_<figure>.<format>``.

    Raises:
        RedundantTocError: matplotlib is not installed.
    """
    plt = _pyplot()
    out_dir = Path(out_dir)
    prefix = prefix or file_prefix(solution.parts.problem)
    makers = [
        ("strobe", lambda: strobe_figure(plt, solution)),
        ("phase_plane", lambda: phase_plane_figure(plt, solution)),
        ("joints", lambda: joints_figure(plt, solution)),
        ("torques", lambda: torques_figure(plt, solution)),
    ]
    if simulation is not None:
        makers.append(("tracking", lambda: tracking_figure(plt, solution, simulation)))
    written: list[Path] = []
    for name, make in makers:
        fig = make()
        try:
            written += save_figure(fig, out_dir, f"{prefix}_{name}", formats)
        finally:
            plt.close(fig)
    return written
