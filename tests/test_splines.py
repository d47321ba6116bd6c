"""Our not-a-knot cubic spline (redundant_toc.splines) against scipy's ``CubicSpline``, which it
replaces: the same coefficients, values and derivatives on seeded random data, for 2 points
(scipy's straight line), 3 (its parabola), 4, 5 and many, spaced evenly, unevenly and very
unevenly, one column, several and none; the compiled tridiagonal solve (the phase plane's)
against the Python one."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.linalg.lapack import dgtsv

from redundant_toc._core import gtsv
from redundant_toc.splines import PiecewisePolynomial, cubic_spline

#: agreement asked of every comparison, relative to the largest value compared (the brief's
#: 1e-12; the construction is scipy's operation for operation and agrees to the last bit here)
RTOL = 1e-12

POINTS = [2, 3, 4, 5, 7, 12, 64, 300]
SPACINGS = ["even", "uneven", "wild"]


def knots(rng, n: int, spacing: str) -> np.ndarray:
    if spacing == "even":
        return np.linspace(rng.uniform(-2.0, 2.0), rng.uniform(2.5, 8.0), n)
    if spacing == "uneven":  # steps within a factor 20 of each other
        return rng.uniform(-1.0, 1.0) + np.cumsum(rng.uniform(0.05, 1.0, n))
    # steps of 1e-3 next to steps of 10: badly conditioned, where only the same operations agree
    return np.cumsum(rng.choice([1e-3, 1.0, 10.0], n) * rng.uniform(0.5, 1.5, n))


def close(ours, ref) -> None:
    ours, ref = np.asarray(ours), np.asarray(ref)
    assert ours.shape == ref.shape
    scale = max(float(np.abs(ref).max(initial=0.0)), 1e-300)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=RTOL * scale)


@pytest.mark.parametrize("spacing", SPACINGS)
@pytest.mark.parametrize("n", POINTS)
@pytest.mark.parametrize("seed", range(4))
def test_spline_equals_scipy(n, spacing, seed):
    rng = np.random.default_rng(1000 * n + 10 * SPACINGS.index(spacing) + seed)
    x = knots(rng, n, spacing)
    y = rng.normal(size=(n, int(rng.integers(1, 7)))) * rng.uniform(0.1, 100.0)
    ours, ref = cubic_spline(x, y), CubicSpline(x, y, axis=0)
    close(ours.c, ref.c)
    np.testing.assert_array_equal(ours.x, ref.x)
    # inside, at the knots, and beyond both ends (the end cubics extended)
    span = x[-1] - x[0]
    s = np.concatenate((rng.uniform(x[0], x[-1], 200), x, [x[0] - 0.3 * span, x[-1] + 0.3 * span]))
    for nu in range(4):
        close(ours(s, nu), ref(s, nu))
    d1, r1 = ours.derivative(), ref.derivative()
    d2, r2 = d1.derivative(), r1.derivative()
    for a, b in ((d1, r1), (d2, r2), (ours.derivative(2), ref.derivative(2))):
        close(a.c, b.c)
        close(a(s), b(s))


def test_two_points_are_the_line_and_three_the_parabola():
    rng = np.random.default_rng(7)
    x2, y2 = np.array([0.5, 2.0]), rng.normal(size=(2, 3))
    line = cubic_spline(x2, y2)
    s = np.linspace(0.0, 2.5, 11)
    assert np.abs(line(s, 2)).max() <= RTOL * np.abs(line(s, 1)).max()  # q'' = 0: the line
    close(line(s), y2[0] + (s[:, None] - 0.5) * (y2[1] - y2[0]) / 1.5)
    x3, y3 = np.array([0.0, 0.4, 1.5]), rng.normal(size=(3, 2))
    parabola = cubic_spline(x3, y3)
    # q''' = 0 (to round-off against q''): one parabola through the three points
    assert np.abs(parabola(s, 3)).max() <= 1e-10 * np.abs(parabola(s, 2)).max()
    for k in range(3):
        close(parabola(x3[k]), y3[k])


@pytest.mark.parametrize("seed", range(3))
def test_one_column_and_scalar_shapes(seed):
    rng = np.random.default_rng(seed)
    x = knots(rng, 9, "uneven")
    y = rng.normal(size=9)
    ours, ref = cubic_spline(x, y), CubicSpline(x, y)
    assert ours.c.shape == ref.c.shape == (4, 8)
    s = rng.uniform(x[0], x[-1], 50)
    close(ours(s), ref(s))
    assert np.shape(ours(float(s[0]))) == np.shape(ref(float(s[0]))) == ()
    assert cubic_spline(x, rng.normal(size=(9, 4)))(0.3).shape == (4,)
    assert cubic_spline(x, np.zeros((9, 0)))(s).shape == (50, 0)


@pytest.mark.parametrize("x, y, match", [
    ([0.0], [[1.0]], "at least 2"),
    ([0.0, 1.0, 1.0], np.zeros((3, 2)), "strictly increasing"),
    ([0.0, 2.0, 1.0], np.zeros((3, 2)), "strictly increasing"),
    ([0.0, np.nan, 1.0], np.zeros((3, 2)), "finite"),
    ([0.0, 1.0, 2.0], [[0.0], [np.inf], [1.0]], "finite"),
    ([0.0, 1.0, 2.0], np.zeros((4, 2)), "length"),
])
def test_bad_input_is_refused_as_scipy_refuses_it(x, y, match):
    with pytest.raises(ValueError, match=match):
        cubic_spline(x, y)
    with pytest.raises(ValueError):
        CubicSpline(x, y, axis=0)


@pytest.mark.parametrize("seed", range(20))
def test_gtsv_is_lapacks_to_the_last_bit(seed):
    """Random tridiagonal systems, most of them needing row swaps: the compiled solve gives
    LAPACK's dgtsv result bit for bit, and it solves them."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([2, 3, int(rng.integers(4, 40)), 1000]))
    lower, diag, upper = rng.normal(size=n - 1), rng.normal(size=n), rng.normal(size=n - 1)
    b = rng.normal(size=(n, 3))
    x = gtsv(lower, diag, upper, b)
    np.testing.assert_array_equal(x, dgtsv(lower, diag, upper, b)[3])
    A = np.diag(diag) + np.diag(upper, 1) + np.diag(lower, -1)
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-8 * np.linalg.cond(A))


@pytest.mark.parametrize("seed", range(10))
def test_splines_on_long_grids_are_scipys(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.choice([4, 17, 1000]))
    x = knots(rng, n, SPACINGS[seed % 3])
    y = rng.normal(size=(n, 18))
    close(cubic_spline(x, y).c, CubicSpline(x, y, axis=0).c)


def test_piecewise_polynomial_contract():
    c = np.array([[1.0, 0.0], [0.0, 2.0], [3.0, 0.0]])  # x^2 + 3 on [0, 1], 2 (x - 1) on [1, 2]
    p = PiecewisePolynomial(c, [0.0, 1.0, 2.0])
    np.testing.assert_array_equal(p([0.0, 0.5, 1.0, 1.5, 2.0, 3.0]), [3.0, 3.25, 0.0, 1.0, 2.0, 4.0])
    np.testing.assert_array_equal(p.derivative()([0.5, 1.5]), [1.0, 2.0])
    np.testing.assert_array_equal(p.derivative(3)([0.5, 1.5]), [0.0, 0.0])
    with pytest.raises(ValueError, match="do not match"):
        PiecewisePolynomial(c, [0.0, 1.0])
