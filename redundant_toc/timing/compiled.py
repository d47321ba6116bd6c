r"""Compiled phase-plane integration (numba): the same DOP853 as scipy's, without its per-step
Python overhead.

scipy's ``solve_ivp(method="DOP853")`` spends most of a phase-plane solve in Python: a call of
the right-hand side, of every event function and of the step logic costs microseconds each,
while the arithmetic of one evaluation of f, g is tens of nanoseconds. This module runs the whole
curve in compiled code: the 12-stage Dormand-Prince 8(5,3) step with scipy's coefficients
(:mod:`redundant_toc.dop853_coefficients`), error norm, step-size control, initial step and
7th-order dense output, and the events of :mod:`.bobrow` (path end, MVC, stall, velocity-limit
curve, sliding limits, crossing the profile built so far) located by Brent's method on the dense
output, as scipy does. The curves it returns are ordinary :class:`~.curves.PhaseCurve` objects,
so everything downstream is unchanged.

Rows are read from the plane's cubic-spline coefficients (:class:`~.phase_plane.PhasePlane`),
so a compiled curve and a Python one (:mod:`redundant_toc.integration`, scipy's solve_ivp
rewritten) integrate the same function; they agree to the integration tolerance (tests compare
durations to 1e-10). Callable bounds (a Python function) cannot be compiled: such planes use the
Python integrator. Functions are compiled on first use and cached on disk (numba
``cache=True``), so the compile cost is paid once per install.

Event codes (``events`` argument): see the ``EV_*`` constants. Units: s in m, sd in m/s, tau in s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .. import dop853_coefficients as _dc

# ------------------------------------------------------------------ DOP853 tableau (scipy's)
N_STAGES = _dc.N_STAGES
A = np.ascontiguousarray(_dc.A[:N_STAGES, :N_STAGES])
B = np.ascontiguousarray(_dc.B)
C = np.ascontiguousarray(_dc.C[:N_STAGES])
E3 = np.ascontiguousarray(_dc.E3)
E5 = np.ascontiguousarray(_dc.E5)
D = np.ascontiguousarray(_dc.D)
A_EXTRA = np.ascontiguousarray(_dc.A[N_STAGES + 1:])
C_EXTRA = np.ascontiguousarray(_dc.C[N_STAGES + 1:])
N_EXT = _dc.N_STAGES_EXTENDED
POWER = _dc.INTERPOLATOR_POWER
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / (7 + 1)  # DOP853: error estimator of order 7
EPS = float(np.finfo(float).eps)

# right-hand-side modes
MODE_MAX, MODE_MIN, MODE_SLIDE = 0, 1, 2
from .events import DIRECTION as _DIRECTION
from .events import (
    EV_END,
    EV_LEAVE,
    EV_MVC,
    EV_STALL,
    EV_START,
    EV_STUCK,
    EV_UNDER,
    EV_VLC,
)

DIRECTION = np.array(_DIRECTION, dtype=np.int64)
VLC_CAP = 1e12

# profile piece kinds
PIECE_CURVE, PIECE_SLIDE, PIECE_BRIDGE = 0, 1, 2


# ------------------------------------------------------------------ the phase plane
@njit(cache=True)
def _interval(knots, s):
    """bisect_right(knots, s) - 1, clipped to a valid spline interval."""
    n = knots.shape[0]
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if s < knots[mid]:
            hi = mid
        else:
            lo = mid + 1
    k = lo - 1
    if k < 0:
        k = 0
    if k > n - 2:
        k = n - 2
    return k


@njit(cache=True)
def _limits(coef, knots, m, eps, s, sd):
    """f, g, z at (s, sd): as PhasePlane.limits_at for affine rows."""
    k = _interval(knots, s)
    d = s - knots[k]
    c = coef[k]
    f = -math.inf
    g = math.inf
    z = math.inf
    for j in range(m):
        a = ((c[0, j] * d + c[1, j]) * d + c[2, j]) * d + c[3, j]
        b = ((c[0, m + j] * d + c[1, m + j]) * d + c[2, m + j]) * d + c[3, m + j]
        e = ((c[0, 2 * m + j] * d + c[1, 2 * m + j]) * d + c[2, 2 * m + j]) * d + c[3, 2 * m + j]
        cc = ((c[0, 3 * m + j] * d + c[1, 3 * m + j]) * d + c[2, 3 * m + j]) * d + c[3, 3 * m + j]
        lo = ((c[0, 4 * m + j] * d + c[1, 4 * m + j]) * d + c[2, 4 * m + j]) * d + c[3, 4 * m + j]
        hi = ((c[0, 5 * m + j] * d + c[1, 5 * m + j]) * d + c[2, 5 * m + j]) * d + c[3, 5 * m + j]
        r = (b * sd + e) * sd + cc
        if abs(a) <= eps:
            z = min(z, hi - r, r - lo)
            continue
        x1 = (lo - r) / a
        x2 = (hi - r) / a
        if a < 0.0:
            x1, x2 = x2, x1
        if x1 > f:
            f = x1
        if x2 < g:
            g = x2
    return f, g, z


@njit(cache=True)
def _margin(coef, knots, m, eps, s, sd):
    f, g, z = _limits(coef, knots, m, eps, s, sd)
    if z < 0.0:
        return z
    return g - f


@njit(cache=True)
def _vlc(vcoef, knots, mv, s):
    """Velocity-limit curve sd_v and p = sd_v sd_v' at s (VLC_CAP, 0 without rows)."""
    if mv == 0:
        return VLC_CAP, 0.0
    k = _interval(knots, s)
    d = s - knots[k]
    c = vcoef[k]
    best = VLC_CAP
    slope = 0.0
    for j in range(mv):
        e = ((c[0, j] * d + c[1, j]) * d + c[2, j]) * d + c[3, j]
        de = (3.0 * c[0, j] * d + 2.0 * c[1, j]) * d + c[2, j]
        if e > 0.0:
            col = 2 * mv + j
        elif e < 0.0:
            col = mv + j
        else:
            continue
        num = ((c[0, col] * d + c[1, col]) * d + c[2, col]) * d + c[3, col]
        dnum = (3.0 * c[0, col] * d + 2.0 * c[1, col]) * d + c[2, col]
        bound = num / e
        if bound < best:
            best = bound
            slope = (dnum * e - num * de) / (e * e)
    return best, best * slope


# ------------------------------------------------------------------ the profile (for crossings)
@njit(cache=True)
def _dense_eval(F, y_old, x, comp):
    """One component of scipy's DOP853 dense output at x in [0, 1] of a step."""
    y = 0.0
    n = F.shape[0]
    for i in range(n):
        y += F[n - 1 - i, comp]
        if i % 2 == 0:
            y *= x
        else:
            y *= 1.0 - x
    return y + y_old[comp]


@njit(cache=True)
def _lookup_one(ts, ys, Fs, hs, s):
    """Curve time tau and speed sd where a compiled curve passes s (s monotonic along the curve;
    clipped to the curve's ends)."""
    k_max = ts.shape[0] - 2
    increasing = ys[k_max + 1, 0] >= ys[0, 0]
    lo, hi = 0, k_max
    while lo < hi:  # the step whose s-range holds s
        mid = (lo + hi) // 2
        s_end = ys[mid + 1, 0]
        if (s_end < s) if increasing else (s_end > s):
            lo = mid + 1
        else:
            hi = mid
    k = lo
    x_end = (ts[k + 1] - ts[k]) / hs[k]
    sgn = 1.0 if increasing else -1.0
    if sgn * (ys[k, 0] - s) >= 0.0:  # g(x) = sgn (s(x) - s) grows along the step
        return ts[k], ys[k, 1]
    if sgn * (_dense_eval(Fs[k], ys[k], x_end, 0) - s) <= 0.0:
        return ts[k + 1], _dense_eval(Fs[k], ys[k], x_end, 1)
    a, b = 0.0, x_end
    for _ in range(64):  # bisection on x: s(x) is monotonic within a step
        x = 0.5 * (a + b)
        if sgn * (_dense_eval(Fs[k], ys[k], x, 0) - s) < 0.0:
            a = x
        else:
            b = x
        if b - a <= 1e-16:
            break
    x = 0.5 * (a + b)
    return ts[k] + x * hs[k], _dense_eval(Fs[k], ys[k], x, 1)


@njit(cache=True)
def _profile_sd(p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts, all_ys, all_Fs, all_hs,
                vcoef, knots, mv, s):
    """sd of the profile at s: the last piece whose start is at or before s."""
    n = p_kind.shape[0]
    i = n - 1
    while i > 0 and s < p_lo[i]:
        i -= 1
    x = min(s, p_hi[i])
    kind = p_kind[i]
    if kind == PIECE_SLIDE:
        return _vlc(vcoef, knots, mv, x)[0]
    if kind == PIECE_BRIDGE:
        s0, sd0, sdd = p_bridge[i, 0], p_bridge[i, 1], p_bridge[i, 2]
        return math.sqrt(max(sd0 * sd0 + 2.0 * sdd * (x - s0), 0.0))
    o, L = p_off[i], p_len[i]
    return _lookup_one(all_ts[o:o + L + 1], all_ys[o:o + L + 1], all_Fs[o:o + L],
                       all_hs[o:o + L], x)[1]


# ------------------------------------------------------------------ the integration
@njit(cache=True)
def _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, y, out):
    if mode == MODE_SLIDE:
        v, p = _vlc(vcoef, knots, mv, y[0])
        out[0] = v
        out[1] = p
        return
    f, g, _ = _limits(coef, knots, m, eps, y[0], max(y[1], 0.0))
    out[0] = sign * y[1]
    out[1] = sign * (g if mode == MODE_MAX else f)


@njit(cache=True)
def _event_value(code, t, y, s_start, skip, s_f, ahead_of, coef, knots, m, eps, vcoef, mv,
                 p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts, all_ys, all_Fs,
                 all_hs, reach, sd_reach):
    s, sd = y[0], y[1]
    if code == EV_END:
        return s - s_f
    if code == EV_START:
        return s
    if code == EV_MVC:
        if abs(s - s_start) < skip:
            return 1.0
        return _margin(coef, knots, m, eps, s, max(sd, 0.0))
    if code == EV_STALL:
        return sd if t > 0.0 else 1.0
    if code == EV_VLC:
        if abs(s - s_start) < skip or s <= ahead_of:
            return 1.0
        return _vlc(vcoef, knots, mv, s)[0] - sd
    if code == EV_LEAVE or code == EV_STUCK or code == EV_UNDER:
        if s - s_start < skip:
            return 1.0 if code == EV_UNDER else -1.0
        v, p = _vlc(vcoef, knots, mv, s)
        if code == EV_UNDER:
            return _margin(coef, knots, m, eps, s, v)
        f, g, _ = _limits(coef, knots, m, eps, s, v * (1.0 - 1e-9))
        return p - g if code == EV_LEAVE else f - p
    # EV_PROFILE
    if s > reach:  # beyond the profile: negative and continuous
        return min(sd - sd_reach, 0.0) - (s - reach)
    return sd - _profile_sd(p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts, all_ys,
                            all_Fs, all_hs, vcoef, knots, mv, max(s, 0.0))


@njit(cache=True)
def _dense_state(F, y_old, x, out):
    out[0] = _dense_eval(F, y_old, x, 0)
    out[1] = _dense_eval(F, y_old, x, 1)


@njit(cache=True)
def integrate(mode, sign, y0, t_bound, rtol, atol, max_evaluations, events, s_start, skip,
              s_f, ahead_of, coef, knots, m, eps, vcoef, mv,
              p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts, all_ys, all_Fs, all_hs, reach,
              sd_reach, A, B, C, E3, E5, D, A_EXTRA, C_EXTRA):
    """Integrate one phase-plane curve until a terminal event, t_bound or a failure.

    Returns:
        status (1 event, 0 reached t_bound, -1 step too small, 2 evaluation budget), the index
        into ``events`` that fired (-1 for none), the step times ts (K+1,), states ys (K+1, 2),
        dense-output coefficients Fs (K, 7, 2) of each step's interpolant on its full length
        hs (K,) (the last step ends early at an event root), and the number of evaluations.
    """
    n_ev = events.shape[0]
    cap = 256
    ts = np.empty(cap)
    ys = np.empty((cap, 2))
    Fs = np.empty((cap - 1, 7, 2))
    hs = np.empty(cap - 1)
    K = np.zeros((16, 2))
    y = y0.copy()
    f = np.empty(2)
    _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, y, f)
    nfev = 1
    t = 0.0
    ts[0] = 0.0
    ys[0, 0], ys[0, 1] = y[0], y[1]
    n_steps = 0
    g_old = np.empty(n_ev)
    for i in range(n_ev):
        g_old[i] = _event_value(events[i], t, y, s_start, skip, s_f, ahead_of, coef, knots, m,
                                eps, vcoef, mv, p_kind, p_lo, p_hi, p_off, p_len, p_bridge,
                                all_ts, all_ys, all_Fs, all_hs, reach, sd_reach)
    # initial step, as scipy's select_initial_step (order 8)
    interval = abs(t_bound)
    d0 = math.sqrt(((y[0] / (atol + abs(y[0]) * rtol)) ** 2
                    + (y[1] / (atol + abs(y[1]) * rtol)) ** 2) / 2.0)
    d1 = math.sqrt(((f[0] / (atol + abs(y[0]) * rtol)) ** 2
                    + (f[1] / (atol + abs(y[1]) * rtol)) ** 2) / 2.0)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = np.empty(2)
    y1[0] = y[0] + h0 * f[0]
    y1[1] = y[1] + h0 * f[1]
    f1 = np.empty(2)
    _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, y1, f1)
    nfev += 1
    d2 = math.sqrt((((f1[0] - f[0]) / (atol + abs(y[0]) * rtol)) ** 2
                    + ((f1[1] - f[1]) / (atol + abs(y[1]) * rtol)) ** 2) / 2.0) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)  # scipy: error estimator order 7, + 1
    h_abs = min(100.0 * h0, h1, interval)

    y_new = np.empty(2)
    f_new = np.empty(2)
    tmp = np.empty(2)
    F = np.empty((7, 2))
    g_new = np.empty(n_ev)
    status = 0
    fired = -1
    while True:
        if t >= t_bound:
            status = 0
            break
        if nfev > max_evaluations:
            status = 2
            break
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        while not accepted:
            if h_abs < min_step:
                status = -1
                break
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            # rk_step
            K[0, 0], K[0, 1] = f[0], f[1]
            for st in range(1, N_STAGES):
                tmp[0] = y[0]
                tmp[1] = y[1]
                for j in range(st):
                    tmp[0] += h * A[st, j] * K[j, 0]
                    tmp[1] += h * A[st, j] * K[j, 1]
                _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, tmp, K[st])
            y_new[0] = y[0]
            y_new[1] = y[1]
            for j in range(N_STAGES):
                y_new[0] += h * B[j] * K[j, 0]
                y_new[1] += h * B[j] * K[j, 1]
            _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, y_new, f_new)
            K[N_STAGES, 0], K[N_STAGES, 1] = f_new[0], f_new[1]
            nfev += N_STAGES
            err5 = 0.0
            err3 = 0.0
            for c in range(2):
                scale = atol + max(abs(y[c]), abs(y_new[c])) * rtol
                e5 = 0.0
                e3 = 0.0
                for j in range(N_STAGES + 1):
                    e5 += K[j, c] * E5[j]
                    e3 += K[j, c] * E3[j]
                err5 += (e5 / scale) ** 2
                err3 += (e3 / scale) ** 2
            if err5 == 0.0 and err3 == 0.0:
                error_norm = 0.0
            else:
                error_norm = abs(h) * err5 / math.sqrt((err5 + 0.01 * err3) * 2.0)
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                rejected = True
            if nfev > max_evaluations:
                break
        if status == -1:
            break
        if not accepted:
            status = 2
            break
        # dense output of the step (scipy's _dense_output_impl)
        for idx in range(A_EXTRA.shape[0]):
            st = N_STAGES + 1 + idx
            tmp[0] = y[0]
            tmp[1] = y[1]
            for j in range(st):
                tmp[0] += h * A_EXTRA[idx, j] * K[j, 0]
                tmp[1] += h * A_EXTRA[idx, j] * K[j, 1]
            _rhs(mode, sign, coef, knots, m, eps, vcoef, mv, tmp, K[st])
        nfev += A_EXTRA.shape[0]
        for c in range(2):
            dy = y_new[c] - y[c]
            F[0, c] = dy
            F[1, c] = h * K[0, c] - dy
            F[2, c] = 2.0 * dy - h * (f_new[c] + K[0, c])
            for r in range(D.shape[0]):
                acc = 0.0
                for j in range(N_EXT):
                    acc += D[r, j] * K[j, c]
                F[3 + r, c] = h * acc
        # store the step (grow the arrays when full)
        if n_steps + 2 > cap:
            cap *= 2
            ts2 = np.empty(cap)
            ys2 = np.empty((cap, 2))
            Fs2 = np.empty((cap - 1, 7, 2))
            hs2 = np.empty(cap - 1)
            ts2[:n_steps + 1] = ts[:n_steps + 1]
            ys2[:n_steps + 1] = ys[:n_steps + 1]
            Fs2[:n_steps] = Fs[:n_steps]
            hs2[:n_steps] = hs[:n_steps]
            ts, ys, Fs, hs = ts2, ys2, Fs2, hs2
        Fs[n_steps] = F
        # events at the new point; the first root in time among the active ones ends the curve
        t_root = math.inf
        for i in range(n_ev):
            g_new[i] = _event_value(events[i], t_new, y_new, s_start, skip, s_f, ahead_of, coef,
                                    knots, m, eps, vcoef, mv, p_kind, p_lo, p_hi, p_off, p_len,
                                    p_bridge, all_ts, all_ys, all_Fs, all_hs, reach, sd_reach)
            up = g_old[i] <= 0.0 and g_new[i] >= 0.0
            down = g_old[i] >= 0.0 and g_new[i] <= 0.0
            d = DIRECTION[events[i]]
            if (up and d > 0) or (down and d < 0):
                root = _brent(events[i], t, t_new, h, F, y, s_start, skip, s_f, ahead_of, coef,
                              knots, m, eps, vcoef, mv, p_kind, p_lo, p_hi, p_off, p_len,
                              p_bridge, all_ts, all_ys, all_Fs, all_hs, reach, sd_reach)
                if root < t_root:
                    t_root = root
                    fired = i
        hs[n_steps] = h
        if fired >= 0:
            # the curve ends at the root; the step's interpolant (on its full h) covers it
            _dense_state(F, y, (t_root - t) / h, tmp)
            n_steps += 1
            ts[n_steps] = t_root
            ys[n_steps, 0], ys[n_steps, 1] = tmp[0], tmp[1]
            status = 1
            break
        n_steps += 1
        ts[n_steps] = t_new
        ys[n_steps, 0], ys[n_steps, 1] = y_new[0], y_new[1]
        t = t_new
        y[0], y[1] = y_new[0], y_new[1]
        f[0], f[1] = f_new[0], f_new[1]
        for i in range(n_ev):
            g_old[i] = g_new[i]
    return status, fired, ts[:n_steps + 1].copy(), ys[:n_steps + 1].copy(), \
        Fs[:n_steps].copy(), hs[:n_steps].copy(), nfev


@njit(cache=True)
def _brent(code, t0, t1, h, F, y_old, s_start, skip, s_f, ahead_of, coef, knots, m, eps,
           vcoef, mv, p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts, all_ys, all_Fs,
           all_hs, reach, sd_reach):
    """Root in [t0, t1] of the event ``code`` along the step's dense output (Brent's method,
    xtol = rtol = 4 eps as scipy's solve_event_equation)."""
    y = np.empty(2)

    def value(t):
        _dense_state(F, y_old, (t - t0) / h, y)
        return _event_value(code, t, y, s_start, skip, s_f, ahead_of, coef, knots, m, eps,
                            vcoef, mv, p_kind, p_lo, p_hi, p_off, p_len, p_bridge, all_ts,
                            all_ys, all_Fs, all_hs, reach, sd_reach)

    xtol = 4.0 * EPS
    rtol = 4.0 * EPS
    a, b = t0, t1
    fa, fb = value(a), value(b)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    c, fc = a, fa
    d = e = b - a
    for _ in range(200):
        if (fb > 0.0) == (fc > 0.0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * rtol * abs(b) + 0.5 * xtol
        mid = 0.5 * (c - b)
        if abs(mid) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p = 2.0 * mid * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * mid * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * mid * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = mid
                e = d
        else:
            d = mid
            e = d
        a, fa = b, fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if mid > 0.0 else -tol
        fb = value(b)
    return b


# ------------------------------------------------------------------ the MVC and f, g on arrays
@njit(cache=True)
def _first_positive_root(P2, P1, P0):
    """Smallest x > 0 where P2 x^2 + P1 x + P0 turns negative (inf if never; 0 if P0 < 0)."""
    if P0 < 0.0:
        return 0.0
    scale = max(abs(P2) + abs(P1) + abs(P0), 1e-300)
    if abs(P2) > 1e-14 * scale:
        disc = P1 * P1 - 4.0 * P2 * P0
        if disc <= 0.0 and P2 > 0.0:
            return math.inf  # a double root with P2 > 0 only touches zero
        if disc < 0.0:
            return math.inf
        sq = math.sqrt(disc)
        qv = -0.5 * (P1 + (sq if P1 >= 0.0 else -sq))
        x1 = qv / P2
        x2 = P0 / qv if qv != 0.0 else math.inf
        out = math.inf
        if x1 > 0.0:
            out = x1
        if x2 > 0.0 and x2 < out:
            out = x2
        return out
    if P1 < 0.0:
        return -P0 / P1
    return math.inf


@njit(cache=True)
def _mvc(coef, knots, m, eps, s, sd_cap):
    """The MVC at s for affine rows: PhasePlane.mvc's closed form, one s."""
    k = _interval(knots, s)
    d = s - knots[k]
    c = coef[k]
    vals = np.empty(6 * m)
    for col in range(6 * m):
        vals[col] = ((c[0, col] * d + c[1, col]) * d + c[2, col]) * d + c[3, col]
    best = math.inf
    for j in range(m):  # lower end of row j
        aj = vals[j]
        if abs(aj) <= eps:
            continue
        bj, ej, cj = vals[m + j], vals[2 * m + j], vals[3 * m + j]
        beta_j = vals[4 * m + j] if aj > 0.0 else vals[5 * m + j]
        inv_j = 1.0 / aj
        for kk in range(m):  # upper end of row kk
            ak = vals[kk]
            if abs(ak) <= eps:
                continue
            bk, ek, ck = vals[m + kk], vals[2 * m + kk], vals[3 * m + kk]
            gamma_k = vals[5 * m + kk] if ak > 0.0 else vals[4 * m + kk]
            inv_k = 1.0 / ak
            root = _first_positive_root(-bk * inv_k + bj * inv_j, -ek * inv_k + ej * inv_j,
                                        (gamma_k - ck) * inv_k - (beta_j - cj) * inv_j)
            if root < best:
                best = root
    for j in range(m):  # zero-inertia rows: lo <= b sd^2 + e sd + c <= hi
        if abs(vals[j]) > eps:
            continue
        b, e, cc = vals[m + j], vals[2 * m + j], vals[3 * m + j]
        lo, hi = vals[4 * m + j], vals[5 * m + j]
        best = min(best, _first_positive_root(-b, -e, hi - cc), _first_positive_root(b, e, cc - lo))
    return min(best, sd_cap)


@njit(cache=True)
def mvc_many(coef, knots, m, eps, s, sd_cap):
    """The MVC at every s (K,)."""
    out = np.empty(s.shape[0])
    for i in range(s.shape[0]):
        out[i] = _mvc(coef, knots, m, eps, s[i], sd_cap)
    return out


@njit(cache=True)
def limits_many(coef, knots, m, eps, s, sd):
    """f, g, z at every (s, sd) (K,)."""
    n = s.shape[0]
    f = np.empty(n)
    g = np.empty(n)
    z = np.empty(n)
    for i in range(n):
        f[i], g[i], z[i] = _limits(coef, knots, m, eps, s[i], sd[i])
    return f, g, z


@njit(cache=True)
def curve_lookup(ts, ys, Fs, hs, s_arr):
    """Curve time tau and speed sd where a compiled curve passes each s (K,)."""
    n = s_arr.shape[0]
    tau = np.empty(n)
    sd = np.empty(n)
    for i in range(n):
        tau[i], sd[i] = _lookup_one(ts, ys, Fs, hs, s_arr[i])
    return tau, sd


@njit(cache=True)
def vlc_many(vcoef, knots, mv, s):
    """sd_v and p = sd_v sd_v' at every s (K,)."""
    n = s.shape[0]
    v = np.empty(n)
    p = np.empty(n)
    for i in range(n):
        v[i], p[i] = _vlc(vcoef, knots, mv, s[i])
    return v, p


@njit(cache=True)
def mvc_terms_many(coef, knots, m, eps, s, h, length, sd_cap):
    """MVC v, its slope (central differences of width 2h, clipped to the path) and alpha =
    (f + g)/2 just below it, at every s (K,): switch_points.mvc_slope_terms in one pass."""
    n = s.shape[0]
    v = np.empty(n)
    slope = np.empty(n)
    alpha = np.empty(n)
    for i in range(n):
        x = s[i]
        hi = min(x + h, length)
        lo = max(x - h, 0.0)
        v[i] = _mvc(coef, knots, m, eps, x, sd_cap)
        slope[i] = (_mvc(coef, knots, m, eps, hi, sd_cap)
                    - _mvc(coef, knots, m, eps, lo, sd_cap)) / (hi - lo)
        f, g, _ = _limits(coef, knots, m, eps, x, v[i] * (1.0 - 1e-9))
        alpha[i] = 0.5 * (f + g)
    return v, slope, alpha


# ------------------------------------------------------------------ the rows' spline
@njit(cache=True, error_model="numpy")
def gtsv(lower, diag, upper, b):
    """:func:`redundant_toc.splines.gtsv` compiled (the same floating-point operations, so the
    same result to the last bit): the tridiagonal solve of the not-a-knot spline of the plane's
    rows, for b (N, P). A new array."""
    n = diag.shape[0]
    p = b.shape[1]
    dl = lower.copy()
    d = diag.copy()
    du = upper.copy()
    du2 = np.zeros(max(n - 2, 0))
    x = b.copy()
    for i in range(n - 1):
        if abs(d[i]) >= abs(dl[i]):  # no swap
            fact = dl[i] / d[i] if d[i] != 0.0 else math.nan
            d[i + 1] -= fact * du[i]
            for j in range(p):
                x[i + 1, j] -= fact * x[i, j]
        else:  # swap rows i and i+1
            fact = d[i] / dl[i] if dl[i] != 0.0 else math.nan
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if i < n - 2:
                du2[i] = du[i + 1]
                du[i + 1] = -fact * du2[i]
            du[i] = temp
            for j in range(p):
                top = x[i, j]
                x[i, j] = x[i + 1, j]
                x[i + 1, j] = top - fact * x[i + 1, j]
    for j in range(p):
        x[n - 1, j] /= d[n - 1]
    if n > 1:
        for j in range(p):
            x[n - 2, j] -= du[n - 2] * x[n - 1, j]
            x[n - 2, j] /= d[n - 2]
    for i in range(n - 3, -1, -1):
        for j in range(p):
            x[i, j] -= du[i] * x[i + 1, j]
            if du2[i] != 0.0:
                x[i, j] -= du2[i] * x[i + 2, j]
            x[i, j] /= d[i]
    return x


def load() -> None:
    """Load (or, on the first run after an install, compile) every compiled function, on a
    tiny plane: a caller can time this apart from the solve (it is 0.2-0.4 s a process from the
    on-disk cache, about 15 s when nothing is cached yet)."""
    knots = np.array([0.0, 1.0])
    coef = np.zeros((1, 4, 6))
    coef[0, 3, 4], coef[0, 3, 5], coef[0, 3, 0] = -1.0, 1.0, 1.0  # a = 1, lo = -1, hi = 1
    vcoef = np.zeros((1, 4, 3))
    s = np.array([0.5])
    limits_many(coef, knots, 1, 1e-12, s, s)
    mvc_many(coef, knots, 1, 1e-12, s, 1e3)
    mvc_terms_many(coef, knots, 1, 1e-12, s, 1e-7, 1.0, 1e3)
    vlc_many(vcoef, knots, 0, s)
    status, _, ts, ys, Fs, hs, _ = integrate(
        MODE_MAX, 1, np.array([0.0, 0.0]), 10.0, 1e-10, 1e-12, 10_000,
        np.array([EV_END], dtype=np.int64), 0.0, 1e-9, 1.0, -math.inf, coef, knots, 1, 1e-12,
        vcoef, 0, np.zeros(1, dtype=np.int64), np.zeros(1), np.zeros(1),
        np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((1, 3)), np.zeros(1),
        np.zeros((1, 2)), np.zeros((1, 7, 2)), np.ones(1), 0.0, 0.0, A, B, C, E3, E5, D,
        A_EXTRA, C_EXTRA)
    curve_lookup(ts, ys, Fs, hs, np.array([0.5]))
    gtsv(np.ones(3), np.full(4, 4.0), np.ones(3), np.ones((4, 2)))
