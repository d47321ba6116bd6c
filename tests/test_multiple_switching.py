"""The shipped multiple-switching examples: toppra agrees, switches have kinds, bounds hold."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.compare import constant_parts
from redundant_toc.constraints.base import ConstraintRows
from redundant_toc.constraints.torque import CallableTorqueLimits
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build
from redundant_toc.solver import solve_time_optimal
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import SwitchKind
from redundant_toc.timing.switch_points import find_switch_points
from redundant_toc.timing.toppra_adapter import solve_toppra

MULTI = ["multi_arc", "multi_line", "multi_circle"]
SHIPPED = ["example1", "example2"] + MULTI


@pytest.fixture(scope="module")
def parts():
    return {name: build(load_problem(name)) for name in SHIPPED}


def duration(part, n, limits=None):
    dyn = compute_path_dynamics(part.robot, part.joint_path, np.linspace(0.0, part.joint_path.length, n))
    return solve_bobrow(PhasePlane.from_constraints(part.constraints if limits is None else [limits], dyn))


@pytest.mark.parametrize("name", MULTI)
def test_multiple_switching_examples_agree_with_toppra(parts, name):
    part = constant_parts(parts[name])
    ours = duration(part, 1000)
    assert len(ours.switches) >= 3
    theirs = solve_toppra(part.robot, part.joint_path, part.constraints, 3000)
    assert abs(ours.duration_s - theirs.duration_s) / theirs.duration_s < 3e-3


@pytest.mark.parametrize("name", MULTI)
def test_switch_kinds_are_reported(parts, name):
    profile = duration(parts[name], 1000)
    kinds = [sw.kind for sw in profile.switches]
    assert kinds[0] is SwitchKind.CROSSING and kinds[-1] is SwitchKind.CROSSING
    assert SwitchKind.SINGULAR in kinds
    # crossings and MVC switch points alternate: decelerate into each MVC point, accelerate out
    assert all(k is SwitchKind.CROSSING for k in kinds[::2])
    assert all(k is not SwitchKind.CROSSING for k in kinds[1::2])
    times = [sw.t_s for sw in profile.switches]
    assert times == sorted(times) and 0.0 < times[0] and times[-1] < profile.duration_s
    # each MVC switch point is on the MVC (within the start offset below it)
    for sw in profile.switches[1::2]:
        mvc = profile.plane.mvc(np.array([sw.s_m]))[0]
        assert sw.sd_m_per_s <= mvc * (1 + 1e-9)
        assert sw.sd_m_per_s >= 0.99 * mvc


@pytest.mark.parametrize("name", SHIPPED)
def test_velocity_dependent_limits_hold_at_1khz(parts, name):
    part = parts[name]
    assert [c.form for c in part.constraints] == ["velocity_dependent"]
    result = solve_time_optimal(part.robot, part.joint_path, part.constraints, 1000)
    ratio = result.check.torque_ratio
    assert ratio.max() <= 1.001
    assert ratio.max(axis=1).min() >= 0.999  # bang-bang through every switch


@pytest.mark.parametrize("name", SHIPPED)
def test_200_and_2000_grid_points_agree(parts, name):
    coarse, fine = duration(parts[name], 200), duration(parts[name], 2000)
    assert abs(coarse.duration_s - fine.duration_s) / fine.duration_s < 1e-4
    assert len(coarse.switches) == len(fine.switches)


@pytest.mark.parametrize("grid", [10, 25, 60])
@pytest.mark.parametrize("name", ["example1", "multi_line"])
def test_output_respects_the_bounds_whatever_the_grid(parts, name, grid):
    part = parts[name]
    result = solve_time_optimal(part.robot, part.joint_path, part.constraints, grid)
    assert result.check.torque_ratio.max() <= 1.001
    assert result.grid_points >= grid


def test_callable_limits_solve_a_multiple_switching_path(parts):
    """A torque-speed line tau_max = T - 0.5 |qd| (motor-like), through the general callable."""
    part = parts["multi_arc"]
    T = np.array([50.0, 30.0, 10.0])
    motor = CallableTorqueLimits(lambda q, qd: (-(T - 0.5 * np.abs(qd)), T - 0.5 * np.abs(qd)), "motor line")
    result = solve_time_optimal(part.robot, part.joint_path, motor, 300)
    assert result.check.torque_ratio.max() <= 1.001
    assert len(result.profile.switches) >= 3
    # weaker than +/-T, so slower than the constant-limit motion
    const = duration(constant_parts(part), 300)
    assert result.profile.duration_s > const.duration_s


def test_tangent_switch_point_on_a_synthetic_mvc():
    """Rows sdd +/- b(s) sd^2 in [-1, 1]: the MVC sd = 1/sqrt(b) has a smooth dip where b peaks.

    On the MVC alpha = 0, so Delta = -MVC' flips from + to - at the dip's bottom: a tangent switch
    point at s = 0.5 with sd = 1/sqrt(b(0.5)).
    """
    s = np.linspace(0.0, 1.0, 401)
    b = 0.2 + 4.0 * np.exp(-((s - 0.5) / 0.12) ** 2)
    ones, zeros = np.ones((s.size, 2)), np.zeros((s.size, 2))
    rows = ConstraintRows(s=s, a=ones, b=np.column_stack((b, -b)), e=zeros, c=zeros, lo=-ones, hi=ones)
    plane = PhasePlane(rows)
    profile = solve_bobrow(plane)
    kinds = [sw.kind for sw in profile.switches]
    assert SwitchKind.TANGENT in kinds, kinds
    (tangent,) = [sw for sw in profile.switches if sw.kind is SwitchKind.TANGENT]
    assert tangent.s_m == pytest.approx(0.5, abs=1e-6)
    assert tangent.sd_m_per_s == pytest.approx(1.0 / np.sqrt(4.2), rel=1e-6)
    assert [p.kind for p in find_switch_points(plane)] == ["tangent"]
