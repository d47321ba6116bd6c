"""ROS 2 JointTrajectory YAML: written chunk by chunk, read back exactly by an independent YAML
parser and by our reader, times exact to the nanosecond, and the message through rosbags' CDR
serialization unchanged."""

from __future__ import annotations

import io
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import yaml

from redundant_toc.errors import OutputError
from redundant_toc.io import ros_trajectory
from redundant_toc.io.ros_trajectory import (
    MSGTYPE,
    POINT_FIELDS,
    duration_parts,
    joint_trajectory_message,
    read_joint_trajectory_yaml,
    write_joint_trajectory_yaml,
)

PANDA_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
ODD_NAMES = ["shoulder: pitch", "it's \"quoted\"", "Gelenk ä→ü 关节 😀", "- dash", "yes",
             "1.5", "#hash", " lead space", "new\nline", "tab\there", "null", "[x]", "~", ""]


def _cubic(t: np.ndarray, n: int, seed: int):
    """q = c0 + c1 t + c2 t^2 + c3 t^3 per joint, its derivatives, and a torque-like term."""
    c = np.random.default_rng(seed).normal(size=(4, n))
    tt = t[:, None]
    q = c[0] + c[1] * tt + c[2] * tt**2 + c[3] * tt**3
    qd = c[1] + 2 * c[2] * tt + 3 * c[3] * tt**2
    qdd = 2 * c[2] + 6 * c[3] * tt
    tau = 10.0 * np.sin(q) + 1e-7 * qd  # values with exponents and small magnitudes
    return q, qd, qdd, tau


def _chunks(t, arrays, size):
    for start in range(0, t.shape[0], size):
        yield (t[start:start + size], *(a[start:start + size] for a in arrays))


def _write(path: Path, names, t, arrays, size=1000) -> int:
    with open(path, "w", encoding="utf-8") as handle:
        return write_joint_trajectory_yaml(handle, names, _chunks(t, arrays, size))


def _exact_ns(t: float) -> int:
    """The float t rounded to the nearest nanosecond, in exact arithmetic."""
    return round(Fraction(t) * 10**9)


@pytest.fixture(scope="module")
def typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


CASES = [  # (joints, times, chunk size); the writer formats BLOCK_ROWS points at a time
    (["joint1", "joint2", "joint3"], 1000.0 + np.arange(801) / 1000, 300),
    (PANDA_JOINTS, np.arange(601) / 1000, 250),
    (PANDA_JOINTS, np.arange(400) / 333, 128),
]


@pytest.mark.parametrize("names, t, size", CASES, ids=["3 joints 1 kHz", "7 joints 1 kHz",
                                                       "7 joints 333 Hz"])
def test_round_trip_exact(tmp_path, monkeypatch, names, t, size):
    monkeypatch.setattr(ros_trajectory, "BLOCK_ROWS", 97)  # blocks that straddle the chunks
    arrays = _cubic(t, len(names), seed=len(names) + t.shape[0])
    arrays[0][3, 0] = 1e-5   # a bare exponent in repr: must stay a float in YAML 1.1
    arrays[1][4, 1] = -2e20
    arrays[2][5, -1] = 1e16
    arrays[3][6, 0] = -0.0
    arrays[3][7, 0] = 5e-324
    path = tmp_path / "trajectory.yaml"
    assert _write(path, names, t, arrays, size) == t.shape[0]

    # an independent reader: libyaml's parser with PyYAML's safe constructors (yaml.safe_load,
    # pure Python, is 6x slower; the layout and names tests use it)
    doc = yaml.load(path.read_text(encoding="utf-8"), Loader=yaml.CSafeLoader)
    assert set(doc) == {"header", "joint_names", "points"}
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert doc["joint_names"] == names
    assert len(doc["points"]) == t.shape[0]
    for field, a in zip(POINT_FIELDS, arrays):
        got = [p[field] for p in doc["points"]]
        assert all(type(v) is float for row in got for v in row), field
        assert got == a.tolist(), field
    assert np.signbit(doc["points"][6]["effort"][0])
    ns = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
          for p in doc["points"]]
    assert ns == [_exact_ns(x) for x in t.tolist()]
    assert all(0 <= p["time_from_start"]["nanosec"] < 10**9 for p in doc["points"])

    data = read_joint_trajectory_yaml(path)
    assert data["joint_names"] == names
    for field, a in zip(POINT_FIELDS, arrays):
        assert data[field].shape == a.shape and np.array_equal(data[field], a), field
    assert (data["sec"] * 10**9 + data["nanosec"]).tolist() == ns
    if t.shape[0] and np.all(np.round(t * 1000) == t * 1000):  # the millisecond grids
        assert np.array_equal(data["t"], t)
    else:
        assert np.max(np.abs(data["t"] - t)) <= 0.5e-9


def test_millisecond_times_exact_to_ten_million():
    for start in range(0, 10**7 + 1, 10**6):
        k = np.arange(start, min(start + 10**6, 10**7 + 1), dtype=np.int64)
        sec, ns = duration_parts(k / 1000)
        assert np.array_equal(sec * 10**9 + ns, k * 10**6)
        assert np.all((ns >= 0) & (ns < 10**9))


def test_carry_into_seconds():
    sec, ns = duration_parts(np.array([0.9999999996, 1.9999999999, 2.0, 0.0]))
    assert sec.tolist() == [1, 2, 2, 0] and ns.tolist() == [0, 0, 0, 0]


def test_layout_is_ros2_topic_echo(tmp_path):
    t = np.array([0.0, 0.5])
    q = np.array([[0.1, 1e-05], [0.2, 3.0]])
    buffer = io.StringIO()
    write_joint_trajectory_yaml(buffer, ["a", "b"], [(t, q, q, q, q)])
    assert yaml.safe_load(buffer.getvalue())["points"][0]["positions"] == [0.1, 1e-05]
    assert buffer.getvalue() == (
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
        "joint_names:\n- a\n- b\n"
        "points:\n"
        "- positions: [0.1, 1.0e-05]\n  velocities: [0.1, 1.0e-05]\n"
        "  accelerations: [0.1, 1.0e-05]\n  effort: [0.1, 1.0e-05]\n"
        "  time_from_start:\n    sec: 0\n    nanosec: 0\n"
        "- positions: [0.2, 3.0]\n  velocities: [0.2, 3.0]\n"
        "  accelerations: [0.2, 3.0]\n  effort: [0.2, 3.0]\n"
        "  time_from_start:\n    sec: 0\n    nanosec: 500000000\n"
    )


def test_no_points(tmp_path):
    path = tmp_path / "empty.yaml"
    assert _write(path, ["a"], np.zeros(0), [np.zeros((0, 1))] * 4) == 0
    assert yaml.safe_load(path.read_text())["points"] == []
    data = read_joint_trajectory_yaml(path)
    assert data["positions"].shape == (0, 1) and data["t"].shape == (0,)


def test_odd_joint_names_survive(tmp_path, typestore):
    n = len(ODD_NAMES)
    t = np.arange(3) / 1000
    arrays = _cubic(t, n, seed=3)
    path = tmp_path / "names.yaml"
    _write(path, ODD_NAMES, t, arrays)
    text = path.read_text(encoding="utf-8")
    assert yaml.safe_load(text)["joint_names"] == ODD_NAMES
    lines = text.split("points:")[0].splitlines()
    assert len(lines) == 6 + n  # one line per name
    data = read_joint_trajectory_yaml(path)
    assert data["joint_names"] == ODD_NAMES
    msg = joint_trajectory_message(data, typestore)
    back = typestore.deserialize_cdr(typestore.serialize_cdr(msg, MSGTYPE), MSGTYPE)
    assert back.joint_names == ODD_NAMES


@pytest.mark.parametrize("names, t, size", CASES[1:], ids=["1 kHz", "333 Hz"])
def test_rosbags_message_through_cdr(tmp_path, typestore, names, t, size):
    arrays = _cubic(t, len(names), seed=11)
    path = tmp_path / "trajectory.yaml"
    _write(path, names, t, arrays, size)
    data = read_joint_trajectory_yaml(path)
    msg = joint_trajectory_message(data, typestore)
    assert msg.__msgtype__ == MSGTYPE
    raw = typestore.serialize_cdr(msg, MSGTYPE)
    back = typestore.deserialize_cdr(raw, MSGTYPE)
    assert back.header.stamp.sec == 0 and back.header.stamp.nanosec == 0
    assert back.header.frame_id == ""
    assert back.joint_names == names
    assert len(back.points) == t.shape[0]
    for field, a in zip(POINT_FIELDS, arrays):
        got = np.array([getattr(p, field) for p in back.points])
        assert np.array_equal(got, a), field
    got_ns = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in back.points]
    assert got_ns == [_exact_ns(x) for x in t.tolist()]
    # from t alone (no sec/nanosec in the data) the same times
    alone = {k: v for k, v in data.items() if k not in ("sec", "nanosec")}
    again = joint_trajectory_message(alone, typestore)
    assert [(p.time_from_start.sec, p.time_from_start.nanosec) for p in again.points] == [
        (p.time_from_start.sec, p.time_from_start.nanosec) for p in back.points]


def test_default_typestore_is_latest_ros2():
    data = {"joint_names": ["a"], "t": np.array([0.0, 1.25]),
            **{f: np.array([[1.0], [2.0]]) for f in POINT_FIELDS}}
    msg = joint_trajectory_message(data)
    assert msg.points[1].time_from_start.sec == 1
    assert msg.points[1].time_from_start.nanosec == 250_000_000


@pytest.mark.parametrize("field", range(5))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_refused(field, bad):
    t = np.arange(4) / 1000
    arrays = [t.copy(), *(np.ones((4, 2)) for _ in range(4))]
    if field == 0:
        arrays[0][2] = bad
    else:
        arrays[field][2, 1] = bad
    what = "t at point 2" if field == 0 else f"{POINT_FIELDS[field - 1]} of joint b at point 2"
    with pytest.raises(OutputError, match=f"{what}.* is {bad!r}; every value must be finite"):
        write_joint_trajectory_yaml(io.StringIO(), ["a", "b"], [tuple(arrays)])


@pytest.mark.parametrize("names, chunk, match", [
    ([], (np.zeros(1), *[np.zeros((1, 0))] * 4), "non-empty list of strings"),
    (["a", "a"], (np.zeros(1), *[np.zeros((1, 2))] * 4), "named twice"),
    (["a"], (np.zeros(2), *[np.zeros((2, 2))] * 4), r"shapes \(K,\) and \(K, 1\)"),
    (["a"], (np.zeros(2), np.zeros((2, 1))), r"shapes"),
    (["a"], (np.array([0.0, 0.0]), *[np.zeros((2, 1))] * 4), "does not increase at point 1"),
    (["a"], (np.array([0.0, 1e-10]), *[np.zeros((2, 1))] * 4), "does not increase"),
    (["a"], (np.array([-0.001]), *[np.zeros((1, 1))] * 4), "outside"),
    (["a"], (np.array([2.0**31]), *[np.zeros((1, 1))] * 4), "outside"),
])
def test_bad_input_refused(names, chunk, match):
    with pytest.raises(OutputError, match=match):
        write_joint_trajectory_yaml(io.StringIO(), names, [chunk])


def test_decreasing_across_chunks_refused():
    one = (np.array([0.0, 0.002]), *[np.zeros((2, 1))] * 4)
    two = (np.array([0.001]), *[np.zeros((1, 1))] * 4)
    with pytest.raises(OutputError, match="does not increase at point 2"):
        write_joint_trajectory_yaml(io.StringIO(), ["a"], [one, two])


@pytest.mark.parametrize("text, match", [
    ("- 1\n- 2\n", "must be a mapping"),
    ("joint_names: [a]\n", "points must be a list"),
    ("joint_names: []\npoints: []\n", "joint_names must be a non-empty list"),
    ("joint_names: [a]\npoints: []\nextra: 1\n", "unknown key 'extra'"),
    ("joint_names: [a]\npoints:\n- positions: [1.0]\n", "must have exactly positions"),
    ("joint_names: [a, b]\npoints:\n- {positions: [1.0], velocities: [1.0, 2.0], "
     "accelerations: [1.0, 2.0], effort: [1.0, 2.0], time_from_start: {sec: 0, nanosec: 0}}\n",
     r"points\[0\]\.positions must be a list of 2 numbers"),
    ("joint_names: [a]\npoints:\n- {positions: [true], velocities: [1.0], "
     "accelerations: [1.0], effort: [1.0], time_from_start: {sec: 0, nanosec: 0}}\n",
     r"positions must be a list of 1 numbers"),
    ("joint_names: [a]\npoints:\n- {positions: [1.0], velocities: [1.0], "
     "accelerations: [1.0], effort: [1.0], time_from_start: {sec: 0, nanosec: 1000000000}}\n",
     "time_from_start must be"),
    ("joint_names: [a]\npoints: [\n", "not valid YAML at line"),
    ("joint_names: [a]\npoints: " + "[" * 20000 + "\n", "not valid YAML|nesting too deep"),
    ("joint_names: [a]\npoints: [1" + "0" * 5000 + "]\n", "a number too long"),
    ("joint_names: [a]\npoints: []\n---\njoint_names: [b]\npoints: []\n", "2 YAML documents"),
])
def test_not_a_trajectory_refused(tmp_path, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(OutputError, match=match) as info:
        read_joint_trajectory_yaml(path)
    assert "\n" not in str(info.value)


def test_echo_separator_and_files_refused(tmp_path):
    path = tmp_path / "echo.yaml"
    path.write_text("joint_names: [a]\npoints:\n- positions:\n  - 1.0\n  velocities:\n  - 2.0\n"
                    "  accelerations:\n  - 3.0\n  effort:\n  - 4.0\n  time_from_start:\n"
                    "    sec: 1\n    nanosec: 5\n---\n", encoding="utf-8")
    data = read_joint_trajectory_yaml(path)  # ros2 topic echo's block lists and separator
    assert data["positions"].tolist() == [[1.0]] and data["t"].tolist() == [1.000000005]
    with pytest.raises(OutputError, match="no such file|No such file"):
        read_joint_trajectory_yaml(tmp_path / "missing.yaml")
    with pytest.raises(OutputError, match="a folder, not a regular file"):
        read_joint_trajectory_yaml(tmp_path)
