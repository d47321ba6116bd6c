r"""The [path] table (and [initial]): a line, an arc, a waypoints path, a chain of them
(``kind = "segments"``) or joint waypoints, the orientation of a pose task, and the path speeds at
the two ends.

A ``kind = "joint_waypoints"`` path is a joint path given directly: it starts at its first
waypoint (which [initial] may only repeat), and :func:`~redundant_toc.problem.joint_path_from_spec`
builds it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from ...constants import MIN_PATH_LENGTH_M
from ...errors import ProblemFileError
from ...problem import JOINT_WAYPOINTS, SEGMENTS, PathSpec, joint_path_from_spec
from .checks import _choice, _number, _show, _suggest, _table, _vector

PATH_KINDS = ("line", "arc", "waypoints", JOINT_WAYPOINTS, SEGMENTS)
#: a chain has at most this many [[path.segments]] tables
MAX_SEGMENTS = 50
#: the [path] keys of a task path (line, arc), refused for a joint_waypoints path
_TASK_PATH_KEYS = ("start", "direction", "length", "center", "angle")
#: the [path] keys of each task-path kind (besides start and the orientation keys)
_KIND_KEYS = {
    "line": ("direction", "length"),
    "arc": ("center", "angle", "axis"),
    "waypoints": ("points", "blend_radius", "blend"),
}
#: what each kind takes, for messages
_KIND_TAKES = {
    "line": "a line takes direction and length",
    "arc": "an arc takes center and angle",
    "waypoints": "a waypoints path takes points and blend_radius",
}
#: the [path] keys of a pose task's orientation
_ORIENTATION_KEYS = ("orientation", "rotation")
ORIENTATIONS = ("fixed", "slerp")
#: the [path] keys of a joint_waypoints path, refused for a line or an arc
_JOINT_PATH_KEYS = ("waypoints", "parameter")
BLENDS = ("circular", "clothoid")
#: an arc turns at most once around its centre, rad
MAX_ARC_ANGLE_RAD = 2.0 * math.pi

SCHEMA = {
    "path": {"kind": str, "start": list, "direction": list, "length": float, "center": list,
             "angle": float, "axis": list, "points": list, "blend_radius": float, "blend": str,
             "orientation": str, "rotation": list, "waypoints": list, "parameter": list,
             "start_speed": float, "end_speed": float, "segments": list, "stop_between": bool},
    "initial": {"joint_angles": list},
}


def path_fields(data: dict, where: str, dim: int, pose: bool) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [path] and [initial]: the path
    (``dim`` position axes; a pose task's orientation with ``pose``) and q0, rad."""
    ptab = _table(SCHEMA, data, "path", where, required=True)
    if "kind" not in ptab:
        raise ProblemFileError(f"{where}: missing key path.kind ({' or '.join(PATH_KINDS)})")
    kind = _choice(ptab["kind"], where, "path.kind", PATH_KINDS)
    if kind == JOINT_WAYPOINTS:
        path = _joint_waypoints(ptab, data, where)
        assert path.waypoints is not None  # a joint-waypoint path has them
        q0 = _waypoint_start(data, where, path.waypoints[0])
    else:
        path = (_segments(ptab, where, dim, pose) if kind == SEGMENTS else
                _task_path(ptab, where, kind, dim, pose))
        itab = _table(SCHEMA, data, "initial", where, required=True)
        if "joint_angles" not in itab:
            raise ProblemFileError(f"{where}: missing key initial.joint_angles (rad)")
        q0 = _vector(itab["joint_angles"], where, "initial.joint_angles")
    return {"path": _boundary_speeds(path, ptab, where), "joint_angles": q0}


#: who takes a task-path key, for messages
_KEY_OWNER = {"direction": "lines", "length": "lines", "center": "arcs", "angle": "arcs",
              "axis": "arcs", "points": "waypoints paths", "blend_radius": "waypoints paths",
              "blend": "waypoints paths"}


#: keys of one [[path.segments]] table
_SEGMENT_KEYS = ("kind",) + tuple(k for kind in ("line", "arc", "waypoints")
                                  for k in _KIND_KEYS[kind])
#: keys of a [path] table of kind "segments"
_CHAIN_KEYS = ("kind", "start", "segments", "stop_between", "start_speed", "end_speed")


def _segments(ptab: dict, where: str, dim: int, pose: bool) -> PathSpec:
    """Check a kind = "segments" [path] table and its [[path.segments]] tables.

    Raises:
        ProblemFileError: a key of a single path on the chain's table, no or too many segments,
            a segment that is not a table, an unknown or misplaced key in one, a segment of a
            kind that cannot be chained (joint waypoints), a pose task.
    """
    for key in ptab:
        if key not in _CHAIN_KEYS:
            raise ProblemFileError(
                f"{where}: path.{key} belongs in a [[path.segments]] table (kind = \"segments\" "
                f"takes start, stop_between, start_speed, end_speed and the segments)")
    if pose:
        raise ProblemFileError(
            f"{where}: path.kind = \"segments\" chains position paths; a pose task (robot.task "
            f"= \"pose\") cannot be chained yet: give one pose path")
    raw = ptab.get("segments")
    if not isinstance(raw, list) or not raw or not all(isinstance(t, dict) for t in raw):
        raise ProblemFileError(
            f"{where}: path.kind = \"segments\" needs the segments as [[path.segments]] tables "
            f"(one per line, arc or waypoints path, each with its kind); got {_show(raw)}")
    if len(raw) > MAX_SEGMENTS:
        raise ProblemFileError(
            f"{where}: {len(raw)} [[path.segments]] tables, more than the {MAX_SEGMENTS} a chain "
            f"may have")
    stop = ptab.get("stop_between", False)
    if not isinstance(stop, bool):
        raise ProblemFileError(f"{where}: path.stop_between must be true or false; got "
                               f"{_show(stop)}")
    specs = []
    for k, table in enumerate(raw, 1):
        at = f"{where}: [[path.segments]] {k}"
        for key in table:
            if key == "start":
                raise ProblemFileError(
                    f"{at}: a segment starts where the previous one ends (the first at fk(q0) or "
                    f"path.start): remove start")
            if key not in _SEGMENT_KEYS:
                raise ProblemFileError(f"{at}: unknown key {_show(key)}"
                                       f"{_suggest(key, _SEGMENT_KEYS)}")
        if "kind" not in table:
            raise ProblemFileError(f"{at}: missing key kind (line, arc or waypoints)")
        seg_kind = _choice(table["kind"], at, "kind", ("line", "arc", "waypoints"))
        specs.append(_task_path(table, at, seg_kind, dim))
    start = _vector(ptab["start"], where, "path.start", dim) if "start" in ptab else None
    return PathSpec(SEGMENTS, start, segments=tuple(specs), stop_between=stop)


def _boundary_speeds(path: PathSpec, ptab: dict, where: str) -> PathSpec:
    """path.start_speed and path.end_speed (>= 0) on ``path``."""
    speeds: dict[str, Any] = {}  # (Any: replace's ** would be matched to every field)
    for key in ("start_speed", "end_speed"):
        if key in ptab:
            value = _number(ptab[key], where, f"path.{key}")
            if value < 0.0:
                raise ProblemFileError(
                    f"{where}: path.{key} is a path speed sd and must be >= 0 (0: at rest); got "
                    f"{_show(ptab[key])}")
            speeds[key] = value
    return replace(path, **speeds) if speeds else path


def _task_path(ptab: dict, where: str, kind: str, dim: int, pose: bool = False) -> PathSpec:
    """Check the [path] table of a line, an arc or a waypoints path (``dim`` position axes; a
    pose task's orientation keys with ``pose``).

    Raises:
        ProblemFileError: a key is missing, belongs to another kind, or is out of range.
    """
    takes = _KIND_TAKES[kind]
    for key in _JOINT_PATH_KEYS:
        if key in ptab:
            raise ProblemFileError(f"{where}: path.{key} is for kind = \"{JOINT_WAYPOINTS}\"; {takes}")
    for key in ptab:
        if key in _KEY_OWNER and key not in _KIND_KEYS[kind]:
            raise ProblemFileError(f"{where}: path.{key} is for {_KEY_OWNER[key]}; {takes}")
    start = _vector(ptab["start"], where, "path.start", dim) if "start" in ptab else None
    orientation, rotation = _orientation(ptab, where, pose)
    if kind == "line":
        for key in ("direction", "length"):
            if key not in ptab:
                raise ProblemFileError(f"{where}: a line needs path.{key}")
        direction = _vector(ptab["direction"], where, "path.direction", dim)
        norm = math.sqrt(sum(x * x for x in direction))
        if abs(norm - 1.0) > 1e-6:
            raise ProblemFileError(
                f"{where}: path.direction must be a unit vector; its length is {norm:.6g}"
            )
        length = _number(ptab["length"], where, "path.length", positive=True)
        if length < MIN_PATH_LENGTH_M:
            raise ProblemFileError(
                f"{where}: path.length must be at least {MIN_PATH_LENGTH_M:g} m; got "
                f"{_show(length)}"
            )
        return PathSpec("line", start, direction, length, orientation=orientation,
                        rotation=rotation)
    if kind == "waypoints":
        return _waypoints(ptab, where, dim, start, orientation, rotation)
    if dim not in (2, 3):
        raise ProblemFileError(
            f"{where}: an arc needs a planar task (robot.task_axes of 2) or a spatial one (3 "
            f"axes: robot.task = \"position\" or \"pose\")"
        )
    for key in ("center", "angle"):
        if key not in ptab:
            raise ProblemFileError(f"{where}: an arc needs path.{key}")
    axis = None
    if dim == 2 and "axis" in ptab:
        raise ProblemFileError(
            f"{where}: path.axis is for arcs in space; a planar arc turns about the plane's "
            f"normal (the sign of path.angle gives the sense): remove path.axis"
        )
    if dim == 3:
        if "axis" not in ptab:
            raise ProblemFileError(
                f"{where}: an arc in space needs path.axis (3 numbers: the arc turns about the "
                f"line through path.center along it, right-handed for a positive angle)"
            )
        axis = _vector(ptab["axis"], where, "path.axis", 3)
        if not any(axis):
            raise ProblemFileError(f"{where}: path.axis must be a non-zero vector; got [0, 0, 0]")
    center = _vector(ptab["center"], where, "path.center", dim)
    angle = _number(ptab["angle"], where, "path.angle")
    if angle == 0.0 or abs(angle) > MAX_ARC_ANGLE_RAD:
        raise ProblemFileError(
            f"{where}: path.angle must be non-zero and at most 2 pi = "
            f"{MAX_ARC_ANGLE_RAD:.6g} rad in magnitude (one turn; the sign gives the sense); "
            f"got {_show(angle)}"
        )
    return PathSpec("arc", start, center=center, angle=angle, axis=axis,
                    orientation=orientation, rotation=rotation)


def _waypoints(ptab: dict, where: str, dim: int, start, orientation, rotation) -> PathSpec:
    """Check a kind = "waypoints" [path] table (Cartesian points, blend radius)."""
    if "points" not in ptab:
        raise ProblemFileError(
            f"{where}: a waypoints path needs path.points (m, one row of {dim} numbers per "
            f"waypoint after the start fk(initial.joint_angles))"
        )
    raw = ptab["points"]
    if not isinstance(raw, list) or not raw or not all(isinstance(row, list) for row in raw):
        raise ProblemFileError(
            f"{where}: path.points must be a non-empty list of points, each a list of {dim} "
            f"numbers (m), e.g. [[0.4, 0.2, 0.5], [0.4, -0.2, 0.5]]; got {_show(raw)}"
        )
    points = tuple(_vector(row, where, f"path.points[{k}]", dim) for k, row in enumerate(raw))
    radius = None
    if "blend_radius" in ptab:
        radius = _number(ptab["blend_radius"], where, "path.blend_radius (m)", positive=True)
    elif len(points) > 1:
        raise ProblemFileError(
            f"{where}: a waypoints path through {len(points)} points needs path.blend_radius "
            f"(m): each corner is rounded by a circular arc of that radius"
        )
    blend = _choice(ptab.get("blend", "circular"), where, "path.blend", BLENDS)
    return PathSpec("waypoints", start, points=points, blend_radius=radius, blend=blend,
                    orientation=orientation, rotation=rotation)


def _orientation(ptab: dict, where: str, pose: bool):
    """path.orientation and path.rotation of a pose task (refused for a position task).

    Returns:
        (orientation, rotation): ("fixed" or "slerp", the rotation vector or None) for a pose
        task; (None, None) for a position task.
    """
    if not pose:
        for key in _ORIENTATION_KEYS:
            if key in ptab:
                raise ProblemFileError(
                    f"{where}: path.{key} is for a pose task (robot.task = \"pose\"); this task "
                    f"is a position: remove path.{key} or set robot.task = \"pose\""
                )
        return None, None
    orientation = _choice(ptab.get("orientation", "fixed"), where, "path.orientation",
                          ORIENTATIONS)
    if orientation == "fixed":
        if "rotation" in ptab:
            raise ProblemFileError(
                f"{where}: path.rotation is for orientation = \"slerp\"; a fixed orientation "
                f"holds the tip's orientation at q0: remove path.rotation"
            )
        return orientation, None
    if "rotation" not in ptab:
        raise ProblemFileError(
            f"{where}: orientation = \"slerp\" needs path.rotation (3 numbers, rad: the "
            f"rotation vector in world axes from the start orientation to the end one)"
        )
    rotation = _vector(ptab["rotation"], where, "path.rotation", 3)
    angle = math.sqrt(sum(x * x for x in rotation))
    if angle > math.pi:
        raise ProblemFileError(
            f"{where}: path.rotation turns by {angle:.6g} rad, more than pi (slerp takes the "
            f"shorter way round); give a rotation vector of at most pi rad"
        )
    return orientation, rotation


def _joint_waypoints(ptab: dict, data: dict, where: str) -> PathSpec:
    """Check a kind = "joint_waypoints" [path] table (and that no table asks for a resolution).

    Raises:
        ProblemFileError: a task-path key, [redundancy] or [[obstacles]] is given; the waypoints
            are missing, fewer than 2, ragged, non-finite or out of range; the parameter has the
            wrong length or is not strictly increasing; or the spline through them is refused.
    """
    for key in _TASK_PATH_KEYS + ("axis", "points", "blend_radius", "blend") + _ORIENTATION_KEYS:
        if key in ptab:
            owner = ("lines and arcs" if key in _TASK_PATH_KEYS else
                     "task paths" if key in _ORIENTATION_KEYS else _KEY_OWNER[key])
            raise ProblemFileError(
                f"{where}: path.{key} is for {owner}; a joint_waypoints path takes "
                f"waypoints (and optionally parameter) and starts at its first waypoint: remove "
                f"path.{key}"
            )
    for key, table, tables in (
        ("redundancy", "[redundancy]", "[redundancy]"),
        ("obstacles", "[[obstacles]]", "the [[obstacles]] tables"),
    ):
        if key in data:
            raise ProblemFileError(
                f"{where}: {table}: joint_waypoints paths are joint paths already: no redundancy "
                f"resolution or obstacle avoidance applies; remove {tables}"
            )
    if "waypoints" not in ptab:
        raise ProblemFileError(
            f"{where}: a joint_waypoints path needs path.waypoints (rad, one row per waypoint)"
        )
    raw = ptab["waypoints"]
    if not isinstance(raw, list) or not all(isinstance(row, list) for row in raw):
        raise ProblemFileError(
            f"{where}: path.waypoints must be a list of waypoints, each a list of joint angles "
            f"(rad), e.g. [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]; got {_show(raw)}"
        )
    if len(raw) < 2:
        raise ProblemFileError(
            f"{where}: path.waypoints must have at least 2 waypoints (rows); got {len(raw)}"
        )
    waypoints = tuple(_vector(row, where, f"path.waypoints[{k}]") for k, row in enumerate(raw))
    for k, row in enumerate(waypoints):
        if len(row) != len(waypoints[0]):
            raise ProblemFileError(
                f"{where}: path.waypoints[{k}] has {len(row)} joint angles but "
                f"path.waypoints[0] has {len(waypoints[0])}; give every waypoint the same joints"
            )
    parameter = None
    if "parameter" in ptab:
        parameter = _vector(ptab["parameter"], where, "path.parameter", len(waypoints))
        for k in range(1, len(parameter)):
            if not parameter[k] > parameter[k - 1]:
                raise ProblemFileError(
                    f"{where}: path.parameter must be strictly increasing; path.parameter[{k}] "
                    f"= {_show(parameter[k])} is not above path.parameter[{k - 1}] = "
                    f"{_show(parameter[k - 1])}"
                )
    spec = PathSpec(JOINT_WAYPOINTS, waypoints=waypoints, parameter=parameter)
    joint_path_from_spec(spec, where)  # the spline's own refusals (zero-length segments, ...)
    return spec


def _waypoint_start(data: dict, where: str, first: tuple[float, ...]) -> tuple[float, ...]:
    """q0 of a joint_waypoints path: its first waypoint, which [initial] may only repeat.

    Raises:
        ProblemFileError: initial.joint_angles is given and differs from the first waypoint.
    """
    itab = _table(SCHEMA, data, "initial", where, required=False)
    if "joint_angles" in itab:
        q0 = _vector(itab["joint_angles"], where, "initial.joint_angles")
        if q0 != first:
            raise ProblemFileError(
                f"{where}: initial.joint_angles {_show(list(q0))} rad differs from the first "
                f"waypoint path.waypoints[0] = {_show(list(first))} rad; a joint_waypoints path "
                f"starts at its first waypoint: remove [initial] or make it equal"
            )
    return first
