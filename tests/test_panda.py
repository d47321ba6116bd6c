"""The Panda examples end to end, at the Panda's own limits with gravity acting: our duration
against toppra's on the same joint path (effort plus velocity limits, 4000 points), torques and
joint rates within their bounds at 1 kHz, the task path tracked, a forward-dynamics simulation
following the plan; the redundancy resolutions on a spatial arm (any degree of redundancy, pose
rows, null-space joint-range avoidance)."""

from __future__ import annotations

import numpy as np
import pytest
from marks import robot_data

import redundant_toc as rt
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build, solve
from redundant_toc.redundancy.null_space import JointRangePotential
from redundant_toc.simulation import simulate_solution
from redundant_toc.timing.toppra_adapter import solve_toppra

pytestmark = robot_data

EXAMPLES = ["panda_line", "panda_arc", "panda_waypoints", "panda_pose", "panda_joint_waypoints"]
#: our grid (the examples ask for 1000; the check at 1 kHz refines it if the torques need it)
GRID = 500
#: toppra's grid: its first-order discretization is within 2e-4 of ours there on these paths
TOPPRA_GRID = 4000
AGREE = 1e-3  # 0.1 %
RATIO = 1.001


@pytest.fixture(scope="module")
def solved():
    out = {}
    for name in EXAMPLES:
        parts = build(load_problem(name))
        out[name] = solve(parts.problem, grid_points=GRID, parts=parts)
    return out


@pytest.mark.parametrize("name", EXAMPLES)
def test_duration_agrees_with_toppra(solved, name):
    # toppra called as its users call it, not through solve(): it meets the limits at its grid
    # points only, and on the waypoint blends its motion is up to 0.3 % over between them, which
    # solve(solver="toppra") refuses; the duration is still the reference
    ours, parts = solved[name], solved[name].parts
    peer = solve_toppra(parts.robot, parts.joint_path, parts.constraints, TOPPRA_GRID)
    assert abs(peer.duration_s - ours.report.duration_s) <= AGREE * ours.report.duration_s


@pytest.mark.parametrize("name", EXAMPLES)
def test_torques_and_rates_stay_within_the_urdf_limits_at_1khz(solved, name):
    sol = solved[name]
    robot, report = sol.parts.robot, sol.report
    assert report.check_rate_hz == 1000.0
    assert report.max_torque_ratio <= RATIO and report.max_velocity_ratio <= RATIO
    # independently: torques from RNEA on the 1 kHz samples against the URDF's effort limits
    sample = sol.trajectory.resample(1000.0)
    tau = robot.rnea_many(sample.q, sample.qd, sample.qdd)
    assert np.max(np.abs(tau) / robot.joints.effort_nm) <= RATIO
    assert np.max(np.abs(sample.qd) / robot.joints.velocity_rad_s) <= RATIO
    # bang-bang: at every instant a torque or a joint rate is at its bound
    assert report.min_bang_bang_ratio > 0.999


@pytest.mark.parametrize("name", [n for n in EXAMPLES if n != "panda_joint_waypoints"])
def test_the_task_path_is_tracked(solved, name):
    sol = solved[name]
    assert sol.report.max_path_error_m < 1e-6  # m
    sample = sol.trajectory.resample(1000.0)
    r = sol.parts.task_path.position(sample.s)
    assert np.abs(sol.parts.robot.fk_many(sample.q) - r).max() < 1e-6
    if sol.parts.robot.task == "pose":
        assert sol.report.max_orientation_error_rad < 1e-6  # rad
        R_d = sol.parts.task_path.rotation(sample.s[::50])
        for Rd, q in zip(R_d, sample.q[::50]):
            assert np.abs(Rd - sol.parts.robot.tip_rotation(q)).max() < 1e-6
    else:
        assert "max_orientation_error_rad" not in sol.report.to_dict()


@pytest.mark.parametrize("name", EXAMPLES)
def test_gravity_is_part_of_the_torque_budget(solved, name):
    """c(s) = g(q(s)) != 0; its share of the budget, max |c_i| / effort_i, is reported."""
    sol = solved[name]
    robot, dyn = sol.parts.robot, sol.result.dynamics
    share_on_grid = float(np.max(np.abs(dyn.c) / robot.joints.effort_nm))
    assert 0.2 < sol.report.holding_torque_ratio < 0.6
    assert sol.report.holding_torque_ratio == pytest.approx(share_on_grid, rel=0.02)
    # RNEA's c is the generalized gravity
    np.testing.assert_allclose(dyn.c[::97], [robot.gravity(q) for q in dyn.q[::97]],
                               rtol=1e-12, atol=1e-10)


def test_the_blends_are_discontinuity_switch_points(solved):
    """Where a blend of the waypoint path starts or ends the curvature jumps and so does the
    maximum velocity curve; the profile switches there."""
    sol = solved["panda_waypoints"]
    kinds = [sw["kind"] for sw in sol.report.switches]
    assert "discontinuity" in kinds
    breaks = np.array(sol.parts.joint_path.breakpoints)
    for sw in sol.report.switches:
        if sw["kind"] == "discontinuity":
            assert np.abs(breaks - sw["s_m"]).min() < 1e-8


def test_a_forward_dynamics_simulation_follows_the_plan(solved):
    """Pinocchio's ABA with gravity, driven by the planned torques from q0 at rest: as on the
    reference arm, the open-loop arm follows the plan to integration accuracy."""
    report = simulate_solution(solved["panda_pose"])
    run = report.open_loop
    assert run.max_joint_error_rad < 1e-7
    assert run.max_path_deviation_m < 1e-8
    assert run.final_position_error_m < 1e-8
    assert run.final_speed_rad_s < 1e-6
    assert report.feedback.max_path_deviation_m < 1e-8


# ----------------------------------------------------------------------- resolutions
Q0 = np.array([-0.6, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])


@pytest.fixture(scope="module")
def line(panda):
    return rt.LinePath(panda.fk(Q0), [0.0, 1.0, 0.0], 0.5)


@pytest.mark.parametrize("method", ["pseudoinverse", "null_space"])
def test_resolutions_move_the_tip_along_the_path(panda, line, method):
    """J q' = v (the tip follows the path's tangent) and q'' is the derivative of q'."""
    path = rt.resolve(panda, line, Q0, method=method)
    assert path.max_task_error_m < 1e-9
    s = np.linspace(0.02, line.length - 0.02, 9)
    q, dq, ddq = path.derivatives(s)
    for qi, dqi, vi in zip(q, dq, line.tangent(s)):
        np.testing.assert_allclose(panda.jacobian(qi) @ dqi, vi, atol=1e-8)
    h = 1e-5
    _, dq_p, _ = path.derivatives(s + h)
    _, dq_m, _ = path.derivatives(s - h)
    np.testing.assert_allclose(ddq, (dq_p - dq_m) / (2 * h), rtol=1e-5, atol=1e-5)


def test_pose_resolution_holds_the_orientation(panda_pose, line):
    from redundant_toc.paths.spatial import PosePath

    path = PosePath(line, panda_pose.tip_rotation(Q0), [0.0, 0.0, 0.4])  # slerp 0.4 rad about z
    joint_path = rt.resolve(panda_pose, path, Q0)
    assert joint_path.max_task_error_m < 1e-9 and joint_path.max_orientation_error_rad < 1e-9
    s = np.linspace(0.0, line.length, 7)
    q, dq, _ = joint_path.derivatives(s)
    for qi, dqi, vi in zip(q, dq, path.tangent(s)):
        np.testing.assert_allclose(panda_pose.jacobian(qi) @ dqi, vi, atol=1e-8)
    np.testing.assert_allclose(panda_pose.tip_rotation(q[-1]), path.end_rotation, atol=1e-9)


def test_null_space_motion_keeps_the_joints_nearer_the_middle_of_their_ranges(panda, line):
    potential = JointRangePotential(panda.joints.lower_rad, panda.joints.upper_rad)
    s = np.linspace(0.0, line.length, 51)

    def distance(path):  # -H: the summed squared distances from the middle of the ranges
        return np.array([-potential.terms(q)[0] for q in path.q(s)])

    plain = rt.resolve(panda, line, Q0)
    avoiding = rt.resolve(panda, line, Q0, method="null_space", objectives=["joint_range"])
    assert avoiding.max_task_error_m < 1e-9
    assert np.all(distance(avoiding)[1:] < distance(plain)[1:])
    assert distance(avoiding)[-1] < 0.7 * distance(plain)[-1]
    constraints = [rt.ConstantTorqueLimits(panda.joints.effort_nm),
                   rt.JointVelocityLimits.from_robot(panda)]
    ours = rt.time_optimal(panda, avoiding, constraints, grid_points=GRID)
    peer = rt.time_optimal(panda, avoiding, constraints, grid_points=TOPPRA_GRID, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * ours.duration_s


@pytest.mark.parametrize("seed", range(3))
def test_joint_range_gradient_equals_finite_differences(panda, seed):
    potential = JointRangePotential(panda.joints.lower_rad, panda.joints.upper_rad)
    rng = np.random.default_rng(seed)
    q, dq = rng.uniform(-1.0, 1.0, 7), rng.normal(size=7)
    _, grad, dgrad = potential.terms(q, dq)
    h = 1e-6
    fd = [(potential.terms(q + h * e)[0] - potential.terms(q - h * e)[0]) / (2 * h)
          for e in np.eye(7)]
    np.testing.assert_allclose(grad, fd, rtol=1e-7, atol=1e-9)
    fd2 = (potential.terms(q + h * dq)[1] - potential.terms(q - h * dq)[1]) / (2 * h)
    np.testing.assert_allclose(dgrad, fd2, rtol=1e-7, atol=1e-9)


def test_the_readme_panda_block_runs_as_written(tmp_path):
    """The Python API page's second block (a spatial arm) runs and prints what it says."""
    import re

    from readme_blocks import run_doc_block

    out = run_doc_block("python-api.md", 1, tmp_path, timeout=300)
    assert re.search(r"^panda pose: 0\.39\d\d s, torque ratio 1\.0000$", out, re.M)
    assert re.search(r"^blended: \d\.\d{4} s$", out, re.M), out


# ----------------------------------------------------------------------- obstacles
def test_null_space_motion_clears_a_sphere_the_pseudoinverse_hits():
    """examples/panda_obstacle.toml: link capsules enclosing the collision meshes; the
    pseudoinverse drives link 5 into the sphere, the null-space motion (clearance and joint
    range) keeps every capsule 0.1 m away; the time-optimal motion agrees with toppra."""
    from dataclasses import replace

    from redundant_toc.errors import CollisionError

    problem = load_problem("panda_obstacle")
    with pytest.raises(CollisionError, match=r"the pseudoinverse joint path collides: panda_link5 "
                                             r"enters obstacle 1 .*use method=\"null_space\", or "
                                             r"move the obstacle \(redundancy\.method\)$"):
        build(replace(problem, resolution_method="pseudoinverse", avoidance={}))
    parts = build(problem)
    sol = solve(problem, grid_points=GRID, parts=parts)
    assert sol.report.min_clearance_m > 0.1
    assert len(sol.report.clearance_by_link_m) == 7
    assert sol.report.max_path_error_m < 1e-6
    assert sol.report.max_torque_ratio <= RATIO and sol.report.max_velocity_ratio <= RATIO
    peer = solve(problem, solver="toppra", grid_points=TOPPRA_GRID, parts=parts)
    assert abs(peer.report.duration_s - sol.report.duration_s) <= AGREE * sol.report.duration_s
