"""3-D task paths: lines, arcs about an axis, Cartesian waypoints with circular blends (C1, bounded
curvature, by arc length), pose paths (orientation held or slerped); their derivatives against
finite differences; the problem-file keys that describe them and their refusals."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PANDA, PANDA_FINGERS, PANDA_TIP
from marks import robot_data

import redundant_toc as rt
from redundant_toc.errors import PathGeometryError, ProblemFileError
from redundant_toc.io.problem import problem_from_dict
from redundant_toc.paths.spatial import BlendedWaypointPath, PosePath

#: the waypoints of examples/panda_waypoints.toml, after the start
START = np.array([0.4649, 0.0, 0.4812])
POINTS = [[0.55, 0.25, 0.45], [0.45, 0.3, 0.25], [0.4, -0.25, 0.3], [0.5, -0.3, 0.55]]


def finite_differences(path, s, h=1e-6):
    """Central differences of r and v at s (away from curvature jumps)."""
    dr = (path.position(s + h) - path.position(s - h)) / (2 * h)
    dv = (path.tangent(s + h) - path.tangent(s - h)) / (2 * h)
    return dr, dv


# ----------------------------------------------------------------------- lines and arcs
def test_a_line_in_space():
    line = rt.LinePath([0.3, -0.2, 0.4], [0.0, 0.6, 0.8], 0.5)
    np.testing.assert_allclose(line.end, [0.3, 0.1, 0.8])
    assert line.dim == 3 and line.position_dim == 3 and line.breakpoints == ()


@pytest.mark.parametrize("angle", [2.0, -1.5])
def test_an_arc_in_space_turns_about_its_axis_line(angle):
    start, center, axis = np.array([0.5, 0.1, 0.6]), np.array([0.2, 0.1, 0.3]), [0.0, 0.0, 2.0]
    arc = rt.ArcPath(start, center, angle, axis)
    # the centre is the point of the axis line nearest the start; the radius its distance
    np.testing.assert_allclose(arc.center, [0.2, 0.1, 0.6])
    assert arc.radius == pytest.approx(0.3) and arc.length == pytest.approx(0.3 * abs(angle))
    s = np.linspace(0.05, arc.length - 0.05, 7)
    np.testing.assert_allclose(np.linalg.norm(arc.position(s) - arc.center, axis=1), 0.3)
    np.testing.assert_allclose((arc.position(s) - arc.center)[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(arc.tangent(s), axis=1), 1.0)
    dr, dv = finite_differences(arc, s)
    np.testing.assert_allclose(arc.tangent(s), dr, atol=1e-8)
    np.testing.assert_allclose(arc.curvature(s), dv, atol=1e-6)
    # right-handed about +z for angle > 0: the start (+x of the centre) moves toward +y
    assert np.sign(arc.tangent(0.0)[1]) == np.sign(angle)
    expected_end = arc.center + 0.3 * np.array([math.cos(angle), math.sin(angle), 0.0])
    np.testing.assert_allclose(arc.end, expected_end, atol=1e-12)


def test_the_planar_arc_is_unchanged():
    arc = rt.ArcPath([1.0, 0.6], [0.8, 0.6], 1.0)
    np.testing.assert_allclose(arc.end, [0.8 + 0.2 * math.cos(1.0), 0.6 + 0.2 * math.sin(1.0)])
    with pytest.raises(PathGeometryError, match="a planar arc turns about the plane's normal"):
        rt.ArcPath([1.0, 0.6], [0.8, 0.6], 1.0, axis=[0.0, 0.0, 1.0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(axis=None), "an arc in space needs an axis"),
    (dict(axis=[0.0, 0.0, 0.0]), "arc axis must be a non-zero vector"),
    (dict(axis=[1.0, 0.0, 0.0]), r"below 1 mm; move the center or the axis"),
])
def test_arc_refusals(kwargs, match):
    with pytest.raises(PathGeometryError, match=match):
        rt.ArcPath([0.5, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0, **kwargs)


# ----------------------------------------------------------------------- blended waypoints
@pytest.fixture(scope="module")
def blended():
    return BlendedWaypointPath(START, POINTS, 0.05)


def test_the_blended_path_is_c1_by_arc_length(blended):
    s = np.linspace(0.0, blended.length, 400_001)
    r, v = blended.position(s), blended.tangent(s)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-14)
    # arc length: the polygon through 4e5 samples is as long as the path (to its sag, ~1e-10)
    assert np.linalg.norm(np.diff(r, axis=0), axis=1).sum() == pytest.approx(blended.length,
                                                                              abs=1e-9)
    # C1: across every piece boundary the tangent is continuous
    for b in blended.breakpoints:
        np.testing.assert_allclose(blended.tangent(b - 1e-12), blended.tangent(b + 1e-12),
                                   atol=1e-9)
        np.testing.assert_allclose(blended.position(b - 1e-12), blended.position(b + 1e-12),
                                   atol=1e-11)
    np.testing.assert_allclose(blended.position(0.0), START)
    np.testing.assert_allclose(blended.end, POINTS[-1], atol=1e-15)


def test_blends_have_curvature_one_over_the_radius(blended):
    bounds = blended.blend_bounds
    assert len(bounds) == 3 and len(blended.breakpoints) == 6
    for lo, hi in bounds:
        s = np.linspace(lo, hi, 9)[1:-1]
        np.testing.assert_allclose(np.linalg.norm(blended.curvature(s), axis=1), 1 / 0.05)
        dr, dv = finite_differences(blended, s, 1e-7)
        np.testing.assert_allclose(blended.tangent(s), dr, atol=1e-8)
        np.testing.assert_allclose(blended.curvature(s), dv, atol=1e-5)
    lines = np.array([0.5 * (bounds[0][1] + bounds[1][0]), 0.5 * (bounds[1][1] + bounds[2][0])])
    np.testing.assert_allclose(blended.curvature(lines), 0.0)


def test_each_blend_rounds_its_corner_by_the_circle_of_that_radius(blended):
    """The blend passes r (1 / cos(alpha / 2) - 1) from the corner at its middle (the circle
    of radius r tangent to both segments)."""
    P = blended.points
    for (lo, hi), (alpha, l), corner in zip(blended.blend_bounds, blended.corners, P[1:-1]):
        assert l == pytest.approx(0.05 * math.tan(alpha / 2))
        middle = blended.position(0.5 * (lo + hi))
        assert np.linalg.norm(middle - corner) == pytest.approx(
            0.05 * (1 / math.cos(alpha / 2) - 1), rel=1e-12)
        # the blend starts and ends l from the corner, on the segments
        assert np.linalg.norm(blended.position(lo) - corner) == pytest.approx(l, rel=1e-12)
        assert np.linalg.norm(blended.position(hi) - corner) == pytest.approx(l, rel=1e-12)


def test_a_straight_continuation_needs_no_blend():
    path = BlendedWaypointPath([0.0, 0.0, 0.0], [[0.1, 0.0, 0.0], [0.3, 0.0, 0.0]], 0.05)
    assert path.length == pytest.approx(0.3) and path.blend_bounds == []
    single = BlendedWaypointPath([0.0, 0.0, 0.0], [[0.1, 0.2, 0.0]])
    assert single.length == pytest.approx(math.hypot(0.1, 0.2))


@pytest.mark.parametrize("points, radius, match", [
    (POINTS, 0.5, r"the blends of radius 0.5 m do not fit on the segment from .* they take "
                  r"[\d.]+ m of its [\d.]+ m; give blend_radius <= [\d.]+ m"),
    ([[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]], 0.01, r"turns back on itself at waypoint 1"),
    ([[0.1, 0.0, 0.0], [0.1, 0.0, 0.0]], 0.01, r"waypoints 1 and 2 .* are 0 m apart"),
    ([[0.1, 0.0, 0.0], [0.1, 0.1, 0.0]], None, r"needs a positive blend radius"),
    ([[0.1, 0.0]], None, r"at least one point of 3 finite numbers"),
])
def test_blended_path_refusals(points, radius, match):
    with pytest.raises(PathGeometryError, match=match):
        BlendedWaypointPath([0.0, 0.0, 0.0], points, radius)


def test_the_largest_radius_offered_fits(blended):
    with pytest.raises(PathGeometryError) as info:
        BlendedWaypointPath(START, POINTS, 0.5)
    largest = float(str(info.value).split("blend_radius <= ")[1].split(" m")[0])
    BlendedWaypointPath(START, POINTS, largest)


# ----------------------------------------------------------------------- orientation
def test_a_fixed_orientation_is_held():
    R0 = pin.rpy.rpyToMatrix(0.3, -0.2, 1.0)
    path = PosePath(rt.LinePath([0.3, 0.0, 0.5], [0.0, 1.0, 0.0], 0.4), R0)
    assert path.dim == 6 and path.position_dim == 3 and path.holds_orientation
    np.testing.assert_allclose(path.rotation(np.array([0.0, 0.2, 0.4])), [R0] * 3)
    np.testing.assert_allclose(path.tangent(0.1), [0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(path.curvature(0.1), np.zeros(6))


def test_slerp_turns_at_a_constant_rate_about_the_rotation_vector():
    R0 = pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    rho = np.array([0.4, -0.8, 0.6])
    line = rt.LinePath([0.3, 0.0, 0.5], [0.0, 1.0, 0.0], 0.4)
    path = PosePath(line, R0, rho)
    np.testing.assert_allclose(path.end_rotation, pin.exp3(rho) @ R0, atol=1e-14)
    np.testing.assert_allclose(path.rotation(0.0), R0, atol=1e-15)
    # the angular rate in world axes is log3(R(s + h) R(s - h)^T) / 2h = rho / length
    h = 1e-6
    for s in (0.05, 0.2, 0.35):
        omega = pin.log3(path.rotation(s + h) @ path.rotation(s - h).T) / (2 * h)
        np.testing.assert_allclose(omega, rho / 0.4, rtol=1e-7)
        np.testing.assert_allclose(path.tangent(s)[3:], rho / 0.4)
    # slerp: the midway orientation is the geodesic's midpoint
    np.testing.assert_allclose(path.rotation(0.2), pin.exp3(0.5 * rho) @ R0, atol=1e-14)
    with pytest.raises(PathGeometryError, match="more than pi"):
        PosePath(line, R0, [4.0, 0.0, 0.0])
    with pytest.raises(PathGeometryError, match="needs a 3-D position path"):
        PosePath(rt.LinePath([0.0, 0.0], [1.0, 0.0], 0.1), R0)


# ----------------------------------------------------------------------- problem files
def problem(robot=None, path=None, extra=None) -> dict:
    """A Panda problem as a parsed TOML dictionary."""
    data = {
        "robot": {"urdf": PANDA, "tip_frame": PANDA_TIP, "locked_joints": list(PANDA_FINGERS),
                  "task": "position", **(robot or {})},
        "path": ({"kind": "line", "direction": [0.0, 1.0, 0.0], "length": 0.3, **(path or {})}
                 if (path or {}).get("kind", "line") == "line" else path),
        "initial": {"joint_angles": [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.785]},
        "torque_limits": {"kind": "constant"},
        "velocity_limits": {},
    }
    for key, value in (extra or {}).items():
        data[key] = value
    return data


def test_the_new_keys_are_read():
    p = problem_from_dict(problem())
    assert (p.task, p.task_axes, p.locked_joints) == ("position", (0, 1, 2), PANDA_FINGERS)
    p = problem_from_dict(problem({"task": "pose"}, {"orientation": "slerp",
                                                     "rotation": [0.0, 0.0, 0.5]}))
    assert p.task == "pose" and p.path.orientation == "slerp" and p.path.rotation == (0, 0, 0.5)
    assert problem_from_dict(problem({"task": "pose"})).path.orientation == "fixed"
    arc = {"kind": "arc", "center": [0.5, 0.0, 0.33], "axis": [1.0, 0.0, 0.0], "angle": 1.0}
    p = problem_from_dict(problem(path=arc))
    assert p.path.axis == (1.0, 0.0, 0.0)
    wp = {"kind": "waypoints", "points": POINTS, "blend_radius": 0.05}
    p = problem_from_dict(problem(path=wp))
    assert p.path.points == tuple(tuple(x) for x in POINTS) and p.path.blend_radius == 0.05
    # the older spelling of a position task keeps working, and agrees with task
    p = problem_from_dict(problem({"task": "xyz", "task_axes": "xyz"}))
    assert p.task_axes == (0, 1, 2)
    assert problem_from_dict({"path": {"kind": "line", "direction": [0.0, -1.0], "length": 0.5},
                              "initial": {"joint_angles": [0.12, 0.406, 0.659]}}).task_axes == (0, 1)


def test_null_space_objectives_are_read():
    p = problem_from_dict(problem(extra={"redundancy": {"method": "null_space",
                                                        "objectives": ["joint_range"]}}))
    assert p.resolution_method == "null_space" and p.avoidance["objectives"] == ("joint_range",)


ARC3 = {"kind": "arc", "center": [0.5, 0.0, 0.33], "angle": 1.0}
REFUSALS = {
    "task typo": (problem({"task": "poses"}), r"robot\.task must be \"position\" .*; got "
                                              r"'poses'; did you mean 'pose'\?"),
    "task vs axes": (problem({"task": "pose", "task_axes": "xy"}),
                     r"robot\.task = 'pose' and robot\.task_axes = 'xy' disagree"),
    "locked not a list": (problem({"locked_joints": "panda_finger_joint1"}),
                          r"robot\.locked_joints must be a list of joint names"),
    "locked twice": (problem({"locked_joints": ["a", "a"]}), r"names a joint twice"),
    "link radii word": (problem({"link_radii": "meshes"}),
                        r"robot\.link_radii must be \"collision\" .* or a list of radii"),
    "negative link radius": (problem({"link_radii": [0.1, -0.1]}), r"robot\.link_radii must be >= 0"),
    "arc without axis": (problem(path=ARC3), r"an arc in space needs path\.axis"),
    "zero axis": (problem(path={**ARC3, "axis": [0.0, 0.0, 0.0]}), r"path\.axis must be a "
                                                                   r"non-zero vector"),
    "axis on a line": (problem(path={"axis": [1.0, 0.0, 0.0]}), r"path\.axis is for arcs; a line "
                                                                r"takes direction and length"),
    "direction of 2": (problem(path={"direction": [0.0, 1.0]}), r"path\.direction must have 3 "
                                                                r"numbers"),
    "points on a line": (problem(path={"points": POINTS}), r"path\.points is for waypoints "
                                                           r"paths; a line takes"),
    "no points": (problem(path={"kind": "waypoints"}), r"a waypoints path needs path\.points"),
    "point of 2": (problem(path={"kind": "waypoints", "points": [[0.1, 0.2]]}),
                   r"path\.points\[0\] must have 3 numbers"),
    "no blend radius": (problem(path={"kind": "waypoints", "points": POINTS}),
                        r"needs path\.blend_radius"),
    "negative radius": (problem(path={"kind": "waypoints", "points": POINTS,
                                      "blend_radius": -0.1}), r"blend_radius .* must be positive"),
    "orientation on a position task": (problem(path={"orientation": "fixed"}),
                                       r"path\.orientation is for a pose task"),
    "rotation with fixed": (problem({"task": "pose"}, {"rotation": [0.0, 0.0, 1.0]}),
                            r"path\.rotation is for orientation = \"slerp\""),
    "slerp without rotation": (problem({"task": "pose"}, {"orientation": "slerp"}),
                               r"orientation = \"slerp\" needs path\.rotation"),
    "rotation beyond pi": (problem({"task": "pose"}, {"orientation": "slerp",
                                                      "rotation": [0.0, 4.0, 0.0]}),
                           r"path\.rotation turns by 4 rad, more than pi"),
    "objectives on the pseudoinverse": (
        problem(extra={"redundancy": {"objectives": ["joint_range"]}}),
        r"redundancy\.objectives applies to method = \"null_space\" only"),
    "unknown objective": (
        problem(extra={"redundancy": {"method": "null_space", "objectives": ["range"]}}),
        r"redundancy\.objectives\[0\] must be one of 'clearance', 'joint_range'"),
    "clearance without obstacles": (
        problem(extra={"redundancy": {"method": "null_space", "objectives": ["clearance"]}}),
        r"has \"clearance\" but the file has no \[\[obstacles\]\]"),
    "null space without objective or obstacle": (
        problem(extra={"redundancy": {"method": "null_space"}}),
        r"avoids obstacles but the file has no \[\[obstacles\]\] table; add one, set "
        r"redundancy\.objectives = \[\"joint_range\"\]"),
}


@pytest.mark.parametrize("case", REFUSALS)
def test_problem_file_refusals(case):
    data, match = REFUSALS[case]
    with pytest.raises(ProblemFileError, match=match):
        problem_from_dict(data)


@robot_data
def test_blends_that_do_not_fit_are_refused_when_the_path_is_built(tmp_path):
    from redundant_toc.pipeline import build

    wp = {"kind": "waypoints", "points": POINTS, "blend_radius": 0.5}
    with pytest.raises(PathGeometryError, match=r"problem: \[path\]: the blends of radius 0.5 m "
                                                r"do not fit"):
        build(problem_from_dict(problem(path=wp)))


@robot_data
def test_link_radii_are_read_and_counted_against_the_links():
    from redundant_toc.pipeline import build

    p = problem_from_dict(problem({"link_radii": [0.1] * 7}))
    assert p.link_radii == (0.1,) * 7
    obstacle = {"center": [0.1, 0.1, 0.9], "radius": 0.05}
    extra = {"redundancy": {"method": "null_space", "objectives": ["clearance", "joint_range"]},
             "obstacles": [obstacle]}
    with pytest.raises(rt.RedundantTocError, match=r"link_radii has 3 values but the arm has 7 "
                                                   r"links"):
        build(problem_from_dict(problem({"link_radii": [0.1] * 3}, extra=extra)))


@robot_data
def test_an_unknown_locked_joint_is_refused_when_the_robot_is_loaded():
    from redundant_toc.pipeline import build

    with pytest.raises(rt.RedundantTocError, match=r"no joint 'finger' to lock"):
        build(problem_from_dict(problem({"locked_joints": ["finger"]})))
