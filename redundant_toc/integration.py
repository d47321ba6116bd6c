"""One adaptive ODE integration with an evaluation budget, for every integrator call in the package.

The joint-path resolutions and the phase-plane curves both integrate with DOP853 and dense output,
with terminal events; a stiff problem (a huge velocity coefficient, a nearly singular path) would
make the step size collapse and the integration crawl for hours. :func:`integrate_budgeted` stops
it after ``max_evaluations`` right-hand-side calls by raising :class:`BudgetExceeded`, which the
caller turns into the package's error with its own context.

The integrator is the compiled core's (:func:`redundant_toc._core.dop853`): scipy's
``solve_ivp(method="DOP853", dense_output=True, events=...)`` -- its tableau
(:mod:`redundant_toc.dop853_coefficients`), initial step, error norm, step-size control, 7th-order
dense output and event location by Brent's method on the step's interpolant -- in one compiled
loop that integrates the phase-plane curves too (there with a compiled right-hand side and
events; here calling the Python functions back). Only what the package uses is kept: real y,
forward in t, terminal events, no ``t_eval``, ``max_step``, ``first_step`` or ``args``; and no
``scipy.integrate`` import, about 0.3 s of every process.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ._core import dop853

#: scipy's messages for the integration's status
MESSAGES = {0: "The solver successfully reached the end of the integration interval.",
            1: "A termination event occurred.",
            -1: "Required step size is less than spacing between numbers."}

#: no budget: more evaluations than any integration makes
UNLIMITED = 2**62


class BudgetExceeded(Exception):
    """The integration needed more than its budget of evaluations.

    Attributes:
        t: the independent variable where it gave up (the last accepted step).
        y: the state there.
    """

    def __init__(self, t: float, y: np.ndarray) -> None:
        super().__init__(t, y)
        self.t = float(t)
        self.y = np.array(y, dtype=float)


class DenseSolution:
    """The dense output of an integration, callable like scipy's ``OdeSolution``: each step's
    7th-order DOP853 interpolant (scipy's ``Dop853DenseOutput``).

    Between step times a t belongs to the step that holds it; at a step time, to the earlier
    step; before the start or beyond the end the first or last step's polynomial is extended.

    Args:
        ts: (K+1,) the step times, increasing.
        ys: (K+1, n) the states there.
        Fs: (K, 7, n) each step's interpolant coefficients, on its full length
        hs: (K,) (a last step cut short by an event root keeps its full length).
    """

    def __init__(self, ts: np.ndarray, ys: np.ndarray, Fs: np.ndarray, hs: np.ndarray) -> None:
        self.ts, self.ys, self.Fs, self.hs = ts, ys, Fs, hs
        self.t_min = float(ts[0])
        self.t_max = float(ts[-1])

    @classmethod
    def joined(cls, pieces: Sequence[DenseSolution]) -> DenseSolution:
        """The dense outputs of consecutive integrations, each starting where the last ended,
        as one."""
        return cls(np.concatenate([pieces[0].ts] + [p.ts[1:] for p in pieces[1:]]),
                   np.concatenate([pieces[0].ys] + [p.ys[1:] for p in pieces[1:]]),
                   np.concatenate([p.Fs for p in pieces]),
                   np.concatenate([p.hs for p in pieces]))

    def __call__(self, t: npt.ArrayLike) -> np.ndarray:
        """y at t: (n,) for a float, (n, M) for t (M,)."""
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim > 1:
            raise ValueError("`t` must be a float or a 1-D array.")
        k = np.clip(np.searchsorted(self.ts, t, side="left") - 1, 0, self.hs.shape[0] - 1)
        x = ((t - self.ts[k]) / self.hs[k])[:, None]
        F = self.Fs[k]  # (M, 7, n)
        y = np.zeros((t.shape[0], F.shape[2]))
        for i in range(F.shape[1]):
            y += F[:, F.shape[1] - 1 - i]
            y *= x if i % 2 == 0 else (1.0 - x)
        y += self.ys[k]
        out: np.ndarray = y[0] if scalar else y.T
        return out


@dataclass(frozen=True)
class IntegrationResult:
    """What an integration returns (the fields of scipy's ``OdeResult`` that the package reads).

    Attributes:
        t: (K+1,) step times.   y: (n, K+1) states there.
        sol: the dense output (:class:`DenseSolution`).
        t_events: per event, the times it fired, (0,) or (1,) each (the events are terminal).
        y_events: per event, the states there, (0, n) or (1, n) each.
        nfev: right-hand-side evaluations.
        status: 0 reached the end, 1 a terminal event, -1 the step size collapsed.
        message: the reason, in words.
    """

    t: np.ndarray
    y: np.ndarray
    sol: DenseSolution
    t_events: list[np.ndarray]
    y_events: list[np.ndarray]
    nfev: int
    status: int
    message: str

    @property
    def success(self) -> bool:
        return self.status >= 0


def integrate_budgeted(
    fun: Callable,
    t_span: tuple[float, float],
    y0: npt.ArrayLike,
    rtol: float,
    atol: float,
    events: Sequence[Callable] = (),
    max_evaluations: int = UNLIMITED,
) -> IntegrationResult:
    """``solve_ivp(fun, t_span, y0, method="DOP853", rtol=rtol, atol=atol, dense_output=True,
    events=events)`` on a budget of ``max_evaluations`` calls of ``fun``.

    Args:
        fun: ``fun(t, y) -> dy/dt``, y (n,).
        t_span: (t0, tf), tf >= t0.
        y0: (n,) initial state, finite.
        rtol, atol: tolerances (rtol at least 100 eps).
        events: functions ``event(t, y)`` with ``terminal = True`` and an optional ``direction``
            attribute, as solve_ivp's.

    Raises:
        BudgetExceeded: after ``max_evaluations`` calls of ``fun``.
        ValueError: tf < t0, a y0 that is not finite, a tolerance out of range, or an event
            that is not terminal.
        Whatever ``fun`` or an event raises.
    """
    t0, tf = map(float, t_span)
    if tf < t0:
        raise ValueError("integration backwards in t is not supported; give t_span with tf >= t0")
    y_start = np.asarray(y0, dtype=float).reshape(-1)
    if not np.isfinite(y_start).all():
        raise ValueError("All components of the initial state `y0` must be finite.")
    if not rtol >= 100 * np.finfo(float).eps or not atol >= 0.0:
        raise ValueError(f"rtol must be at least 100 eps and atol >= 0; got {rtol}, {atol}")
    events = list(events)
    if not all(getattr(event, "terminal", False) is True for event in events):
        raise ValueError("every event must be terminal (event.terminal = True)")
    status, fired, ts, ys, Fs, hs, nfev = dop853(fun, t0, y_start, tf, rtol, atol, events,
                                                 max_evaluations)
    if status == 2:
        raise BudgetExceeded(ts[-1], ys[-1])
    if status == 0 and hs.shape[0] == 0:  # nothing to step (t0 == tf): a constant
        ts, ys = np.array([t0, ts[-1]]), np.vstack((ys[-1], ys[-1]))
        Fs, hs = np.zeros((1, 7, y_start.shape[0])), np.ones(1)
    t_events = [np.array([ts[-1]]) if i == fired else np.empty(0) for i in range(len(events))]
    y_events = [ys[-1:].copy() if i == fired else np.empty((0, y_start.shape[0]))
                for i in range(len(events))]
    return IntegrationResult(t=ts, y=ys.T, sol=DenseSolution(ts, ys, Fs, hs), t_events=t_events,
                             y_events=y_events, nfev=int(nfev), status=int(status),
                             message=MESSAGES[int(status)])
