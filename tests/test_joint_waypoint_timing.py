"""Joint paths given directly (waypoint splines): our duration against toppra on the same spline,
on the reference arm and on a 2-link arm in a vertical plane (gravity acting), with torque limits
and with torque plus joint-velocity limits; the problem-file route end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

import redundant_toc as rt
from redundant_toc.cli import main
from redundant_toc.errors import EXIT_INFEASIBLE

#: a 2-link arm swinging in the x-z plane (joint axes along y), gravity -9.81 z; thin rods
TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two_link_vertical">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="60.0" velocity="2.0"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.2 0 0"/><mass value="5.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0667" iyz="0" izz="0.0667"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20.0" velocity="3.0"/>
  </joint>
  <link name="fore">
    <inertial><origin xyz="0.15 0 0"/><mass value="3.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0225" iyz="0" izz="0.0225"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="0.3 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""

REFERENCE_WAYPOINTS = [[0.12, 0.406, 0.659], [0.3, 0.2, 0.9], [0.5, -0.1, 1.2], [0.9, -0.4, 1.0]]
TWO_LINK_WAYPOINTS = [[-0.3, 0.4], [0.2, 0.9], [0.8, 0.5], [1.2, -0.2]]
AGREE = 1e-3  # 0.1 %


@pytest.fixture(scope="module")
def two_link(tmp_path_factory):
    urdf = tmp_path_factory.mktemp("two_link") / "two_link.urdf"
    urdf.write_text(TWO_LINK_URDF)
    return rt.RobotModel(urdf, tip_frame="tip", task_axes=(0, 2))


def cases(robot_fixture, waypoints, torque, velocity):
    return pytest.param(robot_fixture, waypoints, torque, velocity,
                        id=f"{robot_fixture}-{'torque+velocity' if velocity else 'torque'}")


@pytest.mark.parametrize(
    "which, waypoints, torque, velocity",
    [
        cases("robot", REFERENCE_WAYPOINTS, (50.0, 30.0, 10.0), None),
        cases("robot", REFERENCE_WAYPOINTS, (50.0, 30.0, 10.0), (0.8, 0.8, 1.0)),
        cases("two_link", TWO_LINK_WAYPOINTS, (60.0, 20.0), None),
        cases("two_link", TWO_LINK_WAYPOINTS, (60.0, 20.0), (1.5, 2.0)),
    ],
)
def test_waypoint_spline_agrees_with_toppra(request, which, waypoints, torque, velocity):
    robot = request.getfixturevalue(which)
    path = rt.WaypointJointPath(waypoints)
    constraints = [rt.ConstantTorqueLimits(torque)]
    if velocity is not None:
        constraints.append(rt.JointVelocityLimits(velocity))
    ours = rt.time_optimal(robot, path, constraints, grid_points=1000)
    peer = rt.time_optimal(robot, path, constraints, grid_points=4000, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * ours.duration_s
    assert ours.check.max_ratio("torque") <= 1.001
    if velocity is not None:
        assert ours.check.max_ratio("joint_velocity") <= 1.001
        assert np.max(np.abs(ours.check.qd) / np.asarray(velocity)) <= 1.001
    # the motion follows the spline: q(t) = spline(s(t)), ending at the last waypoint at rest
    end = ours.trajectory.sample([ours.duration_s])
    assert np.allclose(end.q[0], waypoints[-1], atol=1e-9)
    assert np.max(np.abs(end.qd)) < 1e-6


def test_gravity_is_part_of_the_torque_budget(two_link):
    """On the vertical arm c(s) = g(q) != 0: the torques at rest hold the arm against gravity."""
    path = rt.WaypointJointPath(TWO_LINK_WAYPOINTS)
    result = rt.time_optimal(two_link, path, [rt.ConstantTorqueLimits((60.0, 20.0))], 1000)
    start = result.trajectory.sample([0.0])
    holding = two_link.gravity(np.asarray(TWO_LINK_WAYPOINTS[0]))
    assert np.linalg.norm(holding) > 5.0
    # at t = 0 the arm is at rest: tau = g(q0) + M q' sdd(0)
    rest = two_link.rnea(start.q[0], np.zeros(2), start.qdd[0])
    assert np.allclose(start.tau[0], rest, atol=1e-9)


def test_holding_torque_beyond_a_limit_is_refused(two_link):
    path = rt.WaypointJointPath(TWO_LINK_WAYPOINTS)
    with pytest.raises(rt.InfeasibleError, match="hold"):
        rt.time_optimal(two_link, path, [rt.ConstantTorqueLimits((5.0, 20.0))], 300)


def test_joint_waypoint_problem_file_end_to_end(tmp_path, capsys):
    out = tmp_path / "jw.json"
    traj = tmp_path / "jw.csv"
    code = main(["solve", "joint_waypoints", "--json", str(out), "--trajectory", str(traj)])
    assert code == 0, capsys.readouterr().err
    report = json.loads(out.read_text())
    assert report["path_parameter_unit"] == "rad"
    assert report["max_path_error_m"] is None
    assert report["max_velocity_ratio"] <= 1.001 and report["max_torque_ratio"] <= 1.001
    ours = report["duration_s"]
    code = main(["solve", "joint_waypoints", "--solver", "toppra", "--grid-points", "4000",
                 "--json", str(out)])
    assert code == 0
    assert abs(json.loads(out.read_text())["duration_s"] - ours) <= AGREE * ours


def test_a_spline_leaving_the_joint_range_is_refused(tmp_path, capsys):
    problem = tmp_path / "p.toml"
    problem.write_text(
        '[robot]\nurdf = "three_link_planar"\n[path]\nkind = "joint_waypoints"\n'
        'waypoints = [[0.0, 2.0, 0.0], [0.1, 2.09, 0.1], [0.2, 1.5, 0.2]]\n'
        '[torque_limits]\nkind = "constant"\n'
    )
    assert main(["solve", str(problem)]) == EXIT_INFEASIBLE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "leaves the range of joint2" in err


def test_example1_velocity_problem_file(tmp_path, capsys):
    out = tmp_path / "e1v.json"
    assert main(["solve", "example1_velocity", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert "velocity_limit" in [sw["kind"] for sw in report["switches"]]
    assert report["max_velocity_ratio"] <= 1.001
    assert "joint velocity" in report["velocity_limits"]
    # the URDF's velocity limits (100 rad/s) do not bind on example 1: the torque-only duration
    problem = tmp_path / "urdf_limits.toml"
    text = (rt.load_problem("example1").source).read_text()
    problem.write_text(text + "\n[velocity_limits]\n")
    assert main(["solve", str(problem), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["duration_s"] == pytest.approx(1.211971, abs=2e-6)
