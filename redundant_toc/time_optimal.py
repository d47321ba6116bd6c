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
from dataclasses import dataclass

import numpy as np

from .bobrow import REST_FAILURES, BobrowOptions, PhasePlaneSolution, solve_bobrow
from .errors import SolverError, TorqueInfeasibleError
from .joint_path import JointPath
from .obstacles import fmt_q
from .path_dynamics import PathDynamics, compute_path_dynamics
from .phase_plane import PhasePlane
from .robot_model import RobotModel
from .torque_limits import TorqueLimits
from .trajectory import Trajectory, TrajectorySample

#: largest admissible |tau - mid| / half-width of the output resampled at 1 kHz
MAX_TORQUE_RATIO = 1.001

#: the grid refinement stops at this many points (memory grows like the grid: ~3 kB a point)
MAX_GRID_POINTS = 200_000

#: at most this many instants are resampled to check a trajectory: a motion longer than 5 s is
#: checked below 1 kHz (its path speed is low; still 5000 instants along the path), instead of
#: for hours in gigabytes of samples (a sample costs 0.1-0.3 ms, and every refinement pass
#: checks again)
MAX_CHECK_SAMPLES = 5_000


def check_rate(duration_s: float, rate_hz: float = 1000.0,
               max_samples: int = MAX_CHECK_SAMPLES) -> float:
    """The rate (Hz) at which a trajectory of ``duration_s`` is checked: ``rate_hz``, lowered so
    that at most ``max_samples`` instants are evaluated."""
    return min(rate_hz, (max_samples - 1) / max(duration_s, 1e-300))


@dataclass(frozen=True)
class TimeOptimalResult:
    """A verified time-optimal solution on a joint path.

    Attributes:
        profile: the phase-plane solution.
        dynamics: path coefficients on the grid finally used.
        trajectory: the trajectory.
        check: the trajectory resampled at the check rate.
        grid_points_requested: grid asked for.
        grid_points: grid finally used (larger when refinement was needed).
        solve_time_s: wall time of path dynamics plus phase-plane solve, summed over the
            refinement passes, s.
        check_time_s: wall time of the 1 kHz torque checks, s.
    """

    profile: PhasePlaneSolution
    dynamics: PathDynamics
    trajectory: Trajectory
    check: TrajectorySample
    grid_points_requested: int
    grid_points: int
    solve_time_s: float
    check_time_s: float


def solve_time_optimal(
    robot: RobotModel,
    path: JointPath,
    limits: TorqueLimits,
    grid_points: int,
    options: BobrowOptions = BobrowOptions(),
    check_rate_hz: float = 1000.0,
    max_torque_ratio: float = MAX_TORQUE_RATIO,
    max_refinements: int = 5,
) -> TimeOptimalResult:
    """Solve, check the torques at ``check_rate_hz``, refine the grid until they hold.

    Raises:
        RedundantTocError: from the solver; SolverError when refinement does not help.
    """
    n = int(grid_points)
    solve_time = check_time = 0.0
    for _ in range(max_refinements + 1):
        t0 = time.perf_counter()
        dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, n))
        try:
            profile = solve_bobrow(PhasePlane(limits.rows(dyn)), options)
        except TorqueInfeasibleError as exc:
            raise _name_joint(exc, robot, path) from None
        if not (np.isfinite(profile.duration_s) and profile.duration_s > 0.0):
            raise SolverError(
                f"the phase-plane solution has duration {profile.duration_s!r} s on {n} grid "
                f"points; check the torque limits"
            )
        t1 = time.perf_counter()
        trajectory = Trajectory(robot, path, limits, profile)
        check = trajectory.resample(check_rate(profile.duration_s, check_rate_hz))
        ratio = float(check.torque_ratio.max())
        if not np.isfinite(ratio):
            raise SolverError(
                f"the trajectory's torques or torque bounds are not finite on {n} grid points "
                f"(duration {profile.duration_s:.6g} s); check the torque limits"
            )
        solve_time += t1 - t0
        check_time += time.perf_counter() - t1
        if ratio <= max_torque_ratio:
            return TimeOptimalResult(
                profile, dyn, trajectory, check, int(grid_points), n, solve_time, check_time
            )
        if 2 * n > MAX_GRID_POINTS:
            break
        n *= 2
    raise SolverError(
        f"the torques exceed their bounds by {100 * (ratio - 1):.2f} % even on {n} grid "
        f"points; raise solver.grid_points (at most {MAX_GRID_POINTS})"
    )


def _name_joint(exc: TorqueInfeasibleError, robot: RobotModel, path: JointPath):
    """The phase plane's path-end error, with the joint, its torques and q in the message."""
    row = getattr(exc, "row", None)
    if row is None or not 0 <= row < robot.nq:
        return exc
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
        f"torque_limits.limits or move the path"
    )
    err.s_m, err.failure, err.row, err.holding, err.bounds = s, exc.failure, row, need, exc.bounds
    return err
