r"""Ours against toppra on the same joint path and constraints, in one process, each at its best.

toppra is called the way its own users call it: the joint path as a ``toppra.SplineInterpolator``
(fitted once, outside the timing, to enough samples of our joint path that the fit changes
toppra's duration by less than :data:`FIT_TOLERANCE`; a joint-waypoint path is given as the very
spline it is), Pinocchio's ``rnea`` passed directly to its ``JointTorqueConstraint``, its own
``JointVelocityConstraint``, the interpolation discretization and the ``ParametrizeConstAccel``
parametrizer. Its time is that of building the constraints, the algorithm and
``compute_parameterization`` (its own path and RNEA evaluations included).

Ours is timed on the same footing: the path dynamics (three RNEA calls a grid point), the phase
plane and the solve. Evaluating our joint path on the grid (q, q', q'' of a pseudoinverse
resolution: an integration with dense output) is timed apart and reported beside, as toppra's
spline fit is. The floor of both is the three RNEA calls a grid point, timed alone.

Velocity-dependent torque limits are replaced by constant +/-T, which toppra can take.

Each motion is then checked as ``solve`` checks its own (:func:`redundant_toc.solver.verify`:
at 1 kHz, at the path's breakpoints, knots and blends, at the switches and grid points, and as a
controller sees the stream), on our joint path. A solver **fails** the comparison when

1. it finds no parameterization (toppra returns none, raises, or gives a non-finite duration);
2. its motion exceeds a limit by more than the tolerance every solve uses
   (:data:`~redundant_toc.solver.MAX_TORQUE_RATIO`: a ratio above 1.001) anywhere it is checked;
3. its duration is more than :data:`GROSS_DURATION` (10 %) longer than the other's, which passed
   the check: a motion within its limits that much slower has not found the time optimum (on
   the shipped examples the two agree within 1 %; toppra's error is its discretization's).

A failed solver is reported as failed, with the reason, instead of a difference of durations.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from .constants import CONTROLLER_RATE_HZ
from .constraints.torque import ConstantTorqueLimits, VelocityDependentTorqueLimits
from .dynamics import break_intervals, dynamics_from_samples, path_grid
from .errors import RedundantTocError
from .pipeline import Parts, build
from .problem import Problem
from .timing.bobrow import solve_bobrow
from .timing.phase_plane import PhasePlane
from .timing.result import BobrowOptions

#: the spline fit may change toppra's duration by at most this (relative)
FIT_TOLERANCE = 1e-6
#: toppra's grid on which the fit is checked
FIT_GRID = 2000
#: a duration this much (relative) longer than the other solver's checked one is a failure
GROSS_DURATION = 0.1


@dataclass(frozen=True)
class SolverRun:
    """One solver's figures.

    Attributes:
        duration_s: the duration found, s.
        solve_time_s: median wall time of one solve (see the module docstring), s.
        grid_points: grid size.
        repeats: solves timed.
        path_time_s: ours: median time of evaluating the joint path on the grid, s (not in
            ``solve_time_s``); toppra: None (its path evaluations are inside its time).
        max_ratio: the largest ratio of any limit where its motion is checked (1 at a bound;
            None when it found no motion).
        failed: why it failed the comparison (the module docstring), or None.
    """

    duration_s: float
    solve_time_s: float
    grid_points: int
    repeats: int
    path_time_s: float | None = None
    max_ratio: float | None = None
    failed: str | None = None

    def to_dict(self) -> dict:
        return {
            "duration_s": self.duration_s,
            "solve_time_s": self.solve_time_s,
            "grid_points": self.grid_points,
            "repeats": self.repeats,
            "path_time_s": self.path_time_s,
            "max_ratio": self.max_ratio,
            "failed": self.failed,
        }


def constant_parts(parts: Parts) -> Parts:
    """The same parts with each velocity-dependent torque limit replaced by constant +/-T (its T);
    every other constraint as it is."""
    return replace(parts, constraints=tuple(
        ConstantTorqueLimits(c.T) if isinstance(c, VelocityDependentTorqueLimits) else c
        for c in parts.constraints))


def _median_time(fn, repeats: int):
    """Median wall time of ``fn()`` over ``repeats`` calls after one untimed warm-up call (it
    loads compiled code and fills caches, for both solvers alike), and its last result."""
    out = fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def run_bobrow(parts: Parts, grid_points: int, repeats: int = 5,
               options: BobrowOptions = BobrowOptions()) -> SolverRun:
    """Median time of path dynamics + phase plane + solve on ``grid_points`` points (the
    solver's own grid: uniform, each breakpoint of the path bracketed, :func:`path_grid`); the
    joint path's evaluation on the grid timed apart."""
    path, robot, constraints = parts.joint_path, parts.robot, parts.constraints
    s = path_grid(path, grid_points)
    path_time, (q, dq, ddq) = _median_time(lambda: path.derivatives(s), repeats)

    breaks = break_intervals(path, s)

    def solve():
        dyn = dynamics_from_samples(robot, s, q, dq, ddq)
        dyn = replace(dyn, breaks=breaks) if breaks else dyn
        return dyn, solve_bobrow(PhasePlane.from_constraints(constraints, dyn), options)

    solve_time, (dyn, profile) = _median_time(solve, repeats)
    ratio, failed = check_motion(parts, profile, "bobrow", grid_points, dyn)
    return SolverRun(profile.duration_s, solve_time, grid_points, repeats, path_time, ratio,
                     failed)


def check_motion(parts: Parts, profile, solver: str, grid_points: int,
                 dyn=None) -> tuple[float, str | None]:
    """A solver's motion on the parts' joint path, checked as ``solve`` checks its own.

    Returns:
        (its largest ratio, None) within the tolerance; (the ratio, the reason) beyond it, in
        the words of :class:`~redundant_toc.errors.LimitsExceededError`.
    """
    from .errors import LimitsExceededError
    from .solver import MAX_TORQUE_RATIO, refuse_exceeded, verify
    from .trajectory import Trajectory

    trajectory = Trajectory(parts.robot, parts.joint_path, parts.constraints, profile)
    verified = verify(trajectory, CONTROLLER_RATE_HZ, grid_points, dyn)
    try:
        refuse_exceeded(trajectory, verified, solver, grid_points, MAX_TORQUE_RATIO)
    except LimitsExceededError as exc:
        what = (exc.constraint or "limit").replace("_", " ")
        of = f"{exc.joint}'s" if exc.joint else "its"
        return verified.ratio, (f"{what} {100 * (exc.ratio or 0.0):.4g} % of {of} limit at "
                                f"s = {exc.s_m:.6g} (t = {exc.t_s:.6g} s)")
    return verified.ratio, None


def floor_time(parts: Parts, grid_points: int, repeats: int = 5) -> float:
    """Median time of the three RNEA calls a grid point that any solver needs, s."""
    path, robot = parts.joint_path, parts.robot
    q, dq, ddq = path.derivatives(np.linspace(0.0, path.length, grid_points))
    model, data, rnea = robot.model, robot.data, pin.rnea
    zero = np.zeros(robot.nq)

    def three():
        for k in range(grid_points):
            rnea(model, data, q[k], zero, zero)
            rnea(model, data, q[k], zero, dq[k])
            rnea(model, data, q[k], dq[k], ddq[k])

    return _median_time(three, repeats)[0]


def toppra_constraints(parts: Parts) -> list:
    """toppra's own constraint objects for the parts' constraints (direct RNEA)."""
    return [c.toppra_constraint(parts.robot, parts.joint_path) for c in parts.constraints]


def toppra_path(parts: Parts):
    """The joint path as toppra's users give it: a ``SplineInterpolator``.

    A joint-waypoint path is its own spline. Any other joint path is sampled uniformly on
    250, 500, 1000, ... points until the fit changes toppra's duration on :data:`FIT_GRID`
    points by less than :data:`FIT_TOLERANCE` against toppra on the exact path.

    Returns:
        (the interpolator, the number of samples fitted (None for a waypoint path), the fit's
        relative effect on toppra's duration).
    """
    import toppra

    from .timing.toppra_adapter import make_toppra_path

    path = parts.joint_path
    if hasattr(path, "to_toppra"):
        return path.to_toppra(), None, 0.0
    exact = _solve_toppra_direct(parts, make_toppra_path(path), FIT_GRID)
    effect = np.inf
    if not np.isfinite(exact):   # toppra finds no motion on the exact path: no fit to judge
        ss = np.linspace(0.0, path.length, 1000)
        return toppra.SplineInterpolator(ss, path.q(ss)), 1000, float("nan")
    samples = 250
    while samples <= 64_000:
        ss = np.linspace(0.0, path.length, samples)
        spline = toppra.SplineInterpolator(ss, path.q(ss))
        effect = abs(_solve_toppra_direct(parts, spline, FIT_GRID) - exact) / exact
        if effect < FIT_TOLERANCE:
            return spline, samples, effect
        samples *= 2
    return spline, samples // 2, effect


def _solve_toppra_direct(parts: Parts, tp_path, grid_points: int) -> float:
    """toppra as its users call it; returns the duration (s), NaN when it finds none."""
    grid, sd = _toppra_sd(parts, tp_path, grid_points)
    if sd is None:
        return float("nan")
    ds = np.diff(grid)
    return float(np.sum(2.0 * ds / (sd[:-1] + sd[1:])))


def _toppra_sd(parts: Parts, tp_path, grid_points: int):
    """toppra's grid and its sd there (None when it finds no parameterization)."""
    import toppra
    import toppra.algorithm

    grid = np.linspace(0.0, parts.joint_path.length, grid_points)
    algo = toppra.algorithm.TOPPRA(toppra_constraints(parts), tp_path, gridpoints=grid,
                                   parametrizer="ParametrizeConstAccel")
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    return grid, None if sd is None else np.asarray(sd, dtype=float)


def run_toppra(parts: Parts, grid_points: int, repeats: int = 5, tp_path=None) -> SolverRun:
    """Median time of toppra at its best (constraints built, algorithm built and solved), and
    its motion checked (:func:`check_motion`); a toppra that raises or finds no motion is a
    failed run (``failed`` says why, the duration is NaN), not an error of the comparison."""
    import toppra

    from .timing.toppra_adapter import toppra_result

    toppra.setup_logging("WARNING")
    try:
        tp_path = tp_path if tp_path is not None else toppra_path(parts)[0]
        solve_time, duration = _median_time(
            lambda: _solve_toppra_direct(parts, tp_path, grid_points), repeats)
        grid, sd = _toppra_sd(parts, tp_path, grid_points)
    except RedundantTocError:   # ours (a constraint toppra cannot take): the caller's error
        raise
    except Exception as exc:  # the peer's own failure, whatever it raises, is its result
        return SolverRun(float("nan"), float("nan"), grid_points, repeats,
                         failed=f"toppra raised {type(exc).__name__}: {exc}")
    if sd is None or not (np.all(np.isfinite(sd)) and np.isfinite(duration) and duration > 0):
        return SolverRun(float("nan"), solve_time, grid_points, repeats,
                         failed="toppra finds no parameterization (the path infeasible)")
    ratio, failed = check_motion(parts, toppra_result(grid, sd, solve_time), "toppra",
                                 grid_points)
    return SolverRun(duration, solve_time, grid_points, repeats, max_ratio=ratio, failed=failed)


def gross_difference(ours: SolverRun, theirs: SolverRun) -> tuple[str | None, str | None]:
    """The failures (ours, theirs) a gross difference of durations makes (module docstring, 3):
    the slower of two checked motions, more than :data:`GROSS_DURATION` longer, fails."""
    if ours.failed or theirs.failed:
        return ours.failed, theirs.failed
    a, b = ours.duration_s, theirs.duration_s
    if b > a * (1.0 + GROSS_DURATION):
        return None, (f"its motion takes {b:.6g} s, {100 * (b / a - 1):.4g} % longer than "
                      f"bobrow's {a:.6g} s within the same limits")
    if a > b * (1.0 + GROSS_DURATION):
        return (f"its motion takes {a:.6g} s, {100 * (a / b - 1):.4g} % longer than "
                f"toppra's {b:.6g} s within the same limits"), None
    return None, None


def toppra_settings() -> str:
    """toppra's version and the settings used, for reports."""
    from importlib.metadata import version

    return (f"toppra {version('toppra')}: TOPPRA, SplineInterpolator path, "
            f"JointTorqueConstraint(pinocchio.rnea, Interpolation), JointVelocityConstraint, "
            f"ParametrizeConstAccel, default solver wrapper")


def compare(
    problem: Problem,
    bobrow_grid: int = 200,
    toppra_grid: int = 2000,
    repeats: int = 5,
    parts: Parts | None = None,
) -> dict:
    """Both solvers on the problem's joint path with constant limits.

    Returns:
        ``{"name", "limits", "toppra_settings", "toppra_fit_samples", "floor_s", "bobrow": {...},
        "toppra": {...}, "failed", "duration_rel_diff", "time_ratio"}`` where time_ratio =
        bobrow time / toppra time, ``failed`` maps each solver that failed the comparison to
        why (the module docstring; empty when both passed), and ``duration_rel_diff`` and
        ``time_ratio`` are None when one failed (a failed motion's duration is no result).
    """
    parts = constant_parts(parts or build(problem))
    try:
        tp_path, samples, _ = toppra_path(parts)
    except RedundantTocError:
        raise
    except Exception:  # the peer's failure; run_toppra says which, on the exact path
        tp_path, samples = None, None
    ours = run_bobrow(parts, bobrow_grid, repeats)
    theirs = run_toppra(parts, toppra_grid, repeats, tp_path)
    ours_failed, theirs_failed = gross_difference(ours, theirs)
    ours, theirs = replace(ours, failed=ours_failed), replace(theirs, failed=theirs_failed)
    failed = {k: r.failed for k, r in (("bobrow", ours), ("toppra", theirs)) if r.failed}
    return {
        "name": problem.name,
        "limits": "; ".join(c.describe() for c in parts.constraints),
        "toppra_settings": toppra_settings(),
        "toppra_fit_samples": samples,
        "floor_s": floor_time(parts, bobrow_grid, repeats),
        "bobrow": ours.to_dict(),
        "toppra": theirs.to_dict(),
        "failed": failed,
        "duration_rel_diff": (None if failed else
                              abs(ours.duration_s - theirs.duration_s) / theirs.duration_s),
        "time_ratio": None if failed else ours.solve_time_s / theirs.solve_time_s,
    }


__all__ = [
    "FIT_TOLERANCE",
    "GROSS_DURATION",
    "check_motion",
    "gross_difference",
    "SolverRun",
    "compare",
    "constant_parts",
    "floor_time",
    "run_bobrow",
    "run_toppra",
    "toppra_path",
    "toppra_settings",
]
