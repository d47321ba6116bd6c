"""Robots from any source (issue 21, item 2): a URDF file, URDF text, a xacro file, a pin.Model
or a RobotWrapper give the same arm; example-robot-data by its loader names; package:// URIs
found through package_dirs, ROS_PACKAGE_PATH and AMENT_PREFIX_PATH. Real Pinocchio, no mocks:
every model is checked against Pinocchio's own build of the same file.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from marks import robot_data
from pinocchio.robot_wrapper import RobotWrapper

from redundant_toc import RobotModel
from redundant_toc.errors import ProblemFileError, UrdfError
from redundant_toc.io.problem import load_problem
from redundant_toc.resources import (
    examples_dir,
    find_package,
    models_dir,
    robot_data_dir,
    robot_data_urdf,
)
from redundant_toc.viz.replay import visual_assets

PLANAR = models_dir() / "three_link_planar.urdf"
#: the first link's mass in the planar URDF, kg (the xacro argument of the tests)
LINK1_MASS = "30.0"
XACRO_NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'


def _same_dynamics(a: RobotModel, b: RobotModel, seed: int = 0) -> None:
    """The two arms have the same joints and the same tau = rnea(q, qd, qdd) and M(q)."""
    assert a.joints.names == b.joints.names
    rng = np.random.default_rng(seed)
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-1.0, 1.0, a.nq) for _ in range(3))
        np.testing.assert_allclose(a.rnea(q, qd, qdd), b.rnea(q, qd, qdd), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.fk(q), b.fk(q), rtol=1e-12, atol=1e-12)


def _planar_xacro(folder: Path) -> Path:
    """The planar URDF as a xacro file whose first link's mass is the argument ``m1``."""
    text = PLANAR.read_text(encoding="utf-8")
    text = text.replace("<robot ", f"<robot {XACRO_NS} ", 1)
    text = text.replace(f'<mass value="{LINK1_MASS}"/>',
                        '<xacro:arg name="m1" default="1.0"/><mass value="$(arg m1)"/>', 1)
    path = folder / "planar.urdf.xacro"
    path.write_text(text, encoding="utf-8")
    return path


# ------------------------------------------------------------------ sources
def test_urdf_text_gives_the_model_of_the_file():
    from_file = RobotModel(PLANAR)
    from_text = RobotModel(PLANAR.read_text(encoding="utf-8"))
    _same_dynamics(from_file, from_text)
    assert from_text.urdf_path is None and from_text.source == "URDF string"
    assert from_text.cache_key != from_file.cache_key


def test_xacro_file_with_its_argument_gives_the_model_of_the_file(tmp_path):
    xacro = _planar_xacro(tmp_path)
    from_file = RobotModel(PLANAR)
    from_xacro = RobotModel(xacro, xacro_args={"m1": LINK1_MASS})
    _same_dynamics(from_file, from_xacro)
    assert from_xacro.source == f"xacro {xacro}"
    # the argument is applied: the default 1 kg makes another arm
    lighter = RobotModel(xacro)
    q = np.full(3, 0.3)
    assert not np.allclose(lighter.mass_matrix(q), from_file.mass_matrix(q))


def test_a_xacro_that_fails_is_refused_with_the_xacro_error_in_one_line(tmp_path):
    bad = tmp_path / "bad.urdf.xacro"
    bad.write_text(f'<robot {XACRO_NS} name="b"><link name="a"/><xacro:nope/></robot>',
                   encoding="utf-8")
    with pytest.raises(UrdfError, match=r"xacro .*bad\.urdf\.xacro does not expand: .*nope") as info:
        RobotModel(bad)
    assert "\n" not in str(info.value)


def test_xacro_args_for_a_urdf_are_refused():
    with pytest.raises(UrdfError, match="xacro_args are the arguments of a xacro file"):
        RobotModel(PLANAR, xacro_args={"m1": "2"})


def test_pin_model_and_robot_wrapper_give_the_model_of_the_file():
    from_file = RobotModel(PLANAR)
    model = pin.buildModelFromUrdf(str(PLANAR))
    from_model = RobotModel(model)
    _same_dynamics(from_file, from_model)
    assert from_model.source == f"pin.Model {model.name!r}" and from_model.urdf_xml is None
    wrapper = RobotWrapper.BuildFromURDF(str(PLANAR), [str(PLANAR.parent)])
    from_wrapper = RobotModel(wrapper)
    _same_dynamics(from_file, from_wrapper)
    assert from_wrapper.collision_model is wrapper.collision_model
    assert from_wrapper.visual_model is wrapper.visual_model


def test_a_pin_model_with_geometry_models():
    model = pin.buildModelFromUrdf(str(PLANAR))
    collision = pin.buildGeomFromUrdf(model, str(PLANAR), pin.GeometryType.COLLISION)
    robot = RobotModel(model, collision_model=collision)
    assert robot.collision_model is collision
    with pytest.raises(UrdfError, match="collision_model must be a pin.GeometryModel"):
        RobotModel(model, collision_model=model)


def test_a_pin_model_that_is_not_single_dof_joints_is_refused():
    model = pin.buildModelFromUrdf(str(PLANAR), pin.JointModelFreeFlyer())
    with pytest.raises(UrdfError, match=r"pin.Model .*only revolute/prismatic joints are "
                                        r"supported \(nq=10, nv=9\)"):
        RobotModel(model)


# ------------------------------------------------------------------ example-robot-data names
@robot_data
@pytest.mark.parametrize(("name", "file"), [
    ("ur5", "ur_description/urdf/ur5_robot.urdf"),
    ("ur3", "ur_description/urdf/ur3_robot.urdf"),
    ("panda", "panda_description/urdf/panda.urdf"),
    ("kinova", "kinova_description/robots/kinova.urdf"),
    ("ur5_robot", "ur_description/urdf/ur5_robot.urdf"),          # a file stem
    ("anymal_c_simple_description/anymal", "anymal_c_simple_description/urdf/anymal.urdf"),
])
def test_example_robot_data_by_loader_name_and_by_file_stem(name, file):
    assert robot_data_urdf(name) == robot_data_dir() / file


@robot_data
def test_example_robot_data_ur5_loads_and_kinova_gets_the_clear_refusal():
    ur5 = RobotModel("example-robot-data:ur5", "tool0", task="pose")
    assert ur5.nq == 6
    with pytest.raises(UrdfError, match=r"kinova\.urdf: only revolute/prismatic joints are "
                                        r"supported \(nq=\d+, nv=\d+\)"):
        RobotModel("example-robot-data:kinova", "j2s6s200_end_effector")


@robot_data
def test_an_unknown_loader_name_lists_names_that_load():
    with pytest.raises(UrdfError, match=r"example-robot-data:ur6 is not a robot of "
                                        r"example-robot-data; did you mean 'ur5'.*") as info:
        RobotModel("example-robot-data:ur6")
    text = str(info.value)
    assert "\n" not in text and "'ur3'" in text and ", panda," in text
    # the stub ur3.urdf (a <robot> without a name) is named but never offered
    listed = text.split("the robots that load are: ")[1]
    assert "ur_description/ur3" not in listed
    with pytest.raises(UrdfError, match=r"ur_description/ur3 is not a robot description"):
        RobotModel("example-robot-data:ur_description/ur3")


# ------------------------------------------------------------------ package:// lookup
@pytest.fixture
def copied_panda(tmp_path, monkeypatch):
    """The Panda's URDF copied out of its package (its meshes stay package:// URIs), and the
    folder holding that package; the lookup variables unset."""
    for variable in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"):
        monkeypatch.delenv(variable, raising=False)
    urdf = tmp_path / "copy" / "panda.urdf"
    urdf.parent.mkdir()
    shutil.copy(robot_data_urdf("panda"), urdf)
    share = robot_data_dir().parent.parent  # .../share, holding example-robot-data/
    return urdf, share


MESH = "robots/panda_description/meshes/visual/link0.dae"


@robot_data
def test_a_copied_urdf_finds_no_package_and_says_the_three_ways(copied_panda):
    urdf, _ = copied_panda
    assert find_package("example-robot-data", MESH, urdf.parent) is None
    with pytest.raises(UrdfError, match=r"package 'example-robot-data' is not found.*"
                       r"robot.package_dirs.*--package-dir.*ROS_PACKAGE_PATH.*AMENT_PREFIX_PATH"):
        visual_assets(urdf)


@robot_data
@pytest.mark.parametrize("way", ["package_dirs", "package_itself", "ROS_PACKAGE_PATH",
                                 "AMENT_PREFIX_PATH"])
def test_a_copied_urdf_replays_with_its_package_found_each_way(copied_panda, monkeypatch, way):
    urdf, share = copied_panda
    given: list[Path] = []
    if way == "package_dirs":
        given = [share]
    elif way == "package_itself":
        given = [share / "example-robot-data"]
    elif way == "ROS_PACKAGE_PATH":
        monkeypatch.setenv("ROS_PACKAGE_PATH", f"/nonexistent:{share}")
    else:
        monkeypatch.setenv("AMENT_PREFIX_PATH", str(share.parent))
    package = find_package("example-robot-data", MESH, urdf.parent, given)
    assert package is not None and package.resolve() == (share / "example-robot-data").resolve()
    assets = visual_assets(urdf, package_dirs=given)
    assert assets.files and all(f.is_relative_to(package.resolve()) for f in assets.files)
    # the arm loads the same way, and carries the lookup for its collision geometry
    robot = RobotModel(urdf, "panda_hand", task="pose", package_dirs=given,
                       locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    assert robot.given_package_dirs == tuple(given)


# ------------------------------------------------------------------ problem file and CLI
def _problem(tmp_path: Path, robot_lines: str) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(
        f'name = "p"\n[robot]\n{robot_lines}\n'
        '[path]\nkind = "line"\nstart = [1.0, 0.6]\ndirection = [0.0, -1.0]\nlength = 0.5\n'
        '[initial]\njoint_angles = [0.12, 0.406, 0.659]\n', encoding="utf-8")
    return path


def test_problem_file_package_dirs_and_xacro_args(tmp_path):
    xacro = _planar_xacro(tmp_path)
    path = _problem(tmp_path, f'urdf = "{xacro.name}"\npackage_dirs = ["pkgs", "/abs"]\n'
                              f'xacro_args = {{ m1 = {LINK1_MASS} }}')
    problem = load_problem(path)
    assert problem.package_dirs == (tmp_path / "pkgs", Path("/abs"))
    assert problem.xacro_args == {"m1": LINK1_MASS}
    from redundant_toc.pipeline import make_robot

    _same_dynamics(make_robot(problem), RobotModel(PLANAR))


def test_problem_file_refuses_xacro_args_for_a_urdf_and_bad_package_dirs(tmp_path):
    with pytest.raises(ProblemFileError, match=r"robot.xacro_args are the arguments of a xacro"):
        load_problem(_problem(tmp_path, 'urdf = "three_link_planar"\nxacro_args = { a = "1" }'))
    with pytest.raises(ProblemFileError, match=r"robot.package_dirs must be a list of folders"):
        load_problem(_problem(tmp_path, 'package_dirs = "pkgs"'))


@robot_data
def test_cli_replay_of_a_copied_urdf_names_the_package_and_package_dir_is_taken(
        copied_panda, tmp_path, capsys):
    from redundant_toc.cli import main
    from redundant_toc.cli.outputs import _checked_problem

    urdf, share = copied_panda
    example = (examples_dir() / "panda_line.toml").read_text(encoding="utf-8")
    path = tmp_path / "copy" / "panda_copy.toml"
    path.write_text(example.replace('"example-robot-data:panda"', '"panda.urdf"'),
                    encoding="utf-8")
    code = main(["replay", str(path), "--html", str(tmp_path / "r.html")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1
    assert "package 'example-robot-data' is not found" in err and "--package-dir" in err
    problem, _ = _checked_problem(str(path), lambda inputs, problem: None, [str(share)])
    assert problem.package_dirs[0] == share
    visual_assets(urdf, package_dirs=problem.package_dirs)  # what replay checks, now passing
