"""The command line: solve/demo/compare outputs, and refusals as one line with a non-zero exit."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from problem_files import (
    write_problem,  # tests/ is on sys.path (pytest's prepend import mode)
)

from redundant_toc.cli import main
from redundant_toc.errors import EXIT_BAD_INPUT, EXIT_INFEASIBLE

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

REPORT_KEYS = {
    "name", "solver", "grid_points", "duration_s", "switches", "start_point_m", "end_point_m",
    "initial_joint_angles_rad", "final_joint_angles_rad", "max_path_error_m", "max_torque_ratio",
    "solve_time_s",
}

def test_solve_writes_the_json_keys(tmp_path, capsys):
    out = tmp_path / "out.json"
    assert main(["solve", str(EXAMPLES / "example1.toml"), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert REPORT_KEYS <= set(data)
    assert data["name"] == "example 1" and data["solver"] == "bobrow"
    assert data["grid_points"] == 1000
    assert len(data["switches"]) == 1 and set(data["switches"][0]) >= {"s_m", "t_s", "kind"}
    assert 1.0 < data["duration_s"] < 1.5
    assert data["max_torque_ratio"] <= 1.001
    assert data["max_path_error_m"] < 1e-6
    assert data["start_offset_m"] == pytest.approx(3.04e-5, rel=0.01)  # docs/theory.md §3.5
    printed = capsys.readouterr().out
    assert "duration" in printed and "switch 1" in printed


def test_solve_with_toppra_and_constant_limits(tmp_path, capsys):
    src = (EXAMPLES / "example2.toml").read_text().replace('"velocity_dependent"', '"constant"')
    src = src.replace("coefficient = 1.0", "")
    problem = tmp_path / "ex2_const.toml"
    problem.write_text(src)
    out = tmp_path / "t.json"
    assert main(["solve", str(problem), "--solver", "toppra", "--grid-points", "500",
                 "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["solver"] == "toppra" and data["grid_points"] == 500
    assert data["start_offset_m"] == pytest.approx(1.2e-3, rel=0.05)  # docs/theory.md §3.5


def test_toppra_refuses_velocity_dependent_limits(capsys):
    code = main(["solve", "example1", "--solver", "toppra"])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert err.count("\n") == 1 and "toppra takes only constraints linear in sd^2" in err
    assert 'kind = "constant"' in err


@pytest.mark.parametrize(
    "kwargs, code, message",
    [
        ({"length": 1.5}, EXIT_INFEASIBLE, "leaves the arm's reach"),
        ({"direction": "[0.8574796, 0.51451797]", "length": 0.1138}, EXIT_INFEASIBLE,
         "near a kinematic singularity"),
        ({"q0": "[-0.1, 1.079, 1.89]", "length": 0.9}, EXIT_INFEASIBLE,
         "joint3 leaves its range"),
        ({"start": "start = [1.01, 0.6]"}, EXIT_BAD_INPUT, r"mm from fk\(initial.joint_angles\)"),
        ({"q0": "[0.12, 0.406]"}, EXIT_BAD_INPUT, "has 2 values but three_link_planar has 3"),
        ({"direction": "[1.0, 1.0]"}, EXIT_BAD_INPUT, "unit vector"),
    ],
)
def test_refusals_print_one_line_and_exit_non_zero(tmp_path, capsys, kwargs, code, message):
    problem = write_problem(tmp_path, **kwargs)
    out = tmp_path / "never.json"
    assert main(["solve", str(problem), "--json", str(out)]) == code
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert re.search(message, err), err
    assert not out.exists()  # no half-finished output


def test_unknown_key_gets_a_suggestion(tmp_path, capsys):
    problem = write_problem(tmp_path)
    problem.write_text(problem.read_text().replace("direction", "direktion"))
    assert main(["solve", str(problem)]) == EXIT_BAD_INPUT
    assert "did you mean 'direction'" in capsys.readouterr().err


def test_console_script_refuses_without_traceback(tmp_path):
    exe = shutil.which("redundant-toc")
    assert exe, "the console script redundant-toc is not installed (pip install -e .)"
    problem = write_problem(tmp_path, length=1.5)
    run = subprocess.run([exe, "solve", str(problem)], capture_output=True, text=True, timeout=120)
    assert run.returncode == EXIT_INFEASIBLE
    assert "Traceback" not in run.stderr and run.stderr.count("\n") == 1


# the demo itself: tests/test_plots.py::test_demo_writes_figures_and_replay


def test_compare_writes_both_solvers(tmp_path, capsys):
    out = tmp_path / "cmp.json"
    assert main(["compare", "example1", "--repeats", "1", "--bobrow-grid", "200",
                 "--toppra-grid", "500", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for solver in ("bobrow", "toppra"):
        assert {"duration_s", "solve_time_s", "grid_points"} <= set(data[solver])
    assert data["duration_rel_diff"] < 5e-3
