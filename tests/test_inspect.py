"""``redundant-toc inspect``: the arm's figures against the URDF's documentation and Pinocchio,
fk(q0) against the solver's start point, reach flags against the solver's refusal, bad --q."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from problem_files import (
    write_problem,  # tests/ is on sys.path (pytest's prepend import mode)
)

from redundant_toc import resources
from redundant_toc.cli import main
from redundant_toc.errors import EXIT_BAD_INPUT, EXIT_INFEASIBLE
from redundant_toc.inspection import POINT_DIGITS, inspect_robot
from redundant_toc.io.problem import load_problem
from redundant_toc.model.robot import RobotModel

REPO = Path(__file__).resolve().parent.parent
URDF = REPO / "models" / "three_link_planar.urdf"
NUMBER = r"-?\d+\.\d+"


def run(capsys, *argv) -> str:
    assert main(["inspect", *argv]) == 0
    return capsys.readouterr().out


def field(out: str, label: str) -> str:
    """The text after ``label`` on its line of the table."""
    match = re.search(rf"^  {re.escape(label)} +(.*)$", out, re.M)
    assert match, f"no {label!r} line in\n{out}"
    return match.group(1)


def point(text: str) -> tuple[float, ...]:
    """The first ``(x, y) m`` in a line."""
    inner = re.search(rf"\(({NUMBER}(?:, {NUMBER})*)\) m", text).group(1)
    return tuple(float(x) for x in inner.split(", "))


def test_reference_arm_prints_the_documented_values(capsys):
    out = run(capsys, "three_link_planar")
    links = re.findall(rf"^    (link\d) +joint\d +\S+ +({NUMBER}) m +({NUMBER}) kg$", out, re.M)
    assert [name for name, _, _ in links] == ["link1", "link2", "link3"]
    assert [float(length) for _, length, _ in links] == [0.5, 0.43, 0.35]
    assert [float(mass) for _, _, mass in links] == [30.0, 25.0, 20.0]
    joints = re.findall(
        rf"^    (joint\d) +revolute +z +\[({NUMBER}), ({NUMBER})\] rad"
        rf" +\[({NUMBER}), ({NUMBER})\] deg +(\S+) N\*m +(\S+) rad/s +{NUMBER} rad$", out, re.M)
    assert [j[0] for j in joints] == ["joint1", "joint2", "joint3"]
    assert [(float(j[3]), float(j[4])) for j in joints] == [(-180, 180), (-120, 120), (-120, 120)]
    assert [float(j[1]) for j in joints] == pytest.approx([-np.pi, -2 * np.pi / 3, -2 * np.pi / 3],
                                                          abs=5e-5)  # printed to 4 decimals
    assert [float(j[5]) for j in joints] == [50.0, 30.0, 10.0]
    assert [float(j[6]) for j in joints] == [100.0, 100.0, 100.0]
    assert re.search(rf"^    total +({NUMBER}) m +75\.000 kg$", out, re.M).group(1) == "1.2800"
    assert "tip (task axes x, y)" in field(out, "tip frame")
    assert field(out, "reach").startswith("0.0953 m <= |tip - base| <= 1.2800 m")
    assert "(zero configuration)" in field(out, "q")
    assert point(field(out, "fk(q)")) == (1.28, 0.0)  # stretched out along x
    assert "BELOW the threshold" in field(out, "sigma_min(J)")  # stretched out is singular


def test_printed_links_agree_with_the_urdf_header():
    """The URDF's header comment (the documentation) and the model Pinocchio builds agree."""
    documented = re.findall(r"(link\d): l = ([\d.]+), m = ([\d.]+)", URDF.read_text())
    figures = inspect_robot(RobotModel("three_link_planar"))
    assert [(k.name, k.length_m, k.mass_kg) for k in figures.links] == [
        (name, float(length), float(mass)) for name, length, mass in documented]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lengths_and_sigma_min_against_independent_routes(seed):
    """Lengths against the joint origins' distances at a random q; sigma_min against the
    singular values of a central-difference Jacobian of fk."""
    robot = RobotModel("three_link_planar")
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.joints.lower_rad, robot.joints.upper_rad)
    figures = inspect_robot(robot, q)
    points = robot.joint_positions(q)
    assert [k.length_m for k in figures.links] == pytest.approx(
        np.linalg.norm(np.diff(points, axis=0), axis=1), abs=1e-12)
    h = 1e-6  # rad; central differences: error ~ h^2 * 1.28 m, far below the 1e-8 asked
    J = np.column_stack([(robot.fk(q + h * e) - robot.fk(q - h * e)) / (2 * h)
                         for e in np.eye(robot.nq)])
    assert figures.sigma_min_m_per_rad == pytest.approx(
        np.linalg.svd(J, compute_uv=False).min(), abs=1e-8)
    assert figures.fk_m == pytest.approx(points[-1][:2], abs=1e-15)


def test_example1_fk_q0_is_the_solvers_start_point(capsys):
    from redundant_toc.pipeline import build

    out = run(capsys, "example1")
    parts = build(load_problem("example1"))
    start = tuple(float(f"{x:.{POINT_DIGITS}f}") for x in parts.task_path.start)
    end = tuple(float(f"{x:.{POINT_DIGITS}f}") for x in parts.task_path.end)
    assert point(field(out, "fk(q)")) == start
    assert point(field(out, "path start")) == start
    assert point(field(out, "path end")) == end
    assert "(initial.joint_angles)" in field(out, "q")
    assert field(out, "q").startswith("(0.1200, 0.4060, 0.6590) rad")
    assert field(out, "start offset").startswith("3.04e-05 m")  # docs/theory.md §3.5
    assert "in reach" in field(out, "path end") and "OUT OF REACH" not in out


def test_unreachable_start_is_flagged_and_the_solver_refuses_it(tmp_path, capsys):
    problem = write_problem(tmp_path, start="start = [2.0, 0.0]")
    out = run(capsys, str(problem), "--json", str(tmp_path / "far.json"))
    assert "OUT OF REACH (beyond 1.2800 m)" in field(out, "stated start")
    assert "TOO FAR" in field(out, "start offset")
    data = json.loads((tmp_path / "far.json").read_text())
    stated = next(p for p in data["path"]["points"] if p["label"] == "stated start")
    assert stated["in_reach"] is False and data["path"]["in_reach"] is False
    assert stated["distance_m"] == pytest.approx(2.0)
    assert main(["solve", str(problem)]) == EXIT_INFEASIBLE  # the refusal it announced
    assert "beyond the reach" in capsys.readouterr().err


def test_a_path_that_leaves_the_reach_is_flagged(tmp_path, capsys):
    out = run(capsys, str(write_problem(tmp_path, length=1.5)))
    assert "OUT OF REACH" in field(out, "path end")
    assert "LEAVES the reach annulus" in field(out, "path distance")


def test_joint_waypoints_print_fk_at_the_first_and_last_waypoint(capsys):
    out = run(capsys, "joint_waypoints")
    robot = RobotModel("three_link_planar")
    waypoints = load_problem("joint_waypoints").path.waypoints
    for label, q in (("path start", waypoints[0]), ("path end", waypoints[-1])):
        assert point(field(out, label)) == tuple(
            float(f"{x:.{POINT_DIGITS}f}") for x in robot.fk(np.array(q)))
    assert "4 waypoints" in field(out, "path")
    assert field(out, "waypoints") == "all within the joint ranges"


def test_q_is_taken_and_an_angle_outside_its_range_flagged(tmp_path, capsys):
    out = run(capsys, str(URDF), "--q", "0.1,", "-0.2", "2.5", "--json", str(tmp_path / "q.json"))
    assert re.search(r"^    joint3 .* 2\.5000 rad +OUTSIDE the range$", out, re.M)
    assert field(out, "q").startswith("(0.1000, -0.2000, 2.5000) rad = (5.73, -11.46, 143.24) deg")
    data = json.loads((tmp_path / "q.json").read_text())
    assert data["q"] == [0.1, -0.2, 2.5] and data["q_source"] == "--q"
    assert [j["in_range"] for j in data["joints"]] == [True, True, False]
    assert data["fk_m"] == pytest.approx(RobotModel(URDF).fk(np.array([0.1, -0.2, 2.5])))


@pytest.mark.parametrize("target", ["example1", "three_link_planar"])
@pytest.mark.parametrize("q, message", [
    (["0.1", "0.2"], "--q has 2 value"),
    (["0.1", "0.2", "0.3", "0.4"], "--q has 4 value"),
    (["nan", "0.2", "0.3"], "must be finite"),
    (["0.1", "inf", "0.3"], "must be finite"),
    (["0.1", "x", "0.3"], "takes numbers"),
])
def test_bad_q_is_refused_in_one_line(capsys, target, q, message):
    assert main(["inspect", target, "--q", *q]) == EXIT_BAD_INPUT
    captured = capsys.readouterr()
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1
    assert message in captured.err and captured.out == ""


def test_unknown_target_is_refused_in_one_line(capsys):
    assert main(["inspect", "no_such_arm"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "three_link_planar" in err and "example1" in err


def test_a_name_that_is_both_is_the_problem_and_says_so(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "examples"
    folder.mkdir()
    shutil.copy(REPO / "examples" / "example1.toml", folder / "three_link_planar.toml")
    monkeypatch.setattr(resources, "examples_dir", lambda: folder)
    out = run(capsys, "three_link_planar")
    assert "both a shipped example and a shipped model; showing the example" in field(out, "note")
    assert out.startswith("example 1: ") and "(initial.joint_angles)" in field(out, "q")


def test_a_urdf_of_other_proportions(tmp_path, capsys):
    """Lengths come from the chain, not from the reference arm: offsets with a y component, a
    tip frame off the link's axis, a URDF path without the .urdf suffix."""
    inertia = '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'
    urdf = tmp_path / "two_link.xml"
    urdf.write_text(f"""<?xml version="1.0"?>
<robot name="two_link">
  <link name="base_link"/>
  <joint name="shoulder" type="revolute"><parent link="base_link"/><child link="upper"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.5" effort="7.0" velocity="2.0"/></joint>
  <link name="upper"><inertial><mass value="2.0"/>{inertia}</inertial></link>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0.1 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="3.0" velocity="4.0"/></joint>
  <link name="fore"><inertial><mass value="1.5"/>{inertia}</inertial></link>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/>
    <origin xyz="0 0.2 0"/></joint>
  <link name="tip"/>
</robot>
""")
    out = run(capsys, str(urdf), "--q", "0.5", "-0.5")
    assert out.startswith(f"two_link: {urdf}")
    assert re.search(r"^    upper +shoulder +elbow +0\.3162 m +2\.000 kg$", out, re.M)
    assert re.search(r"^    fore +elbow +tip +0\.2000 m +1\.500 kg$", out, re.M)
    assert re.search(r"^    shoulder +revolute +z +\[-1\.0000, 1\.5000\] rad +\[-57\.3, 85\.9\] deg"
                     r" +7 N\*m +2 rad/s +0\.5000 rad$", out, re.M)
    outer = float(re.search(rf"<= ({NUMBER}) m", field(out, "reach")).group(1))
    assert outer == pytest.approx(np.sqrt(0.1) + 0.2, abs=5e-5)
    robot = RobotModel(urdf)
    assert point(field(out, "fk(q)")) == tuple(
        float(f"{x:.{POINT_DIGITS}f}") for x in robot.fk(np.array([0.5, -0.5])))


def test_console_script_prints_the_table():
    exe = shutil.which("redundant-toc")
    assert exe, "the console script redundant-toc is not installed (pip install -e .)"
    done = subprocess.run([exe, "inspect", "example1", "--q", "0.12", "0.406", "0.659"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert "(--q)" in field(done.stdout, "q")
    # docs/theory.md §3.5: fk(q0) misses the stated P0 = (1.0, 0.6) m by 3.04e-5 m
    assert np.linalg.norm(np.subtract(point(field(done.stdout, "fk(q)")), (1.0, 0.6))) == (
        pytest.approx(3.04e-5, abs=1e-6))
