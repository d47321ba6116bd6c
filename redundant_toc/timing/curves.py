r"""Phase-plane curves: integrated in time with dense output, and the constant-acceleration bridge.

:func:`integrate_curve` integrates sdd = g(s, sd) (full acceleration) or f(s, sd) (full
deceleration) from a point of the phase plane, forward or backward in time, with DOP853 (default)
or the source's Bulirsch-Stoer scheme (:mod:`.bulirsch_stoer`), and stops at the events it is
given.

Units: s in m, sd in m/s, sdd in m/s^2, tau in s.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import SolverError
from ..integration import BudgetExceeded, DenseSolution, integrate_budgeted
from .bulirsch_stoer import integrate_curve_bs
from .events import Event
from .phase_plane import PhasePlane
from .result import BobrowOptions, Curve, CurveRun

#: (ts, ys, Fs, hs) of a compiled curve
_Raw = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
#: kind, lo, hi, off, length, bridge, ts, ys, Fs, hs: a profile for the compiled crossing event
_ProfileArrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                       np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class PhaseCurve:
    r"""One integrated phase-plane curve in its own time tau >= 0.

    ``sign = +1``: forward in time with sdd = g (tau = t). ``sign = -1``: backward in time with
    sdd = f, starting from the path end (tau = t_f - t). s is monotonic in tau.
    """

    def __init__(self, sol: Any, sign: int, accel: str, raw: _Raw | None = None) -> None:
        self.sol = sol.sol
        self.sign = sign
        self.accel = accel
        self.tau_end = float(sol.t[-1])
        #: (ts, ys, Fs, hs) of a compiled curve (its lookups then run compiled), else None
        self.raw = raw
        self._t = np.asarray(sol.t, dtype=float)
        self._tables: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s and sd at the step times and 4 points inside each step (built on first use)."""
        if self._tables is None:
            t = self._t
            inner = t[:-1, None] + np.diff(t)[:, None] * np.linspace(0.0, 1.0, 6)[None, 1:-1]
            tau = np.sort(np.concatenate((t, inner.ravel())))
            y = self.sol(tau)
            self._tables = (tau, y[0], y[1])
        return self._tables

    @property
    def _tau_tab(self) -> np.ndarray:
        return self._table()[0]

    @property
    def _s_tab(self) -> np.ndarray:
        return self._table()[1]

    @property
    def _sd_tab(self) -> np.ndarray:
        return self._table()[2]

    @property
    def s_range(self) -> tuple[float, float]:
        if self.raw is not None:  # s is monotonic along a curve: its ends bound it
            s = self.raw[1][:, 0]
            return float(min(s[0], s[-1])), float(max(s[0], s[-1]))
        return float(self._s_tab.min()), float(self._s_tab.max())

    def state(self, tau: npt.ArrayLike) -> np.ndarray:
        """(2, K) array of s, sd at tau (K,)."""
        out: np.ndarray = self.sol(np.clip(tau, 0.0, self.tau_end))
        return out

    def tau_at(self, s: npt.ArrayLike) -> np.ndarray:
        """Curve time at which it passes s (K,) (s within the curve's range)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self.raw is not None:
            from .compiled import curve_lookup

            return curve_lookup(*self.raw, s)[0]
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
        out: np.ndarray = tau
        return out

    def sd_at(self, s: npt.ArrayLike) -> np.ndarray:
        """Speed sd (K,) of the curve at path positions s (K,)."""
        if self.raw is not None:
            from .compiled import curve_lookup

            return curve_lookup(*self.raw, np.atleast_1d(np.asarray(s, dtype=float)))[1]
        out: np.ndarray = self.sol(self.tau_at(s))[1]
        return out

    def points(self) -> np.ndarray:
        """(K, 2) samples (s, sd) along the curve, for plots."""
        return np.column_stack((self._s_tab, self._sd_tab))


class BridgeCurve:
    """Constant-acceleration link across the tiny gap left around a singular switch point."""

    sign = +1
    accel = "bridge"

    def __init__(self, s0: float, sd0: float, s1: float, sd1: float) -> None:
        self.s0, self.sd0, self.s1, self.sd1 = s0, sd0, s1, sd1
        self.sdd = (sd1 * sd1 - sd0 * sd0) / (2.0 * (s1 - s0))
        self.tau_end = 2.0 * (s1 - s0) / (sd0 + sd1)

    def state(self, tau: npt.ArrayLike) -> np.ndarray:
        tau = np.clip(np.asarray(tau, dtype=float), 0.0, self.tau_end)
        return np.vstack((self.s0 + self.sd0 * tau + 0.5 * self.sdd * tau * tau,
                          self.sd0 + self.sdd * tau))

    def sd_at(self, s: npt.ArrayLike) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out: np.ndarray = np.sqrt(np.maximum(self.sd0**2 + 2.0 * self.sdd * (s - self.s0), 0.0))
        return out

    def tau_at(self, s: npt.ArrayLike) -> np.ndarray:
        out: np.ndarray = 2.0 * (np.atleast_1d(s) - self.s0) / (self.sd0 + self.sd_at(s))
        return out

    def points(self) -> np.ndarray:
        return np.array([[self.s0, self.sd0], [self.s1, self.sd1]])


def integrate_curve(plane: PhasePlane, y0: Sequence[float], sign: int, accel: str,
                    events: Sequence[Event], options: BobrowOptions) -> CurveRun:
    r"""Integrate sdd = g (``accel="max"``) or f (``"min"``) from y0 = (s0, sd0).

    ``sign = +1`` integrates forward in time, ``-1`` backward (s decreasing). Each event is a
    function ``event(tau, y)`` with solve_ivp's ``terminal`` and ``direction`` attributes.
    ``options.integrator`` picks DOP853 (default) or the source's Bulirsch-Stoer scheme.
    """
    if options.integrator == "bulirsch_stoer":
        return integrate_curve_bs(plane, y0, sign, accel, events, options)
    if options.integrator == "compiled" and compiled_applies(plane, events):
        mode = MODE_MAX if accel == "max" else MODE_MIN
        curve = "acceleration" if accel == "max" else "deceleration"
        return _run_compiled(plane, y0, mode, sign, events, options,
                             f"the {curve} curve from s = {y0[0]:.4f} m",
                             lambda sol, raw: PhaseCurve(sol, sign, accel, raw))
    if options.integrator not in ("dop853", "compiled"):
        raise ValueError(f"unknown integrator {options.integrator!r}")

    def rhs(tau: float, y: np.ndarray) -> tuple[float, float]:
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
            f"stiff there: typically a huge velocity coefficient k of the torque limits or "
            f"limits barely above what the path needs); change the limits", s_m=crawl.y[0],
        ) from None
    if sol.t.size < 2:  # failed on the first step: no dense output to build a curve from
        raise SolverError(f"{where} cannot be integrated: {sol.message}; check the torque limits")
    hits = tuple(
        (float(t[0]), tuple(float(v) for v in y[0])) if t.size else None
        for t, y in zip(sol.t_events, sol.y_events)
    )
    return CurveRun(PhaseCurve(sol, sign, accel), hits, sol.status == 1, sol.message)


class SlideCurve(PhaseCurve):
    r"""The profile sliding along the velocity-limit curve: sd = sd_v(s), sdd = sd_v sd_v'.

    Integrated forward in time as ds/dt = sd_v(s) (the second state, d(sd)/dt = p(s), only keeps
    the dense output's shape; the speed reported is sd_v(s) itself).
    """

    def __init__(self, sol: Any, plane: PhasePlane, raw: _Raw | None = None) -> None:
        self.plane = plane
        super().__init__(sol, +1, "slide", raw)

    def state(self, tau: npt.ArrayLike) -> np.ndarray:
        y = self.sol(np.clip(tau, 0.0, self.tau_end))
        return np.vstack((y[0], self.plane.vlc(np.atleast_1d(y[0]))))

    def sd_at(self, s: npt.ArrayLike) -> np.ndarray:
        return self.plane.vlc(np.atleast_1d(np.asarray(s, dtype=float)))

    def points(self) -> np.ndarray:
        return np.column_stack((self._s_tab, self.plane.vlc(self._s_tab)))


def integrate_slide(plane: PhasePlane, s0: float, events: Sequence[Event], options: BobrowOptions
                    ) -> CurveRun:
    """Slide along the velocity-limit curve from s0 until one of ``events`` stops it.

    Each event is ``event(tau, y)`` as in :func:`integrate_curve`, with y = (s, sd).
    """

    v0 = float(plane.vlc(s0)[0])
    if options.integrator == "compiled" and compiled_applies(plane, events):
        return _run_compiled(plane, [s0, v0], MODE_SLIDE, +1, events, options,
                             f"sliding along the velocity limits from s = {s0:.4f} m",
                             lambda sol, raw: SlideCurve(sol, plane, raw))

    def rhs(tau: float, y: np.ndarray) -> tuple[float, float]:
        v, p = plane.vlc_at(y[0])
        return (v, p)

    try:
        sol = integrate_budgeted(
            rhs, (0.0, options.max_duration_s), [s0, v0], options.rtol, options.atol, events,
            options.max_evaluations,
        )
    except BudgetExceeded as crawl:
        raise SolverError(
            f"sliding along the velocity limits from s = {s0:.4f} m crawls: "
            f"{options.max_evaluations} evaluations reached only s = {crawl.y[0]:.4f} m; "
            f"check the velocity limits", s_m=crawl.y[0],
        ) from None
    if sol.t.size < 2:
        raise SolverError(f"sliding along the velocity limits from s = {s0:.4f} m fails: "
                          f"{sol.message}", s_m=s0)
    hits = tuple(
        (float(t[0]), tuple(float(v) for v in y[0])) if t.size else None
        for t, y in zip(sol.t_events, sol.y_events)
    )
    return CurveRun(SlideCurve(sol, plane), hits, sol.status == 1, sol.message)


# ------------------------------------------------------------------ the compiled backend
MODE_MAX, MODE_MIN, MODE_SLIDE = 0, 1, 2  # as in .compiled


def compiled_applies(plane: PhasePlane, events: Sequence[Event]) -> bool:
    """True when the compiled integrator can run these events on this plane: affine rows (no
    Python bounds function), every event one of the coded ones, and a profile (for a crossing)
    made of compiled curves, slides and bridges only."""
    if not plane.affine or not all(hasattr(ev, "code") for ev in events):
        return False
    for ev in events:
        profile = getattr(ev, "profile", None)
        if profile is not None and not all(
            isinstance(p.curve, BridgeCurve) or getattr(p.curve, "raw", None) is not None
            for p in profile.pieces
        ):
            return False
    return True


class _Solved:
    """What PhaseCurve reads from a solve_ivp result: the dense output and the step times."""

    def __init__(self, dense: DenseSolution) -> None:
        self.sol = dense
        self.t = dense.ts


def _profile_arrays(profile: Any) -> _ProfileArrays:
    """The profile's pieces as flat arrays for the compiled crossing event."""
    pieces = profile.pieces
    n = len(pieces)
    kind = np.zeros(n, dtype=np.int64)
    lo = np.array([p.s_lo for p in pieces], dtype=float)
    hi = np.array([p.s_hi for p in pieces], dtype=float)
    off = np.zeros(n, dtype=np.int64)
    length = np.zeros(n, dtype=np.int64)
    bridge = np.zeros((n, 3))
    ts, ys, Fs, hs = [], [], [], []
    at = 0
    for i, piece in enumerate(pieces):
        curve = piece.curve
        if isinstance(curve, BridgeCurve):
            kind[i] = 2
            bridge[i] = (curve.s0, curve.sd0, curve.sdd)
            continue
        kind[i] = 1 if curve.accel == "slide" else 0
        c_ts, c_ys, c_Fs, c_hs = curve.raw
        steps = c_hs.shape[0]
        off[i], length[i] = at, steps
        ts.append(c_ts)
        ys.append(c_ys)
        Fs.append(np.concatenate((c_Fs, np.zeros((1, 7, 2)))))  # pad: one index for all four
        hs.append(np.concatenate((c_hs, [1.0])))
        at += steps + 1
    if not ts:
        ts, ys, Fs, hs = [np.zeros(1)], [np.zeros((1, 2))], [np.zeros((1, 7, 2))], [np.ones(1)]
    return (kind, lo, hi, off, length, bridge, np.concatenate(ts), np.concatenate(ys),
            np.concatenate(Fs), np.concatenate(hs))


_EMPTY_PROFILE: _ProfileArrays | None = None


def _run_compiled(plane: PhasePlane, y0: Sequence[float], mode: int, sign: int,
                  events: Sequence[Any], options: BobrowOptions, where: str,
                  make_curve: Callable[[_Solved, _Raw], Curve]) -> CurveRun:
    """One curve through :func:`.compiled.integrate`, wrapped as a :class:`CurveRun`."""
    from . import compiled as cc

    global _EMPTY_PROFILE
    codes = np.array([ev.code for ev in events], dtype=np.int64)
    ahead_of = next((ev.ahead_of for ev in events if hasattr(ev, "ahead_of")), -np.inf)
    profile = next((ev.profile for ev in events if getattr(ev, "profile", None) is not None),
                   None)
    if profile is not None:
        parr = _profile_arrays(profile)
        reach = profile.reach
        sd_reach = profile.sd_at(reach)
    else:
        if _EMPTY_PROFILE is None:
            _EMPTY_PROFILE = (np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(1),
                              np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64),
                              np.zeros((1, 3)), np.zeros(1), np.zeros((1, 2)),
                              np.zeros((1, 7, 2)), np.ones(1))
        parr, reach, sd_reach = _EMPTY_PROFILE, 0.0, 0.0
    vcoef, mv = (plane._vcoef, plane.mv) if plane.has_velocity_limits else (_NO_VCOEF, 0)
    status, fired, ts, ys, Fs, hs, nfev = cc.integrate(
        mode, sign, np.asarray(y0, dtype=float), float(options.max_duration_s),
        float(options.rtol), float(options.atol), int(options.max_evaluations), codes,
        float(y0[0]), 1e-9 * plane.length, plane.length, float(ahead_of),
        plane._coef, plane.s_grid, plane.m, plane._a_eps, vcoef, mv, *parr,
        float(reach), float(sd_reach),
    )
    if status == 2:
        raise SolverError(
            f"{where} crawls: {options.max_evaluations} evaluations reached only s = "
            f"{ys[-1, 0]:.4f} m at sd = {ys[-1, 1]:.3g} m/s (the phase plane is stiff there: "
            f"typically a huge velocity coefficient k of the torque limits or limits barely "
            f"above what the path needs); change the limits", s_m=ys[-1, 0],
        )
    if hs.shape[0] == 0:
        raise SolverError(f"{where} cannot be integrated: the first step failed; check the "
                          f"limits")
    curve = make_curve(_Solved(DenseSolution(ts, ys, Fs, hs)), (ts, ys, Fs, hs))
    hits = tuple(
        (float(ts[-1]), (float(ys[-1, 0]), float(ys[-1, 1]))) if i == fired else None
        for i in range(len(events))
    )
    message = {1: "A termination event occurred.", 0: "The solver successfully reached the "
               "end of the integration interval.", -1: "Required step size is less than "
               "spacing between numbers."}[int(status)]
    return CurveRun(curve, hits, status == 1, message)


_NO_VCOEF = np.zeros((1, 4, 3))
