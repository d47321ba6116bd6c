"""Obstacles: segment clearance, the null-space resolution, constants found automatically, the
problem-file tables, and every refusal (API and CLI)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from redundant_toc.cli import main
from redundant_toc.compare import constant_parts
from redundant_toc.errors import (
    EXIT_BAD_INPUT,
    EXIT_INFEASIBLE,
    CollisionError,
    ObstacleError,
    ObstacleSpecError,
    ProblemFileError,
    SingularConfigurationError,
)
from redundant_toc.io.problem import load_problem, problem_from_dict
from redundant_toc.obstacles.clearance import segment_clearances, segment_distance_terms
from redundant_toc.obstacles.obstacle import Obstacle
from redundant_toc.paths.task import LinePath
from redundant_toc.pipeline import build, solve
from redundant_toc.redundancy.null_space import ClearancePotential, resolve_null_space
from redundant_toc.redundancy.resolve import resolve_with_obstacles
from redundant_toc.redundancy.tuning import tune_obstacle_constants

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
Q0 = np.array([0.12, 0.406, 0.659])
POINT = Obstacle((0.6, -0.3))
SOURCE_CONSTANTS = dict(weights=(1.0, 1.0, -1.0), powers=(1.0, 1.0, 1.0), beta=(0.0, 0.0))


# ---------------------------------------------------------------- clearance geometry
def brute_force_clearance(P, center, radius, samples=20001):
    lam = np.linspace(0.0, 1.0, samples)[:, None]
    out = []
    for a, b in zip(P[:-1], P[1:]):
        out.append(np.linalg.norm(a + lam * (b - a) - center, axis=1).min() - radius)
    return np.array(out)


@pytest.mark.parametrize("seed", range(5))
def test_segment_clearance_is_the_distance_to_the_whole_segment(robot, chain, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-2.0, 2.0, 3)
    center, radius = rng.uniform(-1.0, 1.0, 2), rng.uniform(0.0, 0.2)
    P = chain.points(q)
    got = segment_clearances(P, center[None, :], np.array([radius]))[:, 0]
    # sampling 20001 points per link of <= 0.5 m finds the distance within (0.5/20000)^2 / 2
    np.testing.assert_allclose(got, brute_force_clearance(P, center, radius), atol=1e-9)


def test_segment_clearance_sees_the_middle_of_a_link(chain):
    q = np.zeros(3)  # stretched along x: joints at x = 0, 0.5, 0.93, 1.28
    got = segment_clearances(chain.points(q), np.array([[0.25, 0.1]]), np.array([0.02]))
    assert got[0, 0] == pytest.approx(0.08)  # to the middle of link 1, not to its end points


@pytest.mark.parametrize("seed", range(5))
def test_segment_distance_gradients_equal_finite_differences(robot, chain, seed):
    rng = np.random.default_rng(seed)
    q, dq = rng.uniform(-2.0, 2.0, 3), rng.normal(size=3)
    center = rng.uniform(-1.0, 1.0, 2)
    P, Jp, dJp = chain.jacobians(q, dq)
    d, grad, dgrad = segment_distance_terms(P, Jp, dJp, dq, center, 0.05)
    h = 1e-6

    def dist(x):
        return segment_distance_terms(*chain.jacobians(x)[:2], None, None, center, 0.05)[0]

    fd = np.array([(dist(q + h * e) - dist(q - h * e)) / (2 * h) for e in np.eye(3)]).T
    np.testing.assert_allclose(grad, fd, rtol=1e-6, atol=1e-8)
    g_plus = segment_distance_terms(*chain.jacobians(q + h * dq)[:2], None, None, center, 0.05)[1]
    g_minus = segment_distance_terms(*chain.jacobians(q - h * dq)[:2], None, None, center, 0.05)[1]
    np.testing.assert_allclose(dgrad, (g_plus - g_minus) / (2 * h), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_clearance_potential_gradients_equal_finite_differences(robot, chain, seed):
    rng = np.random.default_rng(seed)
    while True:  # redraw (seeded) until no obstacle touches a link: H is defined only then
        q, dq = rng.uniform(-2.0, 2.0, 3), rng.normal(size=3)
        H = ClearancePotential([Obstacle(tuple(rng.uniform(-1.5, 1.5, 2)), 0.02) for _ in range(2)])
        P, Jp, dJp = chain.jacobians(q, dq)
        value, grad, dgrad, d_min = H.terms(P, Jp, dJp, dq)
        if d_min > 0.0:
            break
    h = 1e-6
    fd = [(H.terms(*chain.jacobians(q + h * e)[:2])[0] - H.terms(*chain.jacobians(q - h * e)[:2])[0])
          / (2 * h) for e in np.eye(3)]
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-6)
    g_plus = H.terms(*chain.jacobians(q + h * dq)[:2])[1]
    g_minus = H.terms(*chain.jacobians(q - h * dq)[:2])[1]
    np.testing.assert_allclose(dgrad, (g_plus - g_minus) / (2 * h), rtol=1e-5, atol=1e-5)


# ---------------------------------------------------------------- null-space resolution
@pytest.fixture(scope="module")
def null_path(robot, line, chain):
    return resolve_null_space(robot, line, Q0, [POINT], chain=chain)


def test_null_space_tracks_the_path_and_moves_away(robot, line, null_path, chain):
    assert null_path.max_task_error_m < 1e-9
    s = np.linspace(0.0, line.length, 21)
    q, dq, _ = null_path.derivatives(s)
    for qi, dqi, vi in zip(q, dq, line.tangent(s)):
        np.testing.assert_allclose(robot.jacobian(qi) @ dqi, vi, atol=1e-8)
    result = resolve_with_obstacles(robot, line, Q0, [POINT], "null_space")
    assert result.clearance.min_clearance_m > 0.15  # the pseudoinverse: 0.062 m


@pytest.mark.parametrize("s", [0.05, 0.25, 0.45])
def test_null_space_derivatives_equal_finite_differences(null_path, s):
    h = 1e-5
    q, dq, ddq = null_path.derivatives(np.array([s - h, s, s + h]))
    np.testing.assert_allclose(dq[1], (q[2] - q[0]) / (2 * h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(ddq[1], (dq[2] - dq[0]) / (2 * h), rtol=1e-5, atol=1e-5)


def test_null_space_agrees_with_toppra_on_example3():
    problem = replace(load_problem(EXAMPLES / "example3.toml"), resolution_method="null_space")
    parts = constant_parts(build(problem))
    const = replace(problem, limits_kind="constant")
    ours = solve(const, parts=parts, solver="bobrow").report
    theirs = solve(const, parts=parts, solver="toppra", grid_points=2000).report
    assert abs(ours.duration_s - theirs.duration_s) / theirs.duration_s < 0.003
    assert ours.max_path_error_m <= 1e-6 and ours.min_clearance_m > 0.15


# ---------------------------------------------------------------- constants found automatically
def test_found_constants_clear_at_least_the_hand_picked_ones(robot, line, chain):
    hand = resolve_with_obstacles(robot, line, Q0, [replace(POINT, **SOURCE_CONSTANTS)],
                                  "inverse_function")
    # a reduced budget keeps the test short; the default is 80
    found = resolve_with_obstacles(robot, line, Q0, [POINT], "inverse_function", search_budget=24,
                                   progress=False)
    assert found.clearance.min_clearance_m >= hand.clearance.min_clearance_m
    assert found.joint_path.max_task_error_m <= 1e-6
    assert found.tuning.evaluations <= 24
    assert all(o.has_constants for o in found.obstacles)
    assert found.report_fields()["obstacles"][0]["found_automatically"] == [
        "weights", "powers", "beta"]


def test_given_constants_are_kept_by_the_search(robot, line, chain):
    given = Obstacle((0.6, -0.3), 0.0, weights=(1.0, 1.0, -1.0))
    result = tune_obstacle_constants(robot, chain, line, Q0, [given], budget=8, progress=False)
    assert result.obstacles[0].weights == (1.0, 1.0, -1.0)
    assert result.searched == (("powers", "beta"),)


def test_the_same_search_is_not_run_twice(robot, line, chain):
    """The search is deterministic: the same inputs give the constants found before (the winner
    check of a redundancy search solves its problem again); other inputs search again."""
    given = Obstacle((0.6, -0.3), 0.0, weights=(1.0, 1.0, -1.0))
    first = tune_obstacle_constants(robot, chain, line, Q0, [given], budget=8, seed=3,
                                    progress=False)
    again = tune_obstacle_constants(robot, chain, line, Q0, [given], budget=8, seed=3,
                                    progress=False)
    assert again is first
    other = tune_obstacle_constants(robot, chain, line, Q0, [given], budget=8, seed=4,
                                    progress=False)
    assert other is not first and other.evaluations >= 1


def test_two_obstacle_example_clears_both():
    problem = load_problem(EXAMPLES / "two_obstacles.toml")
    assert len(problem.obstacles) == 2
    problem = replace(problem, avoidance={**problem.avoidance, "search_budget": 16})
    report = solve(problem, grid_points=300).report
    assert report.min_clearance_m > 0.1
    assert {w["obstacle"] for w in report.clearance_where} <= {1, 2}
    assert report.max_path_error_m <= 1e-6
    ns = replace(problem, resolution_method="null_space")
    assert build(ns).avoidance.clearance.min_clearance_m > 0.1


# ---------------------------------------------------------------- refusals
def test_refuses_an_obstacle_on_the_path(robot, line):
    with pytest.raises(ObstacleError, match=r"on the end-effector path.*s = 0\.3000 m"):
        resolve_with_obstacles(robot, line, Q0, [Obstacle((1.0, 0.3))], "pseudoinverse")
    with pytest.raises(ObstacleError, match="next to the end-effector path"):
        resolve_with_obstacles(robot, line, Q0, [Obstacle((1.05, 0.3), 0.045)], "null_space")


def test_refuses_an_obstacle_on_top_of_a_joint(robot, line, chain):
    joint2 = tuple(chain.points(Q0)[1])
    with pytest.raises(ObstacleError, match=r"on top of joint2 .*\[J; grad F\] is singular"):
        resolve_with_obstacles(robot, line, Q0, [Obstacle(joint2, **SOURCE_CONSTANTS)],
                               "inverse_function")
    with pytest.raises(ObstacleError, match="on top of joint1"):
        resolve_with_obstacles(robot, line, Q0, [Obstacle((0.0, 0.005))], "inverse_function")


def test_refuses_a_zero_power():
    with pytest.raises(ObstacleSpecError, match=r"power a_2 = 0.*singular"):
        Obstacle((0.6, -0.3), powers=(1.0, 0.0, 1.0))


def test_refuses_an_obstacle_no_resolution_can_clear(robot):
    # a long line away from the base; a disc beside the base blocks every direction link 1 can
    # take at the end point (0.3, -1.0), but not the start configuration's
    start = robot.fk(Q0)
    chord = np.array([0.3, -1.0]) - start
    far = LinePath(start, chord / np.linalg.norm(chord), float(np.linalg.norm(chord)))
    angle = np.radians(-73.3)
    disc = Obstacle((0.12 * np.cos(angle), 0.12 * np.sin(angle)), 0.1)
    for method in ("pseudoinverse", "inverse_function"):
        with pytest.raises(ObstacleError, match=r"no redundancy resolution can clear obstacle 1"):
            resolve_with_obstacles(robot, far, Q0, [disc], method, search_budget=8,
                                   progress=False)


def test_refuses_a_collision_of_the_pseudoinverse():
    problem = replace(load_problem(EXAMPLES / "two_obstacles.toml"),
                      resolution_method="pseudoinverse")
    with pytest.raises(CollisionError, match=r"link1 enters obstacle 2 .* s = 0\.5000 m"):
        build(problem)


def test_refuses_an_ill_conditioned_augmented_jacobian(robot, line):
    bad = Obstacle((0.25, 0.3), 0.05, **SOURCE_CONSTANTS)
    with pytest.raises(SingularConfigurationError, match=r"\[J; grad F\] becomes singular at s = "):
        resolve_with_obstacles(robot, line, Q0, [Obstacle((0.6, -0.3), **SOURCE_CONSTANTS), bad],
                               "inverse_function")


# ---------------------------------------------------------------- problem files and the CLI
BASE = {
    "path": {"kind": "line", "direction": [0.0, -1.0], "length": 0.5},
    "initial": {"joint_angles": [0.12, 0.406, 0.659]},
}


def with_obstacles(obstacles, method="inverse_function", **redundancy):
    return {**BASE, "redundancy": {"method": method, **redundancy}, "obstacles": obstacles}


@pytest.mark.parametrize(
    "data, pattern",
    [
        (with_obstacles([{"centre": [0.6, -0.3]}]), r"unknown key 'centre'; did you mean 'center'"),
        (with_obstacles([{"center": [0.6]}]), r"center must have 2 numbers"),
        (with_obstacles([{"center": [0.6, float("nan")]}]), r"center\[1\] must be finite"),
        (with_obstacles([{"center": [0.6, -0.3], "radius": -0.1}]), r"radius must be >= 0"),
        (with_obstacles([{"center": [0.6, -0.3], "powers": [1.0, 0.0, 1.0]}]), r"a_2 = 0"),
        (with_obstacles([{"center": [0.6, -0.3], "weights": [0, 0, 0]}]), r"weights are all 0"),
        (with_obstacles([{"center": [0.6, -0.3], "beta": [0.0]}]), r"beta must have 2 numbers"),
        (with_obstacles({"center": [0.6, -0.3]}), r"written \[\[obstacles\]\]"),
        (with_obstacles([], method="null_space"), r"no \[\[obstacles\]\] table"),
        (with_obstacles([{"center": [0.6, -0.3]}], method="inverse_fn"),
         r"did you mean 'inverse_function'"),
        (with_obstacles([{"center": [0.6, -0.3]}], search_budget=2), r"search_budget"),
        (with_obstacles([{"center": [0.6, -0.3]}], acceleration="minimum_norm"),
         r"pseudoinverse only"),
    ],
)
def test_problem_file_refuses_bad_obstacle_tables(data, pattern):
    with pytest.raises(ProblemFileError, match=pattern):
        problem_from_dict(data)


def test_problem_file_reads_the_obstacle_tables():
    problem = load_problem(EXAMPLES / "example3.toml")
    assert problem.resolution_method == "inverse_function"
    assert problem.obstacles == (Obstacle((0.6, -0.3), 0.0, (1.0, 1.0, -1.0), (1.0, 1.0, 1.0),
                                          (0.0, 0.0)),)


def test_wrong_number_of_weights_is_refused_at_build():
    problem = problem_from_dict(with_obstacles([{"center": [0.6, -0.3], "weights": [1.0, 1.0]}]))
    with pytest.raises(ObstacleSpecError, match=r"weights has 2 numbers but the arm has 3 links"):
        build(problem)


def test_cli_writes_the_clearance_to_json(tmp_path, capsys):
    out = tmp_path / "e3.json"
    assert main(["solve", "example3", "--json", str(out), "--grid-points", "300"]) == 0
    data = json.loads(out.read_text())
    assert data["resolution_method"] == "inverse_function"
    assert data["min_clearance_m"] >= 0.15
    assert len(data["clearance_by_link_m"]) == 3
    assert data["obstacles"][0]["weights"] == [1.0, 1.0, -1.0]


def toml_problem(tmp_path, obstacles: str, method: str = "inverse_function") -> Path:
    path = tmp_path / "p.toml"
    path.write_text(
        '[path]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.5\n'
        "[initial]\njoint_angles = [0.12, 0.406, 0.659]\n"
        f'[solver]\ngrid_points = 200\n[redundancy]\nmethod = "{method}"\n' + obstacles
    )
    return path


def test_a_collision_names_the_argument_and_the_problem_file_its_key(tmp_path, capsys):
    """The library advises in its own words (method=..., with the error's fields filled); the
    problem-file layer adds the key to change."""
    obstacles = ('[[obstacles]]\ncenter = [0.6, -0.3]\n[[obstacles]]\ncenter = [0.3, -0.2]\n'
                 'radius = 0.05\n')
    problem = load_problem(toml_problem(tmp_path, obstacles, "pseudoinverse"))
    with pytest.raises(CollisionError) as refused:
        build(problem)
    message = str(refused.value)
    assert 'use method="inverse_function" (omit weights' in message
    assert message.endswith('or "null_space", or move the obstacle (redundancy.method)')
    assert refused.value.parameters == ("method",)
    assert refused.value.s_m is not None and len(refused.value.q_rad) == 3
    assert main(["solve", str(toml_problem(tmp_path, obstacles, "pseudoinverse"))]) == 3
    assert capsys.readouterr().err.strip().endswith("(redundancy.method)")


@pytest.mark.parametrize(
    "obstacles, method, code, pattern",
    [
        ('[[obstacles]]\ncenter = [1.0, 0.3]\n', "inverse_function", EXIT_INFEASIBLE,
         "on the end-effector path"),
        ('[[obstacles]]\ncenter = [0.4964, 0.0599]\nweights = [1, 1, -1]\npowers = [1, 1, 1]\n'
         'beta = [0, 0]\n', "inverse_function", EXIT_INFEASIBLE, "on top of joint2"),
        ('[[obstacles]]\ncenter = [0.6, -0.3]\npowers = [1, 0, 1]\n', "inverse_function",
         EXIT_BAD_INPUT, "a_2 = 0"),
        ('[[obstacles]]\ncenter = [0.6, -0.3]\n[[obstacles]]\ncenter = [0.3, -0.2]\n'
         'radius = 0.05\n', "pseudoinverse", EXIT_INFEASIBLE, "collides: link1 enters obstacle 2"),
    ],
)
def test_cli_refusals_are_one_line(tmp_path, capsys, obstacles, method, code, pattern):
    assert main(["solve", str(toml_problem(tmp_path, obstacles, method))]) == code
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: ")
    assert pattern in err


