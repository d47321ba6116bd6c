r"""Torque limits as path constraints (second order: they bound sdd at each (s, sd)).

Each limit type answers ``bounds(q, qd) -> (tau_min, tau_max)`` for checking a trajectory, and
turns :class:`~redundant_toc.dynamics.PathDynamics` into
:class:`~redundant_toc.constraints.base.ConstraintRows` for the phase-plane solver:

- :class:`ConstantTorqueLimits`: tau_min <= tau <= tau_max (what toppra also takes).
- :class:`VelocityDependentTorqueLimits`: the source's tau_max = k qd + T, tau_min = k qd - T
  [6.1.1-6.1.2] (k in N*m*s/rad, 1 by default). With qd = q' sd the bound is linear in sd, so the
  row is a sdd + b sd^2 - k q' sd + c in [-T, T].
- :class:`CallableTorqueLimits`: any ``fn(q, qd) -> (tau_min, tau_max)``, e.g. a motor torque-speed
  line.

Shapes: q, qd (N, n) or (n,); returned bounds have the same leading shape. Torques in N*m.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..errors import ConstraintError
from ..splines import cubic_spline
from .base import (
    Constraint,
    ConstraintRows,
    PathDynamics,
    Sampled,
    interval_ratio,
    not_for_toppra,
)

if TYPE_CHECKING:
    from ..model.robot import RobotModel
    from ..paths.joint import JointPath


def _positive_vector(values: npt.ArrayLike, n: int | None, what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        raise ConstraintError(f"{what} must be a list of {n or 'some'} numbers; got {values!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ConstraintError(f"{what} must be positive and finite (N*m); got {values!r}")
    return arr


class TorqueLimits(Constraint):
    """Bounds on the joint torques tau = M(q) qdd + h(q, qd), N*m, one row per joint."""

    kind = "torque"
    order = 2
    #: the limits' form, as named in problem files and reports
    form: str = ""

    @abstractmethod
    def bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """tau_min, tau_max (N*m) at joint angles q (rad) and rates qd (rad/s)."""

    @abstractmethod
    def rows(self, dyn: PathDynamics) -> ConstraintRows:
        """Phase-plane rows of these limits along the path (a = M q', b, e, c as documented)."""

    def torque_ratio(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        r"""|tau - mid| / half-width of the bound interval, per joint; 1 means at the bound."""
        lo, hi = self.bounds(q, qd)
        return interval_ratio(tau, lo, hi)

    def ratio(self, sample: Sampled, dyn: PathDynamics | None) -> np.ndarray:
        """Torques from RNEA on the sampled trajectory against the bounds at its (q, qd)."""
        return self.torque_ratio(sample.q, sample.qd, sample.tau)

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> Any:
        """Only constant limits are linear in sd^2; the others are refused.

        Raises:
            ConstraintError: always, for limits that depend on qd.
        """
        raise not_for_toppra(self, "depends on qd = q' sd, linear in sd")


class ConstantTorqueLimits(TorqueLimits):
    """tau_min <= tau <= tau_max with constant bounds (tau_min = -tau_max by default).

    Args:
        tau_max: (n,) upper bounds, N*m, positive.
        tau_min: (n,) lower bounds, N*m; default -tau_max.
    """

    form = "constant"

    def __init__(self, tau_max: npt.ArrayLike, tau_min: npt.ArrayLike | None = None) -> None:
        self.tau_max = _positive_vector(tau_max, None, "torque limits")
        self.tau_min = -self.tau_max if tau_min is None else np.asarray(tau_min, dtype=float)
        if self.tau_min.shape != self.tau_max.shape or np.any(self.tau_min >= self.tau_max):
            raise ConstraintError("tau_min must be below tau_max for every joint")

    def bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = np.shape(qd)
        return np.broadcast_to(self.tau_min, shape), np.broadcast_to(self.tau_max, shape)

    def rows(self, dyn: PathDynamics) -> ConstraintRows:
        shape = dyn.a.shape
        return ConstraintRows(
            s=dyn.s,
            a=dyn.a,
            b=dyn.b,
            e=np.zeros(shape),
            c=dyn.c,
            lo=np.broadcast_to(self.tau_min, shape).copy(),
            hi=np.broadcast_to(self.tau_max, shape).copy(),
        )

    def describe(self) -> str:
        if np.array_equal(self.tau_min, -self.tau_max):
            return f"constant, |tau| <= {_fmt(self.tau_max)} N*m"
        return f"constant, tau in [{_fmt(self.tau_min)}, {_fmt(self.tau_max)}] N*m"

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> Any:
        """toppra's own ``JointTorqueConstraint`` with Pinocchio's RNEA (interpolation scheme)."""
        import toppra.constraint as tc

        return tc.JointTorqueConstraint(
            robot.rnea_direct,
            np.column_stack((self.tau_min, self.tau_max)),
            np.zeros(self.tau_max.shape[0]),
            discretization_scheme=tc.DiscretizationType.Interpolation,
        )


class VelocityDependentTorqueLimits(TorqueLimits):
    r"""The source's tau_max = k qd + T, tau_min = k qd - T [6.1.1-6.1.2].

    Args:
        T: (n,) torque half-widths, N*m, positive.
        k: (n,) or float, coefficient in N*m*s/rad (1 in the source).
    """

    form = "velocity_dependent"

    def __init__(self, T: npt.ArrayLike, k: npt.ArrayLike = 1.0) -> None:
        self.T = _positive_vector(T, None, "torque limits")
        self.k = np.broadcast_to(np.asarray(k, dtype=float), self.T.shape).copy()
        if not np.all(np.isfinite(self.k)):
            raise ConstraintError(f"velocity coefficient must be finite; got {k!r}")

    def bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        qd = np.asarray(qd, dtype=float)
        return self.k * qd - self.T, self.k * qd + self.T

    def rows(self, dyn: PathDynamics) -> ConstraintRows:
        shape = dyn.a.shape
        return ConstraintRows(
            s=dyn.s,
            a=dyn.a,
            b=dyn.b,
            e=-self.k * dyn.dq,
            c=dyn.c,
            lo=np.broadcast_to(-self.T, shape).copy(),
            hi=np.broadcast_to(self.T, shape).copy(),
        )

    def describe(self) -> str:
        k = _fmt(self.k)
        return f"velocity-dependent, tau in k*qd -/+ T with T = {_fmt(self.T)} N*m, k = {k} N*m*s/rad"


class CallableTorqueLimits(TorqueLimits):
    r"""Bounds from a user function ``fn(q (n,), qd (n,)) -> (tau_min (n,), tau_max (n,))``.

    Between grid points the phase plane interpolates q and q' with cubic splines and calls ``fn``
    at qd = q' sd, so the bounds may depend on q and qd in any way.
    """

    form = "callable"

    def __init__(self, fn: Callable[[np.ndarray, np.ndarray], tuple[Any, Any]],
                 name: str = "callable") -> None:
        self.fn = fn
        self.name = name

    def bounds(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if q.ndim == 1:
            lo, hi = self.fn(q, qd)
            return np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        pairs = [self.fn(qi, vi) for qi, vi in zip(q, qd)]
        return (
            np.array([p[0] for p in pairs], dtype=float),
            np.array([p[1] for p in pairs], dtype=float),
        )

    def rows(self, dyn: PathDynamics) -> ConstraintRows:
        shape = dyn.a.shape
        spline = cubic_spline(dyn.s, np.hstack((dyn.q, dyn.dq)))
        n = dyn.q.shape[1]

        def bounds_fn(s: np.ndarray, sd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            vals = spline(np.atleast_1d(s))
            q, dq = vals[:, :n], vals[:, n:]
            return self.bounds(q, dq * np.atleast_1d(sd)[:, None])

        return ConstraintRows(
            s=dyn.s,
            a=dyn.a,
            b=dyn.b,
            e=np.zeros(shape),
            c=dyn.c,
            lo=np.full(shape, np.nan),
            hi=np.full(shape, np.nan),
            bounds_fn=bounds_fn,
        )

    def describe(self) -> str:
        return f"callable ({self.name})"


def torque_bounds(limits: Iterable[TorqueLimits], q: np.ndarray, qd: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The torque bounds that every one of ``limits`` allows at joint angles q (rad) and rates qd
    (rad/s): the largest tau_min and the smallest tau_max, N*m, shaped like qd (-inf, inf
    without any limits)."""
    lo, hi = np.full(np.shape(qd), -np.inf), np.full(np.shape(qd), np.inf)
    for c in limits:
        c_lo, c_hi = c.bounds(q, qd)
        lo, hi = np.maximum(lo, c_lo), np.minimum(hi, c_hi)
    return lo, hi


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"
