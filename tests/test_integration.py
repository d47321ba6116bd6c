"""Our DOP853 (the compiled loop, through redundant_toc.integration) and Brent's methods against
the scipy functions they stand in for: solve_ivp(method="DOP853", dense_output=True, events=...),
brentq and the bounded minimize_scalar, on seeded random problems; the DOP853 tableau equal to
scipy's; and a solve that imports none of scipy's integrate, interpolate or optimize (0.3 s each
a process).

The integrator is scipy's algorithm in compiled code, its sums in another order than numpy's:
where the error estimate is at the level of rounding (an easy problem at a tight tolerance) the
two choose slightly different steps, so the solutions are compared within the tolerance asked,
not bit for bit (the first step, taken before any such choice, agrees to rounding)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.integrate._ivp.dop853_coefficients as scipy_tableau
from scipy.integrate import solve_ivp
from scipy.optimize import brentq as scipy_brentq
from scipy.optimize import minimize_scalar

from redundant_toc import _core
from redundant_toc import dop853_coefficients as ours_tableau
from redundant_toc.brent import fminbound
from redundant_toc.integration import BudgetExceeded, integrate_budgeted
from redundant_toc.timing.compiled import brentq

#: agreement asked of the bounded minimum, relative (scipy's algorithm operation for operation)
RTOL = 1e-12


def close(ours, ref) -> None:
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    assert ours.shape == ref.shape
    scale = max(float(np.abs(ref).max(initial=0.0)), 1e-300)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=RTOL * scale)


@pytest.mark.parametrize("name", ["N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER", "A",
                                  "B", "C", "E3", "E5", "D"])
def test_tableau_is_scipys(name):
    np.testing.assert_array_equal(getattr(ours_tableau, name), getattr(scipy_tableau, name))


def test_compiled_core_steps_with_the_same_tableau():
    """The coefficients the extension module copied into its C arrays are scipy's, bit for bit."""
    A, B, E3, E5, D = _core.tableau()
    np.testing.assert_array_equal(A, scipy_tableau.A)
    np.testing.assert_array_equal(B, scipy_tableau.B)
    np.testing.assert_array_equal(E3, scipy_tableau.E3)
    np.testing.assert_array_equal(E5, scipy_tableau.E5)
    np.testing.assert_array_equal(D, scipy_tableau.D)


def random_problem(rng):
    """A nonlinear ODE y' = M sin(y) + w cos(t) - y^3/10 and up to three events."""
    n = int(rng.integers(1, 5))
    M, w = rng.normal(size=(n, n)), rng.normal(size=n)

    def fun(t, y):
        return M @ np.sin(y) + w * np.cos(t) - 0.1 * y**3

    events = []
    for k in range(int(rng.integers(0, 4))):
        level = float(rng.normal())

        def event(t, y, level=level, k=k % n):
            return y[k] - level

        event.terminal = True  # the package's events are terminal
        event.direction = float(rng.choice([-1.0, 0.0, 1.0]))
        events.append(event)
    return fun, list(rng.normal(size=n)), events


@pytest.mark.parametrize("seed", range(40))
def test_dop853_agrees_with_solve_ivp(seed):
    rng = np.random.default_rng(seed)
    fun, y0, events = random_problem(rng)
    tf = float(rng.uniform(0.5, 6.0))
    rtol = float(rng.choice([1e-6, 1e-10, 1e-13]))
    atol = float(rng.choice([1e-8, 1e-12]))
    ref = solve_ivp(fun, (0.0, tf), y0, method="DOP853", rtol=rtol, atol=atol,
                    dense_output=True, events=events)
    ours = integrate_budgeted(fun, (0.0, tf), y0, rtol, atol, events)
    assert (ours.status, ours.message) == (ref.status, ref.message)
    # the first step is the same up to rounding: the same initial-step rule
    assert ours.t[1] == pytest.approx(ref.t[1], rel=1e-14) or ours.status == 1
    # within the tolerance asked: both are that close to the true solution
    scale = float(np.abs(ref.y).max())
    tol = 200.0 * (max(rtol, 1e-12) * scale + atol)
    assert abs(ours.t[-1] - ref.t[-1]) <= tol * max(1.0, abs(ref.t[-1]))
    assert len(ours.t_events) == len(ref.t_events)
    for a, b in zip(ours.t_events, ref.t_events):
        assert a.shape == b.shape and np.all(np.abs(a - b) <= tol * max(1.0, tf))
    for a, b in zip(ours.y_events, ref.y_events):
        assert a.size == b.size and np.all(np.abs(a.reshape(b.shape) - b) <= 10 * tol)
    t = rng.uniform(0.0, min(ours.t[-1], ref.t[-1]), 300)
    np.testing.assert_allclose(ours.sol(t), ref.sol(t), rtol=0, atol=10 * tol)
    np.testing.assert_array_equal(ours.sol.ts, ours.t)
    assert len(ours.sol.hs) == len(ours.t) - 1
    np.testing.assert_allclose(ours.sol(ours.t), ours.y, rtol=1e-14, atol=1e-15)  # the steps


def test_only_terminal_events_and_the_callers_exceptions():
    def rate(t, y):
        return -y

    def fine(t, y):
        return y[0] - 0.5

    fine.terminal = False
    with pytest.raises(ValueError, match="terminal"):
        integrate_budgeted(rate, (0.0, 1.0), [1.0], 1e-8, 1e-10, [fine])

    def broken(t, y):
        if t > 0.3:
            raise KeyError("from the right-hand side")
        return -y

    with pytest.raises(KeyError, match="from the right-hand side"):
        integrate_budgeted(broken, (0.0, 1.0), [1.0], 1e-8, 1e-10)

    def bad_event(t, y):
        raise ZeroDivisionError("from an event")

    bad_event.terminal = True
    with pytest.raises(ZeroDivisionError, match="from an event"):
        integrate_budgeted(rate, (0.0, 1.0), [1.0], 1e-8, 1e-10, [bad_event])
    with pytest.raises(ValueError, match="values for a state of 2"):
        integrate_budgeted(lambda t, y: [1.0, 2.0, 3.0], (0.0, 1.0), [1.0, 1.0], 1e-8, 1e-10)


def test_a_collapsing_step_fails_as_solve_ivp_fails():
    def blow_up(t, y):
        return [1.0 / (1.0 - t) ** 2]

    # at rtol 1e-6 the step collapses after 6803 evaluations (at 1e-10: 525971, 26 s)
    ref = solve_ivp(blow_up, (0.0, 2.0), [1.0], method="DOP853", rtol=1e-6, atol=1e-8,
                    dense_output=True)
    ours = integrate_budgeted(blow_up, (0.0, 2.0), [1.0], 1e-6, 1e-8)
    assert ref.status == ours.status == -1
    assert ours.message == ref.message and "step size" in ours.message
    assert abs(ours.t[-1] - ref.t[-1]) < 1e-6 and abs(ours.nfev - ref.nfev) < 0.05 * ref.nfev


def test_an_empty_interval_and_a_budget():
    ours = integrate_budgeted(lambda t, y: -y, (0.5, 0.5), [2.0], 1e-8, 1e-10)
    ref = solve_ivp(lambda t, y: -y, (0.5, 0.5), [2.0], method="DOP853", rtol=1e-8, atol=1e-10,
                    dense_output=True)
    assert ours.status == ref.status == 0
    close(ours.t, ref.t)
    close(ours.sol(np.array([0.5, 0.7])), ref.sol(np.array([0.5, 0.7])))
    with pytest.raises(BudgetExceeded) as hit:
        integrate_budgeted(lambda t, y: -y, (0.0, 100.0), [1.0], 1e-12, 1e-14, (), 50)
    assert 0.0 < hit.value.t < 100.0 and hit.value.y.shape == (1,)
    with pytest.raises(ValueError, match="backwards"):
        integrate_budgeted(lambda t, y: -y, (1.0, 0.0), [1.0], 1e-8, 1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_brentq_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        c = rng.normal(size=5)
        a, b = sorted(rng.uniform(-3.0, 3.0, 2))
        xtol = float(rng.choice([1e-13, 4 * np.finfo(float).eps, 2e-12]))

        def f(x, c=c):
            return np.polyval(c, x) + c[0] * np.sin(3.0 * x)

        try:
            expected = scipy_brentq(f, a, b, xtol=xtol)
        except ValueError:  # the same sign at both ends
            with pytest.raises(ValueError, match="different signs"):
                brentq(f, a, b, xtol=xtol)
            continue
        # the same algorithm step for step: the same float, and the same for a reversed bracket
        assert brentq(f, a, b, xtol=xtol) == expected
        assert brentq(f, b, a, xtol=xtol) == scipy_brentq(f, b, a, xtol=xtol)


def test_brentq_refuses_nan_and_tiny_tolerances():
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: np.nan, 0.0, 1.0)
    with pytest.raises(ValueError, match="rtol too small"):
        brentq(lambda x: x - 0.5, 0.0, 1.0, rtol=1e-17)
    with pytest.raises(ValueError, match="xtol too small"):
        brentq(lambda x: x - 0.5, 0.0, 1.0, xtol=0.0)


def test_brentq_raises_what_the_function_raises_and_stops_where_scipy_stops():
    def f(x):
        if x > 0.3:
            raise KeyError("outside")
        return x - 0.1

    with pytest.raises(KeyError, match="outside"):
        brentq(f, 0.0, 1.0)

    def g(x):
        return np.sin(5.0 * x) + 0.2 * x

    last, info = scipy_brentq(g, 0.1, 1.0, maxiter=3, full_output=True, disp=False)
    assert not info.converged
    with pytest.raises(RuntimeError, match=f"after 3 iterations, value is {last!r}"):
        brentq(g, 0.1, 1.0, maxiter=3)


@pytest.mark.parametrize("seed", range(5))
def test_fminbound_equals_bounded_minimize_scalar(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        c = rng.normal(size=6)
        lo, hi = sorted(rng.uniform(-2.0, 2.0, 2))
        xatol = float(rng.choice([1e-12, 1e-9, 1e-5]))

        def f(x, c=c):
            return float(np.polyval(c, x) + np.cos(5.0 * x))

        ref = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
        x, fx = fminbound(f, lo, hi, xatol=xatol)
        assert x == pytest.approx(float(ref.x), rel=RTOL, abs=1e-300)
        assert fx == pytest.approx(float(ref.fun), rel=RTOL, abs=1e-300)


def test_a_solve_imports_no_scipy_integrator_interpolator_or_optimizer():
    """What ``solve example1`` imports (``-X importtime``)."""
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "redundant_toc.cli", "solve", "example1",
         "--quiet"], capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    imported = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()
                if line.startswith("import time:")}
    assert "redundant_toc.pipeline" in imported
    heavy = {m for m in imported if m.split(".")[:2] in (
        ["scipy", "integrate"], ["scipy", "interpolate"], ["scipy", "optimize"])}
    assert not heavy, f"the solve imported {sorted(heavy)}"
