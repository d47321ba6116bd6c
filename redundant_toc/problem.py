"""What a problem file describes, checked: the :class:`Problem` and its :class:`PathSpec`.

Plain values, parsed nowhere here: :mod:`redundant_toc.io.problem` reads and checks a problem file
into them, the pipeline and the search take them. This module imports no stage, so that every
stage may name a problem without importing the parser.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import PathGeometryError, ProblemFileError

if TYPE_CHECKING:
    from .obstacles.obstacle import Obstacle
    from .paths.joint import WaypointJointPath
    from .search.settings import SearchSettings

#: the path kind that is a joint path already (no task path, no redundancy resolution)
JOINT_WAYPOINTS = "joint_waypoints"
#: the path kind that is a chain of [[path.segments]]
SEGMENTS = "segments"
#: the time-optimal solvers a problem may name
SOLVERS = ("bobrow", "slp", "toppra")


@dataclass(frozen=True)
class PathSpec:
    """The [path] table. Lengths in m, angle in rad.

    A line sets start (optional), direction and length; an arc start (optional), center, angle
    and (in space) axis; a waypoints path start (optional), points and blend_radius; a
    joint_waypoints path sets waypoints and, optionally, parameter. A pose task's path adds
    orientation ("fixed" or "slerp") and, for slerp, rotation.

    Attributes:
        axis: (3,) the axis of an arc in space (any length but 0).
        points: (K, m) Cartesian waypoints after the start, m.
        blend_radius: radius of the corner blends of a waypoints path, m.
        blend: "circular" (arcs) or "clothoid" (curvature-continuous, sized like arcs of
            that radius: jerk-limited motion passes them at speed).
        orientation: "fixed" or "slerp" for a pose task, None for a position task.
        rotation: (3,) rotation vector (world axes, rad) from the start orientation to the end
            one (slerp), None otherwise.
        start_speed, end_speed: path speed sd at the start and the end, in the path
            parameter's units per second (m/s on a task path, rad/s on a joint-waypoint path);
            0 (at rest) by default.
        segments: for kind "segments", the [[path.segments]] tables (lines, arcs, waypoint
            paths), each starting where the previous one ends; None otherwise.
        stop_between: the motion along the segments stops at every joint between two (else
            it passes them at speed, and the chain must be C1 there).
        waypoints: (K, n) joint angles, rad, one row per waypoint, K >= 2 (joint_waypoints only).
        parameter: (K,) strictly increasing path parameter at the waypoints, as written in the
            file (the path shifts it to start at 0); None for the cumulative joint-space chord
            length, rad.
    """

    kind: str
    start: tuple[float, ...] | None = None
    direction: tuple[float, ...] | None = None
    length: float | None = None
    center: tuple[float, ...] | None = None
    angle: float | None = None
    waypoints: tuple[tuple[float, ...], ...] | None = None
    parameter: tuple[float, ...] | None = None
    axis: tuple[float, ...] | None = None
    points: tuple[tuple[float, ...], ...] | None = None
    blend_radius: float | None = None
    blend: str = "circular"
    orientation: str | None = None
    rotation: tuple[float, ...] | None = None
    start_speed: float = 0.0
    end_speed: float = 0.0
    segments: tuple[PathSpec, ...] | None = None
    stop_between: bool = False


@dataclass(frozen=True)
class Problem:
    """A whole problem file, checked.

    Attributes:
        name: problem name (shown in output and plot titles).
        source: the file it was read from, or None.
        urdf: shipped model name, ``example-robot-data:NAME`` or URDF path (resolved against the
            file's folder).
        package_dirs: folders holding the packages of the URDF's ``package://`` URIs ([robot]
            package_dirs, resolved against the file's folder; ``--package-dir``), searched
            before ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH``.
        xacro_args: the arguments of a xacro ``urdf``, name -> value (text).
        tip_frame: end-effector frame name.
        task_axes: world axes of the task's position, e.g. (0, 1) for planar x-y.
        task: "position" or "pose" (position and orientation; task_axes are then x, y, z).
        locked_joints: joints held at their neutral value (not part of the arm).
        link_radii: the links' capsule radii for obstacle clearance: "collision", numbers (m,
            one per link), or None (0: the segments).
        path: the task path, or the joint waypoints (kind "joint_waypoints").
        joint_angles: initial joint angles q0, rad (the first waypoint of a joint_waypoints
            path).
        limits_kind: "constant" or "velocity_dependent".
        limits: torque limits T in N*m, or None for the URDF's effort limits.
        coefficient: k of the velocity-dependent limits, N*m*s/rad (scalar or per joint).
        velocity_limits: joint-velocity limits in rad/s from [velocity_limits], ``"urdf"`` when
            the table omits ``limits`` (the URDF's, or the limits file's), None without the
            table.
        acceleration_limits, jerk_limits, torque_rate_limits: per joint, rad/s^2, rad/s^3,
            N*m/s, from [acceleration_limits], [jerk_limits], [torque_rate_limits] (None
            without the table: the limits file's, if it gives them, else none).
        joint_limits: the joint-limits file of [robot] joint_limits (MoveIt's
            joint_limits.yaml convention), resolved against the problem file's folder, or None.
        apply_scaling_factors: apply the limits file's default velocity and acceleration
            scaling factors (MoveIt's per-request planning defaults; off by default).
        solver: "bobrow" or "toppra".
        grid_points: number of grid points of the path discretization.
        resolution: options of the pseudoinverse resolution (``ResolutionOptions`` fields).
        resolution_method: "pseudoinverse", "inverse_function" or "null_space".
        avoidance: options of the obstacle-avoiding resolutions (null_space_gain,
            conditioning_threshold, search_budget) that the file sets, and the coefficients
            (m, n) of ``null_space_spline`` in rad/m.
        obstacles: the [[obstacles]] tables.
        search: the [search] table (the time-optimal redundancy search of ``optimize``), or
            None without one.
        document: the parsed TOML the problem was built from, as it was read (a file is read
            once: ``optimize`` writes its winner file from this, not from the file on disk, which
            may have changed since), or None.
    """

    name: str
    path: PathSpec
    joint_angles: tuple[float, ...]
    source: Path | None = None
    urdf: str = "three_link_planar"
    package_dirs: tuple[Path, ...] = ()
    xacro_args: dict = field(default_factory=dict)
    tip_frame: str = "tip"
    task_axes: tuple[int, ...] = (0, 1)
    task: str = "position"
    locked_joints: tuple[str, ...] = ()
    link_radii: str | tuple[float, ...] | None = None
    limits_kind: str = "velocity_dependent"
    limits: tuple[float, ...] | None = None
    coefficient: tuple[float, ...] | float = 1.0
    velocity_limits: tuple[float, ...] | str | None = None
    acceleration_limits: tuple[float, ...] | None = None
    jerk_limits: tuple[float, ...] | None = None
    torque_rate_limits: tuple[float, ...] | None = None
    joint_limits: Path | None = None
    apply_scaling_factors: bool = False
    solver: str = "bobrow"
    grid_points: int = 1000
    resolution: dict = field(default_factory=dict)
    resolution_method: str = "pseudoinverse"
    avoidance: dict = field(default_factory=dict)
    obstacles: tuple[Obstacle, ...] = ()
    search: SearchSettings | None = None
    document: dict | None = field(default=None, compare=False, repr=False)

    @property
    def folder(self) -> Path | None:
        return None if self.source is None else self.source.parent


def joint_path_from_spec(
    spec: PathSpec, source: Path | str | None = None
) -> WaypointJointPath:
    """The joint path of a kind = "joint_waypoints" [path] table.

    Args:
        spec: a checked [path] table of kind "joint_waypoints" (:attr:`Problem.path`).
        source: the problem file (or a "where" text) for messages; None for "problem".

    Returns:
        The not-a-knot spline through ``spec.waypoints`` over ``spec.parameter`` (shifted to
        start at 0) or the joint-space chord length, rad.

    Raises:
        ProblemFileError: ``spec`` is not a joint_waypoints path, or the path refuses the
            waypoints or parameter (the message names path.waypoints or path.parameter).
    """
    where = source if isinstance(source, str) else str(source or "problem")
    if spec.kind != JOINT_WAYPOINTS or spec.waypoints is None:
        raise ProblemFileError(
            f"{where}: path.kind = {spec.kind!r} is a task path; only kind = "
            f"\"{JOINT_WAYPOINTS}\" (with path.waypoints) is a joint path already"
        )
    from .paths.joint import WaypointJointPath

    try:
        return WaypointJointPath(spec.waypoints, spec.parameter)
    except PathGeometryError as exc:
        # WaypointJointPath's messages start with the argument at fault
        key = "path.parameter" if str(exc).startswith("parameter") else "path.waypoints"
        raise ProblemFileError(f"{where}: {key}: {exc}") from None
