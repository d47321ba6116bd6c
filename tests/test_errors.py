"""The error catalogue (docs/errors.md): one test per entry, through the CLI.

Each case runs ``redundant_toc.cli.main([...])`` and checks the exit code (2 bad input,
3 infeasible, 4 internal error), that stderr is one line starting with ``error: `` (or
``internal error: ``), what the message says (the key, s, q, distance, what to change), and that
no ``--json`` output was written. Two cases run the installed ``redundant-toc`` console script to
show that no traceback reaches the user.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from problem_files import (
    write_problem,  # tests/ is on sys.path (pytest's prepend import mode)
)

from redundant_toc import errors
from redundant_toc.cli import main
from redundant_toc.errors import EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERNAL
from redundant_toc.resources import models_dir

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

def run_cli(capsys, args, out: Path | None = None):
    """Run the CLI; return (exit code, stderr). With ``out``, ask for --json and check that no
    file was written."""
    code = main([*args, *(["--json", str(out)] if out is not None else [])])
    captured = capsys.readouterr()
    if out is not None and code != 0:
        assert not out.exists(), "a refused run wrote its output file"
    return code, captured.err


def assert_one_line(err: str, prefix: str = "error: ") -> None:
    assert err.startswith(prefix), err
    assert err.count("\n") == 1, err
    assert "Traceback" not in err


def refused(capsys, tmp_path, code, pattern, **fields):
    problem = write_problem(tmp_path, **fields)
    got, err = run_cli(capsys, ["solve", str(problem)], tmp_path / "out.json")
    assert got == code, err
    assert_one_line(err)
    assert re.search(pattern, err), err
    return err


# --------------------------------------------------------------------------- ProblemFileError
@pytest.mark.parametrize(
    "fields, pattern",
    [
        pytest.param({"extra": "[solver2]\nmethod = 1"}, r"unknown key 'solver2'; did you mean 'solver'\?",
                     id="unknown-key-did-you-mean"),
        pytest.param({"direction": "[0.0, -1.0]\nlenght = 0.5", "length": "0.5"},
                     r"unknown key path\.'lenght'; did you mean 'length'\?", id="typo-in-table"),
        pytest.param({"length": '"half a metre"'}, r"path\.length must be a number; got 'half a metre'",
                     id="wrong-type"),
        pytest.param({"length": "true"}, r"path\.length must be a number; got True", id="boolean"),
        pytest.param({"length": "nan"}, r"path\.length must be finite; got nan", id="nan"),
        pytest.param({"limits": "[inf, 30.0, 10.0]"}, r"torque_limits\.limits\[0\] must be finite",
                     id="inf"),
        pytest.param({"limits": "[50.0, -30.0, 10.0]"},
                     r"torque_limits\.limits must be positive \(N\*m\)", id="negative-torque-limit"),
        pytest.param({"length": "1e12"}, r"path\.length = 1000000000000\.0 is out of range.*1e\+09",
                     id="huge-number"),
        pytest.param({"length": "1e-9"}, r"path\.length must be at least 1e-06 m", id="too-short"),
        pytest.param({"q0": "[0.12, 0.406]"},
                     r"initial\.joint_angles has 2 values but three_link_planar has 3 joints",
                     id="joint-angle-count"),
        pytest.param({"q0": "[0.12, 2.5, 0.659]"},
                     r"initial\.joint_angles\[1\] = 2\.5 rad \(143\.239 deg\) is outside the range "
                     r"of joint2.*\[-120\.0, 120\.0\] deg", id="joint-angle-range"),
        pytest.param({"limits": "[50.0, 30.0, 10.0, 5.0]"},
                     r"torque_limits\.limits has 4 values but three_link_planar has 3 joints",
                     id="torque-limit-count"),
        pytest.param({"coefficient": "[1.0, 1.0]"},
                     r"torque_limits\.coefficient has 2 values", id="coefficient-count"),
        pytest.param({"extra": "[redundancy]\nmethod = \"pseudoinvers\""},
                     r"redundancy\.method must be one of .*did you mean 'pseudoinverse'\?",
                     id="unknown-choice"),
        pytest.param({"extra": "[redundancy]\nsearch_budget = 3"},
                     r"search_budget must be an integer in \[8, 10000\]", id="budget-range"),
        pytest.param({"direction": "{ x = 0.0, y = -1.0 }"},
                     r"path\.direction must be a list of numbers", id="table-for-list"),
        pytest.param({"urdf": ""}, r"robot\.urdf must be a non-empty string; got ''", id="empty-string"),
        pytest.param({"axes": "xx"}, r"robot\.task_axes must be distinct letters", id="task-axes"),
        pytest.param({"extra": "[redundancy]\ncorrection_gain = 1e6"},
                     r"correction_gain \(1/m\) must be at most 1000", id="gain-range"),
        pytest.param({"extra": "[redundancy]\nmethod = \"null_space\""},
                     r"avoids obstacles but the file has no \[\[obstacles\]\] table",
                     id="method-without-obstacles"),
    ],
)
def test_problem_file_error(capsys, tmp_path, fields, pattern):
    err = refused(capsys, tmp_path, EXIT_BAD_INPUT, pattern, **fields)
    assert str(tmp_path / "problem.toml") in err  # names the file


def test_problem_file_error_grid_size(capsys, tmp_path):
    problem = write_problem(tmp_path)
    problem.write_text(problem.read_text().replace("grid_points = 200", "grid_points = 300000"))
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "solver.grid_points must be in [10, 200000]; got 300000" in err


def test_problem_file_error_missing_table(capsys, tmp_path):
    problem = write_problem(tmp_path)
    text = problem.read_text()
    problem.write_text(text[: text.index("[initial]")] + text[text.index("[torque_limits]"):])
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "missing table [initial]" in err


def test_problem_file_error_unknown_solver_suggests(capsys, tmp_path):
    problem = write_problem(tmp_path)
    problem.write_text(problem.read_text().replace('method = "bobrow"', 'method = "toppa"'))
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert ("solver.method must be one of 'bobrow', 'slp', 'toppra'; got 'toppa'; "
            "did you mean 'toppra'?") in err


def test_problem_file_error_unknown_path_kind(capsys, tmp_path):
    problem = write_problem(tmp_path)
    problem.write_text(problem.read_text().replace('kind = "line"', 'kind = "spline"'))
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert ("path.kind must be one of 'line', 'arc', 'waypoints', 'joint_waypoints', 'segments'; "
            "got 'spline'") in err


def test_problem_file_error_invalid_toml(capsys, tmp_path):
    problem = write_problem(tmp_path, text="[path\nkind = 'line'\n")
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "not valid TOML" in err and str(problem) in err


def test_problem_file_error_file_not_found(capsys, tmp_path):
    code, err = run_cli(capsys, ["solve", str(tmp_path / "nope.toml")])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "not found (shipped examples: example1" in err


def test_problem_file_error_toppra_with_velocity_limits(capsys):
    code, err = run_cli(capsys, ["solve", "example1", "--solver", "toppra"])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert 'toppra takes only constraints linear in sd^2' in err and 'kind = "constant"' in err


# --------------------------------------------------------------------------- UrdfError
def test_urdf_error_missing_file(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_BAD_INPUT,
            r"URDF 'arm\.urdf' is neither a shipped model \(three_link_planar\) nor an existing file",
            urdf="arm.urdf")


def test_urdf_error_does_not_parse(capsys, tmp_path):
    (tmp_path / "arm.urdf").write_text("<robot name='x'><link name='a'></robot>")
    refused(capsys, tmp_path, EXIT_BAD_INPUT, r"arm\.urdf does not parse as XML.*fix the markup",
            urdf="arm.urdf")


def test_urdf_error_not_a_valid_model(capsys, tmp_path):
    """A joint naming a link that does not exist (yourdfpy's validation lets it through; Pinocchio
    refuses it)."""
    text = (models_dir() / "three_link_planar.urdf").read_text()
    (tmp_path / "arm.urdf").write_text(text.replace('<parent link="link2"/>', '<parent link="nolink"/>'))
    refused(capsys, tmp_path, EXIT_BAD_INPUT,
            r"arm\.urdf (fails validation|does not contain a valid URDF model)", urdf="arm.urdf")


def test_urdf_error_no_tip_frame(capsys, tmp_path):
    problem = write_problem(tmp_path)
    problem.write_text(problem.read_text().replace('task_axes = "xy"',
                                                   'task_axes = "xy"\ntip_frame = "hand"'))
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "has no frame 'hand'; frames are" in err


# --------------------------------------------------------------------------- PathGeometryError
def test_path_geometry_error_stated_start_off(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_BAD_INPUT,
            r"path\.start \[1\.01, 0\.6\] m is 10\.\d\d mm from fk\(initial\.joint_angles\).*"
            r"fix the start or the joint angles", start="start = [1.01, 0.6]")


def test_path_geometry_error_arc_radius(capsys, tmp_path):
    problem = write_problem(tmp_path)
    text = problem.read_text().replace('kind = "line"', 'kind = "arc"')
    text = text.replace("direction = [0.0, -1.0]", "center = [1.0, 0.6]")
    text = text.replace("length = 0.5", "angle = 1.0")
    problem.write_text(text)
    code, err = run_cli(capsys, ["solve", str(problem)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "arc radius |start - center| = 3.04e-05 m is below 1 mm; move the center" in err


# --------------------------------------------------------------------------- ObstacleSpecError
def test_obstacle_spec_error_weights_per_link(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_BAD_INPUT,
            r"obstacle 1: weights has 2 numbers but the arm has 3 links",
            extra="[redundancy]\nmethod = \"inverse_function\"\n[[obstacles]]\n"
                  "center = [0.6, -0.3]\nweights = [1.0, -1.0]\npowers = [1.0, 1.0]\nbeta = [0.0, 0.0]")


# --------------------------------------------------------------------------- OptionError
@pytest.mark.parametrize(
    "args, pattern",
    [
        (["solve", "example1", "--grid-points", "5"], r"--grid-points must be in \[10, 200000\]; got 5"),
        (["compare", "example1", "--repeats", "0"], r"--repeats must be in \[1, 1000\]; got 0"),
        (["compare", "example1", "--toppra-grid", "1"], r"--toppra-grid must be in \[10, 200000\]"),
        (["simulate", "example1", "--natural-frequency", "nan"],
         r"--natural-frequency must be positive, finite and at most 10000 rad/s; got nan"),
        (["simulate", "example1", "--perturb", "inf"], r"--perturb must be within \+/-pi rad"),
        (["simulate", "example1", "--rtol", "0.1"], r"--rtol must be in \[1e-13, 0.001\]; got 0.1"),
        (["replay", "example1", "--html", "x.html", "--fps", "0"], r"--fps must be positive"),
        (["replay", "example1"], r"replay needs --serve \(live viewer\) or --html FILE"),
    ],
)
def test_option_error(capsys, args, pattern):
    code, err = run_cli(capsys, args)
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert re.search(pattern, err), err


# --------------------------------------------------------------------------- OutputError
def test_output_error_json_is_a_folder(capsys, tmp_path):
    folder = tmp_path / "out.json"
    folder.mkdir()
    code, err = run_cli(capsys, ["solve", "example1", "--grid-points", "100", "--json", str(folder)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert f"cannot write {folder}: it is a folder" in err


def test_output_error_unwritable_folder(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    out = blocker / "out.json"
    code, err = run_cli(capsys, ["solve", "example1", "--grid-points", "100", "--json", str(out)])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert f"cannot write {out}" in err and "choose another path" in err


# --------------------------------------------------------------------------- WorkspaceError
def test_workspace_error_beyond_reach(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"leaves the arm's reach at s = \d\.\d{4} m: the point .* m is 1\.28\d+ m from the base, "
            r"beyond the reach of 1\.2800 m", length="1.5")


def test_workspace_error_through_the_base(capsys, tmp_path, robot):
    tip = robot.fk(np.array([0.12, 0.406, 0.659]))
    toward = (-tip / np.linalg.norm(tip)).tolist()
    err = refused(capsys, tmp_path, EXIT_INFEASIBLE,
                  r"the path comes within 0\.0000 m of the base at s = 1\.16\d\d m .* closer than "
                  r"the arm's tip can come \(0\.0\d+ m with its joint ranges\); move the path away",
                  direction=str(toward), length=str(np.linalg.norm(tip) + 0.2))
    assert "leaves its range" not in err  # refused as unreachable before any joint path


def test_workspace_error_stated_start_unreachable(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"path\.start \[3\.0, 0\.0\] m \(s = 0\) is 3 m from the base, beyond the reach of "
            r"1\.2800 m; give a start the arm can reach", start="start = [3.0, 0.0]")


# --------------------------------------------------------------------------- singular / joints
def test_singular_configuration_error(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"near a kinematic singularity at s = 0\.\d{4} m, q = \(.*\) rad: sigma_min\(J\) = "
            r"[\d.e-]+ m/rad reaches the threshold 0\.01 m/rad",
            direction="[0.8574796, 0.51451797]", length="0.1138")


def test_joint_limit_error(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"joint3 leaves its range \[-120\.0, 120\.0\] deg at s = 0\.\d{4} m, q = \(",
            q0="[-0.1, 1.079, 1.89]", length="0.9")


@pytest.mark.parametrize("error, fields", [
    (errors.SingularConfigurationError, {"direction": "[0.8574796, 0.51451797]",
                                         "length": "0.1138"}),
    (errors.JointLimitError, {"q0": "[-0.1, 1.079, 1.89]", "length": "0.9"}),
])
def test_the_library_fills_the_fields_its_message_names(tmp_path, error, fields):
    from redundant_toc.io.problem import load_problem
    from redundant_toc.pipeline import solve

    with pytest.raises(error) as caught:
        solve(load_problem(write_problem(tmp_path, **fields)))
    e = caught.value
    message = str(e)
    assert f"s = {e.s_m:.4f} m" in message and len(e.q_rad) == 3
    assert f"q = ({', '.join(f'{x:.4f}' for x in e.q_rad)}) rad" in message
    if error is errors.JointLimitError:
        assert e.joint == "joint3" and message.startswith("joint3 leaves its range")


def test_every_raise_that_names_s_q_or_a_joint_fills_its_field():
    """A library error whose message states s (``s = {...}``), q (``q = {...}``) or a joint
    (``names[j]``) carries it as ``s_m``, ``q_rad`` or ``joint`` too (read from the source: a
    raise written without them fails here)."""
    import ast

    missing, named = [], 0
    for path in sorted(Path(errors.__file__).parent.rglob("*.py")):
        if {"cli", "testing"} & set(path.parts):
            continue  # the edge words its own messages; the test generators raise nothing
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id.endswith("Error")):
                continue
            text = "".join(ast.unparse(a) for a in node.args)
            needs = [field for field, pattern in (("s_m", r"\bs = \{"), ("q_rad", r"\bq = \{"),
                                                  ("joint", r"(?<!link_)names\["))
                     if re.search(pattern, text)]
            named += bool(needs)
            given = {k.arg for k in node.keywords}
            missing += [f"{path.name}:{node.lineno} {field}" for field in needs
                        if field not in given]
    assert named >= 40, named  # the audit sees the raises
    assert not missing, missing


# --------------------------------------------------------------------------- torque limits
def gravity_urdf(folder: Path) -> Path:
    """The reference arm with horizontal joint axes (about y): it moves in the vertical x-z
    plane, so gravity (-z) acts on every joint."""
    text = (models_dir() / "three_link_planar.urdf").read_text()
    assert text.count('<axis xyz="0 0 1"/>') == 3
    path = folder / "vertical_arm.urdf"
    path.write_text(text.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>'))
    return path


def test_torque_infeasible_error_gravity(capsys, tmp_path):
    gravity_urdf(tmp_path)
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"cannot hold the arm at rest at the path start \(s = 0\.0000 m, q = \(0\.1200, 0\.4060, "
            r"0\.6590\) rad\): joint1 needs -423\.7 N\*m to hold the arm there \(gravity\), outside "
            r"its limits \[-50, 50\] N\*m, so no motion along the path can start there; raise "
            r"the torque limits or move the path \(torque_limits\.limits\)", urdf="vertical_arm.urdf",
            axes="xz", direction="[1.0, 0.0]", length="0.05")


def test_torque_infeasible_error_gravity_at_the_end(capsys, tmp_path):
    """Held at the start, but at the end joint2 would need more than its limit: no stopping."""
    gravity_urdf(tmp_path)
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"allow no deceleration into rest at the path end \(s = 0\.6000 m, q = \(.*\) rad\): "
            r"joint2 needs -154\.7 N\*m to hold the arm there \(gravity\), outside its limits "
            r"\[-100, 100\] N\*m, so the motion cannot stop there", urdf="vertical_arm.urdf",
            axes="xz", q0="[-1.2, 0.4, 0.6]", direction="[0.0, -1.0]", length="0.6",
            limits="[300.0, 100.0, 60.0]", coefficient="0.0")


def test_torque_infeasible_error_callable_limit(robot, reference_paths):
    """A user callable whose band excludes zero torque cannot hold the (gravity-free) arm."""
    from redundant_toc.constraints.torque import CallableTorqueLimits
    from redundant_toc.solver import solve_time_optimal

    def band(q, qd):  # tau in [1, 2] N*m on every joint: never 0
        return np.full(3, 1.0), np.full(3, 2.0)

    limits = CallableTorqueLimits(band, "positive band")
    with pytest.raises(errors.TorqueInfeasibleError,
                       match=r"at the path start \(s = 0\.0000 m, q = \(0\.1200, 0\.4060, 0\.6590\) "
                             r"rad\): joint1 needs 0 N\*m .* outside its limits \[1, 2\] N\*m, so "
                             r"no motion along the path can start there") as info:
        solve_time_optimal(robot, reference_paths["example1"], limits, 100)
    assert info.value.exit_code == EXIT_INFEASIBLE and info.value.row == 0


def test_solver_error_stiff_phase_plane(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"the acceleration curve from s = 0\.0000 m crawls: 200000 evaluations reached only .*"
            r"huge velocity coefficient k of the torque limits.*change the limits", coefficient="1e6")


def test_needs_multiple_switching_error(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"the profile meets the maximum velocity curve at s = .* and no switch point beyond it "
            r"lets it continue", limits="[1e-9, 1e-9, 1e-9]")


# --------------------------------------------------------------------------- obstacles
OBSTACLE = "[redundancy]\nmethod = \"inverse_function\"\n[[obstacles]]\ncenter = {center}\n" \
           "weights = [1.0, 1.0, -1.0]\npowers = [1.0, 1.0, 1.0]\nbeta = [0.0, 0.0]"


def test_obstacle_error_on_the_path(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"obstacle 1 \(obstacle at \(1, 0\.3\) m, radius 0 m\) is on the end-effector path: "
            r"the path passes 0\.0000 m from it at s = 0\.3000 m", extra=OBSTACLE.format(center="[1.0, 0.3]"))


def test_obstacle_error_on_a_joint(capsys, tmp_path):
    refused(capsys, tmp_path, EXIT_INFEASIBLE,
            r"obstacle 1 .* is on top of joint1 of the start configuration",
            extra=OBSTACLE.format(center="[0.0, 0.0]"))


def test_collision_error(capsys, tmp_path):
    src = (EXAMPLES / "two_obstacles.toml").read_text()
    problem = write_problem(tmp_path, text=src.replace('method = "inverse_function"',
                                                       'method = "pseudoinverse"'))
    code, err = run_cli(capsys, ["solve", str(problem)], tmp_path / "out.json")
    assert code == EXIT_INFEASIBLE
    assert_one_line(err)
    assert re.search(r"link1 .*obstacle 2", err), err


# --------------------------------------------------------------------------- root, internal
def test_root_error_missing_optional_dependency(capsys, tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    code, err = run_cli(capsys, ["plot", "example1", "--grid-points", "100", "--no-simulation",
                                 "--out", str(tmp_path / "figs")])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)
    assert "plots need matplotlib; install it with: pip install 'redundant_toc[plots]'" in err
    assert not (tmp_path / "figs").exists() or not any((tmp_path / "figs").iterdir())


def test_internal_error_is_one_line_with_exit_code_4(capsys, monkeypatch):
    import redundant_toc.pipeline as pipeline

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(pipeline, "time_optimal", broken)
    code, err = run_cli(capsys, ["solve", "example1"])
    assert code == EXIT_INTERNAL
    assert_one_line(err, prefix="internal error: ")
    assert ("ZeroDivisionError: a bug (please report it with the problem file and the output "
            "of --debug)") in err


def test_debug_prints_the_traceback_of_an_internal_error(capsys, monkeypatch):
    import redundant_toc.pipeline as pipeline

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(pipeline, "time_optimal", broken)
    code, err = run_cli(capsys, ["solve", "example1", "--debug"])
    assert code == EXIT_INTERNAL
    lines = err.splitlines()
    assert lines[0] == ("internal error: ZeroDivisionError: a bug (please report it with the "
                        "problem file)")
    assert lines[1] == "Traceback (most recent call last):"
    assert "in broken" in err and lines[-1] == "ZeroDivisionError: a bug"


def test_debug_leaves_bad_input_one_line(capsys):
    code, err = run_cli(capsys, ["solve", "no_such_problem", "--debug"])
    assert code == EXIT_BAD_INPUT
    assert_one_line(err)


def test_interrupt_exits_130(capsys, monkeypatch):
    import redundant_toc.pipeline as pipeline

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "time_optimal", interrupted)
    code, err = run_cli(capsys, ["solve", "example1"])
    assert code == 130 and err == "interrupted\n"


def test_every_error_class_is_in_the_catalogue():
    """docs/errors.md lists every exception class of redundant_toc.errors with its exit code."""
    doc = (Path(__file__).resolve().parent.parent / "docs" / "errors.md").read_text()
    classes = [v for v in vars(errors).values()
               if isinstance(v, type) and issubclass(v, errors.RedundantTocError)]
    assert len(classes) >= 15
    for cls in classes:
        row = re.search(rf"^\| `{cls.__name__}` \|.*\| (\d) \|$", doc, re.MULTILINE)
        assert row, f"{cls.__name__} is not in docs/errors.md"
        assert int(row.group(1)) == cls.exit_code, cls.__name__


# --------------------------------------------------------------------------- console script
def console_script() -> str:
    exe = shutil.which("redundant-toc")
    assert exe, "the console script redundant-toc is not installed (pip install -e .)"
    return exe


def test_console_script_bad_input_has_no_traceback(tmp_path):
    problem = write_problem(tmp_path, q0="[nan, 0.406, 0.659]")
    out = tmp_path / "out.json"
    run = subprocess.run([console_script(), "solve", str(problem), "--json", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == EXIT_BAD_INPUT
    assert run.stderr == f"error: {problem}: initial.joint_angles[0] must be finite; got nan\n"
    assert run.stdout == "" and not out.exists()


def test_console_script_infeasible_has_no_traceback(tmp_path):
    gravity_urdf(tmp_path)
    problem = write_problem(tmp_path, urdf="vertical_arm.urdf", axes="xz",
                            direction="[1.0, 0.0]", length="0.05")
    run = subprocess.run([console_script(), "solve", str(problem)], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == EXIT_INFEASIBLE
    assert "Traceback" not in run.stderr and run.stderr.count("\n") == 1
    assert run.stderr.startswith("error: the torque limits cannot hold the arm at rest")
