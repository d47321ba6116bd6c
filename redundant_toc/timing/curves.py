r"""Phase-plane curves: integrated in time with dense output, and the constant-acceleration bridge.

:func:`integrate_curve` integrates sdd = g(s, sd) (full acceleration) or f(s, sd) (full
deceleration) from a point of the phase plane, forward or backward in time, with DOP853 (default)
or the source's Bulirsch-Stoer scheme (:mod:`.bulirsch_stoer`), and stops at the events it is
given.

Units: s in m, sd in m/s, sdd in m/s^2, tau in s.
"""

from __future__ import annotations

import numpy as np

from ..errors import SolverError
from ..integration import BudgetExceeded, integrate_budgeted
from .bulirsch_stoer import integrate_curve_bs
from .phase_plane import PhasePlane
from .result import BobrowOptions, CurveRun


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


def integrate_curve(plane: PhasePlane, y0, sign: int, accel: str, events, options: BobrowOptions) -> CurveRun:
    r"""Integrate sdd = g (``accel="max"``) or f (``"min"``) from y0 = (s0, sd0).

    ``sign = +1`` integrates forward in time, ``-1`` backward (s decreasing). Each event is a
    function ``event(tau, y)`` with solve_ivp's ``terminal`` and ``direction`` attributes.
    ``options.integrator`` picks DOP853 (default) or the source's Bulirsch-Stoer scheme.
    """
    if options.integrator == "bulirsch_stoer":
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
            f"stiff there: typically a huge velocity coefficient k of the torque limits or "
            f"limits barely above what the path needs); change the limits"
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

    def __init__(self, sol, plane: PhasePlane) -> None:
        self.plane = plane
        super().__init__(sol, +1, "slide")

    def state(self, tau) -> np.ndarray:
        y = self.sol(np.clip(tau, 0.0, self.tau_end))
        return np.vstack((y[0], self.plane.vlc(np.atleast_1d(y[0]))))

    def sd_at(self, s) -> np.ndarray:
        return self.plane.vlc(np.atleast_1d(np.asarray(s, dtype=float)))

    def points(self) -> np.ndarray:
        return np.column_stack((self._s_tab, self.plane.vlc(self._s_tab)))


def integrate_slide(plane: PhasePlane, s0: float, events, options: BobrowOptions) -> CurveRun:
    """Slide along the velocity-limit curve from s0 until one of ``events`` stops it.

    Each event is ``event(tau, y)`` as in :func:`integrate_curve`, with y = (s, sd).
    """

    def rhs(tau, y):
        v, p = plane.vlc_at(y[0])
        return (v, p)

    v0 = float(plane.vlc(s0)[0])
    try:
        sol = integrate_budgeted(
            rhs, (0.0, options.max_duration_s), [s0, v0], options.rtol, options.atol, events,
            options.max_evaluations,
        )
    except BudgetExceeded as crawl:
        raise SolverError(
            f"sliding along the velocity limits from s = {s0:.4f} m crawls: "
            f"{options.max_evaluations} evaluations reached only s = {crawl.y[0]:.4f} m; "
            f"check the velocity limits"
        ) from None
    if sol.t.size < 2:
        raise SolverError(f"sliding along the velocity limits from s = {s0:.4f} m fails: "
                          f"{sol.message}")
    hits = tuple(
        (float(t[0]), tuple(float(v) for v in y[0])) if t.size else None
        for t, y in zip(sol.t_events, sol.y_events)
    )
    return CurveRun(SlideCurve(sol, plane), hits, sol.status == 1, sol.message)
