"""Shared fixtures: the reference arm, its example joint paths, the shipped examples."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from redundant_toc.io.problem import load_problem
from redundant_toc.model.link_chain import LinkChain
from redundant_toc.model.robot import RobotModel
from redundant_toc.paths.task import LinePath
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"

#: the Panda of example-robot-data (tests marked ``marks.robot_data``): its URDF, hand frame and
#: the finger joints held fixed
PANDA = "example-robot-data:panda"
PANDA_TIP = "panda_hand_tcp"
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")

#: docs/theory.md §12: (theta0 in rad, line direction), both lines 0.5 m long
REFERENCE_LINES = {
    "example1": ((0.12, 0.406, 0.659), (0.0, -1.0)),
    "example2": ((-0.1, 1.079, 1.89), (-1.0, 0.0)),
}


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel("three_link_planar")


@pytest.fixture(scope="session")
def reference_paths(robot):
    """Pseudoinverse joint paths of examples 1 and 2, keyed by example name."""
    out = {}
    for name, (q0, direction) in REFERENCE_LINES.items():
        q0 = np.array(q0)
        line = LinePath(robot.fk(q0), direction, 0.5)
        out[name] = resolve_pseudoinverse(robot, line, q0)
    return out


@pytest.fixture(scope="session")
def example_problems():
    return {name: load_problem(EXAMPLES / f"{name}.toml") for name in ("example1", "example2")}


@pytest.fixture(scope="session")
def chain(robot) -> LinkChain:
    """The reference arm's link segments (for clearance and the obstacle function)."""
    return LinkChain(robot)


@pytest.fixture(scope="session")
def line(robot) -> LinePath:
    """Example 1's (and example 3's) task path: 0.5 m in -y from fk(q0)."""
    q0 = np.array(REFERENCE_LINES["example1"][0])
    return LinePath(robot.fk(q0), REFERENCE_LINES["example1"][1], 0.5)


@pytest.fixture(scope="session")
def panda() -> RobotModel:
    """The Panda with its fingers locked, a 3-D position task on the hand TCP."""
    return RobotModel(PANDA, PANDA_TIP, task="position", locked_joints=PANDA_FINGERS)


@pytest.fixture(scope="session")
def panda_pose() -> RobotModel:
    """The Panda with its fingers locked, a 6-D pose task on the hand TCP."""
    return RobotModel(PANDA, PANDA_TIP, task="pose", locked_joints=PANDA_FINGERS)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "robot_data: needs example-robot-data (in the test extra; fails if missing)")


def pytest_runtest_setup(item):
    """A test on example-robot-data fails, never skips, when the package is missing: the test
    extra installs it, so its absence is an install failure to see, not to hide."""
    if item.get_closest_marker("robot_data") is not None:
        from marks import installed

        if not installed("example-robot-data"):
            pytest.fail("example-robot-data is not installed: pip install -e '.[test]'")


@pytest.fixture(scope="session")
def browser():
    """Debian's headless Chromium through Playwright, for the replay tests (fails, never skips,
    when either is missing)."""
    import shutil

    from marks import CHROMIUM, CHROMIUM_ARGS

    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is required for the browser test: pip install playwright "
                    "(do not run `playwright install`; the test uses Debian's chromium)")
    if not Path(CHROMIUM).exists() and not shutil.which("chromium"):
        pytest.fail(f"{CHROMIUM} is missing: apt-get install -y chromium")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()
