r"""The toppra boundary: our joint path and our RNEA, handed to toppra (Pham & Pham 2018).

toppra is the independent check of our phase-plane solver. It solves the same joint path (our
:class:`~.joint_path.JointPath`, adapted once here to toppra's ``AbstractGeometricPath``) with the
same dynamics (Pinocchio's RNEA through :meth:`RobotModel.rnea`) under the same constraints, with
the interpolation discretization and the ``ParametrizeConstAccel`` parametrizer.

toppra's constraints are linear in x = sd^2; the source's velocity-dependent limits are linear in
sd and so cannot be given to it exactly: :func:`solve_toppra` refuses them.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ..constraints.base import Constraint, ConstraintRows, VelocityRows, not_for_toppra
from ..errors import SolverError
from ..model.robot import RobotModel
from ..paths.joint import JointPath
from .result import Switch, SwitchKind


def _toppra() -> Any:
    import toppra  # imported at the boundary only
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging("WARNING")
    return toppra


def make_toppra_path(path: JointPath) -> Any:
    """Wrap a :class:`JointPath` as a toppra ``AbstractGeometricPath``."""
    toppra = _toppra()
    # toppra's base class, looked up on the module imported at run time (no type information)
    geometric_path: Any = toppra.interpolator.AbstractGeometricPath

    class _ToppraJointPath(geometric_path):  # type: ignore[misc]  # toppra has no type information
        def __call__(self, path_positions: npt.ArrayLike, order: int = 0) -> np.ndarray:
            return path(path_positions, order)

        @property
        def dof(self) -> int:
            return path.dof

        @property
        def path_interval(self) -> np.ndarray:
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
        out: np.ndarray = (self.sd[1:] ** 2 - self.sd[:-1] ** 2) / (2.0 * np.diff(self.s))
        return out

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (m), sd (m/s), sdd (m/s^2) at t (K,) in s."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.s.shape[0] - 2)
        dt = t - self.t[k]
        sdd = self.sdd[k]
        sd = np.maximum(self.sd[k] + sdd * dt, 0.0)
        s = np.clip(self.s[k] + self.sd[k] * dt + 0.5 * sdd * dt * dt, 0.0, self.s[-1])
        return s, sd, sdd


def solve_toppra(
    robot: RobotModel,
    path: JointPath,
    constraints: Constraint | Sequence[Constraint],
    grid_points: int,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
) -> ToppraResult:
    """Solve the time-optimal parameterization of ``path`` with toppra.

    Each constraint is handed over as toppra's own class where one exists
    (``JointTorqueConstraint`` with Pinocchio's RNEA, ``JointVelocityConstraint``,
    ``JointAccelerationConstraint``); a user's constraint goes through :func:`rows_constraint`.
    A path with a ``to_toppra()`` method (a joint-waypoint spline) is given as toppra's own
    ``SplineInterpolator``; any other :class:`JointPath` through :func:`make_toppra_path`.

    Args:
        robot: the arm (its RNEA is the inverse dynamics toppra uses).
        path: the joint path.
        constraints: the constraints (or one); all must be linear in x = sd^2.
        grid_points: number of grid points (uniform in s), at least 2.
        sd_start, sd_end: path speeds at the ends, m/s (toppra's ``sd_start``, ``sd_end``).

    Raises:
        ConstraintError: a constraint toppra cannot take (velocity-dependent torque limits, a
            callable bound).
        SolverError: toppra finds the path infeasible or fails.
    """
    if isinstance(constraints, Constraint):
        constraints = (constraints,)
    toppra = _toppra()
    start = time.perf_counter()
    tp_constraints = []
    for c in constraints:
        own = c.toppra_constraint(robot, path)
        tp_constraints.append(rows_constraint(c, robot, path) if own is None else own)
    tp_path = path.to_toppra() if hasattr(path, "to_toppra") else make_toppra_path(path)
    grid = np.linspace(0.0, path.length, int(grid_points))
    algo = toppra.algorithm.TOPPRA(
        tp_constraints, tp_path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
    )
    sdd_vec, sd_vec, _ = algo.compute_parameterization(float(sd_start), float(sd_end))
    elapsed = time.perf_counter() - start
    if sd_vec is None or not np.all(np.isfinite(sd_vec)):
        raise SolverError(
            f"toppra finds the path infeasible at {grid_points} grid points "
            f"(return code {algo.problem_data.return_code})"
        )
    return toppra_result(grid, sd_vec, elapsed)


def toppra_result(grid: np.ndarray, sd: npt.ArrayLike, solve_time_s: float) -> ToppraResult:
    """toppra's sd on its grid as a profile (``ParametrizeConstAccel``: constant sdd on each
    interval, dt = 2 ds / (sd_i + sd_{i+1})).

    Args:
        grid: (N,) toppra's grid, in the path's unit.   sd: (N,) its sd there, per s.
        solve_time_s: the wall time of the solve, s.
    """
    sd = np.asarray(sd, dtype=float)
    ds = np.diff(grid)
    t = np.concatenate(([0.0], np.cumsum(2.0 * ds / (sd[:-1] + sd[1:]))))
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
    turns = np.nonzero((sdd[:-1] >= 0.0) & (sdd[1:] < 0.0))[0] + 1
    switches = tuple(
        Switch(float(grid[k]), float(sd[k]), float(t[k]), SwitchKind.CROSSING) for k in turns
    )
    return ToppraResult(float(t[-1]), solve_time_s, grid.shape[0], grid, sd, t, switches)


def rows_constraint(constraint: Constraint, robot: RobotModel, path: JointPath) -> Any:
    """A toppra ``LinearConstraint`` that evaluates ``constraint``'s rows on toppra's grid.

    Second-order rows lo <= a sdd + b sd^2 + c <= hi become toppra's a u + b x + c = v,
    F v <= g; first-order rows lo <= e sd <= hi become x <= min_j (bound_j)^2.

    Raises:
        ConstraintError: the rows have a term linear in sd (e != 0) or a callable bound.
    """
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    from ..dynamics import compute_path_dynamics

    class _RowsConstraint(LinearConstraint):  # type: ignore[misc]  # toppra has no type information
        def __init__(self) -> None:
            super().__init__()
            self.dof = path.dof
            self.discretization_type = DiscretizationType.Interpolation

        def compute_constraint_params(self, tp_path: Any, gridpoints: npt.ArrayLike, *args: Any,
                                      **kwargs: Any) -> Any:
            dyn = compute_path_dynamics(robot, path, np.asarray(gridpoints, dtype=float))
            rows = constraint.rows(dyn)
            if isinstance(rows, VelocityRows):
                e = rows.e
                with np.errstate(divide="ignore", invalid="ignore"):
                    bound = np.where(e > 0, rows.hi / e, np.where(e < 0, rows.lo / e, np.inf))
                xmax = np.minimum(bound.min(axis=1), 1e8) ** 2
                xbound = np.column_stack((np.zeros_like(xmax), xmax))
                return None, None, None, None, None, None, xbound
            if not isinstance(rows, ConstraintRows):  # third order: toppra's are second order
                raise not_for_toppra(constraint, "is of third order (it bounds sddd)")
            if rows.bounds_fn is not None or np.any(rows.e != 0.0):
                raise not_for_toppra(constraint, "depends on sd linearly or through a callable")
            m = rows.m
            eye = np.eye(m)
            F = np.broadcast_to(np.vstack((eye, -eye)), (rows.s.shape[0], 2 * m, m)).copy()
            g = np.hstack((rows.hi, -rows.lo))
            return canlinear_colloc_to_interpolate(
                rows.a, rows.b, rows.c, F, g, None, None, np.asarray(gridpoints)
            )

    return _RowsConstraint()
