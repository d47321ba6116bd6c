r"""Third-order limits: joint jerks and torque rates (they bound the path jerk sddd).

Along the path, with qd = q' sd, qdd = q' sdd + q'' sd^2 and tau = a sdd + b sd^2 + c:

.. math::
    \dddot q = q' \dddot s + 3 q'' \dot s \ddot s + q''' \dot s^3, \qquad
    \dot\tau = a \dddot s + (a' + 2 b) \dot s \ddot s + b' \dot s^3 + c' \dot s,

primes d/ds. Both are linear in sddd, the control of a third-order solver, with terms that depend
on (s, sd, sdd): :class:`~redundant_toc.constraints.base.ThirdOrderRows`. A bang-bang profile
jumps in sdd at its switches, so its jerk and torque rate are unbounded there: these limits need
:mod:`redundant_toc.timing.third_order`, and toppra cannot take them.

- :class:`JointJerkLimits`: |qddd_i| <= J_i (rad/s^3), libfranka's and MoveIt's ``max_jerk``.
- :class:`TorqueRateLimits`: |d tau_i / dt| <= R_i (N*m/s), libfranka's torque-rate limit.

The velocity-dependent torque limits' moving bound k qd does not enter d tau / dt: the rate
limit is on the torque itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

import numpy as np
import numpy.typing as npt

from ..errors import ConstraintError
from .base import Constraint, PathDynamics, Sampled, ThirdOrderRows
from .joint_limits import positive_limits

if TYPE_CHECKING:
    from ..model.robot import RobotModel
    from ..paths.joint import JointPath


class _RateLimits(Constraint):
    """A third-order limit |value_i| <= limit_i per joint, ``inf`` for a joint not limited."""

    order = 3
    #: what the limits are called in messages, and their unit
    what: str = ""
    unit: str = ""
    #: the measured quantity: its field of a sampled trajectory, its name and symbol in
    #: reports, and what a bang-bang profile jumps in (so that it has none)
    field: str = ""
    label: str = ""
    symbol: str = ""
    jumps: str = ""

    def __init__(self, limits: npt.ArrayLike) -> None:
        self.limits = positive_limits(limits, self.what, self.unit, allow_inf=True)

    def _joints(self, n: int) -> np.ndarray:
        if self.limits.shape[0] != n:
            raise ConstraintError(
                f"{self.what} have {self.limits.shape[0]} values but the path has {n} joints; "
                f"give one limit per joint"
            )
        return np.flatnonzero(np.isfinite(self.limits))

    def _rows(self, dyn: PathDynamics, j: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray,
              D: np.ndarray) -> ThirdOrderRows:
        lim = self.limits[j]
        return ThirdOrderRows(s=dyn.s, A=A, B=B, C=C, D=D, lo=-lim, hi=lim.copy())

    def ratio(self, sample: Sampled, dyn: PathDynamics | None) -> np.ndarray:
        """|value_i| / limit_i on the sampled trajectory (its ``field``).

        Raises:
            ConstraintError: the sample has no such value (a bang-bang profile).
        """
        value = getattr(sample, self.field)
        if value is None:
            raise ConstraintError(
                f"{self.what} need a profile with a bounded jerk; a bang-bang profile jumps in "
                f"{self.jumps} at its switches"
            )
        out: np.ndarray = np.abs(value) / self.limits
        return out

    def describe(self) -> str:
        return f"{self.label}, |{self.symbol}| <= {_fmt(self.limits)} {self.unit}"

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> NoReturn:
        """toppra takes no third-order constraint.

        Raises:
            ConstraintError: always.
        """
        raise ConstraintError(
            f"toppra takes only constraints linear in sd^2; the {self.kind} constraint "
            f"({self.describe()}) is third order (it bounds the path jerk): solve with the bobrow "
            f"solver, which runs the third-order one, or drop the {self.what}"
        )


class JointJerkLimits(_RateLimits):
    r"""|qddd_i| <= J_i for every joint: rows A = q', B = 3 q'', C = q''', D = 0.

    Args:
        limits: (n,) jerk limits J, rad/s^3 (m/s^3 for a prismatic joint), positive; ``inf``
            for a joint that is not limited.
    """

    kind = "joint_jerk"
    what = "joint-jerk limits"
    unit = "rad/s^3"
    field, label, symbol, jumps = "qddd", "joint jerk", "qddd", "acceleration"

    def rows(self, dyn: PathDynamics) -> ThirdOrderRows:
        j = self._joints(dyn.dq.shape[1])
        if dyn.dddq is None:
            raise ConstraintError("joint-jerk limits need q'''(s) in the path dynamics")
        zero = np.zeros((dyn.s.shape[0], j.shape[0]))
        return self._rows(dyn, j, dyn.dq[:, j], 3.0 * dyn.ddq[:, j], dyn.dddq[:, j], zero)



class TorqueRateLimits(_RateLimits):
    r"""|d tau_i / dt| <= R_i for every joint: rows A = a, B = a' + 2 b, C = b', D = c'.

    Args:
        limits: (n,) torque-rate limits R, N*m/s, positive; ``inf`` for a joint that is not
            limited.
    """

    kind = "torque_rate"
    what = "torque-rate limits"
    unit = "N*m/s"
    #: the torque rate of a sample comes from Pinocchio's RNEA derivatives, not from the rows
    field, label, symbol, jumps = "tau_rate", "torque rate", "d tau/dt", "torque"

    def rows(self, dyn: PathDynamics) -> ThirdOrderRows:
        j = self._joints(dyn.a.shape[1])
        if dyn.da is None or dyn.db is None or dyn.dc is None:
            raise ConstraintError("torque-rate limits need a'(s), b'(s), c'(s) in the path dynamics")
        return self._rows(dyn, j, dyn.a[:, j], dyn.da[:, j] + 2.0 * dyn.b[:, j], dyn.db[:, j],
                          dyn.dc[:, j])



def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"
