"""The inverse-kinematic function (docs/theory.md §4.3): grad F and its path derivative against finite
differences, the joint path it defines, and example 3 against the source's figures and toppra."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.compare import constant_parts
from redundant_toc.io.problem import load_problem
from redundant_toc.obstacles.clearance import compute_clearance, format_clearance
from redundant_toc.obstacles.obstacle import Obstacle
from redundant_toc.pipeline import build, solve
from redundant_toc.redundancy.inverse_function import (
    ObstacleFunction,
    conditioning,
    resolve_inverse_function,
)
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

Q0 = np.array([0.12, 0.406, 0.659])  # docs/theory.md §12, examples 1 and 3
SOURCE_OBSTACLE = Obstacle((0.6, -0.3), 0.0, (1.0, 1.0, -1.0), (1.0, 1.0, 1.0), (0.0, 0.0))


@pytest.fixture(scope="module")
def inverse_path(robot, line, chain):
    return resolve_inverse_function(robot, line, Q0, [SOURCE_OBSTACLE], chain=chain)


def random_case(robot, seed):
    """A configuration, a direction, and two obstacles with random constants."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.8 * robot.joints.lower_rad, 0.8 * robot.joints.upper_rad)
    dq = rng.normal(size=robot.nq)
    obstacles = [
        Obstacle(
            tuple(rng.uniform(-1.0, 1.0, 2)),
            0.0,
            tuple(rng.uniform(-1.0, 1.0, 3)),
            tuple(rng.uniform(0.3, 2.5, 3)),
            (0.0, 0.0),
        )
        for _ in range(2)
    ]
    return q, dq, ObstacleFunction(obstacles)


@pytest.mark.parametrize("seed", range(6))
def test_grad_F_equals_finite_differences(robot, chain, seed):
    q, _, F = random_case(robot, seed)
    P, Jp, _ = chain.jacobians(q)
    grad = F.terms(P, Jp).grad
    h = 1e-6
    fd = np.array([
        (F.value(chain.points(q + h * e)) - F.value(chain.points(q - h * e))) / (2 * h)
        for e in np.eye(robot.nq)
    ])
    # central differences of a smooth F with h = 1e-6: truncation ~h^2, rounding ~1e-10/h
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)
    assert F.terms(P, Jp).F == pytest.approx(F.value(P), rel=1e-14)


@pytest.mark.parametrize("seed", range(6))
def test_path_derivative_of_grad_F_equals_finite_differences(robot, chain, seed):
    q, dq, F = random_case(robot, seed)
    P, Jp, dJp = chain.jacobians(q, dq)
    dgrad = F.terms(P, Jp, dJp, dq).dgrad
    h = 1e-6
    plus = F.terms(*chain.jacobians(q + h * dq)[:2]).grad
    minus = F.terms(*chain.jacobians(q - h * dq)[:2]).grad
    np.testing.assert_allclose(dgrad, (plus - minus) / (2 * h), rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("seed", range(3))
def test_link_point_jacobians_equal_finite_differences(robot, chain, seed):
    rng = np.random.default_rng(seed)
    q, dq = rng.uniform(-2.0, 2.0, 3), rng.normal(size=3)
    P, Jp, dJp = chain.jacobians(q, dq)
    h = 1e-6
    np.testing.assert_allclose(
        Jp @ dq, (chain.points(q + h * dq) - chain.points(q - h * dq)) / (2 * h), atol=1e-8
    )
    dJ_fd = (chain.jacobians(q + h * dq)[1] - chain.jacobians(q - h * dq)[1]) / (2 * h)
    np.testing.assert_allclose(dJp, dJ_fd, atol=1e-8)
    np.testing.assert_allclose(P[-1], robot.fk(q), atol=1e-15)


def test_joint_path_tracks_the_line_and_holds_F(robot, line, inverse_path):
    assert inverse_path.max_task_error_m < 1e-9
    assert inverse_path.max_function_error < 1e-9  # beta = 0: F stays at F(q0)
    s = np.linspace(0.0, line.length, 41)
    q, dq, _ = inverse_path.derivatives(s)
    for qi, dqi, vi in zip(q, dq, line.tangent(s)):
        np.testing.assert_allclose(robot.jacobian(qi) @ dqi, vi, atol=1e-8)
    assert inverse_path.min_conditioning > 0.05


@pytest.mark.parametrize("s", [0.05, 0.2331, 0.41])
def test_joint_path_derivatives_equal_finite_differences(inverse_path, s):
    h = 1e-5
    q, dq, ddq = inverse_path.derivatives(np.array([s - h, s, s + h]))
    np.testing.assert_allclose(dq[1], (q[2] - q[0]) / (2 * h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(ddq[1], (dq[2] - dq[0]) / (2 * h), rtol=1e-6, atol=1e-6)


def test_non_zero_beta_is_followed(robot, line, chain):
    obstacle = replace(SOURCE_OBSTACLE, beta=(0.2, -0.3))
    path = resolve_inverse_function(robot, line, Q0, [obstacle], chain=chain)
    F = ObstacleFunction([obstacle])
    s = np.linspace(0.0, line.length, 11)
    F0 = F.value(chain.points(Q0))
    values = [F.value(chain.points(qi)) for qi in path.q(s)]
    np.testing.assert_allclose(values, F0 + 0.2 * s - 0.3 * s**2, atol=1e-9)
    h = 1e-5
    q, dq, ddq = path.derivatives(np.array([0.3 - h, 0.3, 0.3 + h]))
    np.testing.assert_allclose(ddq[1], (dq[2] - dq[0]) / (2 * h), rtol=1e-6, atol=1e-6)


def test_conditioning_is_zero_when_grad_F_is_a_row_of_J(robot):
    J = robot.jacobian(Q0)
    assert conditioning(J, J[0] + 0.3 * J[1]) < 1e-12
    null = np.linalg.svd(J)[2][-1]
    assert conditioning(J, null) == pytest.approx(1.0)


# ---------------------------------------------------------------- example 3 (docs/theory.md §12)
@pytest.fixture(scope="module")
def example3():
    problem = load_problem(EXAMPLES / "example3.toml")
    return {
        method: (replace(problem, resolution_method=method),
                 build(replace(problem, resolution_method=method)))
        for method in ("pseudoinverse", "inverse_function")
    }


def test_example3_clearance_matches_the_source(example3, chain):
    pinv = example3["pseudoinverse"][1].avoidance.clearance
    inv = example3["inverse_function"][1].avoidance.clearance
    # docs/theory.md §4.6: the pseudoinverse passes about 6 cm from the point, link 2 nearest
    assert pinv.min_clearance_m < 0.07 and pinv.worst.link == "link2"
    # with alpha = (1, 1, -1), a = 1, beta = 0 every link stays at least 15 cm (about 20 cm) away
    assert inv.min_clearance_m >= 0.15
    assert inv.min_clearance_m == pytest.approx(0.20, abs=0.01)
    # refined minimum agrees with a dense independent sampling of the segments
    dense = compute_clearance(chain, example3["inverse_function"][1].joint_path,
                              example3["inverse_function"][1].obstacles, samples=20001)
    assert dense.min_clearance_m == pytest.approx(inv.min_clearance_m, abs=1e-9)


def test_example3_time_optimal_motion_is_faster_with_the_inverse_function(example3):
    pinv = solve(*example3["pseudoinverse"][:1], parts=example3["pseudoinverse"][1]).report
    inv = solve(*example3["inverse_function"][:1], parts=example3["inverse_function"][1]).report
    assert inv.max_path_error_m <= 1e-6 and pinv.max_path_error_m <= 1e-6
    assert inv.duration_s < pinv.duration_s  # docs/theory.md §4.6, the source's section 5.3.1
    assert inv.resolution_method == "inverse_function"
    assert inv.min_clearance_m >= 0.15 and len(inv.clearance_by_link_m) == 3
    assert "link2           0.2018 m to obstacle 1" in format_clearance(inv)
    where = inv.clearance_where[1]
    assert 0.0 <= where["t_s"] <= inv.duration_s and 0.0 <= where["s_m"] <= 0.5


def test_example3_inverse_function_agrees_with_toppra(example3):
    problem, parts = example3["inverse_function"]
    const = replace(problem, limits_kind="constant")
    cparts = constant_parts(parts)
    ours = solve(const, parts=cparts, solver="bobrow").report.duration_s
    theirs = solve(const, parts=cparts, solver="toppra", grid_points=2000).report.duration_s
    assert abs(ours - theirs) / theirs < 0.003


def test_pseudoinverse_path_is_the_redundancy_module_one(robot, line, example3):
    reference = resolve_pseudoinverse(robot, line, Q0)
    path = example3["pseudoinverse"][1].joint_path
    np.testing.assert_allclose(path.q_end, reference.q_end, atol=1e-12)
