r"""Bobrow's phase-plane time-optimal parameterization (SPEC section 6; Bobrow et al. 1985).

Single switching [Section 4.4]: integrate sdd = g(s, sd) (full acceleration) forward in time
from (0, 0), and sdd = f(s, sd) (full deceleration) backward in time from (s_f, 0); where the two
curves cross is the switch. All integrations are in the time domain with state (s, sd), so the
duration t_f = int ds / sd [4.12.1] is the integration time itself and does not lose accuracy at
the zero-speed ends. A crossing is an integration event of the backward curve (the curves it may
cross are inverted from s to their time by safeguarded Newton iterations on their dense output),
and reaching the maximum velocity curve (MVC) is an event of every curve.

Multiple switching [Section 4.7]: when the acceleration curve reaches the MVC at s_hit, the
profile must decelerate before it and touch the MVC at a switch point beyond s_hit
(:mod:`.switch_points`: tangent, discontinuity and singular points). From the first switch point
whose deceleration curve, integrated backward, crosses the profile built so far, the profile
continues by deceleration up to that point and by acceleration after it; the process repeats
until an acceleration curve reaches s_f, and the deceleration curve from (s_f, 0) closes it.
Every curve integrated from an MVC point (or from rest at the ends) bounds the feasible speed
from above, and the assembled profile is feasible, so it is the time-optimal one.

Units: s in m, sd in m/s, sdd in m/s^2, t in s.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .errors import NeedsMultipleSwitchingError, SolverError, TorqueInfeasibleError
from .integration import BudgetExceeded, integrate_budgeted
from .phase_plane import PhasePlane
from .switch_points import SwitchPoint, find_switch_points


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
        max_evaluations: a curve whose integration needs more right-hand-side evaluations than
            this is given up (SolverError) instead of crawling on (the shipped examples need a
            few thousand in all; a stiff problem, e.g. a huge velocity coefficient, millions).
        integrator: ``"dop853"`` (adaptive 8th-order Runge-Kutta in time, the default) or
            ``"bulirsch_stoer"`` (the source's rational extrapolation of the inverse-Euler step
            [4.13], for comparison).
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_duration_s: float = 1e4
    max_evaluations: int = 200_000
    integrator: str = "dop853"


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

    def points(self) -> np.ndarray:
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
            if seg.curve.accel == "bridge":
                sdd[mask] = seg.curve.sdd
                continue
            f, g, _ = self.plane.limits(s[mask], sd[mask])
            sdd[mask] = g if seg.curve.accel == "max" else f
        return s, sd, sdd



class BridgeCurve:
    """Constant-acceleration link across the tiny gap left around a singular switch point."""

    sign = +1
    accel = "bridge"

    def __init__(self, s0: float, sd0: float, s1: float, sd1: float) -> None:
        self.s0, self.sd0, self.s1, self.sd1 = s0, sd0, s1, sd1
        self.sdd = (sd1 * sd1 - sd0 * sd0) / (2.0 * (s1 - s0))
        self.tau_end = 2.0 * (s1 - s0) / (sd0 + sd1)

    def state(self, tau) -> np.ndarray:
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, self.tau_end)
        return np.vstack((self.s0 + self.sd0 * tau + 0.5 * self.sdd * tau * tau,
                          self.sd0 + self.sdd * tau))

    def sd_at(self, s) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return np.sqrt(np.maximum(self.sd0**2 + 2.0 * self.sdd * (s - self.s0), 0.0))

    def tau_at(self, s) -> np.ndarray:
        return 2.0 * (np.atleast_1d(s) - self.s0) / (self.sd0 + self.sd_at(s))

    def points(self) -> np.ndarray:
        return np.array([[self.s0, self.sd0], [self.s1, self.sd1]])


@dataclass
class _Piece:
    curve: object
    s_lo: float
    s_hi: float
    kind: object = None  # switch kind at the piece's start (None: not a switch)


class _Profile:
    """Pieces of curves covering [0, reach] contiguously, in increasing s."""

    def __init__(self) -> None:
        self.pieces: list[_Piece] = []

    @property
    def reach(self) -> float:
        return self.pieces[-1].s_hi if self.pieces else 0.0

    def sd_at(self, s: float) -> float:
        for piece in reversed(self.pieces):
            if s >= piece.s_lo:
                return float(piece.curve.sd_at(min(s, piece.s_hi))[0])
        return float(self.pieces[0].curve.sd_at(s)[0])

    def cut(self, s: float) -> None:
        """Keep the profile on [0, s] only."""
        self.pieces = [p for p in self.pieces if p.s_lo < s]
        self.pieces[-1].s_hi = s

    def crossing_event(self):
        reach, sd_reach = self.reach, self.sd_at(self.reach)

        def event(tau, y):
            if y[0] > reach:  # beyond the profile: keep the function negative and continuous
                return min(y[1] - sd_reach, 0.0) - (y[0] - reach)
            return y[1] - self.sd_at(max(y[0], 0.0))

        event.terminal = True
        event.direction = 1
        return event


@dataclass(frozen=True)
class CurveRun:
    """What integrating one phase-plane curve gives.

    Attributes:
        curve: the integrated curve (a :class:`PhaseCurve` or an object with its interface:
            ``sign``, ``accel``, ``tau_end``, ``s_range``, ``state(tau)``, ``tau_at(s)``,
            ``sd_at(s)``, ``points()``).
        hits: for each event, ``(tau, (s, sd))`` where it first fired, or None.
        finished: True when a terminal event stopped the curve (False: time limit or failure).
        message: the integrator's message.
    """

    curve: object
    hits: tuple
    finished: bool
    message: str


def integrate_curve(plane: PhasePlane, y0, sign: int, accel: str, events, options: BobrowOptions) -> CurveRun:
    r"""Integrate sdd = g (``accel="max"``) or f (``"min"``) from y0 = (s0, sd0).

    ``sign = +1`` integrates forward in time, ``-1`` backward (s decreasing). Each event is a
    function ``event(tau, y)`` with solve_ivp's ``terminal`` and ``direction`` attributes.
    ``options.integrator`` picks DOP853 (default) or the source's Bulirsch-Stoer scheme.
    """
    if options.integrator == "bulirsch_stoer":
        from .bulirsch_stoer import integrate_curve_bs

        return integrate_curve_bs(plane, y0, sign, accel, events, options)
    if options.integrator != "dop853":
        raise ValueError(f"unknown integrator {options.integrator!r}")

    def rhs(tau, y):
        f, g, _ = plane.limits_at(y[0], max(y[1], 0.0))
        return (sign * y[1], sign * (g if accel == "max" else f))

    curve = "acceleration" if accel == "max" else "deceleration"
    where = f"the {curve} curve from s = {y0[0]:.4f} m"
    try:
        sol = integrate_budgeted(
            rhs, (0.0, options.max_duration_s), y0, options.rtol, options.atol, events,
            options.max_evaluations,
        )
    except BudgetExceeded as crawl:
        raise SolverError(
            f"{where} crawls: {options.max_evaluations} evaluations reached only s = "
            f"{crawl.y[0]:.4f} m at sd = {crawl.y[1]:.3g} m/s (the phase plane is "
            f"stiff there: typically a huge torque_limits.coefficient or limits barely above "
            f"what the path needs); change the limits"
        ) from None
    if sol.t.size < 2:  # failed on the first step: no dense output to build a curve from
        raise SolverError(f"{where} cannot be integrated: {sol.message}; check the torque limits")
    hits = tuple(
        (float(t[0]), tuple(float(v) for v in y[0])) if t.size else None
        for t, y in zip(sol.t_events, sol.y_events)
    )
    return CurveRun(PhaseCurve(sol, sign, accel), hits, sol.status == 1, sol.message)


def _mvc_event(plane: PhasePlane, s_start: float):
    """The curve leaves the feasible set (reaches the MVC), ignoring its first 1e-9 of the path."""
    skip = 1e-9 * plane.length

    def event(tau, y):
        if abs(y[0] - s_start) < skip:
            return 1.0
        return plane.margin_at(y[0], max(y[1], 0.0))

    event.terminal = True
    event.direction = -1
    return event


#: what goes wrong at a path end, and what it means for the motion
REST_FAILURES = {
    "hold": ("cannot hold the arm at rest", "no motion along the path can {verb} there"),
    "start": ("allow no forward acceleration from rest", "the motion cannot start"),
    "stop": ("allow no deceleration into rest", "the motion cannot stop there"),
}


def _rest_error(plane: PhasePlane, s: float, what: str, failure: str) -> TorqueInfeasibleError:
    """The error for a path end that the limits make impossible at rest, naming the worst row.

    The error carries ``s_m``, ``failure`` (a key of :data:`REST_FAILURES`), ``row`` (0-based,
    the row whose torque at rest is farthest outside its bounds), ``holding`` (that torque, the
    row's c at rest) and ``bounds`` (its lo, hi there), so that a caller who knows the robot can
    name the joint.
    """
    _, _, _, c, lo, hi = plane.coefficients(s)
    if not plane.affine:
        lo, hi = plane.rows.bounds_fn(np.array([s]), np.array([0.0]))
    c, lo, hi = c[0], np.asarray(lo)[0], np.asarray(hi)[0]
    excess = np.maximum(lo - c, c - hi)  # > 0: the holding term alone is outside the bounds
    j = int(np.argmax(excess))
    detail = (
        f"row {j + 1} needs {c[j]:.4g} at rest, outside its bounds [{lo[j]:.4g}, {hi[j]:.4g}]"
        if excess[j] > 0.0 else "no acceleration satisfies every row at once"
    )
    problem, consequence = REST_FAILURES[failure]
    verb = "start" if what == "start" else "end"
    err = TorqueInfeasibleError(
        f"the torque limits {problem} at the path {what} (s = {s:.4f} m): {detail}, so "
        f"{consequence.format(verb=verb)}; raise the limits"
    )
    err.s_m, err.failure, err.row = s, failure, j
    err.holding, err.bounds = float(c[j]), (float(lo[j]), float(hi[j]))
    return err


def _check_rest_ends(plane: PhasePlane) -> None:
    s_f = plane.length
    for s_check, what in ((0.0, "start"), (s_f, "end")):
        f, g, z = plane.limits(s_check, 0.0)
        if z[0] < 0.0 or f[0] > g[0]:
            raise _rest_error(plane, s_check, what, "hold")
    if plane.limits(0.0, 0.0)[1][0] <= 0.0:
        raise _rest_error(plane, 0.0, "start", "start")
    if plane.limits(s_f, 0.0)[0][0] >= 0.0:
        raise _rest_error(plane, s_f, "end", "stop")


def _accelerate(plane, s0: float, sd0: float, options):
    """Acceleration curve from (s0, sd0) to s_f, the MVC or a stall."""
    s_f = plane.length

    def reach_end(tau, y):
        return y[0] - s_f

    reach_end.terminal = True
    reach_end.direction = 1

    def stall(tau, y):
        return y[1] if tau > 0.0 else 1.0

    stall.terminal = True
    stall.direction = -1
    run = integrate_curve(
        plane, [s0, sd0], +1, "max", (reach_end, _mvc_event(plane, s0), stall), options
    )
    if run.hits[2] is not None:
        raise SolverError(
            f"the acceleration curve from s = {s0:.4f} m stalls at s = {run.hits[2][1][0]:.4f} m "
            f"(speed back to zero); the torque limits cannot move the arm along the path"
        )
    if not run.finished:
        raise SolverError(f"the acceleration curve from s = {s0:.4f} m did not finish: {run.message}")
    return run.curve, run.hits[0] is not None


def _decelerate(plane, s0: float, sd0: float, profile: _Profile, options):
    """Deceleration curve integrated backward from (s0, sd0) until it crosses ``profile``.

    Returns:
        (curve, s_cross) or (curve, None) when it met the MVC or s = 0 first.
    """

    def reach_start(tau, y):
        return y[0]

    reach_start.terminal = True
    reach_start.direction = -1
    run = integrate_curve(
        plane, [s0, sd0], -1, "min",
        (reach_start, _mvc_event(plane, s0), profile.crossing_event()), options,
    )
    if run.hits[2] is not None:
        return run.curve, run.hits[2][1][0]
    return run.curve, None


def solve_bobrow(plane: PhasePlane, options: BobrowOptions = BobrowOptions()) -> PhasePlaneSolution:
    """Time-optimal profile along a path, with as many switches as it needs.

    Args:
        plane: phase plane of the path (grid from 0 to s_f).
        options: integration tolerances.

    Returns:
        The profile, its duration and its switches.

    Raises:
        TorqueInfeasibleError: the limits cannot start the motion from rest at s = 0, stop it at
            s_f, or hold the arm at rest there.
        SolverError: a curve stalls inside the path, or no switch point lets the profile continue
            past a point where it meets the MVC.
    """
    _check_rest_ends(plane)
    s_f = plane.length
    tried: list[tuple[str, object]] = []
    profile = _Profile()
    forward, done = _accelerate(plane, 0.0, 0.0, options)
    tried.append(("acceleration from rest", forward))
    profile.pieces.append(_Piece(forward, 0.0, forward.s_range[1]))
    candidates: list[SwitchPoint] | None = None
    while True:
        # can the deceleration curve from rest at s_f close the profile built so far?
        backward, s_cross = _decelerate(plane, s_f, 0.0, profile, options)
        if s_cross is not None:
            tried.append(("deceleration to rest", backward))
            break
        if done:
            raise SolverError(
                f"the deceleration curve from rest at s_f = {s_f:.4f} m never crossed the "
                f"acceleration profile (it stopped at s = {backward.s_range[0]:.4f} m)"
            )
        s_hit = profile.reach
        if candidates is None:
            candidates = find_switch_points(plane)
        for point in (p for p in candidates if p.s_left_m > s_hit + 1e-9 * s_f):
            dec, s_dec = _decelerate(plane, point.s_left_m, point.sd_start_m_per_s, profile, options)
            if s_dec is not None:
                break
        else:
            sd_hit = profile.sd_at(s_hit)
            raise NeedsMultipleSwitchingError(
                f"the profile meets the maximum velocity curve at s = {s_hit:.4f} m, "
                f"sd = {sd_hit:.4f} m/s, and no switch point beyond it lets it continue "
                f"({len(candidates)} candidates on the MVC); the path may be infeasible or need a "
                f"finer grid (solver.grid_points)"
            )
        tried.append((f"deceleration to {point.kind} switch s = {point.s_m:.4f} m", dec))
        profile.cut(s_dec)
        profile.pieces.append(_Piece(dec, s_dec, point.s_left_m, SwitchKind.CROSSING))
        kind = SwitchKind(point.kind)
        if point.s_right_m > point.s_left_m:
            bridge = BridgeCurve(point.s_left_m, point.sd_start_m_per_s,
                                 point.s_right_m, point.sd_start_m_per_s)
            profile.pieces.append(_Piece(bridge, point.s_left_m, point.s_right_m, kind))
            kind = None
        forward, done = _accelerate(plane, point.s_right_m, point.sd_start_m_per_s, options)
        tried.append((f"acceleration from {point.kind} switch s = {point.s_m:.4f} m", forward))
        profile.pieces.append(_Piece(forward, point.s_right_m, forward.s_range[1], kind))

    profile.cut(s_cross)
    profile.pieces.append(_Piece(backward, s_cross, s_f, SwitchKind.CROSSING))
    return _assemble(plane, profile, tried)


def _assemble(plane: PhasePlane, profile: _Profile, tried) -> PhasePlaneSolution:
    segments, switches = [], []
    t = 0.0
    for piece in profile.pieces:
        curve = piece.curve
        tau_lo = float(curve.tau_at(piece.s_lo)[0])
        tau_hi = float(curve.tau_at(piece.s_hi)[0])
        duration = abs(tau_hi - tau_lo)
        if piece.kind is not None:
            sd = float(curve.sd_at(piece.s_lo)[0])
            switches.append(Switch(float(piece.s_lo), sd, t, piece.kind))
        segments.append(Segment(t, t + duration, curve, tau_lo))
        t += duration
    return PhasePlaneSolution(
        duration_s=t,
        switches=tuple(switches),
        segments=tuple(segments),
        plane=plane,
        curves=tuple(tried),
        grid_points=plane.s_grid.shape[0],
    )
