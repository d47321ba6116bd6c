r"""ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as YAML, the layout ``ros2 topic echo`` prints.

One YAML document::

    header:
      stamp:
        sec: 0
        nanosec: 0
      frame_id: ''
    joint_names:
    - panda_joint1
    - ...
    points:
    - positions: [0.1, -0.4, ...]          # rad
      velocities: [0.0, 0.0, ...]          # rad/s
      accelerations: [0.5, 1.0e-05, ...]   # rad/s^2
      effort: [0.0, -27.5, ...]            # N*m
      time_from_start:
        sec: 0
        nanosec: 1000000

which ``ros2 topic pub`` and a ROS 2 node (``yaml.safe_load`` or yaml-cpp) read back as the
message. Every float is its shortest round-trip repr (no precision lost), with a ``.0`` put
into a bare exponent (``1.0e-05``, not ``1e-05``): PyYAML, which ROS 2's command-line tools use,
reads YAML 1.1, where ``1e-05`` is a string. ``time_from_start`` is t rounded to the nearest
nanosecond (sec = floor(t), 0 <= nanosec < 10^9), exact for t = k / 1000 s.

:func:`write_joint_trajectory_yaml` streams the points chunk by chunk (a file may hold millions);
:func:`read_joint_trajectory_yaml` reads one back as arrays; :func:`joint_trajectory_message`
builds the message object of `rosbags <https://pypi.org/project/rosbags/>`_ (an optional
dependency) from what was read, to serialize it to CDR or write it to a bag.
"""

from __future__ import annotations

import math
import os
import re
import stat
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import yaml

from ..errors import OutputError, RedundantTocError
from ..output import file_kind

#: the per-joint fields of a point, in message order, and their units
POINT_FIELDS = ("positions", "velocities", "accelerations", "effort")
UNITS = {"positions": "rad", "velocities": "rad/s", "accelerations": "rad/s^2", "effort": "N*m"}

#: the message's type name in ROS 2
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"

#: points formatted and written at a time (bounds the memory of a write to a few MB)
BLOCK_ROWS = 4000

#: builtin_interfaces/Duration holds sec as int32
_MAX_SEC = 2**31 - 1
_NS = 10**9

#: a float repr's mantissa without a dot before its exponent (``1e-05``, ``-2e+20``)
_BARE_EXPONENT = re.compile(r"(?<![\d.])(\d+)(e[-+])")

_HEADER = "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"


def duration_parts(t) -> tuple[np.ndarray, np.ndarray]:
    """Times as ``builtin_interfaces/Duration`` parts: sec = floor(t), nanosec the rest in ns.

    The rest is rounded to the nearest nanosecond, with carry into sec (t - floor(t) is exact in
    floating point, so t = k / 1000 s gives exactly k * 10^6 ns in total).

    Args:
        t: (K,) times, s, finite.

    Returns:
        (sec, nanosec), each (K,) int64, 0 <= nanosec < 10^9.
    """
    t = np.asarray(t, dtype=float)
    sec = np.floor(t)
    ns = np.rint((t - sec) * 1e9)
    carry = ns >= 1e9
    sec = sec + carry
    ns = np.where(carry, ns - 1e9, ns)
    return sec.astype(np.int64), ns.astype(np.int64)


def _yaml_name(name: str) -> str:
    """``name`` as one line of YAML scalar: plain where that is safe, else double-quoted."""
    dumped = yaml.safe_dump([name], default_flow_style=False, allow_unicode=True,
                            width=math.inf)
    if dumped.count("\n") == 1 and dumped.startswith("- "):
        return dumped[2:-1]
    return yaml.safe_dump(name, default_style='"', allow_unicode=True, width=math.inf).rstrip("\n")


def _float_lines(block: np.ndarray) -> list[str]:
    """One flow list of shortest round-trip floats per row of ``block`` (K, n)."""
    text = "\n".join("[" + ", ".join(map(repr, row)) + "]" for row in block.tolist())
    return _BARE_EXPONENT.sub(r"\1.0\2", text).split("\n")


def _check_names(joint_names) -> list[str]:
    names = list(joint_names) if not isinstance(joint_names, str) else None
    if not names or not all(isinstance(n, str) for n in names):
        raise OutputError(f"cannot write a joint trajectory: joint_names must be a non-empty "
                          f"list of strings; got {joint_names!r:.80}")
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise OutputError(f"cannot write a joint trajectory: joint {twice!r} is named twice; "
                          f"give each joint once")
    return [str(x) for x in names]  # plain str for the YAML emitter (not numpy's str_)


def _check_chunk(chunk, n: int, first: int, names: list[str]):
    """The chunk's arrays as floats, checked for shape and finiteness.

    Raises:
        OutputError: wrong shapes, or a value that is not finite (naming point, field, joint).
    """
    try:
        t, *joint = chunk
    except (TypeError, ValueError):
        raise OutputError("cannot write a joint trajectory: each chunk must be "
                          "(t, q, qd, qdd, tau)") from None
    t = np.asarray(t, dtype=float)
    joint = [np.asarray(a, dtype=float) for a in joint]
    if (t.ndim != 1 or len(joint) != 4
            or any(a.shape != (t.shape[0], n) for a in joint)):
        shapes = ", ".join(str(np.shape(a)) for a in (t, *joint))
        raise OutputError(
            f"cannot write a joint trajectory: a chunk (t, q, qd, qdd, tau) must have shapes "
            f"(K,) and (K, {n}) x4 for the {n} joints; got {shapes}")
    for field, a in (("time_from_start", t[:, None]), *zip(POINT_FIELDS, joint)):
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            k, j = (int(x) for x in bad[0])
            what = "t" if field == "time_from_start" else f"{field} of joint {names[j]}"
            at = "" if field == "time_from_start" else f" (t = {float(t[k])!r} s)"
            raise OutputError(
                f"cannot write a joint trajectory: {what} at point {first + k}{at} is "
                f"{float(a[k, j])!r}; every value must be finite")
    return t, joint


def write_joint_trajectory_yaml(handle: TextIO, joint_names, chunks: Iterable) -> int:
    r"""Write a ``trajectory_msgs/msg/JointTrajectory`` as YAML to an open text handle.

    The layout is ``ros2 topic echo``'s (see the module docstring), header stamp 0 and
    frame_id ''. The points are formatted and written :data:`BLOCK_ROWS` at a time, never the
    whole document at once. The caller opens (and atomically replaces) the file: after an error
    the handle holds part of a document.

    Args:
        handle: a text file open for writing (UTF-8 where a joint name is not ASCII).
        joint_names: (n,) the joints, in the column order of the arrays.
        chunks: an iterable of ``(t, q, qd, qdd, tau)``: t (K,) in s, q (K, n) rad, qd (K, n)
            rad/s, qdd (K, n) rad/s^2, tau (K, n) N*m; t >= 0 and increasing over all chunks.

    Returns:
        the number of points written.

    Raises:
        OutputError: no joint names, or a name twice; a chunk of the wrong shape; a value that
            is not finite; a t below 0, beyond the int32 seconds of a Duration, or not
            increasing (a point at the same nanosecond as the one before).
    """
    names = _check_names(joint_names)
    n = len(names)
    handle.write(_HEADER)
    handle.write("joint_names:\n" + "".join(f"- {_yaml_name(x)}\n" for x in names))
    count, last_ns = 0, -1
    for chunk in chunks:
        t, joint = _check_chunk(chunk, n, count, names)
        if t.shape[0] == 0:
            continue
        if t[0] < 0.0 or t[-1] >= _MAX_SEC:
            k = 0 if t[0] < 0.0 else t.shape[0] - 1
            raise OutputError(
                f"cannot write a joint trajectory: t = {float(t[k])!r} s at point {count + k} is "
                f"outside [0, {_MAX_SEC}) s, the range of time_from_start")
        sec, ns = duration_parts(t)
        total = sec * _NS + ns
        steps = np.diff(np.concatenate(([last_ns], total)))
        if np.any(steps <= 0):
            k = int(np.flatnonzero(steps <= 0)[0])
            raise OutputError(
                f"cannot write a joint trajectory: time_from_start does not increase at point "
                f"{count + k} (t = {float(t[k])!r} s, {int(total[k])} ns); the times must "
                f"increase by at least 1 ns")
        last_ns = int(total[-1])
        if count == 0:
            handle.write("points:\n")
        for start in range(0, t.shape[0], BLOCK_ROWS):
            stop = min(start + BLOCK_ROWS, t.shape[0])
            q, qd, qdd, tau = (_float_lines(a[start:stop]) for a in joint)
            handle.write("".join(
                f"- positions: {q[k]}\n  velocities: {qd[k]}\n  accelerations: {qdd[k]}\n"
                f"  effort: {tau[k]}\n  time_from_start:\n    sec: {s}\n    nanosec: {x}\n"
                for k, (s, x) in enumerate(zip(sec[start:stop].tolist(),
                                               ns[start:stop].tolist()))))
        count += t.shape[0]
    if count == 0:
        handle.write("points: []\n")
    return count


def _refuse(where: str, why: str) -> OutputError:
    return OutputError(f"{where} is not a joint trajectory (trajectory_msgs/msg/JointTrajectory "
                       f"YAML): {why}")


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _numbers(values, n: int, where: str, k: int, field: str) -> list:
    if (not isinstance(values, list) or len(values) != n
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)):
        raise _refuse(where, f"points[{k}].{field} must be a list of {n} numbers "
                             f"({UNITS[field]}), one per joint; got {values!r:.80}")
    return values


def read_joint_trajectory_yaml(path: str | Path) -> dict:
    """Read a ``trajectory_msgs/msg/JointTrajectory`` YAML file (as written by
    :func:`write_joint_trajectory_yaml`, or by ``ros2 topic echo`` for one message).

    Every point must give all of positions, velocities, accelerations and effort for every joint.

    Args:
        path: the YAML file.

    Returns:
        ``joint_names`` (list of n str), ``t`` (K,) s, ``sec`` and ``nanosec`` (K,) int64 (the
        exact time_from_start), ``positions`` (K, n) rad, ``velocities`` (K, n) rad/s,
        ``accelerations`` (K, n) rad/s^2, ``effort`` (K, n) N*m.

    Raises:
        OutputError: the file is missing, not a regular file, not YAML, or not a joint
            trajectory (the message says which field is wrong).
    """
    path = Path(path)
    where = str(path) if str(path).isprintable() else repr(str(path))[1:-1]
    try:
        kind = file_kind(os.stat(path))
        if kind is not None:
            raise OutputError(f"cannot read {where}: it is {kind}, not a regular file")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise OutputError(f"cannot read {where}: it is not a regular file")
        with open(fd, encoding="utf-8") as handle:
            # ros2 topic echo ends each message with "---": empty documents are skipped
            documents = [d for d in yaml.load_all(
                handle, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) if d is not None]
    except OSError as exc:
        raise OutputError(f"cannot read {where}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise _refuse(where, "it is not UTF-8 text") from None
    except (ValueError, RecursionError):  # an integer too long to convert; nesting too deep
        raise _refuse(where, "it holds a number too long or nesting too deep to read") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        why = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise _refuse(where, f"not valid YAML{at}: {why}") from None
    if len(documents) != 1:
        raise _refuse(where, f"it holds {len(documents)} YAML documents; give one message")
    document = documents[0]
    if not isinstance(document, dict):
        raise _refuse(where, f"it must be a mapping with joint_names and points; got "
                             f"{type(document).__name__}")
    extra = sorted(str(k) for k in document if k not in ("header", "joint_names", "points"))
    if extra:
        raise _refuse(where, f"unknown key {extra[0]!r}; a JointTrajectory has header, "
                             f"joint_names and points")
    names = document.get("joint_names")
    if not isinstance(names, list) or not names or not all(isinstance(x, str) for x in names):
        raise _refuse(where, f"joint_names must be a non-empty list of strings; got "
                             f"{names!r:.80}")
    n = len(names)
    points = document.get("points")
    if not isinstance(points, list):
        raise _refuse(where, f"points must be a list; got {points!r:.80}")
    columns: dict[str, list[list[float]]] = {field: [] for field in POINT_FIELDS}
    sec, nanosec = [], []
    allowed = set(POINT_FIELDS) | {"time_from_start"}
    for k, point in enumerate(points):
        if not isinstance(point, dict) or set(point) != allowed:
            got = sorted(map(str, point)) if isinstance(point, dict) else type(point).__name__
            raise _refuse(where, f"points[{k}] must have exactly positions, velocities, "
                                 f"accelerations, effort and time_from_start; got {got}")
        for field in POINT_FIELDS:
            columns[field].append(_numbers(point[field], n, where, k, field))
        stamp = point["time_from_start"]
        if (not isinstance(stamp, dict) or set(stamp) != {"sec", "nanosec"}
                or not _is_int(stamp["sec"]) or not _is_int(stamp["nanosec"])
                or not 0 <= stamp["nanosec"] < _NS
                or not -_MAX_SEC - 1 <= stamp["sec"] <= _MAX_SEC):
            raise _refuse(where, f"points[{k}].time_from_start must be {{sec: int32, nanosec: "
                                 f"0 .. 999999999}}; got {stamp!r:.80}")
        sec.append(stamp["sec"])
        nanosec.append(stamp["nanosec"])
    out: dict[str, Any] = {"joint_names": list(names)}
    out["sec"] = np.array(sec, dtype=np.int64)
    out["nanosec"] = np.array(nanosec, dtype=np.int64)
    # the integer count of ns is exact in a double up to 2^53 ns (104 days); one division
    # rounds it to the double nearest the exact time
    out["t"] = (out["sec"] * _NS + out["nanosec"]).astype(float) / 1e9
    for field in POINT_FIELDS:
        out[field] = np.array(columns[field], dtype=float).reshape(len(points), n)
    return out


def joint_trajectory_message(data: dict, typestore=None):
    """A rosbags ``trajectory_msgs/msg/JointTrajectory`` message from
    :func:`read_joint_trajectory_yaml`'s dictionary (or one of the same keys).

    Args:
        data: ``joint_names``, ``positions``, ``velocities``, ``accelerations``, ``effort``
            ((K, n) arrays in rad, rad/s, rad/s^2, N*m), and ``sec``/``nanosec`` (K,) or ``t``
            (K,) in s.
        typestore: a rosbags type store (``rosbags.typesys.get_typestore(Stores.ROS2_HUMBLE)``);
            default the latest ROS 2 store of the installed rosbags.

    Returns:
        the message object; ``typestore.serialize_cdr(msg, msg.__msgtype__)`` serializes it.

    Raises:
        RedundantTocError: rosbags is not installed (with the install line).
        OutputError: ``data`` lacks a key or has arrays of the wrong shape.
    """
    if typestore is None:
        try:
            from rosbags.typesys import Stores, get_typestore
        except ImportError:
            raise RedundantTocError(
                "building a ROS message needs the rosbags package; install it with: "
                "pip install rosbags") from None
        typestore = get_typestore(Stores.LATEST)
    try:
        names = [str(x) for x in data["joint_names"]]
        fields = {f: np.asarray(data[f], dtype=np.float64) for f in POINT_FIELDS}
        if "sec" in data and "nanosec" in data:
            sec, nanosec = np.asarray(data["sec"]), np.asarray(data["nanosec"])
        else:
            sec, nanosec = duration_parts(data["t"])
    except KeyError as exc:
        raise OutputError(f"cannot build a JointTrajectory message: no {exc.args[0]!r} in the "
                          f"data") from None
    k = sec.shape[0]
    if any(a.shape != (k, len(names)) for a in fields.values()) or nanosec.shape != (k,):
        raise OutputError(
            f"cannot build a JointTrajectory message: positions, velocities, accelerations and "
            f"effort must be ({k}, {len(names)}) arrays for {k} times and {len(names)} joints")
    types = typestore.types
    Time, Duration = types["builtin_interfaces/msg/Time"], types["builtin_interfaces/msg/Duration"]
    Header = types["std_msgs/msg/Header"]
    Point, Trajectory = types["trajectory_msgs/msg/JointTrajectoryPoint"], types[MSGTYPE]
    points = [
        Point(positions=fields["positions"][i].copy(), velocities=fields["velocities"][i].copy(),
              accelerations=fields["accelerations"][i].copy(), effort=fields["effort"][i].copy(),
              time_from_start=Duration(sec=int(sec[i]), nanosec=int(nanosec[i])))
        for i in range(k)
    ]
    return Trajectory(header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
                      joint_names=names, points=points)
