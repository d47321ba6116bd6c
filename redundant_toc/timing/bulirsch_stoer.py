r"""The source's integrator for phase-plane curves: Bulirsch-Stoer extrapolation of inverse Euler.

docs/theory.md §9.2, [4.13]. The curve is integrated in the path parameter. With the curve's own
direction sigma = sign * (s - s0) >= 0 (sign = +1: forward in time, s increasing; -1: backward in
time, s decreasing) and acc = sign * sdd (sdd = g for ``accel="max"``, f for ``"min"``), the state
(sd, tau) obeys

.. math::
    \frac{d\dot s}{d\sigma} = \frac{acc(s, \dot s)}{\dot s}, \qquad
    \frac{d\tau}{d\sigma} = \frac{1}{\dot s},

tau being the curve's own elapsed time. (In s itself this is y' = dsd/ds = sdd/sd with a step
h = sign * h_sigma, negative toward smaller s: h * y' is the same number.) The base step is the
source's "inverse Euler" step, Euler's method on 1/sd,

.. math::
    y_{n+1} = \frac{y_n^2}{y_n - h\,y'_n}, \qquad \tau_{n+1} = \tau_n + \frac{h}{y_n},

which stays positive where sd falls toward zero. A step of length H is taken with n = 2, 4, 6,
8, 12, ... substeps; the results, whose error expands in powers of h = H/n (first order, so in h
and not h^2), are extrapolated to h = 0 by Bulirsch and Stoer's rational-function extrapolation
(Numerical Recipes' ``rzextr``). The last correction of the table is the error estimate; the step
and the number of levels are adapted from it as in Hairer and Wanner's extrapolation codes
(work per unit step minimised over the levels).

Dense output: each step is also extrapolated at its midpoint (the n/2-th substep), and x = sd^2
and tau are interpolated in sigma by quintic Hermite polynomials through the two ends and the
midpoint (dx/dsigma = 2 acc), x rather than sd because x is smooth where the speed goes to
zero. tau, which behaves like sqrt(sigma) near a rest end and is poorly fitted by a polynomial in
sigma over a long step, is the integral of 1/sqrt(x) by Gauss-Legendre quadrature over the step's
interpolant, corrected linearly to the step's extrapolated end time. The extrapolation makes the
nodes right, not the interpolant between them, so a step is also refused when the interpolant's
defect (dx/dsigma - 2 acc at theta = 1/4, 3/4; two evaluations) says its error exceeds the
tolerance: beside a singular point acc changes sign within 1e-4 m, inside one step that the
extrapolation accepts. Events are located on this dense output by a bracketing secant (Illinois)
iteration in sigma, with solve_ivp's rules for ``terminal`` and ``direction``.

Switches of the active constraint: g is the smallest of the rows' upper ends (f the largest of
the lower ends), so where the binding row changes the right-hand side has a kink. Across a kink
the extrapolation can converge, with a tiny error estimate, to the wrong value (the low levels
follow the row that was active at the step start); on the reference arm this cost 2e-7 m/s in
one step. So after each accepted step the binding row is checked along it; where it changes,
the kink is located on the step's dense output and the step is redone to end there.

Rest ends: where a curve starts at rest (sd0 = 0), dsd/dsigma is infinite; the first
``START_FRACTION`` of the path length is covered by the local expansion in time,
sigma = a0 tau^2/2 + k tau^3/6, sd = a0 tau + k tau^2/2 (a0 = acc at rest, k fitted by a
fixed-point iteration on acc at the end of the interval), i.e. sd ~ sqrt(2 a0 sigma),
tau ~ sqrt(2 sigma / a0) with the next order included. Where a curve slows to a stop
(acc < 0 and the distance to the stop sd^2 / (2 |acc|) is below ``STALL_FRACTION`` of the path
length), the stop is closed with constant deceleration and the curve ends there at sd = 0.

Cost: away from rest the steps are long, but near each rest end sd ~ sqrt(sigma) and the steps
can only grow by a fixed ratio: on example 1 about 60 of a curve's 75 steps lie within 5 %
of the path length from its rest end, and take three quarters of the right-hand-side
evaluations (``scripts/integrator_comparison.py`` compares the integrators).

A curve stops at a terminal event, at sd = 0, at either end of the path (s = 0 or s = length),
or when tau exceeds ``options.max_duration_s``.

Tolerances: the error estimate of (sd, tau) at the step end and midpoint is held below
atol + rtol * |value| with rtol = max(options.rtol, ``RTOL_FLOOR``) and atol likewise. The
package's default rtol = 1e-10 is used as it is (the duration's global error is then a few
1e-11 relative). The floor is there because below about 1e-13 the rounding of the substeps,
amplified by the extrapolation, is as large as the estimate: rtol = 1e-14 takes ten times the
work of 1e-13 and ends less accurate.

Units: s, sigma in m, sd in m/s, sdd and acc in m/s^2, tau in s.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import numpy.typing as npt

from .events import Event
from .phase_plane import PhasePlane
from .result import BobrowOptions, CurveRun

#: substep counts of the extrapolation levels (the Bulirsch sequence after its leading 1)
NSEQ = (2, 4, 6, 8, 12, 16, 24, 32, 48, 64)
#: interval covered by the local expansion at a rest start, as a fraction of the path length
START_FRACTION = 1e-8
#: a curve this close (fraction of the path length) to stopping is closed analytically
STALL_FRACTION = 1e-8
#: tolerances are not taken tighter than this (rounding floor of the extrapolation)
RTOL_FLOOR = 1e-13
ATOL_FLOOR = 1e-15
#: largest step, as a fraction of the path length (a safeguard; the dense-output check binds first)
MAX_STEP_FRACTION = 0.25
#: accepted steps before the curve is given up
MAX_STEPS = 200_000
#: a change of the binding row closer than this (fraction of the path length) to a step's start
#: is not split off (the kink is at the start)
KINK_FRACTION = 1e-10

#: substep speeds below this (m/s) mean the step ran far past a stop (1/sd would overflow)
_SD_TINY = 1e-150
# cumulative right-hand-side evaluations of levels 0..k within one step
_WORK = np.cumsum([n - 1 for n in NSEQ]) + 1.0
_K_MIN, _K_MAX = 2, len(NSEQ) - 2


def _hermite_matrix() -> np.ndarray:
    """Maps (p0, p0', pm, pm', p1, p1') at theta = 0, 1/2, 1 to monomial coefficients c0..c5."""
    rows = []
    for theta in (0.0, 0.5, 1.0):
        rows.append([theta**k for k in range(6)])
        rows.append([k * theta ** (k - 1) if k else 0.0 for k in range(6)])
    return np.linalg.inv(np.array(rows))


_HERMITE = _hermite_matrix()


#: Gauss-Legendre nodes and weights on [0, 1] for the time integral over a step
_GL_U, _GL_W = np.polynomial.legendre.leggauss(10)
_GL_U, _GL_W = 0.5 * (_GL_U + 1.0), 0.5 * _GL_W


def _horner(c: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Value of the polynomials with coefficients c (K, 6) at theta (K,) or (K, G)."""
    c = c.reshape(c.shape[:1] + (1,) * (theta.ndim - 1) + (6,))
    out = c[..., 5] + 0.0 * theta
    for k in range(4, -1, -1):
        out = out * theta + c[..., k]
    ret: np.ndarray = out
    return ret


class BulirschStoerCurve:
    r"""A phase-plane curve integrated in sigma = sign * (s - s0), with the PhaseCurve interface.

    Pieces, in increasing sigma: an optional rest start (polynomial in tau), steps (x = sd^2
    quintic in sigma, tau by quadrature of 1/sd), an optional stop (constant deceleration). The
    curve ends at ``sigma_end`` (a terminal event may cut the last piece).
    """

    def __init__(self, s0: float, sd0: float, sign: int, accel: str) -> None:
        self.s0 = s0
        self.sd0 = sd0
        self.sign = sign
        self.accel = accel
        self._start: tuple[float, float, float, float] | None = None  # (sigma1, a0, k, T)
        # (sigma_a, sd_a, tau_a, dec) with dec = |acc| > 0
        self._stop: tuple[float, float, float, float] | None = None
        # (sigma_a, dsigma, cx (6,), tau_a, corr)
        self._steps: list[tuple[float, float, np.ndarray, float, float]] = []
        self.sigma_end = 0.0
        self.tau_end = 0.0
        # the steps as arrays: sigma_a, dsigma, cx (K, 6), tau_a, corr (set by finish)
        self._packed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ building
    def add_start(self, sigma1: float, a0: float, k: float, T: float) -> None:
        self._start = (sigma1, a0, k, T)

    def add_step(self, sigma_a: float, dsigma: float, cx: np.ndarray, tau_a: float,
                 dtau: float) -> None:
        """A step from sigma_a: x = sd^2 quintic in theta (cx), tau at its start, tau increment."""
        quad = dsigma * _time_quadrature(cx[None, :], np.ones(1))[0]
        self._steps.append((sigma_a, dsigma, cx, tau_a, dtau - quad))

    def add_stop(self, sigma_a: float, sd_a: float, tau_a: float, dec: float) -> None:
        self._stop = (sigma_a, sd_a, tau_a, dec)

    def finish(self, sigma_end: float) -> None:
        """Freeze the curve at sigma_end (<= the end of its last piece)."""
        self.sigma_end = float(sigma_end)
        if self._steps:
            sig = np.array([p[0] for p in self._steps])
            ds = np.array([p[1] for p in self._steps])
            cx = np.array([p[2] for p in self._steps])
            tau_a = np.array([p[3] for p in self._steps])
            corr = np.array([p[4] for p in self._steps])
            self._packed = (sig, ds, cx, tau_a, corr)
        self.tau_end = float(self._eval_sigma(np.array([self.sigma_end]))[1][0])

    # ------------------------------------------------------------------ evaluation in sigma
    def _bounds(self) -> tuple[float, float]:
        """sigma where the Hermite steps begin and end."""
        lo = self._start[0] if self._start else 0.0
        hi = self._stop[0] if self._stop else self.sigma_end
        return lo, hi

    def _masks(self, x: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Which of x (sigma or tau values) fall in the start piece, the stop piece, the steps."""
        m_start = x < lo if self._start else np.zeros(x.shape, bool)
        m_stop = x > hi if self._stop else np.zeros(x.shape, bool)
        m_steps = ~(m_start | m_stop)
        if self._packed is None:  # no steps: the boundary point belongs to a neighbouring piece
            if self._start:
                m_start |= m_steps
            elif self._stop:
                m_stop |= m_steps
            m_steps = np.zeros(x.shape, bool)
        return m_start, m_stop, m_steps

    def _eval_sigma(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """sd (K,), tau (K,) at sigma (K,) within [0, sigma_end]."""
        sigma = np.clip(sigma, 0.0, self.sigma_end)
        sd = np.full_like(sigma, self.sd0)  # a curve that never moved stays at its start
        tau = np.zeros_like(sigma)
        m_start, m_stop, m_steps = self._masks(sigma, *self._bounds())
        if m_start.any():
            sd[m_start], tau[m_start] = self._start_at_sigma(sigma[m_start])
        if m_stop.any():
            sd[m_stop], tau[m_stop] = self._stop_at_sigma(sigma[m_stop])
        if m_steps.any():
            assert self._packed is not None  # m_steps is empty without steps (_masks)
            sig, ds, cx, tau_a, corr = self._packed
            q = sigma[m_steps]
            i = np.clip(np.searchsorted(sig, q, side="right") - 1, 0, sig.size - 1)
            theta = (q - sig[i]) / ds[i]
            sd[m_steps] = np.sqrt(np.maximum(_horner(cx[i], theta), 0.0))
            tau[m_steps] = _step_tau(cx[i], ds[i], tau_a[i], corr[i], theta)
        return sd, tau

    def _start_at_sigma(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._start is not None  # called on the start piece only
        sigma1, a0, k, T = self._start
        tau = np.sqrt(2.0 * q / a0)
        for _ in range(6):  # Newton on a0 tau^2/2 + k tau^3/6 = q (k tau << a0)
            v = a0 * tau + 0.5 * k * tau * tau
            r = 0.5 * a0 * tau * tau + k * tau**3 / 6.0 - q
            tau = np.where(v > 0.0, tau - r / np.where(v > 0.0, v, 1.0), tau)
        tau = np.clip(tau, 0.0, T)
        return a0 * tau + 0.5 * k * tau * tau, tau

    def eval_newest(self, sigma: float) -> tuple[float, float]:
        """sd, tau at sigma on the newest piece (while building: event location)."""
        q = np.array([sigma])
        if self._stop is not None:
            sd, tau = self._stop_at_sigma(q)
        elif self._steps:
            sig, ds, cx, tau_a, corr = self._steps[-1]
            theta = np.array([(sigma - sig) / ds])
            sd = np.sqrt(np.maximum(_horner(cx[None, :], theta), 0.0))
            tau = _step_tau(cx[None, :], ds, tau_a, corr, theta)
        else:
            sd, tau = self._start_at_sigma(q)
        return float(sd[0]), float(tau[0])

    def _stop_at_sigma(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self._stop is not None  # called on the stop piece only
        sigma_a, sd_a, tau_a, dec = self._stop
        d = q - sigma_a
        sd = np.sqrt(np.maximum(sd_a * sd_a - 2.0 * dec * d, 0.0))
        return sd, tau_a + 2.0 * d / (sd_a + sd)

    def sd_at_end(self) -> float:
        """Speed at the curve's end, m/s."""
        return float(self._eval_sigma(np.array([self.sigma_end]))[0][0])

    # ------------------------------------------------------------------ PhaseCurve interface
    @property
    def s_range(self) -> tuple[float, float]:
        s1 = self.s0 + self.sign * self.sigma_end
        return (min(self.s0, s1), max(self.s0, s1))

    def _sigma(self, s: npt.ArrayLike) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        out: np.ndarray = self.sign * (s - self.s0)
        return out

    def sd_at(self, s: npt.ArrayLike) -> np.ndarray:
        """Speed sd (K,) of the curve at path positions s (K,) (clipped to the curve's range)."""
        return self._eval_sigma(self._sigma(s))[0]

    def tau_at(self, s: npt.ArrayLike) -> np.ndarray:
        """Curve time tau (K,) at which it passes s (K,)."""
        return self._eval_sigma(self._sigma(s))[1]

    def state(self, tau: npt.ArrayLike) -> np.ndarray:
        """(2, K) array of s, sd at curve times tau (K,) (clipped to [0, tau_end])."""
        tau = np.clip(np.atleast_1d(np.asarray(tau, dtype=float)), 0.0, self.tau_end)
        sigma = np.zeros_like(tau)
        sd = np.full_like(tau, self.sd0)
        tau_lo = self._start[3] if self._start else 0.0
        tau_hi = self._stop[2] if self._stop else self.tau_end
        m_start, m_stop, m_steps = self._masks(tau, tau_lo, tau_hi)
        if m_start.any():
            assert self._start is not None  # m_start is empty without a start piece (_masks)
            _, a0, k, _ = self._start
            t = tau[m_start]
            sigma[m_start] = 0.5 * a0 * t * t + k * t**3 / 6.0
            sd[m_start] = a0 * t + 0.5 * k * t * t
        if m_stop.any():
            assert self._stop is not None  # m_stop is empty without a stop piece (_masks)
            sigma_a, sd_a, tau_stop, dec = self._stop
            t = tau[m_stop] - tau_stop
            sigma[m_stop] = sigma_a + sd_a * t - 0.5 * dec * t * t
            sd[m_stop] = np.maximum(sd_a - dec * t, 0.0)
        if m_steps.any():
            assert self._packed is not None  # m_steps is empty without steps (_masks)
            sig, ds, cx, tau_a, corr = self._packed
            q = tau[m_steps]
            i = np.clip(np.searchsorted(tau_a, q, side="right") - 1, 0, sig.size - 1)
            c, dsi, t0, cri = cx[i], ds[i], tau_a[i], corr[i]
            t1 = np.append(tau_a[1:], self.tau_end)[i]
            theta_max = np.minimum((self.sigma_end - sig[i]) / dsi, 1.0)
            theta = np.clip((q - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0, theta_max)
            for _ in range(30):  # Newton on tau(theta) = q; dtau/dtheta = dsigma / sd + corr > 0
                slope = dsi / np.sqrt(np.maximum(_horner(c, theta), 1e-300)) + cri
                step = (_step_tau(c, dsi, t0, cri, theta) - q) / slope
                theta = np.clip(theta - step, 0.0, theta_max)
                if np.all(np.abs(step) < 1e-14):
                    break
            sigma[m_steps] = sig[i] + theta * ds[i]
            sd[m_steps] = np.sqrt(np.maximum(_horner(cx[i], theta), 0.0))
        return np.vstack((self.s0 + self.sign * sigma, sd))

    def points(self, per_step: int = 4) -> np.ndarray:
        """(K, 2) samples (s, sd) along the curve, for plots."""
        lo, hi = self._bounds()
        nodes: list[np.ndarray | list[float]] = [np.linspace(0.0, lo, 5)] if self._start else []
        if self._packed is not None:
            sig, ds = self._packed[:2]
            fr = np.linspace(0.0, 1.0, per_step, endpoint=False)
            nodes.append((sig[:, None] + fr[None, :] * ds[:, None]).ravel())
        nodes.append(np.linspace(hi, self.sigma_end, 5) if self._stop else [self.sigma_end])
        sigma = np.unique(np.clip(np.concatenate(nodes), 0.0, self.sigma_end))
        sd, _ = self._eval_sigma(sigma)
        return np.column_stack((self.s0 + self.sign * sigma, sd))


def _horner_d(c: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Derivative in theta of the polynomials c (K, 6) at theta (K,)."""
    out = 5.0 * c[:, 5]
    for k in range(4, 0, -1):
        out = out * theta + k * c[:, k]
    ret: np.ndarray = out
    return ret


def _time_quadrature(cx: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """int_0^theta dtheta' / sqrt(x(theta')) for the x polynomials cx (K, 6), theta (K,)."""
    u = theta[:, None] * _GL_U[None, :]
    x = _horner(cx, u)
    out: np.ndarray = theta * (_GL_W[None, :] / np.sqrt(np.maximum(x, 1e-300))).sum(axis=1)
    return out


def _step_tau(cx: np.ndarray, ds: np.ndarray | float, tau_a: np.ndarray | float,
              corr: np.ndarray | float, theta: np.ndarray) -> np.ndarray:
    """tau within steps: tau_a + ds * int_0^theta 1/sd + corr * theta, at theta (K,)."""
    out: np.ndarray = tau_a + ds * _time_quadrature(cx, theta) + corr * theta
    return out


def _illinois(fun: Callable[[float], float], a: float, b: float, fa: float, fb: float,
              xtol: float) -> float:
    """Root of fun in [a, b] with fa, fb of opposite signs (or zero): bracketing secant."""
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    side = 0
    for _ in range(200):
        c = (a * fb - b * fa) / (fb - fa)
        if not a < c < b:
            c = 0.5 * (a + b)
        fc = fun(c)
        if fc == 0.0:
            return c
        if (fc > 0.0) == (fb > 0.0):
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
        if b - a <= xtol:
            break
    return b if abs(fb) < abs(fa) else a


class _RowEnds:
    """Per-row ends of the sdd interval (upper ends for g, lower ends for f) and the binding row,
    from :meth:`PhasePlane.row_ends`: it tells where the binding row changes, which
    :meth:`PhasePlane.limits` does not report."""

    def __init__(self, plane: PhasePlane, accel: str) -> None:
        self.plane = plane
        self.upper = accel == "max"

    def ends(self, s: np.ndarray, sd: np.ndarray) -> np.ndarray:
        """(K, m) upper (g) or lower (f) row ends at s (K,), sd (K,); zero-inertia rows +-inf."""
        low, up, _ = self.plane.row_ends(s, sd)
        return up if self.upper else low

    def binding(self, s: np.ndarray, sd: np.ndarray) -> np.ndarray:
        """(K,) index of the row that gives g (or f) at s, sd."""
        ends = self.ends(s, sd)
        out: np.ndarray = ends.argmin(axis=1) if self.upper else ends.argmax(axis=1)
        return out


class _Integration:
    """One curve being integrated: right-hand side, events and the curve built so far."""

    def __init__(self, plane: PhasePlane, y0: Sequence[float], sign: int, accel: str,
                 events: Sequence[Event], options: BobrowOptions) -> None:
        self.plane = plane
        self.sign = sign
        self.accel = accel
        self.events = list(events)
        self.options = options
        self.s0 = float(y0[0])
        self.sd0 = float(y0[1])
        self.length = plane.length
        self.sigma_max = (self.length - self.s0) if sign > 0 else self.s0
        self.rtol = max(options.rtol, RTOL_FLOOR)
        self.atol = max(options.atol, ATOL_FLOOR)
        self.curve = BulirschStoerCurve(self.s0, self.sd0, sign, accel)
        self.rows = _RowEnds(plane, accel)
        limits_at = plane.limits_at
        pick = 1 if accel == "max" else 0

        def acc_at(s: float, sd: float) -> float:
            return sign * limits_at(s, sd)[pick]

        self.acc_at = acc_at
        self.hits: list[tuple[float, tuple[float, float]] | None] = [None] * len(self.events)
        self.g_old = [float(ev(0.0, np.array([self.s0, self.sd0]))) for ev in self.events]

    def acc(self, sigma: float, sd: float) -> float:
        """acc = sign * sdd at sigma (m) along the curve and speed sd (m/s)."""
        return self.acc_at(self.s0 + self.sign * sigma, sd)

    # ------------------------------------------------------------------ events
    def _event_value(self, k: int, sigma: float) -> float:
        sd, tau = self.curve.eval_newest(sigma)
        return float(self.events[k](tau, np.array([self.s0 + self.sign * sigma, sd])))

    def check_events(self, sigma_a: float, sigma_b: float, y_b: tuple[float, float, float]
                     ) -> float | None:
        """Events over [sigma_a, sigma_b]; sigma of the first terminal one that fired, or None.

        ``y_b`` = (tau, s, sd) at sigma_b, so that the step end is evaluated on the step's own
        values. The curve's newest piece must be the one over [sigma_a, sigma_b].
        """
        if not self.events:
            return None
        tau_b, s_b, sd_b = y_b
        g_new = [float(ev(tau_b, np.array([s_b, sd_b]))) for ev in self.events]
        found = []
        for k, ev in enumerate(self.events):
            g0, g1 = self.g_old[k], g_new[k]
            up = g0 <= 0.0 <= g1
            down = g0 >= 0.0 >= g1
            direction = getattr(ev, "direction", 0)
            if not ((up and direction > 0) or (down and direction < 0)
                    or ((up or down) and direction == 0)):
                continue
            xtol = 4.0 * np.finfo(float).eps * max(abs(sigma_b), self.length)
            def value(x: float, k: int = k) -> float:  # (a def: mypy types no lambda with defaults)
                return self._event_value(k, x)

            root = _illinois(value, sigma_a, sigma_b, g0, g1, xtol)
            found.append((root, k))
        self.g_old = g_new
        found.sort()
        for root, k in found:
            if self.hits[k] is None:
                sd, tau = self.curve.eval_newest(root)
                self.hits[k] = (tau, (self.s0 + self.sign * root, sd))
            if getattr(self.events[k], "terminal", False):
                return root
        return None

    # ------------------------------------------------------------------ rest start and stop
    def start_from_rest(self) -> tuple[float, float, float, float] | None:
        """Local expansion over the first START_FRACTION of the path; state after it, or None."""
        a0 = self.acc(0.0, 0.0)
        if not a0 > 0.0:
            return None
        sigma1 = min(START_FRACTION * self.length, self.sigma_max)
        delta = 0.0  # acc(T) - a0, acc taken linear in tau over the interval
        for _ in range(4):
            T = math.sqrt(2.0 * sigma1 / (a0 + delta / 3.0))
            sd1 = T * (a0 + 0.5 * delta)
            delta = self.acc(sigma1, sd1) - a0
        T = math.sqrt(2.0 * sigma1 / (a0 + delta / 3.0))
        sd1 = T * (a0 + 0.5 * delta)
        self.curve.add_start(sigma1, a0, delta / T, T)
        return sigma1, sd1, T, self.acc(sigma1, sd1)

    def _close_stop(self, sigma: float, sd: float, tau: float, dec: float) -> CurveRun:
        curve = self.curve
        curve.add_stop(sigma, sd, tau, dec)
        sigma_stop = sigma + sd * sd / (2.0 * dec)
        sigma_b = min(sigma_stop, self.sigma_max)
        sd_b, tau_b = curve.eval_newest(sigma_b)
        if sigma_b == sigma_stop:
            sd_b = 0.0  # the stop itself, without rounding
        hit = self.check_events(sigma, sigma_b, (tau_b, self.s0 + self.sign * sigma_b, sd_b))
        curve.finish(hit if hit is not None else sigma_b)
        if hit is not None:
            return CurveRun(curve, tuple(self.hits), True, "a termination event occurred")
        return CurveRun(curve, tuple(self.hits), False,
                        f"the curve stopped (sd = 0) at s = {self.s0 + self.sign * sigma_b:.6g} m")

    # ------------------------------------------------------------------ one extrapolated step
    def step(self, sigma_a: float, sd_a: float, tau_a: float, acc_a: float, H: float,
             k_target: int, H_max: float) -> tuple[np.ndarray | None, int, int, float]:
        """Try a step of length H > 0 (sigma units); the next step is chosen no longer than H_max.

        Returns:
            (values, n, k_next, H_next): values = (sd_b, dtau_b, sd_m, dtau_m) when accepted,
            else None; n the substeps of the last level.
        """
        s_a = self.s0 + self.sign * sigma_a
        x_tab: list[float] = []
        table: np.ndarray | None = None
        k_last = min(k_target + 1, len(NSEQ) - 1)
        H_k = np.full(len(NSEQ), np.nan)
        yp_a = acc_a / sd_a
        for i in range(k_last + 1):
            n = NSEQ[i]
            h = H / n
            y, t, yp = sd_a, 0.0, yp_a
            ym = tm = 0.0
            for j in range(n):
                if j:
                    yp = self.acc_at(s_a + self.sign * (j * h), y) / y
                denom = y - h * yp
                if not denom > 0.0:  # the step overshoots a blow-up of 1/sd: too long
                    return None, n, max(_K_MIN, min(i, k_target) - 1), 0.25 * H
                t += h / y
                y = y * y / denom
                if not _SD_TINY < y < math.inf:  # a step far past a stop, or a blow-up: too long
                    return None, n, max(_K_MIN, min(i, k_target) - 1), 0.25 * H
                if j + 1 == n // 2:
                    ym, tm = y, t
            table, value, err_vec = _rzextr(i, h, np.array([y, t, ym, tm]), x_tab, table)
            if i == 0:
                continue
            scale = self.atol + self.rtol * np.maximum(
                np.abs(np.array([sd_a, tau_a, sd_a, tau_a])),
                np.abs(value + np.array([0.0, tau_a, 0.0, tau_a])),
            )
            err = float(np.max(np.abs(err_vec) / scale))
            if not math.isfinite(err):
                return None, n, max(_K_MIN, k_target - 1), 0.25 * H
            fac = 0.94 * (0.65 / max(err, 1e-10)) ** (1.0 / (i + 1))
            H_k[i] = min(H * min(max(fac, 0.05), 4.0), H_max)
            if err <= 1.0 and i >= k_target - 1:
                work = _WORK[1 : i + 1] / H_k[1 : i + 1]
                best = int(np.argmin(work)) + 1
                if best == i and i < _K_MAX and H_k[i] < H_max:  # try one more level next
                    return value, n, i + 1, min(H_k[i] * _WORK[i + 1] / _WORK[i], H_max)
                return value, n, min(max(best, _K_MIN), _K_MAX), H_k[best]
        valid = np.isfinite(H_k)
        work = np.where(valid, _WORK / np.where(valid, H_k, 1.0), np.inf)
        best = int(np.argmin(work))
        return None, n, min(max(best, _K_MIN), _K_MAX), min(H_k[best], 0.5 * H)

    def _kink(self, sigma_a: float, dsigma: float, cx: np.ndarray, n: int) -> float | None:
        """sigma where the binding row first changes inside the step, or None."""
        theta = np.linspace(0.0, 1.0, n + 1)
        sd = np.sqrt(np.maximum(_horner(np.broadcast_to(cx, (n + 1, 6)), theta), 0.0))
        s = self.s0 + self.sign * (sigma_a + theta * dsigma)
        rows = self.rows.binding(s, sd)
        changed = np.nonzero(rows != rows[0])[0]
        if changed.size == 0:
            return None
        j = int(changed[0])
        r_old, r_new = int(rows[0]), int(rows[j])

        def psi(x: float) -> float:
            th = np.array([(x - sigma_a) / dsigma])
            sd_x = np.sqrt(max(float(_horner(cx[None, :], th)[0]), 0.0))
            ends = self.rows.ends(np.array([self.s0 + self.sign * x]), np.array([sd_x]))[0]
            return float(ends[r_old] - ends[r_new])

        lo, hi = sigma_a + theta[j - 1] * dsigma, sigma_a + theta[j] * dsigma
        p_lo, p_hi = psi(lo), psi(hi)
        if p_lo * p_hi > 0.0:
            out: float = 0.5 * (lo + hi)
            return out
        return _illinois(psi, lo, hi, p_lo, p_hi, 4.0 * np.finfo(float).eps * self.length)

    def _dense_error(self, sigma_a: float, dsigma: float, cx: np.ndarray) -> float:
        r"""Error of the step's interpolant of sd, relative to the tolerance, from its defect.

        The defect d = dx/dsigma - 2 acc of the quintic at theta = 1/4, 3/4 bounds its error:
        asymptotically max |x error| = 0.4 |d(1/4)| dsigma (the error term's shape
        theta^2 (theta - 1/2)^2 (theta - 1)^2). The node values are right by the extrapolation;
        this catches steps over which acc varies too fast for three nodes (beside a singular
        point, acc changes sign within 1e-4 m of the path).
        """
        theta = np.array([0.25, 0.75])
        c = np.broadcast_to(cx, (2, 6))
        x = _horner(c, theta)
        slope = _horner_d(c, theta) / dsigma
        err = 0.0
        for k in range(2):
            sd = math.sqrt(max(float(x[k]), 1e-300))
            defect = float(slope[k]) - 2.0 * self.acc(sigma_a + theta[k] * dsigma, sd)
            err_sd = 0.4 * abs(defect) * dsigma / (2.0 * sd)
            err = max(err, err_sd / (self.atol + self.rtol * sd))
        return err

    # ------------------------------------------------------------------ the whole curve
    def run(self) -> CurveRun:
        curve = self.curve
        if self.sd0 <= 0.0:
            started = self.start_from_rest()
            if started is None:
                curve.finish(0.0)
                return CurveRun(curve, tuple(self.hits), False,
                                "the curve cannot leave rest: acceleration toward the path is <= 0")
            sigma, sd, tau, acc = started
            hit = self.check_events(0.0, sigma, (tau, self.s0 + self.sign * sigma, sd))
            if hit is not None:
                curve.finish(hit)
                return CurveRun(curve, tuple(self.hits), True, "a termination event occurred")
            H = sigma
        else:
            sigma, sd, tau = 0.0, self.sd0, 0.0
            acc = self.acc(0.0, sd)
            H = min(1e-3 * self.length, 0.1 * sd * sd / max(abs(acc), 1e-300))
        H_max = MAX_STEP_FRACTION * self.length
        k_target = 4
        h_min = 1e-14 * max(self.length, 1.0)
        to_kink = False  # the step being tried ends at a kink found in the previous try
        for _ in range(MAX_STEPS):
            remaining = self.sigma_max - sigma
            if remaining <= 0.0:
                return self._unfinished(sigma, "the curve reached the end of the path")
            if acc < 0.0 and sd * sd / (-2.0 * acc) <= STALL_FRACTION * self.length:
                return self._close_stop(sigma, sd, tau, -acc)
            if tau > self.options.max_duration_s:
                return self._unfinished(
                    sigma, f"the curve ran longer than {self.options.max_duration_s} s")
            H = min(H, H_max)
            last = H >= remaining
            if last:
                H = remaining
            values, n, k_target, H_next = self.step(sigma, sd, tau, acc, H, k_target, H_max)
            if values is None:
                H = H_next
                to_kink = False
                if H < h_min:
                    return self._unfinished(sigma, "step size underflow")
                continue
            sd_b, dtau_b, sd_m, _ = (float(v) for v in values)
            sigma_b = self.sigma_max if last else sigma + H
            dsigma = sigma_b - sigma
            acc_m = self.acc(sigma + 0.5 * dsigma, sd_m)
            acc_b = self.acc(sigma_b, sd_b)
            cx = _hermite_x((sd * sd, sd_m * sd_m, sd_b * sd_b),
                            (2.0 * acc, 2.0 * acc_m, 2.0 * acc_b), dsigma)
            if not to_kink:
                kink = self._kink(sigma, dsigma, cx, n)
                if kink is not None and kink - sigma > KINK_FRACTION * self.length:
                    H, to_kink = kink - sigma, True
                    continue
            to_kink = False
            dense_err = self._dense_error(sigma, dsigma, cx)
            if dense_err > 1.0:
                H = dsigma * max(0.2, 0.9 * dense_err ** (-1.0 / 6.0))
                if H < h_min:
                    return self._unfinished(sigma, "step size underflow")
                continue
            H_next = min(H_next, dsigma * min(4.0, 0.9 * max(dense_err, 1e-12) ** (-1.0 / 6.0)))
            curve.add_step(sigma, dsigma, cx, tau, dtau_b)
            s_b = self.s0 + self.sign * sigma_b
            hit = self.check_events(sigma, sigma_b, (tau + dtau_b, s_b, sd_b))
            if hit is not None:
                curve.finish(hit)
                return CurveRun(curve, tuple(self.hits), True, "a termination event occurred")
            sigma, sd, tau, acc = sigma_b, sd_b, tau + dtau_b, acc_b
            H = H_next
        return self._unfinished(sigma, f"more than {MAX_STEPS} steps")

    def _unfinished(self, sigma: float, why: str) -> CurveRun:
        """The curve so far, ended at sigma without a terminal event."""
        self.curve.finish(sigma)
        where = f" (s = {self.s0 + self.sign * sigma:.6g} m, sd = {self.curve.sd_at_end():.6g} m/s)"
        return CurveRun(self.curve, tuple(self.hits), False, why + where)


def _hermite_x(x_nodes: Sequence[float] | np.ndarray, dx_nodes: npt.ArrayLike, dsigma: float
               ) -> np.ndarray:
    """Quintic coefficients (6,) in theta of x = sd^2 from its values and dx/dsigma at 0, 1/2, 1."""
    dx = np.asarray(dx_nodes) * dsigma
    out: np.ndarray = _HERMITE @ np.array([x_nodes[0], dx[0], x_nodes[1], dx[1], x_nodes[2], dx[2]])
    return out


def _rzextr(i: int, xest: float, yest: np.ndarray, x_tab: list[float], d: np.ndarray | None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rational-function extrapolation to x = 0 of the i-th estimate (Numerical Recipes' rzextr).

    Args:
        i: level (0 for the first estimate of the step).
        xest: its step size h (the expansion variable: first-order base method).
        yest: (nv,) estimates.
        x_tab: step sizes of the earlier levels (appended to).
        d: (nv, levels) table of the earlier levels (None at i = 0).

    Returns:
        (d, extrapolated value (nv,), last correction (nv,): the error estimate).
    """
    x_tab.append(xest)
    nv = yest.shape[0]
    if i == 0:
        d = np.zeros((nv, len(NSEQ)))
        d[:, 0] = yest
        return d, yest.copy(), yest.copy()
    assert d is not None  # the table of the earlier levels (i > 0)
    v = d[:, 0].copy()
    c = yest.copy()
    d[:, 0] = yest
    yy = yest.copy()
    ddy = np.zeros(nv)
    for k in range(1, i + 1):
        fx = x_tab[i - k] / xest
        b1 = fx * v
        b = b1 - c
        nz = b != 0.0
        bq = np.where(nz, (c - v) / np.where(nz, b, 1.0), 0.0)
        ddy = np.where(nz, c * bq, v)
        c = np.where(nz, b1 * bq, c)
        if k != i:
            v = d[:, k].copy()
        d[:, k] = ddy
        yy = yy + ddy
    return d, yy, ddy


def integrate_curve_bs(plane: PhasePlane, y0: Sequence[float], sign: int, accel: str,
                       events: Sequence[Event], options: BobrowOptions) -> CurveRun:
    r"""Integrate sdd = g (``accel="max"``) or f (``"min"``) from y0 = (s0, sd0) by Bulirsch-Stoer.

    The contract of :func:`.bobrow.integrate_curve`: ``sign = +1`` forward in time (s increasing),
    ``-1`` backward (s decreasing); each event ``event(tau, y)`` (tau the curve's elapsed time in
    s, y = (s, sd)) is honoured with solve_ivp's ``terminal`` and ``direction`` attributes.

    Args:
        plane: the phase plane.
        y0: (s0 in m, sd0 in m/s); sd0 = 0 starts from rest by the local expansion.
        sign: +1 or -1.
        accel: "max" or "min".
        events: event functions.
        options: tolerances (``rtol``, ``atol``, floored at RTOL_FLOOR, ATOL_FLOOR) and
            ``max_duration_s``.

    Returns:
        The curve (a :class:`BulirschStoerCurve`), the first hit of each event, and whether a
        terminal event stopped it.
    """
    return _Integration(plane, y0, sign, accel, events, options).run()
