"""Any serial-chain URDF through the same model class, checked on the Panda of example-robot-data:
the name resolution, the locked joints (the reduced model's dynamics against the full model's with
the fingers held), the limits from the URDF, the position and pose rows of the tip Jacobian and
its derivative against finite differences, the orientation-error convention, the task keys, the
reach checks and the holding-torque refusal."""

from __future__ import annotations

import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import PANDA, PANDA_FINGERS, PANDA_TIP
from marks import robot_data

import redundant_toc as rt
from redundant_toc import resources
from redundant_toc.errors import (
    ObstacleSpecError,
    TorqueInfeasibleError,
    UrdfError,
    WorkspaceError,
)
from redundant_toc.model.robot import RobotModel, task_from_spec
from redundant_toc.paths.spatial import PosePath
from redundant_toc.redundancy.base import check_reach, reach_annulus

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parent.parent


def panda_configurations(robot, seed: int, count: int = 1) -> np.ndarray:
    """Seeded configurations inside the joint ranges, 5 % away from each end."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.joints.lower_rad, robot.joints.upper_rad
    pad = 0.05 * (hi - lo)
    return rng.uniform(lo + pad, hi - pad, (count, robot.nq))


# ----------------------------------------------------------------------- packaging and names
def test_the_test_extra_installs_the_robots_extra():
    """.ci/run installs the test extra (the README's test line): it must bring everything the
    robots extra does (example-robot-data, xacro), so that the Panda and xacro tests run in CI
    and none is skipped there."""
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert "example-robot-data>=6.0" in extras["robots"]
    assert set(extras["robots"]) <= set(extras["test"])


@robot_data
def test_example_robot_data_names_resolve_to_the_urdf_file():
    path = resources.resolve_urdf(PANDA)
    assert path.is_file()
    assert path.parts[-3:] == ("panda_description", "urdf", "panda.urdf")
    assert "panda" in resources.robot_data_names()


@robot_data
def test_an_unknown_example_robot_data_name_lists_the_names():
    with pytest.raises(UrdfError, match=r"example-robot-data:pand is not a robot of "
                                        r"example-robot-data; did you mean 'panda'\? the robots "
                                        r"that load are: .*\bpanda\b.*\bur5\b.*\bur5_robot\b"):
        resources.resolve_urdf("example-robot-data:pand")


def test_a_missing_example_robot_data_says_how_to_install_it(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(metadata, "distribution", missing)
    with pytest.raises(UrdfError, match=r"pip install 'redundant_toc\[robots\]'"):
        RobotModel("example-robot-data:panda", PANDA_TIP)


@robot_data
def test_package_dirs_resolve_the_mesh_uris(panda):
    """RobotModel.urdf_path is the real URDF file and package_dirs the folders its
    package:// URIs resolve against (the replay resolves the visual meshes from them)."""
    assert panda.urdf_path == resources.resolve_urdf(PANDA)
    uri = "package://example-robot-data/robots/panda_description/meshes/visual/link0.dae"
    rest = uri.removeprefix("package://")
    assert any((Path(d) / rest).is_file() for d in panda.package_dirs)
    geom = pin.buildGeomFromUrdf(panda.model, str(panda.urdf_path), pin.GeometryType.COLLISION,
                                 package_dirs=[str(d) for d in panda.package_dirs])
    assert geom.ngeoms >= 9  # link0 ... link7 and the hand, meshes loaded


# ----------------------------------------------------------------------- the Panda's facts
@robot_data
def test_panda_joints_and_limits_come_from_the_urdf(panda):
    """The issue's Panda facts: 9 joints with the fingers, effort 87 x4 / 12 x3 N*m, velocity
    2.175 x4 / 2.61 x3 rad/s, gravity -9.81 z."""
    assert panda.full_model.nq == 9
    assert panda.nq == 7
    assert panda.locked_joints == {name: 0.0 for name in PANDA_FINGERS}
    assert panda.joints.names == tuple(f"panda_joint{i}" for i in range(1, 8))
    np.testing.assert_array_equal(panda.joints.effort_nm, [87.0] * 4 + [12.0] * 3)
    np.testing.assert_array_equal(panda.joints.velocity_rad_s, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(panda.joints.lower_rad[[0, 3, 5]], [-2.8973, -3.0718, -0.0175])
    np.testing.assert_array_equal(panda.model.gravity.linear, [0.0, 0.0, -9.81])
    assert panda.task_dim == 3 and panda.position_dim == 3


@robot_data
@pytest.mark.parametrize("seed", range(3))
def test_reduced_dynamics_equal_the_full_model_with_the_fingers_held(panda, seed):
    """RNEA, CRBA, g and ABA of the reduced model against the full 9-joint model with the
    fingers at 0 and at rest (their rows dropped: they are held by the lock)."""
    rng = np.random.default_rng(seed)
    full, data = panda.full_model, panda.full_model.createData()
    q = panda_configurations(panda, seed)[0]
    qd, qdd = rng.normal(size=7), rng.normal(size=7)
    pad = np.zeros(2)
    q9, qd9, qdd9 = (np.concatenate((x, pad)) for x in (q, qd, qdd))
    tau9 = pin.rnea(full, data, q9, qd9, qdd9)
    np.testing.assert_allclose(panda.rnea(q, qd, qdd), tau9[:7], rtol=1e-12, atol=1e-10)
    M9 = pin.crba(full, data, q9)
    M9 = np.triu(M9) + np.triu(M9, 1).T
    np.testing.assert_allclose(panda.mass_matrix(q), M9[:7, :7], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(panda.gravity(q), pin.computeGeneralizedGravity(full, data, q9)[:7],
                               rtol=1e-12, atol=1e-10)
    assert np.abs(panda.gravity(q)).max() > 1.0  # gravity acts: c(s) = g(q) != 0
    # forward dynamics with the fingers held: M_arm^-1 (tau - h_arm) of the full model
    tau = rng.normal(size=7) * 5.0
    h9 = pin.rnea(full, data, q9, qd9, np.zeros(9))
    expected = np.linalg.solve(M9[:7, :7], tau - h9[:7])
    np.testing.assert_allclose(panda.aba(q, qd, tau), expected, rtol=1e-9, atol=1e-9)


@robot_data
def test_locked_joints_are_checked():
    with pytest.raises(UrdfError, match=r"no joint 'panda_finger_joint3' to lock; its joints are "
                                        r"panda_joint1, .*panda_finger_joint2"):
        RobotModel(PANDA, PANDA_TIP, task="position", locked_joints=["panda_finger_joint3"])
    with pytest.raises(UrdfError, match=r"cannot be held at 0.5: give a value in its range "
                                        r"\[0, 0.04\]"):
        RobotModel(PANDA, PANDA_TIP, locked_joints={"panda_finger_joint1": 0.5})
    opened = RobotModel(PANDA, PANDA_TIP, task="position",
                        locked_joints={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04})
    assert opened.locked_joints["panda_finger_joint1"] == 0.04
    # the fingers' mass is carried either way, only their place differs
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    closed = RobotModel(PANDA, PANDA_TIP, task="position", locked_joints=PANDA_FINGERS)
    assert abs(opened.gravity(q)[3] - closed.gravity(q)[3]) < 1e-2


@robot_data
def test_the_full_model_without_locks_has_nine_joints():
    robot = RobotModel(PANDA, PANDA_TIP, task="position")
    assert robot.nq == 9 and robot.joints.effort_nm[-1] == 100.0


# ----------------------------------------------------------------------- kinematics
@robot_data
@pytest.mark.parametrize("seed", range(4))
def test_position_rows_equal_finite_differences_of_the_tip_position(panda, seed):
    q = panda_configurations(panda, seed)[0]
    J = panda.jacobian(q)
    h = 1e-6
    fd = np.column_stack([(panda.fk(q + h * e) - panda.fk(q - h * e)) / (2 * h)
                          for e in np.eye(7)])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8)


@robot_data
@pytest.mark.parametrize("seed", range(4))
def test_pose_rows_equal_finite_differences_of_the_tip_pose(panda_pose, seed):
    """Position rows: d fk / dq; orientation rows: the angular velocity in world axes,
    log3(R(q + h e_k) R(q - h e_k)^T) / 2h (LOCAL_WORLD_ALIGNED)."""
    robot = panda_pose
    q = panda_configurations(robot, seed)[0]
    J = robot.jacobian(q)
    assert J.shape == (6, 7)
    h = 1e-6
    cols = []
    for e in np.eye(7):
        dp = (robot.fk(q + h * e) - robot.fk(q - h * e)) / (2 * h)
        R_plus, R_minus = robot.tip_rotation(q + h * e), robot.tip_rotation(q - h * e)
        cols.append(np.concatenate((dp, pin.log3(R_plus @ R_minus.T) / (2 * h))))
    np.testing.assert_allclose(J, np.column_stack(cols), rtol=1e-6, atol=1e-8)


@robot_data
@pytest.mark.parametrize("seed", range(3))
def test_jacobian_derivative_equals_finite_differences(panda_pose, seed):
    robot = panda_pose
    q = panda_configurations(robot, seed)[0]
    dq = np.random.default_rng(seed).normal(size=7)
    _, _, dJ = robot.kinematics(q, dq)
    h = 1e-6
    fd = (robot.jacobian(q + h * dq) - robot.jacobian(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(dJ, fd, rtol=1e-5, atol=1e-7)


@robot_data
def test_orientation_error_is_log3_of_the_desired_times_the_actual_transpose(panda_pose):
    """e_R = log3(R_d R^T) in world axes: a target turned by delta about world z from the tip's
    orientation gives e_R = delta z, and a joint step omega = J_w^+ e_R turns the tip toward it."""
    robot = panda_pose
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    R = robot.tip_rotation(q)
    delta = 1e-3
    Rz = pin.exp3(np.array([0.0, 0.0, delta]))
    path = PosePath(rt.LinePath(robot.fk(q), [1.0, 0.0, 0.0], 0.1), Rz @ R)
    e = robot.task_error(path, 0.0, q)
    np.testing.assert_allclose(e[:3], 0.0, atol=1e-15)
    np.testing.assert_allclose(e[3:], [0.0, 0.0, delta], atol=1e-12)
    step = np.linalg.pinv(robot.jacobian(q)) @ e
    assert np.linalg.norm(robot.task_error(path, 0.0, q + step)) < 1e-2 * delta


# ----------------------------------------------------------------------- the task keys
def test_task_and_task_axes_name_the_same_task():
    assert task_from_spec(None, None) == ("position", (0, 1))
    assert task_from_spec(None, (0, 2)) == ("position", (0, 2))
    assert task_from_spec("position", None) == ("position", (0, 1, 2))
    assert task_from_spec("pose", None) == ("pose", (0, 1, 2))
    assert task_from_spec("xz", (0, 2)) == ("position", (0, 2))
    with pytest.raises(UrdfError, match=r"task 'xy' and task_axes \[0, 2\] disagree"):
        task_from_spec("xy", (0, 2))
    with pytest.raises(UrdfError, match=r"task must be \"position\", \"pose\""):
        task_from_spec("orientation", None)


def test_the_reference_arm_keeps_its_planar_task(robot):
    assert robot.task == "position" and robot.task_axes == (0, 1) and robot.task_dim == 2
    assert robot.locked_joints == {} and robot.model is robot.full_model


# ----------------------------------------------------------------------- reach
@robot_data
def test_the_reach_sphere_is_the_summed_link_distances(panda):
    inner, outer = reach_annulus(panda)
    assert inner == 0.0
    # 0.316 + |(0.0825, 0, 0)| + |(-0.0825, 0.384, 0)| + 0.088 + 0.107 + 0.1034 m
    expected = 0.316 + 0.0825 + np.hypot(0.0825, 0.384) + 0.088 + 0.107 + 0.1034
    assert outer == pytest.approx(expected, abs=1e-9)
    np.testing.assert_allclose(panda.base_position(), [0.0, 0.0, 0.333])
    q0 = np.array([-0.6, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])
    check_reach(panda, rt.LinePath(panda.fk(q0), [0.0, 1.0, 0.0], 0.6))  # a feasible path
    with pytest.raises(WorkspaceError, match=r"leaves the arm's reach at s = 0\.\d+ m"):
        check_reach(panda, rt.LinePath(panda.fk(q0), [1.0, 0.0, 0.0], 1.2))


# ----------------------------------------------------------------------- gravity
@robot_data
def test_holding_torque_beyond_a_limit_inside_the_path_is_refused(panda):
    """At both ends the arm can be held, but leaning forward between them joint 2 would need
    more than 40 N*m just to hold it: refused, naming the joint and s."""
    path = rt.WaypointJointPath([[0, -0.3, 0, -2.0, 0, 1.7, 0.785],
                                 [0, 0.9, 0, -0.5, 0, 1.5, 0.785],
                                 [0.5, -0.2, 0, -2.2, 0, 1.9, 0.785]])
    limits = panda.joints.effort_nm.copy()
    limits[1] = 40.0
    with pytest.raises(TorqueInfeasibleError,
                       match=r"cannot hold the arm at rest at s = 0\.\d{4} m inside the path .*"
                             r"panda_joint2 needs -40\.\d N\*m to hold it there \(gravity\), "
                             r"outside its limits \[-40, 40\] N\*m") as info:
        rt.time_optimal(panda, path, [rt.ConstantTorqueLimits(limits)], 300)
    assert info.value.failure == "hold" and info.value.row == 1
    assert 0.0 < info.value.s_m < path.length
    with pytest.raises(TorqueInfeasibleError, match="panda_joint2 needs"):
        rt.time_optimal(panda, path, [rt.ConstantTorqueLimits(limits)], 300, solver="toppra")
    both = [rt.ConstantTorqueLimits(panda.joints.effort_nm), rt.ConstantTorqueLimits(limits)]
    with pytest.raises(TorqueInfeasibleError, match="panda_joint2 needs"):  # each one is checked
        rt.time_optimal(panda, path, both, 300)


# ----------------------------------------------------------------------- method refusals
@robot_data
def test_the_inverse_function_is_refused_beyond_one_degree_of_redundancy(panda, panda_pose):
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
    line = rt.LinePath(panda.fk(q0), [0.0, 1.0, 0.0], 0.2)
    obstacle = rt.Obstacle((0.3, 0.3, 0.9), 0.05, (1.0,) * 7, (1.0,) * 7, (0.0, 0.0))
    with pytest.raises(ObstacleSpecError,
                       match=r"needs exactly one degree of redundancy; panda has 7 joints for 3 "
                             r"task coordinates \(4 degrees of redundancy\): use "
                             r"method=\"null_space\"$") as refused:
        rt.resolve(panda, line, q0, method="inverse_function", obstacles=[obstacle])
    assert refused.value.parameters == ("method",)  # the library's words; no problem-file key
    pose = PosePath(line, panda_pose.tip_rotation(q0))
    with pytest.raises(ObstacleSpecError, match=r"is for position tasks; for a pose task use"):
        rt.resolve(panda_pose, pose, q0, method="inverse_function", obstacles=[obstacle])


@robot_data
def test_a_path_that_does_not_match_the_task_is_refused(panda, panda_pose):
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785])
    line = rt.LinePath(panda.fk(q0), [0.0, 1.0, 0.0], 0.2)
    with pytest.raises(rt.PathGeometryError, match=r"the task is a pose .* the path has no "
                                                   r"orientation"):
        rt.resolve(panda_pose, line, q0)
    with pytest.raises(rt.PathGeometryError, match=r"has an orientation but the task is a "
                                                   r"position"):
        rt.resolve(panda, PosePath(line, panda.tip_rotation(q0)), q0)
    with pytest.raises(rt.PathGeometryError, match=r"the path has 2 coordinates but the task's "
                                                   r"position has 3 \(axes xyz\)"):
        rt.resolve(panda, rt.LinePath(panda.fk(q0)[:2], [0.0, 1.0], 0.2), q0)


# ----------------------------------------------------------------------- capsules
@robot_data
@pytest.mark.parametrize("seed", range(3))
def test_collision_capsules_bound_the_meshes_clearance_from_below(seed):
    """With link_radii = "collision" each link is a capsule about its joint-origin segment that
    encloses its collision meshes: its clearance from a sphere never exceeds coal's distance
    from the meshes themselves (and is not far below it)."""
    import coal

    from redundant_toc.model.link_chain import LinkChain
    from redundant_toc.obstacles.clearance import segment_clearances

    robot = RobotModel(PANDA, PANDA_TIP, task="position", locked_joints=PANDA_FINGERS,
                       link_radii="collision")
    chain = LinkChain(robot)
    assert chain.radii.shape == (7,) and np.all(chain.radii > 0.05) and np.all(chain.radii < 0.3)
    model, data = robot.model, robot.model.createData()
    geom = pin.buildGeomFromUrdf(model, str(robot.urdf_path), pin.GeometryType.COLLISION,
                                 package_dirs=[str(d) for d in robot.package_dirs])
    gdata = geom.createData()
    rng = np.random.default_rng(seed)
    q = panda_configurations(robot, seed)[0]
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata, q)
    P = chain.points(q)
    for _ in range(5):
        direction = rng.normal(size=3)
        center = P.mean(axis=0) + 1.2 * direction / np.linalg.norm(direction)  # outside the arm
        capsule = segment_clearances(P, center[None, :], np.array([0.05]), chain.radii)[:, 0]
        sphere, at = coal.Sphere(0.05), coal.Transform3s(np.eye(3), center)
        for k, joint in enumerate(chain.chain):
            meshes = [coal.distance(obj.geometry, coal.Transform3s(oMg.rotation, oMg.translation),
                                    sphere, at, coal.DistanceRequest(), coal.DistanceResult())
                      for obj, oMg in zip(geom.geometryObjects, gdata.oMg)
                      if obj.parentJoint == joint]
            assert meshes, chain.link_names[k]
            assert capsule[k] <= min(meshes) + 1e-9
            assert capsule[k] >= min(meshes) - 0.35
