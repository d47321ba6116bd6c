r"""The whole pipeline for one problem: robot -> task path -> joint path -> dynamics -> solver ->
trajectory, and the report of what came out.

``build(problem)`` makes the robot, the task path (starting at fk(q0)), the limits and the joint
path; ``solve(problem)`` adds the time-optimal profile and the trajectory and measures it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from .constants import CONTROLLER_RATE_HZ, GRID_POINTS_RANGE, MAX_MAGNITUDE, MIN_PATH_LENGTH_M
from .constraints.base import Constraint, interval_ratio, of_type
from .constraints.joint_limits import JointAccelerationLimits, JointVelocityLimits
from .constraints.third_order import JointJerkLimits, TorqueRateLimits
from .constraints.torque import (
    ConstantTorqueLimits,
    TorqueLimits,
    VelocityDependentTorqueLimits,
    torque_bounds,
)
from .errors import (
    BoundarySpeedError,
    ConstraintError,
    JointLimitError,
    LimitsExceededError,
    OptionError,
    PathGeometryError,
    ProblemFileError,
    RedundantTocError,
    SolverError,
    TorqueInfeasibleError,
    WorkspaceError,
    fmt_q,
)
from .model.robot import RobotModel
from .obstacles.obstacle import Obstacle
from .paths.chain import ChainedTaskPath
from .paths.joint import JointPath, TailJointPath, WaypointJointPath
from .paths.spatial import BlendedWaypointPath, PosePath
from .paths.task import ArcPath, LinePath, TaskPath
from .problem import JOINT_WAYPOINTS, SEGMENTS, SOLVERS, Problem, joint_path_from_spec
from .redundancy.base import reach_annulus
from .redundancy.pseudoinverse import ResolutionOptions, resolve_pseudoinverse
from .redundancy.resolve import AvoidanceResult, resolve_with_obstacles
from .resources import resolve_urdf
from .solver import TimeOptimalResult, check_rate, time_optimal
from .timing.result import BobrowOptions
from .trajectory import Trajectory, TrajectorySample

#: an explicit path start farther than this from fk(q0) is refused, in m
START_TOLERANCE_M = 5e-3



@dataclass(frozen=True)
class Parts:
    """What a problem builds before any timing is computed.

    Attributes:
        problem: the problem.
        robot: the arm.
        task_path: r(s), starting at fk(q0); None for a joint-waypoint path.
        constraints: every constraint of the problem, what the solver is given
            (:func:`make_constraints`): the torque limits, the joint-velocity limits (when
            given), then the acceleration, jerk and torque-rate limits.
        joint_path: q(s) of the redundancy resolution.
        start_offset_m: |stated start - fk(q0)| in m, or None when no start was stated.
        resolve_time_s: wall time of the redundancy resolution, s.
        obstacles: obstacles in the task plane (empty without any), with the constants of the
            inverse-kinematic function that were used (found ones included).
        resolution_method: "pseudoinverse", "inverse_function" or "null_space".
        avoidance: clearance and chosen constants (None without obstacles).
        load_time_s: wall time of loading the robot, s.
        build_time_s: wall time of the whole :func:`build` (robot, path, checks, resolution), s.
    """

    problem: Problem
    robot: RobotModel
    task_path: TaskPath | None
    constraints: tuple[Constraint, ...]
    joint_path: JointPath
    start_offset_m: float | None
    resolve_time_s: float
    obstacles: tuple[Obstacle, ...] = ()
    resolution_method: str = "pseudoinverse"
    avoidance: AvoidanceResult | None = None
    load_time_s: float = 0.0
    build_time_s: float = 0.0


def make_limits(problem: Problem, robot: RobotModel) -> TorqueLimits:
    """Torque limits of the problem (the URDF's effort limits when none are given)."""
    n = robot.nq
    where = problem.source or "problem"
    T = np.asarray(problem.limits if problem.limits is not None else robot.joints.effort_nm)
    if T.shape != (n,):
        raise ProblemFileError(
            f"{where}: torque_limits.limits has {T.shape[0]} values but {robot.name} has {n} joints"
        )
    if not np.all((T > 0.0) & (T <= MAX_MAGNITUDE)):
        raise ProblemFileError(
            f"{where}: torque limits must be positive and at most {MAX_MAGNITUDE:g} N*m; the "
            f"URDF gives {T.tolist()} N*m, set torque_limits.limits"
        )
    if problem.limits_kind == "constant":
        return ConstantTorqueLimits(T)
    k = np.broadcast_to(np.asarray(problem.coefficient, dtype=float), (n,)) if np.ndim(
        problem.coefficient
    ) == 0 else np.asarray(problem.coefficient, dtype=float)
    if k.shape != (n,):
        raise ProblemFileError(
            f"{where}: torque_limits.coefficient has {k.shape[0]} values but {robot.name} has "
            f"{n} joints"
        )
    return VelocityDependentTorqueLimits(T, k)


def make_velocity_limits(problem: Problem, robot: RobotModel) -> JointVelocityLimits | None:
    """Joint-velocity limits of the problem's [velocity_limits] table (None without one).

    Raises:
        ProblemFileError: naming velocity_limits.limits.
    """
    given = problem.velocity_limits
    if given is None:
        return None
    where = problem.source or "problem"
    values = robot.joints.velocity_rad_s if given == "urdf" else np.asarray(given, dtype=float)
    origin = "the URDF's velocity limits" if given == "urdf" else "velocity_limits.limits"
    try:
        limits = JointVelocityLimits(values)
    except ConstraintError as exc:
        raise ProblemFileError(f"{where}: {origin}: {exc}") from None
    if limits.limits.shape[0] != robot.nq:
        raise ProblemFileError(
            f"{where}: velocity_limits.limits has {limits.limits.shape[0]} values but "
            f"{robot.name} has {robot.nq} joints"
        )
    return limits


def make_constraints(problem: Problem, robot: RobotModel) -> tuple[Constraint, ...]:
    """Every constraint of the problem: the torque limits (:func:`make_limits`), the
    joint-velocity limits ([velocity_limits], else the limits file's; none without either),
    then the acceleration, jerk and torque-rate limits (:func:`make_rate_limits`).

    Raises:
        ProblemFileError: a table's limits are refused.
    """
    torque = make_limits(problem, robot)
    from_file, rate_limits = make_rate_limits(problem, robot)
    velocity = make_velocity_limits(problem, robot)
    if problem.velocity_limits == "urdf" and from_file is not None:
        velocity = from_file   # the table without values: the file's (scaled when asked)
    table = robot.joint_limits_table
    gives = table is not None and any(
        v.max_velocity is not None for name, v in table.joints.items()
        if name in robot.joints.names)
    if velocity is None and gives:   # a file that gives velocities applies them
        velocity = from_file
    return (torque, *(() if velocity is None else (velocity,)), *rate_limits)


def make_robot(problem: Problem) -> RobotModel:
    """The problem's arm: its URDF (or xacro, with its package folders and xacro arguments),
    tip frame, task and locked joints; with [robot] joint_limits,
    the limits file's joint ranges, effort and velocity limits over the URDF's (the file is read
    once here and kept as the robot's ``joint_limits_table``).

    Raises:
        UrdfError: the URDF, the tip frame or a locked joint is refused.
        LimitsFileError: the limits file is refused.
    """
    pose = problem.task == "pose"  # a position task is named by its axes alone
    urdf = resolve_urdf(problem.urdf, problem.folder)
    robot = RobotModel(
        urdf, problem.tip_frame,
        None if pose else problem.task_axes, task="pose" if pose else None,
        locked_joints=problem.locked_joints, link_radii=problem.link_radii,
        package_dirs=problem.package_dirs, xacro_args=problem.xacro_args or None,
    )
    if problem.joint_limits is None:
        return robot
    from .constraints.limit_set import load_joint_limits, position_limits
    from .model.limits_file import read_joint_limits
    from .model.robot import JointInfo

    table = read_joint_limits(problem.joint_limits)
    lower, upper = position_limits(table, robot)
    given = load_joint_limits(table, robot)   # unscaled: the robot's own limits
    effort = next(c.tau_max for c in given if isinstance(c, ConstantTorqueLimits))
    velocity = next((c.limits for c in given if isinstance(c, JointVelocityLimits)),
                    robot.joints.velocity_rad_s)
    joints = JointInfo(robot.joints.names, lower, upper, np.array(effort), np.array(velocity))
    return robot.with_joint_limits(joints, str(problem.joint_limits), table)


#: the limits beyond torque and velocity: their problem-file tables and report fields are named
#: ``<name>_limits``
RATE_LIMITS = (("acceleration", JointAccelerationLimits), ("jerk", JointJerkLimits),
               ("torque_rate", TorqueRateLimits))


def make_rate_limits(problem: Problem, robot: RobotModel
                     ) -> tuple[JointVelocityLimits | None, tuple[Constraint, ...]]:
    """The limits beyond torque: the joint-velocity limits of a limits file (the file's over
    the URDF's, scaled when [robot] apply_scaling_factors is set; None without a file) and the
    acceleration, jerk and torque-rate limits, each from its problem-file table, else from the
    limits file, else none.

    Raises:
        ProblemFileError: a table's limits are not one per joint.
    """
    where = problem.source or "problem"
    from_file: list[Constraint] = []
    if robot.joint_limits_table is not None:
        from .constraints.limit_set import load_joint_limits

        from_file = load_joint_limits(robot.joint_limits_table, robot,
                                      problem.apply_scaling_factors)
    out: list[Constraint] = []
    for name, cls in RATE_LIMITS:
        key = f"{name}_limits"
        values = getattr(problem, key)
        if values is None:
            out += of_type(from_file, cls)   # the file gives at most one of each
            continue
        if len(values) != robot.nq:
            raise ProblemFileError(
                f"{where}: {key}.limits has {len(values)} values but {robot.name} has "
                f"{robot.nq} joints ({', '.join(robot.joints.names)})")
        try:
            out.append(cls(values))
        except ConstraintError as exc:
            raise ProblemFileError(f"{where}: {key}.limits: {exc}") from None
    return next(iter(of_type(from_file, JointVelocityLimits)), None), tuple(out)


def make_task_path(problem: Problem, start: np.ndarray,
                   start_rotation: np.ndarray | None = None) -> TaskPath:
    """The problem's task path, starting at ``start`` (m); for a pose task (``start_rotation``,
    the tip's orientation at q0) with the orientation of path.orientation.

    Raises:
        PathGeometryError: the path is ill-defined (blends that do not fit, ...).
    """
    spec = problem.path
    where = problem.source or "problem"
    if spec.kind == SEGMENTS:
        assert spec.segments is not None  # a segments path has them (the problem loader)
        paths: list[TaskPath] = []
        for k, seg in enumerate(spec.segments, 1):
            at = start if not paths else paths[-1].end
            try:
                paths.append(_single_path(seg, at))
            except PathGeometryError as exc:
                raise PathGeometryError(f"{where}: [[path.segments]] {k}: {exc}") from None
        try:
            return ChainedTaskPath(paths, check_c1=not spec.stop_between)
        except PathGeometryError as exc:
            raise PathGeometryError(f"{where}: [path]: {exc}", s_m=exc.s_m) from None
    try:
        path = _single_path(spec, start)
        if start_rotation is not None:
            path = PosePath(path, start_rotation, spec.rotation)
    except PathGeometryError as exc:
        raise PathGeometryError(f"{where}: [path]: {exc}") from None
    return path


def _single_path(spec, start: np.ndarray) -> TaskPath:
    """The line, arc or waypoints path of a [path] (or [[path.segments]]) table from ``start``."""
    if spec.kind == "line":
        return LinePath(start, spec.direction, spec.length)
    if spec.kind == "waypoints":
        return BlendedWaypointPath(start, spec.points, spec.blend_radius, spec.blend)
    return ArcPath(start, spec.center, spec.angle, spec.axis)


def check_joint_ranges(where, robot: RobotModel, q0: np.ndarray) -> None:
    """Refuse initial joint angles outside the URDF's joint ranges.

    Raises:
        ProblemFileError: naming the key, the value (rad and deg) and the range.
    """
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    for i, (q, lo, hi) in enumerate(zip(q0, lower, upper)):
        if not lo <= q <= hi:
            raise ProblemFileError(
                f"{where}: initial.joint_angles[{i}] = {q:.6g} rad ({np.degrees(q):.6g} deg) is "
                f"outside the range of {robot.joints.names[i]}, [{lo:.6g}, {hi:.6g}] rad "
                f"([{np.degrees(lo):.1f}, {np.degrees(hi):.1f}] deg, from the URDF); give an "
                f"angle inside it", joint=robot.joints.names[i],
            )


def resolution_keys(parameters: Sequence[str]) -> str:
    """The problem-file keys of the redundancy resolution's parameters, as advice:
    ``("method", "null_space_gain")`` -> ``"(redundancy.method, redundancy.null_space_gain)"``."""
    return "(" + ", ".join(f"redundancy.{name}" for name in parameters) + ")"


def check_stated_start(where, robot: RobotModel, start: np.ndarray) -> None:
    """Refuse a stated path start that the arm cannot reach at all.

    Raises:
        WorkspaceError: naming path.start, its distance from the base and the reachable shell.
    """
    inner, outer = reach_annulus(robot)
    dist = float(np.linalg.norm(start - robot.base_position()))
    if not inner <= dist <= outer:
        side = f"beyond the reach of {outer:.4f} m" if dist > outer else (
            f"closer than the tip can come ({inner:.4f} m with its joint ranges)")
        raise WorkspaceError(
            f"{where}: path.start {start.tolist()} m (s = 0) is {dist:.4g} m from the base, "
            f"{side}; give a start the arm can reach (or drop path.start: the path starts at "
            f"fk(initial.joint_angles))"
        )


def task_path_of(problem: Problem, robot: RobotModel) -> tuple[np.ndarray, TaskPath, float | None]:
    """The start configuration q0 (n,), rad, the task path from fk(q0), and the stated start's
    offset from it (m, None when no start is stated): the part of :func:`build` before the
    redundancy is resolved.

    Raises:
        RedundantTocError: the joint angles, start point or path are refused.
    """
    where = problem.source or "problem"
    q0 = np.asarray(problem.joint_angles, dtype=float)
    if q0.shape != (robot.nq,):
        raise ProblemFileError(
            f"{where}: initial.joint_angles has {q0.shape[0]} values but {robot.name} has "
            f"{robot.nq} joints ({', '.join(robot.joints.names)})"
        )
    check_joint_ranges(where, robot, q0)
    start = robot.fk(q0)
    offset = None
    if problem.path.start is not None:
        check_stated_start(where, robot, np.asarray(problem.path.start, dtype=float))
        offset = float(np.linalg.norm(np.asarray(problem.path.start) - start))
        if offset > START_TOLERANCE_M:
            raise PathGeometryError(
                f"{where}: path.start {list(problem.path.start)} m is {offset * 1e3:.2f} mm from "
                f"fk(initial.joint_angles) = {np.round(start, 6).tolist()} m (tolerance "
                f"{START_TOLERANCE_M * 1e3:g} mm); fix the start or the joint angles, or drop "
                f"path.start"
            )
    task_path = make_task_path(
        problem, start, robot.tip_rotation(q0) if robot.task == "pose" else None)
    if task_path.length < MIN_PATH_LENGTH_M:
        fix = "raise path.angle" if problem.path.kind == "arc" else "raise path.length"
        raise PathGeometryError(
            f"{where}: the path is {task_path.length:.3g} m long; it must be at least "
            f"{MIN_PATH_LENGTH_M:g} m: {fix}"
        )
    return q0, task_path, offset


def build(problem: Problem, robot: RobotModel | None = None,
          progress: bool | None = None) -> Parts:
    """Robot, task path, limits and joint path of a problem.

    Args:
        problem: the problem.
        robot: its arm when already built (:func:`make_robot` of the same problem).
        progress: progress bar of a search for obstacle constants (None: on a terminal only).

    Raises:
        RedundantTocError: the URDF, joint angles, start point or path are refused.
    """
    t_load = time.perf_counter()
    robot = make_robot(problem) if robot is None else robot
    load_time = time.perf_counter() - t_load
    if problem.path.kind == JOINT_WAYPOINTS:
        return replace(_build_joint_path(problem, robot), load_time_s=load_time,
                       build_time_s=time.perf_counter() - t_load)
    q0, task_path, offset = task_path_of(problem, robot)
    constraints = make_constraints(problem, robot)
    options = replace(ResolutionOptions(), **problem.resolution)
    t0 = time.perf_counter()
    avoidance = None
    try:
        if problem.obstacles or problem.resolution_method != "pseudoinverse":
            avoidance = resolve_with_obstacles(
                robot, task_path, q0, problem.obstacles, problem.resolution_method, options,
                progress=progress, **problem.avoidance,
            )
            joint_path = avoidance.joint_path
        else:
            joint_path = resolve_pseudoinverse(robot, task_path, q0, options)
    except RedundantTocError as exc:  # the problem-file layer names the keys to change
        if not exc.parameters:
            raise
        raise exc.advised(resolution_keys(exc.parameters)) from None
    return Parts(
        problem, robot, task_path, constraints, joint_path, offset, time.perf_counter() - t0,
        obstacles=() if avoidance is None else avoidance.obstacles,
        resolution_method=problem.resolution_method,
        avoidance=avoidance,
        load_time_s=load_time,
        build_time_s=time.perf_counter() - t_load,
    )


#: a joint-waypoint spline is checked against the joint ranges at this many points
RANGE_CHECK_POINTS = 2001


def _build_joint_path(problem: Problem, robot: RobotModel) -> Parts:
    """Parts of a problem whose path is a joint-waypoint spline (no task path, no resolution)."""
    where = problem.source or "problem"
    t0 = time.perf_counter()
    joint_path = joint_path_from_spec(problem.path, problem.source)
    if joint_path.dof != robot.nq:
        raise ProblemFileError(
            f"{where}: path.waypoints rows have {joint_path.dof} values but {robot.name} has "
            f"{robot.nq} joints ({', '.join(robot.joints.names)})"
        )
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    for k, w in enumerate(joint_path.waypoints):
        bad = np.nonzero((w < lower) | (w > upper))[0]
        if bad.size:
            i = int(bad[0])
            raise ProblemFileError(
                f"{where}: path.waypoints[{k}][{i}] = {w[i]:.6g} rad is outside the range of "
                f"{robot.joints.names[i]}, [{lower[i]:.6g}, {upper[i]:.6g}] rad (from the URDF); "
                f"give a waypoint inside it", joint=robot.joints.names[i],
            )
    s = np.linspace(0.0, joint_path.length, RANGE_CHECK_POINTS)
    q = joint_path.q(s)
    over = (q < lower) | (q > upper)
    if over.any():
        k, i = (int(x) for x in np.argwhere(over)[0])
        raise JointLimitError(
            f"{where}: the spline through path.waypoints leaves the range of "
            f"{robot.joints.names[i]} ([{lower[i]:.6g}, {upper[i]:.6g}] rad) at s = {s[k]:.4f} rad "
            f"(q = {fmt_q(q[k])}) between waypoints; add a waypoint there or move the waypoints "
            f"away from the joint limit", s_m=s[k], q_rad=q[k], joint=robot.joints.names[i],
        )
    return Parts(problem, robot, None, make_constraints(problem, robot), joint_path, None,
                 time.perf_counter() - t0, resolution_method="none")


@dataclass(frozen=True)
class Solution:
    """A solved problem.

    Attributes:
        parts: what :func:`build` made.
        result: the time-optimal motion: its solver, grid, path dynamics, profile, trajectory
            and wall times (:class:`~redundant_toc.solver.TimeOptimalResult`).
        report: the measured summary.
    """

    parts: Parts
    result: TimeOptimalResult
    report: Report

    @property
    def trajectory(self) -> Trajectory:
        """The trajectory, ``result.trajectory`` (sample it at any t)."""
        return self.result.trajectory


@dataclass(frozen=True)
class Report:
    """What the CLI prints and ``--json`` writes (SI units in the names).

    ``grid_points`` is the grid finally used; ``grid_points_requested`` the one asked for (the
    solver refines the grid when the output, resampled at 1 kHz, would overshoot a torque bound by
    more than 0.1 %, see :mod:`.time_optimal`). ``check_rate_hz`` is the resampling rate of the
    path error and torque ratios: 1 kHz, lower for motions longer than 5 s (at most 5000
    samples). ``max_torque_ratio`` (and the other ``max_*_ratio``) are the largest over those
    samples and the instants they cannot see (:mod:`redundant_toc.features`: the path's
    breakpoints, knots and blends, the switches and the grid points); above 1.001 the solve is
    refused (:class:`~redundant_toc.errors.LimitsExceededError`), never reported.

    The obstacle fields (None without obstacles): ``min_clearance_m``, the smallest distance from
    any link segment to any obstacle circle along the motion; ``clearance_by_link_m``, each link's
    smallest; ``clearance_where``, per link the obstacle (1-based), s_m, t_s and q_rad where it
    occurs; ``obstacles``, centre, radius and the constants of F used; ``obstacle_search``, what
    the search for omitted constants did.

    ``task`` is "pose" or the position task's axes ("xy", "xyz"); ``max_orientation_error_rad``
    (pose tasks only) the largest |log3(R_d R^T)| at the check rate; ``holding_torque_ratio``
    the holding torque's share of the torque budget (:func:`holding_torque_ratio`; 0 on the
    gravity-free reference arm).

    ``solver`` is the solver that ran: "bobrow", "toppra", or "slp" (the third-order solver,
    which [solver] method = "bobrow" picks when jerk or torque-rate limits are given);
    ``second_order_bound_s`` its lower bound, the second-order optimum under the same velocity,
    acceleration and torque limits. ``acceleration_limits``, ``jerk_limits``,
    ``torque_rate_limits`` describe those limits (absent when not applied), and
    ``max_acceleration_ratio``, ``max_jerk_ratio``, ``max_torque_rate_ratio`` are the largest
    |value| / limit, exact at the check rate or as the controller sees it, whichever is larger.
    ``controller_check`` is the stream a controller at 1 kHz receives (rows at t_k = k / rate,
    the motion slowed by ``time_scale`` to end on a period) measured by its differences
    (:mod:`redundant_toc.stream`): rate_hz, rows, duration_s, time_scale, and per limit the
    ratio and (t_s, joint) where it is largest. ``limits_file`` is the [robot] joint_limits file
    and ``scaling_factors`` what became of its default scaling factors.

    ``start_speed`` and ``end_speed`` are the path speeds sd at the ends (in
    ``path_parameter_unit`` per second; absent when the motion starts and ends at rest);
    ``from_s`` the s on the whole path from which the rest was re-timed (``--from-s``), the
    report's path, times and joint angles being then those of the rest. ``segments`` (a chain of
    [[path.segments]]) lists per segment its kind, ``s_start_m``, ``s_end_m``, ``t_start_s``,
    ``t_end_s`` and ``duration_s``; ``stop_between`` whether the motion stops at the joints.
    """

    name: str
    solver: str
    grid_points: int
    torque_limits: str
    duration_s: float
    switches: list
    start_point_m: list
    stated_start_m: list | None
    start_offset_m: float | None
    end_point_m: list
    initial_joint_angles_rad: list
    final_joint_angles_rad: list
    max_path_error_m: float | None
    joint_path_max_task_error_m: float | None
    max_torque_ratio: float
    min_bang_bang_ratio: float
    max_velocity_ratio: float | None
    velocity_limits: str | None
    path_parameter_unit: str
    solve_time_s: float
    resolve_time_s: float
    load_time_s: float
    compiled_load_time_s: float
    check_time_s: float
    total_time_s: float
    path: str
    resolution_method: str = "pseudoinverse"
    min_clearance_m: float | None = None
    clearance_by_link_m: list | None = None
    clearance_where: list | None = None
    obstacles: list | None = None
    obstacle_search: dict | None = None
    grid_points_requested: int | None = None
    check_rate_hz: float = CONTROLLER_RATE_HZ
    max_orientation_error_rad: float | None = None
    holding_torque_ratio: float | None = None
    task: str = "xy"
    acceleration_limits: str | None = None
    jerk_limits: str | None = None
    torque_rate_limits: str | None = None
    max_acceleration_ratio: float | None = None
    max_jerk_ratio: float | None = None
    max_torque_rate_ratio: float | None = None
    second_order_bound_s: float | None = None
    controller_check: dict | None = None
    limits_file: str | None = None
    scaling_factors: str | None = None
    start_speed: float | None = None
    end_speed: float | None = None
    from_s: float | None = None
    segments: list | None = None
    stop_between: bool | None = None

    #: keys left out of the JSON when they do not apply (None)
    OPTIONAL = ("max_velocity_ratio", "velocity_limits", "max_orientation_error_rad",
                "acceleration_limits", "jerk_limits", "torque_rate_limits",
                "max_acceleration_ratio", "max_jerk_ratio", "max_torque_rate_ratio",
                "second_order_bound_s", "limits_file", "scaling_factors", "start_speed",
                "end_speed", "from_s", "segments", "stop_between")

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for key in self.OPTIONAL:
            if d[key] is None:
                del d[key]
        return d


def _rate_fields(parts: Parts, result: TimeOptimalResult, sample: TrajectorySample) -> dict:
    """The report's fields on the acceleration, jerk and torque-rate limits, the second-order
    bound, the controller's view and the limits file."""
    out: dict = {}
    cc = result.controller
    for name, cls in RATE_LIMITS:
        for c in of_type(parts.constraints, cls):   # a problem gives at most one of each
            out[f"{name}_limits"] = c.describe()
            exact = max((s.max_ratio(c.kind) for s in (sample, result.features)
                         if s is not None and c.kind in s.ratios), default=0.0)
            seen = cc.ratios.get(c.kind, 0.0) if cc is not None else 0.0
            out[f"max_{name}_ratio"] = float(np.fmax(exact, seen)) if np.isfinite(
                [exact, seen]).all() else float("nan")   # NaN is reported, and refused below
    if result.lower_bound_s is not None:
        out["second_order_bound_s"] = result.lower_bound_s
    if cc is not None:
        out["controller_check"] = {
            "rate_hz": cc.rate_hz, "rows": cc.rows, "duration_s": cc.duration_s,
            "time_scale": cc.time_scale,
            "ratios": {k: {"max_ratio": v, "t_s": cc.worst[k][0],
                           "joint": parts.robot.joints.names[cc.worst[k][1]]}
                       for k, v in cc.ratios.items()},
        }
    table = parts.robot.joint_limits_table
    if table is not None:
        from .constraints.limit_set import describe_scaling

        out["limits_file"] = str(table.source)
        out["scaling_factors"] = describe_scaling(table, parts.problem.apply_scaling_factors)
    return out


def _describe(constraints: Sequence[Constraint]) -> str:
    """The constraints' one-line descriptions, joined by "; " ("" for none)."""
    return "; ".join(c.describe() for c in constraints)


def load_compiled() -> None:
    """Import the compiled phase-plane core now (an extension module, built at install), so that
    a caller can time its loading apart from the solve."""
    from .timing import compiled  # noqa: F401


def describe_path(parts: Parts) -> str:
    """One line on the path: the task path's, or the joint-waypoint spline's."""
    if parts.task_path is not None:
        return parts.task_path.describe()
    path = parts.joint_path
    rest = ""
    if isinstance(path, TailJointPath):  # re-timed from a state: the rest of the spline
        rest = f", the rest from s = {path.offset_m:.4f}"
        path = path.parent
    if not isinstance(path, WaypointJointPath):
        return f"joint path, s in rad, length {path.length:.4f}{rest}"
    return (f"joint-space spline through {path.waypoints.shape[0]} waypoints, s in rad "
            f"(chord length or the given parameter), length {path.length:.4f}{rest}")


def measure(parts: Parts, sample: TrajectorySample):
    """Path error and constraint ratios of a resampled trajectory.

    Returns:
        max |fk(q(t)) - r(s(t))| in m (None on a joint path), the largest torque ratio, and the
        smallest over samples of the largest ratio over every constraint's rows (>= 0.999 means
        some limit binds at every instant: bang-bang, or sliding along a velocity limit).
    """
    if parts.task_path is None:
        err = None
    else:
        err = float(np.linalg.norm(
            parts.robot.fk_many(sample.q) - parts.task_path.position(_on_path(parts, sample)),
            axis=1).max())
    return err, sample.max_ratio("torque"), sample.min_active_ratio()


def orientation_error(parts: Parts, sample: TrajectorySample) -> float | None:
    """Largest |log3(R_d(s(t)) R(q(t))^T)| (rad) of a pose task over the samples; None for a
    position task or a joint path."""
    if parts.task_path is None or not parts.task_path.has_orientation:
        return None
    from .redundancy.base import max_orientation_error

    return max_orientation_error(parts.robot, parts.task_path, _on_path(parts, sample), sample.q)


def _stops(parts: Parts, problem: Problem) -> tuple[float, ...]:
    """Where the motion stops: the chain's joints with path.stop_between (on the rest of the
    path from its offset), else nowhere."""
    chain = parts.task_path
    if not (isinstance(chain, ChainedTaskPath) and problem.path.stop_between):
        return ()
    offset = getattr(parts.joint_path, "offset_m", 0.0)
    return tuple(j - offset for j in chain.joints if j > offset + 1e-12)


def segment_table(parts: Parts, profile) -> list | None:
    """Per segment of a chained task path: its kind, where it starts and ends (s, m), when the
    motion passes there (s) and its duration; None for a single path."""
    chain = parts.task_path
    if not isinstance(chain, ChainedTaskPath):
        return None
    from .obstacles.clearance import time_at

    offset = getattr(parts.joint_path, "offset_m", 0.0)
    edges = [0.0, *chain.joints, chain.length]
    # a motion that stops at the joints: its pieces' own start times, exact
    starts = dict(zip(np.round(getattr(profile, "offsets", []), 12).tolist() + [None],
                      getattr(profile, "starts", [])))

    def passes(x):
        local = max(x - offset, 0.0)
        if x >= chain.length:
            return float(profile.duration_s)
        return float(starts.get(round(local, 12), time_at(profile, local)))

    rows = []
    for k, seg in enumerate(chain.segments):
        lo, hi = edges[k], edges[k + 1]
        if hi <= offset:
            continue   # before the state a re-timing starts from
        t0, t1 = passes(lo), passes(hi)
        rows.append({"segment": k + 1, "kind": seg.kind, "s_start_m": lo, "s_end_m": hi,
                     "t_start_s": t0, "t_end_s": t1, "duration_s": t1 - t0})
    return rows


def _on_path(parts: Parts, sample: TrajectorySample) -> np.ndarray:
    """The samples' s on the whole task path (the rest of a path starts at its offset)."""
    return sample.s + getattr(parts.joint_path, "offset_m", 0.0)


def _rest_of(parts: Parts, s: float, sd: float) -> tuple[Parts, float]:
    """``parts`` on the rest of the joint path from s, and the start speed sd there.

    Raises:
        OptionError: s or sd not a finite number, sd < 0.
        BoundarySpeedError: s not inside the path.
    """
    from .retiming import State, _check_on_path, _finite
    from .timing.bobrow import boundary_speed

    state = State(_finite(s, "s (--from-s)"), boundary_speed(sd, "state's (--from-sd)"))
    _check_on_path(parts.joint_path, state, "re-time")
    return replace(parts, joint_path=TailJointPath(parts.joint_path, state.s_m)), state.sd_m_per_s


def holding_torque_ratio(parts: Parts, sample: TrajectorySample) -> float:
    r"""The holding torque's share of the torque budget: the largest over the samples and joints
    of |g_i(q) - mid_i| / half-width_i of the torque bounds at rest that every torque limit
    allows (for limits +/-T_i: |g_i(q)| / T_i); 0 for an arm on which gravity exerts no
    torque."""
    q = np.atleast_2d(sample.q)
    g = np.array([parts.robot.gravity(qi) for qi in q])
    torque = of_type(parts.constraints, TorqueLimits)
    return float(np.max(interval_ratio(g, *torque_bounds(torque, q, np.zeros_like(q)))))


def solve(
    problem: Problem,
    solver: str | None = None,
    grid_points: int | None = None,
    parts: Parts | None = None,
    options: BobrowOptions = BobrowOptions(),
    from_state: tuple[float, float] | None = None,
) -> Solution:
    """Solve a problem end to end and measure the result.

    Args:
        problem: the problem.
        solver: "bobrow" or "toppra" (default: the problem's).
        grid_points: grid size (default: the problem's).
        parts: reuse what :func:`build` already made for this problem.
        options: integration tolerances of the phase-plane solver.
        from_state: (s, sd): time the rest of the path from this state (path position and
            speed) instead of the whole path from its start speed (a re-timing,
            :func:`redundant_toc.retime`); the report's path, times and joint angles are then
            the rest's.

    Raises:
        RedundantTocError: the problem is refused or cannot be solved.
    """
    t_start = time.perf_counter()
    solver = solver or problem.solver
    if solver not in SOLVERS:
        raise ProblemFileError(f"solver must be one of {', '.join(SOLVERS)}; got {solver!r}")
    grid_points = problem.grid_points if grid_points is None else grid_points
    lo, hi = GRID_POINTS_RANGE
    if isinstance(grid_points, bool) or not isinstance(grid_points, (int, np.integer)) or not (
        lo <= grid_points <= hi
    ):
        raise OptionError(
            f"the grid size (--grid-points, solver.grid_points) must be an integer in "
            f"[{lo}, {hi}]; got {grid_points!r}"
        )
    grid_points = int(grid_points)
    built_before_s = 0.0 if parts is None else parts.build_time_s  # else timed from t_start
    parts = parts or build(problem)
    sd_start, sd_end = problem.path.start_speed, problem.path.end_speed
    if from_state is not None:
        parts, sd_start = _rest_of(parts, *from_state)
    robot, path = parts.robot, parts.joint_path
    velocity = of_type(parts.constraints, JointVelocityLimits)
    compiled_load = 0.0
    if solver == "bobrow":  # timed apart: loading the compiled core is a per-process cost
        t_load = time.perf_counter()
        load_compiled()
        compiled_load = time.perf_counter() - t_load
    try:
        result = time_optimal(robot, path, parts.constraints, grid_points, solver, options,
                              CONTROLLER_RATE_HZ, sd_start=sd_start, sd_end=sd_end,
                              stops=_stops(parts, problem))
    except BoundarySpeedError as exc:   # the problem-file layer names the key to change
        if from_state is not None and exc.end == "start":
            from .retiming import State, _state_error

            # the rest of the path (_rest_of)
            err = _state_error(exc, State(cast(TailJointPath, path).offset_m, sd_start), "re-time")
            raise BoundarySpeedError(f"{err} (--from-s, --from-sd)", s_m=err.s_m, end="state",
                                     sd_m_per_s=sd_start, limit_m_per_s=err.limit_m_per_s,
                                     reason=err.reason) from None
        key = "path.start_speed" if exc.end == "start" else "path.end_speed"
        raise BoundarySpeedError(f"{exc} ({key})", s_m=exc.s_m, end=exc.end,
                                 sd_m_per_s=exc.sd_m_per_s, limit_m_per_s=exc.limit_m_per_s,
                                 reason=exc.reason) from None
    except ConstraintError as exc:
        hint = ' (set [torque_limits] kind = "constant")' if solver == "toppra" else ""
        raise ProblemFileError(f"{problem.source or 'problem'}: {exc}{hint}") from None
    except LimitsExceededError as exc:  # the problem-file layer names the keys to change
        keys = ["solver.grid_points (--grid-points)"]
        if problem.path.kind == "waypoints":
            keys.append("path.blend_radius")
        if solver == "toppra":
            keys.append("--solver bobrow")
        raise exc.advised(f"({', '.join(keys)})") from None
    except TorqueInfeasibleError as exc:  # the problem-file layer names the key to change
        raise TorqueInfeasibleError(
            f"{exc} (torque_limits.limits)", s_m=exc.s_m, q_rad=exc.q_rad, failure=exc.failure,
            row=exc.row, holding=exc.holding, bounds=exc.bounds,
        ) from None
    trajectory = result.trajectory
    rate = check_rate(trajectory.duration_s, CONTROLLER_RATE_HZ)
    sample = result.check  # already resampled at this rate by the solver's check
    assert sample is not None  # time_optimal always checks
    path_err, ratio, bang = measure(parts, sample)
    if result.features is not None:   # the instants the resampling cannot see count too
        ratio = max(ratio, result.features.max_ratio("torque"))
    orient_err = orientation_error(parts, sample)
    q_end = path.q_end
    clearance = {}
    if parts.avoidance is not None:   # over the whole path; timed only when it is the whole
        clearance = parts.avoidance.report_fields(
            trajectory.profile if from_state is None else None)
    rate_fields = _rate_fields(parts, result, sample)
    offset = getattr(path, "offset_m", 0.0)
    report = Report(
        name=problem.name,
        solver=result.solver,
        grid_points=result.grid_points,
        torque_limits=_describe(of_type(parts.constraints, TorqueLimits)),
        duration_s=trajectory.duration_s,
        switches=[
            {"s_m": sw.s_m + offset, "t_s": sw.t_s, "sd_m_per_s": sw.sd_m_per_s,
             "kind": sw.kind.value}
            for sw in result.profile.switches   # s on the whole path (the rest's starts at offset)
        ],
        start_point_m=robot.fk(path.q_start).tolist(),
        stated_start_m=(None if problem.path.start is None or from_state is not None
                        else list(problem.path.start)),
        start_offset_m=None if from_state is not None else parts.start_offset_m,
        end_point_m=robot.fk(q_end).tolist(),
        initial_joint_angles_rad=path.q_start.tolist(),
        final_joint_angles_rad=q_end.tolist(),
        max_path_error_m=path_err,
        max_orientation_error_rad=orient_err,
        holding_torque_ratio=holding_torque_ratio(parts, sample),
        task=parts.robot.task if parts.robot.task == "pose" else "".join(
            "xyz"[a] for a in parts.robot.task_axes),
        joint_path_max_task_error_m=(None if parts.task_path is None
                                     else float(getattr(getattr(path, "parent", path),
                                                        "max_task_error_m", float("nan")))),
        max_torque_ratio=ratio,
        min_bang_bang_ratio=bang,
        max_velocity_ratio=max(s.max_ratio("joint_velocity") for s in (sample, result.features)
                               if s is not None) if velocity else None,
        velocity_limits=_describe(velocity) or None,
        path_parameter_unit="m" if parts.task_path is not None else "rad",
        solve_time_s=result.solve_time_s,
        resolve_time_s=parts.resolve_time_s,
        load_time_s=parts.load_time_s,
        compiled_load_time_s=compiled_load,
        check_time_s=result.check_time_s,
        total_time_s=built_before_s + time.perf_counter() - t_start,
        path=describe_path(parts),
        resolution_method=parts.resolution_method,
        grid_points_requested=grid_points,
        check_rate_hz=rate,
        **clearance,
        **rate_fields,
        start_speed=sd_start if sd_start or sd_end else None,
        end_speed=sd_end if sd_start or sd_end else None,
        from_s=None if from_state is None else cast(TailJointPath, path).offset_m,  # _rest_of
        segments=segment_table(parts, trajectory.profile),
        stop_between=(problem.path.stop_between if problem.path.kind == SEGMENTS else None),
    )
    bad = [k for k, v in report.to_dict().items() if isinstance(v, float) and not np.isfinite(v)]
    if bad:
        raise SolverError(
            f"the solution of {problem.name!r} has non-finite {', '.join(bad)}; this should not "
            f"happen: please report the problem file"
        )
    return Solution(parts, result, report)
