"""A non-editable install finds the URDF and the example problem files (they ship in the wheel),
carries the compiled core, and names one version."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(out), str(REPO)],
        check=True, capture_output=True, text=True, timeout=300,
    )
    (found,) = out.glob("redundant_toc-*.whl")
    return found


def test_wheel_carries_models_and_examples(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "redundant_toc/_data/models/three_link_planar.urdf" in names
    for example in sorted((REPO / "examples").glob("*.toml")):
        assert f"redundant_toc/_data/examples/{example.name}" in names
    assert any(n.endswith("entry_points.txt") for n in names)
    assert "redundant_toc/py.typed" in names
    # the phase-plane core was compiled when the wheel was built
    assert any(n.startswith("redundant_toc/_core.") and n.endswith(".so") for n in names), names


def test_unpacked_wheel_resolves_its_own_data(wheel, tmp_path):
    """Imported from the unpacked wheel (not the checkout), the package finds its data."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import redundant_toc.resources as r, redundant_toc.io.problem as p;"
        "from redundant_toc.model.robot import RobotModel;"
        f"assert r.__file__.startswith({str(site)!r}), r.__file__;"
        "assert '_data' in str(r.models_dir()), r.models_dir();"
        "RobotModel('three_link_planar');"
        f"import redundant_toc._core as c; assert c.__file__.startswith({str(site)!r}), c.__file__;"
        "print(p.load_problem('example1').name)"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
        cwd=tmp_path, env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "example 1"


def test_one_version():
    """``__version__``, the installed metadata and the CLI's ``--version`` agree."""
    from importlib.metadata import version

    import redundant_toc

    assert version("redundant_toc") == redundant_toc.__version__
    run = subprocess.run([sys.executable, "-m", "redundant_toc.cli", "--version"],
                         capture_output=True, text=True, timeout=120, check=True)
    assert run.stdout.strip() == f"redundant-toc {redundant_toc.__version__}"


def test_a_solve_compiles_nothing_and_imports_no_jit():
    """The core is the extension module built at install: a solve loads it from its file and
    neither numba nor Cython is imported at run time."""
    code = ("import sys, redundant_toc.pipeline as p, redundant_toc._core as c;"
            "from redundant_toc.io.problem import load_problem;"
            "p.solve(load_problem('example1'), grid_points=200);"
            "assert c.__file__.endswith('.so'), c.__file__;"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('numba', 'llvmlite', 'Cython',"
            " 'pyximport')]; assert not bad, bad")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
