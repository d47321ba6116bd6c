r"""The trajectory as a joint controller receives it, and what that controller sees.

A position-controlled arm takes one command per control period h = 1 / rate (1 kHz for
libfranka): the rows of a stream are the trajectory at t_k = k h exactly. A time-optimal
duration t_f is rarely a whole number of periods, so the stream plays the motion slowed by the
uniform time scale kappa = ceil(t_f / h) h / t_f (at most 1 + h / t_f): t -> kappa t divides
velocities by kappa, accelerations by kappa^2 and jerks by kappa^3, and turns the torques into
g + (tau - g) / kappa^2, a convex combination of tau and the holding torque g; the last row is
the end of the path, at rest, at t = ceil(t_f / h) h.

:func:`controller_check` then measures the stream the way a controller does (libfranka checks
every command it is sent): velocities, accelerations and jerks by backward differences of the
commanded positions, with the arm held at rest at the first row before the stream and at the
last after it (so a jump at either end is seen; an end that moves continues at its velocity);
torques by RNEA at each row with the central differences as velocity and acceleration; torque
rates by differences of those torques. Each is held against the limits of the problem.

Shapes: t (K,) in s; q and the differences (K, n) in rad, rad/s, rad/s^2, rad/s^3.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from .constants import CONTROLLER_RATE_HZ
from .constraints.base import Constraint
from .constraints.joint_limits import JointAccelerationLimits, JointVelocityLimits
from .constraints.third_order import JointJerkLimits, TorqueRateLimits
from .constraints.torque import TorqueLimits
from .errors import OptionError
from .trajectory import Trajectory

#: rows of rest held before and after the stream in the controller's differences
REST_ROWS = 3

#: a stream longer than this is not checked (RNEA on each row: minutes beyond it)
MAX_ROWS = 5_000_000


class TimeScaledProfile:
    """A profile played ``scale`` times slower: s~(t) = s(t / scale).

    Args:
        profile: any profile (``duration_s``, ``switches``, ``sample(t)``; ``sample3`` kept).
        scale: kappa >= 1.
        duration_s: the scaled duration when it must be exact (K periods: K / rate), s.
    """

    def __init__(self, profile, scale: float, duration_s: float | None = None) -> None:
        self.base = profile
        self.scale = float(scale)
        self.duration_s = (float(profile.duration_s) * self.scale if duration_s is None
                           else float(duration_s))
        self.switches = tuple(profile.switches)
        if hasattr(profile, "sample3"):
            self.sample3 = self._sample3

    def sample(self, t):
        """s, sd, sdd at t (K,) in s."""
        s, sd, sdd = self.base.sample(np.asarray(t, dtype=float) / self.scale)
        return s, sd / self.scale, sdd / self.scale ** 2

    def _sample3(self, t):
        s, sd, sdd, sddd = self.base.sample3(np.asarray(t, dtype=float) / self.scale)
        k = self.scale
        return s, sd / k, sdd / k ** 2, sddd / k ** 3


def periods(duration_s: float, rate_hz: float) -> int:
    """Control periods of the stream of a motion of ``duration_s`` at ``rate_hz``: ceil(t_f rate),
    at least 1 (the stream has that many rows plus one)."""
    return max(1, math.ceil(float(duration_s) * float(rate_hz)))


def on_period(trajectory: Trajectory, rate_hz: float) -> Trajectory:
    """``trajectory`` slowed to end on a whole control period, at exactly K / rate (see the
    module docstring); the trajectory itself when it already does or lasts no time."""
    duration = trajectory.duration_s
    if not duration > 0.0:
        return trajectory
    K = periods(duration, rate_hz)
    end = K / float(rate_hz)
    if end == duration:
        return trajectory
    return Trajectory(trajectory.robot, trajectory.path, trajectory.constraints,
                      TimeScaledProfile(trajectory.profile, max(end / duration, 1.0), end))


def stream_times(duration_s: float, rate_hz: float) -> np.ndarray:
    """t_k = k / rate for k = 0 .. ceil(t_f rate): the rows' times, s."""
    return np.arange(periods(duration_s, rate_hz) + 1, dtype=float) / float(rate_hz)


@dataclass(frozen=True)
class ControllerCheck:
    """The stream as a controller sees it (:func:`controller_check`).

    Attributes:
        rate_hz: the control rate.   rows: rows of the stream (periods + 1).
        duration_s: the stream's duration, a whole number of periods, s.
        time_scale: kappa, the stream's duration over the solved t_f (>= 1).
        ratios: for each limit of the problem that a controller checks (``joint_velocity``,
            ``joint_acceleration``, ``joint_jerk``, ``torque``, ``torque_rate``), the largest
            |value| / limit over the stream and the joints (1 = at the limit).
        worst: for each of them, (time in s, joint index) where it is largest.
        tau: (rows, n) the torques the controller's differences imply (RNEA), N*m.
    """

    rate_hz: float
    rows: int
    duration_s: float
    time_scale: float
    ratios: dict
    worst: dict
    tau: np.ndarray

    def max_ratio(self) -> float:
        """The largest ratio of all (0 when no limit is checked)."""
        return max(self.ratios.values(), default=0.0)


def _held(q: np.ndarray, qd_start=None, qd_end=None, h: float = 1.0) -> np.ndarray:
    """q with REST_ROWS rows before and after it: the arm moving at the boundary velocity
    (qd_start before the first row, qd_end after the last, rad/s; None: at rest, the rows
    repeated) with no acceleration, as a neighbouring motion at constant speed would be."""
    k = np.arange(1, REST_ROWS + 1, dtype=float)[:, None] * h
    before = q[:1] if qd_start is None else q[:1] - k[::-1] * qd_start
    after = q[-1:] if qd_end is None else q[-1:] + k * qd_end
    before = np.broadcast_to(before, (REST_ROWS, q.shape[1]))
    after = np.broadcast_to(after, (REST_ROWS, q.shape[1]))
    return np.vstack((before, q, after))


def boundary_velocities(stream) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The joint velocities (n,) at the stream's two ends, rad/s, None for an end at rest."""
    t = np.array([0.0, stream.duration_s])
    s, sd, _ = stream.profile.sample(t)
    if not np.any(sd > 0.0):
        return None, None
    dq = np.atleast_2d(stream.path.dq(s))
    return cast("tuple[np.ndarray | None, np.ndarray | None]",  # the two ends
                tuple(None if sd[i] == 0.0 else dq[i] * sd[i] for i in range(2)))


def controller_check(trajectory: Trajectory, rate_hz: float = CONTROLLER_RATE_HZ,
                     constraints: Sequence[Constraint] | None = None) -> ControllerCheck:
    """Stream ``trajectory`` at ``rate_hz`` (on the period) and measure it as the controller does.

    Args:
        trajectory: the (unscaled) trajectory.
        rate_hz: the control rate, Hz.
        constraints: the limits to hold it against (default: the trajectory's).

    Raises:
        OptionError: ``rate_hz`` not positive and finite.
    """
    try:
        rate = float(rate_hz)
    except (TypeError, ValueError):
        raise OptionError(f"the control rate must be a number in Hz; got {rate_hz!r}") from None
    if not (math.isfinite(rate) and rate > 0.0):
        raise OptionError(f"the control rate must be positive and finite; got {rate_hz!r} Hz")
    rows = periods(trajectory.duration_s, rate) + 1
    if rows > MAX_ROWS:
        raise OptionError(
            f"a controller at {rate:g} Hz would get {rows:,} rows of this {trajectory.duration_s:.6g}"
            f" s motion, more than {MAX_ROWS:,}; lower the rate")
    stream = on_period(trajectory, rate)
    t = stream_times(trajectory.duration_s, rate)
    t[-1] = stream.duration_s
    s = stream.profile.sample(t)[0]
    q = np.atleast_2d(stream.path.q(s))
    h = 1.0 / rate
    qh = _held(q, *boundary_velocities(stream), h=h)
    v = np.diff(qh, axis=0) / h                    # backward differences, as libfranka
    a = np.diff(qh, 2, axis=0) / h ** 2
    j = np.diff(qh, 3, axis=0) / h ** 3
    # torques at the rows: RNEA with the central differences (the padded rows are at rest)
    qc = qh[1:-1]
    vc = (qh[2:] - qh[:-2]) / (2.0 * h)
    ac = a
    tau = stream.robot.rnea_many(qc, vc, ac)
    rate_tau = np.diff(tau, axis=0) / h
    cons = trajectory.constraints if constraints is None else tuple(constraints)
    ratios: dict[str, float] = {}
    worst: dict[str, tuple[float, int]] = {}
    # the padded rows' times, the held rest before and after reported at the ends of the stream
    t_of = np.clip(np.arange(-REST_ROWS, q.shape[0] + REST_ROWS, dtype=float) * h, 0.0,
                   stream.duration_s)

    def record(kind, value, limit, times):
        r = np.abs(value) / limit
        k, i = np.unravel_index(int(np.argmax(r)), r.shape)
        if kind not in ratios or r[k, i] > ratios[kind]:
            ratios[kind] = float(r[k, i])
            worst[kind] = (float(times[k]), int(i))

    for c in cons:
        if isinstance(c, JointVelocityLimits):
            record(c.kind, v, c.limits, t_of[1:])
        elif isinstance(c, JointAccelerationLimits):
            record(c.kind, a, c.limits, t_of[1:-1])
        elif isinstance(c, JointJerkLimits):
            record(c.kind, j, c.limits, t_of[2:-1])
        elif isinstance(c, TorqueRateLimits):
            record(c.kind, rate_tau, c.limits, t_of[2:-1])
        elif isinstance(c, TorqueLimits):
            r = c.torque_ratio(qc, vc, tau)
            k, i = np.unravel_index(int(np.argmax(r)), r.shape)
            if c.kind not in ratios or r[k, i] > ratios[c.kind]:
                ratios[c.kind], worst[c.kind] = float(r[k, i]), (float(t_of[1:-1][k]), int(i))
    first = REST_ROWS - 1   # tau's rows are the padded ones but the first and the last
    scale = stream.duration_s / trajectory.duration_s if trajectory.duration_s > 0.0 else 1.0
    return ControllerCheck(rate_hz=rate, rows=q.shape[0], duration_s=float(stream.duration_s),
                           time_scale=float(scale), ratios=ratios, worst=worst,
                           tau=tau[first:first + q.shape[0]])
