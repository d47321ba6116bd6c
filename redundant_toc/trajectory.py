r"""The time-optimal trajectory: s(t), sd(t), sdd(t), q(t), qd(t), qdd(t) and tau(t) at any t.

A *profile* (the phase-plane solution, or toppra's) gives s, sd, sdd at time t; the joint path
gives q, q', q''; then qd = q' sd, qdd = q' sdd + q'' sd^2 and tau comes from Pinocchio's RNEA.
Shapes: t (K,) in s; joint quantities (K, n) in rad, rad/s, rad/s^2, N*m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from .bobrow import Switch
from .joint_path import JointPath
from .robot_model import RobotModel
from .torque_limits import TorqueLimits


class Profile(Protocol):
    """What a time-optimal solver returns: the timing s(t) of the path."""

    duration_s: float
    switches: Sequence[Switch]

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (m), sd (m/s), sdd (m/s^2) at t (K,) in s."""


@dataclass(frozen=True)
class TrajectorySample:
    """The trajectory at K instants.

    Attributes:
        t: (K,) s.   s, sd, sdd: (K,) m, m/s, m/s^2.
        q, qd, qdd: (K, n) rad, rad/s, rad/s^2.
        tau: (K, n) joint torques, N*m.
        tau_min, tau_max: (K, n) torque bounds at (q, qd), N*m.
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_min: np.ndarray
    tau_max: np.ndarray

    @property
    def torque_ratio(self) -> np.ndarray:
        r"""(K, n) |tau - mid| / half-width of the bound interval; 1 means at the bound."""
        mid = 0.5 * (self.tau_min + self.tau_max)
        half = 0.5 * (self.tau_max - self.tau_min)
        return np.abs(self.tau - mid) / half


class Trajectory:
    """A profile on a joint path, sampled at any time.

    Args:
        robot: the arm (RNEA for the torques).
        path: the joint path q(s).
        limits: the torque limits (for the bounds and ratios).
        profile: s(t) from a time-optimal solver.
    """

    def __init__(
        self, robot: RobotModel, path: JointPath, limits: TorqueLimits, profile: Profile
    ) -> None:
        self.robot = robot
        self.path = path
        self.limits = limits
        self.profile = profile

    @property
    def duration_s(self) -> float:
        return float(self.profile.duration_s)

    @property
    def switches(self) -> Sequence[Switch]:
        return self.profile.switches

    def sample(self, t) -> TrajectorySample:
        """The trajectory at times t (K,) in s (clipped to [0, duration])."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        s, sd, sdd = self.profile.sample(t)
        q, dq, ddq = self.path.derivatives(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        tau = self.robot.rnea_many(q, qd, qdd)
        lo, hi = self.limits.bounds(q, qd)
        return TrajectorySample(t, s, sd, sdd, q, qd, qdd, tau, np.array(lo), np.array(hi))

    def resample(self, rate_hz: float = 1000.0) -> TrajectorySample:
        """The trajectory on a uniform time grid at ``rate_hz`` (end point included)."""
        count = int(np.ceil(self.duration_s * rate_hz)) + 1
        return self.sample(np.linspace(0.0, self.duration_s, count))
