r"""Joint-velocity and joint-acceleration limits as path constraints.

With qd = q' sd and qdd = q' sdd + q'' sd^2:

- :class:`JointVelocityLimits`, |qd_i| <= v_i, is first order: -v_i <= q_i'(s) sd <= v_i caps sd
  at the velocity-limit curve sd_v(s) = min_i v_i / |q_i'(s)| (infinite where q_i' = 0). The
  time-optimal profile may slide along sd_v, unlike along the torque MVC.
- :class:`JointAccelerationLimits`, |qdd_i| <= A_i, is second order: rows a = q', b = q'', e = 0,
  c = 0 in [-A_i, A_i].

Units: v in rad/s (m/s for a prismatic joint), A in rad/s^2.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..errors import ConstraintError
from .base import Constraint, ConstraintRows, PathDynamics, Sampled, VelocityRows

if TYPE_CHECKING:
    from ..model.robot import RobotModel
    from ..paths.joint import JointPath


def positive_limits(values: npt.ArrayLike, what: str, unit: str, n: int | None = None,
                    allow_inf: bool = False) -> np.ndarray:
    """``values`` as a float vector, checked positive and finite (``n`` entries if given).

    With ``allow_inf``, an entry may be ``inf``: that joint is not limited (a limits file that
    gives the limit for some joints only); at least one entry must then be finite.

    Raises:
        ConstraintError: naming ``what`` and ``unit``.
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ConstraintError(f"{what} must be a list of numbers ({unit}); got {values!r}") from None
    if arr.ndim != 1 or arr.shape[0] == 0 or (n is not None and arr.shape[0] != n):
        count = f"{n} numbers" if n is not None else "a non-empty list of numbers"
        raise ConstraintError(f"{what} must be {count} ({unit}), one per joint; got {values!r}")
    finite = np.isfinite(arr) | (allow_inf & (arr == np.inf))
    if not np.all(finite) or np.any(arr <= 0.0) or not np.isfinite(arr).any():
        raise ConstraintError(f"{what} must be positive and finite ({unit}); got {values!r}")
    return arr


class JointVelocityLimits(Constraint):
    r"""|qd_i| <= v_i for every joint.

    Args:
        limits: (n,) velocity limits v, rad/s, positive.
    """

    kind = "joint_velocity"
    order = 1

    def __init__(self, limits: npt.ArrayLike) -> None:
        self.limits = positive_limits(limits, "joint-velocity limits", "rad/s")

    @classmethod
    def from_robot(cls, robot: RobotModel) -> JointVelocityLimits:
        """The URDF's velocity limits of ``robot`` (a :class:`~redundant_toc.RobotModel`)."""
        return cls(robot.joints.velocity_rad_s)

    def rows(self, dyn: PathDynamics) -> VelocityRows:
        shape = dyn.dq.shape
        self._check_dof(shape[1])
        return VelocityRows(
            s=dyn.s,
            e=dyn.dq,
            lo=np.broadcast_to(-self.limits, shape).copy(),
            hi=np.broadcast_to(self.limits, shape).copy(),
        )

    def ratio(self, sample: Sampled, dyn: PathDynamics | None) -> np.ndarray:
        """|qd_i| / v_i on the sampled trajectory."""
        out: np.ndarray = np.abs(sample.qd) / self.limits
        return out

    def describe(self) -> str:
        return f"joint velocity, |qd| <= {_fmt(self.limits)} rad/s"

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> Any:
        """toppra's own ``JointVelocityConstraint`` (linear in x = sd^2)."""
        import toppra.constraint as tc

        return tc.JointVelocityConstraint(np.column_stack((-self.limits, self.limits)))

    def _check_dof(self, n: int) -> None:
        if self.limits.shape[0] != n:
            raise ConstraintError(
                f"joint-velocity limits have {self.limits.shape[0]} values but the path has {n} "
                f"joints; give one limit per joint"
            )


class JointAccelerationLimits(Constraint):
    r"""|qdd_i| <= A_i for every joint.

    Args:
        limits: (n,) acceleration limits A, rad/s^2, positive; ``inf`` for a joint that is not
            limited (it gets no row).
    """

    kind = "joint_acceleration"
    order = 2

    def __init__(self, limits: npt.ArrayLike) -> None:
        self.limits = positive_limits(limits, "joint-acceleration limits", "rad/s^2",
                                      allow_inf=True)

    def rows(self, dyn: PathDynamics) -> ConstraintRows:
        shape = dyn.dq.shape
        if self.limits.shape[0] != shape[1]:
            raise ConstraintError(
                f"joint-acceleration limits have {self.limits.shape[0]} values but the path has "
                f"{shape[1]} joints; give one limit per joint"
            )
        j = np.flatnonzero(np.isfinite(self.limits))  # the limited joints
        shape = (shape[0], j.shape[0])
        zero = np.zeros(shape)
        return ConstraintRows(
            s=dyn.s, a=dyn.dq[:, j], b=dyn.ddq[:, j], e=zero, c=zero.copy(),
            lo=np.broadcast_to(-self.limits[j], shape).copy(),
            hi=np.broadcast_to(self.limits[j], shape).copy(),
        )

    def ratio(self, sample: Sampled, dyn: PathDynamics | None) -> np.ndarray:
        """|qdd_i| / A_i on the sampled trajectory."""
        out: np.ndarray = np.abs(sample.qdd) / self.limits
        return out

    def describe(self) -> str:
        return f"joint acceleration, |qdd| <= {_fmt(self.limits)} rad/s^2"

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> Any:
        """toppra's own ``JointAccelerationConstraint`` (interpolation scheme)."""
        import toppra.constraint as tc

        big = np.where(np.isfinite(self.limits), self.limits, 1e30)  # toppra wants numbers
        return tc.JointAccelerationConstraint(
            np.column_stack((-big, big)),
            discretization_scheme=tc.DiscretizationType.Interpolation,
        )


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"
