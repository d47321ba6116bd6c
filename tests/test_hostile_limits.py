"""Limits the check could miss: features of the path shorter than the check period.

A check at 1 kHz sees the motion every millisecond; a corner blend of 1e-9 m is passed in
nanoseconds, and the pieces of a spline through 10 000 waypoints in microseconds. Each test
here builds such a path with the real arm (Pinocchio), the real solvers (ours and toppra) and
measures the truth independently of the package's check: the motion densely at 100 kHz, and at
the blend's middle and ends, whose times are found by scipy's brentq on the profile's s(t) (not
by :meth:`Trajectory.times_at`). The rule under test: a motion is either within its limits there
(ratio <= 1.001, :data:`~redundant_toc.solver.MAX_TORQUE_RATIO`) or refused with a
:class:`~redundant_toc.errors.LimitsExceededError` (exit 3, one line), never reported within
limits while over; and ``compare`` reports a peer that fails as failed, not as a difference.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from marks import robot_data
from scipy.optimize import brentq

from redundant_toc.cli import main
from redundant_toc.errors import EXIT_INFEASIBLE, LimitsExceededError, RedundantTocError
from redundant_toc.features import BREAK_SIDE, path_features
from redundant_toc.io.problem import load_problem, problem_from_dict
from redundant_toc.paths.joint import WaypointJointPath
from redundant_toc.pipeline import build, solve
from redundant_toc.solver import MAX_TORQUE_RATIO, time_optimal

Q0 = [0.12, 0.406, 0.659]   # rad: fk(Q0) = (1.0, 0.6) m, example 1's start
#: corners after the start (1.0, 0.6) m, each rounded by a 1e-9 m blend: "gentle" is passed by
#: our solver on 1000 grid points (and before the feature check reported 1.000000 for a motion
#: at 2.0 times the torque limit inside the blend), "sharp" it refuses on its own
CORNERS = {"gentle": [[0.9, 0.55], [0.8, 0.45]], "sharp": [[0.85, 0.45], [0.75, 0.6]]}


def tiny_blend(points, radius: float = 1e-9) -> dict:
    """A waypoints problem on the reference arm under constant torque limits."""
    return {"name": "tiny blend", "path": {"kind": "waypoints", "points": points,
                                           "blend_radius": radius},
            "initial": {"joint_angles": Q0},
            "torque_limits": {"kind": "constant", "limits": [50.0, 30.0, 10.0]},
            "solver": {"grid_points": 1000}}


def toml(data: dict) -> str:
    """The problem dict as a problem file (the few shapes used here)."""
    out = [f'name = "{data["name"]}"']
    for table in ("path", "initial", "torque_limits", "solver"):
        out.append(f"[{table}]")
        for k, v in data[table].items():
            out.append(f"{k} = {json.dumps(v)}")
    return "\n".join(out) + "\n"


def time_at(profile, s: float) -> float:
    """When the profile passes s: brentq on s(t) - s, to 1e-15 s."""
    T = profile.duration_s
    return float(brentq(lambda t: profile.sample(np.array([t]))[0][0] - s, 0.0, T,
                        xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500))


def true_torque_ratio(trajectory) -> float:
    """The largest torque ratio of a motion, measured independently of the package's check: at
    100 kHz, and at the start, middle and end of every blend (at the times brentq finds)."""
    T = trajectory.duration_s
    t = np.linspace(0.0, T, int(np.ceil(T * 1e5)) + 1)
    worst = max(float(trajectory.sample(chunk).max_ratio("torque"))
                for chunk in np.array_split(t, max(1, t.size // 20_000)))
    b = list(trajectory.path.breakpoints)
    for lo, hi in zip(b[::2], b[1::2]):   # a circular blend: its start and end breakpoints
        for s in (lo, 0.5 * (lo + hi), hi):
            worst = max(worst, float(trajectory.sample(
                [time_at(trajectory.profile, s)]).max_ratio("torque")))
    return worst


@pytest.mark.parametrize("solver", ["bobrow", "toppra"])
@pytest.mark.parametrize("corner", CORNERS)
def test_a_blend_shorter_than_the_check_period_is_within_limits_or_refused(corner, solver):
    """Solved: within its limits at 100 kHz and inside the blend. Refused: in the library's
    words, with where (s in the blend, t, q), which limit and which joint."""
    problem = problem_from_dict(tiny_blend(CORNERS[corner]))
    try:
        solution = solve(problem, solver=solver)
    except LimitsExceededError as exc:
        lo, hi = build(problem).joint_path.breakpoints
        assert exc.exit_code == EXIT_INFEASIBLE and exc.solver == solver
        assert exc.constraint == "torque" and exc.joint in ("joint1", "joint2", "joint3")
        assert exc.ratio > MAX_TORQUE_RATIO and exc.t_s is not None and exc.q_rad is not None
        assert lo - 1e-6 <= exc.s_m <= hi + 1e-6   # at the blend
        assert f"{solver}'s motion" in str(exc) and "% of joint" in str(exc)
        return
    except RedundantTocError as exc:   # refused by the solver on its own (not over limits)
        assert exc.exit_code == EXIT_INFEASIBLE
        return
    truth = true_torque_ratio(solution.trajectory)
    assert truth <= MAX_TORQUE_RATIO, (
        f"reported {solution.report.max_torque_ratio}, true {truth}")
    assert solution.report.max_torque_ratio >= truth - 1e-6


def test_toppra_over_its_limits_is_refused_in_one_line_naming_toppra(tmp_path, capsys):
    """toppra's 1000 grid points step over the 1e-9 m blend: its motion holds 4e8 times the
    torque limit there (unseen at 100 kHz); `solve --solver toppra` refuses it, exit 3."""
    problem = tmp_path / "blend.toml"
    problem.write_text(toml(tiny_blend(CORNERS["sharp"])))
    assert main(["solve", str(problem), "--solver", "toppra"]) == EXIT_INFEASIBLE
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("error: toppra's motion on 1000 grid points exceeds the torque limits")
    assert "% of joint1's limit at s = 0.2121" in err and "(solver.grid_points" in err


def test_toppra_on_ten_thousand_waypoints_over_its_limits_is_refused(robot):
    """A joint spline through 10 000 waypoints with 1e-6 rad of noise: toppra's grid of 1000
    points sees one knot in ten, and its motion (before: returned, 20x the torque limit at
    1 kHz) is refused, naming the limit, the joint and where."""
    rng = np.random.default_rng(0)
    u = np.linspace(0.0, 1.0, 10_000)[:, None]
    w = np.array([0.12, 0.406, 0.659]) + u * np.array([0.78, -0.806, 0.341])
    w[1:-1] += 1e-6 * rng.standard_normal(w[1:-1].shape)
    from redundant_toc.constraints.torque import ConstantTorqueLimits

    path = WaypointJointPath(w)
    with pytest.raises(LimitsExceededError, match=r"toppra's motion on 1000 grid points exceeds "
                                                  r"the torque limits: torque [\d.e+]+ % of") as info:
        time_optimal(robot, path, [ConstantTorqueLimits([50.0, 30.0, 10.0])], 1000,
                     solver="toppra")
    exc = info.value
    assert exc.solver == "toppra" and exc.constraint == "torque" and exc.ratio > MAX_TORQUE_RATIO
    assert 0.0 <= exc.s_m <= path.length and exc.joint in robot.joints.names


def write_joint_problem(folder, parameter=None) -> str:
    """example joint_waypoints' spline, constant torque limits only, optionally reparameterized."""
    text = ('name = "joint spline"\n[robot]\nurdf = "three_link_planar"\n[path]\n'
            'kind = "joint_waypoints"\nwaypoints = [[0.12, 0.406, 0.659], [0.3, 0.2, 0.9], '
            '[0.5, -0.1, 1.2], [0.9, -0.4, 1.0]]\n'
            + (f"parameter = {json.dumps(parameter)}\n" if parameter else "")
            + '[torque_limits]\nkind = "constant"\nlimits = [50.0, 30.0, 10.0]\n')
    path = folder / "joint.toml"
    path.write_text(text)
    return str(path)


def test_compare_reports_a_peer_with_a_gross_duration_as_failed(tmp_path, capsys):
    """A path parameter of 1e6 per segment: toppra takes 300 s where ours (checked within its
    limits) takes 1.17 s. Before: "durations differ by 99.6 %" and exit 0."""
    out = tmp_path / "cmp.json"
    code = main(["compare", write_joint_problem(tmp_path, [0.0, 1e6, 2e6, 3e6]), "--repeats",
                 "1", "--json", str(out)])
    text = capsys.readouterr().out
    assert code == EXIT_INFEASIBLE
    assert "toppra: failed \N{EM DASH} its motion takes" in text and "differ" not in text
    assert "bobrow: failed" not in text
    data = json.loads(out.read_text())
    assert set(data["failed"]) == {"toppra"} and data["duration_rel_diff"] is None
    assert data["bobrow"]["failed"] is None and data["bobrow"]["max_ratio"] <= MAX_TORQUE_RATIO


def test_compare_reports_a_peer_over_its_limits_as_failed(capsys):
    """toppra on 20 grid points of the joint_waypoints example overshoots the joint-velocity
    limit between them; the comparison says so instead of a difference of durations."""
    code = main(["compare", "joint_waypoints", "--repeats", "1", "--toppra-grid", "20"])
    text = capsys.readouterr().out
    assert code == EXIT_INFEASIBLE and "differ" not in text
    assert "toppra: failed \N{EM DASH} joint velocity 100." in text and "% of joint3's limit" in text


def test_a_normal_comparison_still_differs_by_a_percentage(capsys):
    assert main(["compare", "joint_waypoints", "--repeats", "1", "--toppra-grid", "500"]) == 0
    text = capsys.readouterr().out
    assert "durations differ by" in text and "failed" not in text


@pytest.mark.parametrize("name, grid", [("example1", None), pytest.param(
    "panda_line", 200, marks=robot_data)])
def test_the_examples_are_checked_at_their_features_and_still_pass(name, grid):
    """The feature check runs (grid points, switches) and finds them within their limits: no
    extra refinement, the reported ratio the largest of both checks, at most 1 + tolerance."""
    solution = solve(load_problem(name), grid_points=grid)
    result, report = solution.result, solution.report
    assert result.features is not None
    assert result.features.t.size >= result.dynamics.s.size   # every grid point at least
    assert result.grid_points == report.grid_points_requested
    both = max(result.check.max_ratio("torque"), result.features.max_ratio("torque"))
    assert report.max_torque_ratio == both <= MAX_TORQUE_RATIO
    assert result.max_ratio <= MAX_TORQUE_RATIO


def test_the_times_of_path_points_agree_with_brentq():
    """Trajectory.times_at (Newton in brackets of the check) against brentq, on example 1."""
    solution = solve(load_problem("example1"))
    trajectory = solution.trajectory
    s = np.linspace(0.0, trajectory.path.length, 23)[1:-1]
    t = trajectory.times_at(s, solution.result.check)
    ref = np.array([time_at(trajectory.profile, x) for x in s])
    assert np.max(np.abs(t - ref)) < 1e-12
    assert np.max(np.abs(trajectory.profile.sample(t)[0] - s)) < 1e-12


def test_the_features_of_a_blended_path_include_the_inside_of_each_blend():
    """Each side of both ends of the blend, just outside the solver's bracket of it, and its
    middle; a side that would fall beyond the next breakpoint is dropped."""
    for radius in (1e-9, 0.01):
        path = build(problem_from_dict(tiny_blend(CORNERS["sharp"], radius))).joint_path
        lo, hi = path.breakpoints
        side = BREAK_SIDE * path.length
        assert {lo - side, lo + side, 0.5 * (lo + hi), hi - side, hi + side} <= set(
            path_features(path).tolist())
    path = build(problem_from_dict(tiny_blend(CORNERS["sharp"], 3e-10))).joint_path
    lo, hi = path.breakpoints   # 5e-10 m apart: closer than a side
    assert set(path_features(path).tolist()) & {lo + BREAK_SIDE * path.length,
                                                 hi - BREAK_SIDE * path.length} == set()
    assert 0.5 * (lo + hi) in path_features(path)
    assert path_features(WaypointJointPath([[0.0, 0.0, 0.0], [0.1, 0.1, 0.1]])).size == 0
