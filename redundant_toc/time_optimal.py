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

from .bobrow import BobrowOptions, PhasePlaneSolution, solve_bobrow
from .errors import SolverError
from .joint_path import JointPath
from .path_dynamics import PathDynamics, compute_path_dynamics
from .phase_plane import PhasePlane
from .robot_model import RobotModel
from .torque_limits import TorqueLimits
from .trajectory import Trajectory, TrajectorySample

#: largest admissible |tau - mid| / half-width of the output resampled at 1 kHz
MAX_TORQUE_RATIO = 1.001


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
        profile = solve_bobrow(PhasePlane(limits.rows(dyn)), options)
        t1 = time.perf_counter()
        trajectory = Trajectory(robot, path, limits, profile)
        check = trajectory.resample(check_rate_hz)
        ratio = float(check.torque_ratio.max())
        solve_time += t1 - t0
        check_time += time.perf_counter() - t1
        if ratio <= max_torque_ratio:
            return TimeOptimalResult(
                profile, dyn, trajectory, check, int(grid_points), n, solve_time, check_time
            )
        n *= 2
    raise SolverError(
        f"the torques exceed their bounds by {100 * (ratio - 1):.2f} % even on {n // 2} grid "
        f"points; raise solver.grid_points"
    )
