r"""Figures of a solved problem, as the source shows them [Fig. 4.4-4.9, Ch. 6].

* ``strobe``: the arm drawn at equal time intervals along the path, with the path, the tip's
  trace and any obstacles (circle and centre point); a spatial arm (a task in three axes, or an
  arm that leaves its task plane) as its joint origins in a 3-D view and in the x-y (top) and
  x-z (side) projections;
* ``phase_plane``: the forward (full acceleration) and backward (full deceleration) curves, the
  maximum velocity curve, the velocity-limit curve (with velocity limits) and the switch points,
  in the (s, sd) plane, with zooms on the switch points;
* ``joints``: joint angles and velocities against time, with the velocity limits (if any);
* ``torques``: each joint's torque against time between its (velocity-dependent) bounds;
* ``rates``: joint accelerations against time with their limits (if any), and on a third-order
  (jerk-limited) profile the joint jerks and torque rates with theirs; a bang-bang profile has
  neither (they are unbounded at its switches), which the figure says;
* ``tracking`` (when a simulation is given): the end effector's deviation from the planned task
  point, open loop and with feedback, and the feedback run's commanded and applied torques
  against the torque bounds at the simulated state.

Every figure is written as PNG and SVG, atomically, with a fixed size in pixels
(``FIGURE_SIZES_IN`` times ``DPI``). matplotlib is imported only here, with the Agg backend.

A figure draws a :class:`Motion`: a pipeline ``Solution``, a ``TimeOptimalResult`` or a bare
``Trajectory`` (:func:`motion_of`), with a task path or none (a joint path: the tip's own path is
drawn, s is in rad). Arms of more than :data:`SINGLE_COLUMN_JOINTS` joints get their per-joint
panels in columns and one legend below them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from ..constraints.base import of_type
from ..constraints.joint_limits import JointAccelerationLimits, JointVelocityLimits
from ..constraints.third_order import JointJerkLimits, TorqueRateLimits
from ..constraints.torque import TorqueLimits
from ..errors import RedundantTocError
from ..output import staged_folder, write_atomic
from ..timing.phase_plane import VLC_CAP
from ..timing.toppra_adapter import ToppraResult  # toppra itself is imported on use only

#: resolution of the PNG files, dots per inch
DPI = 100

#: figure sizes in inches (width, height); the PNGs are these times DPI pixels
FIGURE_SIZES_IN = {
    "strobe": (8.0, 7.0),
    "phase_plane": (8.0, 8.0),
    "joints": (8.0, 7.0),
    "torques": (8.0, 8.0),
    "rates": (8.0, 8.0),
    "tracking": (8.0, 9.0),
}

#: file formats written for every figure
FORMATS = ("png", "svg")

#: arm poses drawn in the strobe (equal time intervals, both ends included)
STROBE_POSES = 13

#: time samples per second for the curves against time
CURVE_RATE_HZ = 500.0

#: marker of a switch point in the phase plane, by kind
_SWITCH_MARKERS = {"crossing": "o", "tangent": "^", "discontinuity": "s", "singular": "D",
                   "velocity_limit": "v", "velocity_limit_exit": "P"}

#: s samples of the maximum velocity curve
MVC_SAMPLES = 1500

#: time samples of the profile in the phase plane, at least (fine enough for the zooms)
PROFILE_SAMPLES = 4000

#: half-width in s of a phase-plane zoom around a switch point, fraction of the path length
ZOOM_HALF_WIDTH = 0.06

#: most zoom panels under the phase plane (nearby switch points share one)
MAX_ZOOMS = 4

#: one colour per joint (matplotlib's ten qualitative colours; joint 11 repeats joint 1's,
#: dashed)
_JOINT_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown",
                 "tab:pink", "tab:gray", "tab:olive", "tab:cyan")

#: arms with more joints than this get their per-joint panels in columns, one legend below
SINGLE_COLUMN_JOINTS = 4

#: joint origins closer than this to the plane of the task axes (their spread along its normal)
#: count as in the plane: such an arm is drawn and replayed as a planar one, m
PLANAR_TOLERANCE_M = 1e-6

#: time samples (equal intervals, ends included) at which the arm's joint origins are tested for
#: the plane and, in the replay, its geometry framed
SWEEP_SAMPLES = 25


@dataclass(frozen=True)
class Motion:
    """What a figure or a replay shows: an arm's trajectory, with its task path if it has one.

    Attributes:
        name: shown in titles and in the replay's caption.
        robot: the arm (:class:`~redundant_toc.model.robot.RobotModel`).
        trajectory: the motion (:class:`~redundant_toc.trajectory.Trajectory`); None only for a
            stand-in that draws the phase plane alone.
        task_path: r(s) in the task axes (m), or None on a joint path (the tip's own path is
            drawn instead).
        obstacles: obstacles in the task plane (centres in the task axes, m).
        profile: the timing s(t): the phase-plane solution (with its curves and plane) or
            toppra's.
        solver: "bobrow" or "toppra", or None when not known (a bare trajectory).
        grid_points: the grid the profile was solved on, or None when not known.
        s_unit: unit of the path parameter s: "m" on a task path, "rad" on a joint path.
        path_text: one line on the path, for titles and the caption.
        min_clearance_m: the smallest obstacle clearance of the plan, m, or None.
    """

    name: str
    robot: Any
    trajectory: Any
    task_path: Any = None
    obstacles: tuple = ()
    profile: Any = None
    solver: str | None = None
    grid_points: int | None = None
    s_unit: str = "m"
    path_text: str = ""
    min_clearance_m: float | None = None


def _first(*values):
    """The first of ``values`` that is not None (or None)."""
    return next((v for v in values if v is not None), None)


def _joint_path_text(path) -> str:
    waypoints = getattr(path, "waypoints", None)
    if waypoints is not None:
        return (f"joint-space spline through {len(waypoints)} waypoints, s in rad, length "
                f"{path.length:.4f}")
    return f"joint path of {path.dof} joints, length {path.length:.4f}"


def motion_of(subject, task_path=None, name: str | None = None) -> Motion:
    """The :class:`Motion` of a solved problem, a time-optimal result or a trajectory.

    Args:
        subject: a pipeline ``Solution`` (or anything with its ``parts`` and ``result``), a
            ``TimeOptimalResult`` (anything with a ``trajectory``), a ``Trajectory``, or a
            Motion.
        task_path: the task path r(s) the trajectory follows (m; s in m), when ``subject`` does
            not carry one; None on a joint path.
        name: the title (default: the problem's name, or the robot's).

    Raises:
        RedundantTocError: ``subject`` is none of these.
    """
    from ..trajectory import Trajectory

    if isinstance(subject, Motion):
        motion = subject
    elif getattr(subject, "parts", None) is not None:  # a Solution of the pipeline
        parts, result = subject.parts, getattr(subject, "result", None)
        trajectory = getattr(result, "trajectory", None)
        report = getattr(subject, "report", None)
        path = parts.task_path
        joint_path = _first(getattr(parts, "joint_path", None), getattr(trajectory, "path", None))
        motion = Motion(
            name=parts.problem.name, robot=parts.robot, trajectory=trajectory, task_path=path,
            obstacles=tuple(getattr(parts, "obstacles", ())),
            profile=_first(getattr(result, "profile", None), getattr(trajectory, "profile", None)),
            solver=getattr(result, "solver", None),
            grid_points=getattr(result, "grid_points", None),
            s_unit=_first(getattr(report, "path_parameter_unit", None),
                          "m" if path is not None else "rad"),
            path_text=(path.describe() if path is not None
                       else "" if joint_path is None else _joint_path_text(joint_path)),
            min_clearance_m=getattr(report, "min_clearance_m", None),
        )
    elif isinstance(getattr(subject, "trajectory", None), Trajectory):  # a TimeOptimalResult
        traj = subject.trajectory
        motion = Motion(name=traj.robot.name, robot=traj.robot, trajectory=traj,
                        profile=_first(getattr(subject, "profile", None), traj.profile),
                        solver=getattr(subject, "solver", None),
                        grid_points=getattr(subject, "grid_points", None), s_unit="rad",
                        path_text=_joint_path_text(traj.path))
    elif isinstance(subject, Trajectory):
        motion = Motion(name=subject.robot.name, robot=subject.robot, trajectory=subject,
                        profile=subject.profile, s_unit="rad",
                        path_text=_joint_path_text(subject.path))
    else:
        raise RedundantTocError(
            f"a figure or a replay draws a Solution, a TimeOptimalResult, a Trajectory or a "
            f"Motion; got {type(subject).__name__}"
        )
    changes: dict[str, Any] = {}
    if task_path is not None:
        changes.update(task_path=task_path, s_unit="m", path_text=task_path.describe())
    if name is not None:
        changes["name"] = name
    return dataclasses.replace(motion, **changes) if changes else motion


def tip_points(robot, q: np.ndarray) -> np.ndarray:
    """World positions (K, 3) of the tip frame at the configurations q (K, n), m."""
    return np.array([robot.joint_positions(qk)[-1] for qk in np.atleast_2d(q)])


def path_points(motion: Motion, s: np.ndarray) -> np.ndarray:
    """World points (K, 3) of the path drawn at s (K,): the task path's coordinates on the task
    axes, the tip's own (along the joint path) on the other axes, m; on a joint path, the tip's
    path itself."""
    points = tip_points(motion.robot, motion.trajectory.path.q(s))
    if motion.task_path is not None:
        r = np.atleast_2d(np.asarray(motion.task_path.position(s), dtype=float))
        axes = list(motion.robot.task_axes)[: min(r.shape[1], 3)]
        points[:, axes] = r[:, : len(axes)]
    return points


def plane_normal(robot, points: np.ndarray) -> np.ndarray | None:
    """The unit normal a1 x a2 of a planar task's plane, if every point (N, 3), m, is in it
    (to :data:`PLANAR_TOLERANCE_M`); else None (a spatial task, or an arm that leaves the
    plane)."""
    if len(robot.task_axes) != 2:
        return None
    a1, a2 = robot.task_axes
    normal = np.cross(np.eye(3)[a1], np.eye(3)[a2])
    off = points @ normal
    return normal if float(np.ptp(off)) <= PLANAR_TOLERANCE_M else None


def swept_joint_points(motion: Motion, samples: int = SWEEP_SAMPLES) -> np.ndarray:
    """Joint origins and tip (samples * (n + 1), 3) at ``samples`` equal time intervals, m."""
    traj = motion.trajectory
    qs = traj.sample(np.linspace(0.0, traj.duration_s, samples)).q
    return np.vstack([motion.robot.joint_positions(q) for q in qs])


def is_planar(motion: Motion) -> bool:
    """Whether the arm stays in the plane of its two task axes over the whole motion."""
    s = np.linspace(0.0, motion.trajectory.path.length, 50)
    points = np.vstack([swept_joint_points(motion), path_points(motion, s)])
    return plane_normal(motion.robot, points) is not None


def _linestyle(j: int) -> str:
    return "-" if j < len(_JOINT_COLORS) else "--"


def _joint_axes(fig, n: int, top: bool = False, top_ratio: float = 1.6):
    """One axes per joint (n), stacked, or in columns for more than
    :data:`SINGLE_COLUMN_JOINTS`, sharing x; with ``top``, a panel across the columns above.

    Returns:
        (top axes or None, the n joint axes in joint order row by row, the lowest axes of
        each column: those that carry the time labels).
    """
    cols = 1 if n <= SINGLE_COLUMN_JOINTS else (2 if n <= 8 else 3)
    rows = -(-n // cols)
    grid = fig.add_gridspec(rows + int(top), cols,
                            height_ratios=(top_ratio,) * int(top) + (1.0,) * rows)
    head = fig.add_subplot(grid[0, :]) if top else None
    axes: list[Any] = []
    for j in range(n):
        ax = fig.add_subplot(grid[int(top) + j // cols, j % cols],
                             sharex=axes[0] if axes else head)
        axes.append(ax)
    bottoms = [ax for j, ax in enumerate(axes) if j + cols >= n]
    for ax in axes:  # time labels on the lowest panel of each column only
        if ax not in bottoms:
            ax.tick_params(labelbottom=False)
    if head is not None and axes:
        head.tick_params(labelbottom=False)
    return head, axes, bottoms


def _pyplot():
    """matplotlib's pyplot with the Agg backend: the figures are files, whatever backend the
    environment names (``MPLBACKEND``, which matplotlib checks when it is imported: a bad one
    would fail the import)."""
    given = os.environ.pop("MPLBACKEND", None)
    try:
        import matplotlib
    except ImportError:
        raise RedundantTocError(
            "plots need matplotlib; install it with: pip install 'redundant_toc[plots]' "
            "(or pip install matplotlib)"
        ) from None
    finally:
        if given is not None:
            os.environ["MPLBACKEND"] = given
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


@contextlib.contextmanager
def figure_style(plt) -> Iterator[None]:
    """Draw (and save) the package's figures with matplotlib's default settings: a
    ``matplotlibrc`` in the working folder or the user's (``text.usetex: True``, which needs a
    LaTeX installation, other fonts or sizes) does not reach them, and the caller's settings
    are back afterwards."""
    with plt.style.context("default"), plt.rc_context({"text.usetex": False}):
        yield


def file_prefix(problem) -> str:
    """Prefix of the output files of a problem: its file's stem, or its name as a slug."""
    if problem.source is not None:
        return Path(problem.source).stem
    return _slug(problem.name)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower() or "problem"


def _color(j: int) -> str:
    return _JOINT_COLORS[j % len(_JOINT_COLORS)]


def _switch_lines(ax, switches, label: bool = True) -> None:
    for k, sw in enumerate(switches):
        ax.axvline(sw.t_s, color="0.45", lw=0.9, ls=":",
                   label="switch" if (label and k == 0) else None)


def _figure(plt, name: str, **kw):
    return plt.figure(figsize=FIGURE_SIZES_IN[name], dpi=DPI, layout="constrained", **kw)


def strobe_figure(plt, solution, poses: int = STROBE_POSES):
    """The arm at ``poses`` equal time intervals, the path, the tip trace and the obstacles.

    A planar arm is drawn in its task plane; a spatial one (:func:`is_planar` false) by
    :func:`spatial_strobe_figure`. On a joint path (no task path) the tip's trace is the path.
    """
    motion = motion_of(solution)
    if not is_planar(motion):
        return spatial_strobe_figure(plt, motion, poses)
    traj, robot, path = motion.trajectory, motion.robot, motion.task_path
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
    if path is not None:
        s = np.linspace(0.0, path.length, 400)
        r = path.position(s)
        ax.plot(r[:, 0], r[:, 1], "-", color="crimson", lw=3.0, alpha=0.45, zorder=1,
                label=f"task path ({path.length:g} m)")
        trace_label = "tip trace (plan)"
    else:
        r = path_points(motion, np.array([0.0, traj.path.length]))[:, [ax_x, ax_y]]
        trace_label = "tip trace (joint path, no task path)"
    tip = robot.fk_many(traj.resample(200.0).q)
    ax.plot(tip[:, 0], tip[:, 1], "--", color="k", lw=1.0, zorder=4, label=trace_label)
    ax.plot(*r[0], "o", color="crimson", ms=7, zorder=5, label="start")
    ax.plot(*r[-1], "D", color="crimson", ms=7, zorder=5, label="end")
    clearance = motion.min_clearance_m
    centre_label = "obstacle centre" + (
        f" (min clearance {clearance:.3f} m)" if clearance is not None else "")
    for k, ob in enumerate(motion.obstacles):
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
    ax.set_xlabel(f"{'xyz'[ax_x]} (m)")
    ax.set_ylabel(f"{'xyz'[ax_y]} (m)")
    dt = traj.duration_s / max(poses - 1, 1)
    ax.set_title(f"{motion.name}: end-effector strobe, arm every {dt:.3f} s "
                 f"(t_f = {traj.duration_s:.4f} s)")
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    return fig


#: the 3-D panel of the spatial strobe: elevation and azimuth of the view, deg
#: (matplotlib's ``view_init``; azimuth -60 looks from -y and +x, as the replay's camera)
STROBE_VIEW_DEG = (22.0, -60.0)


def _skeleton(robot, q: np.ndarray) -> np.ndarray:
    """The arm as a polyline (n + 2, 3) in m: the world origin (its fixed base), every joint
    origin, then the tip frame."""
    pts = robot.joint_positions(q)
    return np.vstack([np.zeros((1, 3)), pts]) if np.linalg.norm(pts[0]) > 1e-9 else pts


def spatial_strobe_figure(plt, solution, poses: int = STROBE_POSES):
    """A spatial arm at ``poses`` equal time intervals: its joint origins (as a polyline from
    the base to the tip), the path and the tip trace, in a 3-D view (left) and in the x-y (top)
    and x-z (side) projections (right), coloured by time.

    The path is the task path (its coordinates on the task axes, the tip's on the others:
    :func:`path_points`), or on a joint path the tip's trace alone. Obstacles, which live in the
    task plane, are drawn in the projection onto that plane, if it is one of the two.
    """
    from matplotlib import colors as mcolors

    motion = motion_of(solution)
    traj, robot = motion.trajectory, motion.robot
    fig = _figure(plt, "strobe")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.45, 1.0))
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    top, side = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    views = ((top, (0, 1), "top view (x-y)"), (side, (0, 2), "side view (x-z)"))
    cmap = plt.get_cmap("viridis")
    sample = traj.sample(np.linspace(0.0, traj.duration_s, poses))
    arms = [_skeleton(robot, q) for q in sample.q]
    tip = tip_points(robot, traj.resample(200.0).q)
    s = np.linspace(0.0, traj.path.length, 400)
    path = path_points(motion, s) if motion.task_path is not None else None
    ends = path_points(motion, np.array([0.0, traj.path.length]))

    def draw(ax, cols, legend: bool) -> None:
        for k, pts in enumerate(arms):
            color = cmap(k / max(poses - 1, 1))
            ax.plot(*pts[:, cols].T, "-", color=color, lw=1.8, alpha=0.85, zorder=2)
            ax.plot(*pts[:-1, cols].T, "o", color=color, ms=3, zorder=3)
        ax.plot(*arms[0][0, cols], "s", color="0.2", ms=8, zorder=4,
                label="base" if legend else None)
        if path is not None:
            ax.plot(*path[:, cols].T, "-", color="crimson", lw=3.5, alpha=0.55, zorder=4,
                    label=f"task path ({motion.task_path.length:g} m)" if legend else None)
        ax.plot(*tip[:, cols].T, "--", color="k", lw=1.0, zorder=4,
                label=("tip trace (plan)" if path is not None else
                       "tip trace (joint path, no task path)") if legend else None)
        ax.plot(*ends[0, cols], "o", color="crimson", ms=6, zorder=5,
                label="start" if legend else None)
        ax.plot(*ends[1, cols], "D", color="crimson", ms=6, zorder=5,
                label="end" if legend else None)

    draw(ax3, [0, 1, 2], legend=True)
    every = np.vstack(arms + [tip] + ([] if path is None else [path]))
    centre = 0.5 * (every.min(axis=0) + every.max(axis=0))
    half = 0.5 * float(np.max(np.ptp(every, axis=0))) * 1.05 + 0.02
    ax3.set_xlim(centre[0] - half, centre[0] + half)
    ax3.set_ylim(centre[1] - half, centre[1] + half)
    ax3.set_zlim(centre[2] - half, centre[2] + half)
    ax3.set_box_aspect((1.0, 1.0, 1.0), zoom=0.92)
    ax3.view_init(*STROBE_VIEW_DEG)
    for axis, label in zip((ax3.xaxis, ax3.yaxis, ax3.zaxis), "xyz"):
        axis.set_label_text(f"{label} (m)", fontsize=8)
        axis.labelpad = 0
    ax3.tick_params(labelsize=7, pad=0)
    ax3.set_title("3-D view", fontsize=9)
    plane = tuple(robot.task_axes[:2]) if len(robot.task_axes) == 2 else None
    for ax, cols, title in views:
        draw(ax, cols, legend=False)
        if plane is not None and tuple(cols) == plane:
            for ob in motion.obstacles:
                if ob.radius > 0.0:
                    ax.add_patch(plt.Circle(tuple(ob.center), ob.radius, color="0.35",
                                            alpha=0.35, zorder=1))
                ax.plot(*ob.center, "x", color="k", ms=8, mew=2, zorder=5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(f"{'xyz'[cols[0]]} (m)", fontsize=8)
        ax.set_ylabel(f"{'xyz'[cols[1]]} (m)", fontsize=8)
        ax.tick_params(labelsize=7)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=mcolors.Normalize(0.0, traj.duration_s))
    fig.colorbar(sm, ax=[top, side], label="time t (s)", shrink=0.6, location="right")
    fig.legend(*ax3.get_legend_handles_labels(), loc="outside lower center", ncol=5,
               fontsize=8)
    dt = traj.duration_s / max(poses - 1, 1)
    fig.suptitle(f"{motion.name}: the arm every {dt:.3f} s (joint origins), the path and the "
                 f"tip trace (t_f = {traj.duration_s:.4f} s)", fontsize=10)
    return fig


def _zoom_groups(switches, half_width: float) -> list[list[int]]:
    """Indices of the switches, grouped so that each group is one zoom window.

    Switches whose windows (s +/- half_width) overlap share a window; beyond
    :data:`MAX_ZOOMS` windows, the two neighbouring groups closest in s are merged until
    :data:`MAX_ZOOMS` remain.
    """
    order = sorted(range(len(switches)), key=lambda k: switches[k].s_m)
    groups: list[list[int]] = []
    for k in order:
        if groups and switches[k].s_m - switches[groups[-1][-1]].s_m < 2.0 * half_width:
            groups[-1].append(k)
        else:
            groups.append([k])
    while len(groups) > MAX_ZOOMS:
        gaps = [switches[b[0]].s_m - switches[a[-1]].s_m for a, b in pairwise(groups)]
        i = int(np.argmin(gaps))
        groups[i : i + 2] = [groups[i] + groups[i + 1]]
    return groups


def _phase_plane_layers(ax, profile, limit_curves, curves, s_t, sd_t, legend: bool) -> None:
    """Draw the MVC, the velocity-limit curve, the curves, the profile and the switch points.

    Args:
        limit_curves: (s, mvc, vlc) sampled (m, m/s, m/s; vlc NaN where no velocity limit
            binds, or None without velocity limits), or None without a phase plane.
    """
    styles = {"max": ("tab:blue", "full-acceleration curve (forward)"),
              "min": ("tab:red", "full-deceleration curve (backward)"),
              "slide": ("tab:green", "slide along the velocity limit"),
              "bridge": ("tab:gray", "bridge across a singular point")}
    if limit_curves is not None:
        s, mvc, vlc = limit_curves
        ax.plot(s, mvc, "-", color="k", lw=1.8,
                label="maximum velocity curve (MVC)" if legend else None)
        if vlc is not None:  # above the curves: a slide lies on it
            ax.plot(s, vlc, "-.", color="tab:purple", lw=1.3, zorder=4,
                    label="velocity-limit curve (VLC)" if legend else None)
    seen = set()
    for _, curve in curves:
        color, label = styles.get(curve.accel, ("tab:gray", str(curve.accel)))
        pts = curve.points()
        ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=2.0, alpha=0.8,
                label=label if legend and curve.accel not in seen else None)
        seen.add(curve.accel)
    ax.plot(s_t, sd_t, "--", color="0.1", lw=1.0,
            label="time-optimal profile ṡ(s)" if legend else None)
    kinds = set()
    for sw in profile.switches:
        kind = getattr(sw.kind, "value", str(sw.kind))
        ax.plot(sw.s_m, sw.sd_m_per_s, _SWITCH_MARKERS.get(kind, "o"), color="gold", mec="k",
                ms=9, zorder=5, label=f"switch ({kind})" if legend and kind not in kinds else None)
        kinds.add(kind)
    ax.grid(True, alpha=0.3)


def _annotate_switch(ax, k: int, sw, below: bool, detailed: bool, unit: str = "m") -> None:
    """Label switch k (0-based) below or above its marker; ``detailed`` adds s and sd (in
    ``unit`` and ``unit``/s: m on a task path, rad on a joint path)."""
    text = (f"{k + 1}: s = {sw.s_m:.4f} {unit}, ṡ = {sw.sd_m_per_s:.4f} {unit}/s, "
            f"t = {sw.t_s:.4f} s"
            if detailed else f"{k + 1}: t = {sw.t_s:.4f} s")
    ax.annotate(text, (sw.s_m, sw.sd_m_per_s), xytext=(0, -14 if below else 14),
                textcoords="offset points", fontsize=8, ha="center",
                va="top" if below else "bottom", annotation_clip=True,
                bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))


def phase_plane_figure(plt, solution):
    """Forward/backward curves, the MVC, the velocity-limit curve and the switch points.

    Top: the whole (s, sd) plane up to the MVC, with the velocity-limit curve when velocity
    limits are given, and the zoom windows outlined. Bottom: one zoom per switch point (or per
    group of nearby ones, at most :data:`MAX_ZOOMS`), a window of +/- :data:`ZOOM_HALF_WIDTH`
    of the path length in s around it and the profile's range of speeds there in sd, where the
    curves meet, leave or touch the MVC and the VLC. Without switch points there is no zoom.
    """
    motion = motion_of(solution)
    profile, name, unit = motion.profile, motion.name, motion.s_unit
    fig = _figure(plt, "phase_plane")
    plane = getattr(profile, "plane", None)
    count = max(int(profile.duration_s * CURVE_RATE_HZ) + 2, PROFILE_SAMPLES)
    t = np.linspace(0.0, profile.duration_s, count)
    s_t, sd_t, _ = profile.sample(t)
    s_f = float(plane.length) if plane is not None else float(s_t.max())
    curves = list(getattr(profile, "curves", ()))
    switches = list(profile.switches)
    top = max([float(sd_t.max())] + [float(c.points()[:, 1].max()) for _, c in curves])
    half = ZOOM_HALF_WIDTH * s_f
    groups = _zoom_groups(switches, half) if switches else []
    cols = 2 if len(groups) == 4 else max(len(groups), 1)
    rows = -(-len(groups) // cols)
    if groups:
        grid = fig.add_gridspec(1 + rows, cols, height_ratios=(1.15, *([1.0] * rows)))
        overview = fig.add_subplot(grid[0, :])
        zooms = [fig.add_subplot(grid[1 + i // cols, i % cols]) for i in range(len(groups))]
    else:
        overview, zooms = fig.add_subplot(), []
    limit_curves, mvc_top = None, top
    if plane is not None:
        s = np.linspace(0.0, s_f, MVC_SAMPLES)
        mvc = plane.mvc(s)
        vlc = None
        if plane.has_velocity_limits:
            vlc = plane.vlc(s)
            vlc = np.where(vlc < VLC_CAP, vlc, np.nan)  # NaN where no velocity limit binds
        limit_curves = (s, mvc, vlc)
        mvc_top = float(np.max(mvc[np.isfinite(mvc)], initial=top))
    _phase_plane_layers(overview, profile, limit_curves, curves, s_t, sd_t, legend=True)
    overview.set_ylim(0.0, 1.05 * mvc_top)
    overview.set_xlim(0.0, s_f)
    overview.set_ylabel(f"path speed ṡ ({unit}/s)")
    overview.set_xlabel(f"path position s ({unit})")
    for number, (ax, group) in enumerate(zip(zooms, groups), 1):
        s_lo = max(0.0, min(switches[k].s_m for k in group) - half)
        s_hi = min(s_f, max(switches[k].s_m for k in group) + half)
        inside = (s_t >= s_lo) & (s_t <= s_hi)
        speeds = np.concatenate((sd_t[inside], [switches[k].sd_m_per_s for k in group]))
        lo, hi = float(speeds.min()), float(speeds.max())
        pad = max(0.3 * (hi - lo), 0.04 * hi, 1e-6)
        sd_lo, sd_hi = max(0.0, lo - pad), hi + pad
        _phase_plane_layers(ax, profile, limit_curves, curves, s_t, sd_t, legend=False)
        ax.set_xlim(s_lo, s_hi)
        ax.set_ylim(sd_lo, sd_hi)
        for i, k in enumerate(group):
            _annotate_switch(ax, k, switches[k], below=i % 2 == 0,
                             detailed=len(switches) == 1, unit=unit)
        label = (f"switch {group[0] + 1}" if len(group) == 1 else
                 "switches " + ", ".join(str(k + 1) for k in sorted(group)))
        ax.set_title(f"zoom {number}: {label}", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.xaxis.set_major_locator(plt.MaxNLocator(4))
        ax.set_xlabel(f"s ({unit})", fontsize=8)
        if (number - 1) % cols == 0:
            ax.set_ylabel(f"ṡ ({unit}/s)", fontsize=8)
        overview.add_patch(plt.Rectangle((s_lo, sd_lo), s_hi - s_lo, sd_hi - sd_lo, fill=False,
                                         ec="0.35", lw=0.9, ls=":", zorder=6))
        overview.annotate(str(number), (s_lo, sd_hi), xytext=(2, 2), textcoords="offset points",
                          fontsize=8, color="0.25")
    how = [motion.solver] if motion.solver else []
    if motion.grid_points:
        how.append(f"{motion.grid_points} grid points")
    how.append(f"t_f = {profile.duration_s:.4f} s")
    overview.set_title(f"{name}: phase plane ({', '.join(how)})"
                       + ("" if groups else "; no switch point"), fontsize=10)
    overview.legend(loc="best", fontsize=7, framealpha=0.9)
    return fig


def _legend_below(fig, axes, ncol: int, fontsize: float = 8) -> None:
    """One legend below the panels with every distinct label of ``axes``."""
    handles, labels = [], []
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=fontsize)


#: colour of a limit that several joints share (a joint's colour would name one of them)
_SHARED_LIMIT_COLOR = "0.3"


def _limit_lines(ax, limits: np.ndarray, label: str | None) -> None:
    """Dashed lines at +/- each finite limit of ``limits`` (n,): in the joint's colour, or in
    grey once for a value that several joints share; ``label`` on the first line only (one
    legend entry for all)."""
    finite = np.flatnonzero(np.isfinite(limits))
    values, counts = np.unique(limits[finite], return_counts=True)
    shared = values[counts > 1]
    lines = [(v, _SHARED_LIMIT_COLOR) for v in shared]
    lines += [(limits[j], _color(int(j))) for j in finite if limits[j] not in shared]
    for value, color in lines:
        for sign in (1.0, -1.0):
            ax.axhline(sign * value, color=color, ls="--", lw=0.9, alpha=0.8, label=label)
            label = None


def joints_figure(plt, solution):
    """Joint angles and velocities against time, with the velocity limits +/- v_i (dashed, in
    the joint's colour or grey where joints share a limit: :func:`_limit_lines`) when the
    trajectory has them; one legend below them for a long arm."""
    motion = motion_of(solution)
    traj, robot = motion.trajectory, motion.robot
    sample = traj.resample(CURVE_RATE_HZ)
    fig = _figure(plt, "joints")
    axes = fig.subplots(2, 1, sharex=True)
    names = robot.joints.names
    for j in range(robot.nq):
        style = {"color": _color(j), "ls": _linestyle(j), "lw": 1.6, "label": names[j]}
        axes[0].plot(sample.t, sample.q[:, j], **style)
        axes[1].plot(sample.t, sample.qd[:, j], **style)
    for k, velocity in enumerate(of_type(traj.constraints, JointVelocityLimits)):
        _limit_lines(axes[1], velocity.limits, None if k else "velocity limits")
    many = robot.nq > SINGLE_COLUMN_JOINTS
    for ax in axes:
        _switch_lines(ax, traj.switches)
        ax.grid(True, alpha=0.3)
        if not many:
            ax.legend(loc="best", fontsize=8)
    if many:
        _legend_below(fig, axes, ncol=min(robot.nq + 1, 5))
    axes[0].set_ylabel("joint angle q (rad)")
    axes[1].set_ylabel("joint velocity q̇ (rad/s)")
    axes[1].set_xlabel("time t (s)")
    axes[0].set_title(f"{motion.name}: joint angles and velocities "
                      f"(t_f = {traj.duration_s:.4f} s)")
    return fig


def torques_figure(plt, solution):
    """Each joint's torque between the bounds tau_min(q, qd), tau_max(q, qd) of each torque
    constraint (if any); the panels in columns for an arm of more than
    :data:`SINGLE_COLUMN_JOINTS` joints."""
    motion = motion_of(solution)
    traj, robot = motion.trajectory, motion.robot
    sample = traj.resample(CURVE_RATE_HZ)
    fig = _figure(plt, "torques")
    many = robot.nq > SINGLE_COLUMN_JOINTS
    _, axes, bottoms = _joint_axes(fig, robot.nq)
    limits = of_type(traj.constraints, TorqueLimits)
    bounds = [c.bounds(sample.q, sample.qd) for c in limits]   # no torque constraint: no band
    for j, ax in enumerate(axes):
        c = _color(j)
        for k, (lo, hi) in enumerate(bounds):
            _bounds_band(ax, sample.t, lo[:, j], hi[:, j], c,
                         "bounds τ_min(q, q̇), τ_max(q, q̇)" if j == k == 0 else None)
        ax.plot(sample.t, sample.tau[:, j], ls=_linestyle(j), color=c, lw=1.8,
                label=("planned torque" if many else
                       f"planned torque τ{j + 1} ({robot.joints.names[j]})")
                if not many or j == 0 else None)
        _switch_lines(ax, traj.switches, label=j == 0)
        ax.grid(True, alpha=0.3)
        ax.margins(y=0.12)
        if many:
            ax.set_title(f"τ{j + 1}: {robot.joints.names[j]}", fontsize=8, pad=2)
            ax.set_ylabel("N·m", fontsize=8)
            ax.tick_params(labelsize=7)
        else:
            ax.set_ylabel(f"τ{j + 1} (N·m)")
    for ax in bottoms:
        ax.set_xlabel("time t (s)", fontsize=8 if many else None)
    fig.suptitle(f"{motion.name}: joint torques"
                 + (" and their bounds\n" + "; ".join(c.describe() for c in limits) if limits
                    else "\nno torque constraint"), fontsize=10)
    _legend_below(fig, axes, ncol=3)
    return fig


def _rate_panel(ax, sample, values: np.ndarray, names, limits, what: str) -> None:
    """One quantity of every joint against time, with its limits (dashed) and their
    description and peak ratio as the panel's title.

    Args:
        values: (K, n) the quantity at ``sample.t``.
        names: the n joint names (the curves' labels).
        limits: the constraints bounding it (each with ``limits`` (n,), ``ratio``,
            ``describe()``), perhaps none.
        what: the quantity, for the legend and the title ("acceleration", "jerk", ...).
    """
    for j in range(values.shape[1]):
        ax.plot(sample.t, values[:, j], color=_color(j), ls=_linestyle(j), lw=1.6,
                label=names[j])
    if not limits:
        ax.set_title(f"no {what} limit", fontsize=8, pad=2)
        return
    for k, c in enumerate(limits):
        _limit_lines(ax, c.limits, None if k else f"{what} limits")
    peak = max(float(np.max(c.ratio(sample, None), initial=0.0)) for c in limits)
    ax.set_title("; ".join(c.describe() for c in limits)
                 + f"; peak {peak:.3f} of the limit", fontsize=8, pad=2)


def rates_figure(plt, solution):
    r"""Joint accelerations, jerks and torque rates against time, with their limits.

    Top: qdd (rad/s^2) with the acceleration limits +/- A_i (dashed, in the joint's colour or
    grey where joints share a limit: :func:`_limit_lines`) when the trajectory has them. On a
    third-order (jerk-limited) profile, below it: the joint jerks qddd (rad/s^3) with the jerk
    limits +/- J_i, and the torque rates d tau / dt (N*m/s) with the torque-rate limits
    +/- R_i, each where given. A second-order profile (bang-bang, or toppra's
    piecewise-constant sdd) jumps in acceleration, so its jerk and torque rate are unbounded
    there: a note says so in place of those panels. The values are drawn in their units, not
    as ratios: a joint without a limit (``inf``) still has a curve, and the peak ratio to the
    limit is in each panel's title.
    """
    motion = motion_of(solution)
    traj, robot = motion.trajectory, motion.robot
    sample = traj.resample(CURVE_RATE_HZ)
    names = robot.joints.names
    fig = _figure(plt, "rates")
    third_order = sample.qddd is not None and sample.tau_rate is not None
    panels = [(sample.qdd, of_type(traj.constraints, JointAccelerationLimits), "acceleration",
               "joint acceleration q̈ (rad/s²)")]
    if third_order:
        panels += [(sample.qddd, of_type(traj.constraints, JointJerkLimits), "jerk",
                    "joint jerk d³q/dt³ (rad/s³)"),
                   (sample.tau_rate, of_type(traj.constraints, TorqueRateLimits), "torque-rate",
                    "torque rate τ̇ (N·m/s)")]
        axes = list(fig.subplots(3, 1, sharex=True))
        note = None
    else:
        grid = fig.add_gridspec(2, 1, height_ratios=(2.6, 1.0))
        axes = [fig.add_subplot(grid[0])]
        note = fig.add_subplot(grid[1])
    many = robot.nq > SINGLE_COLUMN_JOINTS
    for ax, (values, limits, what, ylabel) in zip(axes, panels):
        _rate_panel(ax, sample, values, names, limits, what)
        _switch_lines(ax, traj.switches)
        ax.grid(True, alpha=0.3)
        ax.margins(y=0.08)
        ax.set_ylabel(ylabel, fontsize=9)
        if not many:
            ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("time t (s)")
    if note is not None:
        if motion.solver == "toppra" or isinstance(motion.profile, ToppraResult):
            text = ("toppra profile (piecewise-constant s̈): jerk and torque rate unbounded "
                    "where s̈ steps")
        else:
            text = "bang-bang profile: jerk and torque rate unbounded at the switches"
            if traj.switches:
                text += "\n(t = " + ", ".join(f"{sw.t_s:.4f}" for sw in traj.switches) + " s)"
        text += "\n\nbound them with [jerk_limits] or [torque_rate_limits] (third-order solver)"
        note.axis("off")
        note.text(0.5, 0.5, text, ha="center", va="center", fontsize=10, color="0.2",
                  transform=note.transAxes)
    if many:
        _legend_below(fig, axes, ncol=5)
    fig.suptitle(f"{motion.name}: joint accelerations"
                 + (", jerks and torque rates" if third_order else "")
                 + f" (t_f = {traj.duration_s:.4f} s"
                 + (", third-order profile)" if third_order else ")"), fontsize=10)
    return fig


def _bounds_band(ax, t, lo, hi, color, label) -> None:
    """Shade the torque bounds lo(t), hi(t) (N*m) and draw them dashed."""
    ax.fill_between(t, lo, hi, color=color, alpha=0.12, lw=0)
    ax.plot(t, hi, "--", color="k", lw=1.0, label=label)
    ax.plot(t, lo, "--", color="k", lw=1.0)


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``mask`` (K,) over the samples t (K,)."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(int), [0]))))
    return [(float(t[a]), float(t[min(b, t.size - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def tracking_figure(plt, solution, simulation):
    """End-effector deviation from the plan, and the feedback run's torques against the bounds.

    Top: |fk(q_sim) - r(s)| open loop and with feedback. Below, one panel per joint: the
    feedback run's command before saturation, the torque applied (clipped at the bounds at the
    simulated state), the bounds there and the plan's torque; the spans where the command went
    beyond a bound (by more than the saturation tolerance) are shaded.
    """
    from ..simulation import SATURATION_RTOL

    motion = motion_of(solution)
    robot, switches = motion.robot, motion.trajectory.switches
    fig = _figure(plt, "tracking")
    n = robot.nq
    head, joint_axes, bottoms = _joint_axes(fig, n, top=True)
    axes = [head, *joint_axes]
    ax = axes[0]
    floor = 1e-15  # m: keeps exact zeros visible on the log axis
    for run, color in ((simulation.open_loop, "tab:red"), (simulation.feedback, "tab:blue")):
        label = ("open loop" if run.gains is None else
                 f"feedback (ω_n = {run.gains.natural_frequency_rad_s:g} rad/s, "
                 f"ζ = {run.gains.damping_ratio:g})")
        sat = run.saturation
        saturated = "" if sat is None else f", saturated {sat.saturated_time_s:.3f} s"
        ax.semilogy(run.t, np.maximum(run.path_deviation_m, floor), color=color, lw=1.4,
                    label=f"{label}: max {run.max_path_deviation_m:.2e} m{saturated}")
    _switch_lines(ax, switches)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_ylabel("|fk(q_sim) − r(s)| (m)", fontsize=9)
    ax.legend(loc="best", fontsize=7)
    run = simulation.feedback
    for j, ax in enumerate(axes[1:]):
        c = _color(j)
        if run.tau_min is not None:
            lo, hi = run.tau_min[:, j], run.tau_max[:, j]
            _bounds_band(ax, run.t, lo, hi, c,
                         "bounds at the simulated (q, q̇)" if j == 0 else None)
            excess = np.maximum(run.tau_commanded[:, j] - hi, lo - run.tau_commanded[:, j])
            beyond = excess > SATURATION_RTOL * 0.5 * (hi - lo)
            for k, (a, b) in enumerate(_spans(run.t, beyond)):
                ax.axvspan(a, b, color="tab:red", alpha=0.15, lw=0,
                           label="saturated" if j == 0 and k == 0 else None)
            # keep the bounds readable: a command far outside is cut off (its excess is named)
            span = float(hi.max() - lo.min())
            ax.set_ylim(float(lo.min()) - 0.6 * span, float(hi.max()) + 0.6 * span)
            worst = float(excess.max(initial=0.0))
            ax.text(0.995, 0.04, f"largest excess {max(worst, 0.0):.3g} N·m", fontsize=7,
                    ha="right", va="bottom", transform=ax.transAxes, color="0.25")
        ax.plot(run.t, run.tau_plan[:, j], "-", color="0.55", lw=1.0,
                label="planned τ (open-loop command)" if j == 0 else None)
        ax.plot(run.t, run.tau_commanded[:, j], ":", color=c, lw=1.4,
                label="feedback command (before saturation)" if j == 0 else None)
        ax.plot(run.t, run.tau[:, j], "-", color=c, lw=1.6,
                label="feedback torque applied" if j == 0 else None)
        _switch_lines(ax, switches, label=False)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel(f"τ{j + 1} (N·m)", fontsize=9)
        ax.tick_params(labelsize=8)
        if n > SINGLE_COLUMN_JOINTS:
            ax.set_title(robot.joints.names[j], fontsize=8, pad=2)
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7)
    for ax in bottoms:
        ax.set_xlabel("time t (s)")
    offset = getattr(simulation, "initial_offset_rad", ())
    what = f", q0 perturbed by {list(offset)} rad" if len(offset) else ""
    axes[0].set_title(f"{motion.name}: simulated arm against the plan "
                      f"(ABA, {simulation.method}){what}", fontsize=10)
    return fig


def save_figure(fig, out_dir: Path, stem: str, formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write ``fig`` as ``out_dir/stem.<format>`` for each format, atomically."""
    written = []
    for fmt in formats:
        target = Path(out_dir) / f"{stem}.{fmt}"
        def write(tmp: Path, fmt: str = fmt) -> None:  # (a def: mypy types no lambda with defaults)
            fig.savefig(tmp, format=fmt, dpi=DPI)

        write_atomic(target, write)
        written.append(target)
    return written


def _literal_text(fig, values: Sequence[str]) -> None:
    """Draw every text of ``fig`` that quotes one of ``values`` (user text: the problem's name)
    as written: no mathtext (``$...$``) and no LaTeX, which would misdraw or refuse it."""
    from matplotlib.text import Text

    values = [v for v in values if v]
    for text in fig.findobj(Text):
        if any(v in text.get_text() for v in values):
            text.set_parse_math(False)
            text.set_usetex(False)


def _figure_makers(plt, solution, simulation) -> list:
    """(figure name, function that draws it) for every figure of a solved problem."""
    makers = [
        ("strobe", lambda: strobe_figure(plt, solution)),
        ("phase_plane", lambda: phase_plane_figure(plt, solution)),
        ("joints", lambda: joints_figure(plt, solution)),
        ("torques", lambda: torques_figure(plt, solution)),
        ("rates", lambda: rates_figure(plt, solution)),
    ]
    if simulation is not None:
        makers.append(("tracking", lambda: tracking_figure(plt, solution, simulation)))
    return makers


def figure_files(problem, simulation: bool, formats: Sequence[str] = FORMATS,
                 prefix: str | None = None) -> list[str]:
    """Names of the files :func:`plot_solution` writes for ``problem`` (checked before a run).

    Args:
        problem: the :class:`~.io.problem.Problem`.
        simulation: whether a simulation (the tracking figure) is given.
        formats: file formats.
        prefix: file name prefix (default: :func:`file_prefix`).
    """
    prefix = prefix or file_prefix(problem)
    makers = _figure_makers(None, None, True if simulation else None)
    return [f"{prefix}_{name}.{fmt}" for name, _ in makers for fmt in formats]


def plot_solution(
    solution,
    out_dir: str | Path,
    simulation=None,
    formats: Sequence[str] = FORMATS,
    prefix: str | None = None,
) -> list[Path]:
    """Write every figure of a solved problem into ``out_dir``, all or nothing.

    The figures are drawn into a hidden temporary folder and moved into ``out_dir`` together
    at the end (:func:`~redundant_toc.output.staged_folder`): a failure (a full disk, a
    folder in the way) or an interruption leaves ``out_dir`` as it was. Texts that quote the
    problem's name are drawn literally (no mathtext).

    Args:
        solution: a :class:`~.pipeline.Solution`, a ``TimeOptimalResult``, a ``Trajectory`` or
            a :class:`Motion` (:func:`motion_of`: give a bare trajectory's task path that way).
        out_dir: output folder (created, with missing parents, if missing).
        simulation: a :class:`~.simulation.SimulationReport` for the tracking figure, or None.
        formats: file formats, e.g. ("png", "svg").
        prefix: file name prefix (default: the problem file's stem, or the motion's name as a
            slug).

    Returns:
        The files written, ``out_dir/<prefix>_<figure>.<format>``.

    Raises:
        RedundantTocError: matplotlib is not installed.
        OutputError: a file cannot be written; nothing is left in ``out_dir`` then.
    """
    plt = _pyplot()
    out_dir = Path(out_dir)
    motion = motion_of(solution)
    parts = getattr(solution, "parts", None)
    prefix = prefix or (file_prefix(parts.problem) if parts is not None else _slug(motion.name))
    written: list[Path] = []
    with staged_folder(out_dir) as stage, figure_style(plt):
        for name, make in _figure_makers(plt, motion, simulation):
            fig = make()
            try:
                _literal_text(fig, [motion.name])
                save_figure(fig, stage, f"{prefix}_{name}", formats)
            finally:
                plt.close(fig)
            written += [out_dir / f"{prefix}_{name}.{fmt}" for fmt in formats]
    return written
