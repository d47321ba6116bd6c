"""The README's two lines: the test line installs everything the tests need, and CI runs it."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def readme_lines() -> list[str]:
    """The commands of the README's "Two commands" block, comments stripped."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Two commands.*?```bash\n(.*?)```", text, re.S).group(1)
    return [re.sub(r"\s+#[^\"']*$", "", line).strip() for line in block.strip().splitlines()]


def test_ci_runs_the_readme_test_line():
    demo, tests = readme_lines()
    assert "redundant-toc demo" in demo and "pip install" in demo
    assert tests.endswith("pytest")
    ci_lines = [line.strip() for line in (REPO / ".ci" / "run").read_text().splitlines()]
    assert tests in ci_lines


def test_the_test_line_names_every_system_package_the_tests_need():
    _, tests = readme_lines()
    installed = re.search(r"apt-get install -y ([\w .-]+?)\)", tests).group(1).split()
    # every system program the tests call by its /usr/bin path comes from a Debian package
    needed = set()
    for path in (REPO / "tests").glob("*.py"):
        needed |= set(re.findall(r"/usr/bin/([\w.-]+)", path.read_text(encoding="utf-8")))
    assert needed, "the tests name no system program: update this test"
    assert needed <= set(installed), f"the README's test line does not install {needed}"
    # and the line installs the Python side with the test extra, as pyproject.toml defines it
    assert 'pip install -e ".[test]"' in tests
    assert "test = [" in (REPO / "pyproject.toml").read_text()
