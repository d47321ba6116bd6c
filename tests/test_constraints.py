"""Constraints as a list: joint-velocity limits (exact sliding along the velocity-limit curve),
joint-acceleration limits, a user's own constraint class, all checked against toppra on the same
joint path and at the check rate."""

from __future__ import annotations

import numpy as np
import pytest

import redundant_toc as rt
from redundant_toc.errors import ConstraintError
from redundant_toc.timing.result import SwitchKind

TORQUE = (50.0, 30.0, 10.0)
#: example 1's line with these joint-velocity limits (rad/s)
VELOCITY = (0.6, 0.8, 1.2)
#: our duration and toppra's on the same joint path agree within this (toppra's own
#: discretization error at 4000 points is a few 1e-5)
AGREE = 1e-3


def vlc(path, s, limits):
    """The velocity-limit curve min_i v_i / |q_i'(s)| straight from the joint path."""
    dq = np.abs(path.dq(np.atleast_1d(s)))
    with np.errstate(divide="ignore"):
        return np.min(np.asarray(limits) / dq, axis=1)


@pytest.fixture(scope="module")
def line_path(robot, reference_paths):
    return reference_paths["example1"]


@pytest.fixture(scope="module")
def with_velocity(robot, line_path):
    constraints = [rt.ConstantTorqueLimits(TORQUE), rt.JointVelocityLimits(VELOCITY)]
    return rt.time_optimal(robot, line_path, constraints, grid_points=1000)


def test_velocity_limits_agree_with_toppra(robot, line_path, with_velocity):
    constraints = [rt.ConstantTorqueLimits(TORQUE), rt.JointVelocityLimits(VELOCITY)]
    peer = rt.time_optimal(robot, line_path, constraints, grid_points=4000, solver="toppra")
    assert abs(peer.duration_s - with_velocity.duration_s) <= AGREE * with_velocity.duration_s
    # toppra's grid error only ever lengthens its motion
    assert peer.duration_s >= with_velocity.duration_s * (1 - 1e-6)
    # and the limits make the motion slower than torque limits alone (1.2123 s)
    alone = rt.time_optimal(robot, line_path, [rt.ConstantTorqueLimits(TORQUE)], 1000)
    assert with_velocity.duration_s > alone.duration_s + 0.1


def test_profile_slides_along_the_velocity_limit_curve(line_path, with_velocity):
    t = np.linspace(0.0, with_velocity.duration_s, 4001)
    s, sd, _ = with_velocity.profile.sample(t)
    on_curve = np.abs(sd - vlc(line_path, s, VELOCITY)) <= 1e-6
    # the longest run of consecutive samples on the curve covers a real stretch of the path
    best, run_start = 0.0, None
    for k, on in enumerate(on_curve):
        if on and run_start is None:
            run_start = k
        if run_start is not None and (not on or k == len(on_curve) - 1):
            best = max(best, s[k] - s[run_start])
            run_start = None
    assert best > 0.1 * line_path.length
    kinds = [sw.kind for sw in with_velocity.switches]
    assert SwitchKind.VELOCITY_LIMIT in kinds


def test_velocity_and_torque_ratios_hold_at_the_check_rate(with_velocity):
    check = with_velocity.check
    assert check.max_ratio("joint_velocity") <= 1.001
    assert check.max_ratio("torque") <= 1.001
    # the velocity ratio is the joint rates over the limits, measured independently here
    assert np.max(np.abs(check.qd) / np.asarray(VELOCITY)) <= 1.001
    # at every instant some limit binds: full torque on some joint, or sliding on a velocity limit
    assert check.min_active_ratio() >= 0.999


@pytest.mark.parametrize("name", ["multi_arc", "multi_line"])
def test_velocity_limits_with_multiple_switching(robot, name):
    parts = rt.solve(rt.load_problem(f"{name}"), grid_points=200).parts
    path = parts.joint_path
    peak = np.abs(path.dq(np.linspace(0.0, path.length, 400))).max(axis=0)
    constraints = [rt.ConstantTorqueLimits(TORQUE), rt.JointVelocityLimits(0.4 * peak)]
    ours = rt.time_optimal(robot, path, constraints, grid_points=1000)
    peer = rt.time_optimal(robot, path, constraints, grid_points=4000, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * ours.duration_s
    assert ours.check.max_ratio() <= 1.001
    assert SwitchKind.VELOCITY_LIMIT in [sw.kind for sw in ours.switches]


def test_velocity_limits_with_velocity_dependent_torque(robot, line_path):
    torque = rt.VelocityDependentTorqueLimits(TORQUE)
    alone = rt.time_optimal(robot, line_path, [torque], 1000)
    both = rt.time_optimal(robot, line_path, [torque, rt.JointVelocityLimits(VELOCITY)], 1000)
    assert both.duration_s > alone.duration_s
    assert both.check.max_ratio() <= 1.001
    with pytest.raises(ConstraintError, match="linear in sd\\^2"):
        rt.time_optimal(robot, line_path, [torque], 1000, solver="toppra")


def test_joint_acceleration_limits_agree_with_toppra(robot, line_path):
    constraints = [rt.JointAccelerationLimits([2.0, 3.0, 4.0]), rt.JointVelocityLimits(VELOCITY)]
    ours = rt.time_optimal(robot, line_path, constraints, grid_points=1000)
    peer = rt.time_optimal(robot, line_path, constraints, grid_points=4000, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * ours.duration_s
    assert np.max(np.abs(ours.check.qdd) / [2.0, 3.0, 4.0]) <= 1.001


class TipSpeedLimit(rt.Constraint):
    r"""A user's constraint: the tip speed |J(q) qd| = |J q'| sd stays below v_max (m/s)."""

    kind = "tip_speed"
    order = 1

    def __init__(self, robot, v_max: float) -> None:
        self.robot, self.v_max = robot, v_max

    def rows(self, dyn):
        speed = np.array([np.linalg.norm(self.robot.jacobian(q) @ dq)
                          for q, dq in zip(dyn.q, dyn.dq)])[:, None]
        n = dyn.s.shape[0]
        return rt.VelocityRows(s=dyn.s, e=speed, lo=np.full((n, 1), -self.v_max),
                               hi=np.full((n, 1), self.v_max))

    def describe(self):
        return f"tip speed <= {self.v_max} m/s"


def test_a_user_constraint_class_works_through_the_public_api(robot, line_path):
    tip = TipSpeedLimit(robot, 0.35)
    constraints = [rt.ConstantTorqueLimits(TORQUE), tip]
    ours = rt.time_optimal(robot, line_path, constraints, grid_points=1000)
    check = ours.check
    # the bound, measured independently: the tip's speed from the Jacobian and qd
    speed = np.array([np.linalg.norm(robot.jacobian(q) @ qd) for q, qd in zip(check.q, check.qd)])
    assert speed.max() <= 0.35 * 1.001
    assert check.max_ratio("tip_speed") <= 1.001
    # a straight line at a capped tip speed: the cruise takes at least length / v_max
    assert ours.duration_s > line_path.length / 0.35
    # toppra takes the same rows through the generic adapter
    peer = rt.time_optimal(robot, line_path, constraints, grid_points=4000, solver="toppra")
    assert abs(peer.duration_s - ours.duration_s) <= AGREE * ours.duration_s


def test_velocity_limits_alone_are_refused(robot, line_path):
    with pytest.raises(ConstraintError, match="do not bound the acceleration"):
        rt.time_optimal(robot, line_path, [rt.JointVelocityLimits(VELOCITY)], 200)


@pytest.mark.parametrize(
    "bad, match",
    [
        ([0.6, -0.8, 1.2], "positive and finite"),
        ([0.6, np.nan, 1.2], "positive and finite"),
        ([], "non-empty"),
        ("fast", "list of numbers"),
    ],
)
def test_bad_velocity_limits_are_refused(bad, match):
    with pytest.raises(ConstraintError, match=match):
        rt.JointVelocityLimits(bad)


def test_velocity_limits_of_the_wrong_size_are_refused(robot, line_path):
    constraints = [rt.ConstantTorqueLimits(TORQUE), rt.JointVelocityLimits([1.0, 1.0])]
    with pytest.raises(ConstraintError, match="2 values but the path has 3 joints"):
        rt.time_optimal(robot, line_path, constraints, 200)


def test_something_that_is_not_a_constraint_is_refused(robot, line_path):
    with pytest.raises(ConstraintError, match="is not a Constraint"):
        rt.time_optimal(robot, line_path, [rt.ConstantTorqueLimits(TORQUE), (1.0, 2.0)], 200)


def test_urdf_velocity_limits(robot):
    assert np.allclose(rt.JointVelocityLimits.from_robot(robot).limits, [100.0, 100.0, 100.0])
