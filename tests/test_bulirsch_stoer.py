"""The source's Bulirsch-Stoer integrator: closed-form curves, the default integrator, events."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redundant_toc.constraints.base import ConstraintRows
from redundant_toc.constraints.torque import (
    ConstantTorqueLimits,
    VelocityDependentTorqueLimits,
)
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.paths.task import ArcPath
from redundant_toc.pipeline import build
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.curves import integrate_curve
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import BobrowOptions, SwitchKind

BS = BobrowOptions(integrator="bulirsch_stoer")
DOP = BobrowOptions(integrator="dop853")
T_REF = np.array([50.0, 30.0, 10.0])
LIMITS = {
    "constant": ConstantTorqueLimits(T_REF),
    "velocity_dependent": VelocityDependentTorqueLimits(T_REF),
}


def one_row_plane(b: float = 0.0, hi=None, lo=None, length: float = 1.0) -> PhasePlane:
    """lo <= sdd + b sd^2 <= hi on [0, length] (hi, lo: arrays on an 11-point grid or constants)."""
    s = np.linspace(0.0, length, 11)[:, None]
    one, zero = np.ones_like(s), np.zeros_like(s)
    hi = one if hi is None else np.broadcast_to(hi, s.shape).astype(float)
    lo = -one if lo is None else np.broadcast_to(lo, s.shape).astype(float)
    return PhasePlane(ConstraintRows(s[:, 0], one, b * one, zero, zero, lo, hi))


def _terminal(fn, direction):
    fn.terminal = True
    fn.direction = direction
    return fn


def test_double_integrator_is_exact():
    """|sdd| <= 1 on [0, 1]: sd = t = sqrt(2 s) up to the switch at s = 1/2, t = 1; t_f = 2."""
    sol = solve_bobrow(one_row_plane(), BS)
    assert sol.duration_s == pytest.approx(2.0, abs=1e-9)
    (switch,) = sol.switches
    assert switch.kind is SwitchKind.CROSSING
    assert switch.s_m == pytest.approx(0.5, abs=1e-9)
    assert switch.t_s == pytest.approx(1.0, abs=1e-9)
    forward = sol.curves[0][1]
    # down to 1e-12 m from rest: the local start expansion, then the extrapolated steps
    s = np.concatenate((np.geomspace(1e-12, 1e-3, 40), np.linspace(1e-3, 0.5, 200)))
    np.testing.assert_allclose(forward.sd_at(s), np.sqrt(2 * s), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(forward.tau_at(s), np.sqrt(2 * s), rtol=1e-9, atol=1e-12)
    tau = np.linspace(0.0, 1.0, 301)
    s_tau, sd_tau = forward.state(tau)
    np.testing.assert_allclose(s_tau, tau**2 / 2, atol=1e-10)
    np.testing.assert_allclose(sd_tau, tau, atol=1e-9)
    # and the profile: s = t^2/2, then symmetric
    t = np.linspace(0.0, 2.0, 401)
    s_t, sd_t, sdd_t = sol.sample(t)
    np.testing.assert_allclose(s_t, np.where(t < 1, t**2 / 2, 1 - (2 - t) ** 2 / 2), atol=1e-9)
    np.testing.assert_allclose(sd_t, np.where(t < 1, t, 2 - t), atol=1e-9)


def test_quadratic_drag_closed_form():
    r"""-1 <= sdd + sd^2 <= 1: g = 1 - sd^2, f = -1 - sd^2, both curves in closed form.

    Forward from rest: sd = tanh t, sd^2 = 1 - exp(-2 s). Backward from (1, 0): sd = tan tau,
    sd^2 = exp(2 (1 - s)) - 1. They cross where exp(-2 s) = 2 / (1 + e^2).
    """
    sol = solve_bobrow(one_row_plane(b=1.0), BS)
    s_x = 0.5 * math.log((1 + math.e**2) / 2)
    sd_x = math.sqrt(1 - math.exp(-2 * s_x))
    assert sol.switches[0].s_m == pytest.approx(s_x, abs=1e-9)
    assert sol.switches[0].t_s == pytest.approx(math.atanh(sd_x), abs=1e-9)
    assert sol.duration_s == pytest.approx(math.atanh(sd_x) + math.atan(sd_x), abs=1e-9)
    (_, forward), (_, backward) = sol.curves
    s = np.linspace(0.0, s_x, 200)
    np.testing.assert_allclose(forward.sd_at(s), np.sqrt(1 - np.exp(-2 * s)), atol=1e-9)
    np.testing.assert_allclose(forward.tau_at(s), np.arctanh(forward.sd_at(s)), atol=1e-9)
    s = np.linspace(s_x, 1.0, 200)
    np.testing.assert_allclose(backward.sd_at(s), np.sqrt(np.exp(2 * (1 - s)) - 1), atol=1e-9)
    np.testing.assert_allclose(backward.tau_at(s), np.arctan(backward.sd_at(s)), atol=1e-9)


def test_duration_error_follows_rtol():
    """The duration error of the double integrator follows rtol (global error <= 10 rtol)."""
    errors = {}
    for rtol in (1e-6, 1e-8, 1e-12):
        options = BobrowOptions(rtol=rtol, atol=1e-2 * rtol, integrator="bulirsch_stoer")
        errors[rtol] = abs(solve_bobrow(one_row_plane(), options).duration_s - 2.0)
        assert errors[rtol] <= 10 * rtol
    assert errors[1e-12] < errors[1e-8] < errors[1e-6]


def test_events_follow_solve_ivp_rules():
    """Non-terminal, wrong-direction and terminal events (solve_ivp's rules; the package's own
    events are all terminal, and DOP853 takes only those: the terminal one is compared)."""
    plane = one_row_plane()

    def quarter(tau, y):  # both directions, not terminal
        return y[0] - 0.25

    def falling(tau, y):  # s - 0.3 rises here: must not fire
        return y[0] - 0.3

    falling.direction = -1
    stop = _terminal(lambda tau, y: y[1] - 0.9, 1)
    events = (quarter, falling, stop)
    run = integrate_curve(plane, [0.0, 0.0], +1, "max", events, BS)
    dop = integrate_curve(plane, [0.0, 0.0], +1, "max", (stop,), DOP)
    assert run.finished
    assert run.hits[1] is None
    tau, (s, sd) = run.hits[0]
    assert (tau, s, sd) == pytest.approx((math.sqrt(0.5), 0.25, math.sqrt(0.5)), abs=1e-10)
    tau, (s, sd) = run.hits[2]
    # tau is integrated (global error a few rtol = 1e-10); s, sd are located on the dense output
    assert (tau, s, sd) == pytest.approx((0.9, 0.405, 0.9), abs=1e-9)
    assert run.curve.s_range == pytest.approx((0.0, 0.405), abs=1e-10)
    assert run.curve.tau_end == pytest.approx(tau, abs=1e-12)
    assert run.hits[2][1][0] == pytest.approx(dop.hits[0][1][0], abs=1e-10)


def test_backward_curve_and_crossing_event_match_the_default_integrator():
    """The crossing of _decelerate, with b != 0 (f depends on sd), to 1e-8 in s."""
    plane = one_row_plane(b=0.5, hi=np.linspace(1.0, 2.0, 11)[:, None])
    sols = {name: solve_bobrow(plane, opts) for name, opts in (("bs", BS), ("dop", DOP))}
    assert sols["bs"].switches[0].s_m == pytest.approx(sols["dop"].switches[0].s_m, abs=1e-8)
    assert sols["bs"].duration_s == pytest.approx(sols["dop"].duration_s, rel=1e-8)


def test_a_stall_ends_the_curve_at_zero_speed():
    """sdd <= 1 - 3 s: sd^2 = 2 s - 3 s^2 from rest returns to zero at s = 2/3."""
    plane = one_row_plane(hi=1.0 - 3.0 * np.linspace(0.0, 1.0, 11)[:, None], lo=-2.0)

    def stall(tau, y):
        return y[1] if tau > 0.0 else 1.0

    run = integrate_curve(plane, [0.0, 0.0], +1, "max", (_terminal(stall, -1),), BS)
    assert run.finished
    tau, (s, sd) = run.hits[0]
    assert s == pytest.approx(2.0 / 3.0, abs=1e-9) and sd == 0.0
    # t = int ds / sqrt(2 s - 3 s^2) = pi / sqrt(3)
    assert tau == pytest.approx(math.pi / math.sqrt(3.0), abs=1e-9)
    s_mid = np.linspace(0.01, 0.65, 50)
    np.testing.assert_allclose(run.curve.sd_at(s_mid), np.sqrt(2 * s_mid - 3 * s_mid**2), atol=1e-9)


def test_time_limit_stops_the_curve_unfinished():
    run = integrate_curve(one_row_plane(), [0.0, 0.0], +1, "max", (),
                          BobrowOptions(integrator="bulirsch_stoer", max_duration_s=0.5))
    assert not run.finished
    assert 0.5 <= run.curve.tau_end < 1.0
    assert "longer than" in run.message


@pytest.fixture(scope="module")
def example_parts():
    return {name: build(load_problem(name)) for name in ("example1", "example2")}


@pytest.mark.parametrize("kind", LIMITS)
@pytest.mark.parametrize("example", ["example1", "example2"])
def test_examples_match_the_default_integrator(example_parts, example, kind):
    """Examples 1 and 2: same duration (1e-8 relative), same switch (1e-8 m), same motion."""
    parts = example_parts[example]
    path = parts.joint_path
    dyn = compute_path_dynamics(parts.robot, path, np.linspace(0.0, path.length, 400))
    rows = LIMITS[kind].rows(dyn)
    ours, default = (solve_bobrow(PhasePlane(rows), opts) for opts in (BS, DOP))
    assert ours.duration_s == pytest.approx(default.duration_s, rel=1e-8)
    assert [sw.kind for sw in ours.switches] == [sw.kind for sw in default.switches]
    for a, b in zip(ours.switches, default.switches):
        assert a.s_m == pytest.approx(b.s_m, abs=1e-8)
    t = np.linspace(0.0, default.duration_s, 500)
    np.testing.assert_allclose(ours.sample(t)[1], default.sample(t)[1], atol=1e-7)


def test_multiple_switching_matches_the_default_integrator(robot):
    """The arc of test_bobrow whose curves meet the MVC: crossing, singular point, crossing.

    Curves start just below the MVC beside a zero-inertia point, where acc changes sign within
    1e-4 m, and the binding torque changes along them (kinks): both are handled by steps that
    end at the kinks and by the dense-output check.
    """
    q0 = np.array([0.12, 0.406, 0.659])
    path = resolve_pseudoinverse(robot, ArcPath(robot.fk(q0), [0.8, 0.45], 2.0), q0)
    dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, 1000))
    rows = LIMITS["constant"].rows(dyn)
    ours, default = (solve_bobrow(PhasePlane(rows), opts) for opts in (BS, DOP))
    kinds = [sw.kind for sw in ours.switches]
    assert kinds == [SwitchKind.CROSSING, SwitchKind.SINGULAR, SwitchKind.CROSSING]
    assert ours.duration_s == pytest.approx(default.duration_s, rel=1e-8)
    for a, b in zip(ours.switches, default.switches):
        assert a.s_m == pytest.approx(b.s_m, abs=1e-8)
        assert a.t_s == pytest.approx(b.t_s, abs=1e-8)
    t = np.linspace(0.0, default.duration_s, 1000)
    np.testing.assert_allclose(ours.sample(t)[1], default.sample(t)[1], atol=1e-7)
