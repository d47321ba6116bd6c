r"""The time-optimal trajectory: s(t), sd(t), sdd(t), q(t), qd(t), qdd(t) and tau(t) at any t.

A *profile* (the phase-plane solution, or toppra's) gives s, sd, sdd at time t; the joint path
gives q, q', q''; then qd = q' sd, qdd = q' sdd + q'' sd^2 and tau comes from Pinocchio's RNEA.
Each constraint measures the sampled trajectory against itself (``ratios``: 1 at a bound).
Shapes: t (K,) in s; joint quantities (K, n) in rad, rad/s, rad/s^2, N*m.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .constants import CONTROLLER_RATE_HZ
from .constraints.base import Constraint, PathDynamics, of_type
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

    @classmethod
    def concatenate(cls, samples: Sequence[TrajectorySample]) -> TrajectorySample:
        """The instants of several samples of one trajectory, one after the other (not sorted
        by time), with every field and ratio joined.

        Raises:
            ValueError: no sample, or samples with different fields or ratio kinds.
        """
        if not samples:
            raise ValueError("no sample to concatenate")
        first = samples[0]
        fields: dict[str, Any] = {}
        for name in first.__dataclass_fields__:
            if name == "ratios":
                continue
            values = [getattr(x, name) for x in samples]
            fields[name] = (None if values[0] is None
                            else np.concatenate([np.asarray(v) for v in values]))
        ratios = {k: np.concatenate([x.ratios[k] for x in samples]) for k in first.ratios}
        return cls(ratios=ratios, **fields)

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
        return self._sample(np.atleast_1d(np.asarray(t, dtype=float)), measure=measure)

    def times_at(self, s, reference: TrajectorySample | None = None) -> np.ndarray:
        r"""The times (s) at which the motion passes the path points ``s`` (K,).

        s(t) does not decrease, so each point is bracketed by two instants of ``reference`` (a
        sample in time order; by default 1001 uniform instants) and found there by Newton's
        method on s(t) - s with sd as the slope, bisecting where a step would leave the
        bracket (sd = 0 at rest). Points at or before the start give 0, at or after the end
        t_f. Converged to |s(t) - s| <= 1e-13 (1 + length) or to an interval of two ulp of t.
        """
        target = np.atleast_1d(np.asarray(s, dtype=float))
        T = self.duration_s
        if reference is None:
            t_ref = np.linspace(0.0, T, 1001)
            s_ref = self.profile.sample(t_ref)[0]
        else:
            t_ref, s_ref = reference.t, reference.s
        s_ref = np.maximum.accumulate(s_ref)   # a clip at the ends never makes it decrease
        out = np.where(target <= s_ref[0], t_ref[0], T)
        inside = (target > s_ref[0]) & (target < s_ref[-1])
        if not inside.any():
            return out
        goal = target[inside]
        k = np.clip(np.searchsorted(s_ref, goal, side="left") - 1, 0, t_ref.shape[0] - 2)
        lo, hi = t_ref[k].copy(), t_ref[k + 1].copy()
        span = np.maximum(s_ref[k + 1] - s_ref[k], 1e-300)
        t = lo + (hi - lo) * np.clip((goal - s_ref[k]) / span, 0.0, 1.0)
        tol = 1e-13 * (1.0 + float(self.path.length))
        active = np.arange(goal.shape[0])
        for _ in range(100):
            s_t, sd_t, _ = self.profile.sample(t[active])
            err = s_t - goal[active]
            below = err < 0.0
            lo[active] = np.where(below, t[active], lo[active])
            hi[active] = np.where(below, hi[active], t[active])
            with np.errstate(divide="ignore", invalid="ignore"):
                step = t[active] - err / sd_t
            a, b = lo[active], hi[active]
            done = (np.abs(err) <= tol) | (b - a <= 2.0 * np.spacing(np.maximum(b, 1e-300)))
            bisect = ~((sd_t > 0.0) & (step > a) & (step < b))
            # a point found keeps its t; the others take the Newton step or halve the bracket
            t[active] = np.where(done, t[active], np.where(bisect, 0.5 * (a + b), step))
            active = active[~done]
            if not active.size:
                break
        out[inside] = t
        return out

    def sample_at(self, s, *, dyn: PathDynamics | None = None,
                  reference: TrajectorySample | None = None) -> TrajectorySample:
        """The trajectory where it passes the path points ``s`` (K,), in the path's unit: at the
        times :meth:`times_at` finds, with s exactly the points given and sd, sdd from the
        profile at those times.

        Args:
            s: (K,) path points in [0, length].
            dyn: the path dynamics at exactly these points (a solver's grid), to reuse instead
                of evaluating the path again; None evaluates it.
            reference: a sample in time order that brackets the points (see :meth:`times_at`).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return self._sample(self.times_at(s, reference), s_at=s, dyn=dyn)

    def _sample(self, t: np.ndarray, *, measure: bool = True, s_at: np.ndarray | None = None,
                dyn: PathDynamics | None = None) -> TrajectorySample:
        """:meth:`sample` at times t, with s replaced by ``s_at`` when given (the points the
        times were found for) and the path taken from ``dyn`` (at exactly those points) when
        given."""
        t = np.clip(t, 0.0, self.duration_s)
        sddd = qddd = tau_rate = None
        if not measure:
            s, sd, sdd = self.profile.sample(t)
        elif hasattr(self.profile, "sample3"):  # a profile with a bounded jerk
            s, sd, sdd, sddd = self.profile.sample3(t)
        else:
            s, sd, sdd = self.profile.sample(t)
        if s_at is not None:
            s = s_at
        if dyn is not None:
            q, dq, ddq = dyn.q, dyn.dq, dyn.ddq
        else:
            q, dq, ddq = self.path.derivatives(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
        if dyn is not None:   # RNEA's own a, b, c there: tau = a sdd + b sd^2 + c exactly
            tau = dyn.a * sdd[:, None] + dyn.b * (sd * sd)[:, None] + dyn.c
        else:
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
        if dyn is None and any(type(c).ratio is Constraint.ratio for c in self.constraints):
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
