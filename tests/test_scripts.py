"""Every script in scripts/ runs (small arguments), so that none of them rots."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from marks import robot_data

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"

RUNS = {
    "reference_results.py": ["--examples", "example1", "--grid-points", "200", "--toppra-grids", "300"],
    "robustness.py": ["--cases", "3", "--ours-grid", "300", "--toppra-grid", "500"],
    "convergence.py": ["--examples", "example1", "--grids", "50", "--reference-grid", "400"],
    "compare_toppra.py": ["--examples", "example1", "--repeats", "1", "--equal-grid", "100",
                          "--reference-grid", "400", "--toppra-ladder", "200", "400"],
    "phase_plane_figures.py": ["--examples", "multi_arc", "--out", "{tmp}"],
    "integrator_comparison.py": ["--examples", "example1", "--grid-points", "100", "--repeats", "1"],
    "fuzz.py": ["--cases", "20", "--seed", "3", "--json", "{tmp}/fuzz.json"],
    "scaling.py": ["--grids", "100", "300", "--dofs", "3", "5", "--dof-grid", "200",
                   "--repeats", "1", "--out", "{tmp}"],
    "velocity_limits.py": ["--examples", "joint_waypoints", "--grid-points", "200",
                           "--toppra-grids", "300"],
    "obstacle_figures.py": ["example3", "--methods", "pseudoinverse", "--toppra-grid", "200",
                            "--grid-points", "200"],
    "search_results.py": ["--cases", "example1:start_configuration", "--budget", "12",
                          "--no-parallel"],
    "panda_results.py": ["--examples", "panda_line", "--grid-points", "200", "--toppra-grids",
                         "300", "--repeats", "1"],
    "third_order_results.py": ["--examples", "panda_line", "--grid-points", "200",
                               "--toppra-grid", "300", "--grids", "100", "--repeats", "1",
                               "--out", "{tmp}"],
    "retiming_results.py": ["--examples", "example2", "panda_line", "--grid-points", "200",
                            "--toppra-grid", "300", "--repeats", "3"],
    "startup.py": ["--runs", "1", "--search-runs", "1"],
    "durations.py": ["--examples", "example1", "multi_arc", "--json", "{tmp}/d.json",
                     "--perturb", "1e-15"],
}

#: scripts that need the robots of example-robot-data (the robots extra)
NEEDS_ROBOT_DATA = {"panda_results.py", "third_order_results.py", "retiming_results.py"}


def test_every_script_has_a_smoke_run():
    assert sorted(p.name for p in SCRIPTS.glob("*.py")) == sorted(RUNS)


def _both_integrators(out: str) -> None:
    rows = [line for line in out.splitlines() if line.startswith("| example 1")]
    assert len(rows) == 4
    assert sum("bulirsch_stoer" in r for r in rows) == 2


#: what a script's output must show beyond being there
def _well_conditioned(out: str) -> None:
    """Example 1's duration barely moves when its start moves by 1e-15 rad (1e-14 measured)."""
    (row,) = [line for line in out.splitlines() if line.startswith("| example1 |")]
    assert float(row.split("|")[3]) < 1e-12, row


CHECKS = {"integrator_comparison.py": _both_integrators, "durations.py": _well_conditioned}


@pytest.mark.parametrize("script", [
    pytest.param(name, marks=robot_data) if name in NEEDS_ROBOT_DATA else name
    for name in sorted(RUNS)])
def test_script_runs(script, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in RUNS[script]]
    run = subprocess.run([sys.executable, str(SCRIPTS / script), *args], capture_output=True,
                         text=True, timeout=600, cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip()
    CHECKS.get(script, lambda out: None)(run.stdout)
