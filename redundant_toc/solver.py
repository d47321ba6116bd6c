r"""The time-optimal step on a joint path: dynamics on a grid, phase plane, Bobrow, verified.

The phase-plane solver works on path coefficients interpolated between grid points, while the
trajectory's torques come from RNEA on the exact joint path. On a coarse grid the two can differ
enough for the output to overshoot a torque bound; :func:`solve_time_optimal` therefore resamples
the result at ``check_rate_hz`` and, while the largest torque ratio exceeds ``max_torque_ratio``,
solves again on a grid twice as fine (at most ``max_refinements`` times). The grid finally used
is reported.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np

from .constants import (
    CONTROLLER_RATE_HZ,
    DEFAULT_GRID_POINTS,
    MAX_CONTROLLER_ROWS,
    MAX_GRID_POINTS,
)
from .constraints.base import Constraint, PathDynamics, of_type, third_order
from .constraints.torque import TorqueLimits
from .dynamics import compute_path_dynamics, path_grid
from .errors import (
    ConstraintError,
    OptionError,
    SolverError,
    TorqueInfeasibleError,
    fmt_q,
)
from .features import exceeded, feature_sample
from .model.robot import RobotModel
from .paths.joint import JointPath
from .progress import progress_bar
from .timing.bobrow import REST_FAILURES, boundary_speed, solve_bobrow
from .timing.phase_plane import PhasePlane
from .timing.result import BobrowOptions, PhasePlaneSolution, Switch
from .trajectory import Trajectory, TrajectorySample

if TYPE_CHECKING:
    from .stream import ControllerCheck
    from .timing.chained import ChainedProfile
    from .timing.third_order import ThirdOrderOptions
    from .timing.toppra_adapter import ToppraResult

#: largest admissible |tau - mid| / half-width of the output resampled at 1 kHz
MAX_TORQUE_RATIO = 1.001

#: at most this many instants are resampled to check a trajectory: a motion longer than 5 s is
#: checked below 1 kHz (its path speed is low; still 5000 instants along the path), instead of
#: for hours in gigabytes of samples (a sample costs 0.1-0.3 ms, and every refinement pass
#: checks again)
MAX_CHECK_SAMPLES = 5_000


def check_rate(duration_s: float, rate_hz: float = CONTROLLER_RATE_HZ,
               max_samples: int = MAX_CHECK_SAMPLES) -> float:
    """The rate (Hz) at which a trajectory of ``duration_s`` is checked: ``rate_hz``, lowered so
    that at most ``max_samples`` instants are evaluated."""
    return min(rate_hz, (max_samples - 1) / max(duration_s, 1e-300))


@dataclass(frozen=True)
class TimeOptimalResult:
    """A verified time-optimal solution on a joint path.

    Attributes:
        profile: the phase-plane solution (``solver="bobrow"``) or toppra's
            (:class:`~redundant_toc.timing.toppra_adapter.ToppraResult`).
        dynamics: path coefficients on the grid finally used (None for toppra, which evaluates
            its own).
        trajectory: the trajectory (sample it at any t).
        check: the trajectory resampled at the check rate, with every constraint's ratios.
        constraints: the constraints solved for.
        solver: "bobrow", "slp" (third-order limits) or "toppra".
        grid_points_requested: grid asked for.
        grid_points: grid finally used (larger when refinement was needed).
        solve_time_s: wall time of path dynamics plus phase-plane solve, summed over the
            refinement passes, s.
        check_time_s: wall time of the checks at the check rate, s.
        lower_bound_s: with third-order limits, the second-order optimum under the same first-
            and second-order limits (t_f is never below it); None otherwise.
        controller: the trajectory as a controller at the check rate sees it, streamed and
            differenced (:class:`~redundant_toc.stream.ControllerCheck`).
        features: the trajectory at the path's breakpoints, knots and blends, the switches and
            the grid points (:mod:`redundant_toc.features`), with every constraint's ratios;
            None without such points or without the check.
    """

    profile: PhasePlaneSolution | ToppraResult | ChainedProfile
    dynamics: PathDynamics | None
    trajectory: Trajectory
    check: TrajectorySample | None
    constraints: tuple[Constraint, ...]
    solver: str
    grid_points_requested: int
    grid_points: int
    solve_time_s: float
    check_time_s: float
    lower_bound_s: float | None = None
    controller: ControllerCheck | None = None
    features: TrajectorySample | None = None

    @property
    def duration_s(self) -> float:
        """t_f, s."""
        return self.trajectory.duration_s

    @property
    def switches(self) -> tuple[Switch, ...]:
        """The switches of the control, in time order."""
        return tuple(self.profile.switches)

    @property
    def max_ratio(self) -> float:
        """Largest ratio of any constraint at the check rate and at the path's features
        (1 = at a bound).

        Raises:
            OptionError: the result was made without the check (``check=False``).
        """
        if self.check is None:
            raise OptionError(
                "this result was made without the check at the controller's rate (check=False), "
                "so it has no max_ratio; make it with check=True")
        extra = self.features.max_ratio() if self.features is not None else 0.0
        return max(self.check.max_ratio(), extra)


def _constraint_list(constraints) -> tuple[Constraint, ...]:
    if isinstance(constraints, Constraint):
        return (constraints,)
    out = tuple(constraints)
    for c in out:
        if not isinstance(c, Constraint):
            raise ConstraintError(
                f"{c!r} is not a Constraint; pass redundant_toc constraints (TorqueLimits, "
                f"JointVelocityLimits, ... or a subclass of redundant_toc.Constraint)"
            )
    return out


def time_optimal(
    robot: RobotModel,
    path: JointPath,
    constraints: Constraint | Sequence[Constraint],
    grid_points: int = DEFAULT_GRID_POINTS,
    solver: str = "bobrow",
    options: BobrowOptions = BobrowOptions(),
    check_rate_hz: float = CONTROLLER_RATE_HZ,
    max_ratio: float = MAX_TORQUE_RATIO,
    max_refinements: int = 5,
    third_order_options: ThirdOrderOptions | None = None,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
    stops: Sequence[float] = (),
) -> TimeOptimalResult:
    """The time-optimal motion along ``path`` under ``constraints``, checked.

    Args:
        robot: the arm (its RNEA gives the path dynamics and the torques).
        path: the joint path q(s) (any :class:`~redundant_toc.JointPath`).
        constraints: a list of constraints (or one), at least one bounding the acceleration.
        grid_points: grid of the path coefficients (uniform in s).
        solver: "bobrow" (our phase-plane solver; with third-order limits -- joint jerk,
            torque rate -- our third-order solver, "slp", seeded by it), "slp" (that one, asked
            for by name) or "toppra" (the independent check; it takes only constraints linear
            in sd^2).
        options: integration tolerances of the phase-plane solver.
        check_rate_hz: the trajectory is resampled at this rate (lower for long motions, at most
            :data:`MAX_CHECK_SAMPLES` instants) and measured against every constraint.
        max_ratio: with the bobrow solver, the grid is refined (doubled) while any constraint is
            exceeded by more than this ratio at the check rate.
        max_refinements: at most this many refinements.
        third_order_options: settings of the third-order solver
            (:class:`~redundant_toc.timing.third_order.ThirdOrderOptions`).
        sd_start: path speed at the start, in the path parameter's units per second (0: the
            motion starts at rest).
        sd_end: path speed at the end (0: it ends at rest).
        stops: values of s inside the path where the motion comes to rest (increasing): each
            piece between them is timed on its own, and the result's profile
            (:class:`~redundant_toc.timing.chained.ChainedProfile`) plays them in turn.

    Raises:
        ConstraintError: a constraint is not one, or none bounds the acceleration.
        OptionError: unknown solver.
        TorqueInfeasibleError: the holding torque alone exceeds a joint's limits inside the path
            (:func:`check_holding`), or the limits cannot start, hold or stop the arm at an end.
        BoundarySpeedError: a boundary speed above the speed limit at its end, or one the
            limits cannot reach or slow from within the path.
        RedundantTocError: from the solver (infeasible, singular, ...).
    """
    constraints = _constraint_list(constraints)
    sd_start, sd_end = boundary_speed(sd_start, "start"), boundary_speed(sd_end, "end")
    if len(stops):
        return _with_stops(robot, path, constraints, stops, sd_start, sd_end, dict(
            grid_points=grid_points, solver=solver, options=options, check_rate_hz=check_rate_hz,
            max_ratio=max_ratio, max_refinements=max_refinements,
            third_order_options=third_order_options))
    if (sd_start or sd_end) and (solver == "slp" or third_order(constraints)):
        raise ConstraintError(
            "boundary speeds with third-order limits (joint jerk, torque rate) are not "
            "supported yet: a third-order motion starts and ends at rest; drop the jerk and "
            "torque-rate limits or the start and end speeds")
    if solver == "slp" and not third_order(constraints):
        raise ConstraintError("the slp solver needs a third-order constraint (joint jerk or "
                              "torque-rate limits); without one, use the bobrow solver")
    if solver == "toppra":
        from .timing.toppra_adapter import solve_toppra

        grid = np.linspace(0.0, path.length, min(int(grid_points), 1000))
        q = np.atleast_2d(path.derivatives(grid)[0])
        check_holding(robot, constraints, grid, q, np.array([robot.gravity(qi) for qi in q]))

        profile = solve_toppra(robot, path, constraints, int(grid_points), sd_start, sd_end)
        trajectory = Trajectory(robot, path, constraints, profile)
        t1 = time.perf_counter()
        verified = verify(trajectory, check_rate_hz, int(grid_points))
        refuse_exceeded(trajectory, verified, "toppra", int(grid_points), max_ratio)
        return TimeOptimalResult(
            profile, None, trajectory, verified.check, constraints, "toppra", int(grid_points),
            int(grid_points), profile.solve_time_s, time.perf_counter() - t1,
            controller=verified.controller, features=verified.features,
        )
    if solver not in ("bobrow", "slp"):
        raise OptionError(f"solver must be \"bobrow\", \"slp\" or \"toppra\"; got {solver!r}")
    if solver == "slp" or third_order(constraints):
        from .jerk_limited import solve_jerk_limited

        return solve_jerk_limited(robot, path, constraints, grid_points, options, check_rate_hz,
                                  max_ratio, max_refinements, third_order_options)
    return solve_time_optimal(robot, path, constraints, grid_points, options, check_rate_hz,
                              max_ratio, max_refinements, sd_start, sd_end)


def _with_stops(robot, path, constraints, stops, sd_start, sd_end, settings) -> TimeOptimalResult:
    """:func:`time_optimal` with the motion at rest at each s of ``stops``: each piece solved on
    its own, the pieces chained."""
    from .paths.joint import TailJointPath
    from .timing.chained import ChainedProfile

    try:
        at = [float(x) for x in stops]
    except (TypeError, ValueError):
        raise OptionError(f"stops must be values of s inside the path; got {stops!r}") from None
    bounds = [0.0, *at, float(path.length)]
    if not all(np.isfinite(at)) or any(b <= a for a, b in zip(bounds[:-1], bounds[1:])):
        raise OptionError(f"stops must be increasing values of s strictly inside the path "
                          f"(0, {path.length:.6g}); got {list(stops)!r}")
    results = []
    for k, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        piece = TailJointPath(path, lo, hi)
        results.append(time_optimal(
            robot, piece, constraints, sd_start=sd_start if k == 0 else 0.0,
            sd_end=sd_end if k == len(bounds) - 2 else 0.0, **settings))
    profile = ChainedProfile([r.profile for r in results], bounds[:-1])
    trajectory = Trajectory(robot, path, constraints, profile)
    t1 = time.perf_counter()
    verified = verify(trajectory, settings["check_rate_hz"], int(settings["grid_points"]))
    refuse_exceeded(trajectory, verified, results[0].solver, int(settings["grid_points"]),
                    settings["max_ratio"])
    check, controller = verified.check, verified.controller
    bounds_s = [r.lower_bound_s for r in results]
    return TimeOptimalResult(
        profile, None, trajectory, check, constraints, results[0].solver,
        int(settings["grid_points"]), max(r.grid_points for r in results),
        sum(r.solve_time_s for r in results), time.perf_counter() - t1,
        lower_bound_s=None if None in bounds_s else float(sum(cast("list[float]", bounds_s))),
        controller=controller, features=verified.features)


def solve_time_optimal(
    robot: RobotModel,
    path: JointPath,
    constraints: Constraint | Sequence[Constraint],
    grid_points: int,
    options: BobrowOptions = BobrowOptions(),
    check_rate_hz: float = CONTROLLER_RATE_HZ,
    max_ratio: float = MAX_TORQUE_RATIO,
    max_refinements: int = 5,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
) -> TimeOptimalResult:
    """Solve with our phase-plane solver, check every constraint at ``check_rate_hz``, refine the
    grid until they hold (see :func:`time_optimal`).

    Raises:
        RedundantTocError: from the solver; SolverError when refinement does not help.
    """
    constraints = _constraint_list(constraints)
    n = int(grid_points)
    with progress_bar(max_refinements + 1, "time-optimal solve", "pass") as bar:
        return _refine(robot, path, constraints, n, options, check_rate_hz, max_ratio,
                       max_refinements, bar, int(grid_points), (sd_start, sd_end))


def solve_profile(robot: RobotModel, path: JointPath, constraints: Sequence[Constraint],
                  grid_points: int, options: BobrowOptions = BobrowOptions(),
                  sd_start: float = 0.0, sd_end: float = 0.0):
    """The phase-plane solution on ``grid_points`` points, not resampled or checked between
    them: the path dynamics, the holding check, our solver (from path speed ``sd_start`` at
    s = 0 to ``sd_end`` at the end, m/s).

    Returns:
        (PathDynamics, PhasePlaneSolution).

    Raises:
        TorqueInfeasibleError: the arm cannot be held somewhere on the path, or started or
            stopped at an end (the joint named).
        SolverError: the solution is not a positive finite duration.
    """
    n = int(grid_points)
    dyn = compute_path_dynamics(robot, path, path_grid(path, n))
    check_holding(robot, constraints, dyn.s, dyn.q, dyn.c)
    try:
        profile = solve_bobrow(PhasePlane.from_constraints(constraints, dyn), options,
                               sd_start, sd_end)
    except TorqueInfeasibleError as exc:
        raise _name_joint(exc, robot, path) from None
    if not (np.isfinite(profile.duration_s) and profile.duration_s > 0.0):
        raise SolverError(
            f"the phase-plane solution has duration {profile.duration_s!r} s on {n} grid "
            f"points; check the limits"
        )
    return dyn, profile


def _refine(robot, path, constraints, n, options, check_rate_hz, max_ratio, max_refinements,
            bar, requested, ends=(0.0, 0.0)) -> TimeOptimalResult:
    """The refinement loop of :func:`solve_time_optimal`, one ``bar`` step a pass."""
    solve_time = check_time = 0.0
    tried = n
    for _ in range(max_refinements + 1):
        bar.set_postfix_str(f"{n} grid points", refresh=False)
        tried = n
        t0 = time.perf_counter()
        dyn, profile = solve_profile(robot, path, constraints, n, options, *ends)
        t1 = time.perf_counter()
        trajectory = Trajectory(robot, path, constraints, profile)
        verified = verify(trajectory, check_rate_hz, n, dyn)
        solve_time += t1 - t0
        check_time += time.perf_counter() - t1
        if verified.ratio <= max_ratio:
            return TimeOptimalResult(
                profile, dyn, trajectory, verified.check, constraints, "bobrow", requested, n,
                solve_time, check_time, controller=verified.controller,
                features=verified.features,
            )
        bar.update(1)
        if 2 * n > MAX_GRID_POINTS:
            break
        n *= 2
    raise exceeded(trajectory, (verified.check, verified.features), verified.controller,
                   verified.worst, "bobrow", tried, max_ratio,
                   f" even after refining the grid from {requested} points" if tried != requested
                   else "")


class Verification(NamedTuple):
    """A solved trajectory as :func:`verify` measured it.

    Attributes:
        check: the trajectory resampled uniformly at the check rate, with every constraint's
            ratios.
        controller: the trajectory as a controller at the check rate sees it
            (:class:`~redundant_toc.stream.ControllerCheck`).
        ratio: the largest ratio of any constraint in the three (1 = at a bound).
        worst: the kind of the constraint it belongs to ("" without any).
        features: the trajectory at the instants the uniform check cannot see
            (:func:`redundant_toc.features.feature_sample`), or None when there are none.
    """

    check: TrajectorySample
    controller: ControllerCheck
    ratio: float
    worst: str
    features: TrajectorySample | None


def verify(trajectory: Trajectory, check_rate_hz: float, grid_points: int,
           dyn: PathDynamics | None = None) -> Verification:
    """A solved trajectory measured three ways: resampled at the check rate against every
    constraint (exact values); at the path's breakpoints, knots and blends, the profile's
    switches and its grid points (:mod:`redundant_toc.features`: what the resampling cannot
    see); and streamed to a controller at ``check_rate_hz`` that differences it
    (:func:`redundant_toc.stream.controller_check`).

    Args:
        trajectory: the solved motion.
        check_rate_hz: the check's rate, Hz (lowered for long motions, :func:`check_rate`).
        grid_points: the grid it was solved on (for the messages).
        dyn: the path dynamics on the solver's grid, whose points are checked too (reused, not
            evaluated again); None: the profile's own grid times where it has them (toppra).

    Raises:
        SolverError: a value is not finite.
    """
    from .stream import controller_check

    duration = trajectory.duration_s
    check = trajectory.resample(check_rate(duration, check_rate_hz))
    features = feature_sample(trajectory, check, dyn)
    controller = controller_check(
        trajectory, check_rate(duration, check_rate_hz, MAX_CONTROLLER_ROWS))
    ratios = {k: float(v.max()) if v.size else 0.0 for k, v in check.ratios.items()}
    exact = [ratios]
    if features is not None:
        exact.append({k: float(v.max()) if v.size else 0.0 for k, v in features.ratios.items()})
    seen = dict(controller.ratios)
    values = [v for r in exact for v in r.values()] + list(seen.values())
    if not np.all(np.isfinite(values)):   # NaN never hides behind max()
        ratio = float("nan")
    else:
        for r in (*exact[1:], seen):
            for k, v in r.items():
                ratios[k] = max(ratios.get(k, 0.0), v)
        ratio = max(ratios.values(), default=0.0)
    if not np.isfinite(ratio):
        raise SolverError(
            f"the trajectory's torques or bounds are not finite on {grid_points} grid points "
            f"(duration {duration:.6g} s); check the limits"
        )
    worst = max(ratios, key=ratios.__getitem__) if ratios else ""
    return Verification(check, controller, ratio, worst, features)


def refuse_exceeded(trajectory: Trajectory, verified: Verification, solver: str,
                    grid_points: int, max_ratio: float, after: str = "") -> None:
    """Refuse a motion whose largest ratio (:func:`verify`) is above ``max_ratio``: a result
    over its limits is never returned.

    Raises:
        LimitsExceededError: naming the limit, its ratio, s, t, q and the joint.
    """
    if verified.ratio <= max_ratio:
        return
    raise exceeded(trajectory, (verified.check, verified.features), verified.controller,
                   verified.worst, solver, grid_points, max_ratio, after)


def check_holding(robot: RobotModel, constraints, s: np.ndarray, q: np.ndarray,
                  c: np.ndarray) -> None:
    r"""Refuse a path along which some joint cannot hold the arm at rest (docs/theory.md §5).

    The holding torque c(s) = g(q(s)) (gravity) is part of every torque: where it alone is
    outside a joint's torque bounds at rest (qd = 0), the arm could neither be held nor stopped
    there, and a motion through that point would rely on its momentum. Such a point inside the
    path is refused here; at a path end the phase plane's own rest checks refuse it (they say
    whether the motion cannot start or cannot stop).

    Args:
        robot: the arm (for the joint names).   constraints: the constraints; each of the
            torque limits (:class:`~redundant_toc.TorqueLimits`) among them is checked.
        s: (N,) grid, m.   q: (N, n) joint angles on it, rad.   c: (N, n) holding torques, N*m.

    Raises:
        TorqueInfeasibleError: naming the joint, s (the first grid point where it happens), q,
            the holding torque and the bounds (``failure="hold"``).
    """
    for con in of_type(constraints, TorqueLimits):
        lo, hi = con.bounds(q, np.zeros_like(q))
        lo, hi = np.broadcast_to(lo, c.shape), np.broadcast_to(hi, c.shape)
        excess = np.maximum(lo - c, c - hi)  # > 0: gravity alone is outside the bounds
        bad = np.any(excess > 0.0, axis=1)
        if not bad.any() or bad[0] or bad[-1]:
            continue
        k = int(np.argmax(bad))
        j = int(np.argmax(excess[k]))
        raise TorqueInfeasibleError(
            f"the torque limits cannot hold the arm at rest at s = {s[k]:.4f} m inside the path "
            f"(q = {fmt_q(q[k])}): {robot.joints.names[j]} needs {c[k, j]:.4g} N*m to hold it "
            f"there (gravity), outside its limits [{lo[k, j]:.4g}, {hi[k, j]:.4g}] N*m, so the "
            f"arm could neither be held nor stopped there; raise the torque limits or move the "
            f"path",
            s_m=float(s[k]), q_rad=q[k], joint=robot.joints.names[j], constraint=con.kind,
            failure="hold", row=j, holding=float(c[k, j]), bounds=(float(lo[k, j]), float(hi[k, j])),
        )


def _name_joint(exc: TorqueInfeasibleError, robot: RobotModel, path: JointPath):
    """The phase plane's path-end error, with the joint, its torques and q in the message."""
    row = exc.row
    if row is None or not 0 <= row < robot.nq:
        return exc
    # the phase plane's rest errors give s_m, failure, holding and bounds with the row
    assert (exc.s_m is not None and exc.failure is not None and exc.holding is not None
            and exc.bounds is not None)
    s = exc.s_m
    what = "start" if s == 0.0 else "end"
    lo, hi = exc.bounds
    need = exc.holding
    why = (f"{robot.joints.names[row]} needs {need:.4g} N*m to hold the arm there (gravity), "
           f"outside its limits [{lo:.4g}, {hi:.4g}] N*m" if not lo <= need <= hi else
           "no acceleration keeps every joint torque within its limits")
    problem, consequence = REST_FAILURES[exc.failure]
    err = TorqueInfeasibleError(
        f"the torque limits {problem} at the path {what} (s = {s:.4f} m, "
        f"q = {fmt_q(path.q(s))}): {why}, so {consequence.format(verb=what)}; raise "
        f"the torque limits or move the path",
        s_m=s, q_rad=path.q(s), failure=exc.failure, row=row, holding=need, bounds=exc.bounds,
    )
    return err
