r"""What an arm (or a problem's arm and path) is: the figures a user needs to write a problem.

``inspect_target(name)`` takes a shipped model name, a URDF path, a shipped example name or a
problem-file path and returns an :class:`Inspection`: the joints (type, range, effort and velocity
limits), the links along the chain to the tip frame (length, mass), the reach annulus, fk(q) and
sigma_min(J) at the chosen q, and for a problem its path's start and end and whether they lie in
the reach annulus. :func:`format_inspection` prints it as a fixed-width table.

Everything is read from the model Pinocchio builds from the URDF (the one source of truth):
link lengths are the offsets ``model.jointPlacements`` between successive joints on the chain and
the tip frame's placement on its joint (rigid, so independent of q); masses are
``model.inertias`` (fixed child links such as a massless ``tip`` are merged into their parent by
Pinocchio). The reach is :func:`redundant_toc.redundancy.base.reach_annulus`.

Notation: q (n,) joint angles in rad (m for a prismatic joint); points in task coordinates (the
robot's ``task_axes``), m; sigma_min(J) the smallest singular value of the task Jacobian, m/rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from . import resources
from .errors import OptionError, ProblemFileError
from .model.link_chain import _child_link
from .model.robot import RobotModel
from .model.urdf_text import read_urdf_text
from .user_path import expand_user

#: a point counts as in reach up to this far outside the annulus, m (fk at full stretch rounds)
REACH_TOLERANCE_M = 1e-9
#: the task path is sampled at this many points for its distance from the base
PATH_SAMPLES = 1001
#: limits at least this large are Pinocchio's "unlimited" placeholder
_UNLIMITED = 1e300
_AXIS_NAMES = "xyz"


@dataclass(frozen=True)
class JointFigures:
    """One joint of the URDF, in Pinocchio's joint order.

    Attributes:
        name: joint name.
        kind: "revolute" or "prismatic" (Pinocchio's joint model name for anything else).
        axis: "x", "y" or "z" for a joint about (along) a joint-frame axis, else the axis vector.
        lower: lower position limit, rad (m for a prismatic joint); None if unlimited.
        upper: upper position limit, same unit; None if unlimited.
        effort: effort limit, N*m (N for a prismatic joint).
        velocity: velocity limit, rad/s (m/s for a prismatic joint).
        q: the joint's value at the inspected configuration, rad (m).
    """

    name: str
    kind: str
    axis: str
    lower: float | None
    upper: float | None
    effort: float
    velocity: float
    q: float

    @property
    def revolute(self) -> bool:
        return self.kind == "revolute"

    @property
    def position_unit(self) -> str:
        return "rad" if self.revolute else "m"

    @property
    def effort_unit(self) -> str:
        return "N*m" if self.revolute else "N"

    @property
    def velocity_unit(self) -> str:
        return "rad/s" if self.revolute else "m/s"

    @property
    def in_range(self) -> bool:
        """q within [lower, upper] (an unlimited side always is)."""
        return (self.lower is None or self.q >= self.lower) and (
            self.upper is None or self.q <= self.upper
        )

    def to_dict(self) -> dict:
        out = asdict(self)
        out.update(position_unit=self.position_unit, effort_unit=self.effort_unit,
                   velocity_unit=self.velocity_unit, in_range=self.in_range)
        if self.revolute:
            out["lower_deg"] = None if self.lower is None else math.degrees(self.lower)
            out["upper_deg"] = None if self.upper is None else math.degrees(self.upper)
            out["q_deg"] = math.degrees(self.q)
        return out


@dataclass(frozen=True)
class LinkFigures:
    """One link on the chain from the base to the tip frame.

    Attributes:
        name: the URDF link the joint moves.
        joint: the joint at the link's start.
        to: the next joint on the chain, or the tip frame, at the link's end.
        length_m: distance from ``joint``'s origin to ``to``'s, m.
        mass_kg: the body's mass (with any fixed child links merged in), kg.
    """

    name: str
    joint: str
    to: str
    length_m: float
    mass_kg: float


@dataclass(frozen=True)
class PointFigures:
    """A point of the path and how it lies against the reach annulus.

    Attributes:
        label: what the point is ("path start", "stated start", ...).
        position_m: task coordinates, m.
        distance_m: distance from the first joint's origin (in task coordinates), m.
        in_reach: inner radius <= distance_m <= outer radius (to :data:`REACH_TOLERANCE_M`).
        note: how the point was obtained ("fk(q)", "path.start", "fk(last waypoint)", ...).
    """

    label: str
    position_m: tuple[float, ...]
    distance_m: float
    in_reach: bool
    note: str = ""


@dataclass(frozen=True)
class PathFigures:
    """A problem file's path, as far as it can be known without resolving it.

    Attributes:
        problem: the problem's name.
        source: the problem file.
        kind: "line", "arc" or "joint_waypoints".
        length: the path length: m for a task path, rad (joint-space chord length, or the
            given parameter's span) for joint waypoints; None where it is not computed.
        points: start, end and (if the file states one) the stated start, with reach checks.
        stated_offset_m: distance of the stated path.start from fk(q), m, or None.
        start_tolerance_m: the largest stated-start offset ``solve`` accepts, m.
        distance_range_m: (closest, farthest) distance of the task path from the base over
            :data:`PATH_SAMPLES` points, m; None for joint waypoints.
        distance_in_reach: ``distance_range_m`` lies inside the reach annulus (None for joint
            waypoints).
        waypoints: number of joint waypoints (joint_waypoints only, else 0).
        waypoints_in_range: every waypoint within the joint ranges (joint_waypoints only).
    """

    problem: str
    source: str
    kind: str
    length: float | None
    points: tuple[PointFigures, ...]
    stated_offset_m: float | None = None
    start_tolerance_m: float | None = None
    distance_range_m: tuple[float, float] | None = None
    distance_in_reach: bool | None = None
    waypoints: int = 0
    waypoints_in_range: bool | None = None

    @property
    def in_reach(self) -> bool:
        """Every checked point, and the sampled task path, inside the reach annulus."""
        return all(p.in_reach for p in self.points) and self.distance_in_reach is not False


@dataclass(frozen=True)
class Inspection:
    """The figures of an arm at one configuration, and of a problem's path if one was given.

    Attributes:
        robot: the URDF's robot name.
        urdf: the URDF file.
        tip_frame: the end-effector frame.
        task_axes: the task's world axes, e.g. ("x", "y").
        joints: every actuated joint.
        links: the links on the chain from the base to the tip frame.
        total_mass_kg: mass of every moving body, kg.
        base_m: the first joint's origin in task coordinates, m.
        reach_inner_m: the annulus' inner radius (a guaranteed lower bound of the tip's closest
            approach to the base with the joint ranges), m.
        reach_outer_m: its outer radius (the chain stretched out), m.
        q: the inspected joint values, rad (m for a prismatic joint).
        q_source: where q came from ("--q", "initial.joint_angles", "zero configuration", ...).
        fk_m: the tip frame's task position at q, m.
        sigma_min_m_per_rad: smallest singular value of the task Jacobian at q, m/rad.
        singularity_threshold_m_per_rad: the resolution refuses sigma_min below this, m/rad.
        path: the problem's path, or None for a bare robot.
        note: how the argument was resolved, if it needs saying (a name that is both).
    """

    robot: str
    urdf: str
    tip_frame: str
    task_axes: tuple[str, ...]
    joints: tuple[JointFigures, ...]
    links: tuple[LinkFigures, ...]
    total_mass_kg: float
    base_m: tuple[float, ...]
    reach_inner_m: float
    reach_outer_m: float
    q: tuple[float, ...]
    q_source: str
    fk_m: tuple[float, ...]
    sigma_min_m_per_rad: float
    singularity_threshold_m_per_rad: float
    path: PathFigures | None = None
    note: str | None = None

    def to_dict(self) -> dict:
        """The figures as plain JSON types (what ``inspect --json`` writes)."""
        out = {k: getattr(self, k) for k in (
            "robot", "urdf", "tip_frame", "task_axes", "total_mass_kg", "base_m",
            "reach_inner_m", "reach_outer_m", "q", "q_source", "fk_m", "sigma_min_m_per_rad",
            "singularity_threshold_m_per_rad", "note")}
        out["joints"] = [j.to_dict() for j in self.joints]
        out["links"] = [asdict(link) for link in self.links]
        out["path"] = None
        if self.path is not None:
            path = asdict(self.path)
            path["in_reach"] = self.path.in_reach
            out["path"] = path
        return out


# ----------------------------------------------------------------------------- the argument


def parse_angles(texts: Sequence[str]) -> tuple[float, ...]:
    """Joint values from ``--q`` words (space- or comma-separated numbers).

    Raises:
        OptionError: a word is not a number, or a number is NaN or infinite.
    """
    words = [w for text in texts for w in text.replace(",", " ").split()]
    values = []
    for word in words:
        try:
            value = float(word)
        except ValueError:
            raise OptionError(f"--q takes numbers (joint angles in rad); got {word!r}") from None
        if not math.isfinite(value):
            raise OptionError(f"--q values must be finite joint angles in rad; got {word}")
        values.append(value)
    if not values:
        raise OptionError("--q needs one joint angle per joint, in rad")
    return tuple(values)


def _is_urdf_file(path: Path) -> bool:
    if path.suffix.lower() == ".urdf":
        return True
    try:  # a URDF is XML; a TOML file never starts with "<"
        with open(path, encoding="utf-8", errors="replace") as handle:
            return handle.read(256).lstrip().startswith("<")
    except OSError:
        return False


def _refuse_special(path: Path, text: str) -> None:
    """Refuse a path that is there but is no regular file or folder (a FIFO would block the
    read); a folder falls through to the shipped names, as a missing path does.

    Raises:
        OptionError: it is a device, a FIFO or a socket.
    """
    import os
    import stat

    from .output import file_kind

    try:
        st = os.stat(path)
    except OSError:
        return
    if not stat.S_ISDIR(st.st_mode) and file_kind(st) is not None:
        raise OptionError(f"{text!r} is {file_kind(st)}, not a regular file; give a URDF or a "
                          f"problem file")


def resolve_target(text: str) -> tuple[str, Path, str | None]:
    """Decide whether ``text`` names a robot or a problem.

    ``example-robot-data:NAME`` is that package's robot. An existing file is a URDF if it ends
    in ``.urdf`` or starts with ``<``, else a problem file. Otherwise a bare name is looked up
    among the shipped examples and models; a name that is both is taken as the example, and the
    note says so.

    Returns:
        ("robot" or "problem", the file, a note or None).

    Raises:
        OptionError: neither an existing file nor a shipped example or model name.
    """
    if text.startswith(resources.ROBOT_DATA_PREFIX):  # example-robot-data:NAME
        return "robot", resources.resolve_urdf(text), None
    path = expand_user(text)
    if path.is_file():
        return ("robot" if _is_urdf_file(path) else "problem"), path, None
    _refuse_special(path, text)
    bare = "/" not in text
    stem = text.removesuffix(".toml").removesuffix(".urdf")
    example = resources.examples_dir() / f"{stem}.toml"
    model = resources.models_dir() / f"{stem}.urdf"
    is_example = bare and not text.endswith(".urdf") and example.is_file()
    is_model = bare and not text.endswith(".toml") and model.is_file()
    if is_example and is_model:
        note = (f"{text!r} is both a shipped example and a shipped model; showing the example "
                f"(give {model} for the bare arm)")
        return "problem", example, note
    if is_example:
        return "problem", example, None
    if is_model:
        return "robot", model, None
    examples = ", ".join(sorted(p.stem for p in resources.examples_dir().glob("*.toml")))
    raise OptionError(
        f"{text!r} is neither an existing file nor a shipped model "
        f"({', '.join(resources.model_names()) or 'none'}) or example ({examples or 'none'}); "
        f"give a model name, a URDF path, an example name or a problem-file path"
    )


# ----------------------------------------------------------------------------- the figures


def _limit(value: float) -> float | None:
    value = float(value)
    return None if not math.isfinite(value) or abs(value) >= _UNLIMITED else value


def _joint_kind(joint) -> tuple[str, str]:
    """("revolute" | "prismatic" | Pinocchio's name, axis) of a one-degree-of-freedom joint."""
    short = joint.shortname()
    for prefix, kind in (("JointModelR", "revolute"), ("JointModelP", "prismatic")):
        if short.startswith(prefix):
            tail = short[len(prefix):]
            if tail in ("X", "Y", "Z"):
                return kind, tail.lower()
            if tail.endswith("Unaligned"):
                axis = np.asarray(joint.extract().axis, dtype=float)
                return kind, "(" + ", ".join(f"{a:.4g}" for a in axis) + ")"
    return short, "-"


def _chain(robot: RobotModel) -> list[int]:
    """Joints from the base to the tip frame's joint (Pinocchio indices, 1-based)."""
    tip_joint = robot.model.frames[robot.tip_id].parentJoint
    return [int(j) for j in robot.model.supports[tip_joint] if j > 0]


def _in_annulus(distance: float, inner: float, outer: float) -> bool:
    return inner - REACH_TOLERANCE_M <= distance <= outer + REACH_TOLERANCE_M


def inspect_robot(
    robot: RobotModel,
    q: Sequence[float] | np.ndarray | None = None,
    q_source: str | None = None,
    singularity_threshold: float | None = None,
) -> Inspection:
    """The figures of ``robot`` at ``q``.

    Args:
        robot: the arm.
        q: (n,) joint values, rad (m for prismatic joints); None for the zero configuration.
        q_source: where q came from, for the report (default "--q", or "zero configuration").
        singularity_threshold: sigma_min(J) below which a resolution refuses, m/rad (default
            the resolution's default).

    Raises:
        OptionError: q has the wrong number of values or a non-finite one.
    """
    from .redundancy.base import DEFAULT_SINGULARITY_THRESHOLD, reach_annulus

    model = robot.model
    if q is None:
        q_arr = np.zeros(robot.nq)
        q_source = q_source or "zero configuration"
    else:
        q_arr = np.asarray(q, dtype=float).ravel()
        if q_arr.shape != (robot.nq,):
            raise OptionError(
                f"--q has {q_arr.size} value(s) but {robot.name} has {robot.nq} joints "
                f"({', '.join(robot.joints.names)}); give one angle per joint, in rad"
            )
        if not np.all(np.isfinite(q_arr)):
            raise OptionError(
                f"--q values must be finite joint angles in rad; got {q_arr.tolist()}")
        q_source = q_source or "--q"
    info = robot.joints
    joints = []
    for _i, j in enumerate(range(1, model.njoints)):
        kind, axis = _joint_kind(model.joints[j])
        k = model.joints[j].idx_q
        joints.append(JointFigures(
            name=model.names[j], kind=kind, axis=axis,
            lower=_limit(info.lower_rad[k]), upper=_limit(info.upper_rad[k]),
            effort=float(info.effort_nm[k]), velocity=float(info.velocity_rad_s[k]),
            q=float(q_arr[k]),
        ))
    chain = _chain(robot)
    links = []
    for pos, j in enumerate(chain):
        if pos + 1 < len(chain):
            nxt = chain[pos + 1]
            to, offset = model.names[nxt], model.jointPlacements[nxt].translation
        else:
            to, offset = robot.tip_frame, model.frames[robot.tip_id].placement.translation
        links.append(LinkFigures(
            name=_child_link(model, j), joint=model.names[j], to=to,
            length_m=float(np.linalg.norm(offset)), mass_kg=float(model.inertias[j].mass),
        ))
    inner, outer = reach_annulus(robot)
    r, J, _ = robot.kinematics(q_arr)
    sigma = np.linalg.svd(J, compute_uv=False)
    return Inspection(
        robot=robot.name, urdf=str(robot.urdf_path or robot.source), tip_frame=robot.tip_frame,
        task_axes=tuple(_AXIS_NAMES[a] for a in robot.task_axes),
        joints=tuple(joints), links=tuple(links),
        total_mass_kg=float(sum(model.inertias[j].mass for j in range(1, model.njoints))),
        base_m=tuple(float(x) for x in robot.base_position()),
        reach_inner_m=float(inner), reach_outer_m=float(outer),
        q=tuple(float(x) for x in q_arr), q_source=q_source,
        fk_m=tuple(float(x) for x in r),
        sigma_min_m_per_rad=float(sigma.min()) if sigma.size else 0.0,
        singularity_threshold_m_per_rad=float(
            DEFAULT_SINGULARITY_THRESHOLD if singularity_threshold is None
            else singularity_threshold),
    )


def inspect_problem(problem, q: Sequence[float] | None = None, note: str | None = None):
    """The figures of a problem's arm at q (default q0) and of its path's ends.

    The path is not resolved: a task path starts at fk(q) (as ``solve`` starts it at fk(q0))
    and its end is r(length); a joint-waypoint path's ends are fk at its first and last
    waypoint. Each point is checked against the reach annulus, which is necessary, not
    sufficient, for the resolution to get there.

    Args:
        problem: a loaded :class:`redundant_toc.io.problem.Problem`.
        q: (n,) joint angles in rad overriding the problem's initial angles, or None.
        note: a remark on how the problem was found, carried into the result.

    Raises:
        ProblemFileError: the initial angles or the waypoints do not match the arm's joints.
        OptionError: q has the wrong number of values.
        RedundantTocError: the URDF or the path is refused.
    """
    # imported here: the problem layer and the pipeline sit downstream of the model
    from .pipeline import START_TOLERANCE_M, make_robot, make_task_path
    from .problem import JOINT_WAYPOINTS, joint_path_from_spec

    where = problem.source or "problem"
    robot = make_robot(problem)
    q0 = np.asarray(problem.joint_angles, dtype=float)
    waypoints = problem.path.kind == JOINT_WAYPOINTS
    key = "path.waypoints[0]" if waypoints else "initial.joint_angles"
    if q0.shape != (robot.nq,):
        raise ProblemFileError(
            f"{where}: {key} has {q0.size} values but {robot.name} has {robot.nq} joints "
            f"({', '.join(robot.joints.names)})"
        )
    fig = inspect_robot(
        robot, q0 if q is None else q, key if q is None else "--q",
        problem.resolution.get("singularity_threshold"),
    )
    inner, outer = fig.reach_inner_m, fig.reach_outer_m
    base = np.asarray(fig.base_m)

    def point(label, r, how) -> PointFigures:
        r = np.asarray(r, dtype=float)
        d = float(np.linalg.norm(r - base))
        return PointFigures(label, tuple(float(x) for x in r), d, _in_annulus(d, inner, outer),
                            how)

    q_label = "fk(q0)" if q is None else "fk(--q)"
    if waypoints:
        joint_path = joint_path_from_spec(problem.path, problem.source)
        w = np.asarray(joint_path.waypoints, dtype=float)
        if w.shape[1] != robot.nq:
            raise ProblemFileError(
                f"{where}: path.waypoints rows have {w.shape[1]} values but {robot.name} has "
                f"{robot.nq} joints ({', '.join(robot.joints.names)})"
            )
        lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
        path = PathFigures(
            problem=problem.name, source=str(problem.source), kind=problem.path.kind,
            length=float(joint_path.length),
            points=(point("path start", robot.fk(w[0]), "fk(first waypoint)"),
                    point("path end", robot.fk(w[-1]), "fk(last waypoint)")),
            waypoints=len(w), waypoints_in_range=bool(np.all((w >= lower) & (w <= upper))),
        )
    else:
        start = np.asarray(fig.fk_m)
        q_start = q0 if q is None else np.asarray(q, dtype=float)
        task_path = make_task_path(
            problem, start, robot.tip_rotation(q_start) if robot.task == "pose" else None)
        points = [point("path start", start, q_label)]
        offset = None
        if problem.path.start is not None:
            stated = np.asarray(problem.path.start, dtype=float)
            points.append(point("stated start", stated, "path.start"))
            offset = float(np.linalg.norm(stated - start))
        points.append(point("path end", task_path.position(task_path.length),
                            f"r(length) from {q_label}"))
        r = task_path.position(np.linspace(0.0, task_path.length, PATH_SAMPLES))
        d = np.linalg.norm(np.atleast_2d(r) - base, axis=1)
        lo, hi = float(d.min()), float(d.max())
        path = PathFigures(
            problem=problem.name, source=str(problem.source), kind=problem.path.kind,
            length=float(task_path.length), points=tuple(points), stated_offset_m=offset,
            start_tolerance_m=START_TOLERANCE_M, distance_range_m=(lo, hi),
            distance_in_reach=_in_annulus(lo, inner, outer) and _in_annulus(hi, inner, outer),
        )
    return replace(fig, path=path, note=note)


def _bare_robot(path: Path) -> tuple[RobotModel, str | None]:
    """The arm of a bare URDF: its frame ``tip``, or else its last frame (with a note)."""
    import pinocchio as pin

    from .model.native_output import captured_stderr_fd

    xml = read_urdf_text(path)
    try:
        with captured_stderr_fd():
            frames = [f.name for f in pin.buildModelFromXML(xml).frames]
    except Exception:  # RobotModel gives the precise refusal
        frames = []
    if not frames or "tip" in frames:
        return RobotModel(path), None
    return RobotModel(path, frames[-1]), (
        f"the URDF has no frame 'tip'; its last frame {frames[-1]!r} is taken as the tip")


def inspect_target(text: str, q: Sequence[float] | None = None) -> Inspection:
    """Inspect a shipped model name, a URDF path, a shipped example name or a problem file.

    Args:
        text: what to inspect (see :func:`resolve_target`).
        q: (n,) joint angles in rad; default the problem's initial angles, or the zero
            configuration for a bare robot.

    Raises:
        RedundantTocError: the argument resolves to nothing, or the URDF, the problem file or q
            is refused.
    """
    what, path, note = resolve_target(text)
    if what == "robot":
        robot, tip_note = _bare_robot(path)
        note = "; ".join(n for n in (note, tip_note) if n) or None
        return replace(inspect_robot(robot, q), note=note)
    from .io.problem import load_problem

    return inspect_problem(load_problem(path), q, note)


# ----------------------------------------------------------------------------- the table


def _small(x: float) -> str:
    return f"{x:.4f}" if x >= 1e-4 else f"{x:.2e}"


def _vec(v, digits: int) -> str:
    return "(" + ", ".join(f"{x:.{digits}f}" for x in v) + ")"


def _table(rows: list[list[str]], right: set[int], indent: str = "    ") -> list[str]:
    """Fixed-width columns: the first row is the header; columns in ``right`` align right."""
    widths = [max(len(row[c]) for row in rows) for c in range(len(rows[0]))]
    return [
        (indent + "  ".join(
            cell.rjust(w) if c in right else cell.ljust(w)
            for c, (cell, w) in enumerate(zip(row, widths))
        )).rstrip()
        for row in rows
    ]


def _range(joint: JointFigures) -> tuple[str, str]:
    if joint.lower is None and joint.upper is None:
        return "unlimited", ""
    lo = "-inf" if joint.lower is None else f"{joint.lower:.4f}"
    hi = "inf" if joint.upper is None else f"{joint.upper:.4f}"
    native = f"[{lo}, {hi}] {joint.position_unit}"
    if not joint.revolute:
        return native, ""
    lo = "-inf" if joint.lower is None else f"{math.degrees(joint.lower):.1f}"
    hi = "inf" if joint.upper is None else f"{math.degrees(joint.upper):.1f}"
    return native, f"[{lo}, {hi}] deg"


#: fk and path points are printed to this many decimals (1 micrometre)
POINT_DIGITS = 6


def format_inspection(fig: Inspection, text: Callable[[str], str] = str) -> str:
    """The figures as a fixed-width table, a unit on every number.

    Args:
        fig: the figures.
        text: how a name from the input (the problem's, the URDF's robot, joint, link and frame
            names, the paths) is shown; the command line passes its escaping (one printable
            line: no terminal escapes, no line breaks), so that a URDF cannot forge lines.
    """
    p = POINT_DIGITS
    lines = []
    if fig.path is not None:
        lines.append(f"{text(fig.path.problem)}: {text(fig.path.source)}")
        lines.append(f"  robot             {text(fig.robot)} ({text(fig.urdf)})")
    else:
        lines.append(f"{text(fig.robot)}: {text(fig.urdf)}")
    if fig.note:
        lines.append(f"  note              {text(fig.note)}")
    lines.append(f"  tip frame         {text(fig.tip_frame)} (task axes {', '.join(fig.task_axes)})")
    lines.append(f"  joints            {len(fig.joints)}")
    rows = [["joint", "type", "axis", "range", "", "effort", "velocity", "q", ""]]
    for j in fig.joints:
        native, deg = _range(j)
        rows.append([
            text(j.name), text(j.kind), j.axis, native, deg, f"{j.effort:g} {j.effort_unit}",
            f"{j.velocity:g} {j.velocity_unit}", f"{j.q:.4f} {j.position_unit}",
            "" if j.in_range else "OUTSIDE the range",
        ])
    lines += _table(rows, right={5, 6, 7})
    lines.append(
        f"  links             {len(fig.links)} (the chain from the base to "
        f"{text(fig.tip_frame)})")
    if fig.links:
        rows = [["link", "from", "to", "length", "mass"]]
        rows += [[text(k.name), text(k.joint), text(k.to), f"{k.length_m:.4f} m",
                  f"{k.mass_kg:.3f} kg"] for k in fig.links]
        rows.append(["total", "", "", f"{sum(k.length_m for k in fig.links):.4f} m",
                     f"{fig.total_mass_kg:.3f} kg"])
        lines += _table(rows, right={3, 4})
    lines.append(
        f"  reach             {fig.reach_inner_m:.4f} m <= |tip - base| <= "
        f"{fig.reach_outer_m:.4f} m, base {_vec(fig.base_m, 4)} m"
    )
    lines.append("                    (outer: the chain stretched out; inner: a lower bound of "
                 "the closest approach with the joint ranges)")
    if all(j.revolute for j in fig.joints):
        q_unit = "rad = " + _vec(np.degrees(fig.q), 2) + " deg"
    else:
        q_unit = "rad or m (per joint type)"
    lines.append(f"  q                 {_vec(fig.q, 4)} {q_unit} ({fig.q_source})")
    dist = float(np.linalg.norm(np.asarray(fig.fk_m) - np.asarray(fig.base_m)))
    lines.append(f"  fk(q)             {_vec(fig.fk_m, p)} m, {dist:.4f} m from the base")
    sing = "" if fig.sigma_min_m_per_rad >= fig.singularity_threshold_m_per_rad else (
        ": BELOW the threshold, q is too near a singularity")
    lines.append(
        f"  sigma_min(J)      {_small(fig.sigma_min_m_per_rad)} m/rad at q (singularity threshold "
        f"{fig.singularity_threshold_m_per_rad:g} m/rad){sing}"
    )
    if fig.path is not None:
        lines += _format_path(fig.path, fig.reach_inner_m, fig.reach_outer_m)
    return "\n".join(lines)


def _reach_word(ok: bool) -> str:
    return "in reach" if ok else "OUT OF REACH"


def _format_path(path: PathFigures, inner: float, outer: float) -> list[str]:
    p = POINT_DIGITS
    unit = "rad (joint-space)" if path.kind == "joint_waypoints" else "m"
    extra = f", {path.waypoints} waypoints" if path.waypoints else ""
    lines = [f"  path              {path.kind}, {path.length:.4f} {unit} long{extra}"]
    for pt in path.points:
        side = ""
        if not pt.in_reach:
            side = (f" (beyond {outer:.4f} m)" if pt.distance_m > outer
                    else f" (inside {inner:.4f} m)")
        lines.append(
            f"  {pt.label:<17} {_vec(pt.position_m, p)} m = {pt.note}, {pt.distance_m:.4f} m "
            f"from the base: {_reach_word(pt.in_reach)}{side}"
        )
    if path.stated_offset_m is not None:
        assert path.start_tolerance_m is not None  # set with stated_offset_m (inspect_problem)
        ok = path.stated_offset_m <= path.start_tolerance_m
        lines.append(
            f"  start offset      {path.stated_offset_m:.2e} m from the stated start to the path "
            f"start (solve accepts up to {path.start_tolerance_m * 1e3:g} mm)"
            + ("" if ok else ": TOO FAR, solve refuses it")
        )
    if path.distance_range_m is not None:
        lo, hi = path.distance_range_m
        inside = "inside" if path.distance_in_reach else "LEAVES"
        lines.append(
            f"  path distance     {lo:.4f} m to {hi:.4f} m from the base ({PATH_SAMPLES} points): "
            f"{inside} the reach annulus"
        )
    if path.waypoints_in_range is not None:
        lines.append(
            "  waypoints         "
            + ("all within the joint ranges" if path.waypoints_in_range
               else "SOME OUTSIDE the joint ranges")
        )
    return lines
