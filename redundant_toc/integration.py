"""One adaptive ODE integration with an evaluation budget, for every integrator call in the package.

The joint-path resolutions and the phase-plane curves both integrate with DOP853 and dense output,
with terminal events; a stiff problem (a huge velocity coefficient, a nearly singular path) would
make the step size collapse and the integration crawl for hours. :func:`integrate_budgeted` stops
it after ``max_evaluations`` right-hand-side calls by raising :class:`BudgetExceeded`, which the
caller turns into the package's error with its own context.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp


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


def integrate_budgeted(
    fun: Callable,
    t_span: tuple[float, float],
    y0,
    rtol: float,
    atol: float,
    events: Sequence[Callable] = (),
    max_evaluations: int = 100_000,
):
    """``solve_ivp(fun, t_span, y0, method="DOP853", dense_output=True, events=...)`` on a budget.

    Raises:
        BudgetExceeded: after ``max_evaluations`` calls of ``fun``.
    """
    calls = [0]

    def counted(t, y):
        calls[0] += 1
        if calls[0] > max_evaluations:
            raise BudgetExceeded(t, y)
        return fun(t, y)

    return solve_ivp(
        counted,
        t_span,
        y0,
        method="DOP853",
        rtol=rtol,
        atol=atol,
        dense_output=True,
        events=list(events),
    )
