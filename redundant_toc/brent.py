"""Brent's method for a minimum of one variable, as scipy's, without importing ``scipy.optimize``.

:func:`fminbound` (a minimum in an interval) finds the closest approach of a task path to a point
(:func:`redundant_toc.obstacles.obstacle.path_distance`). scipy's would bring ``scipy.optimize``
into every solve (0.3 s a process); this is the same algorithm step for step --
``minimize_scalar(method="bounded")`` (``_minimize_scalar_bounded`` in
``scipy/optimize/_optimize.py``, after Forsythe, Malcolm and Moler's FMIN), scipy 1.17,
BSD-3-Clause -- so its results are scipy's (tests compare them). Brent's method for a root is
compiled (:func:`redundant_toc.timing.compiled.brentq`): the one that also locates the events of
the phase-plane curves.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: scipy's smallest (and default) relative tolerance of brentq, 4 eps
RTOL = 4 * 2.220446049250313e-16


def fminbound(func: Callable[[float], float], x1: float, x2: float, xatol: float = 1e-5,
              maxiter: int = 500) -> tuple[float, float]:
    """The minimum of func over [x1, x2] as ``scipy.optimize.minimize_scalar(func, bounds=(x1,
    x2), method="bounded", options={"xatol": xatol, "maxiter": maxiter})`` finds it: golden
    sections and parabolic steps.

    Returns:
        (x, func(x)) at the minimum found (after ``maxiter`` evaluations, the best so far).

    Raises:
        ValueError: bounds not finite, or x1 > x2.
    """
    x1, x2 = float(x1), float(x2)
    if not (math.isfinite(x1) and math.isfinite(x2)):
        raise ValueError("Optimization bounds must be finite scalars.")
    if x1 > x2:
        raise ValueError("The lower bound exceeds the upper bound.")
    sqrt_eps = math.sqrt(2.2e-16)
    golden_mean = 0.5 * (3.0 - math.sqrt(5.0))
    a, b = x1, x2
    fulc = a + golden_mean * (b - a)
    nfc, xf = fulc, fulc
    rat = e = 0.0
    x = xf
    fx = func(x)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:  # try a parabola through the three best points
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    rat = tol1 * (_sign(xm - xf) + ((xm - xf) == 0))
            else:
                golden = True
        if golden:  # a golden-section step
            e = (a - xf) if xf >= xm else (b - xf)
            rat = golden_mean * e
        x = xf + (_sign(rat) + (rat == 0)) * _maximum(abs(rat), tol1)
        fu = func(x)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            break
    return xf, fx


def _sign(v: float) -> float:
    """numpy's sign: -1, 0, 1 (NaN for NaN)."""
    if math.isnan(v):
        return v
    return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)


def _maximum(u: float, v: float) -> float:
    """numpy's maximum: NaN if either is NaN."""
    if math.isnan(u) or math.isnan(v):
        return math.nan
    return max(u, v)
