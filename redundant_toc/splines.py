r"""Not-a-knot cubic splines and piecewise polynomials, numpy only.

The package interpolates with one kind of spline: the not-a-knot cubic through samples y(x) --
the joint-waypoint paths (the spline of toppra's ``SplineInterpolator``), the phase-plane rows
between grid points, the callable torque bounds' q(s). This module builds it as scipy's
``CubicSpline(x, y, bc_type="not-a-knot", axis=0)`` does and evaluates it as scipy's ``PPoly``
does, in the same floating-point operations, so a path is the same spline as toppra's to the last
bit (tests compare with scipy on random data), without importing ``scipy.interpolate`` (about
0.3 s a process).

The construction, as scipy's: the slopes s_k = y'(x_k) solve the tridiagonal system of C2
continuity at the interior knots,

.. math::
    \Delta_k s_{k-1} + 2 (\Delta_{k-1} + \Delta_k) s_k + \Delta_{k-1} s_{k+1}
    = 3 (\Delta_k m_{k-1} + \Delta_{k-1} m_k),

(Delta_k = x_{k+1} - x_k, m_k the chord slope of interval k), closed by not-a-knot rows (y'''
continuous at x_1 and x_{N-2}), solved by Gaussian elimination with partial pivoting as LAPACK's
``gtsv`` does it (:func:`redundant_toc._core.gtsv`, compiled: LAPACK's results to the last bit,
tested against ``scipy.linalg.lapack.dgtsv``). Special cases, as scipy's: with N = 2 both
end slopes are the chord slope (the straight line); with N = 3 the not-a-knot rows coincide and
the spline is the parabola through the three points. Each interval is then the cubic Hermite
polynomial of its end values and slopes.

Layout, as scipy's ``PPoly``: ``c`` (k, N-1, ...) holds interval j's polynomial
sum_m c[m, j] (x - x_j)^(k-1-m); outside [x_0, x_{N-1}] the end polynomials are extended.
"""

from __future__ import annotations

import numpy as np

from ._core import gtsv


class PiecewisePolynomial:
    r"""A piecewise polynomial p(x) = sum_m c[m, j] (x - x_j)^(k-1-m) on [x_j, x_{j+1}].

    Args:
        c: (k, N-1, ...) coefficients, highest power first (scipy ``PPoly`` layout).
        x: (N,) strictly increasing breakpoints.

    Attributes:
        c: the coefficients.   x: the breakpoints.
    """

    def __init__(self, c, x) -> None:
        self.c = np.asarray(c, dtype=float)
        self.x = np.asarray(x, dtype=float)
        if self.x.ndim != 1 or self.x.shape[0] < 2 or self.c.ndim < 2 or (
                self.c.shape[1] != self.x.shape[0] - 1):
            raise ValueError(f"coefficients {self.c.shape} do not match {self.x.shape} breakpoints")

    def __call__(self, x, nu: int = 0) -> np.ndarray:
        """p (nu = 0) or its nu-th derivative at x: shape x.shape + c.shape[2:].

        The interval of x is the j with x_j <= x < x_{j+1} (the last one at and beyond the end,
        the first one before the start); the powers are summed in ascending order, as scipy's.
        """
        if nu < 0:
            raise ValueError(f"derivative order must be >= 0; got {nu}")
        x = np.asarray(x, dtype=float)
        k = self.c.shape[0]
        flat = x.reshape(-1)
        j = np.searchsorted(self.x, flat, side="right") - 1
        np.clip(j, 0, self.x.shape[0] - 2, out=j)
        d = flat - self.x[j]
        d = d.reshape(d.shape + (1,) * (self.c.ndim - 2))
        out = np.zeros((flat.shape[0],) + self.c.shape[2:])
        with np.errstate(all="ignore"):  # as scipy's compiled evaluation: inf/nan, no warning
            z = None
            for power in range(nu, k):
                factor = 1.0
                for m in range(power, power - nu, -1):
                    factor *= m
                term = self.c[k - power - 1, j]
                if z is not None:
                    term = term * z
                out += term * factor if nu else term
                if power < k - 1:
                    z = d if z is None else z * d
        return out.reshape(x.shape + self.c.shape[2:])

    def derivative(self, nu: int = 1) -> PiecewisePolynomial:
        """The nu-th derivative, a piecewise polynomial of degree k-1-nu (zero when nu >= k)."""
        if nu < 0:
            raise ValueError(f"derivative order must be >= 0; got {nu}")
        if nu == 0:
            return PiecewisePolynomial(self.c.copy(), self.x)
        c = self.c[:-nu].copy()
        if c.shape[0] == 0:
            return PiecewisePolynomial(np.zeros((1,) + self.c.shape[1:]), self.x)
        # power p + nu becomes power p, times (p + 1) (p + 2) ... (p + nu) (scipy's poch)
        factor = np.ones(c.shape[0])
        for i, m in enumerate(range(c.shape[0], 0, -1)):
            for r in range(nu):
                factor[i] *= m + r
        c *= factor.reshape((-1,) + (1,) * (c.ndim - 1))
        return PiecewisePolynomial(c, self.x)


def cubic_spline(x, y) -> PiecewisePolynomial:
    """The not-a-knot cubic spline through y (N, ...) at x (N,), along axis 0.

    Args:
        x: (N,) strictly increasing, finite.
        y: (N, ...) finite samples.

    Raises:
        ValueError: x not 1-D, fewer than 2 points, lengths that differ, non-finite x or y, or x
            not strictly increasing (scipy's checks).
    """
    x = np.asarray(x, dtype=float)
    return PiecewisePolynomial(not_a_knot_coefficients(x, y), x)


def not_a_knot_coefficients(x, y) -> np.ndarray:
    """The (4, N-1, ...) coefficients of :func:`cubic_spline` (scipy ``PPoly`` layout)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1:
        raise ValueError("`x` must be 1-dimensional.")
    if x.shape[0] < 2:
        raise ValueError("`x` must contain at least 2 elements.")
    if y.ndim == 0 or x.shape[0] != y.shape[0]:
        raise ValueError("The length of `y` along `axis`=0 doesn't match the length of `x`")
    if not np.all(np.isfinite(x)):
        raise ValueError("`x` must contain only finite values.")
    if not np.all(np.isfinite(y)):
        raise ValueError("`y` must contain only finite values.")
    dx = np.diff(x)
    if np.any(dx <= 0):
        raise ValueError("`x` must be strictly increasing sequence.")
    trailing = y.shape[1:]
    y2 = y.reshape(y.shape[0], -1)
    n = x.shape[0]
    dxr = dx[:, None]
    slope = np.diff(y2, axis=0) / dxr
    if y2.size == 0:
        s = np.zeros_like(y2)
    elif n == 2:  # the chord slope at both ends: the straight line
        s = np.vstack((slope[0], slope[0]))
    elif n == 3:  # the two not-a-knot rows coincide: the parabola through the three points
        A = np.array([[1.0, 1.0, 0.0],
                      [dx[1], 2.0 * (dx[0] + dx[1]), dx[0]],
                      [0.0, 1.0, 1.0]])
        b = np.empty((3, y2.shape[1]))
        b[0] = 2.0 * slope[0]
        b[1] = 3.0 * (dxr[0] * slope[1] + dxr[1] * slope[0])
        b[2] = 2.0 * slope[1]
        s = np.linalg.solve(A, b)
    else:  # the tridiagonal system, with the not-a-knot rows first and last
        lower = np.empty(n - 1)
        diag = np.empty(n)
        upper = np.empty(n - 1)
        b = np.empty((n, y2.shape[1]))
        diag[1:-1] = 2.0 * (dx[:-1] + dx[1:])
        upper[1:] = dx[:-1]
        lower[:-1] = dx[1:]
        b[1:-1] = 3.0 * (dxr[1:] * slope[:-1] + dxr[:-1] * slope[1:])
        d = x[2] - x[0]
        diag[0] = dx[1]
        upper[0] = d
        b[0] = ((dxr[0] + 2.0 * d) * dxr[1] * slope[0] + dxr[0] ** 2 * slope[1]) / d
        d = x[-1] - x[-3]
        diag[-1] = dx[-2]
        lower[-1] = d
        b[-1] = (dxr[-1] ** 2 * slope[-2] + (2.0 * d + dxr[-1]) * dxr[-2] * slope[-1]) / d
        s = gtsv(lower, diag, upper, b)
    t = (s[:-1] + s[1:] - 2.0 * slope) / dxr  # the cubic Hermite coefficients
    c = np.empty((4, n - 1, y2.shape[1]))
    c[0] = t / dxr
    c[1] = (slope - s[:-1]) / dxr - t
    c[2] = s[:-1]
    c[3] = y2[:-1]
    return c.reshape((4, n - 1) + trailing)
