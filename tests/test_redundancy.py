"""Pseudoinverse joint path: tracking, J q' = v, consistent q'' and the refusals (docs/theory.md §3)."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.errors import (
    JointLimitError,
    SingularConfigurationError,
    WorkspaceError,
)
from redundant_toc.paths.task import ArcPath, LinePath
from redundant_toc.redundancy.pseudoinverse import (
    ResolutionOptions,
    resolve_pseudoinverse,
)

Q1 = np.array([0.12, 0.406, 0.659])
Q2 = np.array([-0.1, 1.079, 1.89])


@pytest.fixture(scope="module")
def paths(robot):
    """Joint paths for a line and two arcs, keyed by name."""
    specs = {
        "line example 1": (Q1, lambda p: LinePath(p, [0.0, -1.0], 0.5)),
        "line example 2": (Q2, lambda p: LinePath(p, [-1.0, 0.0], 0.5)),
        "arc ccw": (Q1, lambda p: ArcPath(p, [0.8, 0.45], 2.0)),
        "arc cw": (Q1, lambda p: ArcPath(p, [0.7, 0.3], -2.5)),
    }
    out = {}
    for name, (q0, make) in specs.items():
        task = make(robot.fk(q0))
        out[name] = (task, resolve_pseudoinverse(robot, task, q0))
    return out


NAMES = ["line example 1", "line example 2", "arc ccw", "arc cw"]


@pytest.mark.parametrize("name", NAMES)
def test_tracks_the_task_path(robot, paths, name):
    task, jp = paths[name]
    s = np.linspace(0.0, task.length, 3001)
    err = np.linalg.norm(robot.fk_many(jp.q(s)) - task.position(s), axis=1)
    assert err.max() < 1e-6
    assert jp.max_task_error_m < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_times_dq_is_the_tangent(robot, paths, name):
    task, jp = paths[name]
    s = np.linspace(0.0, task.length, 51)
    q, dq, _ = jp.derivatives(s)
    Jdq = np.array([robot.jacobian(qi) @ dqi for qi, dqi in zip(q, dq)])
    np.testing.assert_allclose(Jdq, task.tangent(s), atol=1e-8)


@pytest.mark.parametrize("name", NAMES)
def test_derivatives_equal_finite_differences(paths, name):
    task, jp = paths[name]
    s = np.linspace(0.02, task.length - 0.02, 21)
    h = 1e-5
    _, dq, ddq = jp.derivatives(s)
    np.testing.assert_allclose(dq, (jp.q(s + h) - jp.q(s - h)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(ddq, (jp.dq(s + h) - jp.dq(s - h)) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("acceleration", ["consistent", "minimum_norm"])
@pytest.mark.parametrize("name", NAMES)
def test_rates_of_all_samples_at_once_are_the_rates_of_each(robot, paths, name, acceleration):
    """derivatives() evaluates q', q'' for a whole array of s at once (stacked solves and
    products): the values of the one-sample formula, to round-off."""
    task, jp = paths[name]
    if acceleration != "consistent":
        jp = resolve_pseudoinverse(robot, task, jp.q_start,
                                   ResolutionOptions(acceleration=acceleration))
    s = np.random.default_rng(NAMES.index(name)).uniform(0.0, task.length, 300)
    q, dq, ddq = jp.derivatives(s)
    for k in range(s.shape[0]):
        dq_k, ddq_k = jp._rates(float(s[k]), q[k])
        np.testing.assert_allclose(dq[k], dq_k, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(ddq[k], ddq_k, rtol=1e-13, atol=1e-12)


def test_minimum_norm_acceleration_differs_by_a_null_space_term(robot, paths):
    """The source's q'' = J+ (w - J' q') [4.7.3] is not the derivative of q' = J+ v."""
    task, consistent = paths["arc ccw"]
    source = resolve_pseudoinverse(
        robot, task, Q1, ResolutionOptions(acceleration="minimum_norm")
    )
    s = np.linspace(0.05, task.length - 0.05, 11)
    q, dq, ddq_c = consistent.derivatives(s)
    _, _, ddq_m = source.derivatives(s)
    diff = ddq_c - ddq_m
    assert np.abs(diff).max() > 1e-3  # they differ...
    for qi, di in zip(q, diff):  # ...by a term the tip does not feel
        np.testing.assert_allclose(robot.jacobian(qi) @ di, 0.0, atol=1e-8)


def test_end_configuration_is_where_the_path_arrives(robot, paths):
    task, jp = paths["line example 1"]
    np.testing.assert_allclose(robot.fk(jp.q_end), task.end, atol=1e-9)
    np.testing.assert_allclose(jp.q_start, Q1, atol=1e-14)


def test_refuses_a_path_beyond_reach(robot):
    p0 = robot.fk(Q1)
    with pytest.raises(WorkspaceError, match=r"leaves the arm's reach at s = 1\.3"):
        resolve_pseudoinverse(robot, LinePath(p0, [0.0, -1.0], 1.5), Q1)


def test_refuses_a_stretched_out_singularity(robot):
    p0 = robot.fk(Q1)
    radial = p0 / np.linalg.norm(p0)
    line = LinePath(p0, radial, robot.reach_radius() - np.linalg.norm(p0) - 1e-5)
    with pytest.raises(SingularConfigurationError, match=r"singularity at s = 0\.\d+ m, q = \("):
        resolve_pseudoinverse(robot, line, Q1)


def test_refuses_a_joint_past_its_range(robot):
    line = LinePath(robot.fk(Q2), [0.0, -1.0], 0.9)
    with pytest.raises(JointLimitError,
                       match=r"joint3 leaves its range \[-120\.0, 120\.0\] deg at s = 0\.15"):
        resolve_pseudoinverse(robot, line, Q2)


def test_refuses_a_singular_or_out_of_range_start(robot):
    with pytest.raises(SingularConfigurationError, match="s = 0.0000 m"):
        resolve_pseudoinverse(robot, LinePath([1.28, 0.0], [-1.0, 0.0], 0.1), np.zeros(3))
    with pytest.raises(JointLimitError, match="joint2"):
        q0 = np.array([0.0, 2.5, 0.1])
        resolve_pseudoinverse(robot, LinePath(robot.fk(q0), [0.0, 1.0], 0.1), q0)
