r"""Bobrow's phase-plane time-optimal parameterization (SPEC section 6; Bobrow et al. 1985).

Single switching [Section 4.4]: integrate sdd = g(s, sd) (full acceleration) forward in time
from (0, 0), and sdd = f(s, sd) (full deceleration) backward in time from (s_f, 0); where the two
curves cross is the switch. Both integrations are in the time domain with state (s, sd), so the
duration t_f = int ds / sd [4.12.1] is the integration time itself and does not lose accuracy at
the zero-speed ends. The crossing is an integration event of the backward curve (the forward
curve is inverted from s to its time by safeguarded Newton iterations on its dense output), and
reaching the maximum velocity curve (MVC) is an event of either curve.

If the backward curve reaches the MVC before it crosses the forward curve, the path needs multiple
switching; this solver then raises :class:`NeedsMultipleSwitchingError`.

Units: s in m, sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from .errors import NeedsMultipleSwitchingError, SolverError, TorqueInfeasibleError
from .phase_plane import PhasePlane


class SwitchKind(str, enum.Enum):
    """Why the bang-bang control switches there."""

    #: the full-acceleration curve meets the full-deceleration curve (single switching)
    CROSSING = "crossing"
    #: a curve touches the MVC tangentially (multiple switching)
    TANGENT = "tangent"
    #: the MVC is discontinuous or has a kink there
    DISCONTINUITY = "discontinuity"
    #: a zero-inertia (dynamic singular) point
    SINGULAR = "singular"


@dataclass(frozen=True)
class Switch:
    """A switch of the bang-bang control.

    Attributes:
        s_m: path position, m.
        sd_m_per_s: path speed there, m/s.
        t_s: time of the switch, s.
        kind: why it switches.
    """

    s_m: float
    sd_m_per_s: float
    t_s: float
    kind: SwitchKind


@dataclass(frozen=True)
class BobrowOptions:
    """Integration tolerances of the phase-plane curves.

    Attributes:
        rtol: relative tolerance of the time-domain integration.
        atol: absolute tolerance, in m and m/s.
        max_duration_s: a curve still running after this time is reported as stalled.
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_duration_s: float = 1e4


class PhaseCurve:
    r"""One integrated phase-plane curve in its own time tau >= 0.

    ``sign = +1``: forward in time with sdd = g (tau = t). ``sign = -1``: backward in time with
    sdd = f, starting from the path end (tau = t_f - t). s is monotonic in tau.
    """

    def __init__(self, sol, sign: int, accel: str) -> None:
        self.sol = sol.sol
        self.sign = sign
        self.accel = accel
        self.tau_end = float(sol.t[-1])
        taus = [sol.t]
        for t0, t1 in zip(sol.t[:-1], sol.t[1:]):
            taus.append(np.linspace(t0, t1, 6)[1:-1])
        self._tau_tab = np.sort(np.concatenate(taus))
        y = self.sol(self._tau_tab)
        self._s_tab = y[0]
        self._sd_tab = y[1]

    @property
    def s_range(self) -> tuple[float, float]:
        return float(self._s_tab.min()), float(self._s_tab.max())

    def state(self, tau) -> np.ndarray:
        """(2, K) array of s, sd at tau (K,)."""
        return self.sol(np.clip(tau, 0.0, self.tau_end))

    def tau_at(self, s) -> np.ndarray:
        """Curve time at which it passes s (K,) (s within the curve's range)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        s_tab = self._s_tab if self.sign > 0 else self._s_tab[::-1]
        tau_tab = self._tau_tab if self.sign > 0 else self._tau_tab[::-1]
        k = np.clip(np.searchsorted(s_tab, s), 1, s_tab.size - 1)
        lo, hi = tau_tab[k - 1], tau_tab[k]
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        tau = np.interp(s, s_tab, tau_tab)
        for _ in range(8):  # Newton on s(tau) - s, kept inside the bracketing table cell
            y = self.sol(tau)
            dsdtau = self.sign * y[1]
            ok = np.abs(dsdtau) > 1e-12
            step = np.where(ok, (y[0] - s) / np.where(ok, dsdtau, 1.0), 0.0)
            tau = np.clip(tau - step, lo, hi)
            if np.all(np.abs(step) < 1e-15 * (1.0 + np.abs(tau))):
                break
        return tau

    def sd_at(self, s) -> np.ndarray:
        """Speed sd (K,) of the curve at path positions s (K,)."""
        return self.sol(self.tau_at(s))[1]

    def points(self, per_step: int = 8) -> np.ndarray:
        """(K, 2) samples (s, sd) along the curve, for plots."""
        return np.column_stack((self._s_tab, self._sd_tab))


@dataclass(frozen=True)
class Segment:
    """A piece of the profile between two switches, driven by one curve.

    The curve's time is tau = tau0 + sign * (t - t_start).
    """

    t_start: float
    t_end: float
    curve: PhaseCurve
    tau0: float

    def tau(self, t: np.ndarray) -> np.ndarray:
        return self.tau0 + self.curve.sign * (t - self.t_start)


@dataclass(frozen=True)
class PhasePlaneSolution:
    """Time-optimal profile s(t), sd(t), sdd(t) along the path.

    Attributes:
        duration_s: t_f, s.
        switches: the switches in time order.
        segments: the profile's pieces, in time order.
        plane: the phase plane the profile was computed on.
        curves: every integrated curve (for plots), with its label.
        grid_points: number of grid points the path coefficients were evaluated on.
    """

    duration_s: float
    switches: tuple[Switch, ...]
    segments: tuple[Segment, ...]
    plane: PhasePlane
    curves: tuple[tuple[str, PhaseCurve], ...] = field(default=())
    grid_points: int = 0

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s (m), sd (m/s), sdd (m/s^2) at times t (K,) in s, clipped to [0, t_f]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        s = np.empty_like(t)
        sd = np.empty_like(t)
        sdd = np.empty_like(t)
        for k, seg in enumerate(self.segments):
            last = k == len(self.segments) - 1
            mask = (t >= seg.t_start) & ((t <= seg.t_end) if last else (t < seg.t_end))
            if not mask.any():
                continue
            y = seg.curve.state(seg.tau(t[mask]))
            s[mask] = np.clip(y[0], 0.0, self.plane.length)
            sd[mask] = np.maximum(y[1], 0.0)
            f, g, _ = self.plane.limits(s[mask], sd[mask])
            sdd[mask] = g if seg.curve.accel == "max" else f
        return s, sd, sdd


def _integrate(plane: PhasePlane, y0, sign: int, accel: str, events, options: BobrowOptions):
    def rhs(tau, y):
        f, g, _ = plane.limits(y[0], max(y[1], 0.0))
        sdd = g[0] if accel == "max" else f[0]
        return (sign * y[1], sign * sdd)

    return solve_ivp(
        rhs,
        (0.0, options.max_duration_s),
        y0,
        method="DOP853",
        rtol=options.rtol,
        atol=options.atol,
        dense_output=True,
        events=events,
    )


def _mvc_event(plane: PhasePlane):
    def event(tau, y):
        return float(plane.margin(y[0], max(y[1], 0.0))[0])

    event.terminal = True
    event.direction = -1
    return event


def solve_bobrow(plane: PhasePlane, options: BobrowOptions = BobrowOptions()) -> PhasePlaneSolution:
    """Time-optimal profile of a single-switching path.

    Args:
        plane: phase plane of the path (grid from 0 to s_f).
        options: integration tolerances.

    Returns:
        The profile, its duration and its switch.

    Raises:
        TorqueInfeasibleError: the limits cannot start the motion from rest at s = 0 or stop it
            at s_f, or hold the path at rest.
        NeedsMultipleSwitchingError: the deceleration curve meets the MVC before crossing the
            acceleration curve.
        SolverError: a curve stalls (speed returns to zero) inside the path.
    """
    s_f = plane.length
    for s_check, what in ((0.0, "start"), (s_f, "end")):
        f, g, z = plane.limits(s_check, 0.0)
        if z[0] < 0.0 or f[0] > g[0]:
            raise TorqueInfeasibleError(
                f"the torque limits cannot hold the arm at rest at the path {what} "
                f"(s = {s_check:.4f} m); raise the limits"
            )
    f0, g0, _ = plane.limits(0.0, 0.0)
    if g0[0] <= 0.0:
        raise TorqueInfeasibleError(
            "the torque limits allow no forward acceleration from rest at s = 0 m; raise the limits"
        )
    ff, gf, _ = plane.limits(s_f, 0.0)
    if ff[0] >= 0.0:
        raise TorqueInfeasibleError(
            f"the torque limits allow no deceleration into rest at s = {s_f:.4f} m; raise the limits"
        )

    # --- forward: full acceleration from (0, 0)
    def reach_end(tau, y):
        return y[0] - s_f

    reach_end.terminal = True
    reach_end.direction = 1

    def stall(tau, y):
        return y[1] if tau > 0.0 else 1.0

    stall.terminal = True
    stall.direction = -1
    fwd_sol = _integrate(plane, [0.0, 0.0], +1, "max", (reach_end, _mvc_event(plane), stall), options)
    if fwd_sol.t_events[2].size:
        s_stop = fwd_sol.y_events[2][0][0]
        raise SolverError(
            f"the acceleration curve from rest stalls at s = {s_stop:.4f} m (speed back to zero); "
            f"the torque limits cannot move the arm along the path"
        )
    if fwd_sol.status != 1:
        raise SolverError(f"the acceleration curve did not finish: {fwd_sol.message}")
    forward = PhaseCurve(fwd_sol, +1, "max")
    s_fwd_end = float(fwd_sol.y[0, -1])

    # --- backward: full deceleration from (s_f, 0), stopped where it crosses the forward curve
    def reach_start(tau, y):
        return y[0]

    reach_start.terminal = True
    reach_start.direction = -1

    def crossing(tau, y):
        s = min(max(y[0], 0.0), s_fwd_end)
        if y[0] > s_fwd_end:
            return y[1] - forward.sd_at(s_fwd_end)[0] - (y[0] - s_fwd_end)
        return y[1] - forward.sd_at(s)[0]

    crossing.terminal = True
    crossing.direction = 1
    bwd_sol = _integrate(
        plane, [s_f, 0.0], -1, "min", (reach_start, _mvc_event(plane), crossing), options
    )
    if bwd_sol.t_events[2].size == 0:
        if bwd_sol.t_events[1].size:
            s_hit, sd_hit = bwd_sol.y_events[1][0]
            raise NeedsMultipleSwitchingError(
                f"the deceleration curve from s_f = {s_f:.4f} m meets the maximum velocity curve "
                f"at s = {s_hit:.4f} m, sd = {sd_hit:.4f} m/s before it crosses the acceleration "
                f"curve; this path needs multiple switching"
            )
        raise SolverError(
            f"the deceleration curve from s_f = {s_f:.4f} m never crossed the acceleration "
            f"curve: {bwd_sol.message}"
        )
    backward = PhaseCurve(bwd_sol, -1, "min")
    s_sw, sd_sw = bwd_sol.y_events[2][0]
    tau_b = float(bwd_sol.t_events[2][0])
    t_sw = float(forward.tau_at(s_sw)[0])
    duration = t_sw + tau_b
    switch = Switch(float(s_sw), float(sd_sw), t_sw, SwitchKind.CROSSING)
    segments = (
        Segment(0.0, t_sw, forward, 0.0),
        Segment(t_sw, duration, backward, tau_b),
    )
    return PhasePlaneSolution(
        duration_s=duration,
        switches=(switch,),
        segments=segments,
        plane=plane,
        curves=(("acceleration (forward)", forward), ("deceleration (backward)", backward)),
        grid_points=plane.s_grid.shape[0],
    )
