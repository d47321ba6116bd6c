"""Simulated motion against the plan (SPEC section 8): Pinocchio's ABA driven by the planned
torques, open loop and with computed-torque feedback."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.cli import main
from redundant_toc.pipeline import solve
from redundant_toc.simulation import (
    FeedbackGains,
    SimulationMode,
    SimulationOptions,
    TorqueLaw,
    simulate,
    simulate_solution,
    switch_times,
)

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
    assert run.final_position_error_m < 1e-10
    assert run.gains == FeedbackGains()
    # on an exact plan the feedback has almost nothing to correct
    assert run.max_feedback_torque_nm < 1e-3


@pytest.mark.parametrize("name", ["example1", "example2"])
def test_open_loop_torques_are_the_plans(solutions, reports, name):
    """What drove the arm is exactly what the plan produced, sampled independently."""
    run = reports[name].open_loop
    plan = solutions[name].trajectory.sample(run.t)
    np.testing.assert_allclose(run.tau, plan.tau, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(run.q_plan, plan.q, rtol=0, atol=0)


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


def test_simulation_matches_the_plan_at_random_times(solutions, reports, robot):
    """fk of the simulated angles against the task path, at seeded random instants."""
    sol, run = solutions["example2"], reports["example2"].open_loop
    rng = np.random.default_rng(5)
    k = rng.integers(0, run.t.shape[0], 50)
    r_plan = sol.parts.task_path.position(sol.trajectory.sample(run.t[k]).s)
    r_sim = np.array([robot.fk(q) for q in run.q[k]])
    assert np.abs(r_sim - r_plan).max() < 1e-8


def test_feedback_removes_a_perturbation(solutions):
    """Start 1 mrad off on every joint: open loop the error persists, feedback removes it."""
    sol = solutions["example1"]
    options = SimulationOptions(initial_offset_rad=(1e-3,))
    opened = simulate(sol.trajectory, sol.parts.task_path, "open_loop", options)
    closed = simulate(sol.trajectory, sol.parts.task_path, "feedback", options)
    assert opened.final_position_error_m > 5e-4
    assert opened.max_joint_error_rad >= 1e-3
    # omega_n = 30 rad/s over 1.2 s: the error decays by far more than exp(-30)
    assert closed.final_position_error_m < 1e-9
    assert closed.path_deviation_m[0] == pytest.approx(opened.path_deviation_m[0], rel=1e-12)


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
    assert not list(out.parent.glob(".*.tmp"))  # the atomic write left no temporary file
    text = capsys.readouterr().out
    assert "open loop" in text and "feedback" in text


def test_simulate_command_refuses_bad_gains(capsys):
    code = main(["simulate", str(EXAMPLES / "example1.toml"), "--natural-frequency", "-1"])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "natural-frequency" in err
