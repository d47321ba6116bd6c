r"""Re-timing the rest of a motion from the state the arm is in, and the fastest stop on the path.

A controller that follows a time-optimal motion may have to change it while it runs: after a
pause or a speed override the arm is at some (s, sd) that is no longer on the planned profile,
and the rest of the path should be timed again from there; or it must stop, and a controlled
stop brakes *along the path* (a protective stop of category 1 or 2) instead of leaving it.

- :func:`retime` gives the time-optimal rest of the motion from a state (s, sd): Bobrow's solver
  on the rest of the path [s, s_f] starting at speed sd (the phase plane of a solved result is
  reused, cut at s, so no path dynamics are computed again).
- :func:`stop_along_path` gives the fastest stop from a state: full deceleration, sdd = f(s, sd)
  (the most negative path acceleration every limit admits), integrated forward in time until
  sd = 0. In the phase plane no curve through the state falls faster, so it stops soonest and
  in the shortest distance; from a state on a feasible profile it stays below that profile, hence
  inside the limits.

Units: s in m (the path parameter), sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

import time
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from .constants import CONTROLLER_RATE_HZ, DEFAULT_GRID_POINTS
from .constraints.base import Constraint, third_order
from .errors import BoundarySpeedError, ConstraintError, OptionError
from .model.robot import RobotModel
from .paths.joint import JointPath, TailJointPath
from .solver import (
    MAX_TORQUE_RATIO,
    TimeOptimalResult,
    _constraint_list,
    refuse_exceeded,
    time_optimal,
    verify,
)
from .timing.bobrow import (
    boundary_speed,
    check_moving_end,
    mvc_event,
    reach_end_event,
    solve_bobrow,
    stall_event,
    vlc_event,
)
from .timing.curves import BridgeCurve, integrate_curve
from .timing.phase_plane import PhasePlane
from .timing.result import BobrowOptions, PhasePlaneSolution, Segment
from .trajectory import Trajectory, TrajectorySample

if TYPE_CHECKING:
    from .stream import ControllerCheck

__all__ = ["State", "StopResult", "retime", "stop_along_path", "state_at"]


@dataclass(frozen=True)
class State:
    """Where the arm is along its path, and how fast it moves along it.

    Attributes:
        s_m: path position, m.   sd_m_per_s: path speed, m/s.
        sdd_m_per_s2: path acceleration, m/s^2 (None when not known).
        t_s: time on the motion it was taken from, s (None for a state given directly).
    """

    s_m: float
    sd_m_per_s: float
    sdd_m_per_s2: float | None = None
    t_s: float | None = None


def state_at(result: TimeOptimalResult, t: float) -> State:
    """The state of ``result``'s motion at time ``t`` (s, on the path of the result).

    Raises:
        OptionError: t not a finite number in [0, t_f].
    """
    t_f = result.duration_s
    try:
        t = float(t)
    except (TypeError, ValueError):
        t = float("nan")
    if not (np.isfinite(t) and 0.0 <= t <= t_f):
        raise OptionError(f"the time to re-time or stop from must lie in the motion, "
                          f"[0, {t_f:.6g}] s; got {t!r}")
    offset = getattr(result.trajectory.path, "offset_m", 0.0)
    profile = result.profile
    if isinstance(profile, PhasePlaneSolution):
        s, sd, sdd = _sample_one(profile, t)
    else:
        s, sd, sdd = (float(x[0]) for x in profile.sample(np.array([t])))
    return State(s + offset, sd, sdd, t)


def _sample_one(profile: PhasePlaneSolution, t: float) -> tuple[float, float, float]:
    """s, sd, sdd of ``profile`` at one t: :meth:`PhasePlaneSolution.sample` without its
    per-segment array work (a re-timing inside a control loop starts here)."""
    segments = profile.segments
    k = max(bisect_right([seg.t_start for seg in segments], t) - 1, 0)
    seg = segments[k]
    y = seg.curve.state(np.array([seg.tau(t)]))
    plane = profile.plane
    s = min(max(float(y[0][0]), 0.0), plane.length)
    sd = max(float(y[1][0]), 0.0)
    if seg.curve.accel == "bridge":
        return s, sd, float(cast(BridgeCurve, seg.curve).sdd)
    if seg.curve.accel == "slide":
        return s, *plane.vlc_at(s)
    f, g, _ = plane.limits_at(s, sd)
    return s, sd, g if seg.curve.accel == "max" else f


def _state(result, t, s, sd, sdd) -> State:
    if t is not None:
        if s is not None or sd is not None:
            raise OptionError("give either t (a time on the result's motion) or the state "
                              "s, sd, not both")
        return state_at(result, t)
    if s is None or sd is None:
        raise OptionError("give t (a time on the result's motion) or the state s and sd")
    return State(_finite(s, "s"), boundary_speed(sd, "state's"),
                 None if sdd is None else _finite(sdd, "sdd"))


def _source(source, path, constraints, t, s, sd, sdd, call: str):
    """What :func:`retime` and :func:`stop_along_path` work on: (the result or None, the robot,
    the whole joint path, the constraints, the state).

    Raises:
        OptionError: a result with a path or constraints, a robot without them, a t without a
            result, neither t nor a state.
    """
    if isinstance(source, TimeOptimalResult):
        if path is not None or constraints is not None:
            raise OptionError("with a result, give the state only (t, or s and sd): the path and "
                              "constraints are the result's")
        path = source.trajectory.path
        if isinstance(path, TailJointPath):   # from a re-timed result: on the whole path
            path = path.parent
        return (source, source.trajectory.robot, path, source.constraints,
                _state(source, t, s, sd, sdd))
    if path is None or constraints is None:
        raise OptionError(f"{call}(robot, path, constraints, s=..., sd=...): give the joint path "
                          f"and the constraints with the robot")
    if t is not None:
        raise OptionError("t is a time on a result's motion: pass the result, or give the state "
                          "s and sd")
    return None, source, path, constraints, _state(None, None, s, sd, sdd)


def _finite(x, name: str) -> float:
    try:
        value = float(x)
    except (TypeError, ValueError):
        value = float("nan")
    if isinstance(x, bool) or not np.isfinite(value):
        raise OptionError(f"the state's {name} must be a finite number; got {x!r}")
    return value


def _check_on_path(path: JointPath, state: State, what: str) -> None:
    length = float(path.length)
    if not 0.0 <= state.s_m < length:
        raise BoundarySpeedError(
            f"cannot {what} from s = {state.s_m:.6g} m: the state must lie on the path before "
            f"its end, in [0, {length:.6g}) m", s_m=state.s_m, end="state",
            sd_m_per_s=state.sd_m_per_s, reason="off_path")


def _state_error(exc: BoundarySpeedError, state: State, what: str) -> BoundarySpeedError:
    """A start-of-the-rest error (:func:`~redundant_toc.timing.bobrow.solve_bobrow`'s) in the
    words of the state it was asked for."""
    where = f"the state s = {state.s_m:.6g} m, sd = {state.sd_m_per_s:.6g} m/s"
    limit = exc.limit_m_per_s
    if exc.reason == "above_limit":
        text = (f"cannot {what} from {where}: it lies above the speed limit there (at most "
                f"{limit:.6g} m/s at that s); no admissible motion passes there at that speed")
    elif exc.reason == "cannot_slow":
        text = (f"cannot {what} from {where}: the arm cannot brake from it within the rest of "
                f"the path" + ("" if limit is None else
                               f" (braking as hard as the limits allow, it would have to be at "
                               f"most {limit:.6g} m/s there)"))
    else:
        text = f"cannot {what} from {where}: {exc}"
    return BoundarySpeedError(text, s_m=state.s_m, end="state", sd_m_per_s=state.sd_m_per_s,
                              limit_m_per_s=limit, reason=exc.reason)


def retime(
    source: TimeOptimalResult | RobotModel,
    path: JointPath | None = None,
    constraints: Constraint | Sequence[Constraint] | None = None,
    *,
    t: float | None = None,
    s: float | None = None,
    sd: float | None = None,
    sdd: float | None = None,
    sd_end: float | None = None,
    grid_points: int = DEFAULT_GRID_POINTS,
    options: BobrowOptions = BobrowOptions(),
    check: bool = True,
    check_rate_hz: float = CONTROLLER_RATE_HZ,
) -> TimeOptimalResult:
    """The time-optimal rest of a motion, from the state the arm is in.

    Two ways to call it:

    - ``retime(result, t=...)`` (or ``s=..., sd=...``): from the state of ``result``'s motion at
      t (or from the given state) to its end, on its path and under its constraints. With our
      solver's result the phase plane is reused, cut at s: no path dynamics are computed again
      (a re-timing is a few ms on 200 grid points).
    - ``retime(robot, path, constraints, s=..., sd=...)``: the same on any path, solved afresh on
      ``grid_points`` points of the rest of the path.

    Args:
        source: a solved result, or the arm.
        path, constraints: the joint path and its constraints (with a robot only).
        t: time on ``result``'s motion, s.
        s, sd: the state's path position (m) and speed (m/s).
        sdd: the state's path acceleration, m/s^2. Under second-order limits it is a control,
            not part of the state (the motion may change it at once), so it is not used.
        sd_end: path speed at the end (default: the result's, or 0).
        grid_points: grid of the rest of the path (with a robot only).
        options: the phase-plane solver's tolerances.
        check: measure the result at ``check_rate_hz`` against every constraint and as a
            controller sees it (as :func:`~redundant_toc.time_optimal` does); False skips it
            (inside a control loop: the result's ``check`` and ``controller`` are then None).
        check_rate_hz: the check's rate, Hz.

    Returns:
        A :class:`~redundant_toc.TimeOptimalResult` on the rest of the path, a
        :class:`~redundant_toc.paths.joint.TailJointPath` (s measured from the state; its
        ``offset_m`` is the state's s on the whole path); its profile starts at the state's speed.

    Raises:
        OptionError: neither t nor a state, t outside the motion, a state that is not finite.
        BoundarySpeedError: the state lies off the path or above its speed limit, or the arm
            cannot slow from it to the end speed within the path.
        ConstraintError: third-order limits (a third-order motion is re-timed from rest only,
            for now).
        LimitsExceededError: with ``check``, the re-timed motion above a limit by more than
            0.1 % (a result over its limits is never returned).
    """
    result, robot, path, constraints, state = _source(source, path, constraints, t, s, sd, sdd,
                                                      "retime")
    if result is not None and sd_end is None:   # the plan's own end speed
        sd_end = getattr(result.profile, "sd_end", None)
        if sd_end is None:
            sd_end = state_at(result, result.duration_s).sd_m_per_s
    constraints = _constraint_list(constraints)
    if third_order(constraints):
        raise ConstraintError(
            "re-timing a motion under third-order limits (joint jerk, torque rate) is not "
            "supported yet: a third-order motion starts at rest; re-time without them")
    sd_end = 0.0 if sd_end is None else boundary_speed(sd_end, "end")
    _check_on_path(path, state, "re-time")
    tail = TailJointPath(path, state.s_m)
    plane = _reusable_plane(result, state)
    try:
        if plane is None:
            return time_optimal(robot, tail, constraints, grid_points, "bobrow", options,
                                check_rate_hz, sd_start=state.sd_m_per_s, sd_end=sd_end)
        t0 = time.perf_counter()
        profile = solve_bobrow(plane.restricted(state.s_m - plane.offset), options,
                               state.sd_m_per_s, sd_end)
    except BoundarySpeedError as exc:
        if exc.end != "start":
            raise
        raise _state_error(exc, state, "re-time") from None
    solve_time = time.perf_counter() - t0
    trajectory = Trajectory(robot, tail, constraints, profile)
    sample = controller = features = None
    t1 = time.perf_counter()
    if check:
        verified = verify(trajectory, check_rate_hz, profile.grid_points)
        refuse_exceeded(trajectory, verified, "bobrow", profile.grid_points, MAX_TORQUE_RATIO,
                        " (re-timed on the plan's grid)")
        sample, controller, features = verified.check, verified.controller, verified.features
    n = profile.plane.s_grid.shape[0]
    return TimeOptimalResult(profile, None, trajectory, sample, constraints, "bobrow", n, n,
                             solve_time, time.perf_counter() - t1, controller=controller,
                             features=features)


def _reusable_plane(result: TimeOptimalResult | None, state: State) -> PhasePlane | None:
    """The phase plane of ``result`` (our solver's) when it covers ``state``, or None.

    A plane's ``offset`` is where its s = 0 lies on the whole path (a re-timed result's plane
    starts at its state)."""
    if result is None or not isinstance(result.profile, PhasePlaneSolution):
        return None
    plane = result.profile.plane
    return plane if plane.offset <= state.s_m else None


@dataclass(frozen=True)
class StopResult:
    """The fastest stop along the path from a state (:func:`stop_along_path`).

    Attributes:
        state: where the braking starts (its t on the planned motion, when it came from one).
        profile: the braking profile (one full-deceleration curve), in the path's s.
        trajectory: the braking motion, t from 0 at the state.
        stop_time_s: time from the state to rest, s.
        stop_distance_m: path length covered while braking, m.
        s_stop_m: where the arm comes to rest, m.
        check: the braking motion resampled at the check rate against every constraint (None
            without a check).
        controller: the braking motion as a controller sees it (None without a check).
        planned: the motion it brakes from (None for a state given directly).
        solve_time_s: wall time of the braking integration, s.
    """

    state: State
    profile: PhasePlaneSolution
    trajectory: Trajectory
    stop_time_s: float
    stop_distance_m: float
    s_stop_m: float
    check: TrajectorySample | None = None
    controller: ControllerCheck | None = None
    planned: TimeOptimalResult | None = None
    solve_time_s: float = 0.0

    @property
    def max_ratio(self) -> float:
        """Largest ratio of any constraint at the check rate and as the controller sees it."""
        ratios = [] if self.check is None else [self.check.max_ratio()]
        if self.controller is not None:
            ratios.append(self.controller.max_ratio())
        return max(ratios, default=float("nan"))


def stop_along_path(
    source: TimeOptimalResult | RobotModel,
    path: JointPath | None = None,
    constraints: Constraint | Sequence[Constraint] | None = None,
    *,
    t: float | None = None,
    s: float | None = None,
    sd: float | None = None,
    grid_points: int = DEFAULT_GRID_POINTS,
    options: BobrowOptions = BobrowOptions(),
    check: bool = True,
    check_rate_hz: float = CONTROLLER_RATE_HZ,
) -> StopResult:
    """The fastest stop that stays on the path, from the state at t (or a given state).

    The arm brakes with the largest deceleration every limit of the problem admits (sdd = f(s,
    sd)) until it is at rest, on the same path.

    Args:
        source: a solved result (then ``t``, or ``s`` and ``sd``), or the arm (then ``path``,
            ``constraints``, ``s``, ``sd``; the path dynamics on ``grid_points`` points).
        t: time on the result's motion, s.   s, sd: a state, m and m/s.
        check: measure the braking motion at ``check_rate_hz`` (every constraint, and as a
            controller sees it).

    Returns:
        The :class:`StopResult`.

    Raises:
        OptionError: neither t nor a state, t outside the motion.
        BoundarySpeedError: the state lies off the path or above its speed limit, or the arm
            cannot stop before the end of the path (the message gives the speed it would still
            have there), or braking at full deceleration leaves the limits (a velocity limit
            falling faster than the arm can brake).
        ConstraintError: third-order limits (not supported yet).
        LimitsExceededError: with ``check``, the braking motion above a limit by more than
            0.1 %.
    """
    planned, robot, path, constraints, state = _source(source, path, constraints, t, s, sd,
                                                       None, "stop_along_path")
    plane = _reusable_plane(planned, state)
    constraints = _constraint_list(constraints)
    if third_order(constraints):
        raise ConstraintError(
            "a stop under third-order limits (joint jerk, torque rate) is not supported yet; "
            "stop without them")
    _check_on_path(path, state, "stop")
    if plane is None:
        from .dynamics import compute_path_dynamics, path_grid
        from .solver import check_holding

        dyn = compute_path_dynamics(robot, path, path_grid(path, int(grid_points)))
        check_holding(robot, constraints, dyn.s, dyn.q, dyn.c)
        plane = PhasePlane.from_constraints(constraints, dyn)
    t0 = time.perf_counter()
    profile = brake(plane, state.s_m - plane.offset, state.sd_m_per_s, options)
    solve_time = time.perf_counter() - t0
    on = path if plane.offset == 0.0 else TailJointPath(path, plane.offset)
    trajectory = Trajectory(robot, on, constraints, profile)
    sample = controller = None
    if check and profile.duration_s > 0.0:
        verified = verify(trajectory, check_rate_hz, profile.grid_points)
        refuse_exceeded(trajectory, verified, "bobrow", profile.grid_points, MAX_TORQUE_RATIO,
                        " (braking to a stop)")
        sample, controller = verified.check, verified.controller
    s_stop = float(profile.sample(np.array([profile.duration_s]))[0][0]) + plane.offset
    return StopResult(state, profile, trajectory, profile.duration_s, s_stop - state.s_m,
                      s_stop, sample, controller, planned, solve_time)


def brake(plane: PhasePlane, s0: float, sd0: float,
          options: BobrowOptions = BobrowOptions()) -> PhasePlaneSolution:
    """Full deceleration from (s0, sd0) until rest, on ``plane``: the braking profile.

    Raises:
        BoundarySpeedError: (s0, sd0) above the speed limit; the end of the path reached at
            speed; the braking curve leaving the limits.
    """
    s_f = plane.length
    if sd0 == 0.0:   # at rest already: no motion
        hold = _Rest(s0)
        return PhasePlaneSolution(0.0, (), (Segment(0.0, 0.0, hold, 0.0),), plane,
                                  (("at rest", hold),), plane.s_grid.shape[0])
    try:
        check_moving_end(plane, s0, "state", sd0)
    except BoundarySpeedError as exc:
        raise BoundarySpeedError(
            f"cannot stop from the state s = {s0:.6g} m, sd = {sd0:.6g} m/s: it lies above the "
            f"speed limit there (at most {exc.limit_m_per_s:.6g} m/s)", s_m=s0, end="state",
            sd_m_per_s=sd0, limit_m_per_s=exc.limit_m_per_s, reason="above_limit") from None

    events = [reach_end_event(plane), stall_event(), mvc_event(plane, s0)]
    if plane.has_velocity_limits:
        events.append(vlc_event(plane, s0))
    run = integrate_curve(plane, [s0, sd0], +1, "min", events, options)
    if run.hits[0] is not None:
        s_end, sd_left = run.hits[0][1]
        raise BoundarySpeedError(
            f"the arm cannot stop on the path from s = {s0:.6g} m, sd = {sd0:.6g} m/s: braking "
            f"as hard as the limits allow, it reaches the path's end (s = {s_f:.6g} m) still "
            f"at {sd_left:.6g} m/s; a stop from there needs more path beyond the end",
            s_m=s0, end="state", sd_m_per_s=sd0, reason="cannot_slow")
    if run.hits[1] is None:
        where = next((h for h in run.hits[2:] if h is not None), None)
        at = "" if where is None else f" at s = {where[1][0]:.6g} m, sd = {where[1][1]:.6g} m/s"
        raise BoundarySpeedError(
            f"braking as hard as the limits allow from s = {s0:.6g} m, sd = {sd0:.6g} m/s "
            f"leaves the limits{at} (a limit tightens ahead faster than the arm can brake); "
            f"no stop along the path keeps every limit from this state",
            s_m=s0, end="state", sd_m_per_s=sd0, reason="leaves_limits")
    curve = run.curve
    duration = float(curve.tau_end)
    return PhasePlaneSolution(duration, (), (Segment(0.0, duration, curve, 0.0),), plane,
                              (("braking", curve),), plane.s_grid.shape[0])


class _Rest:
    """The arm at rest at s0 (a stop from rest: no motion)."""

    sign, accel, tau_end, sdd = +1, "bridge", 0.0, 0.0

    def __init__(self, s0: float) -> None:
        self.s0 = float(s0)

    @property
    def s_range(self) -> tuple[float, float]:
        return self.s0, self.s0

    def state(self, tau) -> np.ndarray:
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        return np.vstack((np.full(tau.shape, self.s0), np.zeros(tau.shape)))

    def tau_at(self, s) -> np.ndarray:
        return np.zeros(np.atleast_1d(s).shape)

    def sd_at(self, s) -> np.ndarray:
        return np.zeros(np.atleast_1d(s).shape)

    def points(self) -> np.ndarray:
        return np.array([[self.s0, 0.0]])
