# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
r"""The compiled core (a C extension built at install time, from Cython): the package's one
integrator and one root finder, the plane's f, g, MVC and VLC on arrays, and the tridiagonal
solve of the package's splines.

The integrator is one loop (:func:`_dop853`): the 12-stage Dormand-Prince 8(5,3) step with
scipy's coefficients (:mod:`redundant_toc.dop853_coefficients`), scipy's error norm, step-size
control, initial step and 7th-order dense output, and terminal events located by Brent's method
(:func:`brentq`, scipy's) on the dense output, as scipy's ``solve_ivp`` does. A phase-plane curve
runs it with a compiled right-hand side and the events of :mod:`.bobrow` (path end, MVC, stall,
velocity-limit curve, sliding limits, crossing the profile built so far): Python pays one call
per curve instead of one per stage, event and step. The joint paths and the curves of planes
with callable bounds run it with Python functions called back (:func:`dop853`).

The plane is read from its cubic-spline coefficients (:class:`~.phase_plane.PhasePlane`: ``coef``
(N-1, 4, 6m) for the rows a, b, e, c, lo, hi; ``vcoef`` (N-1, 4, 3mv) for the first-order rows
e, lo, hi). The same module evaluates f, g, the MVC and the VLC on arrays, and solves the
tridiagonal systems of the rows' not-a-knot splines.

Event codes: :mod:`.events`. Units: s in m, sd in m/s, tau in s.
"""

import numpy as np

from libc.math cimport INFINITY, NAN, fabs, nextafter, pow, signbit, sqrt
from libc.stdint cimport int64_t
from libc.stdlib cimport free, malloc, realloc

from . import dop853_coefficients as _dc
from .timing.events import DIRECTION as _DIRECTION

# ------------------------------------------------------------------ DOP853 tableau (scipy's)
cdef enum:
    N_STAGES = 12
    N_EXT = 16
    N_DENSE = 7  # rows of a step's interpolant (INTERPOLATOR_POWER)
    N_EXTRA = 3  # extra stages of the dense output (N_EXT - N_STAGES - 1)
    N_EVENT_CODES = 9

cdef double A[N_EXT][N_EXT]
cdef double B[N_STAGES]
cdef double C[N_EXT]
cdef double E3[N_STAGES + 1]
cdef double E5[N_STAGES + 1]
cdef double D[N_DENSE - 3][N_EXT]
cdef int DIRECTION[N_EVENT_CODES]

cdef void _load_tableau():
    cdef int i, j
    for i in range(N_EXT):
        for j in range(N_EXT):
            A[i][j] = _dc.A[i, j]
    for j in range(N_STAGES):
        B[j] = _dc.B[j]
    for j in range(N_EXT):
        C[j] = _dc.C[j]
    for j in range(N_STAGES + 1):
        E3[j] = _dc.E3[j]
        E5[j] = _dc.E5[j]
    for i in range(N_DENSE - 3):
        for j in range(N_EXT):
            D[i][j] = _dc.D[i, j]
    for i in range(N_EVENT_CODES):
        DIRECTION[i] = _DIRECTION[i]

assert _dc.N_STAGES == N_STAGES and _dc.N_STAGES_EXTENDED == N_EXT
assert _dc.INTERPOLATOR_POWER == N_DENSE and len(_DIRECTION) == N_EVENT_CODES
_load_tableau()

cdef double SAFETY = 0.9
cdef double MIN_FACTOR = 0.2
cdef double MAX_FACTOR = 10.0
cdef double ERROR_EXPONENT = -1.0 / (7 + 1)  # DOP853: error estimator of order 7
cdef double EPS = 2.220446049250313e-16
cdef double VLC_CAP = 1e12

# right-hand-side modes, event codes, profile piece kinds (as in .compiled and .events)
cdef enum:
    MODE_MAX = 0
    MODE_MIN = 1
    MODE_SLIDE = 2
cdef enum:
    EV_END = 0
    EV_START = 1
    EV_MVC = 2
    EV_STALL = 3
    EV_VLC = 4
    EV_LEAVE = 5
    EV_STUCK = 6
    EV_UNDER = 7
cdef enum:
    PIECE_SLIDE = 1
    PIECE_BRIDGE = 2
cdef enum:
    STATUS_EVENT = 1
    STATUS_BOUND = 0
    STATUS_STEP = -1
    STATUS_BUDGET = 2
    STATUS_ERROR = 3


# ------------------------------------------------------------------ the phase plane
cdef struct Plane:
    const double* coef    # (nk-1, 4, 6m)
    const double* knots   # (nk,)
    Py_ssize_t nk
    Py_ssize_t m
    double eps
    const double* vcoef   # (nk-1, 4, 3mv)
    Py_ssize_t mv


cdef struct Profile:
    Py_ssize_t n          # pieces
    const int64_t* kind
    const double* lo
    const double* hi
    const int64_t* off
    const int64_t* length
    const double* bridge  # (n, 3): s0, sd0, sdd
    const double* ts      # the curves' steps, concatenated
    const double* ys      # (., 2)
    const double* Fs      # (., 7, 2)
    const double* hs
    double reach
    double sd_reach


cdef struct Curve:
    Plane plane
    Profile profile
    int mode
    double sign
    double s_start
    double skip
    double s_f
    double ahead_of


cdef struct FGZ:
    double f
    double g
    double z


cdef struct VP:
    double v
    double p


cdef inline Py_ssize_t _interval(const double* knots, Py_ssize_t n, double s) noexcept nogil:
    """bisect_right(knots, s) - 1, clipped to a valid spline interval."""
    cdef Py_ssize_t lo = 0, hi = n, mid, k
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


cdef inline double _cubic(const double* c, Py_ssize_t width, Py_ssize_t col, double d) noexcept nogil:
    """Column ``col`` of a spline interval's coefficients c (4, width) at offset d."""
    return ((c[col] * d + c[width + col]) * d + c[2 * width + col]) * d + c[3 * width + col]


cdef inline double _cubic_slope(const double* c, Py_ssize_t width, Py_ssize_t col, double d) noexcept nogil:
    return (3.0 * c[col] * d + 2.0 * c[width + col]) * d + c[2 * width + col]


cdef FGZ _limits(const Plane* pl, double s, double sd) noexcept nogil:
    """f, g, z at (s, sd): as PhasePlane.limits_at for affine rows."""
    cdef Py_ssize_t k = _interval(pl.knots, pl.nk, s)
    cdef double d = s - pl.knots[k]
    cdef Py_ssize_t m = pl.m, w = 6 * pl.m, j
    cdef const double* c = pl.coef + k * 4 * w
    cdef double a, b, e, cc, lo, hi, r, x1, x2, t
    cdef FGZ out
    out.f = -INFINITY
    out.g = INFINITY
    out.z = INFINITY
    for j in range(m):
        a = _cubic(c, w, j, d)
        b = _cubic(c, w, m + j, d)
        e = _cubic(c, w, 2 * m + j, d)
        cc = _cubic(c, w, 3 * m + j, d)
        lo = _cubic(c, w, 4 * m + j, d)
        hi = _cubic(c, w, 5 * m + j, d)
        r = (b * sd + e) * sd + cc
        if fabs(a) <= pl.eps:
            out.z = min(out.z, hi - r, r - lo)
            continue
        x1 = (lo - r) / a
        x2 = (hi - r) / a
        if a < 0.0:
            t = x1
            x1 = x2
            x2 = t
        if x1 > out.f:
            out.f = x1
        if x2 < out.g:
            out.g = x2
    return out


cdef inline double _margin(const Plane* pl, double s, double sd) noexcept nogil:
    cdef FGZ r = _limits(pl, s, sd)
    if r.z < 0.0:
        return r.z
    return r.g - r.f


cdef VP _vlc(const Plane* pl, double s) noexcept nogil:
    """Velocity-limit curve sd_v and p = sd_v sd_v' at s (VLC_CAP, 0 without rows)."""
    cdef VP out
    out.v = VLC_CAP
    out.p = 0.0
    cdef Py_ssize_t mv = pl.mv
    if mv == 0:
        return out
    cdef Py_ssize_t k = _interval(pl.knots, pl.nk, s), j, col, w = 3 * mv
    cdef double d = s - pl.knots[k]
    cdef const double* c = pl.vcoef + k * 4 * w
    cdef double best = VLC_CAP, slope = 0.0, e, de, num, dnum, bound
    for j in range(mv):
        e = _cubic(c, w, j, d)
        de = _cubic_slope(c, w, j, d)
        if e > 0.0:
            col = 2 * mv + j
        elif e < 0.0:
            col = mv + j
        else:
            continue
        num = _cubic(c, w, col, d)
        dnum = _cubic_slope(c, w, col, d)
        bound = num / e
        if bound < best:
            best = bound
            slope = (dnum * e - num * de) / (e * e)
    out.v = best
    out.p = best * slope
    return out


# ------------------------------------------------------------------ the profile (for crossings)
cdef inline double _dense_eval(const double* F, const double* y_old, double x, int comp) noexcept nogil:
    """One component of scipy's DOP853 dense output at x in [0, 1] of a step (F: (7, 2))."""
    cdef double y = 0.0
    cdef int i
    for i in range(N_DENSE):
        y += F[2 * (N_DENSE - 1 - i) + comp]
        if i % 2 == 0:
            y *= x
        else:
            y *= 1.0 - x
    return y + y_old[comp]


cdef void _lookup_one(const double* ts, const double* ys, const double* Fs, const double* hs,
                      Py_ssize_t n_ts, double s, double* tau, double* sd) noexcept nogil:
    """Curve time tau and speed sd where a curve passes s (s monotonic along the curve; clipped
    to the curve's ends). ts (n_ts,), ys (n_ts, 2), Fs (n_ts - 1, 7, 2), hs (n_ts - 1,)."""
    cdef Py_ssize_t k_max = n_ts - 2, lo = 0, hi = n_ts - 2, mid, k
    cdef bint increasing = ys[2 * (k_max + 1)] >= ys[0]
    cdef double s_end, x_end, sgn, a, b, x
    cdef int it
    while lo < hi:  # the step whose s-range holds s
        mid = (lo + hi) // 2
        s_end = ys[2 * (mid + 1)]
        if (s_end < s) if increasing else (s_end > s):
            lo = mid + 1
        else:
            hi = mid
    k = lo
    x_end = (ts[k + 1] - ts[k]) / hs[k]
    sgn = 1.0 if increasing else -1.0
    cdef const double* F = Fs + 14 * k
    cdef const double* y0 = ys + 2 * k
    if sgn * (y0[0] - s) >= 0.0:  # g(x) = sgn (s(x) - s) grows along the step
        tau[0] = ts[k]
        sd[0] = y0[1]
        return
    if sgn * (_dense_eval(F, y0, x_end, 0) - s) <= 0.0:
        tau[0] = ts[k + 1]
        sd[0] = _dense_eval(F, y0, x_end, 1)
        return
    a = 0.0
    b = x_end
    for it in range(64):  # bisection on x: s(x) is monotonic within a step
        x = 0.5 * (a + b)
        if sgn * (_dense_eval(F, y0, x, 0) - s) < 0.0:
            a = x
        else:
            b = x
        if b - a <= 1e-16:
            break
    x = 0.5 * (a + b)
    tau[0] = ts[k] + x * hs[k]
    sd[0] = _dense_eval(F, y0, x, 1)


cdef double _profile_sd(const Curve* cv, double s) noexcept nogil:
    """sd of the profile at s: the last piece whose start is at or before s."""
    cdef const Profile* pr = &cv.profile
    cdef Py_ssize_t i = pr.n - 1, o, L
    cdef double x, s0, sd0, sdd, tau, sd
    while i > 0 and s < pr.lo[i]:
        i -= 1
    x = min(s, pr.hi[i])
    if pr.kind[i] == PIECE_SLIDE:
        return _vlc(&cv.plane, x).v
    if pr.kind[i] == PIECE_BRIDGE:
        s0 = pr.bridge[3 * i]
        sd0 = pr.bridge[3 * i + 1]
        sdd = pr.bridge[3 * i + 2]
        return sqrt(max(sd0 * sd0 + 2.0 * sdd * (x - s0), 0.0))
    o = pr.off[i]
    L = pr.length[i]
    _lookup_one(pr.ts + o, pr.ys + 2 * o, pr.Fs + 14 * o, pr.hs + o, L + 1, x, &tau, &sd)
    return sd


# ------------------------------------------------------------------ the integration
cdef inline void _rhs(const Curve* cv, const double* y, double* out) noexcept nogil:
    cdef VP vp
    cdef FGZ r
    if cv.mode == MODE_SLIDE:
        vp = _vlc(&cv.plane, y[0])
        out[0] = vp.v
        out[1] = vp.p
        return
    r = _limits(&cv.plane, y[0], max(y[1], 0.0))
    out[0] = cv.sign * y[1]
    out[1] = cv.sign * (r.g if cv.mode == MODE_MAX else r.f)


cdef double _event_value(const Curve* cv, int code, double t, const double* y) noexcept nogil:
    cdef double s = y[0], sd = y[1]
    cdef VP vp
    cdef FGZ r
    if code == EV_END:
        return s - cv.s_f
    if code == EV_START:
        return s
    if code == EV_MVC:
        if fabs(s - cv.s_start) < cv.skip:
            return 1.0
        return _margin(&cv.plane, s, max(sd, 0.0))
    if code == EV_STALL:
        return sd if t > 0.0 else 1.0
    if code == EV_VLC:
        if fabs(s - cv.s_start) < cv.skip or s <= cv.ahead_of:
            return 1.0
        return _vlc(&cv.plane, s).v - sd
    if code == EV_LEAVE or code == EV_STUCK or code == EV_UNDER:
        if s - cv.s_start < cv.skip:
            return 1.0 if code == EV_UNDER else -1.0
        vp = _vlc(&cv.plane, s)
        if code == EV_UNDER:
            return _margin(&cv.plane, s, vp.v)
        r = _limits(&cv.plane, s, vp.v * (1.0 - 1e-9))
        return vp.p - r.g if code == EV_LEAVE else r.f - vp.p
    # EV_PROFILE
    if s > cv.profile.reach:  # beyond the profile: negative and continuous
        return min(sd - cv.profile.sd_reach, 0.0) - (s - cv.profile.reach)
    return sd - _profile_sd(cv, max(s, 0.0))


# ------------------------------------------------------------------ Brent's method for a root
ctypedef double (*ScalarFn)(double x, void* ctx) noexcept nogil

cdef enum:
    ROOT_FOUND = 0
    ROOT_NO_BRACKET = 1
    ROOT_NAN = 2
    ROOT_MAXITER = 3


cdef int _brentq(ScalarFn f, void* ctx, double xa, double xb, double xtol, double rtol,
                 int maxiter, double* root) noexcept nogil:
    """A root of f in [xa, xb] to within xtol + rtol |x|: Charles Harris's Brent (scipy's
    ``optimize/Zeros/brentq.c``, the method of ``scipy.optimize.brentq``), step for step.

    ``root`` gets the root, or the last point tried (where f was NaN, or after ``maxiter``).
    Returns ROOT_FOUND, ROOT_NO_BRACKET (f(xa) and f(xb) of one sign), ROOT_NAN or ROOT_MAXITER.
    """
    cdef double xpre = xa, xcur = xb, xblk = 0.0, fpre, fcur, fblk = 0.0, spre = 0.0, scur = 0.0
    cdef double delta, sbis, stry, dpre, dblk
    cdef int it
    root[0] = xpre
    fpre = f(xpre, ctx)
    if fpre != fpre:
        return ROOT_NAN
    root[0] = xcur
    fcur = f(xcur, ctx)
    if fcur != fcur:
        return ROOT_NAN
    if fpre == 0.0:
        root[0] = xpre
        return ROOT_FOUND
    if fcur == 0.0:
        return ROOT_FOUND
    if signbit(fpre) == signbit(fcur):
        return ROOT_NO_BRACKET
    for it in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and signbit(fpre) != signbit(fcur):
            xblk = xpre
            fblk = fpre
            spre = xcur - xpre
            scur = spre
        if fabs(fblk) < fabs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (xtol + rtol * fabs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or fabs(sbis) < delta:
            root[0] = xcur
            return ROOT_FOUND
        if fabs(spre) > delta and fabs(fcur) < fabs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * fabs(stry) < min(fabs(spre), 3.0 * fabs(sbis) - delta):  # good short step
                spre = scur
                scur = stry
            else:  # bisect
                spre = sbis
                scur = sbis
        else:  # bisect
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if fabs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        root[0] = xcur
        fcur = f(xcur, ctx)
        if fcur != fcur:
            return ROOT_NAN
    return ROOT_MAXITER


# ------------------------------------------------------------------ the DOP853 integrator
# One loop for every integration of the package: the phase-plane curves (a compiled right-hand
# side and compiled events) and the joint paths and the curves of planes with callable bounds
# (Python functions, called back). scipy's DOP853 (solve_ivp): its tableau, initial step, error
# norm, step-size control and dense output, with terminal events located by Brent's method on
# the step's interpolant.
ctypedef int (*RhsFn)(void* ctx, double t, const double* y, double* out) noexcept
ctypedef double (*EventFn)(void* ctx, int i, double t, const double* y) noexcept


cdef struct System:
    int n                    # state dimension
    RhsFn rhs                # dy/dt into out; 0, or -1 when a Python function raised
    EventFn event            # the value of event i at (t, y)
    void* ctx
    Py_ssize_t n_ev
    const int* directions    # (n_ev,): +1 counts - to +, -1 + to -, 0 either
    int* failed              # set when a Python event function raised


cdef struct EventAlong:
    const System* sy
    int i
    double t0, h
    const double* F
    const double* y_old
    double* y


cdef inline void _dense_state(const double* F, const double* y_old, double x, int n,
                              double* out) noexcept:
    """scipy's DOP853 dense output at x in [0, 1] of a step (F: (7, n))."""
    cdef int i, c
    cdef double v
    for c in range(n):
        v = 0.0
        for i in range(N_DENSE):
            v += F[n * (N_DENSE - 1 - i) + c]
            if i % 2 == 0:
                v *= x
            else:
                v *= 1.0 - x
        out[c] = v + y_old[c]


cdef double _event_along(double t, void* ctx) noexcept nogil:
    """The value of an event at time t on a step's dense output."""
    with gil:
        return _event_along_gil(t, ctx)


cdef double _event_along_gil(double t, void* ctx) noexcept:
    cdef EventAlong* ev = <EventAlong*>ctx
    _dense_state(ev.F, ev.y_old, (t - ev.t0) / ev.h, ev.sy.n, ev.y)
    return ev.sy.event(ev.sy.ctx, ev.i, t, ev.y)


cdef double _event_root(const System* sy, int i, double t0, double t1, double h,
                        const double* F, const double* y_old, double* y) noexcept:
    """Root in [t0, t1] of event i along the step's dense output (:func:`_brentq`,
    xtol = rtol = 4 eps, as scipy's ``solve_event_equation``)."""
    cdef EventAlong ev
    cdef double root = t1
    ev.sy = sy
    ev.i = i
    ev.t0 = t0
    ev.h = h
    ev.F = F
    ev.y_old = y_old
    ev.y = y
    _brentq(_event_along, &ev, t0, t1, 4.0 * EPS, 4.0 * EPS, 100, &root)
    return root


cdef struct Steps:
    int n
    Py_ssize_t cap
    double* ts   # (cap,)
    double* ys   # (cap, n)
    double* Fs   # (cap - 1, 7, n)
    double* hs   # (cap - 1,)


cdef int _steps_init(Steps* st, int n) noexcept:
    st.n = n
    st.cap = 256
    st.ts = <double*>malloc(st.cap * sizeof(double))
    st.ys = <double*>malloc(n * st.cap * sizeof(double))
    st.Fs = <double*>malloc(N_DENSE * n * (st.cap - 1) * sizeof(double))
    st.hs = <double*>malloc((st.cap - 1) * sizeof(double))
    return 0 if (st.ts != NULL and st.ys != NULL and st.Fs != NULL and st.hs != NULL) else -1


cdef void _steps_free(Steps* st) noexcept:
    free(st.ts)
    free(st.ys)
    free(st.Fs)
    free(st.hs)


cdef int _grow(Steps* st) noexcept:
    cdef Py_ssize_t cap = 2 * st.cap
    cdef void* p
    p = realloc(st.ts, cap * sizeof(double))
    if p == NULL:
        return -1
    st.ts = <double*>p
    p = realloc(st.ys, st.n * cap * sizeof(double))
    if p == NULL:
        return -1
    st.ys = <double*>p
    p = realloc(st.Fs, N_DENSE * st.n * (cap - 1) * sizeof(double))
    if p == NULL:
        return -1
    st.Fs = <double*>p
    p = realloc(st.hs, (cap - 1) * sizeof(double))
    if p == NULL:
        return -1
    st.hs = <double*>p
    st.cap = cap
    return 0


cdef int _dop853(const System* sy, double t0, const double* y0, double t_bound, double rtol,
                 double atol, long max_evaluations, Steps* st, Py_ssize_t* n_out,
                 int* fired_out, long* nfev_out) noexcept:
    """The integration loop from (t0, y0) forward to t_bound or the first terminal event.

    Returns the status: 1 an event, 0 reached t_bound, -1 the step size collapsed, 2 the
    evaluation budget is spent, 3 a Python function raised, -2 out of memory.
    """
    cdef int n = sy.n
    cdef double* work = <double*>malloc(((N_EXT + N_DENSE + 8) * n + 2 * sy.n_ev + 1)
                                        * sizeof(double))
    if work == NULL:
        return -2
    cdef double* K = work                 # (N_EXT, n)
    cdef double* F = K + N_EXT * n        # (N_DENSE, n)
    cdef double* y = F + N_DENSE * n
    cdef double* f = y + n
    cdef double* y1 = f + n
    cdef double* f1 = y1 + n
    cdef double* y_new = f1 + n
    cdef double* f_new = y_new + n
    cdef double* tmp = f_new + n
    cdef double* y_ev = tmp + n
    cdef double* g_old = y_ev + n
    cdef double* g_new = g_old + sy.n_ev
    cdef long nfev = 0
    cdef double t = t0, interval, d0, d1, d2, h0, h1, h_abs, min_step, t_new, h
    cdef double err5, err3, scale, e5, e3, error_norm, factor, dy, acc, t_root, root
    cdef bint accepted, rejected, up, down
    cdef int status = STATUS_BOUND, fired = -1, dirn, stage, j, c, r, idx
    cdef Py_ssize_t n_steps = 0, i
    try:
        for c in range(n):
            y[c] = y0[c]
        if sy.rhs(sy.ctx, t, y, f) != 0:
            return STATUS_ERROR
        nfev = 1
        st.ts[0] = t
        for c in range(n):
            st.ys[c] = y[c]
        for i in range(sy.n_ev):
            g_old[i] = sy.event(sy.ctx, <int>i, t, y)
        if sy.failed[0]:
            return STATUS_ERROR
        # initial step, as scipy's select_initial_step (order 8)
        interval = fabs(t_bound - t0)
        d0 = 0.0
        d1 = 0.0
        for c in range(n):
            d0 += pow(y[c] / (atol + fabs(y[c]) * rtol), 2)
            d1 += pow(f[c] / (atol + fabs(y[c]) * rtol), 2)
        d0 = sqrt(d0 / n)
        d1 = sqrt(d1 / n)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h0 = min(h0, interval)
        for c in range(n):
            y1[c] = y[c] + h0 * f[c]
        if sy.rhs(sy.ctx, t + h0, y1, f1) != 0:
            return STATUS_ERROR
        nfev += 1
        d2 = 0.0
        for c in range(n):
            d2 += pow((f1[c] - f[c]) / (atol + fabs(y[c]) * rtol), 2)
        d2 = sqrt(d2 / n) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = pow(0.01 / max(d1, d2), 1.0 / 8.0)  # scipy: error estimator order 7, + 1
        h_abs = min(100.0 * h0, h1, interval)

        while True:
            if t >= t_bound:
                status = STATUS_BOUND
                break
            if nfev > max_evaluations:
                status = STATUS_BUDGET
                break
            min_step = 10.0 * fabs(nextafter(t, INFINITY) - t)
            if h_abs < min_step:
                h_abs = min_step
            accepted = False
            rejected = False
            while not accepted:
                if h_abs < min_step:
                    status = STATUS_STEP
                    break
                t_new = t + h_abs
                if t_new > t_bound:
                    t_new = t_bound
                h = t_new - t
                h_abs = fabs(h)
                # rk_step
                for c in range(n):
                    K[c] = f[c]
                for stage in range(1, N_STAGES):
                    for c in range(n):
                        tmp[c] = y[c]
                    for j in range(stage):
                        for c in range(n):
                            tmp[c] += h * A[stage][j] * K[j * n + c]
                    if sy.rhs(sy.ctx, t + C[stage] * h, tmp, K + stage * n) != 0:
                        return STATUS_ERROR
                for c in range(n):
                    y_new[c] = y[c]
                for j in range(N_STAGES):
                    for c in range(n):
                        y_new[c] += h * B[j] * K[j * n + c]
                if sy.rhs(sy.ctx, t + h, y_new, f_new) != 0:
                    return STATUS_ERROR
                for c in range(n):
                    K[N_STAGES * n + c] = f_new[c]
                nfev += N_STAGES
                err5 = 0.0
                err3 = 0.0
                for c in range(n):
                    scale = atol + max(fabs(y[c]), fabs(y_new[c])) * rtol
                    e5 = 0.0
                    e3 = 0.0
                    for j in range(N_STAGES + 1):
                        e5 += K[j * n + c] * E5[j]
                        e3 += K[j * n + c] * E3[j]
                    err5 += pow(e5 / scale, 2)
                    err3 += pow(e3 / scale, 2)
                if err5 == 0.0 and err3 == 0.0:
                    error_norm = 0.0
                else:
                    error_norm = fabs(h) * err5 / sqrt((err5 + 0.01 * err3) * n)
                if error_norm < 1.0:
                    if error_norm == 0.0:
                        factor = MAX_FACTOR
                    else:
                        factor = min(MAX_FACTOR, SAFETY * pow(error_norm, ERROR_EXPONENT))
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    accepted = True
                else:
                    h_abs *= max(MIN_FACTOR, SAFETY * pow(error_norm, ERROR_EXPONENT))
                    rejected = True
                if nfev > max_evaluations:
                    break
            if status == STATUS_STEP:
                break
            if not accepted:
                status = STATUS_BUDGET
                break
            # dense output of the step (scipy's _dense_output_impl)
            for idx in range(N_EXTRA):
                stage = N_STAGES + 1 + idx
                for c in range(n):
                    tmp[c] = y[c]
                for j in range(stage):
                    for c in range(n):
                        tmp[c] += h * A[stage][j] * K[j * n + c]
                if sy.rhs(sy.ctx, t + C[stage] * h, tmp, K + stage * n) != 0:
                    return STATUS_ERROR
            nfev += N_EXTRA
            for c in range(n):
                dy = y_new[c] - y[c]
                F[c] = dy
                F[n + c] = h * K[c] - dy
                F[2 * n + c] = 2.0 * dy - h * (f_new[c] + K[c])
                for r in range(N_DENSE - 3):
                    acc = 0.0
                    for j in range(N_EXT):
                        acc += D[r][j] * K[j * n + c]
                    F[(3 + r) * n + c] = h * acc
            # store the step (grow the arrays when full)
            if n_steps + 2 > st.cap:
                if _grow(st) != 0:
                    return -2
            for r in range(N_DENSE * n):
                st.Fs[N_DENSE * n * n_steps + r] = F[r]
            # events at the new point; the first root in time among the active ones ends it
            t_root = INFINITY
            for i in range(sy.n_ev):
                g_new[i] = sy.event(sy.ctx, <int>i, t_new, y_new)
                up = g_old[i] <= 0.0 and g_new[i] >= 0.0
                down = g_old[i] >= 0.0 and g_new[i] <= 0.0
                dirn = sy.directions[i]
                if (up and dirn > 0) or (down and dirn < 0) or ((up or down) and dirn == 0):
                    root = _event_root(sy, <int>i, t, t_new, h, F, y, y_ev)
                    if root < t_root:
                        t_root = root
                        fired = <int>i
            if sy.failed[0]:
                return STATUS_ERROR
            st.hs[n_steps] = h
            if fired >= 0:
                # it ends at the root; the step's interpolant (on its full h) covers it
                _dense_state(F, y, (t_root - t) / h, n, tmp)
                n_steps += 1
                st.ts[n_steps] = t_root
                for c in range(n):
                    st.ys[n * n_steps + c] = tmp[c]
                status = STATUS_EVENT
                break
            n_steps += 1
            st.ts[n_steps] = t_new
            for c in range(n):
                st.ys[n * n_steps + c] = y_new[c]
            t = t_new
            for c in range(n):
                y[c] = y_new[c]
                f[c] = f_new[c]
            for i in range(sy.n_ev):
                g_old[i] = g_new[i]
        return status
    finally:
        n_out[0] = n_steps
        fired_out[0] = fired
        nfev_out[0] = nfev
        free(work)


cdef object _steps_arrays(Steps* st, Py_ssize_t n_steps):
    """ts (K+1,), ys (K+1, n), Fs (K, 7, n), hs (K,) of the stored steps, as numpy arrays."""
    cdef int n = st.n
    ts = np.empty(n_steps + 1)
    ys = np.empty((n_steps + 1, n))
    Fs = np.empty((n_steps, N_DENSE, n))
    hs = np.empty(n_steps)
    _copy(ts, st.ts, n_steps + 1)
    _copy(ys.reshape(-1), st.ys, n * (n_steps + 1))
    _copy(Fs.reshape(-1), st.Fs, N_DENSE * n * n_steps)
    _copy(hs, st.hs, n_steps)
    return ts, ys, Fs, hs


# the phase plane's system: its compiled right-hand side and events
cdef struct PlaneSystem:
    Curve* cv
    const int64_t* codes


cdef int _plane_rhs(void* ctx, double t, const double* y, double* out) noexcept:
    _rhs((<PlaneSystem*>ctx).cv, y, out)
    return 0


cdef double _plane_event(void* ctx, int i, double t, const double* y) noexcept:
    cdef PlaneSystem* ps = <PlaneSystem*>ctx
    return _event_value(ps.cv, <int>ps.codes[i], t, y)


# a Python system: its functions called back (any exception kept, and raised again)
cdef class _PySystem:
    cdef object fun
    cdef object events
    cdef object error
    cdef int n
    cdef int failed

    def __init__(self, fun, events, int n):
        self.fun = fun
        self.events = events
        self.n = n
        self.error = None
        self.failed = 0


cdef int _py_rhs(void* ctx, double t, const double* y, double* out) noexcept:
    cdef _PySystem ps = <_PySystem>ctx
    cdef double[::1] view
    cdef int c
    try:
        state = np.empty(ps.n)
        view = state
        for c in range(ps.n):
            view[c] = y[c]
        rate = np.asarray(ps.fun(t, state), dtype=float).reshape(-1)
        if rate.shape[0] != ps.n:
            raise ValueError(f"the right-hand side returned {rate.shape[0]} values for a state "
                             f"of {ps.n}")
        view = np.ascontiguousarray(rate)
        for c in range(ps.n):
            out[c] = view[c]
        return 0
    except BaseException as exc:  # kept, and raised again by dop853
        ps.error = exc
        ps.failed = 1
        return -1


cdef double _py_event(void* ctx, int i, double t, const double* y) noexcept:
    cdef _PySystem ps = <_PySystem>ctx
    cdef double[::1] view
    cdef int c
    if ps.failed:
        return NAN
    try:
        state = np.empty(ps.n)
        view = state
        for c in range(ps.n):
            view[c] = y[c]
        return float(ps.events[i](t, state))
    except BaseException as exc:
        ps.error = exc
        ps.failed = 1
        return NAN


def dop853(fun, double t0, y0, double t_bound, double rtol, double atol, events=(),
           long max_evaluations=9_000_000_000_000_000_000):
    """Integrate dy/dt = fun(t, y) from (t0, y0) forward to t_bound or to the first root of a
    terminal event, with the compiled DOP853 loop that also integrates the phase-plane curves.

    Args:
        fun: ``fun(t, y) -> dy/dt`` on float t and (n,) y.
        t0, t_bound: the interval, t_bound >= t0.
        y0: (n,) initial state.
        rtol, atol: tolerances.
        events: terminal event functions ``event(t, y) -> float`` with a ``direction``
            attribute (+1 counts a change from - to +, -1 from + to -, 0 either; default 0).
        max_evaluations: the integration stops (status 2) once it has used this many
            evaluations of ``fun``.

    Returns:
        (status, fired, ts, ys, Fs, hs, nfev): status 1 an event (``fired`` its index), 0
        t_bound reached, -1 the step size collapsed, 2 the budget spent; the step times ts
        (K+1,), states ys (K+1, n), dense-output coefficients Fs (K, 7, n) of each step's
        interpolant on its full length hs (K,) (the last step ends early at an event root), and
        the evaluations.

    Raises:
        Whatever ``fun`` or an event raises.
    """
    state = np.ascontiguousarray(y0, dtype=float).reshape(-1)
    cdef double[::1] y = state
    cdef int n = <int>state.shape[0]
    if n == 0:
        raise ValueError("y0 must hold at least one value")
    events = list(events)
    cdef Py_ssize_t i, n_ev = len(events)
    directions = np.zeros(max(n_ev, 1), dtype=np.intc)
    cdef int[::1] dirs = directions
    for i in range(n_ev):
        dirs[i] = int(np.sign(getattr(events[i], "direction", 0)))
    cdef _PySystem ps = _PySystem(fun, events, n)
    cdef System sy
    sy.n = n
    sy.rhs = _py_rhs
    sy.event = _py_event
    sy.ctx = <void*>ps
    sy.n_ev = n_ev
    sy.directions = &dirs[0]
    sy.failed = &ps.failed
    cdef Steps st
    cdef Py_ssize_t n_steps = 0
    cdef int fired = -1, status = -2
    cdef long nfev = 0
    try:
        if _steps_init(&st, n) == 0:
            status = _dop853(&sy, t0, &y[0], t_bound, rtol, atol, max_evaluations, &st,
                             &n_steps, &fired, &nfev)
        if ps.error is not None:
            raise ps.error
        if status == -2:
            raise MemoryError("out of memory integrating")
        ts, ys, Fs, hs = _steps_arrays(&st, n_steps)
    finally:
        _steps_free(&st)
    return status, fired, ts, ys, Fs, hs, nfev


cdef Plane _plane(const double[:, :, ::1] coef, const double[::1] knots, Py_ssize_t m, double eps,
                  const double[:, :, ::1] vcoef, Py_ssize_t mv):
    if knots.shape[0] < 2 or coef.shape[0] != knots.shape[0] - 1 or coef.shape[1] != 4:
        raise ValueError("coef must be (N-1, 4, P) for N >= 2 knots")
    if coef.shape[2] < 6 * m:
        raise ValueError(f"coef has {coef.shape[2]} columns, the rows need 6 m = {6 * m}")
    if mv > 0 and (vcoef.shape[0] != coef.shape[0] or vcoef.shape[1] != 4
                   or vcoef.shape[2] < 3 * mv):
        raise ValueError("vcoef must be (N-1, 4, 3 mv)")
    cdef Plane pl
    pl.coef = &coef[0, 0, 0]
    pl.knots = &knots[0]
    pl.nk = knots.shape[0]
    pl.m = m
    pl.eps = eps
    pl.vcoef = &vcoef[0, 0, 0] if mv > 0 else NULL
    pl.mv = mv
    return pl


def integrate(int mode, int sign, const double[::1] y0, double t_bound, double rtol, double atol,
              long max_evaluations, const int64_t[::1] events, double s_start, double skip,
              double s_f, double ahead_of, const double[:, :, ::1] coef, const double[::1] knots,
              Py_ssize_t m, double eps, const double[:, :, ::1] vcoef, Py_ssize_t mv,
              const int64_t[::1] p_kind, const double[::1] p_lo, const double[::1] p_hi,
              const int64_t[::1] p_off, const int64_t[::1] p_len, const double[:, ::1] p_bridge,
              const double[::1] all_ts, const double[:, ::1] all_ys,
              const double[:, :, ::1] all_Fs, const double[::1] all_hs, double reach,
              double sd_reach):
    """Integrate one phase-plane curve until a terminal event, t_bound or a failure.

    ``mode``: 0 sdd = g, 1 sdd = f, 2 sliding along the VLC; ``sign`` +1 forward, -1 backward
    in time. ``events``: codes of :mod:`.events` (terminal). The ``p_*``/``all_*`` arrays are
    the profile built so far (for the crossing event; see ``curves._profile_arrays``).

    Returns:
        status (1 event, 0 reached t_bound, -1 step too small, 2 evaluation budget), the index
        into ``events`` that fired (-1 for none), the step times ts (K+1,), states ys (K+1, 2),
        dense-output coefficients Fs (K, 7, 2) of each step's interpolant on its full length
        hs (K,) (the last step ends early at an event root), and the number of evaluations.
    """
    if y0.shape[0] != 2:
        raise ValueError("y0 must be (s, sd)")
    cdef Py_ssize_t i, n_ev = events.shape[0]
    for i in range(n_ev):
        if events[i] < 0 or events[i] >= N_EVENT_CODES:
            raise ValueError(f"unknown event code {events[i]}")
    cdef Curve cv
    cv.plane = _plane(coef, knots, m, eps, vcoef, mv)
    cv.mode = mode
    cv.sign = sign
    cv.s_start = s_start
    cv.skip = skip
    cv.s_f = s_f
    cv.ahead_of = ahead_of
    cv.profile.n = p_kind.shape[0]
    cv.profile.kind = &p_kind[0]
    cv.profile.lo = &p_lo[0]
    cv.profile.hi = &p_hi[0]
    cv.profile.off = &p_off[0]
    cv.profile.length = &p_len[0]
    cv.profile.bridge = &p_bridge[0, 0]
    cv.profile.ts = &all_ts[0]
    cv.profile.ys = &all_ys[0, 0]
    cv.profile.Fs = &all_Fs[0, 0, 0]
    cv.profile.hs = &all_hs[0]
    cv.profile.reach = reach
    cv.profile.sd_reach = sd_reach
    cdef int[::1] dirs = np.array([DIRECTION[events[i]] for i in range(n_ev)] or [0],
                                  dtype=np.intc)
    cdef PlaneSystem plane_system
    plane_system.cv = &cv
    plane_system.codes = &events[0] if n_ev > 0 else NULL
    cdef int never = 0
    cdef System sy
    sy.n = 2
    sy.rhs = _plane_rhs
    sy.event = _plane_event
    sy.ctx = &plane_system
    sy.n_ev = n_ev
    sy.directions = &dirs[0]
    sy.failed = &never
    cdef Steps st
    cdef Py_ssize_t n_steps = 0
    cdef int fired = -1, status = -2
    cdef long nfev = 0
    try:
        if _steps_init(&st, 2) == 0:
            status = _dop853(&sy, 0.0, &y0[0], t_bound, rtol, atol, max_evaluations, &st,
                             &n_steps, &fired, &nfev)
        if status == -2:
            raise MemoryError("out of memory integrating a phase-plane curve")
        ts, ys, Fs, hs = _steps_arrays(&st, n_steps)
    finally:
        _steps_free(&st)
    return status, fired, ts, ys, Fs, hs, nfev


cdef void _copy(double[::1] out, const double* src, Py_ssize_t n) noexcept:
    cdef Py_ssize_t i
    for i in range(n):
        out[i] = src[i]


# ------------------------------------------------------------------ the MVC and f, g on arrays
cdef double _first_positive_root(double P2, double P1, double P0) noexcept nogil:
    """Smallest x > 0 where P2 x^2 + P1 x + P0 turns negative (inf if never; 0 if P0 < 0)."""
    cdef double scale, disc, sq, qv, x1, x2, out
    if P0 < 0.0:
        return 0.0
    scale = max(fabs(P2) + fabs(P1) + fabs(P0), 1e-300)
    if fabs(P2) > 1e-14 * scale:
        disc = P1 * P1 - 4.0 * P2 * P0
        if disc <= 0.0 and P2 > 0.0:
            return INFINITY  # a double root with P2 > 0 only touches zero
        if disc < 0.0:
            return INFINITY
        sq = sqrt(disc)
        qv = -0.5 * (P1 + (sq if P1 >= 0.0 else -sq))
        x1 = qv / P2
        x2 = P0 / qv if qv != 0.0 else INFINITY
        out = INFINITY
        if x1 > 0.0:
            out = x1
        if x2 > 0.0 and x2 < out:
            out = x2
        return out
    if P1 < 0.0:
        return -P0 / P1
    return INFINITY


cdef double _mvc(const Plane* pl, double s, double sd_cap, double* vals) noexcept nogil:
    """The MVC at s for affine rows: PhasePlane.mvc's closed form, one s (vals: scratch, 6m)."""
    cdef Py_ssize_t k = _interval(pl.knots, pl.nk, s), m = pl.m, w = 6 * pl.m, col, j, kk
    cdef double d = s - pl.knots[k]
    cdef const double* c = pl.coef + k * 4 * w
    cdef double best = INFINITY, aj, bj, ej, cj, beta_j, inv_j, ak, bk, ek, ck, gamma_k, inv_k
    cdef double root, b, e, cc, lo, hi
    for col in range(w):
        vals[col] = _cubic(c, w, col, d)
    for j in range(m):  # lower end of row j
        aj = vals[j]
        if fabs(aj) <= pl.eps:
            continue
        bj = vals[m + j]
        ej = vals[2 * m + j]
        cj = vals[3 * m + j]
        beta_j = vals[4 * m + j] if aj > 0.0 else vals[5 * m + j]
        inv_j = 1.0 / aj
        for kk in range(m):  # upper end of row kk
            ak = vals[kk]
            if fabs(ak) <= pl.eps:
                continue
            bk = vals[m + kk]
            ek = vals[2 * m + kk]
            ck = vals[3 * m + kk]
            gamma_k = vals[5 * m + kk] if ak > 0.0 else vals[4 * m + kk]
            inv_k = 1.0 / ak
            root = _first_positive_root(-bk * inv_k + bj * inv_j, -ek * inv_k + ej * inv_j,
                                        (gamma_k - ck) * inv_k - (beta_j - cj) * inv_j)
            if root < best:
                best = root
    for j in range(m):  # zero-inertia rows: lo <= b sd^2 + e sd + c <= hi
        if fabs(vals[j]) > pl.eps:
            continue
        b = vals[m + j]
        e = vals[2 * m + j]
        cc = vals[3 * m + j]
        lo = vals[4 * m + j]
        hi = vals[5 * m + j]
        best = min(best, _first_positive_root(-b, -e, hi - cc), _first_positive_root(b, e, cc - lo))
    return min(best, sd_cap)


_NO_VCOEF = np.zeros((1, 4, 3))


def mvc_many(const double[:, :, ::1] coef, const double[::1] knots, Py_ssize_t m, double eps,
             const double[:] s, double sd_cap):
    """The MVC at every s (K,)."""
    cdef Plane pl = _plane(coef, knots, m, eps, _NO_VCOEF, 0)
    cdef Py_ssize_t i, n = s.shape[0]
    out = np.empty(n)
    cdef double[::1] o = out
    cdef double* vals = <double*>malloc(max(6 * m, 1) * sizeof(double))
    if vals == NULL:
        raise MemoryError()
    with nogil:
        for i in range(n):
            o[i] = _mvc(&pl, s[i], sd_cap, vals)
    free(vals)
    return out


def limits_many(const double[:, :, ::1] coef, const double[::1] knots, Py_ssize_t m, double eps,
                const double[:] s, const double[:] sd):
    """f, g, z at every (s, sd) (K,)."""
    if sd.shape[0] != s.shape[0]:
        raise ValueError("s and sd must have the same length")
    cdef Plane pl = _plane(coef, knots, m, eps, _NO_VCOEF, 0)
    cdef Py_ssize_t i, n = s.shape[0]
    f = np.empty(n)
    g = np.empty(n)
    z = np.empty(n)
    cdef double[::1] fv = f, gv = g, zv = z
    cdef FGZ r
    with nogil:
        for i in range(n):
            r = _limits(&pl, s[i], sd[i])
            fv[i] = r.f
            gv[i] = r.g
            zv[i] = r.z
    return f, g, z


def curve_lookup(const double[::1] ts, const double[:, ::1] ys, const double[:, :, ::1] Fs,
                 const double[::1] hs, const double[:] s_arr):
    """Curve time tau and speed sd where a compiled curve passes each s (K,)."""
    if ts.shape[0] < 2 or ys.shape[0] != ts.shape[0] or Fs.shape[0] < ts.shape[0] - 1:
        raise ValueError("a curve needs at least one step")
    cdef Py_ssize_t i, n = s_arr.shape[0], n_ts = ts.shape[0]
    tau = np.empty(n)
    sd = np.empty(n)
    cdef double[::1] tv = tau, sv = sd
    with nogil:
        for i in range(n):
            _lookup_one(&ts[0], &ys[0, 0], &Fs[0, 0, 0], &hs[0], n_ts, s_arr[i], &tv[i], &sv[i])
    return tau, sd


def vlc_many(const double[:, :, ::1] vcoef, const double[::1] knots, Py_ssize_t mv,
             const double[:] s):
    """sd_v and p = sd_v sd_v' at every s (K,)."""
    cdef Plane pl
    pl.knots = &knots[0]
    pl.nk = knots.shape[0]
    pl.vcoef = &vcoef[0, 0, 0]
    pl.mv = mv
    pl.coef = NULL
    pl.m = 0
    pl.eps = 0.0
    cdef Py_ssize_t i, n = s.shape[0]
    v = np.empty(n)
    p = np.empty(n)
    cdef double[::1] vv = v, pv = p
    cdef VP r
    with nogil:
        for i in range(n):
            r = _vlc(&pl, s[i])
            vv[i] = r.v
            pv[i] = r.p
    return v, p


def mvc_terms_many(const double[:, :, ::1] coef, const double[::1] knots, Py_ssize_t m,
                   double eps, const double[:] s, double h, double length, double sd_cap):
    """MVC v, its slope (central differences of width 2h, clipped to the path) and alpha =
    (f + g)/2 just below it, at every s (K,): switch_points.mvc_slope_terms in one pass."""
    cdef Plane pl = _plane(coef, knots, m, eps, _NO_VCOEF, 0)
    cdef Py_ssize_t i, n = s.shape[0]
    v = np.empty(n)
    slope = np.empty(n)
    alpha = np.empty(n)
    cdef double[::1] vv = v, sv = slope, av = alpha
    cdef double x, hi, lo
    cdef FGZ r
    cdef double* vals = <double*>malloc(max(6 * m, 1) * sizeof(double))
    if vals == NULL:
        raise MemoryError()
    with nogil:
        for i in range(n):
            x = s[i]
            hi = min(x + h, length)
            lo = max(x - h, 0.0)
            vv[i] = _mvc(&pl, x, sd_cap, vals)
            sv[i] = (_mvc(&pl, hi, sd_cap, vals) - _mvc(&pl, lo, sd_cap, vals)) / (hi - lo)
            r = _limits(&pl, x, vv[i] * (1.0 - 1e-9))
            av[i] = 0.5 * (r.f + r.g)
    free(vals)
    return v, slope, alpha


# ------------------------------------------------------------------ the rows' spline
def gtsv(const double[:] lower, const double[:] diag, const double[:] upper,
         const double[:, :] b):
    """The tridiagonal solve of LAPACK's gtsv (partial pivoting), for b (N, P): the not-a-knot
    spline of the plane's rows. A new (N, P) array."""
    cdef Py_ssize_t n = diag.shape[0], p = b.shape[1], i, j
    if b.shape[0] != n or lower.shape[0] < n - 1 or upper.shape[0] < n - 1:
        raise ValueError("gtsv: lower and upper (N-1,), diag (N,), b (N, P)")
    dl_a = np.array(lower, dtype=float)
    d_a = np.array(diag, dtype=float)
    du_a = np.array(upper, dtype=float)
    du2_a = np.zeros(max(n - 2, 0) + 1)
    x_a = np.array(b, dtype=float)
    cdef double[::1] dl = dl_a, d = d_a, du = du_a, du2 = du2_a
    cdef double[:, ::1] x = x_a
    cdef double fact, temp, top
    with nogil:
        for i in range(n - 1):
            if fabs(d[i]) >= fabs(dl[i]):  # no swap
                fact = dl[i] / d[i] if d[i] != 0.0 else NAN
                d[i + 1] -= fact * du[i]
                for j in range(p):
                    x[i + 1, j] -= fact * x[i, j]
            else:  # swap rows i and i+1
                fact = d[i] / dl[i] if dl[i] != 0.0 else NAN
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
    return x_a


cdef class _Scalar:
    """A Python function of one float, called from :func:`_brentq`; the first exception it
    raises is kept (and the search stopped by a NaN) to be raised again."""
    cdef object fn
    cdef object error

    def __init__(self, fn):
        self.fn = fn
        self.error = None


cdef double _call_scalar(double x, void* ctx) noexcept with gil:
    cdef _Scalar scalar = <_Scalar>ctx
    try:
        return float(scalar.fn(x))
    except BaseException as exc:  # kept, and raised again by brentq
        scalar.error = exc
        return NAN


#: the smallest (and default) relative tolerance of :func:`brentq`, 4 eps (scipy's)
BRENTQ_RTOL = 4.0 * 2.220446049250313e-16


def brentq(f, double xa, double xb, double xtol=2e-12, double rtol=BRENTQ_RTOL, int maxiter=100):
    """A root of ``f`` (a Python function of one float) in [xa, xb] to within xtol + rtol |x|, by
    the compiled Brent's method that also locates the integration events: the algorithm and the
    defaults of ``scipy.optimize.brentq``, step for step.

    Raises:
        ValueError: f(xa) and f(xb) have the same sign, f is NaN somewhere, or a tolerance is
            too small (xtol <= 0, rtol < 4 eps).
        RuntimeError: no convergence in ``maxiter`` iterations.
        Whatever ``f`` raises.
    """
    if xtol <= 0.0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < BRENTQ_RTOL:
        raise ValueError(f"rtol too small ({rtol:g} < {BRENTQ_RTOL:g})")
    cdef _Scalar scalar = _Scalar(f)
    cdef double root = xb
    cdef int status = _brentq(_call_scalar, <void*>scalar, xa, xb, xtol, rtol, maxiter, &root)
    if scalar.error is not None:
        raise scalar.error
    if status == ROOT_NAN:
        raise ValueError(f"The function value at x={root} is NaN; solver cannot continue.")
    if status == ROOT_NO_BRACKET:
        raise ValueError("f(a) and f(b) must have different signs")
    if status == ROOT_MAXITER:
        raise RuntimeError(f"Failed to converge after {maxiter} iterations, value is {root}.")
    return root


def tableau():
    """The DOP853 coefficients the core steps with, as arrays: A (16, 16), B (12,), E3 (13,),
    E5 (13,), D (4, 16) (for a test against scipy's)."""
    return (np.array([[A[i][j] for j in range(N_EXT)] for i in range(N_EXT)]),
            np.array([B[j] for j in range(N_STAGES)]),
            np.array([E3[j] for j in range(N_STAGES + 1)]),
            np.array([E5[j] for j in range(N_STAGES + 1)]),
            np.array([[D[i][j] for j in range(N_EXT)] for i in range(N_DENSE - 3)]))
