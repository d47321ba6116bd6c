"""Joint-limits files (MoveIt's joint_limits.yaml): the shipped Panda files give libfranka's and
MoveIt's documented numbers in the constraints, and every malformed file is refused in one line
with the joint and key."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import PANDA, PANDA_FINGERS, PANDA_TIP
from marks import robot_data

import redundant_toc as rt
from redundant_toc.constraints.joint_limits import JointAccelerationLimits, JointVelocityLimits
from redundant_toc.constraints.limit_set import describe_scaling, load_joint_limits, position_limits
from redundant_toc.constraints.third_order import JointJerkLimits, TorqueRateLimits
from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.errors import LimitsFileError
from redundant_toc.model.limits_file import MAX_BYTES, JointLimitsTable, JointLimitValues, read_joint_limits

REPO = Path(__file__).resolve().parent.parent
LIMITS = REPO / "models" / "limits"

# libfranka's documentation, "Robot and interface specifications", limits for Panda
Q_MIN = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
Q_MAX = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
VELOCITY = [2.175] * 4 + [2.61] * 3
ACCELERATION = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
JERK = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]
EFFORT = [87.0] * 4 + [12.0] * 3
EFFORT_RATE = [1000.0] * 7
# panda_moveit_config's conservative accelerations
MOVEIT_ACCELERATION = [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0]


@pytest.fixture(scope="module")
def panda():
    return rt.RobotModel(PANDA, PANDA_TIP, task="position", locked_joints=list(PANDA_FINGERS))


@pytest.fixture(scope="module")
def arm():
    return rt.RobotModel("three_link_planar")


def _by_type(constraints):
    types = [type(c) for c in constraints]
    assert len(set(types)) == len(types), types
    return dict(zip(types, constraints))


def _write(tmp_path: Path, text: str, name: str = "joint_limits.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _refused(path, robot=None, match: str | None = None) -> LimitsFileError:
    with pytest.raises(LimitsFileError, match=match) as info:
        if robot is None:
            read_joint_limits(path)
        else:
            load_joint_limits(path, robot)
    message = str(info.value)
    assert "\n" not in message and "\r" not in message, message
    assert message.startswith(str(path)), message
    return info.value


# --- the shipped files ----------------------------------------------------------------------


@robot_data
def test_franka_file_gives_libfrankas_limits(panda):
    table = read_joint_limits(LIMITS / "franka_panda.yaml")
    assert list(table.joints) == [f"panda_joint{i}" for i in range(1, 8)]
    assert table.velocity_scaling is None and table.acceleration_scaling is None
    got = load_joint_limits(table, panda)
    assert [type(c) for c in got] == [ConstantTorqueLimits, JointVelocityLimits,
                                      JointAccelerationLimits, JointJerkLimits, TorqueRateLimits]
    c = _by_type(got)
    assert c[ConstantTorqueLimits].tau_max.tolist() == EFFORT
    assert c[ConstantTorqueLimits].tau_min.tolist() == [-x for x in EFFORT]
    assert c[JointVelocityLimits].limits.tolist() == VELOCITY
    assert c[JointAccelerationLimits].limits.tolist() == ACCELERATION
    assert c[JointJerkLimits].limits.tolist() == JERK
    assert c[TorqueRateLimits].limits.tolist() == EFFORT_RATE
    lower, upper = position_limits(table, panda)
    assert lower.tolist() == Q_MIN and upper.tolist() == Q_MAX
    assert describe_scaling(table, applied=False) == "no default scaling factors in the file"
    # the same from the path
    again = load_joint_limits(LIMITS / "franka_panda.yaml", panda)
    assert [c.describe() for c in again] == [c.describe() for c in got]


@robot_data
def test_moveit_file_fingers_ignored_and_scaling_only_when_asked(panda):
    table = read_joint_limits(LIMITS / "panda_moveit.yaml")
    assert list(table.joints)[-2:] == list(PANDA_FINGERS)
    fingers = table.joints["panda_finger_joint1"]
    assert fingers.max_velocity == 0.1 and fingers.max_acceleration is None  # has_*: false
    assert table.velocity_scaling == 0.1 and table.acceleration_scaling == 0.1

    got = load_joint_limits(table, panda)
    assert [type(c) for c in got] == [ConstantTorqueLimits, JointVelocityLimits,
                                      JointAccelerationLimits, JointJerkLimits]
    c = _by_type(got)
    assert c[ConstantTorqueLimits].tau_max.tolist() == EFFORT          # the URDF's
    assert c[JointVelocityLimits].limits.tolist() == VELOCITY           # not scaled
    assert c[JointAccelerationLimits].limits.tolist() == MOVEIT_ACCELERATION
    assert c[JointJerkLimits].limits.tolist() == [300.0] * 7
    assert describe_scaling(table, applied=False) == (
        "default scaling factors of the file: velocity 0.1, acceleration 0.1 (not applied: "
        "they are MoveIt's planning defaults; set robot.apply_scaling_factors = true to apply "
        "them)")

    scaled = _by_type(load_joint_limits(table, panda, apply_scaling=True))
    assert scaled[JointVelocityLimits].limits.tolist() == [v * 0.1 for v in VELOCITY]
    assert scaled[JointAccelerationLimits].limits.tolist() == [
        a * 0.1 for a in MOVEIT_ACCELERATION]
    assert scaled[JointJerkLimits].limits.tolist() == [300.0] * 7      # jerk is not scaled
    assert scaled[ConstantTorqueLimits].tau_max.tolist() == EFFORT
    assert describe_scaling(table, applied=True) == (
        "default scaling factors of the file: velocity 0.1, acceleration 0.1 (applied)")
    # positions not in the file: the URDF's
    lower, upper = position_limits(table, panda)
    assert np.array_equal(lower, panda.joints.lower_rad)
    assert np.array_equal(upper, panda.joints.upper_rad)


@robot_data
def test_unknown_joint_refused_with_suggestion(panda, tmp_path):
    path = _write(tmp_path, "joint_limits:\n  panda_joint_4:\n    max_velocity: 1.0\n")
    exc = _refused(path, panda, match=r"joint_limits\.panda_joint_4 names a joint that the robot "
                                      r"\(panda, panda\.urdf\) does not have; did you mean "
                                      r"'panda_joint4'\?")
    assert exc.joint == "panda_joint_4" and exc.key is None
    path = _write(tmp_path, "joint_limits:\n  wrist:\n    max_velocity: 1.0\n")
    _refused(path, panda, match="its joints are panda_joint1, .*, panda_finger_joint2$")


# --- the reference arm ----------------------------------------------------------------------


def test_acceleration_for_one_joint_only(arm, tmp_path):
    path = _write(tmp_path, "joint_limits:\n  joint1:\n    has_acceleration_limits: true\n"
                            "    max_acceleration: 4.5\n")
    got = load_joint_limits(path, arm)
    assert [type(c) for c in got] == [ConstantTorqueLimits, JointVelocityLimits,
                                      JointAccelerationLimits]
    c = _by_type(got)
    assert c[JointAccelerationLimits].limits.tolist() == [4.5, np.inf, np.inf]
    assert np.array_equal(c[ConstantTorqueLimits].tau_max, arm.joints.effort_nm)
    assert np.array_equal(c[JointVelocityLimits].limits, arm.joints.velocity_rad_s)


def test_file_overrides_urdf_where_it_gives_a_value(arm, tmp_path):
    path = _write(tmp_path, """\
default_velocity_scaling_factor: 0.5
cartesian_limits:
  max_trans_vel: 1.0
joint_limits:
  joint2:
    max_effort: 20
    has_velocity_limits: true
    max_velocity: 0.8
    has_effort_limits: true
    has_position_limits: true
    min_position: -1.0
    max_position: 3.0
    max_jerk: 3e2
    has_deceleration_limits: false
    max_deceleration: -5.0
  joint3:
    has_effort_limits: false
    max_effort: -1.0
    min_position: 0.5
""")
    table = read_joint_limits(path)
    assert table.joints["joint2"] == JointLimitValues(
        min_position=-1.0, max_position=3.0, max_velocity=0.8, max_effort=20.0, max_jerk=300.0)
    assert table.joints["joint3"] == JointLimitValues(min_position=0.5)
    c = _by_type(load_joint_limits(table, arm))
    assert c[ConstantTorqueLimits].tau_max.tolist() == [50.0, 20.0, 10.0]
    assert c[JointVelocityLimits].limits.tolist() == [100.0, 0.8, 100.0]
    assert c[JointJerkLimits].limits.tolist() == [np.inf, 300.0, np.inf]
    assert JointAccelerationLimits not in c and TorqueRateLimits not in c
    scaled = _by_type(load_joint_limits(table, arm, apply_scaling=True))
    assert scaled[JointVelocityLimits].limits.tolist() == [50.0, 0.4, 50.0]
    lower, upper = position_limits(table, arm)
    assert lower.tolist() == [arm.joints.lower_rad[0], -1.0, 0.5]
    assert upper.tolist() == [arm.joints.upper_rad[0], 3.0, arm.joints.upper_rad[2]]
    assert describe_scaling(table, applied=False) == (
        "default scaling factor of the file: velocity 0.5 (not applied: it is MoveIt's planning "
        "default; set robot.apply_scaling_factors = true to apply it)")


def test_has_false_value_not_applied(tmp_path):
    path = _write(tmp_path, "joint_limits:\n  joint1:\n    has_velocity_limits: false\n"
                            "    max_velocity: 0.0\n    has_jerk_limits: false\n"
                            "    max_jerk: oops\n")
    assert read_joint_limits(path).joints["joint1"] == JointLimitValues()


def test_table_accepted_in_place_of_a_path(arm):
    table = JointLimitsTable(source=Path("mine.yaml"),
                             joints={"joint3": JointLimitValues(max_effort_rate=250.0)})
    c = _by_type(load_joint_limits(table, arm))
    assert c[TorqueRateLimits].limits.tolist() == [np.inf, np.inf, 250.0]


# --- refusals -------------------------------------------------------------------------------

JOINT = "joint_limits:\n  joint2:\n"

BAD_VALUES = [
    # (entry lines, joint, key, message part)
    ("    max_acceleration: -7.5\n", "max_acceleration",
     r"joint_limits\.joint2\.max_acceleration must be a positive number \(rad/s\^2\); got -7\.5"),
    ("    max_velocity: 0\n", "max_velocity", "must be a positive number"),
    ("    max_effort: 0.0\n", "max_effort", r"positive number \(N\*m\); got 0\.0"),
    ("    max_jerk: fast\n", "max_jerk", "got the string 'fast'"),
    ("    max_jerk: '3e2'\n", "max_jerk", "got the string '3e2'"),
    ("    max_velocity: true\n", "max_velocity", "must be a positive number .*got True"),
    ("    max_velocity: .nan\n", "max_velocity", "got nan"),
    ("    max_velocity: .inf\n", "max_velocity", "got inf"),
    ("    max_effort: 1" + "0" * 400 + "\n", "max_effort", "got an integer of 401 digits"),
    ("    max_velocity: [1, 2]\n", "max_velocity", "got a list of 2"),
    ("    max_velocity:\n", "max_velocity", "has no value"),
    ("    min_position: .inf\n", "min_position", r"must be a finite number \(rad\)"),
    ("    min_position: 1.0\n    max_position: -1.0\n", "min_position", "must be below"),
    ("    has_velocity_limits: true\n", "max_velocity",
     "has_velocity_limits is true but max_velocity is not given"),
    ("    has_position_limits: true\n    min_position: -1\n", "max_position",
     "max_position is not given"),
    ("    has_jerk_limits: 1\n    max_jerk: 5.0\n", "has_jerk_limits",
     "must be true or false; got 1"),
    ("    has_jerk_limits: 'true'\n", "has_jerk_limits", "must be true or false"),
    ("    has_jerk_limits:\n", "has_jerk_limits", "has no value"),
    ("    max_velocty: 1.0\n", "max_velocty", "did you mean 'max_velocity'"),
    ("    has_deceleration_limits: true\n    max_deceleration: 5.0\n",
     "has_deceleration_limits", "max_deceleration is not supported; give max_acceleration"),
    ("    max_effort_rate: -1000\n", "max_effort_rate", r"\(N\*m/s\); got -1000"),
]


@pytest.mark.parametrize("lines, key, match", BAD_VALUES, ids=[b[1] + str(i) for i, b in
                                                               enumerate(BAD_VALUES)])
def test_bad_value_refused(tmp_path, lines, key, match):
    exc = _refused(_write(tmp_path, JOINT + lines), match=match)
    assert exc.joint == "joint2" and exc.key == key


@pytest.mark.parametrize("text, key, match", [
    ("joint_limits: [a, b]\n", "joint_limits", "must be a mapping of joint names"),
    ("joint_limits: {}\n", "joint_limits", "must be a mapping of joint names"),
    ("default_velocity_scaling_factor: 0.1\n", "joint_limits", "got no joint_limits"),
    ("joint_limit:\n  joint1: {}\n", "joint_limit", "did you mean 'joint_limits'"),
    ("default_velocity_scaling_factor: 1.5\njoint_limits:\n  joint1: {}\n",
     "default_velocity_scaling_factor", r"must be in \(0, 1\]; got 1.5"),
    ("default_acceleration_scaling_factor: 0\njoint_limits:\n  joint1: {}\n",
     "default_acceleration_scaling_factor", "positive number"),
    ("default_acceleration_scaling_factor: no\njoint_limits:\n  joint1: {}\n",
     "default_acceleration_scaling_factor", "got False"),
])
def test_bad_top_level_refused(tmp_path, text, key, match):
    exc = _refused(_write(tmp_path, text), match=match)
    assert exc.key == key and exc.joint is None


@pytest.mark.parametrize("text, match", [
    ("- joint1\n- joint2\n", "must be a YAML mapping with joint_limits; got a list of 2"),
    ("just text\n", "must be a YAML mapping"),
    ("joint_limits:\n  joint1: [1, 2\n", r"not valid YAML at line \d+, column \d+: "),
    ("joint_limits:\n\tjoint1: {}\n", "not valid YAML at line 2"),
    ("a: [" * 5000 + "\n", "not valid YAML|nested too deeply"),
    ("joint_limits:\n  joint1: {}\n  joint1:\n    max_velocity: 1.0\n",
     r"not valid YAML at line 3, column 3: the key 'joint1' is given twice"),
    ("joint_limits:\n  joint1: {max_velocity: 1.0, max_velocity: 2.0}\n", "given twice"),
    ("joint_limits:\n  joint1:\n    max_effort: 1" + "0" * 5000 + "\n", "too long to read"),
    ("", "is empty"),
    ("# only a comment\n", "is empty"),
])
def test_malformed_file_refused(tmp_path, text, match):
    _refused(_write(tmp_path, text), match=match)


def test_joint_entry_not_a_mapping(tmp_path):
    for entry, got in (("5.0", "got 5.0"), ("", "got nothing"), ("[1]", "got a list of 1")):
        exc = _refused(_write(tmp_path, f"joint_limits:\n  joint1: {entry}\n"), match=got)
        assert exc.joint == "joint1" and exc.key is None


def test_missing_file_and_directory_refused(tmp_path):
    _refused(tmp_path / "nope.yaml", match="no such joint-limits file")
    _refused(tmp_path, match="is a folder, not a regular file")


def test_fifo_refused_without_blocking(tmp_path):
    fifo = tmp_path / "joint_limits.yaml"
    os.mkfifo(fifo)
    result = {}

    def read():
        try:
            read_joint_limits(fifo)
        except LimitsFileError as exc:
            result["exc"] = exc

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout=10.0)
    if reader.is_alive():  # unblock the thread before failing: open the FIFO's write end
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("reading a FIFO blocked")
    assert "a FIFO (named pipe), not a regular file" in str(result["exc"])
    assert "\n" not in str(result["exc"])


def test_device_refused():
    with pytest.raises(LimitsFileError, match="is a character device, not a regular file"):
        read_joint_limits("/dev/null")


def test_large_file_refused(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_bytes(b"joint_limits:\n" + b"#" * MAX_BYTES)
    _refused(path, match=f"more than the {MAX_BYTES} bytes allowed")
    path.write_bytes(b"joint_limits:\n  joint1: {}\n" + b"#" * (MAX_BYTES - 40) + b"\n")
    assert list(read_joint_limits(path).joints) == ["joint1"]  # at the limit: read


def test_non_utf8_refused(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("joint_limits:\n  # Gelenkgrenzen für den Arm\n  joint1: {}\n"
                     .encode("latin-1"))
    _refused(path, match=r"not UTF-8 text \(byte \d+, line 2")


def test_unicode_and_odd_joint_names(tmp_path):
    path = _write(tmp_path, 'joint_limits:\n  "gelenk: ä\\n1":\n    max_velocity: 1.0\n  7:\n'
                            '    max_velocity: 1.0\n')
    exc = _refused(path, match="which is not a joint name")
    assert exc.joint == "7"
    path = _write(tmp_path, 'joint_limits:\n  "gelenk: ä\\n1":\n    max_velocity: -1.0\n')
    exc = _refused(path, match=r"joint_limits\.gelenk: ä\\n1\.max_velocity")
    assert exc.joint == "gelenk: ä\n1" and exc.key == "max_velocity"


def test_bom_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbfjoint_limits:\n  joint1:\n    max_velocity: 2.0\n")
    assert read_joint_limits(path).joints["joint1"].max_velocity == 2.0


def test_joint_without_any_effort_or_velocity_refused(tmp_path):
    # a URDF with a joint of zero effort and one of zero velocity (what Pinocchio reads for a
    # missing limit), so that only the file can give them
    urdf = (REPO / "models" / "three_link_planar.urdf").read_text(encoding="utf-8")
    assert 'effort="30.0" velocity="100.0"' in urdf and 'effort="10.0" velocity="100.0"' in urdf
    bad = tmp_path / "arm.urdf"
    bad.write_text(urdf.replace('effort="30.0"', 'effort="0"')
                   .replace('effort="10.0" velocity="100.0"', 'effort="10.0" velocity="0"'),
                   encoding="utf-8")
    robot = rt.RobotModel(str(bad))
    empty = JointLimitsTable(source=Path("lim.yaml"), joints={})
    with pytest.raises(LimitsFileError, match=r"^lim\.yaml: joint joint2 has no max_effort "
                                              r"\(N\*m\)") as info:
        load_joint_limits(empty, robot)
    assert info.value.joint == "joint2" and info.value.key == "max_effort"
    effort = JointLimitsTable(source=Path("lim.yaml"),
                              joints={"joint2": JointLimitValues(max_effort=30.0)})
    with pytest.raises(LimitsFileError, match="joint joint3 has no max_velocity") as info:
        load_joint_limits(effort, robot)
    assert info.value.joint == "joint3" and info.value.key == "max_velocity"
    both = JointLimitsTable(source=Path("lim.yaml"), joints={
        "joint2": JointLimitValues(max_effort=30.0), "joint3": JointLimitValues(max_velocity=2.0)})
    c = _by_type(load_joint_limits(both, robot))
    assert c[ConstantTorqueLimits].tau_max.tolist() == [50.0, 30.0, 10.0]
    assert c[JointVelocityLimits].limits.tolist() == [100.0, 100.0, 2.0]
