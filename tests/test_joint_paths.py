r"""Joint paths given directly: waypoint splines against toppra, callables, and the problem file.

``WaypointJointPath`` is checked against toppra's own ``SplineInterpolator`` built here from the
same waypoints and parameter (the independent reference), against central finite differences,
and against closed forms (2 waypoints: the straight line; 3: one parabola). ``CallableJointPath``
is checked with q = q0 + d sin(s). The loader's ``kind = "joint_waypoints"`` and every refusal
are exercised through TOML files written to tmp_path.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import toppra

from redundant_toc.errors import PathGeometryError, ProblemFileError
from redundant_toc.io.problem import (
    JOINT_WAYPOINTS,
    MAX_MAGNITUDE,
    PathSpec,
    joint_path_from_spec,
    load_problem,
)
from redundant_toc.paths.joint import CallableJointPath, JointPath, WaypointJointPath

#: the loader's example: three joints of the reference arm, rad
WAYPOINTS_3 = [[0.12, 0.406, 0.659], [0.3, 0.2, 0.9], [0.5, -0.1, 1.2]]


def chord_length(waypoints) -> np.ndarray:
    """The reference default parameter: s_0 = 0, s_k = sum_{j<=k} |w_j - w_{j-1}| (rad)."""
    w = np.asarray(waypoints, dtype=float)
    return np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))))


def random_waypoints(rng, count: int, dof: int) -> np.ndarray:
    """(count, dof) waypoints, each step 0.2-1.2 rad long in a random direction."""
    steps = rng.normal(size=(count - 1, dof))
    steps *= rng.uniform(0.2, 1.2, size=(count - 1, 1)) / np.linalg.norm(steps, axis=1)[:, None]
    start = rng.uniform(-1.0, 1.0, dof)
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


CASES = [(count, dof) for count in (2, 3, 4, 7) for dof in (3, 2)]


# ------------------------------------------------------------------ (a) equal to toppra's spline
@pytest.mark.parametrize("given", [False, True], ids=["chord", "given parameter"])
@pytest.mark.parametrize("count, dof", CASES)
def test_waypoint_path_equals_toppra_spline(count, dof, given):
    rng = np.random.default_rng(1000 * count + 10 * dof + given)
    waypoints = random_waypoints(rng, count, dof)
    if given:  # a parameter that does not start at 0: the path shifts it, so toppra gets ss - ss[0]
        raw = 3.0 + np.cumsum(rng.uniform(0.1, 2.0, count))
        path = WaypointJointPath(waypoints, raw)
        ss = raw - raw[0]
    else:
        path = WaypointJointPath(waypoints)
        ss = chord_length(waypoints)
    reference = toppra.SplineInterpolator(ss, waypoints)
    s = rng.uniform(0.0, ss[-1], 200)
    q, dq, ddq = path.derivatives(s)
    assert q.shape == dq.shape == ddq.shape == (200, dof)
    # same construction as toppra (CubicSpline not-a-knot, derivative()): equal to round-off
    np.testing.assert_allclose(q, reference(s, 0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(dq, reference(s, 1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ddq, reference(s, 2), rtol=0, atol=1e-12)
    assert path.length == pytest.approx(ss[-1], rel=1e-15)
    assert path.dof == dof


@pytest.mark.parametrize("count, dof", CASES)
def test_to_toppra_gives_the_same_spline_over_the_shifted_parameter(count, dof):
    rng = np.random.default_rng(77 + count + dof)
    waypoints = random_waypoints(rng, count, dof)
    raw = -2.0 + np.cumsum(rng.uniform(0.1, 2.0, count))
    path = WaypointJointPath(waypoints, raw)
    interpolator = path.to_toppra()
    assert isinstance(interpolator, toppra.SplineInterpolator)
    np.testing.assert_array_equal(interpolator.path_interval, [0.0, path.length])
    assert interpolator.dof == dof
    s = rng.uniform(0.0, path.length, 200)
    for order in (0, 1, 2):
        np.testing.assert_allclose(interpolator(s, order), path(s, order), rtol=0, atol=1e-12)


def test_float_and_array_shapes():
    path = WaypointJointPath(WAYPOINTS_3)
    q, dq, ddq = path.derivatives(0.3)
    assert q.shape == dq.shape == ddq.shape == (3,)
    assert path.q(np.array([0.1, 0.2])).shape == (2, 3)
    np.testing.assert_allclose(path.q_start, WAYPOINTS_3[0], atol=1e-15)
    np.testing.assert_allclose(path.q_end, WAYPOINTS_3[-1], atol=1e-14)
    assert isinstance(path, JointPath)


# ------------------------------------------------------------------ (b) finite differences
@pytest.mark.parametrize("count, dof", CASES)
def test_derivatives_equal_central_differences(count, dof):
    rng = np.random.default_rng(500 + 10 * count + dof)
    path = WaypointJointPath(random_waypoints(rng, count, dof))
    s = rng.uniform(0.01, path.length - 0.01, 50)
    h = 1e-6
    _, dq, ddq = path.derivatives(s)
    # truncation h^2 |q'''| / 6 < 1e-11 (|q'''| < 50 rad/rad^3 on these waypoints), round-off
    # eps |q| / h ~ 1e-10 (seen: 8e-10); an s within h of a knot, where q''' jumps and the error
    # is O(h), has odds ~1e-5 and the seeded draws avoid it
    np.testing.assert_allclose(dq, (path.q(s + h) - path.q(s - h)) / (2 * h), rtol=0, atol=1e-7)
    np.testing.assert_allclose(ddq, (path.dq(s + h) - path.dq(s - h)) / (2 * h), rtol=0, atol=1e-7)


# ------------------------------------------------------------------ (c) default parameter
@pytest.mark.parametrize("count, dof", CASES)
def test_default_parameter_is_cumulative_chord_length(count, dof):
    rng = np.random.default_rng(900 + count + dof)
    waypoints = random_waypoints(rng, count, dof)
    path = WaypointJointPath(waypoints)
    expected = chord_length(waypoints)
    np.testing.assert_allclose(path.parameter, expected, rtol=1e-15, atol=0)
    assert path.parameter[0] == 0.0
    assert path.length == pytest.approx(expected[-1], rel=1e-15)
    # the spline passes through every waypoint at its parameter value
    np.testing.assert_allclose(path.q(path.parameter), waypoints, rtol=0, atol=1e-13)


def test_two_waypoints_give_the_straight_line_at_unit_speed():
    w0, w1 = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, -0.1])
    path = WaypointJointPath([w0, w1])
    distance = np.linalg.norm(w1 - w0)
    assert path.length == pytest.approx(distance, rel=1e-15)
    s = np.linspace(0.0, distance, 11)
    q, dq, ddq = path.derivatives(s)
    np.testing.assert_allclose(q, w0 + np.outer(s, (w1 - w0) / distance), rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(dq, axis=1), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ddq, 0.0, rtol=0, atol=1e-13)


def test_three_waypoints_give_one_parabola():
    path = WaypointJointPath(WAYPOINTS_3)
    s = np.linspace(0.0, path.length, 9)
    ddq = path.ddq(s)
    np.testing.assert_allclose(ddq, np.broadcast_to(ddq[0], ddq.shape), rtol=0, atol=1e-12)


def test_given_parameter_is_shifted_to_start_at_zero():
    path = WaypointJointPath(WAYPOINTS_3, parameter=[2.0, 2.4, 2.9])
    np.testing.assert_allclose(path.parameter, [0.0, 0.4, 0.9], rtol=0, atol=1e-15)
    assert path.length == pytest.approx(0.9, abs=1e-15)
    np.testing.assert_allclose(path.q(path.parameter), WAYPOINTS_3, rtol=0, atol=1e-14)


def test_waypoints_and_parameter_are_read_only():
    path = WaypointJointPath(WAYPOINTS_3)
    with pytest.raises(ValueError, match="read-only"):
        path.waypoints[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        path.parameter[1] = 1.0
    with pytest.raises(AttributeError):
        path.waypoints = np.zeros((2, 3))


def test_the_core_does_not_import_toppra():
    code = ("import sys, redundant_toc.paths.joint, redundant_toc.io.problem; "
            "print('toppra' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------ (d) refusals
REFUSALS = {  # case: (waypoints, parameter, message regex)
    "one waypoint": ([[0.0, 0.0]], None, r"waypoints must be at least 2 \(K >= 2\).*got 1"),
    "no waypoints": ([], None, r"waypoints must be a \(K, n\) array.*got shape \(0,\)"),
    "flat list": ([0.1, 0.2, 0.3], None, r"waypoints must be a \(K, n\) array.*got shape \(3,\)"),
    "ragged": ([[0.0, 0.0], [1.0, 0.0], [1.0]], None,
               r"waypoint 2 has 1 joint angles but waypoint 0 has 2; give every waypoint"),
    "not numbers": ([[0.0, "a"], [1.0, 1.0]], None, r"waypoint 0 is not a list of joint angles"),
    "empty rows": ([[], []], None, r"waypoints need at least one joint angle"),
    "nan": ([[0.0, 0.0], [1.0, math.nan]], None, r"waypoint 1, joint 1 is nan; .* finite \(rad\)"),
    "inf": ([[0.0, -math.inf], [1.0, 0.0]], None, r"waypoint 0, joint 1 is -inf"),
    "repeated waypoint": ([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [2.0, 1.0]], None,
                          (r"waypoint 3 equals waypoint 2: a zero-length segment.*remove the "
                           r"repeated waypoint or give a strictly increasing parameter$")),
    "chord overflow": ([[1e308, 0.0], [-1e308, 0.0]], None, r"waypoints too far apart"),
    "parameter too short": (WAYPOINTS_3, [0.0, 1.0],
                            (r"parameter must have one value per waypoint: 3 waypoints but "
                             r"parameter has shape \(2,\)")),
    "parameter too long": (WAYPOINTS_3, [0.0, 1.0, 2.0, 3.0],
                           r"3 waypoints but parameter has shape \(4,\)"),
    "parameter 2-d": (WAYPOINTS_3, [[0.0], [1.0], [2.0]], r"shape \(3, 1\)"),
    "parameter text": (WAYPOINTS_3, "abc", r"parameter must be a list of 3 numbers"),
    "parameter nan": (WAYPOINTS_3, [0.0, math.nan, 1.0], r"parameter\[1\] is nan"),
    "parameter equal": (WAYPOINTS_3, [0.0, 1.0, 1.0],
                        (r"parameter must be strictly increasing: parameter\[2\] = 1\.0 is not "
                         r"above parameter\[1\] = 1\.0")),
    "parameter decreasing": (WAYPOINTS_3, [0.0, -1.0, 2.0], r"parameter\[1\] = -1\.0 is not above"),
    "parameter span": (WAYPOINTS_3, [-1e308, 0.0, 1e308], r"parameter spans .* beyond the float"),
    "parameter merged by shift": (WAYPOINTS_3, [-1e9, 1e-7, 1e-7 + 1e-22],
                                  (r"parameter\[1\] = 1e-07 and parameter\[2\] = .* coincide once "
                                   r"the parameter is shifted to start at 0")),
    "parameter step too short": ([[0.0, 0.0], [1e300, 0.0], [0.0, 1.0]], [0.0, 1e-10, 1.0],
                                 (r"parameter step of 1e-10 between waypoints 0 and 1 is too "
                                  r"short .* spline overflows; spread the parameter")),
}


@pytest.mark.parametrize("case", REFUSALS)
def test_waypoint_path_refusals(case):
    waypoints, parameter, match = REFUSALS[case]
    with pytest.raises(PathGeometryError, match=match):
        WaypointJointPath(waypoints, parameter)


def test_repeated_waypoint_is_fine_with_a_given_parameter():
    path = WaypointJointPath([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 1.0]], [0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(path.q([1.0, 2.0]), [[1.0, 0.0], [1.0, 0.0]], rtol=0, atol=1e-14)


# ------------------------------------------------------------------ (e) problem files
HEADER = """\
name = "joint waypoints"
[robot]
urdf = "three_link_planar"
"""
TAIL = """\
[torque_limits]
kind = "constant"
limits = [50.0, 30.0, 10.0]
[solver]
method = "bobrow"
grid_points = 200
"""
PATH = """\
[path]
kind = "joint_waypoints"
waypoints = [[0.12, 0.406, 0.659], [0.3, 0.2, 0.9], [0.5, -0.1, 1.2]]   # rad
"""


def write(tmp_path, path: str = PATH, extra: str = "", name: str = "problem.toml"):
    """A problem file of header, [path] table, extra tables and tail; returns its path."""
    file = tmp_path / name
    file.write_text(HEADER + textwrap.dedent(path) + extra + TAIL)
    return file


def test_load_joint_waypoints_without_initial(tmp_path):
    problem = load_problem(write(tmp_path))
    assert problem.path.kind == JOINT_WAYPOINTS == "joint_waypoints"
    assert problem.path.waypoints == tuple(tuple(row) for row in WAYPOINTS_3)
    assert problem.path.parameter is None
    assert problem.joint_angles == tuple(WAYPOINTS_3[0])
    assert problem.urdf == "three_link_planar"
    assert problem.resolution_method == "pseudoinverse" and problem.obstacles == ()
    for key in ("start", "direction", "length", "center", "angle"):
        assert getattr(problem.path, key) is None
    path = joint_path_from_spec(problem.path, problem.source)
    assert isinstance(path, WaypointJointPath)
    np.testing.assert_allclose(path.parameter, chord_length(WAYPOINTS_3), rtol=1e-15, atol=0)
    np.testing.assert_array_equal(path.waypoints, WAYPOINTS_3)
    np.testing.assert_array_equal(path.q_start, problem.joint_angles)


def test_load_joint_waypoints_with_parameter_and_equal_initial(tmp_path):
    file = write(tmp_path, PATH + "parameter = [1.0, 1.4, 1.9]\n",
                 extra="[initial]\njoint_angles = [0.12, 0.406, 0.659]\n")
    problem = load_problem(file)
    assert problem.path.parameter == (1.0, 1.4, 1.9)  # as written; the path shifts it
    assert problem.joint_angles == (0.12, 0.406, 0.659)
    path = joint_path_from_spec(problem.path, problem.source)
    np.testing.assert_allclose(path.parameter, [0.0, 0.4, 0.9], rtol=0, atol=1e-15)
    reference = toppra.SplineInterpolator([0.0, 0.4, 0.9], WAYPOINTS_3)
    s = np.linspace(0.0, 0.9, 37)
    np.testing.assert_allclose(path.q(s), reference(s), rtol=0, atol=1e-12)


def test_line_problems_load_as_before(example_problems):
    problem = example_problems["example1"]
    assert problem.path.kind == "line"
    assert problem.path.waypoints is None and problem.path.parameter is None
    assert problem.joint_angles == (0.12, 0.406, 0.659)


INITIAL = "[initial]\njoint_angles = [0.12, 0.406, 0.659]\n"
LINE = '[path]\nkind = "line"\ndirection = [0.0, -1.0]\nlength = 0.5\n'
ARC = '[path]\nkind = "arc"\ncenter = [0.8, 0.45]\nangle = 1.0\n'


def waypoints_path(rows: str) -> str:
    """A joint_waypoints [path] table with ``waypoints = rows`` (TOML text)."""
    return f'[path]\nkind = "joint_waypoints"\nwaypoints = {rows}\n'


FILE_REFUSALS = {  # case: ([path] text, further tables, message regex)
    "initial differs": (
        PATH, "[initial]\njoint_angles = [0.12, 0.406, 0.66]\n",
        (r"initial\.joint_angles \[0\.12, 0\.406, 0\.66\] rad differs from the first waypoint "
         r"path\.waypoints\[0\] = \[0\.12, 0\.406, 0\.659\] rad; .*remove \[initial\] or make it "
         r"equal$"),
    ),
    "initial other length": (PATH, "[initial]\njoint_angles = [0.12, 0.406]\n",
                             r"initial\.joint_angles \[0\.12, 0\.406\] rad differs"),
    "redundancy": (
        PATH, '[redundancy]\nmethod = "pseudoinverse"\n',
        (r": \[redundancy\]: joint_waypoints paths are joint paths already: no redundancy "
         r"resolution or obstacle avoidance applies; remove \[redundancy\]$"),
    ),
    "empty redundancy": (PATH, "[redundancy]\n", r"remove \[redundancy\]$"),
    "obstacles": (
        PATH, "[[obstacles]]\ncenter = [0.6, -0.3]\n",
        (r": \[\[obstacles\]\]: joint_waypoints paths are joint paths already.*remove the "
         r"\[\[obstacles\]\] tables$"),
    ),
    "no waypoints": ('[path]\nkind = "joint_waypoints"\n', "",
                     r"a joint_waypoints path needs path\.waypoints"),
    "one waypoint": (waypoints_path("[[0.1, 0.2, 0.3]]"), "",
                     r"path\.waypoints must have at least 2 waypoints \(rows\); got 1"),
    "flat waypoints": (waypoints_path("[0.1, 0.2, 0.3]"), "",
                       r"path\.waypoints must be a list of waypoints, each a list of joint angles"),
    "ragged": (waypoints_path("[[0.1, 0.2, 0.3], [0.4, 0.5]]"), "",
               r"path\.waypoints\[1\] has 2 joint angles but path\.waypoints\[0\] has 3"),
    "empty row": (waypoints_path("[[0.1], []]"), "",
                  r"path\.waypoints\[1\] must be a list of numbers; got \[\]"),
    "nan": (waypoints_path("[[0.1, 0.2], [0.3, nan]]"), "",
            r"path\.waypoints\[1\]\[1\] must be finite; got nan"),
    "text": (waypoints_path('[[0.1, 0.2], [0.3, "x"]]'), "",
             r"path\.waypoints\[1\]\[1\] must be a number; got 'x'"),
    "huge": (waypoints_path("[[0.1, 0.2], [0.3, 1e10]]"), "",
             r"path\.waypoints\[1\]\[1\] = 10000000000\.0 is out of range: .*within "
             + re.escape(f"+/-{MAX_MAGNITUDE:g}")),
    "repeated waypoint": (waypoints_path("[[0.1, 0.2], [0.3, 0.4], [0.3, 0.4]]"), "",
                          r": path\.waypoints: waypoint 2 equals waypoint 1: a zero-length"),
    "parameter length": (PATH + "parameter = [0.0, 1.0]\n", "",
                         r"path\.parameter must have 3 numbers; got 2"),
    "parameter not increasing": (
        PATH + "parameter = [0.0, 0.5, 0.5]\n", "",
        (r"path\.parameter must be strictly increasing; path\.parameter\[2\] = 0\.5 is not above "
         r"path\.parameter\[1\]"),
    ),
    "parameter inf": (PATH + "parameter = [0.0, inf, 2.0]\n", "",
                      r"path\.parameter\[1\] must be finite; got inf"),
    "parameter merged by shift": (
        PATH + "parameter = [-1e9, 1e-7, 1.00000000000001e-7]\n", "",
        (r": path\.parameter: parameter\[1\] = 1e-07 and parameter\[2\] = .* coincide once the "
         r"parameter is shifted"),
    ),
    "waypoints on a line": (
        LINE + "waypoints = [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]\n", INITIAL,
        r'path\.waypoints is for kind = "joint_waypoints"; a line takes direction and length$',
    ),
    "parameter on an arc": (
        ARC + "parameter = [0.0, 1.0]\n", INITIAL,
        r'path\.parameter is for kind = "joint_waypoints"; an arc takes center and angle$',
    ),
    "line needs initial": (LINE, "", r"missing table \[initial\]"),
}
for key, value in (("start", "[1.0, 0.6]"), ("direction", "[0.0, -1.0]"), ("length", "0.5"),
                   ("center", "[0.8, 0.45]"), ("angle", "1.0")):
    FILE_REFUSALS[f"path.{key}"] = (
        PATH + f"{key} = {value}\n", "",
        (rf"path\.{key} is for lines and arcs; a joint_waypoints path takes waypoints .*remove "
         rf"path\.{key}$"),
    )


@pytest.mark.parametrize("case", FILE_REFUSALS)
def test_joint_waypoints_file_refusals(tmp_path, case):
    path, extra, match = FILE_REFUSALS[case]
    file = write(tmp_path, path, extra)
    with pytest.raises(ProblemFileError, match=match) as info:
        load_problem(file)
    message = str(info.value)
    assert message.startswith(f"{file.resolve()}: "), message  # names the file
    assert "\n" not in message


def test_joint_path_from_spec_wraps_the_path_refusal_with_the_key():
    spec = PathSpec(JOINT_WAYPOINTS, waypoints=((0.0, 0.0), (0.0, 0.0)))
    with pytest.raises(ProblemFileError, match=r"^problem: path\.waypoints: waypoint 1 equals "
                                               r"waypoint 0"):
        joint_path_from_spec(spec)
    spec = PathSpec(JOINT_WAYPOINTS, waypoints=((0.0, 0.0), (1.0, 0.0)), parameter=(1.0, 0.0))
    with pytest.raises(ProblemFileError, match=r"^problem: path\.parameter: parameter must be "
                                               r"strictly increasing"):
        joint_path_from_spec(spec)
    with pytest.raises(ProblemFileError, match=r"path\.kind = 'line' is a task path"):
        joint_path_from_spec(PathSpec("line", direction=(0.0, -1.0), length=0.5))


# ------------------------------------------------------------------ (f) callable paths
Q0 = np.array([0.12, 0.406, 0.659])
D = np.array([0.3, -0.2, 0.1])


def sine_path(s):
    """q = q0 + d sin(s): q' = d cos(s), q'' = -d sin(s); s (N,) -> each (N, 3)."""
    return (Q0 + np.outer(np.sin(s), D), np.outer(np.cos(s), D), -np.outer(np.sin(s), D))


def test_callable_path_closed_form():
    path = CallableJointPath(sine_path, length=1.5, dof=3)
    assert path.length == 1.5 and path.dof == 3
    s = np.linspace(0.0, 1.5, 31)
    q, dq, ddq = path.derivatives(s)
    assert q.shape == dq.shape == ddq.shape == (31, 3)
    np.testing.assert_allclose(q, Q0 + np.sin(s)[:, None] * D, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dq, np.cos(s)[:, None] * D, rtol=0, atol=1e-15)
    np.testing.assert_allclose(ddq, -np.sin(s)[:, None] * D, rtol=0, atol=1e-15)
    q1, dq1, ddq1 = path.derivatives(0.7)
    assert q1.shape == dq1.shape == ddq1.shape == (3,)
    np.testing.assert_allclose(q1, Q0 + math.sin(0.7) * D, rtol=0, atol=1e-15)
    np.testing.assert_allclose(path.q_start, Q0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(path.q_end, Q0 + math.sin(1.5) * D, rtol=0, atol=1e-15)
    h = 1e-6  # truncation h^2 |d| / 6 ~ 1e-13, round-off eps / h ~ 1e-10
    np.testing.assert_allclose(dq, (path.q(s + h) - path.q(s - h)) / (2 * h), rtol=0, atol=1e-8)


def nan_beyond_half(s):
    """The sine path with q'' = nan for s > 0.5."""
    q, dq, ddq = sine_path(s)
    return q, dq, np.where(s[:, None] > 0.5, np.nan, ddq)


CALLABLE_REFUSALS = {  # case: (fn, message regex), called on s = (0, 0.5, 1, 2)
    "q of shape (N,)": (lambda s: (s, np.outer(s, D), np.outer(s, D)),
                        r"fn returned q of shape \(4,\) for s of shape \(4,\); expected \(4, 3\)"),
    "one joint too many": (
        lambda s: (np.zeros((len(s), 3)), np.zeros((len(s), 4)), np.zeros((len(s), 3))),
        r"fn returned q' of shape \(4, 4\) .* expected \(4, 3\)",
    ),
    "transposed": (lambda s: tuple(a.T for a in sine_path(s)),
                   r"fn returned q of shape \(3, 4\) .* expected \(4, 3\)"),
    "two outputs": (lambda s: sine_path(s)[:2],
                    r"fn must return the tuple \(q, q', q''\); got tuple of 2 items"),
    "one array": (lambda s: np.zeros((3, len(s), 3)),
                  r"fn must return the tuple \(q, q', q''\); got ndarray"),
    "nan": (nan_beyond_half,
            r"fn returned q'' = nan at s = 1, joint 0; q, q' and q'' must be finite"),
    "text": (lambda s: ("a", "b", "c"), r"fn returned a q that is not an array of numbers"),
}


@pytest.mark.parametrize("case", CALLABLE_REFUSALS)
def test_callable_path_refuses_a_wrong_answer_on_the_first_call(case):
    fn, match = CALLABLE_REFUSALS[case]
    path = CallableJointPath(fn, length=2.0, dof=3)
    with pytest.raises(PathGeometryError, match=match):
        path.derivatives(np.array([0.0, 0.5, 1.0, 2.0]))


@pytest.mark.parametrize("length, dof, match", [
    (0.0, 3, r"length must be positive and finite; got 0\.0"),
    (-1.0, 3, r"length must be positive and finite"),
    (math.inf, 3, r"length must be positive and finite; got inf"),
    (math.nan, 3, r"length must be positive and finite; got nan"),
    (True, 3, r"length must be a number; got True"),
    ("1", 3, r"length must be a number; got '1'"),
    (1.0, 0, r"dof must be a positive integer \(number of joints\); got 0"),
    (1.0, 2.0, r"dof must be a positive integer"),
    (1.0, True, r"dof must be a positive integer"),
])
def test_callable_path_refuses_bad_length_or_dof(length, dof, match):
    with pytest.raises(PathGeometryError, match=match):
        CallableJointPath(sine_path, length, dof)


def test_callable_path_refuses_a_non_callable():
    with pytest.raises(PathGeometryError, match=r"fn must be callable as fn\(s\)"):
        CallableJointPath([1.0, 2.0], 1.0, 3)


def test_callable_path_refuses_2d_s():
    path = CallableJointPath(sine_path, 1.0, 3)
    with pytest.raises(PathGeometryError, match=r"s must be a float or a \(N,\) array; got shape"):
        path.derivatives(np.zeros((2, 2)))
