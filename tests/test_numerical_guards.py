"""Numerical corner cases: each gives the correct answer (checked independently) or a clear refusal.

- a_i(s) near zero (zero-inertia points): on the robot (paths where some a_i changes sign) and on
  a synthetic phase plane whose zero-inertia row vanishes exactly on a grid point, against toppra;
- sd -> 0 at the ends: the profile starts and ends at rest and follows s = g(0, 0) t^2 / 2 there;
- very short paths (3 mm, 1 um): against toppra and the constant-acceleration closed form;
- very long grids (100000 points): time and memory bounded, same duration;
- a joint path that comes close to, but not onto, a singularity: toppra converges to our answer,
  and a little farther it is refused with s and sigma_min named.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from redundant_toc.constraints.base import ConstraintRows
from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.errors import ProblemFileError, SingularConfigurationError
from redundant_toc.io.problem import MIN_PATH_LENGTH_M, load_problem, problem_from_dict
from redundant_toc.paths.task import LinePath
from redundant_toc.pipeline import build
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse
from redundant_toc.solver import solve_time_optimal
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.toppra_adapter import solve_toppra

Q0 = np.array([0.12, 0.406, 0.659])
LIMITS = ConstantTorqueLimits([50.0, 30.0, 10.0])


# ------------------------------------------------------------------------- a_i(s) near zero
@pytest.mark.parametrize("name", ["multi_arc", "multi_line"])
def test_zero_inertia_points_on_the_arm_agree_with_toppra(name):
    parts = build(load_problem(name))
    robot, path = parts.robot, parts.joint_path
    dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, 2001))
    assert any(np.any(np.diff(np.sign(dyn.a[:, j])) != 0) for j in range(robot.nq)), \
        "the case must have an a_i(s) that passes through zero"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division by a vanishing a_i
        ours = solve_time_optimal(robot, path, LIMITS, 1000)
    assert "singular" in [sw.kind.value for sw in ours.profile.switches]
    assert float(ours.check.torque_ratio.max()) <= 1.001
    theirs = solve_toppra(robot, path, LIMITS, 8000)
    # toppra's discretization error at 8000 points is about 1e-4 (it approaches from above)
    assert theirs.duration_s == pytest.approx(ours.profile.duration_s, rel=3e-4)
    assert theirs.duration_s >= ours.profile.duration_s * (1.0 - 1e-6)


def synthetic_rows(n: int, s0: float = 0.35, k: float = 4.0) -> ConstraintRows:
    """Two rows on s in [0, 1] m: |sdd| <= 1 and |k (s - s0) sdd + sd^2| <= 1, whose inertia
    k (s - s0) vanishes exactly at the grid point s0 (a zero-inertia point: there the row caps sd
    at 1 m/s and does not constrain sdd)."""
    s = np.linspace(0.0, 1.0, n)
    a = np.column_stack((np.ones(n), k * (s - s0)))
    b = np.column_stack((np.zeros(n), np.ones(n)))
    zero = np.zeros_like(a)
    return ConstraintRows(s, a, b, zero, zero, -np.ones_like(a), np.ones_like(a))


def toppra_synthetic(n: int, s0: float = 0.35, k: float = 4.0) -> float:
    """The same two rows given to toppra as a generic second-order constraint on q(s) = s."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    def inv_dyn(q, qd, qdd):
        return np.array([qdd[0], k * (q[0] - s0) * qdd[0] + qd[0] ** 2])

    F = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    constraint = toppra.constraint.SecondOrderConstraint(
        inv_dyn, lambda q: F, lambda q: np.ones(4), dof=1,
        discretization_scheme=toppra.constraint.DiscretizationType.Interpolation)
    path = toppra.SplineInterpolator([0.0, 1.0], [[0.0], [1.0]])
    grid = np.linspace(0.0, 1.0, n)
    algo = toppra.algorithm.TOPPRA([constraint], path, gridpoints=grid,
                                   parametrizer="ParametrizeConstAccel")
    _, sd, _ = algo.compute_parameterization(0.0, 0.0)
    return float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))


def test_zero_inertia_row_exactly_on_a_grid_point():
    durations = {}
    for n in (101, 1001):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            solution = solve_bobrow(PhasePlane(synthetic_rows(n)))
        durations[n] = solution.duration_s
        t = np.linspace(0.0, solution.duration_s, 2001)
        s, sd, sdd = solution.sample(t)
        assert np.all(np.isfinite(s)) and np.all(np.isfinite(sd)) and np.all(np.isfinite(sdd))
        row2 = 4.0 * (s - 0.35) * sdd + sd**2
        assert np.all(np.abs(sdd) <= 1.0 + 1e-6) and np.all(np.abs(row2) <= 1.0 + 1e-6)
    assert durations[101] == pytest.approx(durations[1001], rel=1e-9)
    reference = toppra_synthetic(8000)  # error ~1e-4, from above
    assert reference == pytest.approx(durations[1001], rel=3e-4)
    assert reference >= durations[1001]


# ------------------------------------------------------------------------- sd -> 0 at the ends
def test_rest_to_rest_ends_follow_constant_acceleration(robot, reference_paths):
    path = reference_paths["example1"]
    result = solve_time_optimal(robot, path, LIMITS, 1000)
    profile, plane = result.profile, result.profile.plane
    t_f = profile.duration_s
    s, sd, _ = profile.sample(np.array([0.0, t_f]))
    assert sd[0] == 0.0 and sd[1] == pytest.approx(0.0, abs=1e-9)
    assert s[0] == 0.0 and s[1] == pytest.approx(path.length, abs=1e-9)
    g0 = plane.limits(0.0, 0.0)[1][0]  # full acceleration from rest, m/s^2
    f_end = plane.limits(path.length, 0.0)[0][0]  # full deceleration into rest
    t = 1e-3 * t_f
    s_start, sd_start, _ = profile.sample(np.array([t]))
    s_end, sd_end, _ = profile.sample(np.array([t_f - t]))
    assert s_start[0] == pytest.approx(0.5 * g0 * t * t, rel=1e-3)
    assert sd_start[0] == pytest.approx(g0 * t, rel=1e-3)
    assert path.length - s_end[0] == pytest.approx(-0.5 * f_end * t * t, rel=1e-3)
    assert sd_end[0] == pytest.approx(-f_end * t, rel=1e-3)
    # t_f = int ds / sd is singular at both ends; the time-domain integration converges anyway
    coarse = solve_time_optimal(robot, path, LIMITS, 100).profile.duration_s
    assert coarse == pytest.approx(t_f, rel=1e-6)


# ------------------------------------------------------------------------- very short paths
@pytest.mark.parametrize("length", [3e-3, MIN_PATH_LENGTH_M])
def test_very_short_paths(robot, length):
    path = resolve_pseudoinverse(robot, LinePath(robot.fk(Q0), (0.0, -1.0), length), Q0)
    result = solve_time_optimal(robot, path, LIMITS, 100)
    plane = result.profile.plane
    # so short that the coefficients barely change: accelerate at A, decelerate at D, and
    # t_f = sqrt(2 L (A + D) / (A D))
    A = plane.limits(0.0, 0.0)[1][0]
    D = -plane.limits(length, 0.0)[0][0]
    closed_form = math.sqrt(2.0 * length * (A + D) / (A * D))
    assert result.profile.duration_s == pytest.approx(closed_form, rel=1e-5)
    assert float(result.check.torque_ratio.max()) <= 1.001
    # toppra on 100 points (2.6e-4 above; on finer grids of so short a path its own solver
    # tolerances dominate: 0.4 % at 2000 points)
    theirs = solve_toppra(robot, path, LIMITS, 100)
    assert theirs.duration_s == pytest.approx(result.profile.duration_s, rel=1e-3)


def test_path_below_the_minimum_length_is_refused():
    data = load_problem("example1")
    raw = {"path": {"kind": "line", "direction": [0.0, -1.0], "length": 0.5 * MIN_PATH_LENGTH_M},
           "initial": {"joint_angles": list(data.joint_angles)}}
    with pytest.raises(ProblemFileError, match=r"path\.length must be at least 1e-06 m"):
        problem_from_dict(raw)


# ------------------------------------------------------------------------- very long grids
LONG_GRID = textwrap.dedent("""
    import json, resource, sys, time
    from redundant_toc.pipeline import solve
    from redundant_toc.io.problem import load_problem

    problem = load_problem("example1")
    reference = solve(problem, grid_points=1000).report.duration_s
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    report = solve(problem, grid_points=int(sys.argv[1])).report
    print(json.dumps({"wall_s": time.perf_counter() - t0, "duration_s": report.duration_s,
                      "reference_s": reference, "grid_points": report.grid_points,
                      "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "before_mb": before / 1024}))
""")


def test_a_grid_of_100000_points_is_solved_and_bounded_in_memory():
    run = subprocess.run([sys.executable, "-c", LONG_GRID, "100000"], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    out = json.loads(run.stdout)
    assert out["grid_points"] == 100_000
    assert out["duration_s"] == pytest.approx(out["reference_s"], rel=1e-9)
    assert out["peak_mb"] - out["before_mb"] < 1000.0  # about 230 MB above the 1000-point run


# ------------------------------------------------------------------------- near a singularity
def radial_line(robot, length):
    """From example 1's start straight away from the base: the arm stretches out (sigma_min(J)
    -> 0) at 0.1138 m."""
    tip = robot.fk(Q0)
    return LinePath(tip, tip / np.linalg.norm(tip), length)


def test_close_to_a_singularity_is_solved_correctly(robot):
    path = resolve_pseudoinverse(robot, radial_line(robot, 0.113), Q0)
    assert 0.01 < path.min_singular_value < 0.03  # m/rad: 2x the threshold
    assert path.max_task_error_m < 1e-6
    ours = solve_time_optimal(robot, path, LIMITS, 1000)
    finer = solve_time_optimal(robot, path, LIMITS, 4000).profile.duration_s
    assert ours.profile.duration_s == pytest.approx(finer, rel=1e-5)
    assert float(ours.check.torque_ratio.max()) <= 1.001
    # toppra's error is large here (q' grows near the singularity) and falls as its grid grows:
    # 0.6 % at 2000 points, 0.16 % at 8000, approaching ours from above
    errors = [solve_toppra(robot, path, LIMITS, n).duration_s / finer - 1.0 for n in (2000, 8000)]
    assert 0.0 < errors[1] < errors[0] / 3.0 and errors[1] < 3e-3


def test_a_little_farther_is_refused_with_s_and_sigma(robot):
    with pytest.raises(SingularConfigurationError,
                       match=r"near a kinematic singularity at s = 0\.113\d m, q = \(.*\) rad: "
                             r"sigma_min\(J\) = 0\.01 m/rad reaches the threshold 0\.01 m/rad") as info:
        resolve_pseudoinverse(robot, radial_line(robot, 0.1137), Q0)
    assert 0.113 < info.value.s_m < 0.1137


def test_a_stiff_joint_path_integration_is_given_up_not_run_for_minutes(robot):
    """The problem file caps correction_gain at 1000 1/m; through the API a gain of 1e7 makes the
    integration crawl (steps of ~1e-7 m), and it is refused after 100000 evaluations (~3 s)."""
    from redundant_toc.redundancy.base import MAX_RATE_EVALUATIONS
    from redundant_toc.redundancy.pseudoinverse import ResolutionOptions

    line = LinePath(robot.fk(Q0), (0.0, -1.0), 0.5)
    with pytest.raises(SingularConfigurationError,
                       match=rf"integration crawls: {MAX_RATE_EVALUATIONS} evaluations reached only "
                             r"s = 0\.\d{4} m of 0\.5000 m, q = .* \(sigma_min\(J\) = 0\.2\d+ m/rad\)"):
        resolve_pseudoinverse(robot, line, Q0, ResolutionOptions(correction_gain=1e7))


# ------------------------------------------------------------------------- reachable shell
@pytest.mark.parametrize("first_link_m", [0.5, 1.0])
def test_inner_reach_radius_is_a_true_lower_bound(tmp_path, first_link_m):
    """The tip can never come closer to the base than the inner radius: for the reference arm
    max(0, l1 - l2 - l3) = 0 but the joint ranges keep it >= 0.119 m away; with l1 = 1.0 m the
    chain alone keeps it >= 0.22 m away."""
    from redundant_toc.model.robot import RobotModel
    from redundant_toc.redundancy.base import reach_annulus
    from redundant_toc.resources import models_dir

    text = (models_dir() / "three_link_planar.urdf").read_text()
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(text.replace('<origin xyz="0.50 0 0" rpy="0 0 0"/>',
                                 f'<origin xyz="{first_link_m} 0 0" rpy="0 0 0"/>'))
    arm = RobotModel(urdf)
    inner, outer = reach_annulus(arm)
    assert outer == pytest.approx(first_link_m + 0.78)
    assert inner >= max(0.0, first_link_m - 0.78) - 1e-12
    rng = np.random.default_rng(7)
    lower, upper = arm.joints.lower_rad, arm.joints.upper_rad
    q = rng.uniform(lower, upper, size=(20000, 3))
    q[:200, 1:] = np.sign(rng.uniform(-1, 1, (200, 2))) * upper[1:]  # corners of the ranges
    closest = np.linalg.norm(arm.fk_many(q) - arm.base_position(), axis=1).min()
    assert inner <= closest  # a guaranteed bound: never refuses a reachable point
    assert closest - inner < 0.03  # and a useful one
    if first_link_m == 0.5:
        assert 0.09 < inner < 0.119


@pytest.mark.parametrize("arm", ["robot", pytest.param("panda", marks=pytest.mark.robot_data)])
def test_tip_distances_all_at_once_equal_forward_kinematics(arm, request):
    """The inner radius's grid of tip distances, composed on all configurations at once, against
    Pinocchio's forward kinematics one configuration at a time (the distance from the first
    joint's origin; the first joint's angle left at random: it does not change the distance)."""
    import pinocchio as pin

    from redundant_toc.redundancy.base import _tip_distances

    robot = request.getfixturevalue(arm)
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(3)
    q = rng.uniform(np.maximum(robot.joints.lower_rad, -np.pi),
                    np.minimum(robot.joints.upper_rad, np.pi), size=(50, robot.nq))
    free = list(range(2, model.njoints))
    ours = _tip_distances(robot, free, q[:, [model.joints[j].idx_q for j in free]].T)
    expected = []
    for qk in q:
        pin.framesForwardKinematics(model, data, qk)
        expected.append(np.linalg.norm(data.oMf[robot.tip_id].translation
                                       - data.oMi[1].translation))
    np.testing.assert_allclose(ours, expected, rtol=0, atol=1e-12)
