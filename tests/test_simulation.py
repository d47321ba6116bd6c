"""Simulated motion against the plan (docs/theory.md §11): Pinocchio's ABA driven by the planned
torques, open loop and with computed-torque feedback."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.cli import main
from redundant_toc.constraints.base import of_type
from redundant_toc.constraints.torque import ConstantTorqueLimits, TorqueLimits
from redundant_toc.errors import OptionError
from redundant_toc.pipeline import solve
from redundant_toc.simulation import (
    MAX_DURATION_S,
    SATURATION_RTOL,
    FeedbackGains,
    SimulationMode,
    SimulationOptions,
    TorqueLaw,
    simulate,
    simulate_solution,
    switch_times,
)
from redundant_toc.trajectory import Trajectory

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: grid of the phase-plane solve in these tests (the examples use 1000; 500 keeps them quick)
GRID = 500


@pytest.fixture(scope="module")
def solutions(example_problems):
    return {name: solve(p, grid_points=GRID) for name, p in example_problems.items()}


@pytest.fixture(scope="module")
def reports(solutions):
    return {name: simulate_solution(sol) for name, sol in solutions.items()}


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_open_loop_follows_the_path(reports, name):
    run = reports[name].open_loop
    # the bound is 1 mm; the measured deviation is ~6e-11 m (integration floor of the
    # joint path), so 1e-8 m still leaves two orders of magnitude of margin
    assert run.max_path_deviation_m < 1e-3
    assert run.max_path_deviation_m < 1e-8
    assert run.final_position_error_m < 1e-8
    assert run.max_joint_error_rad < 1e-8
    assert run.final_speed_rad_s < 1e-7  # the plan ends at rest, so does the arm
    assert run.max_feedback_torque_nm == 0.0


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_feedback_follows_the_path(reports, name):
    run = reports[name].feedback
    assert run.max_path_deviation_m < 1e-4
    assert run.max_path_deviation_m < 1e-8
    # the bang-bang joint is at its bound, so the part of the (1e-5 N*m) correction that points
    # outward is clipped: the feedback ends near the open-loop level (measured 2.8e-10 m on
    # example 1, 7e-11 m on example 2; 1e-13 m before the clipping, with torques beyond the bounds)
    assert run.final_position_error_m < 1e-9
    assert run.gains == FeedbackGains()
    # on an exact plan the feedback has almost nothing to correct
    assert run.max_feedback_torque_nm < 1e-3
    assert run.saturation.saturated_time_s == 0.0  # within the tolerance SATURATION_RTOL


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_open_loop_torques_are_the_plans(solutions, reports, name):
    """The open-loop command is exactly the plan's torque, sampled independently; what drove
    the arm is that command clipped at the bounds at the simulated state, which changes a
    bang-bang plan by no more than its own check tolerance."""
    run = reports[name].open_loop
    traj = solutions[name].trajectory
    plan = traj.sample(run.t)
    np.testing.assert_allclose(run.tau_commanded, plan.tau, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(run.q_plan, plan.q, rtol=0, atol=0)
    (limits,) = of_type(traj.constraints, TorqueLimits)
    lo, hi = limits.bounds(run.q, run.qd)
    np.testing.assert_allclose(run.tau, np.clip(plan.tau, lo, hi), rtol=1e-14, atol=1e-12)
    assert np.all(np.abs(run.tau - plan.tau) <= SATURATION_RTOL * 0.5 * (hi - lo))
    assert run.saturation.saturated_time_s == 0.0


def test_integrator_sees_each_side_of_the_switch(solutions):
    traj = solutions["example1"].trajectory
    (t_sw,) = switch_times(traj)
    assert t_sw == pytest.approx(traj.switches[0].t_s, abs=1e-15)
    law = TorqueLaw(traj, SimulationMode.OPEN_LOOP, FeedbackGains())
    q, qd = traj.sample(t_sw).q[0], traj.sample(t_sw).qd[0]
    before = law.torque(t_sw, q, qd, t_cap=float(np.nextafter(t_sw, -np.inf)))
    after = law.torque(t_sw, q, qd)
    np.testing.assert_allclose(before, traj.sample(t_sw - 1e-9).tau[0], atol=1e-5)
    np.testing.assert_allclose(after, traj.sample(t_sw + 1e-9).tau[0], atol=1e-5)
    # bang-bang: joint 1 goes from one bound to the other (about 100 N*m)
    assert abs(after[0] - before[0]) > 90.0


def test_every_torque_limit_saturates_the_command(solutions):
    """With a second, tighter torque limit the command is clipped at the tightest bounds of
    both, and the sampled bounds are those too (each limit's own bounds, recomputed here)."""
    traj = solutions["example1"].trajectory
    (given,) = of_type(traj.constraints, TorqueLimits)
    tight = ConstantTorqueLimits([20.0, 300.0, 1.0])   # joints 1 and 3 below example1's T
    both = Trajectory(traj.robot, traj.path, [given, tight], traj.profile)
    law = TorqueLaw(both, SimulationMode.OPEN_LOOP, FeedbackGains())
    t = 0.3 * traj.duration_s
    plan = both.sample(t)
    lo = np.maximum(given.bounds(plan.q, plan.qd)[0], tight.bounds(plan.q, plan.qd)[0])
    hi = np.minimum(given.bounds(plan.q, plan.qd)[1], tight.bounds(plan.q, plan.qd)[1])
    np.testing.assert_array_equal(plan.tau_min, lo)
    np.testing.assert_array_equal(plan.tau_max, hi)
    applied = law.torque(t, plan.q[0], plan.qd[0])
    np.testing.assert_array_equal(applied, np.clip(plan.tau[0], lo[0], hi[0]))
    assert abs(applied[0]) <= 20.0 and abs(applied[2]) <= 1.0 < abs(plan.tau[0, 2])
    # the torque ratio is the larger of both limits' own, and the check reads the tighter one
    np.testing.assert_array_equal(plan.ratios["torque"], np.maximum(
        given.torque_ratio(plan.q, plan.qd, plan.tau), tight.torque_ratio(plan.q, plan.qd, plan.tau)))
    assert list(plan.ratios) == ["torque"] and plan.max_ratio("torque") > 1.0


def test_simulation_matches_the_plan_at_random_times(solutions, reports, robot):
    """fk of the simulated angles against the task path, at seeded random instants."""
    sol, run = solutions["example2"], reports["example2"].open_loop
    rng = np.random.default_rng(5)
    k = rng.integers(0, run.t.shape[0], 50)
    r_plan = sol.parts.task_path.position(sol.trajectory.sample(run.t[k]).s)
    r_sim = np.array([robot.fk(q) for q in run.q[k]])
    assert np.abs(r_sim - r_plan).max() < 1e-8


def test_feedback_removes_a_perturbation_with_unlimited_torque(solutions):
    """Start 1 mrad off on every joint: open loop the error persists; the feedback law, given
    unlimited torque (no clipping), removes it."""
    sol = solutions["example1"]
    options = SimulationOptions(initial_offset_rad=(1e-3,), saturate=False)
    opened = simulate(sol.trajectory, sol.parts.task_path, "open_loop", options)
    closed = simulate(sol.trajectory, sol.parts.task_path, "feedback", options)
    assert opened.final_position_error_m > 5e-4
    assert opened.max_joint_error_rad >= 1e-3
    # omega_n = 30 rad/s over 1.2 s: the error decays by far more than exp(-30)
    assert closed.final_position_error_m < 1e-9
    assert closed.path_deviation_m[0] == pytest.approx(opened.path_deviation_m[0], rel=1e-12)
    # ... with torques the arm does not have: beyond the bounds for the first ~34 ms, by up to
    # 50 N*m on joint 1 (measured), applied unclipped
    sat = closed.saturation
    assert not sat.clipped and 0.01 < sat.saturated_time_s < 0.1 and max(sat.max_excess_nm) > 10.0
    np.testing.assert_array_equal(closed.tau, closed.tau_commanded)


@pytest.fixture(scope="module")
def perturbed_example2(solutions):
    """``simulate example2 --perturb 0.001`` as a library call."""
    return simulate_solution(solutions["example2"], SimulationOptions(initial_offset_rad=(1e-3,)))


@pytest.mark.parametrize("mode", ["open_loop", "feedback"])
def test_perturbed_torques_never_exceed_the_limits(solutions, perturbed_example2, mode):
    """The torque that drove the arm is within the bounds at the simulated (q, qd), recomputed
    here from the trajectory's torque constraint."""
    run = getattr(perturbed_example2, mode)
    (limits,) = of_type(solutions["example2"].trajectory.constraints, TorqueLimits)
    lo, hi = limits.bounds(run.q, run.qd)
    assert np.all(run.tau >= lo - 1e-12) and np.all(run.tau <= hi + 1e-12)
    np.testing.assert_allclose(run.tau_min, lo, rtol=0, atol=0)
    np.testing.assert_allclose(run.tau_max, hi, rtol=0, atol=0)


def test_perturbed_feedback_saturation_is_reported(perturbed_example2):
    """A time-optimal plan leaves no torque margin: the feedback's correction on the bang-bang
    joint is clipped for most of the motion, and the report says how long and how far."""
    run = perturbed_example2.feedback
    sat = run.saturation
    assert sat.clipped
    # measured: 1.037 s of 1.108 s (94 %), joint 1 commanded 436 N*m beyond its bound
    assert 0.5 < sat.saturated_fraction <= 1.0
    assert sat.saturated_time_s == pytest.approx(sat.saturated_fraction * run.t[-1], rel=1e-12)
    assert len(sat.max_excess_nm) == 3 and max(sat.max_excess_nm) > 10.0
    # the excess is the command's, independently recomputed from the recorded arrays
    excess = np.maximum(run.tau_commanded - run.tau_max, run.tau_min - run.tau_commanded)
    np.testing.assert_allclose(sat.max_excess_nm, excess.max(axis=0).clip(min=0.0), rtol=1e-12)
    assert run.max_feedback_torque_nm > 10.0
    # open loop the plan's own torques are (nearly) within the bounds at the perturbed state
    assert perturbed_example2.open_loop.saturation.saturated_time_s == 0.0


def test_the_arm_was_driven_by_the_clipped_torque(robot, perturbed_example2):
    """Central differences of the simulated qd against ABA: they agree with the applied
    (clipped) torque, not with the unclipped command."""
    run = perturbed_example2.feedback
    k = np.arange(5, run.t.size - 5)
    uniform = np.isclose(run.t[k + 1] - run.t[k], 1e-3) & np.isclose(run.t[k] - run.t[k - 1], 1e-3)
    away = np.all(np.abs(run.t[k, None] - np.array(perturbed_example2.switch_times_s)) > 3e-3,
                  axis=1)
    k = k[uniform & away]
    qdd_fd = (run.qd[k + 1] - run.qd[k - 1]) / (run.t[k + 1] - run.t[k - 1])[:, None]
    qdd_applied = np.array([robot.aba(run.q[i], run.qd[i], run.tau[i]) for i in k])
    qdd_command = np.array([robot.aba(run.q[i], run.qd[i], run.tau_commanded[i]) for i in k])
    # central differences at 1 ms: O(dt^2) error, larger at the kinks where clipping starts
    err_applied = np.abs(qdd_fd - qdd_applied).max()
    assert err_applied < 0.2, err_applied  # measured 0.044 rad/s^2
    assert np.abs(qdd_fd - qdd_command).max() > 100.0 * err_applied


def test_perturbed_simulate_command_reports_saturation(tmp_path, capsys):
    out = tmp_path / "sim.json"
    code = main(["simulate", "example2", "--perturb", "0.001", "--grid-points", "500",
                 "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    assert data["initial_offset_rad"] == [0.001]
    sat = data["feedback"]["torque_saturation"]
    assert set(sat) == {"clipped", "saturated_time_s", "saturated_fraction", "max_excess_nm"}
    assert sat["clipped"] is True and sat["saturated_time_s"] > 0.5
    assert len(sat["max_excess_nm"]) == 3
    assert data["open_loop"]["torque_saturation"]["saturated_time_s"] == 0.0
    text = capsys.readouterr().out
    assert "torque saturation" in text and "% of t_f" in text


def test_too_long_a_motion_is_refused(solutions):
    sol = solutions["example1"]
    options = SimulationOptions(max_duration_s=1.0)  # example 1 lasts 1.21 s
    with pytest.raises(OptionError, match=r"lasts 1\.2 s; the simulation covers motions up to 1 s"):
        simulate(sol.trajectory, sol.parts.task_path, "open_loop", options)
    assert MAX_DURATION_S == 120.0  # the figure the README and --help state


def test_simulate_command_refuses_a_20_minute_motion(tmp_path, capsys):
    """Issue 13: a valid 1066 s motion is refused at once (exit 2, one line), not simulated."""
    text = (EXAMPLES / "example1_velocity.toml").read_text()
    slow = text.replace("limits = [0.6, 0.8, 1.2]", "limits = [0.0006, 0.0008, 0.0012]")
    assert slow != text
    problem = tmp_path / "slow.toml"
    problem.write_text(slow.replace("grid_points = 1000", "grid_points = 200"))
    code = main(["simulate", str(problem)])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the motion lasts ") and err.count("\n") == 1
    assert "up to 120 s" in err
    assert err.strip().endswith("or do without the simulation")  # simulate has no way around
    # plot can do without: the command line names the option (the library names its parameter)
    assert main(["plot", str(problem), "--out", str(tmp_path / "figures")]) == 2
    err = capsys.readouterr().err
    assert err.strip().endswith("or do without the simulation (--no-simulation skips it)")
    assert not (tmp_path / "figures").exists()


def test_evaluation_budget_stops_a_run(solutions):
    sol = solutions["example1"]
    with pytest.raises(OptionError, match="more than 50 evaluations"):
        simulate(sol.trajectory, sol.parts.task_path, "feedback",
                 SimulationOptions(max_evaluations=50))


def test_radau_agrees_with_dop853(solutions):
    sol = solutions["example1"]
    a = simulate(sol.trajectory, sol.parts.task_path, "open_loop", SimulationOptions(method="Radau",
                                                                                rtol=1e-10))
    b = simulate(sol.trajectory, sol.parts.task_path, "open_loop")
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)


def test_simulate_command_writes_json(tmp_path, capsys):
    out = tmp_path / "sim" / "out.json"
    code = main(["simulate", str(EXAMPLES / "example1.toml"), "--grid-points", "300",
                 "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    for mode in ("open_loop", "feedback"):
        assert set(data[mode]) >= {"max_joint_error_rad", "max_path_deviation_m",
                                   "final_position_error_m"}
        assert data[mode]["max_path_deviation_m"] < 1e-3
    assert data["feedback"]["natural_frequency_rad_s"] == 30.0
    assert data["duration_s"] == pytest.approx(1.212, abs=2e-3)
    assert len(data["switch_times_s"]) == 1
    assert data["initial_offset_rad"] is None  # unperturbed
    assert data["feedback"]["torque_saturation"]["saturated_time_s"] == 0.0
    assert not list(out.parent.glob(".*.tmp"))  # the atomic write left no temporary file
    text = capsys.readouterr().out
    assert "open loop" in text and "feedback" in text


def test_simulate_command_refuses_bad_gains(capsys):
    code = main(["simulate", str(EXAMPLES / "example1.toml"), "--natural-frequency", "-1"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "natural-frequency" in err


def test_simulate_help_says_numbers(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "figures as JSON" not in text and "numbers (errors, torque saturation) as JSON" in text
