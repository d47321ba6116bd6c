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


def _unit_imports() -> dict[str, set[str]]:
    """The imports between the package's units (its subpackages and top-level modules: ``io``,
    ``search``, ``pipeline``, ...) that run when a module is imported: module level, outside
    ``if TYPE_CHECKING:``, read from the source."""
    import ast

    root = Path(__file__).resolve().parent.parent / "redundant_toc"
    edges: dict[str, set[str]] = {}

    def targets(node, package: list[str]) -> list[str]:
        if isinstance(node, ast.Import):
            return [a.name for a in node.names]
        base = package[: len(package) - node.level + 1] if node.level else []
        module = ".".join(base + ([node.module] if node.module else []))
        return [module] if node.module else [f"{module}.{a.name}" for a in node.names]

    def walk(body, unit: str, package: list[str]) -> None:
        for node in body:
            if isinstance(node, ast.If):
                if "TYPE_CHECKING" not in ast.unparse(node.test):
                    walk(node.body, unit, package)
                walk(node.orelse, unit, package)
            elif isinstance(node, ast.Try):
                for block in (node.body, node.orelse, node.finalbody,
                              *(h.body for h in node.handlers)):
                    walk(block, unit, package)
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                for name in targets(node, package):
                    parts = name.split(".")
                    if parts[0] == "redundant_toc" and len(parts) > 1 and parts[1] != unit:
                        edges.setdefault(unit, set()).add(parts[1])

    for path in root.rglob("*.py"):
        parts = ["redundant_toc", *path.relative_to(root).with_suffix("").parts]
        package = parts[:-1]  # what a relative import starts from
        if len(parts) < 3 and parts[-1] == "__init__":
            continue  # the package's own __init__ names every unit (lazily)
        walk(ast.parse(path.read_text(encoding="utf-8")).body, parts[1], package)
    return edges


def test_the_units_import_each_other_one_way():
    """No import circle between the package's units; the problem-file parser (``io``) is at the
    edge: neither the search nor the pipeline imports it."""
    edges = _unit_imports()
    assert {"timing", "constraints", "paths"} <= edges["pipeline"]  # the graph sees the imports
    for unit in ("search", "pipeline", "solver", "timing", "constraints"):
        assert "io" not in edges.get(unit, set()), unit
    state: dict[str, int] = {}

    def visit(unit: str, trail: list[str]) -> None:
        state[unit] = 1
        for other in sorted(edges.get(unit, ())):
            assert state.get(other) != 1, " -> ".join([*trail, unit, other])
            if other not in state:
                visit(other, [*trail, unit])
        state[unit] = 2

    for unit in sorted(edges):
        if unit not in state:
            visit(unit, [])
