r"""The toppra boundary: our joint path and our RNEA, handed to toppra (Pham & Pham 2018).

toppra is the independent check of our phase-plane solver. It solves the same joint path (our
:class:`~.joint_path.JointPath`, adapted once here to toppra's ``AbstractGeometricPath``) with the
same dynamics (Pinocchio's RNEA through :meth:`RobotModel.rnea`) under constant torque limits, with
the interpolation discretization and the ``ParametrizeConstAccel`` parametrizer.

toppra's constraints are linear in x = sd^2; the source's velocity-dependent limits are linear in
sd and so cannot be given to it exactly (SPEC section 5): :func:`solve_toppra` refuses them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .bobrow import Switch, SwitchKind
from .errors import ProblemFileError, SolverError
from .joint_path import JointPath
from .robot_model import RobotModel
from .torque_limits import ConstantTorqueLimits, TorqueLimits


def _toppra():
    import toppra  # imported at the boundary only
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    return toppra


def make_toppra_path(path: JointPath):
    """Wrap a :class:`JointPath` as a toppra ``AbstractGeometricPath``."""
    toppra = _toppra()

    class _ToppraJointPath(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, path_positions, order=0):
            return path(path_positions, order)

        @property
        def dof(self):
            return path.dof

        @property
        def path_interval(self):
            return np.array([0.0, path.length])

    return _ToppraJointPath()


@dataclass(frozen=True)
class ToppraResult:
    """toppra's answer on our joint path, usable as a :class:`~.trajectory.Profile`.

    Between grid points the parameterization has constant sdd (``ParametrizeConstAccel``).

    Attributes:
        duration_s: duration of toppra's trajectory, s.
        solve_time_s: wall time of constraint evaluation (RNEA) plus the solve, s.
        grid_points: number of grid points toppra used.
        s: (N,) toppra's grid, m.
        sd: (N,) toppra's sd on the grid, m/s.
        t: (N,) time at the grid points, s.
        switches: where sdd turns from acceleration to deceleration (grid resolution).
    """

    duration_s: float
    solve_time_s: float
    grid_points: int
    s: np.ndarray
    sd: np.ndarray
    t: np.ndarray
    switches: tuple[Switch, ...]

    @property
    def sdd(self) -> np.ndarray:
        """(N - 1,) constant sdd on each grid interval, m/s^2."""
        return (self.sd[1:] ** 2 - self.sd[:-1] ** 2) / (2.0 * np.diff(self.s))

    def sample(self, t):
        """s (m), sd (m/s), sdd (m/s^2) at t (K,) in s."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.s.shape[0] - 2)
        dt = t - self.t[k]
        sdd = self.sdd[k]
        sd = np.maximum(self.sd[k] + sdd * dt, 0.0)
        s = np.clip(self.s[k] + self.sd[k] * dt + 0.5 * sdd * dt * dt, 0.0, self.s[-1])
        return s, sd, sdd


def solve_toppra(
    robot: RobotModel, path: JointPath, limits: TorqueLimits, grid_points: int
) -> ToppraResult:
    """Solve the time-optimal parameterization of ``path`` with toppra.

    Args:
        robot: the arm (its RNEA is the inverse dynamics toppra uses).
        path: the joint path.
        limits: must be :class:`ConstantTorqueLimits`.
        grid_points: number of grid points (uniform in s), at least 2.

    Raises:
        ProblemFileError: the limits are not constant.
        SolverError: toppra finds the path infeasible or fails.
    """
    if not isinstance(limits, ConstantTorqueLimits):
        raise ProblemFileError(
            f"toppra takes only constant torque limits (its constraints are linear in sd^2); "
            f"got {limits.kind} limits: set [torque_limits] kind = \"constant\" or use the "
            f"bobrow solver"
        )
    toppra = _toppra()
    start = time.perf_counter()
    tau_lim = np.column_stack((limits.tau_min, limits.tau_max))
    constraint = toppra.constraint.JointTorqueConstraint(
        robot.rnea,
        tau_lim,
        np.zeros(robot.nq),
        discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
    )
    grid = np.linspace(0.0, path.length, int(grid_points))
    algo = toppra.algorithm.TOPPRA(
        [constraint],
        make_toppra_path(path),
        gridpoints=grid,
        parametrizer="ParametrizeConstAccel",
    )
    sdd_vec, sd_vec, _ = algo.compute_parameterization(0.0, 0.0)
    elapsed = time.perf_counter() - start
    if sd_vec is None or not np.all(np.isfinite(sd_vec)):
        raise SolverError(
            f"toppra finds the path infeasible at {grid_points} grid points "
            f"(return code {algo.problem_data.return_code})"
        )
    sd = np.asarray(sd_vec, dtype=float)
    # ParametrizeConstAccel: constant sdd on each interval, dt = 2 ds / (sd_i + sd_{i+1})
    ds = np.diff(grid)
    t = np.concatenate(([0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))))
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    turns = np.nonzero((sdd[:-1] >= 0.0) & (sdd[1:] < 0.0))[0] + 1
    switches = tuple(
        Switch(float(grid[k]), float(sd[k]), float(t[k]), SwitchKind.CROSSING) for k in turns
    )
    return ToppraResult(float(t[-1]), elapsed, grid.shape[0], grid, sd, t, switches)
