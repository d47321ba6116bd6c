"""Our phase-plane solver against toppra, against its own bounds, and against grid refinement."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.constraints.torque import (
    CallableTorqueLimits,
    ConstantTorqueLimits,
    VelocityDependentTorqueLimits,
)
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.paths.task import ArcPath, LinePath
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import SwitchKind
from redundant_toc.timing.toppra_adapter import solve_toppra
from redundant_toc.trajectory import Trajectory

T_REF = np.array([50.0, 30.0, 10.0])
LIMITS = {
    "constant": ConstantTorqueLimits(T_REF),
    "velocity_dependent": VelocityDependentTorqueLimits(T_REF),
}


def solve_on(robot, path, limits, grid_points=1000):
    dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, grid_points))
    profile = solve_bobrow(PhasePlane(limits.rows(dyn)))
    return profile, Trajectory(robot, path, limits, profile)


@pytest.fixture(scope="module")
def extra_paths(robot):
    """Two single-switching paths beyond the reference examples: a long line and an arc."""
    q0 = np.array([0.12, 0.406, 0.659])
    p0 = robot.fk(q0)
    return {
        "long line": resolve_pseudoinverse(robot, LinePath(p0, [0.0, -1.0], 1.0), q0),
        "arc cw": resolve_pseudoinverse(robot, ArcPath(p0, [0.7, 0.3], -2.5), q0),
    }


@pytest.mark.parametrize("example", ["example1", "example2"])
def test_constant_limits_agree_with_toppra(robot, reference_paths, example):
    """docs/theory.md §10.3: toppra on the same joint path agrees as its grid is refined."""
    path = reference_paths[example]
    ours, _ = solve_on(robot, path, LIMITS["constant"])
    theirs = solve_toppra(robot, path, LIMITS["constant"], 2000)
    assert abs(ours.duration_s - theirs.duration_s) / theirs.duration_s < 2e-3
    # toppra converges from above, towards ours
    finer = solve_toppra(robot, path, LIMITS["constant"], 4000)
    assert abs(finer.duration_s - ours.duration_s) < abs(theirs.duration_s - ours.duration_s)


@pytest.mark.parametrize("name", ["long line", "arc cw"])
def test_other_single_switching_paths_agree_with_toppra(robot, extra_paths, name):
    path = extra_paths[name]
    ours, _ = solve_on(robot, path, LIMITS["constant"])
    theirs = solve_toppra(robot, path, LIMITS["constant"], 3000)
    assert abs(ours.duration_s - theirs.duration_s) / theirs.duration_s < 2e-3


@pytest.mark.parametrize("kind", LIMITS)
@pytest.mark.parametrize("example", ["example1", "example2"])
def test_torques_are_bang_bang_within_bounds(robot, reference_paths, example, kind):
    """Resampled at 1 kHz: no joint beyond its bound, and always some joint at its bound."""
    _, traj = solve_on(robot, reference_paths[example], LIMITS[kind])
    sample = traj.resample(1000.0)
    ratio = sample.torque_ratio
    assert ratio.max() <= 1.001
    assert ratio.max(axis=1).min() >= 0.999
    # the velocity-dependent bounds really move with qd
    if kind == "velocity_dependent":
        np.testing.assert_allclose(sample.tau_max - sample.tau_min, 2 * T_REF[None, :] + 0 * sample.qd)
        assert np.ptp(sample.tau_max[:, 0]) > 0.5


@pytest.mark.parametrize("kind", LIMITS)
@pytest.mark.parametrize("example", ["example1", "example2"])
def test_duration_converges_with_the_grid(robot, reference_paths, example, kind):
    """Halving the grid step changes the duration by less than 1e-6 (relative)."""
    d = [solve_on(robot, reference_paths[example], LIMITS[kind], n)[0].duration_s for n in (250, 500)]
    assert abs(d[0] - d[1]) / d[1] < 1e-6


@pytest.mark.parametrize("example", ["example1", "example2"])
def test_switch_is_the_crossing_and_time_is_int_ds_over_sd(robot, reference_paths, example):
    profile, _ = solve_on(robot, reference_paths[example], LIMITS["velocity_dependent"])
    (switch,) = profile.switches
    assert switch.kind is SwitchKind.CROSSING
    forward, backward = (curve for _, curve in profile.curves)
    s_sw = switch.s_m
    assert forward.sd_at(s_sw)[0] == pytest.approx(backward.sd_at(s_sw)[0], rel=1e-8)
    s, sd, _ = profile.sample([switch.t_s])
    assert s[0] == pytest.approx(s_sw, abs=1e-9)
    # t_f = int ds / sd [4.12.1] by Gauss-Legendre quadrature in u, s = s* u^2 near the rest ends
    u, w = np.polynomial.legendre.leggauss(200)
    u, w = 0.5 * (u + 1.0), 0.5 * w
    s_f = profile.plane.length
    t_acc = np.sum(w * 2 * s_sw * u / forward.sd_at(s_sw * u**2))
    t_dec = np.sum(w * 2 * (s_f - s_sw) * u / backward.sd_at(s_f - (s_f - s_sw) * u**2))
    assert t_acc == pytest.approx(switch.t_s, rel=1e-7)
    assert t_acc + t_dec == pytest.approx(profile.duration_s, rel=1e-7)


def test_profile_is_self_consistent(robot, reference_paths):
    """sd = ds/dt and sdd = dsd/dt along the sampled profile; at rest at both ends."""
    profile, _ = solve_on(robot, reference_paths["example1"], LIMITS["velocity_dependent"])
    t = np.linspace(0.01, profile.duration_s - 0.01, 200)
    t = t[np.abs(t - profile.switches[0].t_s) > 1e-3]
    h = 1e-6
    s_p, sd_p, _ = profile.sample(t + h)
    s_m, sd_m, _ = profile.sample(t - h)
    _, sd, sdd = profile.sample(t)
    np.testing.assert_allclose((s_p - s_m) / (2 * h), sd, atol=1e-6)
    np.testing.assert_allclose((sd_p - sd_m) / (2 * h), sdd, atol=1e-4)
    s_end, sd_end, _ = profile.sample([0.0, profile.duration_s])
    np.testing.assert_allclose(s_end, [0.0, profile.plane.length], atol=1e-9)
    np.testing.assert_allclose(sd_end, 0.0, atol=1e-7)


def test_callable_limits_reproduce_the_velocity_dependent_form(robot, reference_paths):
    """A user callable that computes k qd -/+ T gives the same motion as the built-in form."""
    path = reference_paths["example1"]
    builtin, _ = solve_on(robot, path, LIMITS["velocity_dependent"], 300)

    def source_form(q, qd):
        return qd - T_REF, qd + T_REF

    user, traj = solve_on(robot, path, CallableTorqueLimits(source_form), 300)
    assert user.duration_s == pytest.approx(builtin.duration_s, rel=1e-8)
    assert traj.resample(500.0).torque_ratio.max() <= 1.001


def test_phase_plane_mvc_closed_form_matches_numeric(robot, reference_paths):
    path = reference_paths["example2"]
    dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, 60))
    rows = LIMITS["velocity_dependent"].rows(dyn)
    plane = PhasePlane(rows)
    s = np.linspace(0.0, path.length, 13)
    closed = plane.mvc(s)
    numeric = PhasePlane(CallableTorqueLimits(lambda q, qd: (qd - T_REF, qd + T_REF)).rows(dyn))
    np.testing.assert_allclose(numeric.mvc(s), closed, rtol=1e-9)
    # just below the MVC the interval is non-empty, just above it is empty
    assert np.all(plane.margin(s, closed * (1 - 1e-6)) >= 0.0)
    assert np.all(plane.margin(s, closed * (1 + 1e-6)) < 0.0)


def test_a_curve_meeting_the_mvc_is_solved_by_multiple_switching(robot):
    """An arc whose acceleration curve meets the MVC: switches at a zero-inertia point."""
    q0 = np.array([0.12, 0.406, 0.659])
    path = resolve_pseudoinverse(robot, ArcPath(robot.fk(q0), [0.8, 0.45], 2.0), q0)
    profile, traj = solve_on(robot, path, LIMITS["constant"])
    kinds = [sw.kind for sw in profile.switches]
    assert kinds == [SwitchKind.CROSSING, SwitchKind.SINGULAR, SwitchKind.CROSSING]
    theirs = solve_toppra(robot, path, LIMITS["constant"], 4000)
    assert abs(profile.duration_s - theirs.duration_s) / theirs.duration_s < 3e-3
    assert traj.resample(1000.0).torque_ratio.max() <= 1.001
