"""Motions that start and end moving, re-timing from a state, and the fastest stop on the path.

References: toppra with ``sd_start``/``sd_end`` on the same joint path; the optimal profile
itself (a re-timing from one of its states is the rest of it); the closed form of braking at a
constant deceleration; the 1 kHz stream, recomputed here from its positions.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from marks import robot_data

import redundant_toc as rt
from redundant_toc.cli import main
from redundant_toc.constraints.joint_limits import JointAccelerationLimits, JointVelocityLimits
from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.errors import (
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    BoundarySpeedError,
    ConstraintError,
    OptionError,
    ProblemFileError,
)
from redundant_toc.paths.joint import TailJointPath, WaypointJointPath
from redundant_toc.pipeline import build
from redundant_toc.retiming import retime, state_at, stop_along_path
from redundant_toc.stream import on_period, stream_times

GRID = 1000


@pytest.fixture(scope="module")
def example2_constant(robot, reference_paths):
    """Example 2's joint path under constant torque limits (toppra takes them)."""
    return robot, reference_paths["example2"], (ConstantTorqueLimits([50.0, 30.0, 10.0]),)


@pytest.fixture(scope="module")
def panda_line():
    parts = build(rt.load_problem("panda_line"))
    return parts.robot, parts.joint_path, parts.constraints


@pytest.fixture(scope="module")
def example1():
    parts = build(rt.load_problem("example1"))
    result = rt.time_optimal(parts.robot, parts.joint_path, parts.constraints, 200)
    return parts, result


def _speeds(result):
    return result.profile.sample(np.array([0.0, result.duration_s]))[1]


# ------------------------------------------------------------------ boundary speeds

@pytest.mark.parametrize("sd_start, sd_end", [(0.3, 0.0), (0.0, 0.3), (0.5, 0.5), (0.9, 0.1)])
def test_boundary_speeds_agree_with_toppra_on_the_reference_arm(example2_constant, sd_start,
                                                               sd_end):
    robot, path, cons = example2_constant
    ours = rt.time_optimal(robot, path, cons, GRID, sd_start=sd_start, sd_end=sd_end)
    theirs = rt.time_optimal(robot, path, cons, 4000, solver="toppra", sd_start=sd_start,
                             sd_end=sd_end)
    assert abs(ours.duration_s / theirs.duration_s - 1.0) < 1e-3
    np.testing.assert_allclose(_speeds(ours), [sd_start, sd_end], atol=1e-9)
    rest = rt.time_optimal(robot, path, cons, GRID)
    assert ours.duration_s < rest.duration_s   # a moving end saves time
    assert ours.max_ratio <= 1.001 and ours.controller.max_ratio() <= 1.001


@robot_data
@pytest.mark.parametrize("sd_start, sd_end", [(0.5, 0.0), (0.0, 1.0), (1.2, 0.8)])
def test_boundary_speeds_agree_with_toppra_on_the_panda(panda_line, sd_start, sd_end):
    robot, path, cons = panda_line
    ours = rt.time_optimal(robot, path, cons, GRID, sd_start=sd_start, sd_end=sd_end)
    theirs = rt.time_optimal(robot, path, cons, 4000, solver="toppra", sd_start=sd_start,
                             sd_end=sd_end)
    assert abs(ours.duration_s / theirs.duration_s - 1.0) < 1e-3
    np.testing.assert_allclose(_speeds(ours), [sd_start, sd_end], atol=1e-9)


def test_the_controller_sees_a_moving_start_continue(example2_constant):
    """The stream's differences at a moving start: the arm was moving at the start velocity."""
    robot, path, cons = example2_constant
    result = rt.time_optimal(robot, path, cons, GRID, sd_start=0.8)
    stream = on_period(result.trajectory, 1000.0)
    t = stream_times(result.duration_s, 1000.0)
    t[-1] = stream.duration_s
    q = path.q(stream.profile.sample(t)[0])
    qd0 = path.dq(0.0) * 0.8 / (stream.duration_s / result.duration_s)
    v_first = (q[1] - q[0]) * 1000.0   # the first backward difference inside the stream
    np.testing.assert_allclose(v_first, qd0, rtol=0.0, atol=0.02 * np.abs(qd0).max())
    assert result.controller.ratios["torque"] <= 1.001


def test_speeds_above_the_limit_are_refused(example2_constant):
    robot, path, cons = example2_constant
    with pytest.raises(BoundarySpeedError, match="start speed 50 m/s lies above") as exc:
        rt.time_optimal(robot, path, cons, 200, sd_start=50.0)
    assert exc.value.end == "start" and exc.value.reason == "above_limit"
    assert 0.0 < exc.value.limit_m_per_s < 50.0 and exc.value.s_m == 0.0
    with pytest.raises(BoundarySpeedError, match="end speed 50 m/s lies above"):
        rt.time_optimal(robot, path, cons, 200, sd_end=50.0)


def test_an_end_speed_out_of_reach_and_a_start_too_fast_to_brake_are_refused(robot):
    """A short joint path under small acceleration limits: 1 rad/s cannot be reached in 0.01
    rad from rest, nor braked from to rest."""
    path = WaypointJointPath([[0.0, 0.5, 0.5], [0.01, 0.5, 0.5]])
    cons = (JointAccelerationLimits([1.0, 1.0, 1.0]),)
    with pytest.raises(BoundarySpeedError, match="cannot be reached") as exc:
        rt.time_optimal(robot, path, cons, 200, sd_end=1.0)
    assert exc.value.reason == "cannot_reach"
    np.testing.assert_allclose(exc.value.limit_m_per_s, np.sqrt(2 * 1.0 * 0.01), rtol=1e-6)
    with pytest.raises(BoundarySpeedError, match="cannot slow to rest") as exc:
        rt.time_optimal(robot, path, cons, 200, sd_start=1.0)
    assert exc.value.reason == "cannot_slow"
    np.testing.assert_allclose(exc.value.limit_m_per_s, np.sqrt(2 * 1.0 * 0.01), rtol=1e-6)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf"), "fast", True])
def test_boundary_speeds_that_are_not_speeds_are_refused(example2_constant, bad):
    robot, path, cons = example2_constant
    with pytest.raises(OptionError, match="start speed must be a finite number >= 0"):
        rt.time_optimal(robot, path, cons, 200, sd_start=bad)


def test_boundary_speeds_under_third_order_limits_are_refused(example2_constant):
    robot, path, cons = example2_constant
    jerk = rt.JointJerkLimits([100.0, 100.0, 100.0])
    with pytest.raises(ConstraintError, match="third-order .* not supported yet"):
        rt.time_optimal(robot, path, (*cons, jerk), 200, sd_start=0.2)


def test_problem_file_speeds(tmp_path):
    text = (rt.load_problem("example2").source.read_text()
            .replace("[path]", "[path]\nstart_speed = 0.4\nend_speed = 0.2"))
    problem_file = tmp_path / "moving.toml"
    problem_file.write_text(text)
    problem = rt.load_problem(problem_file)
    assert (problem.path.start_speed, problem.path.end_speed) == (0.4, 0.2)
    solution = rt.solve(problem, grid_points=300)
    np.testing.assert_allclose(_speeds(solution.result), [0.4, 0.2], atol=1e-9)
    report = solution.report.to_dict()
    assert (report["start_speed"], report["end_speed"]) == (0.4, 0.2)
    for value, match in (("-1.0", "is a path speed sd and must be >= 0"),
                         ('"fast"', "must be a number")):
        problem_file.write_text(text.replace("start_speed = 0.4", f"start_speed = {value}"))
        with pytest.raises(ProblemFileError, match=f"path.start_speed {match}"):
            rt.load_problem(problem_file)
    problem_file.write_text(text.replace("start_speed = 0.4", "start_speed = 40.0"))
    assert main(["solve", str(problem_file), "--grid-points", "200"]) == EXIT_INFEASIBLE


def test_the_cli_refuses_a_speed_above_the_limit_in_one_line(tmp_path):
    text = rt.load_problem("example2").source.read_text().replace(
        "[path]", "[path]\nstart_speed = 40.0")
    problem_file = tmp_path / "too_fast.toml"
    problem_file.write_text(text)
    run = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "solve", str(problem_file),
                          "--grid-points", "200"], capture_output=True, text=True, timeout=300)
    assert run.returncode == EXIT_INFEASIBLE
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr
    assert "start speed 40 m/s lies above" in run.stderr and "(path.start_speed)" in run.stderr


# ------------------------------------------------------------------ re-timing

@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.5, 0.75, 0.97])
def test_retiming_from_a_state_of_the_optimal_profile_is_its_rest(example1, fraction):
    parts, result = example1
    t = fraction * result.duration_s
    again = retime(result, t=t)
    assert abs(again.duration_s - (result.duration_s - t)) < 1e-6
    state = state_at(result, t)
    s0, sd0, _ = again.profile.sample(np.array([0.0]))
    assert abs(s0[0]) < 1e-12 and abs(sd0[0] - state.sd_m_per_s) < 1e-9
    # the rest of the motion is the same motion: joint angles at the same remaining times
    tau = np.linspace(0.0, again.duration_s, 7)
    np.testing.assert_allclose(again.trajectory.sample(tau).q,
                               result.trajectory.sample(t + tau).q, atol=1e-6)
    assert isinstance(again.trajectory.path, TailJointPath)
    assert again.trajectory.path.offset_m == pytest.approx(state.s_m)
    assert again.max_ratio <= 1.001


@robot_data
def test_retiming_on_the_panda_and_afresh_from_the_path(panda_line):
    robot, path, cons = panda_line
    result = rt.time_optimal(robot, path, cons, 200)
    for fraction in (0.2, 0.5, 0.8):
        t = fraction * result.duration_s
        assert abs(retime(result, t=t).duration_s - (result.duration_s - t)) < 1e-6
        assert abs(retime(result, t=t, check=False).duration_s
                   - (result.duration_s - t)) < 1e-6
    state = state_at(result, 0.5 * result.duration_s)
    fresh = retime(robot, path, cons, s=state.s_m, sd=state.sd_m_per_s, grid_points=1000)
    assert abs(fresh.duration_s - 0.5 * result.duration_s) < 2e-4 * result.duration_s
    # a slower state (after a speed override) takes longer than the plan's rest
    slow = retime(result, s=state.s_m, sd=0.5 * state.sd_m_per_s)
    assert slow.duration_s > 0.5 * result.duration_s
    assert slow.max_ratio <= 1.001 and slow.controller.max_ratio() <= 1.001


def test_retiming_refusals(example1):
    parts, result = example1
    with pytest.raises(OptionError, match="without the check"):
        _ = retime(result, t=0.5 * result.duration_s, check=False).max_ratio
    with pytest.raises(OptionError, match=r"must lie in the motion"):
        retime(result, t=result.duration_s + 1.0)
    with pytest.raises(OptionError, match="give t"):
        retime(result)
    with pytest.raises(OptionError, match="not both"):
        retime(result, t=0.1, s=0.1, sd=0.1)
    with pytest.raises(BoundarySpeedError, match="lies above the speed limit") as exc:
        retime(result, s=0.2, sd=30.0)
    assert exc.value.end == "state" and exc.value.s_m == pytest.approx(0.2)
    with pytest.raises(BoundarySpeedError, match="must lie on the path"):
        retime(result, s=0.6, sd=0.1)
    with pytest.raises(OptionError, match="give the joint path"):
        retime(parts.robot, s=0.1, sd=0.1)


def test_the_cli_retimes_from_a_state(tmp_path, capsys):
    out = tmp_path / "rest.json"
    assert main(["solve", "example1", "--grid-points", "200", "--from-s", "0.2", "--from-sd",
                 "0.3", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["from_s"] == pytest.approx(0.2) and data["start_speed"] == pytest.approx(0.3)
    assert data["max_path_error_m"] < 1e-6 and data["max_torque_ratio"] <= 1.001
    assert all(sw["s_m"] > 0.2 for sw in data["switches"])
    assert "re-timed from     s = 0.200000 m" in capsys.readouterr().out
    assert main(["solve", "example1", "--from-s", "0.2"]) == EXIT_BAD_INPUT
    assert "go together" in capsys.readouterr().err
    assert main(["solve", "example1", "--from-s", "0.2", "--from-sd", "30"]) == EXIT_INFEASIBLE
    assert "cannot re-time from the state s = 0.2 m" in capsys.readouterr().err


def test_the_cli_retimes_a_joint_waypoint_path_from_a_state(tmp_path, capsys):
    out = tmp_path / "rest.json"
    assert main(["solve", "joint_waypoints", "--grid-points", "200", "--from-s", "0.1",
                 "--from-sd", "0", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["from_s"] == pytest.approx(0.1) and data["path_parameter_unit"] == "rad"
    assert data["path"].startswith("joint-space spline through ")
    assert data["path"].endswith(", the rest from s = 0.1000")
    assert data["max_torque_ratio"] <= 1.001


# ------------------------------------------------------------------ stops

@pytest.mark.parametrize("fraction", [0.1, 0.4, 0.6, 0.9])
def test_the_stop_meets_the_plan_and_keeps_every_limit(example1, fraction):
    parts, result = example1
    t = fraction * result.duration_s
    stop = stop_along_path(result, t=t)
    planned = result.profile.sample(np.array([t]))
    start = stop.profile.sample(np.array([0.0]))
    assert abs(start[0][0] - planned[0][0]) < 1e-12 and abs(start[1][0] - planned[1][0]) < 1e-9
    end = stop.profile.sample(np.array([stop.stop_time_s]))
    assert end[1][0] < 1e-9 and end[0][0] == pytest.approx(stop.s_stop_m)
    assert stop.max_ratio <= 1.001
    # the stop never takes longer, nor goes farther, than the plan's own rest of the motion
    assert stop.stop_time_s <= result.duration_s - t + 1e-9
    assert stop.s_stop_m <= parts.joint_path.length + 1e-12
    # the braking profile is the fastest: at every s it is at or below the planned speed (on
    # the plan's own deceleration they are one curve: equal to the sampling's accuracy)
    s = np.linspace(stop.state.s_m, stop.s_stop_m, 50)[1:-1]
    tb = np.linspace(0.0, stop.stop_time_s, 4000)
    sb, sdb, _ = stop.profile.sample(tb)
    tp = np.linspace(0.0, result.duration_s, 20000)
    sp, sdp, _ = result.profile.sample(tp)
    assert np.all(np.interp(s, sb, sdb) <= np.interp(s, sp, sdp) + 1e-5 * sdp.max())


def test_the_stop_of_a_single_joint_is_the_closed_form(robot):
    """One joint moving on a straight joint path under an acceleration limit a: from sd0 the
    stop takes sd0 / a and covers sd0^2 / (2 a)."""
    path = WaypointJointPath([[0.0, 0.5, 0.5], [1.0, 0.5, 0.5]])
    a, v = 2.0, 1.0
    cons = (JointAccelerationLimits([a, 10.0, 10.0]), JointVelocityLimits([v, 5.0, 5.0]))
    result = rt.time_optimal(robot, path, cons, 500)
    np.testing.assert_allclose(result.duration_s, 1.0 / v + v / a, rtol=1e-6)   # trapezoid
    for t in (0.3, 0.9):
        stop = stop_along_path(result, t=t)
        sd0 = stop.state.sd_m_per_s
        np.testing.assert_allclose(stop.stop_time_s, sd0 / a, rtol=1e-7)
        np.testing.assert_allclose(stop.stop_distance_m, sd0 ** 2 / (2 * a), rtol=1e-7)
        assert stop.controller.ratios["joint_acceleration"] <= 1.001
    direct = stop_along_path(robot, path, cons, s=0.2, sd=1.0, grid_points=200)
    np.testing.assert_allclose(direct.stop_time_s, 0.5, rtol=1e-7)


def test_a_stop_beyond_the_path_or_after_the_motion_is_refused(robot, example1):
    path = WaypointJointPath([[0.0, 0.5, 0.5], [0.1, 0.5, 0.5]])
    cons = (JointAccelerationLimits([1.0, 1.0, 1.0]),)
    with pytest.raises(BoundarySpeedError, match="reaches the path's end") as exc:
        stop_along_path(robot, path, cons, s=0.05, sd=1.0, grid_points=100)
    assert exc.value.reason == "cannot_slow"
    _, result = example1
    with pytest.raises(OptionError, match="must lie in the motion"):
        stop_along_path(result, t=2 * result.duration_s)
    at_rest = stop_along_path(result, t=0.0)
    assert at_rest.stop_time_s == 0.0 and at_rest.stop_distance_m == 0.0


def test_the_stop_command(tmp_path, capsys):
    out, fig = tmp_path / "stop.json", tmp_path / "stop.png"
    assert main(["stop", "example1", "--at", "0.4", "--grid-points", "200", "--json", str(out),
                 "--plot", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "stopping time" in text and "stopping distance" in text
    data = json.loads(out.read_text())
    assert data["t_s"] == 0.4 and 0.0 < data["stop_time_s"] and data["max_ratio"] <= 1.001
    assert data["s_stop"] == pytest.approx(data["s"] + data["stop_distance"])
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["stop", "example1", "--at", "9"]) == EXIT_BAD_INPUT
    assert "outside the planned motion" in capsys.readouterr().err
    assert main(["stop", "example1", "--at", "0.4", "--plot", str(tmp_path / "x.txt")]) == \
        EXIT_BAD_INPUT


# ------------------------------------------------------------------ the pieces

def test_a_restricted_plane_is_the_same_plane(example1):
    _, result = example1
    plane = result.profile.plane
    s0 = 0.123456
    rest = plane.restricted(s0)
    s = np.linspace(0.0, rest.length, 97)
    for got, want in zip(rest.coefficients(s), plane.coefficients(s + s0)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rest.mvc(s), plane.mvc(s + s0), rtol=1e-10)
    assert rest.length == pytest.approx(plane.length - s0) and rest.offset == s0
    assert rest.restricted(0.1).offset == pytest.approx(s0 + 0.1)


def test_a_tail_path_is_the_path_shifted(reference_paths):
    path = reference_paths["example1"]
    tail = TailJointPath(path, 0.2)
    s = np.linspace(0.0, tail.length, 11)
    for got, want in zip(tail.derivatives(s), path.derivatives(s + 0.2)):
        np.testing.assert_array_equal(got, want)
    assert TailJointPath(tail, 0.1).offset_m == pytest.approx(0.3)
    with pytest.raises(rt.PathGeometryError, match="outside"):
        TailJointPath(path, path.length)


def test_the_readme_block_runs(tmp_path):
    from readme_blocks import run_doc_block

    out = run_doc_block("python-api.md", 4, tmp_path, timeout=300)
    assert "moving ends" in out and "stop from t = 0.4 s" in out


def test_the_stop_mirrors_the_start_where_the_base_joint_binds(robot, reference_paths):
    """A closed form on the reference arm: without gravity the base joint's coordinate is
    cyclic, so its torque is the rate of its generalized momentum p1 (tau1 = dp1/dt). Where
    |tau1| <= T1 binds both while accelerating from rest and while braking, p1 grows by T1 per
    second and falls by T1 per second: the fastest stop from the state at t takes t again."""
    path = reference_paths["example1"]
    plan = rt.time_optimal(robot, path, [ConstantTorqueLimits([50.0, 30.0, 10.0])], 200)
    for t in (0.2, 0.3, 0.4, 0.5):
        stop = stop_along_path(plan, t=t)
        assert abs(stop.stop_time_s - t) < 1e-8
        binding = np.abs(stop.check.tau[:, 0]) / 50.0
        assert binding.min() > 0.999   # joint 1 at its limit all the way


# ------------------------------------------------------------------ chained segments

def _chain_problem(tmp_path, extra: str = "", segments: str | None = None) -> rt.Problem:
    text = (REPO_EXAMPLES / "example1_chain.toml").read_text()
    if segments is not None:
        head = text[:text.index("[[path.segments]]")]
        text = head + segments + text[text.index("[initial]"):]
    text = text.replace('kind = "segments"', 'kind = "segments"\n' + extra)
    path = tmp_path / "chain.toml"
    path.write_text(text)
    return rt.load_problem(path)


REPO_EXAMPLES = __import__("pathlib").Path(__file__).resolve().parent.parent / "examples"


def test_a_chain_equals_one_path_through_the_same_points(tmp_path, robot):
    """Two collinear lines are example 1's line; line, quarter circle, line is the waypoints
    path through the same corner with a blend of that radius."""
    lines = _chain_problem(tmp_path, segments=(
        '[[path.segments]]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.25\n'
        '[[path.segments]]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.25\n'))
    one = rt.solve(rt.load_problem("example1"), grid_points=1000).report.duration_s
    assert abs(rt.solve(lines, grid_points=1000).report.duration_s - one) < 1e-9
    chain = rt.solve(_chain_problem(tmp_path), grid_points=1000)
    q0 = np.array([0.12, 0.406, 0.659])
    start = robot.fk(q0)
    corner = start + [0.0, -0.4]
    blended = rt.BlendedWaypointPath(start, [corner, corner + [-0.4, 0.0]], 0.2)
    joint_path = rt.resolve(robot, blended, q0)
    single = rt.time_optimal(robot, joint_path, chain.parts.constraints, 1000)
    assert abs(chain.report.duration_s / single.duration_s - 1.0) < 1e-6
    table = chain.report.segments
    assert [row["kind"] for row in table] == ["line", "arc", "line"]
    assert table[0]["t_start_s"] == 0.0 and table[-1]["t_end_s"] == pytest.approx(
        chain.report.duration_s, abs=1e-9)
    assert sum(row["duration_s"] for row in table) == pytest.approx(chain.report.duration_s)


def test_a_chain_agrees_with_toppra(tmp_path):
    problem = replace_limits(_chain_problem(tmp_path))
    ours = rt.solve(problem, grid_points=1000).report.duration_s
    theirs = rt.solve(problem, solver="toppra", grid_points=4000).report.duration_s
    assert abs(ours / theirs - 1.0) < 2e-3


def replace_limits(problem):
    from dataclasses import replace

    return replace(problem, limits_kind="constant")


def test_stopping_between_segments(tmp_path):
    passing = rt.solve(_chain_problem(tmp_path), grid_points=500)
    stopping = rt.solve(_chain_problem(tmp_path, "stop_between = true"), grid_points=500)
    assert stopping.report.duration_s > passing.report.duration_s
    table = stopping.report.segments
    joints = [row["s_end_m"] for row in table[:-1]]
    s, sd, _ = stopping.result.profile.sample(
        np.array([row["t_end_s"] for row in table[:-1]]))
    np.testing.assert_allclose(s, joints, atol=1e-9)
    assert np.all(sd < 1e-9)      # at rest at every joint
    # each piece is the time-optimal motion of that segment alone, from rest to rest
    robot, path, cons = stopping.parts.robot, stopping.parts.joint_path, stopping.parts.constraints
    alone = rt.time_optimal(robot, TailJointPath(path, joints[0], joints[1]), cons, 500)
    assert abs(table[1]["duration_s"] - alone.duration_s) < 1e-9
    assert stopping.result.max_ratio <= 1.001 and stopping.result.controller.max_ratio() <= 1.001


def test_a_chain_with_a_corner_is_refused_unless_it_stops(tmp_path):
    corner = ('[[path.segments]]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.2\n'
              '[[path.segments]]\nkind = "line"\ndirection = [-1.0, 0.0]\nlength = 0.2\n')
    with pytest.raises(rt.PathGeometryError, match="turns by 90 deg there") as exc:
        rt.solve(_chain_problem(tmp_path, segments=corner), grid_points=200)
    assert exc.value.s_m == pytest.approx(0.2)
    stops = rt.solve(_chain_problem(tmp_path, "stop_between = true", segments=corner),
                     grid_points=200)
    assert stops.report.segments[1]["t_start_s"] > 0.0


@pytest.mark.parametrize("segments, match", [
    ('[[path.segments]]\nkind = "line"\nstart = [1.0, 0.6]\ndirection = [0.0, -1.0]\n'
     'length = 0.2\n', "remove start"),
    ('[[path.segments]]\nkind = "lyne"\ndirection = [0.0, -1.0]\nlength = 0.2\n',
     "did you mean 'line'"),
    ('[[path.segments]]\nkind = "line"\ndirektion = [0.0, -1.0]\nlength = 0.2\n',
     "did you mean 'direction'"),
    ('[[path.segments]]\nkind = "line"\ncenter = [0.0, 0.0]\nlength = 0.2\n',
     "path.center is for arcs"),
    ('[[path.segments]]\ndirection = [0.0, -1.0]\nlength = 0.2\n', "missing key kind"),
])
def test_bad_segments_are_refused_in_one_line(tmp_path, segments, match):
    with pytest.raises(ProblemFileError, match=match):
        _chain_problem(tmp_path, segments=segments)


def test_chain_keys_on_the_path_table_are_refused(tmp_path):
    with pytest.raises(ProblemFileError, match="belongs in a \\[\\[path.segments\\]\\] table"):
        _chain_problem(tmp_path, "length = 0.3")
    with pytest.raises(ProblemFileError, match="needs the segments"):
        _chain_problem(tmp_path, segments="")


def test_stops_in_python(example2_constant):
    robot, path, cons = example2_constant
    stopped = rt.time_optimal(robot, path, cons, 300, stops=[0.2])
    first = rt.time_optimal(robot, TailJointPath(path, 0.0, 0.2), cons, 300)
    second = rt.time_optimal(robot, TailJointPath(path, 0.2), cons, 300)
    assert abs(stopped.duration_s - first.duration_s - second.duration_s) < 1e-12
    with pytest.raises(OptionError, match="strictly inside the path"):
        rt.time_optimal(robot, path, cons, 300, stops=[0.3, 0.2])


def test_a_moving_start_is_simulated_from_its_velocity(example2_constant, line):
    """Forward dynamics (Pinocchio's ABA) from q0 moving at q'(0) sd_start, driven by the
    planned torques, follows the plan."""
    from redundant_toc.simulation import simulate

    robot, _, cons = example2_constant
    q0 = np.array([0.12, 0.406, 0.659])
    path = rt.resolve(robot, line, q0)
    plan = rt.time_optimal(robot, path, cons, 500, sd_start=0.4, sd_end=0.2)
    run = simulate(plan.trajectory, line)
    assert run.max_joint_error_rad < 1e-6


def test_a_chain_of_joint_paths(robot):
    """Two straight joint paths in one direction are the straight joint path through both; a
    corner is refused unless the motion stops there."""
    from redundant_toc.paths.chain import ChainedJointPath

    cons = (ConstantTorqueLimits([50.0, 30.0, 10.0]),)
    a = WaypointJointPath([[0.1, 0.4, 0.6], [0.3, 0.5, 0.7]])
    b = WaypointJointPath([[0.3, 0.5, 0.7], [0.5, 0.6, 0.8]])
    chain = ChainedJointPath([a, b])
    whole = WaypointJointPath([[0.1, 0.4, 0.6], [0.5, 0.6, 0.8]])
    assert chain.length == pytest.approx(whole.length) and chain.joints == (a.length,)
    np.testing.assert_allclose(chain.q(np.linspace(0, chain.length, 9)),
                               whole.q(np.linspace(0, whole.length, 9)), atol=1e-12)
    ours = rt.time_optimal(robot, chain, cons, 400).duration_s
    assert abs(ours - rt.time_optimal(robot, whole, cons, 400).duration_s) < 1e-9
    turn = WaypointJointPath([[0.3, 0.5, 0.7], [0.3, 0.7, 0.7]])
    with pytest.raises(rt.PathGeometryError, match="q' jumps there"):
        ChainedJointPath([a, turn])
    stopping = ChainedJointPath([a, turn], check_c1=False)
    result = rt.time_optimal(robot, stopping, cons, 400, stops=stopping.joints)
    assert result.max_ratio <= 1.001 and result.controller.max_ratio() <= 1.001
