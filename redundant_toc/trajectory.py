r"""The time-optimal trajectory: s(t), sd(t), sdd(t), q(t), qd(t), qdd(t) and tau(t) at any t.

A *profile* (the phase-plane solution, or toppra's) gives s, sd, sdd at time t; the joint path
gives q, q', q''; then qd = q' sd, qdd = q' sdd + q'' sd^2 and tau comes from Pinocchio's RNEA.
Each constraint measures the sampled trajectory against itself (``ratios``: 1 at a bound).
Shapes: t (K,) in s; joint quantities (K, n) in rad, rad/s, rad/s^2, N*m.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .constants import CONTROLLER_RATE_HZ
from .constraints.base import Constraint, of_type
from .constraints.torque import TorqueLimits, torque_bounds
from .dynamics import compute_path_dynamics
from .model.robot import RobotModel
from .paths.joint import JointPath
from .timing.result import Switch


class Profile(Protocol):
    """What a time-optimal solver returns: the timing s(t) of the path."""

    # read-only: the frozen result dataclasses are profiles
    @property
    def duration_s(self) -> float: ...

    @property
    def switches(self) -> Sequence[Switch]: ...

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (m), sd (m/s), sdd (m/s^2) at t (K,) in s."""


@dataclass(frozen=True)
class TrajectorySample:
    """The trajectory at K instants.

    Attributes:
        t: (K,) s.   s, sd, sdd: (K,) m, m/s, m/s^2.
        q, qd, qdd: (K, n) rad, rad/s, rad/s^2.
        tau: (K, n) joint torques, N*m.
        ratios: for each kind of constraint, (K, m) how close the trajectory comes to its
            bounds: |value - mid| / half-width, 1 at a bound (several constraints of a kind: the
            larger of their ratios, row by row; their rows side by side if their m differ).
        tau_min, tau_max: (K, n) torque bounds at (q, qd) that every torque constraint allows
            (the tightest, :func:`~redundant_toc.constraints.torque.torque_bounds`), N*m; None
            without one.
        sddd: (K,) path jerk, per s^3; qddd: (K, n) joint jerks q' sddd + 3 q'' sd sdd +
            q''' sd^3, rad/s^3; tau_rate: (K, n) d tau / dt from Pinocchio's RNEA derivatives,
            N*m/s. None for a profile without a bounded third derivative (bang-bang).
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    ratios: dict[str, np.ndarray]
    tau_min: np.ndarray | None = None
    tau_max: np.ndarray | None = None
    sddd: np.ndarray | None = None
    qddd: np.ndarray | None = None
    tau_rate: np.ndarray | None = None

    @property
    def torque_ratio(self) -> np.ndarray:
        r"""(K, n) |tau - mid| / half-width of the torque bounds; 1 means at the bound.

        Raises:
            KeyError: the trajectory has no torque constraint.
        """
        return self.ratios["torque"]

    def max_ratio(self, kind: str | None = None) -> float:
        """Largest ratio of the constraint ``kind`` (all constraints when None); 0 without any."""
        arrays = [self.ratios[kind]] if kind is not None else list(self.ratios.values())
        return max((float(a.max()) for a in arrays if a.size), default=0.0)

    def min_active_ratio(self) -> float:
        """Smallest over the instants of the largest ratio over all constraints' rows.

        At least 0.999 means that at every instant some constraint is at its bound (bang-bang,
        or sliding along a velocity limit).
        """
        if not self.ratios:
            return 0.0
        per_instant = np.max(np.hstack(list(self.ratios.values())), axis=1)
        return float(per_instant.min())


class Trajectory:
    """A profile on a joint path, sampled at any time.

    Args:
        robot: the arm (RNEA for the torques).
        path: the joint path q(s).
        constraints: the constraints the motion obeys (a list, or one constraint), for the ratios.
        profile: s(t) from a time-optimal solver.
    """

    def __init__(
        self,
        robot: RobotModel,
        path: JointPath,
        constraints: Constraint | Sequence[Constraint],
        profile: Profile,
    ) -> None:
        self.robot = robot
        self.path = path
        self.constraints = (
            (constraints,) if isinstance(constraints, Constraint) else tuple(constraints)
        )
        self.profile = profile

    @property
    def duration_s(self) -> float:
        return float(self.profile.duration_s)

    @property
    def switches(self) -> Sequence[Switch]:
        return self.profile.switches

    def sample(self, t, *, measure: bool = True) -> TrajectorySample:
        """The trajectory at times t (K,) in s (clipped to [0, duration]).

        ``measure=False``: the plan only (s, ..., tau and the torque bounds), without the third
        derivatives and the constraints' ratios (``ratios`` empty): what a controller plays,
        for the simulation's torque law.
        """
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        sddd = qddd = tau_rate = None
        if not measure:
            s, sd, sdd = self.profile.sample(t)
        elif hasattr(self.profile, "sample3"):  # a profile with a bounded jerk
            s, sd, sdd, sddd = self.profile.sample3(t)
        else:
            s, sd, sdd = self.profile.sample(t)
        q, dq, ddq = self.path.derivatives(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        tau = self.robot.rnea_many(q, qd, qdd)
        if sddd is not None:
            dddq = np.atleast_2d(self.path.third_derivative(s))
            qddd = (dq * sddd[:, None] + 3.0 * ddq * (sd * sdd)[:, None]
                    + dddq * (sd ** 3)[:, None])
            tau_rate = self.robot.torque_rate_many(q, qd, qdd, qddd)
        torque = of_type(self.constraints, TorqueLimits)
        lo, hi = torque_bounds(torque, q, qd) if torque else (None, None)
        sample = TrajectorySample(t, s, sd, sdd, q, qd, qdd, tau, {}, lo, hi, sddd=sddd,
                                  qddd=qddd, tau_rate=tau_rate)
        if not measure:
            return sample
        dyn = None
        if any(type(c).ratio is Constraint.ratio for c in self.constraints):
            dyn = compute_path_dynamics(self.robot, self.path, s)  # exact rows at the samples
        for c in self.constraints:   # several of a kind: the larger ratio, as the stream has it
            ratio = np.asarray(c.ratio(sample, dyn), dtype=float)
            seen = sample.ratios.get(c.kind)
            sample.ratios[c.kind] = (ratio if seen is None else np.maximum(seen, ratio)
                                     if seen.shape == ratio.shape else np.hstack([seen, ratio]))
        return sample

    def resample(self, rate_hz: float = CONTROLLER_RATE_HZ) -> TrajectorySample:
        """The trajectory on a uniform time grid at ``rate_hz`` (end point included)."""
        count = int(np.ceil(self.duration_s * rate_hz)) + 1
        return self.sample(np.linspace(0.0, self.duration_s, count))
