"""The self-motion prescribed by a B-spline z(s): the spline against scipy's, C = 0 against the
pseudoinverse (reference arm and Panda), the tip on the path, q' and q'' against finite
differences and against the projection formula with numpy's pseudoinverse, the refusals, and our
duration against toppra on a driven path."""

from __future__ import annotations

import numpy as np
import pytest
from marks import robot_data
from scipy.integrate import solve_ivp
from scipy.interpolate import BSpline

import redundant_toc as rt
from redundant_toc.errors import JointLimitError, ObstacleSpecError, OptionError
from redundant_toc.redundancy.null_space_spline import (
    NullSpaceSpline,
    NullSpaceSplineJointPath,
    bspline_basis,
)
from redundant_toc.redundancy.resolve import resolve_with_obstacles

#: examples/example1.toml and the line of example 2 (docs/theory.md §12)
Q0 = np.array([0.12, 0.406, 0.659])
Q0_EXAMPLE2 = np.array([-0.1, 1.079, 1.89])
#: a self-motion that moves the reference arm's joints by up to 0.18 rad from the pseudoinverse
#: path along example 1's line (0 at both ends: the path starts and ends on the pseudoinverse rate)
DRIVEN = 2.0 * np.array([[0.0, 0.0, 0.0], [1.0, -1.0, 0.5], [-0.5, 1.0, 1.0],
                         [0.5, 0.5, -1.0], [0.0, 0.0, 0.0]])
#: the Panda's position task of tests/test_panda.py: 0.5 m in +y
PANDA_Q0 = np.array([-0.6, -0.4, 0.0, -2.2, 0.0, 1.8, 0.785])
AGREE = 3e-3  # 0.3 %


@pytest.fixture(scope="module")
def pseudoinverse(robot, line):
    return rt.resolve(robot, line, Q0)


@pytest.fixture(scope="module")
def driven(robot, line):
    return rt.resolve(robot, line, Q0, method="null_space_spline", coefficients=DRIVEN)


@pytest.fixture(scope="module")
def panda_line(panda):
    return rt.LinePath(panda.fk(PANDA_Q0), [0.0, 1.0, 0.0], 0.5)


# ---------------------------------------------------------------- the spline
@pytest.mark.parametrize("m", [4, 5, 9])
def test_spline_equals_scipy_bspline(m):
    rng = np.random.default_rng(m)
    C = rng.normal(size=(m, 3))
    spline = NullSpaceSpline(C, 0.5, dof=3)
    # clamped, m - 3 equal spans
    expected_knots = np.r_[np.zeros(3), np.linspace(0.0, 0.5, m - 2), np.full(3, 0.5)]
    np.testing.assert_allclose(spline.knots, expected_knots, atol=1e-15)
    reference = BSpline(spline.knots, C, 3)
    s = np.r_[np.linspace(0.0, 0.5, 1001), spline.knots]
    for order in (0, 1, 2):
        want = reference(s, nu=order)
        scale = np.abs(want).max()
        # power form of each span from four samples: rounding of a few 1e-15 relative
        np.testing.assert_allclose(spline(s, order), want, rtol=0, atol=1e-12 * scale)
        one_by_one = np.array([spline(float(x), order) for x in s])
        np.testing.assert_allclose(one_by_one, want, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(spline(0.0), C[0], atol=1e-13)
    np.testing.assert_allclose(spline(0.5), C[-1], atol=1e-13)


def test_basis_equals_scipy_design_matrix():
    knots = np.r_[np.zeros(4), [0.1, 0.25, 0.3], np.full(4, 0.5)]  # non-uniform too
    s = np.r_[np.linspace(0.0, 0.5, 501), knots]
    want = BSpline.design_matrix(s, knots, 3).toarray()
    np.testing.assert_allclose(bspline_basis(knots, s), want, rtol=0, atol=1e-14)
    np.testing.assert_allclose(bspline_basis(knots, s).sum(axis=1), 1.0, atol=1e-14)


# ---------------------------------------------------------------- C = 0 is the pseudoinverse
def test_zero_coefficients_give_the_pseudoinverse_path(robot, line, pseudoinverse):
    path = rt.resolve(robot, line, Q0, method="null_space_spline", coefficients=np.zeros((5, 3)))
    assert isinstance(path, NullSpaceSplineJointPath)
    s = np.linspace(0.0, line.length, 201)
    for ours, theirs in zip(path.derivatives(s), pseudoinverse.derivatives(s)):
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)


@robot_data
def test_zero_coefficients_give_the_pseudoinverse_path_on_the_panda(panda, panda_line):
    path = rt.resolve_null_space_spline(panda, panda_line, PANDA_Q0, np.zeros((4, 7)))
    reference = rt.resolve(panda, panda_line, PANDA_Q0)
    s = np.linspace(0.0, panda_line.length, 101)
    for ours, theirs in zip(path.derivatives(s), reference.derivatives(s)):
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)


# ---------------------------------------------------------------- a driven self-motion
def test_driven_path_keeps_the_tip_on_the_path(robot, line, driven):
    s = np.linspace(0.0, line.length, 1001)
    err = np.linalg.norm(robot.fk_many(driven.q(s)) - line.position(s), axis=1)
    assert err.max() < 1e-8 and driven.max_task_error_m < 1e-8


def test_driven_path_moves_the_joints_away_from_the_pseudoinverse(line, driven, pseudoinverse):
    s = np.linspace(0.0, line.length, 201)
    apart = np.abs(driven.q(s) - pseudoinverse.q(s)).max()
    assert apart > 0.1  # rad (0.18 rad measured)


@pytest.mark.parametrize("s", [0.05, 0.25, 0.4])  # 0.25 m: the interior knot of DRIVEN's spline
def test_driven_derivatives_equal_finite_differences(driven, s):
    h = 1e-5
    q, dq, ddq = driven.derivatives(np.array([s - h, s, s + h]))
    # central differences: truncation h^2/6 |q'''| ~ 1e-10; the dense output's own error
    # (~1e-13 rad, interpolation between steps) over 2h: ~1e-8 (6e-9 measured)
    np.testing.assert_allclose(dq[1], (q[2] - q[0]) / (2 * h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(ddq[1], (dq[2] - dq[0]) / (2 * h), rtol=1e-5, atol=1e-5)


def test_rate_is_the_projection_of_z(robot, line, driven):
    """q' = J^+ v + (I - J^+ J) z(s), J^+ from numpy's SVD (the task error is ~1e-11 m, its
    feedback K e ~ 1e-9 m/m)."""
    s = np.linspace(0.0, line.length, 11)
    q, dq, _ = driven.derivatives(s)
    for si, qi, dqi, vi in zip(s, q, dq, line.tangent(s)):
        J = robot.jacobian(qi)
        J_pinv = np.linalg.pinv(J)
        z = driven.spline(si)
        np.testing.assert_allclose(dqi, J_pinv @ vi + (np.eye(3) - J_pinv @ J) @ z, atol=1e-8)
        np.testing.assert_allclose(J @ dqi, vi, atol=1e-8)


def test_driven_path_equals_a_tighter_integration(robot, line, driven):
    """q(s) against solve_ivp at rtol 1e-13 of q' = J^+ (v + K (r - fk)) + (I - J^+ J) z(s), J^+
    from numpy's SVD, restarted at the interior knot: the spline's knots cost no accuracy."""
    K = driven.options.correction_gain

    def rate(s, q):
        J = robot.jacobian(q)
        J_pinv = np.linalg.pinv(J)
        u = line.tangent(s) + K * (line.position(s) - robot.fk(q))
        return J_pinv @ u + (np.eye(3) - J_pinv @ J) @ driven.spline(s)

    q_start = Q0
    for lo, hi in zip((0.0,) + driven.spline.breakpoints, driven.spline.breakpoints + (0.5,)):
        tight = solve_ivp(rate, (lo, hi), q_start, method="DOP853", rtol=1e-13, atol=1e-14,
                          dense_output=True)
        s = np.linspace(lo, hi, 26)
        # rtol 1e-11 of the resolution: a global error of a few 1e-12 rad (1e-9 rad when a
        # step crosses the knot)
        np.testing.assert_allclose(driven.q(s), tight.sol(s).T, rtol=0, atol=5e-11)
        q_start = tight.y[:, -1]


@robot_data
def test_panda_driven_path_tracks_and_differs(panda, panda_line):
    C = np.random.default_rng(1).normal(scale=0.5, size=(6, 7))
    path = rt.resolve(panda, panda_line, PANDA_Q0, method="null_space_spline", coefficients=C)
    reference = rt.resolve(panda, panda_line, PANDA_Q0)
    s = np.linspace(0.0, panda_line.length, 201)
    err = np.linalg.norm(panda.fk_many(path.q(s)) - panda_line.position(s), axis=1)
    assert err.max() < 1e-8
    assert np.abs(path.q(s) - reference.q(s)).max() > 0.1  # rad (0.16 rad measured)
    h = 1e-5
    for si in (0.1, 0.3):
        q, dq, ddq = path.derivatives(np.array([si - h, si, si + h]))
        np.testing.assert_allclose(dq[1], (q[2] - q[0]) / (2 * h), rtol=1e-7, atol=1e-8)
        np.testing.assert_allclose(ddq[1], (dq[2] - dq[0]) / (2 * h), rtol=1e-5, atol=1e-5)


def test_driven_duration_agrees_with_toppra(robot, driven):
    limits = [rt.ConstantTorqueLimits([50.0, 30.0, 10.0])]
    ours = rt.time_optimal(robot, driven, limits, grid_points=1000)
    peer = rt.time_optimal(robot, driven, limits, grid_points=2000, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * peer.duration_s
    assert ours.check.max_ratio("torque") <= 1.001


def test_obstacles_are_measured_not_avoided(robot, line, chain):
    """Like the pseudoinverse, the spline motion is blind to obstacles; their clearance is
    measured along it (C = 0: the pseudoinverse's)."""
    point = rt.Obstacle((0.6, -0.3))
    plain = resolve_with_obstacles(robot, line, Q0, [point], "pseudoinverse")
    zero = resolve_with_obstacles(robot, line, Q0, [point], "null_space_spline",
                                  coefficients=np.zeros((4, 3)))
    assert zero.clearance.min_clearance_m == pytest.approx(plain.clearance.min_clearance_m,
                                                           abs=1e-9)
    driven = resolve_with_obstacles(robot, line, Q0, [point], "null_space_spline",
                                    coefficients=DRIVEN)
    assert driven.clearance.min_clearance_m != pytest.approx(plain.clearance.min_clearance_m,
                                                             abs=1e-3)


# ---------------------------------------------------------------- refusals
@pytest.mark.parametrize(
    "coefficients, message",
    [
        (np.zeros((3, 3)), r"an \(m, 3\) array \(m >= 4 control points.*got shape \(3, 3\)"),
        (np.zeros((5, 2)), r"\(m, 3\) array.*got shape \(5, 2\)"),
        (np.zeros(12), r"\(m, 3\) array.*got shape \(12,\)"),
        (np.array([[0.0] * 3] * 2 + [[0.0, np.nan, 0.0]] + [[0.0] * 3]),
         r"must be finite \(rad/m\); got nan at row 2 \(control point\), column 1 \(joint\)"),
        (np.full((4, 3), np.inf), r"must be finite.*got inf at row 0.*12 value\(s\) in all"),
        ([["a", "b", "c"]] * 4, r"\(m, 3\) array .* of numbers; got \[\['a'"),
        ([[0.0, 0.0, 0.0], [0.0, 0.0]], r"of numbers; got \[\[0\.0, 0\.0, 0\.0\], \[0\.0, 0"),
    ],
    ids=["too-few-points", "wrong-joints", "one-dimensional", "nan", "inf", "strings", "ragged"],
)
def test_bad_coefficients_are_refused(robot, line, coefficients, message):
    with pytest.raises(OptionError, match=message):
        rt.resolve(robot, line, Q0, method="null_space_spline", coefficients=coefficients)


def test_the_method_needs_its_coefficients_and_only_them(robot, line):
    with pytest.raises(OptionError, match=r"needs coefficients: an \(m, n\) array"):
        rt.resolve(robot, line, Q0, method="null_space_spline")
    with pytest.raises(ObstacleSpecError, match=r"takes no null_space_gain; it takes coefficients only"):
        rt.resolve(robot, line, Q0, method="null_space_spline", coefficients=np.zeros((4, 3)),
                   null_space_gain=1.0)
    with pytest.raises(ObstacleSpecError, match=r"the null_space resolution takes none"):
        rt.resolve(robot, line, Q0, method="null_space", coefficients=np.zeros((4, 3)))


def test_a_joint_driven_out_of_range_is_refused(robot):
    """On example 2's line joint 3 starts at 1.89 rad, 0.2 rad below its bound: pushing it up
    (z = (0, 0, 4) rad/m) takes it there within 0.09 m."""
    line = rt.LinePath(robot.fk(Q0_EXAMPLE2), [-1.0, 0.0], 0.5)
    rt.resolve(robot, line, Q0_EXAMPLE2, method="null_space_spline",
               coefficients=np.zeros((4, 3)))  # the pseudoinverse stays in range
    push = np.tile([0.0, 0.0, 4.0], (4, 1))
    with pytest.raises(JointLimitError, match=r"joint3 leaves its range \[-120\.0, 120\.0\] deg "
                                              r"at s = 0\.\d{4} m, q = \(.*\) rad; change the "
                                              r"null-space spline coefficients") as info:
        rt.resolve(robot, line, Q0_EXAMPLE2, method="null_space_spline", coefficients=push)
    assert 0.0 < info.value.s_m < 0.5
    assert info.value.q_rad[2] == pytest.approx(np.radians(120.0), abs=1e-6)
