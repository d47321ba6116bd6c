"""One adaptive ODE integration with an evaluation budget, for every integrator call in the package.

The joint-path resolutions and the phase-plane curves both integrate with DOP853 and dense output,
with terminal events; a stiff problem (a huge velocity coefficient, a nearly singular path) would
make the step size collapse and the integration crawl for hours. :func:`integrate_budgeted` stops
it after ``max_evaluations`` right-hand-side calls by raising :class:`BudgetExceeded`, which the
caller turns into the package's error with its own context.

The integrator is scipy's ``solve_ivp(method="DOP853", dense_output=True, events=...)``, rewritten
here operation for operation (scipy 1.17, ``scipy/integrate/_ivp/{ivp,rk,common,base}.py`` and
BSD-3-Clause): the same tableau
(:mod:`redundant_toc.dop853_coefficients`), initial step, error norm, step-size control, 7th-order
dense output and event location by Brent's method on the step's interpolant
(:func:`redundant_toc.timing.compiled.brentq`, scipy's method, compiled), with the same numpy
calls in the same order, so its results equal solve_ivp's (tests compare them) -- without
importing ``scipy.integrate``, about 0.3 s of every process. Only what the package uses is kept:
real y, no ``t_eval``, no ``max_step`` or ``first_step``, no ``args``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from . import dop853_coefficients as _dc
from .timing.compiled import brentq

EPS = float(np.finfo(float).eps)

# the DOP853 tableau, sliced as scipy's DOP853 class slices it
N_STAGES = _dc.N_STAGES
A = _dc.A[:N_STAGES, :N_STAGES]
B = _dc.B
C = _dc.C[:N_STAGES]
E3 = _dc.E3
E5 = _dc.E5
D = _dc.D
A_EXTRA = _dc.A[N_STAGES + 1:]
C_EXTRA = _dc.C[N_STAGES + 1:]

SAFETY = 0.9  # step-size control, as scipy's rk.py
MIN_FACTOR = 0.2
MAX_FACTOR = 10
ERROR_ESTIMATOR_ORDER = 7
ERROR_EXPONENT = -1 / (ERROR_ESTIMATOR_ORDER + 1)

TOO_SMALL_STEP = "Required step size is less than spacing between numbers."
MESSAGES = {0: "The solver successfully reached the end of the integration interval.",
            1: "A termination event occurred."}


class BudgetExceeded(Exception):
    """The integration needed more than its budget of evaluations.

    Attributes:
        t: the independent variable where it gave up.
        y: the state there.
    """

    def __init__(self, t: float, y: np.ndarray) -> None:
        super().__init__(t, y)
        self.t = float(t)
        self.y = np.array(y, dtype=float)


# ------------------------------------------------------------------ dense output
class StepInterpolant:
    """DOP853's 7th-order interpolant of one step [t_old, t] (scipy's ``Dop853DenseOutput``).

    Args:
        t_old, t: the step's ends.   y_old: (n,) the state at t_old.
        F: (7, n) the interpolant's coefficients.
    """

    def __init__(self, t_old, t, y_old: np.ndarray, F: np.ndarray) -> None:
        self.t_old = t_old
        self.t = t
        self.t_min = min(t, t_old)
        self.t_max = max(t, t_old)
        self.h = t - t_old
        self.F = F
        self.y_old = y_old

    def __call__(self, t) -> np.ndarray:
        """y at t: (n,) for a float, (n, M) for t (M,)."""
        t = np.asarray(t)
        if t.ndim > 1:
            raise ValueError("`t` must be a float or a 1-D array.")
        x = (t - self.t_old) / self.h
        if t.ndim == 0:
            y = np.zeros_like(self.y_old)
        else:
            x = x[:, None]
            y = np.zeros((len(x), len(self.y_old)), dtype=self.y_old.dtype)
        for i, f in enumerate(reversed(self.F)):
            y += f
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += self.y_old
        return y.T


class ConstantInterpolant:
    """The state of a step of zero length (scipy's ``ConstantDenseOutput``)."""

    def __init__(self, t_old, t, value: np.ndarray) -> None:
        self.t_old = t_old
        self.t = t
        self.t_min = min(t, t_old)
        self.t_max = max(t, t_old)
        self.value = value

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t)
        if t.ndim > 1:
            raise ValueError("`t` must be a float or a 1-D array.")
        if t.ndim == 0:
            return self.value
        ret = np.empty((self.value.shape[0], t.shape[0]))
        ret[:] = self.value[:, None]
        return ret


class DenseSolution:
    """The whole integration's dense output: the step interpolants joined (scipy's
    ``OdeSolution``, for increasing t).

    Between step times a t belongs to the step that holds it; at a step time, to the earlier
    step; before the start or beyond the end the first or last step's polynomial is extended.

    Args:
        ts: (K+1,) the step times, increasing.
        interpolants: the K steps' interpolants (:class:`StepInterpolant`).

    Attributes:
        ts: the step times.   interpolants: the steps' interpolants.
        t_min, t_max: the ends.
    """

    def __init__(self, ts, interpolants) -> None:
        ts = np.asarray(ts)
        d = np.diff(ts)
        if not ((ts.size == 2 and ts[0] == ts[-1]) or np.all(d > 0)):
            raise ValueError("`ts` must be strictly increasing.")
        self.n_segments = len(interpolants)
        if ts.shape != (self.n_segments + 1,):
            raise ValueError("Numbers of time stamps and interpolants don't match.")
        self.ts = ts
        self.interpolants = interpolants
        self.t_min = ts[0]
        self.t_max = ts[-1]
        # t_old (K,), h (K,), y_old (K, n), F (K, 7, n) of the steps' interpolants
        self._tables: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | Literal[False] | None = None

    def _segments(self, t: np.ndarray) -> np.ndarray:
        segments = np.searchsorted(self.ts, t, side="left") - 1
        return np.clip(segments, 0, self.n_segments - 1)

    def __call__(self, t) -> np.ndarray:
        """y at t: (n,) for a float, (n, M) for t (M,).

        Each value is computed exactly as its step's interpolant computes it (the same
        elementwise operations), for all t at once.
        """
        t = np.asarray(t)
        if t.ndim == 0:
            return self.interpolants[int(self._segments(t))](t)
        if t.ndim > 1:
            raise ValueError("`t` must be a float or a 1-D array.")
        if self._tables is None:
            self._tables = self._stack()
        k = self._segments(t)
        if self._tables is False:  # a zero-length (constant) step: each step's own interpolant
            y = np.empty((len(self.interpolants[0](self.t_min)), t.shape[0]))
            for segment in np.unique(k):
                y[:, k == segment] = self.interpolants[segment](t[k == segment])
            return y
        t_old, h, y_old, F = self._tables
        x = ((t - t_old[k]) / h[k])[:, None]
        y = np.zeros((t.shape[0], y_old.shape[1]))
        Fk = F[k]  # (M, 7, n)
        for i in range(F.shape[1]):
            y += Fk[:, F.shape[1] - 1 - i]
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += y_old[k]
        return y.T

    def _stack(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | Literal[False]:
        """The step interpolants' data as arrays (False when one is a constant step)."""
        if not all(isinstance(p, StepInterpolant) for p in self.interpolants):
            return False
        return (np.array([p.t_old for p in self.interpolants], dtype=float),
                np.array([p.h for p in self.interpolants], dtype=float),
                np.array([p.y_old for p in self.interpolants]),
                np.array([p.F for p in self.interpolants]))


@dataclass(frozen=True)
class IntegrationResult:
    """What an integration returns (the fields of scipy's ``OdeResult`` that the package reads).

    Attributes:
        t: (K+1,) step times.   y: (n, K+1) states there.
        sol: the dense output (:class:`DenseSolution`).
        t_events: per event, the times it fired, (E_i,) each.
        y_events: per event, the states there, (E_i, n) each.
        nfev: right-hand-side evaluations.
        status: 0 reached the end, 1 a terminal event, -1 the step size collapsed.
        message: the reason, in words.
    """

    t: np.ndarray
    y: np.ndarray
    sol: DenseSolution | None
    t_events: list
    y_events: list
    nfev: int
    status: int
    message: str

    @property
    def success(self) -> bool:
        return self.status >= 0


# ------------------------------------------------------------------ the integrator
def _norm(x: np.ndarray) -> float:
    """RMS norm."""
    return np.linalg.norm(x) / x.size ** 0.5


def _select_initial_step(fun, t0, y0, t_bound, f0, direction, rtol, atol):
    """scipy's ``select_initial_step`` (Hairer, Norsett, Wanner, II.4), max_step = inf."""
    if y0.size == 0:
        return np.inf
    interval_length = abs(t_bound - t0)
    if interval_length == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = _norm(y0 / scale)
    d1 = _norm(f0 / scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval_length)
    y1 = y0 + h0 * direction * f0
    f1 = fun(t0 + h0 * direction, y1)
    d2 = _norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (ERROR_ESTIMATOR_ORDER + 1))
    return min(100 * h0, h1, interval_length, np.inf)


class _Dop853:
    """scipy's DOP853 stepper (``RungeKutta`` / ``OdeSolver``), real y, no max_step."""

    def __init__(self, fun, t0: float, y0, t_bound: float, rtol, atol) -> None:
        y0 = np.asarray(y0)
        y0 = y0.astype(float, copy=False)
        if y0.ndim != 1:
            raise ValueError("`y0` must be 1-dimensional.")
        if not np.isfinite(y0).all():
            raise ValueError("All components of the initial state `y0` must be finite.")
        self.nfev = 0

        def counted(t, y):
            self.nfev += 1
            return np.asarray(fun(t, y), dtype=float)

        self.fun = counted
        self.t_old: float | None = None
        self.t = t0
        self.y = y0
        self.t_bound = t_bound
        self.direction = np.sign(t_bound - t0) if t_bound != t0 else 1
        self.n = self.y.size
        self.status = "running"
        self.y_old: np.ndarray | None = None
        if np.any(rtol < 100 * EPS):
            warnings.warn("At least one element of `rtol` is too small. "
                          f"Setting `rtol = np.maximum(rtol, {100 * EPS})`.", stacklevel=4)
            rtol = np.maximum(rtol, 100 * EPS)
        atol = np.asarray(atol)
        if atol.ndim > 0 and atol.shape != (self.n,):
            raise ValueError("`atol` has wrong shape.")
        if np.any(atol < 0):
            raise ValueError("`atol` must be positive.")
        self.rtol, self.atol = rtol, atol
        self.f = self.fun(self.t, self.y)
        self.h_abs = _select_initial_step(self.fun, self.t, self.y, t_bound, self.f,
                                          self.direction, self.rtol, self.atol)
        self.K_extended = np.empty((_dc.N_STAGES_EXTENDED, self.n), dtype=self.y.dtype)
        self.K = self.K_extended[:N_STAGES + 1]
        self.h_previous = None

    def step(self) -> str | None:
        """One step (``OdeSolver.step``); the failure message, or None."""
        if self.n == 0 or self.t == self.t_bound:
            self.t_old = self.t
            self.t = self.t_bound
            message = None
            self.status = "finished"
        else:
            t = self.t
            success, message = self._step_impl()
            if not success:
                self.status = "failed"
            else:
                self.t_old = t
                if self.direction * (self.t - self.t_bound) >= 0:
                    self.status = "finished"
        return message

    def _rk_step(self, t, y, f, h):
        K = self.K
        K[0] = f
        for s, (a, c) in enumerate(zip(A[1:], C[1:]), start=1):
            dy = np.dot(K[:s].T, a[:s]) * h
            K[s] = self.fun(t + c * h, y + dy)
        y_new = y + h * np.dot(K[:-1].T, B)
        f_new = self.fun(t + h, y_new)
        K[-1] = f_new
        return y_new, f_new

    def _estimate_error_norm(self, K, h, scale) -> float:
        err5 = np.dot(K.T, E5) / scale
        err3 = np.dot(K.T, E3) / scale
        err5_norm_2 = np.linalg.norm(err5) ** 2
        err3_norm_2 = np.linalg.norm(err3) ** 2
        if err5_norm_2 == 0 and err3_norm_2 == 0:
            return 0.0
        denom = err5_norm_2 + 0.01 * err3_norm_2
        return np.abs(h) * err5_norm_2 / np.sqrt(denom * len(scale))

    def _step_impl(self):
        t = self.t
        y = self.y
        rtol = self.rtol
        atol = self.atol
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        if self.h_abs < min_step:
            h_abs = min_step
        else:
            h_abs = self.h_abs
        step_accepted = False
        step_rejected = False
        while not step_accepted:
            if h_abs < min_step:
                return False, TOO_SMALL_STEP
            h = h_abs * self.direction
            t_new = t + h
            if self.direction * (t_new - self.t_bound) > 0:
                t_new = self.t_bound
            h = t_new - t
            h_abs = np.abs(h)
            y_new, f_new = self._rk_step(t, y, self.f, h)
            scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            error_norm = self._estimate_error_norm(self.K, h, scale)
            if error_norm < 1:
                if error_norm == 0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                if step_rejected:
                    factor = min(1, factor)
                h_abs *= factor
                step_accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** ERROR_EXPONENT)
                step_rejected = True
        self.h_previous = h
        self.y_old = y
        self.t = t_new
        self.y = y_new
        self.h_abs = h_abs
        self.f = f_new
        return True, None

    def dense_output(self):
        """The interpolant of the last step (``OdeSolver.dense_output``)."""
        if self.n == 0 or self.t == self.t_old:
            return ConstantInterpolant(self.t_old, self.t, self.y)
        K = self.K_extended
        h = self.h_previous
        for s, (a, c) in enumerate(zip(A_EXTRA, C_EXTRA), start=N_STAGES + 1):
            dy = np.dot(K[:s].T, a[:s]) * h
            K[s] = self.fun(self.t_old + c * h, self.y_old + dy)
        F = np.empty((_dc.INTERPOLATOR_POWER, self.n), dtype=self.y_old.dtype)
        f_old = K[0]
        delta_y = self.y - self.y_old
        F[0] = delta_y
        F[1] = h * f_old - delta_y
        F[2] = 2 * delta_y - h * (self.f + f_old)
        F[3:] = h * np.dot(D, K)
        return StepInterpolant(self.t_old, self.t, self.y_old, F)


def _event_attributes(events):
    """scipy's ``prepare_events``: the allowed count and direction of each event."""
    max_events = np.empty(len(events))
    direction = np.empty(len(events))
    for i, event in enumerate(events):
        terminal = getattr(event, "terminal", None)
        direction[i] = getattr(event, "direction", 0)
        if terminal is None or terminal == 0:
            max_events[i] = np.inf
        elif int(terminal) == terminal and terminal > 0:
            max_events[i] = terminal
        else:
            raise ValueError("The `terminal` attribute of each event must be a boolean or "
                             "positive integer.")
    return max_events, direction


def _active_events(g, g_new, direction) -> np.ndarray:
    """scipy's ``find_active_events``: the events whose sign changed in the step."""
    g, g_new = np.asarray(g), np.asarray(g_new)
    up = (g <= 0) & (g_new >= 0)
    down = (g >= 0) & (g_new <= 0)
    either = up | down
    mask = up & (direction > 0) | down & (direction < 0) | either & (direction == 0)
    return np.nonzero(mask)[0]


def _handle_events(sol, events, active_events, event_count, max_events, t_old, t):
    """scipy's ``handle_events``: the roots of the active events, and whether to stop."""
    roots = [brentq(lambda tt, event=events[i]: event(tt, sol(tt)), t_old, t,
                    xtol=4 * EPS, rtol=4 * EPS)
             for i in active_events]
    roots = np.asarray(roots)
    if np.any(event_count[active_events] >= max_events[active_events]):
        if t > t_old:
            order = np.argsort(roots)
        else:
            order = np.argsort(-roots)
        active_events = active_events[order]
        roots = roots[order]
        t = np.nonzero(event_count[active_events] >= max_events[active_events])[0][0]
        active_events = active_events[:t + 1]
        roots = roots[:t + 1]
        terminate = True
    else:
        terminate = False
    return active_events, roots, terminate


def solve_dop853(fun: Callable, t_span, y0, rtol: float, atol: float,
                 events: Sequence[Callable] = ()) -> IntegrationResult:
    """``solve_ivp(fun, t_span, y0, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
    events=events)``, with the same results.

    Args:
        fun: ``fun(t, y) -> dy/dt``, y (n,).
        t_span: (t0, tf), tf >= t0.
        y0: (n,) initial state.
        rtol, atol: tolerances (``atol`` a float or (n,)).
        events: functions ``event(t, y)`` with optional ``terminal`` and ``direction``
            attributes, as solve_ivp's.

    Raises:
        ValueError: tf < t0, a bad y0 or tolerance, or an event function that is NaN or has
            the same sign at both ends of a step where it was found to change sign.
    """
    t0, tf = map(float, t_span)
    if tf < t0:
        raise ValueError("integration backwards in t is not supported; give t_span with tf >= t0")
    solver = _Dop853(fun, t0, y0, tf, rtol, atol)
    ts: Any = [t0]  # the step times (a list, then its array)
    ys = [y0]
    interpolants = []
    events = list(events)
    max_events, event_dir = _event_attributes(events)
    event_count = np.zeros(len(events))
    g = [event(t0, y0) for event in events]
    t_events: list[list[float]] = [[] for _ in range(len(events))]
    y_events: list[list[np.ndarray]] = [[] for _ in range(len(events))]
    status = None
    message = None
    while status is None:
        message = solver.step()
        if solver.status == "finished":
            status = 0
        elif solver.status == "failed":
            status = -1
            break
        t_old = solver.t_old
        t = solver.t
        y = solver.y
        sol = solver.dense_output()
        interpolants.append(sol)
        if events:
            g_new = [event(t, y) for event in events]
            active_events = _active_events(g, g_new, event_dir)
            if active_events.size > 0:
                event_count[active_events] += 1
                root_indices, roots, terminate = _handle_events(
                    sol, events, active_events, event_count, max_events, t_old, t)
                for e, te in zip(root_indices, roots):
                    t_events[e].append(te)
                    y_events[e].append(sol(te))
                if terminate:
                    status = 1
                    t = roots[-1]
                    y = sol(t)
            g = g_new
        if not (len(ts) > 1 and ts[-1] == t):
            ts.append(t)
            ys.append(y)
        elif interpolants:
            interpolants.pop()
    message = MESSAGES.get(status, message)
    ts = np.array(ts)
    return IntegrationResult(
        t=ts, y=np.vstack(ys).T, sol=DenseSolution(ts, interpolants),
        t_events=[np.asarray(te) for te in t_events],
        y_events=[np.asarray(ye) for ye in y_events],
        # status is 0, 1 or -1 here: MESSAGES has each
        nfev=solver.nfev, status=status, message=message,  # type: ignore[arg-type]
    )


def integrate_budgeted(
    fun: Callable,
    t_span: tuple[float, float],
    y0,
    rtol: float,
    atol: float,
    events: Sequence[Callable] = (),
    max_evaluations: int = 100_000,
) -> IntegrationResult:
    """:func:`solve_dop853` (solve_ivp's DOP853 with dense output and events) on a budget.

    Raises:
        BudgetExceeded: after ``max_evaluations`` calls of ``fun``.
    """
    calls = [0]

    def counted(t, y):
        calls[0] += 1
        if calls[0] > max_evaluations:
            raise BudgetExceeded(t, y)
        return fun(t, y)

    return solve_dop853(counted, t_span, y0, rtol, atol, events)
