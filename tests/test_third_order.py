"""Third-order limits (joint jerk, torque rate): the solver, the stream a 1 kHz controller plays,
and the robot's-eye check -- against closed forms, finite differences, Pinocchio called
directly, the second-order optimum and toppra."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from marks import robot_data as needs_robot_data

import redundant_toc as rt
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.errors import ConstraintError, PathGeometryError, ProblemFileError
from redundant_toc.io.problem import load_problem, problem_from_dict
from redundant_toc.io.trajectory_file import read_trajectory, write_trajectory
from redundant_toc.paths.joint import JointPath
from redundant_toc.pipeline import build, solve
from redundant_toc.timing.third_order import graded_grid

FRANKA_ACC = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
FRANKA_JERK = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
H = 1e-3   # the controller's period, s


@pytest.fixture(scope="module")
def franka_line():
    return solve(load_problem("panda_line_franka"))


@pytest.fixture(scope="module")
def moveit_line():
    return solve(load_problem("panda_line_moveit"))


@pytest.fixture(scope="module")
def rate_example1():
    return solve(load_problem("example1_torque_rate"))


def _limit(constraints, kind):
    return next((c for c in constraints if c.kind == kind), None)


def _controller_ratios(robot, constraints, q):
    """What a 1 kHz controller sees, computed here from the streamed q alone: backward
    differences with the arm held at rest before and after; torques by pinocchio.rnea called
    directly at the central differences; torque rates by their differences."""
    held = np.vstack([q[:1]] * 3 + [q] + [q[-1:]] * 3)
    v = np.diff(held, axis=0) / H
    a = np.diff(held, 2, axis=0) / H ** 2
    j = np.diff(held, 3, axis=0) / H ** 3
    qc, vc = held[1:-1], (held[2:] - held[:-2]) / (2 * H)
    model, data = robot.model, robot.model.createData()
    tau = np.array([pin.rnea(model, data, x, y, z) for x, y, z in zip(qc, vc, a)])
    out = {}
    for kind, value in (("joint_velocity", v), ("joint_acceleration", a), ("joint_jerk", j),
                        ("torque_rate", np.diff(tau, axis=0) / H)):
        c = _limit(constraints, kind)
        if c is not None:
            out[kind] = float(np.max(np.abs(value) / c.limits))
    torque = _limit(constraints, "torque")
    lo, hi = torque.bounds(qc, vc)
    out["torque"] = float(np.max(np.abs(tau - 0.5 * (lo + hi)) / (0.5 * (hi - lo))))
    return out


@needs_robot_data
@pytest.mark.parametrize("which", ["franka_line", "moveit_line"])
def test_panda_stream_keeps_every_limit_seen_by_a_controller(which, request, tmp_path):
    sol = request.getfixturevalue(which)
    assert sol.report.solver == "slp"
    out = tmp_path / "stream.csv"
    rows = write_trajectory(sol.trajectory, out, 1000.0)
    data = read_trajectory(out)
    K = data["t"].shape[0]
    assert rows == K == math.ceil(sol.report.duration_s * 1000) + 1
    np.testing.assert_array_equal(data["t"], np.arange(K) / 1000.0)   # t_k = k / rate exactly
    ratios = _controller_ratios(sol.parts.robot, sol.parts.constraints, data["q"])
    kinds = {"torque", "joint_velocity", "joint_acceleration", "joint_jerk"}
    assert kinds <= set(ratios)
    assert max(ratios.values()) <= 1.001, ratios
    # the package's own controller view agrees with this independent one
    for kind, value in ratios.items():
        assert sol.report.controller_check["ratios"][kind]["max_ratio"] == pytest.approx(
            value, rel=1e-6, abs=1e-9)


@needs_robot_data
def test_franka_stream_keeps_the_torque_rate(franka_line):
    q = franka_line.result.trajectory
    stream = write_and_read(franka_line, "csv")
    ratios = _controller_ratios(franka_line.parts.robot, franka_line.parts.constraints,
                                stream["q"])
    assert 0.9 < ratios["torque_rate"] <= 1.001       # it binds, and it holds
    assert franka_line.report.max_torque_rate_ratio <= 1.001
    assert q.duration_s == franka_line.report.duration_s


def write_and_read(sol, ext, rate=1000.0, folder=None):
    import tempfile
    from pathlib import Path

    folder = Path(folder or tempfile.mkdtemp())
    path = folder / f"stream.{ext}"
    write_trajectory(sol.trajectory, path, rate)
    return read_trajectory(path)


@needs_robot_data
def test_stream_columns_are_consistent_and_tau_is_rnea(franka_line):
    data = write_and_read(franka_line, "npz")
    q, qd, qdd, tau = data["q"], data["qd"], data["qdd"], data["tau"]
    jerk = _limit(franka_line.parts.constraints, "joint_jerk").limits
    # q_{k+1} - q_k - qd_k h - qdd_k h^2 / 2 is the jerk's share, at most J h^3 / 6
    rest = q[1:] - q[:-1] - qd[:-1] * H - qdd[:-1] * H ** 2 / 2
    assert np.all(np.abs(rest) <= jerk * H ** 3 / 6 * (1 + 1e-6) + 1e-12)
    model = franka_line.parts.robot.model
    data_ = model.createData()
    rnea = np.array([pin.rnea(model, data_, a, b, c) for a, b, c in zip(q, qd, qdd)])
    np.testing.assert_allclose(tau, rnea, rtol=0, atol=1e-9)


@needs_robot_data
def test_rest_at_both_ends_and_on_the_path(franka_line):
    data = write_and_read(franka_line, "csv")
    for k in (0, -1):   # at rest, to rounding
        assert abs(data["sd"][k]) <= 1e-12 and abs(data["sdd"][k]) <= 1e-12
        assert np.all(np.abs(data["qd"][k]) <= 1e-12) and np.all(np.abs(data["qdd"][k]) <= 1e-12)
    parts = franka_line.parts
    err = np.linalg.norm(parts.robot.fk_many(data["q"]) - parts.task_path.position(data["s"]),
                         axis=1)
    assert err.max() <= 1e-6
    # the accelerations are continuous: no jump between rows beyond the jerk limit's
    jerk = _limit(parts.constraints, "joint_jerk").limits
    assert np.all(np.abs(np.diff(data["qdd"], axis=0)) <= jerk * H * 1.001)


@needs_robot_data
def test_durations_against_the_second_order_bound(franka_line, moveit_line):
    for sol in (franka_line, moveit_line):
        assert sol.report.duration_s >= sol.report.second_order_bound_s
    # without the torque-rate limit (libfranka's jerk alone): within 3 % of the bound
    problem = load_problem("panda_line_franka")
    parts = build(problem)
    parts = replace(parts, constraints=tuple(c for c in parts.constraints
                                             if not isinstance(c, rt.TorqueRateLimits)))
    jerk_only = solve(problem, parts=parts).report
    assert 1.0 <= jerk_only.duration_s / jerk_only.second_order_bound_s <= 1.03
    assert moveit_line.report.duration_s / moveit_line.report.second_order_bound_s <= 1.06
    # and far below what toppra gives under MoveIt's conservative accelerations
    second = [c for c in moveit_line.parts.constraints if c.order < 3]
    peer = rt.time_optimal(moveit_line.parts.robot, moveit_line.parts.joint_path, second,
                           grid_points=2000, solver="toppra").duration_s
    assert franka_line.report.duration_s <= 0.55 * peer


@needs_robot_data
def test_huge_jerk_limits_give_the_second_order_duration():
    parts = build(load_problem("panda_line"))
    base = list(parts.constraints) + [rt.JointAccelerationLimits(FRANKA_ACC)]
    second = rt.time_optimal(parts.robot, parts.joint_path, base).duration_s
    third = rt.time_optimal(parts.robot, parts.joint_path,
                            base + [rt.JointJerkLimits(FRANKA_JERK * 1e9)])
    assert third.solver == "slp"
    assert third.duration_s >= second * (1 - 1e-9)
    assert (third.duration_s - second) / second <= 1e-6


def s_curve_time(D: float, A: float, J: float) -> float:
    """Rest-to-rest over D with |qdd| <= A and |qddd| <= J (no velocity limit): jerk up, a
    constant acceleration, jerk down, then the mirror image."""
    t_acc = (A / J + math.sqrt((A / J) ** 2 + 4 * D / A)) / 2
    assert t_acc >= 2 * A / J   # the constant-acceleration phase exists
    return 2 * t_acc


@pytest.mark.parametrize("A, J", [(4.0, 50.0), (2.0, 400.0)])
def test_one_joint_against_the_closed_form_s_curve(A, J):
    robot = rt.RobotModel("three_link_planar")
    q0 = np.array([0.1, 0.4, 0.6])
    path = rt.WaypointJointPath([q0, q0 + [0.8, 0.0, 0.0]])
    cons = [rt.JointAccelerationLimits([A, 1e3, 1e3]), rt.JointJerkLimits([J, 1e6, 1e6])]
    result = rt.time_optimal(robot, path, cons, grid_points=1000)
    exact = s_curve_time(0.8, A, J)
    assert exact * (1 - 1e-9) <= result.duration_s <= exact * (1 + 2e-4)
    # the sampled jerk is at its limit during the ramps and the acceleration at its limit
    sample = result.trajectory.resample(5000.0)
    assert np.max(np.abs(sample.qddd[:, 0])) == pytest.approx(J, rel=1e-3)
    assert np.max(np.abs(sample.qdd[:, 0])) == pytest.approx(A, rel=1e-3)


def test_reference_arm_torque_rate_ramps(rate_example1):
    report = rate_example1.report
    bang = solve(load_problem("example1")).report
    assert report.solver == "slp"
    assert report.second_order_bound_s == pytest.approx(bang.duration_s, rel=1e-9)
    assert bang.duration_s < report.duration_s < 1.2 * bang.duration_s
    cc = report.controller_check["ratios"]
    assert cc["torque_rate"]["max_ratio"] <= 1.001 and cc["torque"]["max_ratio"] <= 1.001
    assert 0.95 < report.max_torque_rate_ratio <= 1.001
    # the torques are continuous: between 1 kHz rows they move at most 500 N*m/s * 1 ms
    data = write_and_read(rate_example1, "csv")
    assert np.max(np.abs(np.diff(data["tau"], axis=0))) <= 500.0 * H * 1.001


def test_torque_rate_is_the_derivative_of_the_torque(rate_example1):
    traj = rate_example1.trajectory
    prof = traj.profile
    # between the node times the motion is smooth: compare there with central differences
    t_mid = 0.5 * (prof.profile.t[1:] + prof.profile.t[:-1])[5:-5:7]
    dt = 1e-6
    tau = lambda t: traj.sample(t).tau  # noqa: E731
    fd = (tau(t_mid + dt) - tau(t_mid - dt)) / (2 * dt)
    np.testing.assert_allclose(traj.sample(t_mid).tau_rate, fd, rtol=1e-4, atol=1e-3)


@needs_robot_data
def test_path_coefficient_rates_against_differences():
    arm = rt.RobotModel("example-robot-data:panda", "panda_hand_tcp", task="position",
                        locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    path = rt.WaypointJointPath([[0, -0.3, 0, -2, 0, 1.7, 0.785],
                                 [0.3, -0.1, 0.2, -1.8, 0.1, 1.9, 0.6],
                                 [0.5, 0.2, 0.1, -1.5, 0.3, 1.5, 0.9]])
    s = np.linspace(0.05, path.length - 0.05, 7)
    d = compute_path_dynamics(arm, path, s)
    da, db, dc = arm.coefficient_rates(d.q, d.dq, d.ddq, path.third_derivative(s))
    h = 1e-6
    plus, minus = compute_path_dynamics(arm, path, s + h), compute_path_dynamics(arm, path, s - h)
    for name, analytic in (("a", da), ("b", db), ("c", dc)):
        fd = (getattr(plus, name) - getattr(minus, name)) / (2 * h)
        np.testing.assert_allclose(analytic, fd, rtol=1e-6, atol=1e-6)
    rng = np.random.default_rng(3)
    q, v, a, j = (rng.normal(size=(3, 7)) for _ in range(4))
    motion = lambda t: arm.rnea_many(q + v * t + a * t * t / 2 + j * t ** 3 / 6,  # noqa: E731
                                     v + a * t + j * t * t / 2, a + j * t)
    fd = (motion(h) - motion(-h)) / (2 * h)
    np.testing.assert_allclose(arm.torque_rate_many(q, v, a, j), fd, rtol=1e-6, atol=1e-6)


def test_default_third_derivative_matches_the_spline():
    path = rt.WaypointJointPath([[0, 0, 0], [0.3, 0.1, 0.2], [0.5, -0.2, 0.4], [0.9, 0.1, 0.1],
                                 [1.0, 0.3, 0.0]])
    s = np.concatenate((np.linspace(0.0, path.length, 301), path.kinks,
                        np.array(path.kinks) - 1e-9))
    np.testing.assert_allclose(JointPath.third_derivative(path, s), path.third_derivative(s),
                               rtol=0, atol=1e-7)


def test_profile_is_continuous_and_its_duration_decreased(rate_example1):
    prof = rate_example1.trajectory.profile
    assert all(b <= a * (1 + 1e-15) for a, b in zip(prof.history, prof.history[1:]))
    jp = prof.profile
    t = jp.t[1:-1]
    before, after = jp.sample3(t - 1e-12), jp.sample3(t + 1e-12)
    for k in range(3):  # s, sd, sdd continuous at the node times (sddd jumps)
        np.testing.assert_allclose(before[k], after[k], rtol=0, atol=1e-9)
    assert np.all(np.diff(jp.t) > 0)


def test_graded_grid_brackets_kinks_and_reaches_the_ends():
    s, ds = graded_grid(0.6, 101, inner=(0.3,), end_levels=40, nodes=(0.1234,))
    assert s[0] == 0.0 and s[-1] == 0.6 and np.all(ds > 0)
    assert ds.sum() == pytest.approx(0.6, rel=1e-15)
    assert 0.1234 in s
    assert np.any(np.isclose(s, 0.3 - 6e-10, rtol=0, atol=1e-15))
    assert ds[0] == pytest.approx(ds[-1]) and ds[0] <= 1e-12 * 0.6 * 2


@needs_robot_data
def test_circular_blends_are_refused_with_jerk_limits():
    parts = build(load_problem("panda_waypoints"))
    cons = list(parts.constraints) + [rt.JointJerkLimits(FRANKA_JERK)]
    with pytest.raises(PathGeometryError, match="clothoid") as info:
        rt.time_optimal(parts.robot, parts.joint_path, cons)
    assert 0.0 < info.value.s_m < parts.joint_path.length and info.value.q_rad is not None
    assert "\n" not in str(info.value)


def test_toppra_and_slp_refusals():
    robot = rt.RobotModel("three_link_planar")
    path = rt.WaypointJointPath([[0.1, 0.4, 0.6], [0.5, 0.2, 0.9]])
    torque = rt.ConstantTorqueLimits([50.0, 30.0, 10.0])
    with pytest.raises(ConstraintError, match="toppra"):
        rt.time_optimal(robot, path, [torque, rt.JointJerkLimits([100.0] * 3)], solver="toppra")
    with pytest.raises(ConstraintError, match="third-order constraint"):
        rt.time_optimal(robot, path, [torque], solver="slp")
    with pytest.raises(ConstraintError, match="acceleration"):
        rt.time_optimal(robot, path, [rt.JointJerkLimits([100.0] * 3)])
    with pytest.raises(ConstraintError):
        rt.JointJerkLimits([100.0, -1.0, 5.0])


def _toml(extra: dict) -> dict:
    base = {"path": {"kind": "line", "direction": [0.0, -1.0], "length": 0.5},
            "initial": {"joint_angles": [0.12, 0.406, 0.659]},
            "torque_limits": {"kind": "constant", "limits": [50.0, 30.0, 10.0]}}
    base.update(extra)
    return base


@pytest.mark.parametrize("extra, match", [
    ({"jerk_limits": {"limits": [100.0, -5.0, 100.0]}}, "jerk_limits.limits must be positive"),
    ({"jerk_limits": {}}, r"\[jerk_limits\] needs limits"),
    ({"torque_rate_limits": {"limits": [1.0, 2.0]}}, "torque_rate_limits.limits has 2 values"),
    ({"jerk_limits": {"limits": [100.0] * 3}, "solver": {"method": "toppra"}}, "toppra"),
    ({"robot": {"apply_scaling_factors": True}}, "robot.joint_limits"),
    ({"acceleration_limits": {"limit": [1.0] * 3}}, "did you mean 'limits'"),
])
def test_problem_file_refusals(extra, match):
    with pytest.raises(ProblemFileError, match=match):
        solve(problem_from_dict(_toml(extra)))


def test_problem_file_tables_override_and_solve():
    problem = problem_from_dict(_toml({"jerk_limits": {"limits": [400.0, 400.0, 400.0]},
                                       "acceleration_limits": {"limits": [5.0, 8.0, 20.0]}}))
    sol = solve(problem, grid_points=300)
    assert sol.report.solver == "slp"
    assert sol.report.max_jerk_ratio <= 1.001 and sol.report.max_acceleration_ratio <= 1.001
    assert "joint jerk" in sol.report.jerk_limits


@needs_robot_data
def test_cli_writes_a_joint_trajectory_rosbags_reads_back(tmp_path):
    from rosbags.typesys import Stores, get_typestore

    from redundant_toc.io.ros_trajectory import joint_trajectory_message, read_joint_trajectory_yaml

    out, js = tmp_path / "panda.yaml", tmp_path / "panda.json"
    run = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "solve", "panda_line_franka",
                          "--trajectory", str(out), "--json", str(js)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "controller view" in run.stdout and "second-order bound" in run.stdout
    report = json.loads(js.read_text())
    assert report["solver"] == "slp" and report["max_jerk_ratio"] <= 1.001
    msg = read_joint_trajectory_yaml(out)
    assert msg["joint_names"] == [f"panda_joint{k}" for k in range(1, 8)]
    K = msg["t"].shape[0]
    assert K == report["controller_check"]["rows"]
    np.testing.assert_array_equal(msg["nanosec"] + 10 ** 9 * msg["sec"],
                                  np.arange(K, dtype=np.int64) * 10 ** 6)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    message = joint_trajectory_message(msg, ts)
    typename = "trajectory_msgs/msg/JointTrajectory"
    back = ts.deserialize_cdr(ts.serialize_cdr(message, typename), typename)
    assert list(back.joint_names) == msg["joint_names"]
    for k in (0, K // 2, K - 1):
        np.testing.assert_array_equal(back.points[k].positions, msg["positions"][k])
        np.testing.assert_array_equal(back.points[k].effort, msg["effort"][k])
    ratios = _controller_ratios(rt.RobotModel(
        "example-robot-data:panda", "panda_hand_tcp", task="position",
        locked_joints=["panda_finger_joint1", "panda_finger_joint2"]),
        build(load_problem("panda_line_franka")).constraints, msg["positions"])
    assert max(ratios.values()) <= 1.001


def test_cli_refuses_a_bad_limits_file_in_one_line(tmp_path):
    limits = tmp_path / "limits.yaml"
    limits.write_text("joint_limits:\n  joint7:\n    has_jerk_limits: true\n    max_jerk: 10.0\n")
    problem = tmp_path / "p.toml"
    problem.write_text(
        '[robot]\nurdf = "three_link_planar"\njoint_limits = "limits.yaml"\n'
        '[path]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.5\n'
        '[initial]\njoint_angles = [0.12, 0.406, 0.659]\n')
    run = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "solve", str(problem)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "joint7" in lines[0]
    assert "Traceback" not in run.stderr


@needs_robot_data
def test_the_readme_third_order_block_runs(tmp_path):
    from readme_blocks import run_doc_block

    out = run_doc_block("python-api.md", 3, tmp_path, timeout=300)
    assert out.startswith("slp: ") and "second-order bound" in out
    rows = [line for line in out.splitlines() if "rows at 1 kHz" in line][0]
    ratios = [float(x.split()[-1]) for x in rows.split(": ", 1)[1].split(", ")]
    assert max(ratios) <= 1.001
    assert (tmp_path / "panda_line.yaml").is_file()
    jerk = float(out.splitlines()[-1].split("max |qddd| ")[1].split()[0])
    assert jerk <= 50.0 * 1.001


def test_a_row_dominated_by_its_cruise_term_solves():
    """|sddd + 10 sd| <= 5: at a constant sdd the D sd term alone caps sd at 0.5 (a torque rate
    dominated by the change of the holding torque); the first linearization, at the
    second-order optimum's sd, must not sit where that term alone breaks the row."""
    from redundant_toc.constraints.base import Constraint, ThirdOrderRows

    class Cruise(Constraint):
        kind, order = "cruise", 3

        def rows(self, dyn):
            one, zero = np.ones((dyn.s.shape[0], 1)), np.zeros((dyn.s.shape[0], 1))
            return ThirdOrderRows(s=dyn.s, A=one, B=zero, C=zero, D=10 * one,
                                  lo=np.array([-5.0]), hi=np.array([5.0]))

        def describe(self):
            return "|sddd + 10 sd| <= 5"

        def ratio(self, sample, dyn):
            return np.abs(sample.sddd + 10 * sample.sd)[:, None] / 5.0

    robot = rt.RobotModel("three_link_planar")
    path = rt.WaypointJointPath([[0.1, 0.4, 0.6], [0.9, 0.4, 0.6]])
    result = rt.time_optimal(robot, path, [rt.JointAccelerationLimits([4.0, 1e3, 1e3]),
                                           Cruise()], grid_points=200)
    sample = result.trajectory.resample(2000.0)
    assert np.max(np.abs(sample.sddd + 10 * sample.sd)) <= 5.0 * 1.001
    assert result.check.max_ratio("cruise") <= 1.001
    assert result.duration_s >= result.lower_bound_s


def test_grid_brackets_a_kink_next_to_the_end():
    for kink in (0.95, 0.05, 0.999):
        s, ds = graded_grid(1.0, 10, [kink], 6)
        assert np.all(ds > 0) and ds.sum() == pytest.approx(1.0, rel=1e-15)
        assert np.min(np.abs(s - kink)) <= 1.01e-9      # nodes 1e-9 either side
        assert np.any((s > kink) & (s < kink + 2e-9)) and np.any((s < kink) & (s > kink - 2e-9))


def test_default_third_derivative_next_to_close_special_points():
    path = rt.WaypointJointPath([[0, 0, 0], [0.3, 0.1, 0.2], [0.5, -0.2, 0.4], [0.9, 0.1, 0.1],
                                 [0.9001, 0.1002, 0.1001]])
    s = np.concatenate((np.linspace(0.0, path.length, 301), [path.length, path.kinks[-1]]))
    np.testing.assert_allclose(JointPath.third_derivative(path, s), path.third_derivative(s),
                               rtol=0, atol=1e-7)


def test_stream_of_a_motion_of_no_duration():
    from redundant_toc.stream import controller_check, on_period

    class Still:
        duration_s, switches = 0.0, ()

        def sample(self, t):
            z = np.zeros(np.shape(np.atleast_1d(t)))
            return z, z.copy(), z.copy()

    robot = rt.RobotModel("three_link_planar")
    path = rt.WaypointJointPath([[0.1, 0.4, 0.6], [0.9, 0.4, 0.6]])
    traj = rt.Trajectory(robot, path, [rt.ConstantTorqueLimits([50.0, 30.0, 10.0])], Still())
    assert on_period(traj, 1000.0) is traj
    check = controller_check(traj, 1000.0)
    assert check.time_scale == 1.0 and check.ratios["torque"] <= 1.0
    with pytest.raises(rt.RedundantTocError, match="control rate"):
        controller_check(traj, "fast")


def test_a_limits_file_without_velocities_adds_no_velocity_limits(tmp_path):
    limits = tmp_path / "limits.yaml"
    limits.write_text("joint_limits:\n  joint1:\n    has_jerk_limits: true\n    max_jerk: 100.0\n")
    problem = problem_from_dict(_toml({"robot": {"joint_limits": str(limits)}}))
    parts = build(problem)
    kinds = [c.kind for c in parts.constraints]
    assert "joint_velocity" not in kinds and "joint_jerk" in kinds
    jerk = _limit(parts.constraints, "joint_jerk").limits
    assert jerk[0] == 100.0 and np.all(np.isinf(jerk[1:]))


def test_a_hidden_jump_of_q2_is_refused_where_it_is():
    """A joint path whose q'' jumps at s = 0.4 without saying so (as a null-space objective that
    switches does): refused there, not solved into a motion with an acceleration step."""
    q0, d, bend = np.array([0.1, 0.4, 0.6]), np.array([0.5, 0.2, -0.1]), np.array([0.3, -0.2, 0.1])

    def fn(s):
        over = np.maximum(s - 0.4, 0.0)[:, None]
        on = (s >= 0.4)[:, None]
        return (q0 + s[:, None] * d + over ** 2 * bend, d + 2 * over * bend,
                np.where(on, 2 * bend, 0.0) + 0 * s[:, None])

    path = rt.CallableJointPath(fn, 1.0, 3)
    robot = rt.RobotModel("three_link_planar")
    cons = [rt.ConstantTorqueLimits([50.0, 30.0, 10.0]), rt.JointJerkLimits([100.0] * 3)]
    with pytest.raises(PathGeometryError, match="declares no breakpoint") as info:
        rt.time_optimal(robot, path, cons, grid_points=300)
    assert info.value.s_m == pytest.approx(0.4, abs=1e-6)
    assert "jumps by 0.6" in str(info.value)
    rt.time_optimal(robot, path, cons[:1], grid_points=300)   # second order: fine
