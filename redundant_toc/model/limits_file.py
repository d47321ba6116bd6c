r"""Joint-limits files: MoveIt's ``joint_limits.yaml``, read and checked before any work.

The format is MoveIt's (and ros2_control's ``joint_limits``), one table per joint::

    default_velocity_scaling_factor: 0.1        # optional, in (0, 1]
    default_acceleration_scaling_factor: 0.1    # optional, in (0, 1]
    joint_limits:
      panda_joint1:
        has_position_limits: true               # min_position, max_position in rad
        min_position: -2.8973
        max_position: 2.8973
        has_velocity_limits: true               # max_velocity in rad/s
        max_velocity: 2.175
        has_acceleration_limits: true           # max_acceleration in rad/s^2
        max_acceleration: 3.75
        has_jerk_limits: true                   # max_jerk in rad/s^3
        max_jerk: 7500.0
        has_effort_limits: true                 # max_effort in N*m (ros2_control's names)
        max_effort: 87.0
        has_effort_rate_limits: true            # max_effort_rate in N*m/s (this package's)
        max_effort_rate: 1000.0

Every ``has_*`` flag and every value is optional:

- ``has_X: true`` applies the limit and needs its value(s) (``has_position_limits: true`` needs
  both ``min_position`` and ``max_position``);
- ``has_X: false`` means the limit is not applied: a value given beside it is ignored, unchecked
  (MoveIt's own files write ``has_acceleration_limits: false`` with ``max_acceleration: 0``);
- a value without its flag is applied (MoveIt's files always give both; this reader is lenient).

``has_effort_rate_limits`` / ``max_effort_rate`` are this package's extension: a torque-rate limit,
which libfranka has and MoveIt has not. ``has_deceleration_limits`` / ``max_deceleration``
(ros2_control's) are accepted and ignored while the flag is false or absent; with the flag true
the file is refused (``max_acceleration`` bounds deceleration too). A top-level
``cartesian_limits`` table (MoveIt's, for its Pilz planner) is accepted and ignored. Any other key
is refused, with a "did you mean".

The two scaling factors are MoveIt's per-request planning defaults, not robot limits:
:func:`read_joint_limits` reads them, and
:func:`redundant_toc.constraints.limit_set.load_joint_limits` applies them only when asked.

Plain scalars are read with YAML 1.2's number rule as well as PyYAML's YAML 1.1 one, so that
``3e2`` (a number to MoveIt's yaml-cpp, a string to YAML 1.1) is the number 300; a quoted ``'3e2'``
stays text and is refused.

Units: rad, rad/s, rad/s^2, rad/s^3, N*m, N*m/s (m, m/s, ... for a prismatic joint).
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..errors import LimitsFileError
from ..input_file import read_file_bytes
from ..resources import resolve_limits

#: the largest joint-limits file read, bytes (a real one is a few KiB)
MAX_BYTES = 1 << 20

#: top-level keys; ``cartesian_limits`` is accepted and ignored
TOP_KEYS = ("joint_limits", "default_velocity_scaling_factor",
            "default_acceleration_scaling_factor", "cartesian_limits")

#: per-joint limits: flag -> (value keys, unit); positions may be any finite number, the rest
#: must be positive
LIMITS = {
    "has_position_limits": (("min_position", "max_position"), "rad"),
    "has_velocity_limits": (("max_velocity",), "rad/s"),
    "has_acceleration_limits": (("max_acceleration",), "rad/s^2"),
    "has_jerk_limits": (("max_jerk",), "rad/s^3"),
    "has_effort_limits": (("max_effort",), "N*m"),
    "has_effort_rate_limits": (("max_effort_rate",), "N*m/s"),
}

#: ros2_control's deceleration limit: ignored unless its flag is true, then refused
DECELERATION = ("has_deceleration_limits", "max_deceleration")

JOINT_KEYS = tuple(key for flag, (values, _) in LIMITS.items() for key in (flag, *values)) \
    + DECELERATION

_POSITION_KEYS = ("min_position", "max_position")


@dataclass(frozen=True)
class JointLimitValues:
    """The limits a file gives one joint; None where it gives none or its ``has_*`` is false.

    Attributes:
        min_position, max_position: position range, rad (m for a prismatic joint).
        max_velocity: |qd| bound, rad/s.
        max_acceleration: |qdd| bound, rad/s^2.
        max_jerk: |qddd| bound, rad/s^3.
        max_effort: |tau| bound, N*m.
        max_effort_rate: |d tau/dt| bound, N*m/s.
    """

    min_position: float | None = None
    max_position: float | None = None
    max_velocity: float | None = None
    max_acceleration: float | None = None
    max_jerk: float | None = None
    max_effort: float | None = None
    max_effort_rate: float | None = None


@dataclass(frozen=True)
class JointLimitsTable:
    """A joint-limits file as read.

    Attributes:
        source: the file.
        joints: the limits of each joint the file names, in file order.
        velocity_scaling: ``default_velocity_scaling_factor``, in (0, 1], or None.
        acceleration_scaling: ``default_acceleration_scaling_factor``, in (0, 1], or None.
    """

    source: Path
    joints: dict[str, JointLimitValues]
    velocity_scaling: float | None = None
    acceleration_scaling: float | None = None


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads YAML 1.2 exponent numbers (``3e2``, ``1E-5``) and
    refuses a key given twice in one mapping (PyYAML would keep the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_object(key_node)
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"the key {key!r} is given twice in one mapping",
                        key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _name(path) -> str:
    """A path for a one-line message (control characters escaped)."""
    text = str(path)
    return text if text.isprintable() else repr(text)[1:-1]


def _show(value) -> str:
    """A value for a one-line message, cut if long."""
    if value is None:
        return "nothing"
    if isinstance(value, dict):
        return f"a mapping of {len(value)} key{'s' if len(value) != 1 else ''}"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    if isinstance(value, int) and value.bit_length() > 256:
        return f"an integer of {len(str(value)) if value.bit_length() < 4000 else 'many'} digits"
    text = repr(value)
    if len(text) > 60:
        text = text[:60] + "..."
    if isinstance(value, str):
        return "the string " + text
    return text


def _suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}?" if close else f"allowed: {', '.join(choices)}"


def _yaml_error(where: str, exc: yaml.YAMLError) -> LimitsFileError:
    mark = getattr(exc, "problem_mark", None)
    at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    why = str(getattr(exc, "problem", None) or exc)
    context, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
    if context:
        why += f" ({context}" + (f" at line {cmark.line + 1}" if cmark is not None else "") + ")"
    why = " ".join(why.split())
    return LimitsFileError(f"{where}: not valid YAML{at}: {why}; fix the file's syntax")


def _number(value, where: str, key: str, joint: str | None, unit: str,
            positive: bool) -> float:
    """``value`` as a finite float (positive if asked), or the error naming ``key``."""
    want = "a positive number" if positive else "a finite number"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LimitsFileError(f"{where}: {key} must be {want} ({unit}); got {_show(value)}",
                              joint=joint, key=key.rsplit(".", 1)[-1])
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range
        x = math.inf
    if not math.isfinite(x) or (positive and x <= 0.0):
        raise LimitsFileError(f"{where}: {key} must be {want} ({unit}); got {_show(value)}",
                              joint=joint, key=key.rsplit(".", 1)[-1])
    return x


def _flag(entry: dict, flag: str, where: str, joint: str) -> bool | None:
    value = entry.get(flag)
    if value is not None and not isinstance(value, bool):
        raise LimitsFileError(
            f"{where}: joint_limits.{_name(joint)}.{flag} must be true or false; got "
            f"{_show(value)}",
            joint=joint, key=flag)
    if value is None and flag in entry:
        raise LimitsFileError(
            f"{where}: joint_limits.{_name(joint)}.{flag} has no value; write true or false",
            joint=joint, key=flag)
    return value


def _joint(entry, where: str, joint: str) -> JointLimitValues:
    name, joint = _name(joint), joint  # the name as shown in messages, and as given
    if not isinstance(entry, dict):
        raise LimitsFileError(
            f"{where}: joint_limits.{name} must be a mapping of limits (has_velocity_limits, "
            f"max_velocity, ...); got {_show(entry)}", joint=joint)
    for key in entry:
        if key not in JOINT_KEYS:
            shown = key if isinstance(key, str) else repr(key)
            raise LimitsFileError(
                f"{where}: unknown key joint_limits.{name}.{_name(shown)}; "
                f"{_suggest(str(key), JOINT_KEYS)}", joint=joint, key=str(key))
    if _flag(entry, DECELERATION[0], where, joint):
        raise LimitsFileError(
            f"{where}: joint_limits.{name}.has_deceleration_limits is true, but "
            f"max_deceleration is not supported; give max_acceleration (it bounds deceleration "
            f"too) and set has_deceleration_limits: false", joint=joint, key=DECELERATION[0])
    values: dict[str, float] = {}
    for flag, (keys, unit) in LIMITS.items():
        on = _flag(entry, flag, where, joint)
        if on is False:
            continue  # not applied; a value beside it is ignored (MoveIt writes 0 there)
        missing = [k for k in keys if k not in entry]
        if on and missing:
            raise LimitsFileError(
                f"{where}: joint_limits.{name}.{flag} is true but {' and '.join(missing)} "
                f"{'is' if len(missing) == 1 else 'are'} not given; give "
                f"{' and '.join(missing)} ({unit}) or set {flag}: false",
                joint=joint, key=missing[0])
        for k in keys:
            if k not in entry:
                continue
            if entry[k] is None:
                raise LimitsFileError(
                    f"{where}: joint_limits.{name}.{k} has no value; give a number ({unit}) or "
                    f"remove the line", joint=joint, key=k)
            values[k] = _number(entry[k], where, f"joint_limits.{name}.{k}", joint, unit,
                                positive=k not in _POSITION_KEYS)
    lo, hi = values.get("min_position"), values.get("max_position")
    if lo is not None and hi is not None and not lo < hi:
        raise LimitsFileError(
            f"{where}: joint_limits.{name}.min_position ({lo!r} rad) must be below "
            f"max_position ({hi!r} rad); swap or correct them", joint=joint, key="min_position")
    return JointLimitValues(**values)


def _scaling(document: dict, key: str, where: str) -> float | None:
    if document.get(key) is None:
        if key in document:
            raise LimitsFileError(f"{where}: {key} has no value; give a number in (0, 1] or "
                                  f"remove the line", key=key)
        return None
    x = _number(document[key], where, key, None, "a fraction in (0, 1]", positive=True)
    if x > 1.0:
        raise LimitsFileError(f"{where}: {key} must be in (0, 1]; got {document[key]!r}",
                              key=key)
    return x


def parse_joint_limits(text: str, source: str | Path) -> JointLimitsTable:
    """A joint-limits file's text, checked (see the module docstring).

    Args:
        text: the YAML text.
        source: the file it came from, for messages and :attr:`JointLimitsTable.source`.

    Raises:
        LimitsFileError: as :func:`read_joint_limits`.
    """
    where = _name(source)
    try:
        document = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise _yaml_error(where, exc) from None
    except RecursionError:  # deeply nested flow collections
        raise LimitsFileError(f"{where}: the YAML is nested too deeply; is this a "
                              f"joint_limits.yaml?") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise LimitsFileError(f"{where}: a number in the file is too long to read "
                              f"({' '.join(str(exc).split(';')[0].split())}); shorten it") from None
    if document is None:
        raise LimitsFileError(f"{where}: the joint-limits file is empty; give a joint_limits "
                              f"mapping of joint names to their limits")
    if not isinstance(document, dict):
        raise LimitsFileError(f"{where}: a joint-limits file must be a YAML mapping with "
                              f"joint_limits; got {_show(document)}")
    for key in document:
        if key not in TOP_KEYS:
            shown = _name(key if isinstance(key, str) else repr(key))
            raise LimitsFileError(f"{where}: unknown top-level key {shown}; "
                                  f"{_suggest(str(key), TOP_KEYS)}", key=str(key))
    table = document.get("joint_limits")
    if not isinstance(table, dict) or not table:
        got = "no joint_limits" if "joint_limits" not in document else _show(table)
        raise LimitsFileError(
            f"{where}: joint_limits must be a mapping of joint names to their limits; got {got}",
            key="joint_limits")
    joints = {}
    for joint, entry in table.items():
        if not isinstance(joint, str):
            raise LimitsFileError(f"{where}: joint_limits has the key {joint!r}, which is not a "
                                  f"joint name; quote it or correct it", joint=str(joint))
        joints[joint] = _joint(entry, where, joint)
    return JointLimitsTable(
        source=Path(source),
        joints=joints,
        velocity_scaling=_scaling(document, "default_velocity_scaling_factor", where),
        acceleration_scaling=_scaling(document, "default_acceleration_scaling_factor", where),
    )


def read_joint_limits(path: str | Path) -> JointLimitsTable:
    """Read and check a joint-limits file (MoveIt's ``joint_limits.yaml``).

    The file is read once, whole, after ``os.stat`` says it is a regular file of at most
    :data:`MAX_BYTES` bytes (a FIFO or a device is never opened for reading).

    Args:
        path: the YAML file, or the name of a shipped one (``"franka_panda"``: libfranka's
            documented Panda limits; ``"panda_moveit"``: a MoveIt-style file).

    Returns:
        its limits, joints in file order.

    Raises:
        LimitsFileError: in one line with the file, the joint and key where they apply (also
            in its ``joint`` and ``key`` attributes), what is wrong and what to change: the file
            is missing, unreadable, not a regular file, larger than :data:`MAX_BYTES`, not
            UTF-8, not YAML, not a mapping, or has no ``joint_limits`` mapping; a key is
            unknown; a joint's entry is not a mapping; a ``has_*`` is not a boolean, or true
            without its value; a limit is not a finite number (booleans are not numbers), not
            positive (positions: min_position not below max_position);
            ``has_deceleration_limits`` is true; a scaling factor is not in (0, 1].
    """
    path = resolve_limits(path)
    where = _name(path)
    data = read_file_bytes(path, "joint-limits file", MAX_BYTES, LimitsFileError)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise LimitsFileError(
            f"{where}: the joint-limits file is not UTF-8 text (byte {exc.start}, line {line}: "
            f"{data[exc.start:exc.start + 1]!r}); save it as UTF-8") from None
    return parse_joint_limits(text, path)
