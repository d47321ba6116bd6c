r"""Problem files: a TOML description of one time-optimal motion, read and checked here.

Every key, its unit and its default is listed in the README ("Problem files"). Checking happens
before any computation: unknown keys (with a "did you mean" hint), missing keys, wrong types or
lengths, non-finite numbers, numbers beyond +/-:data:`MAX_MAGNITUDE`, non-positive lengths,
limits and gains, unknown kinds and out-of-range sizes are refused with a
:class:`ProblemFileError` that names the file and the key. Checks that need the robot (the number
of joint angles and torque limits, the joint ranges, a stated start the arm cannot reach) happen
in :func:`redundant_toc.pipeline.build`. docs/errors.md lists every refusal.

A ``kind = "joint_waypoints"`` path is a joint path given directly (the spline of
:class:`~redundant_toc.paths.joint.WaypointJointPath` through ``path.waypoints``): it starts at its
first waypoint, so it needs no [initial], and it takes no task-path keys, no [redundancy] and no
[[obstacles]]. :func:`joint_path_from_spec` builds it.
"""

from __future__ import annotations

import difflib
import math
import os
import stat
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ..constants import GRID_POINTS_RANGE
from ..errors import ObstacleSpecError, PathGeometryError, ProblemFileError
from ..problem import PathSpec, Problem
from ..resources import examples_dir, resolve_limits
from ..search.settings import search_from_table

if TYPE_CHECKING:  # imported where used: they load scipy, which a refused file never needs
    from ..obstacles.obstacle import Obstacle
    from ..paths.joint import WaypointJointPath

#: the path kind that is a joint path already (no task path, no redundancy resolution)
JOINT_WAYPOINTS = "joint_waypoints"
SEGMENTS = "segments"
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
#: robot.task values besides axis letters
TASKS = ("position", "pose")
#: the [path] keys of a joint_waypoints path, refused for a line or an arc
_JOINT_PATH_KEYS = ("waypoints", "parameter")
LIMIT_KINDS = ("constant", "velocity_dependent")
SOLVERS = ("bobrow", "slp", "toppra")
BLENDS = ("circular", "clothoid")
#: the tables of third- and second-order limits beyond torque and velocity: (key, unit)
RATE_LIMIT_TABLES = (("acceleration_limits", "rad/s^2"), ("jerk_limits", "rad/s^3"),
                     ("torque_rate_limits", "N*m/s"))
RESOLUTIONS = ("pseudoinverse", "inverse_function", "null_space", "null_space_spline")
ACCELERATION_FORMS = ("consistent", "minimum_norm")
#: every number of a problem file must be within +/- this (in its key's SI unit): nothing beyond
#: it is physical, and its squares would overflow
MAX_MAGNITUDE = 1e9
#: shortest task path accepted, m (far below any arm's repeatability; the solver is exact to 1e-9 m)
MIN_PATH_LENGTH_M = 1e-6
#: an arc turns at most once around its centre, rad
MAX_ARC_ANGLE_RAD = 2.0 * math.pi
#: largest redundancy.correction_gain, 1/m: a task error decays within 1 mm already; larger gains
#: only amplify integration noise into q'' (torque overshoots) and stiffen the integration
MAX_CORRECTION_GAIN = 1e3
#: largest redundancy.null_space_gain, rad^2/m (default 3): larger gains make the self-motion so
#: stiff that the joint path's q'' is mostly noise
MAX_NULL_SPACE_GAIN = 100.0
_AXES = {"x": 0, "y": 1, "z": 2}

_SCHEMA: dict[str, Any] = {
    "name": str,
    "description": str,
    "robot": {"urdf": str, "tip_frame": str, "task_axes": str, "task": str,
              "locked_joints": list, "link_radii": (str, list), "joint_limits": str,
              "apply_scaling_factors": bool},
    "path": {
        "kind": str,
        "start": list,
        "direction": list,
        "length": float,
        "center": list,
        "angle": float,
        "axis": list,
        "points": list,
        "blend_radius": float,
        "blend": str,
        "orientation": str,
        "rotation": list,
        "waypoints": list,
        "parameter": list,
        "start_speed": float,
        "end_speed": float,
        "segments": list,
        "stop_between": bool,
    },
    "initial": {"joint_angles": list},
    "torque_limits": {"kind": str, "limits": list, "coefficient": (float, list)},
    "velocity_limits": {"limits": list},
    "acceleration_limits": {"limits": list},
    "jerk_limits": {"limits": list},
    "torque_rate_limits": {"limits": list},
    "solver": {"method": str, "grid_points": int},
    "redundancy": {
        "method": str,
        "singularity_threshold": float,
        "correction_gain": float,
        "acceleration": str,
        "null_space_gain": float,
        "conditioning_threshold": float,
        "search_budget": int,
        "objectives": list,
        "coefficients": list,
    },
    "obstacles": list,
    "search": {
        "space": str,
        "budget": int,
        "seed": int,
        "optimizer": str,
        "grid_points": int,
        "control_points": int,
        "coefficient_bound": float,
        "clearance_margin": float,
    },
}

#: keys of one [[obstacles]] table
_OBSTACLE_KEYS = ("center", "radius", "weights", "powers", "beta")


def _where(source: Path | None) -> str:
    return f"{source}" if source is not None else "problem"


#: longest echo of a value in a message, characters; longer values are summarized
SHOWN_CHARS = 200


def _show(value, limit: int = SHOWN_CHARS) -> str:
    """A value of the file for a message: its repr (control characters escaped), or a summary
    when that is longer than ``limit`` characters (``[20000 numbers]``, a string cut with its
    length, ``an integer of 5000 digits``)."""
    if isinstance(value, str):
        if len(value) <= limit:
            return repr(value)
        return f"{value[:limit]!r}…({len(value)} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3 * limit:
        try:
            return f"an integer of {len(str(abs(value)))} digits"
        except ValueError:  # beyond Python's int/str conversion limit
            return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an integer beyond Python's conversion limit inside
        text = None
    if text is not None and len(text) <= limit:
        return text
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            what = "numbers"
        elif all(isinstance(v, list) for v in value):
            what = "lists"
        elif all(isinstance(v, dict) for v in value):
            what = "tables"
        else:
            what = "values"
        return f"[{len(value)} {what}]"
    if isinstance(value, dict):
        return f"{{a table of {len(value)} key{'s' if len(value) != 1 else ''}}}"
    return f"a {type(value).__name__} of {len(text) if text else 'many'} characters"


def _suggest(key: str, allowed) -> str:
    close = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else f"; allowed keys: {', '.join(allowed)}"


def _check_keys(table: dict, schema: dict, where: str, prefix: str) -> None:
    for key in table:
        if key not in schema:
            raise ProblemFileError(
                f"{where}: unknown key {prefix}{_show(key)}{_suggest(key, schema)}"
            )


def _number(
    value, where: str, key: str, positive: bool = False, maximum: float | None = None
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemFileError(f"{where}: {key} must be a number; got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # a TOML integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise ProblemFileError(f"{where}: {key} must be finite; got {_show(value)}")
    if abs(x) > MAX_MAGNITUDE:
        raise ProblemFileError(
            f"{where}: {key} = {_show(value)} is out of range: every number of a problem file "
            f"must be within +/-{MAX_MAGNITUDE:g} (SI units)"
        )
    if positive and x <= 0.0:
        raise ProblemFileError(f"{where}: {key} must be positive; got {_show(value)}")
    if maximum is not None and x > maximum:
        raise ProblemFileError(f"{where}: {key} must be at most {maximum:g}; got {_show(value)}")
    return x


def _vector(value, where: str, key: str, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise ProblemFileError(f"{where}: {key} must be a list of numbers; got {_show(value)}")
    if length is not None and len(value) != length:
        raise ProblemFileError(
            f"{where}: {key} must have {length} numbers; got {len(value)} ({_show(value)})"
        )
    return tuple(_number(v, where, f"{key}[{k}]") for k, v in enumerate(value))


def _choice(value, where: str, key: str, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        hint = ""
        if isinstance(value, str):
            close = difflib.get_close_matches(value, choices, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ProblemFileError(
            f"{where}: {key} must be one of {', '.join(map(repr, choices))}; got "
            f"{_show(value)}{hint}"
        )
    return value


def _table(data: dict, key: str, where: str, required: bool) -> dict:
    if key not in data:
        if required:
            raise ProblemFileError(f"{where}: missing table [{key}]")
        return {}
    table = data[key]
    if not isinstance(table, dict):
        raise ProblemFileError(f"{where}: [{key}] must be a table; got {_show(table)}")
    _check_keys(table, _SCHEMA[key], where, f"{key}.")
    return table


def problem_from_dict(data: dict, source: Path | None = None) -> Problem:
    """Check a parsed problem dictionary and build a :class:`Problem`.

    Raises:
        ProblemFileError: any key is unknown, missing, of the wrong type or out of range.
    """
    where = _where(source)
    if not isinstance(data, dict):
        raise ProblemFileError(f"{where}: a problem must be a TOML table")
    _check_keys(data, _SCHEMA, where, "")
    name = data.get("name", source.stem if source is not None else "problem")
    if not isinstance(name, str) or not name.strip():
        raise ProblemFileError(f"{where}: name must be a non-empty string; got {_show(name)}")
    if not isinstance(data.get("description", ""), str):
        raise ProblemFileError(
            f"{where}: description must be a string (free text); got {_show(data['description'])}"
        )

    robot = _table(data, "robot", where, required=False)
    urdf = robot.get("urdf", "three_link_planar")
    tip = robot.get("tip_frame", "tip")
    for key, val in (("robot.urdf", urdf), ("robot.tip_frame", tip)):
        if not isinstance(val, str) or not val:
            raise ProblemFileError(f"{where}: {key} must be a non-empty string; got {_show(val)}")
    task, task_axes = _task(robot, where)
    locked = _locked_joints(robot, where)
    joint_limits = None
    if "joint_limits" in robot:
        given = robot["joint_limits"]
        if not isinstance(given, str) or not given.strip() or "\x00" in given:
            raise ProblemFileError(
                f"{where}: robot.joint_limits must name a joint-limits file (YAML); got "
                f"{_show(given)}")
        joint_limits = resolve_limits(given, None if source is None else source.parent)
    scaling = robot.get("apply_scaling_factors", False)
    if not isinstance(scaling, bool):
        raise ProblemFileError(
            f"{where}: robot.apply_scaling_factors must be true or false; got {_show(scaling)}")
    if scaling and joint_limits is None:
        raise ProblemFileError(
            f"{where}: robot.apply_scaling_factors applies the scaling factors of a limits file; "
            f"set robot.joint_limits")
    link_radii = _link_radii(robot, where)
    dim = len(task_axes)

    ptab = _table(data, "path", where, required=True)
    if "kind" not in ptab:
        raise ProblemFileError(f"{where}: missing key path.kind ({' or '.join(PATH_KINDS)})")
    kind = _choice(ptab["kind"], where, "path.kind", PATH_KINDS)
    if kind == JOINT_WAYPOINTS:
        path = _joint_waypoints(ptab, data, where)
        assert path.waypoints is not None  # a joint-waypoint path has them
        q0 = _waypoint_start(data, where, path.waypoints[0])
    elif kind == SEGMENTS:
        path = _segments(ptab, where, dim, task == "pose")
        itab = _table(data, "initial", where, required=True)
        if "joint_angles" not in itab:
            raise ProblemFileError(f"{where}: missing key initial.joint_angles (rad)")
        q0 = _vector(itab["joint_angles"], where, "initial.joint_angles")
    else:
        path = _task_path(ptab, where, kind, dim, task == "pose")
        itab = _table(data, "initial", where, required=True)
        if "joint_angles" not in itab:
            raise ProblemFileError(f"{where}: missing key initial.joint_angles (rad)")
        q0 = _vector(itab["joint_angles"], where, "initial.joint_angles")
    path = _boundary_speeds(path, ptab, where)

    ltab = _table(data, "torque_limits", where, required=False)
    lkind = _choice(ltab.get("kind", "velocity_dependent"), where, "torque_limits.kind", LIMIT_KINDS)
    limits = None
    if "limits" in ltab:
        limits = _vector(ltab["limits"], where, "torque_limits.limits")
        if any(x <= 0.0 for x in limits):
            raise ProblemFileError(
                f"{where}: torque_limits.limits must be positive (N*m); got {_show(list(limits))}"
            )
    coefficient: tuple[float, ...] | float = 1.0
    if "coefficient" in ltab:
        if lkind != "velocity_dependent":
            raise ProblemFileError(
                f"{where}: torque_limits.coefficient applies to kind = \"velocity_dependent\" only"
            )
        raw = ltab["coefficient"]
        coefficient = (
            _vector(raw, where, "torque_limits.coefficient")
            if isinstance(raw, list)
            else _number(raw, where, "torque_limits.coefficient")
        )

    stab = _table(data, "solver", where, required=False)
    solver = _choice(stab.get("method", "bobrow"), where, "solver.method", SOLVERS)
    grid = stab.get("grid_points", 1000)
    if isinstance(grid, bool) or not isinstance(grid, int):
        raise ProblemFileError(f"{where}: solver.grid_points must be an integer; got {_show(grid)}")
    lo, hi = GRID_POINTS_RANGE
    if not lo <= grid <= hi:
        raise ProblemFileError(
            f"{where}: solver.grid_points must be in [{lo}, {hi}]; got {_show(grid)}"
        )

    rtab = _table(data, "redundancy", where, required=False)
    resolution: dict = {}
    method = _choice(rtab.get("method", "pseudoinverse"), where, "redundancy.method", RESOLUTIONS)
    if "singularity_threshold" in rtab:
        resolution["singularity_threshold"] = _number(
            rtab["singularity_threshold"], where, "redundancy.singularity_threshold", positive=True
        )
    if "correction_gain" in rtab:
        resolution["correction_gain"] = _number(
            rtab["correction_gain"], where, "redundancy.correction_gain (1/m)", positive=True,
            maximum=MAX_CORRECTION_GAIN,
        )
    if "acceleration" in rtab:
        resolution["acceleration"] = _choice(
            rtab["acceleration"], where, "redundancy.acceleration", ACCELERATION_FORMS
        )
        if method != "pseudoinverse" and resolution["acceleration"] != "consistent":
            raise ProblemFileError(
                f"{where}: redundancy.acceleration = \"minimum_norm\" applies to the "
                f"pseudoinverse only; the {method} resolution always uses the consistent q''"
            )
    avoidance: dict = {}
    if "null_space_gain" in rtab:
        avoidance["null_space_gain"] = _number(
            rtab["null_space_gain"], where, "redundancy.null_space_gain (rad^2/m)", positive=True,
            maximum=MAX_NULL_SPACE_GAIN,
        )
    if "conditioning_threshold" in rtab:
        avoidance["conditioning_threshold"] = _number(
            rtab["conditioning_threshold"], where, "redundancy.conditioning_threshold",
            positive=True,
        )
    if avoidance.get("conditioning_threshold", 0.0) >= 1.0:
        raise ProblemFileError(
            f"{where}: redundancy.conditioning_threshold must be below 1 (it is the sine of an "
            f"angle); got {_show(avoidance['conditioning_threshold'])}"
        )
    if "search_budget" in rtab:
        budget = rtab["search_budget"]
        if isinstance(budget, bool) or not isinstance(budget, int) or not 8 <= budget <= 10_000:
            raise ProblemFileError(
                f"{where}: redundancy.search_budget must be an integer in [8, 10000] (joint paths "
                f"tried by the search for obstacle constants); got {_show(budget)}"
            )
        avoidance["search_budget"] = budget
    velocity_limits: str | tuple[float, ...] | None = None
    if "velocity_limits" in data:
        vtab = _table(data, "velocity_limits", where, required=False)
        velocity_limits = "urdf"
        if "limits" in vtab:
            velocity_limits = _vector(vtab["limits"], where, "velocity_limits.limits")
            if any(x <= 0.0 for x in velocity_limits):
                raise ProblemFileError(
                    f"{where}: velocity_limits.limits must be positive (rad/s); got "
                    f"{_show(list(velocity_limits))}"
                )

    rate_limits = {}
    for key, unit in RATE_LIMIT_TABLES:
        if key in data:
            tab = _table(data, key, where, required=False)
            if "limits" not in tab:
                raise ProblemFileError(f"{where}: [{key}] needs limits = [...] ({unit}, one per "
                                       f"joint)")
            values = _vector(tab["limits"], where, f"{key}.limits")
            if any(x <= 0.0 for x in values):
                raise ProblemFileError(
                    f"{where}: {key}.limits must be positive ({unit}); got {_show(list(values))}"
                )
            rate_limits[key] = values
    if solver == "toppra" and ({"jerk_limits", "torque_rate_limits"} & set(rate_limits)):
        raise ProblemFileError(
            f"{where}: solver.method = \"toppra\" takes no jerk or torque-rate limits (toppra's "
            f"constraints are second order); use method = \"bobrow\"")

    if "objectives" in rtab:
        avoidance["objectives"] = _objectives(rtab["objectives"], where, method)
    if "coefficients" in rtab or method == "null_space_spline":
        avoidance["coefficients"] = _coefficients(rtab, where, method, len(q0))
    obstacles = _obstacles(data.get("obstacles", []), where, dim)
    if method == "inverse_function" and not obstacles:
        raise ProblemFileError(
            f"{where}: redundancy.method = {_show(method)} avoids obstacles but the file has no "
            f"[[obstacles]] table; add one or use method = \"pseudoinverse\""
        )
    if method == "null_space":
        chosen = avoidance.get("objectives", ("clearance",) if obstacles else None)
        if chosen is None:
            raise ProblemFileError(
                f"{where}: redundancy.method = \"null_space\" avoids obstacles but the file has "
                f"no [[obstacles]] table; add one, set redundancy.objectives = [\"joint_range\"] "
                f"(the self-motion then keeps the joints near the middle of their ranges), or "
                f"use method = \"pseudoinverse\""
            )
        if "clearance" in chosen and not obstacles:
            raise ProblemFileError(
                f"{where}: redundancy.objectives has \"clearance\" but the file has no "
                f"[[obstacles]] table; add one or drop \"clearance\""
            )
        if obstacles and "clearance" not in chosen:
            raise ProblemFileError(
                f"{where}: the file has [[obstacles]] but redundancy.objectives has no "
                f"\"clearance\": the motion would ignore them; add \"clearance\""
            )

    return Problem(
        name=name,
        source=source,
        urdf=urdf,
        tip_frame=tip,
        task_axes=task_axes,
        task=task,
        locked_joints=locked,
        link_radii=link_radii,
        path=path,
        joint_angles=q0,
        limits_kind=lkind,
        limits=limits,
        coefficient=coefficient,
        velocity_limits=velocity_limits,
        acceleration_limits=rate_limits.get("acceleration_limits"),
        jerk_limits=rate_limits.get("jerk_limits"),
        torque_rate_limits=rate_limits.get("torque_rate_limits"),
        joint_limits=joint_limits,
        apply_scaling_factors=scaling,
        solver=solver,
        grid_points=grid,
        resolution=resolution,
        resolution_method=method,
        avoidance=avoidance,
        obstacles=obstacles,
        search=(search_from_table(_table(data, "search", where, required=False), where)
                if "search" in data else None),
    )


def _coefficients(rtab: dict, where: str, method: str, joints: int) -> tuple:
    """redundancy.coefficients: (m, n) numbers, rad/m, of method = "null_space_spline"."""
    if method != "null_space_spline":
        raise ProblemFileError(
            f"{where}: redundancy.coefficients belong to method = \"null_space_spline\"; the "
            f"{method} resolution takes none"
        )
    raw = rtab.get("coefficients")
    if raw is None:
        raise ProblemFileError(
            f"{where}: redundancy.method = \"null_space_spline\" needs redundancy.coefficients, "
            f"a list of at least 4 rows of {joints} numbers (rad/m), the control points of the "
            f"null-space rate z(s)"
        )
    if not isinstance(raw, list) or len(raw) < 4 or len(raw) > 1000:
        raise ProblemFileError(
            f"{where}: redundancy.coefficients must be a list of 4 to 1000 rows (control points) "
            f"of {joints} numbers; got {_show(raw)}"
        )
    rows = tuple(_vector(row, where, f"redundancy.coefficients[{k}]", joints)
                 for k, row in enumerate(raw))
    return rows


def _task(robot: dict, where: str) -> tuple[str, tuple[int, ...]]:
    """robot.task and robot.task_axes: the task kind ("position" or "pose") and its position axes.

    robot.task is "position" (x, y, z), "pose" (x, y, z and the orientation) or axis letters;
    robot.task_axes (axis letters) is the older spelling of a position task on those axes. Both
    may be given when they agree; neither means "xy".

    Raises:
        ProblemFileError: not a non-empty string, not a task or distinct axis letters, or the
            two keys disagreeing.
    """
    for key in ("task_axes", "task"):
        val = robot.get(key)
        if val is not None and (not isinstance(val, str) or not val):
            raise ProblemFileError(
                f"{where}: robot.{key} must be a non-empty string; got {_show(val)}")

    def letters(text):
        if any(ch not in _AXES for ch in text) or len(set(text)) != len(text):
            return None
        return tuple(_AXES[ch] for ch in text)

    from_axes = None
    if "task_axes" in robot:
        from_axes = letters(robot["task_axes"])
        if from_axes is None:
            raise ProblemFileError(
                f"{where}: robot.task_axes must be distinct letters among x, y, z (e.g. \"xy\"); "
                f"got {_show(robot['task_axes'])}"
            )
    if "task" not in robot:
        return "position", from_axes or (0, 1)
    text = robot["task"]
    if text in TASKS:
        kind, axes = text, (0, 1, 2)
    else:
        kind, axes = "position", letters(text)
        if axes is None:
            close = difflib.get_close_matches(text, TASKS, n=1)
            raise ProblemFileError(
                f"{where}: robot.task must be \"position\" (x, y, z), \"pose\" (x, y, z and the "
                f"orientation) or distinct axis letters among x, y, z (e.g. \"xy\"); got "
                f"{_show(text)}" + (f"; did you mean {close[0]!r}?" if close else "")
            )
    if from_axes is not None and from_axes != axes:
        raise ProblemFileError(
            f"{where}: robot.task = {_show(text)} and robot.task_axes = "
            f"{_show(robot['task_axes'])} disagree; give robot.task only (task_axes is the older "
            f"spelling of task = \"xy\")"
        )
    return kind, axes


def _locked_joints(robot: dict, where: str) -> tuple[str, ...]:
    """robot.locked_joints: distinct joint names (checked against the URDF when it is loaded).

    Raises:
        ProblemFileError: not a list of distinct non-empty strings.
    """
    raw = robot.get("locked_joints", [])
    if not isinstance(raw, list) or not all(isinstance(x, str) and x for x in raw):
        raise ProblemFileError(
            f"{where}: robot.locked_joints must be a list of joint names, e.g. "
            f"[\"panda_finger_joint1\"]; got {_show(raw)}"
        )
    if len(set(raw)) != len(raw):
        raise ProblemFileError(f"{where}: robot.locked_joints names a joint twice: {_show(raw)}")
    return tuple(raw)


def _link_radii(robot: dict, where: str):
    """robot.link_radii: "collision" or capsule radii (m, >= 0; their count is checked against
    the arm's links when it is loaded); None when absent.

    Raises:
        ProblemFileError: another string, or not a list of numbers >= 0.
    """
    if "link_radii" not in robot:
        return None
    raw = robot["link_radii"]
    if isinstance(raw, str):
        if raw != "collision":
            raise ProblemFileError(
                f"{where}: robot.link_radii must be \"collision\" (capsules enclosing each link's "
                f"collision geometry) or a list of radii (m, one per link); got {_show(raw)}"
            )
        return raw
    radii = _vector(raw, where, "robot.link_radii")
    if any(x < 0.0 for x in radii):
        raise ProblemFileError(f"{where}: robot.link_radii must be >= 0 m; got {_show(raw)}")
    return radii


#: what the null-space motion can climb (redundancy.objectives)
NULL_SPACE_OBJECTIVES = ("clearance", "joint_range")


def _objectives(raw, where: str, method: str) -> tuple[str, ...]:
    """redundancy.objectives: what the null-space motion climbs.

    Raises:
        ProblemFileError: another method, not a non-empty list of distinct known names.
    """
    if method != "null_space":
        raise ProblemFileError(
            f"{where}: redundancy.objectives applies to method = \"null_space\" only (what its "
            f"self-motion climbs); the {method} resolution takes none"
        )
    if not isinstance(raw, list) or not raw:
        raise ProblemFileError(
            f"{where}: redundancy.objectives must be a non-empty list among "
            f"{', '.join(map(repr, NULL_SPACE_OBJECTIVES))}; got {_show(raw)}"
        )
    out = tuple(_choice(x, where, f"redundancy.objectives[{k}]", NULL_SPACE_OBJECTIVES)
                for k, x in enumerate(raw))
    if len(set(out)) != len(out):
        raise ProblemFileError(f"{where}: redundancy.objectives names one twice: {_show(raw)}")
    return out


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
    itab = _table(data, "initial", where, required=False)
    if "joint_angles" in itab:
        q0 = _vector(itab["joint_angles"], where, "initial.joint_angles")
        if q0 != first:
            raise ProblemFileError(
                f"{where}: initial.joint_angles {_show(list(q0))} rad differs from the first "
                f"waypoint path.waypoints[0] = {_show(list(first))} rad; a joint_waypoints path "
                f"starts at its first waypoint: remove [initial] or make it equal"
            )
    return first


def joint_path_from_spec(
    spec: PathSpec, source: Path | str | None = None
) -> WaypointJointPath:
    """The joint path of a kind = "joint_waypoints" [path] table.

    Args:
        spec: a checked [path] table of kind "joint_waypoints" (:attr:`Problem.path`).
        source: the problem file (or a "where" text) for messages; None for "problem".

    Returns:
        The not-a-knot spline through ``spec.waypoints`` over ``spec.parameter`` (shifted to
        start at 0) or the joint-space chord length, rad.

    Raises:
        ProblemFileError: ``spec`` is not a joint_waypoints path, or the path refuses the
            waypoints or parameter (the message names path.waypoints or path.parameter).
    """
    where = source if isinstance(source, str) else _where(source)
    if spec.kind != JOINT_WAYPOINTS or spec.waypoints is None:
        raise ProblemFileError(
            f"{where}: path.kind = {_show(spec.kind)} is a task path; only kind = "
            f"\"{JOINT_WAYPOINTS}\" (with path.waypoints) is a joint path already"
        )
    from ..paths.joint import WaypointJointPath

    try:
        return WaypointJointPath(spec.waypoints, spec.parameter)
    except PathGeometryError as exc:
        # WaypointJointPath's messages start with the argument at fault
        key = "path.parameter" if str(exc).startswith("parameter") else "path.waypoints"
        raise ProblemFileError(f"{where}: {key}: {exc}") from None


def _obstacles(raw, where: str, dim: int, max_count: int = 20) -> tuple[Obstacle, ...]:
    """Check the [[obstacles]] tables (centre, radius, weights, powers, beta).

    ``max_count`` bounds the work: each obstacle adds a clearance guard to every step of the
    joint-path integration (about 0.5 s per obstacle with the null-space method on example 1),
    and the avoiding methods are meant for a few obstacles near the arm.
    """
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ProblemFileError(
            f"{where}: obstacles must be an array of tables, written [[obstacles]] (one per "
            f"obstacle); got {_show(raw)}"
        )
    if len(raw) > max_count:
        raise ProblemFileError(
            f"{where}: {len(raw)} [[obstacles]] tables, more than the {max_count} a problem file "
            f"may have (each one adds a clearance check to every step of the joint path); keep "
            f"the {max_count} nearest the arm"
        )
    from ..obstacles.obstacle import Obstacle

    out = []
    for k, table in enumerate(raw, 1):
        at = f"{where}: [[obstacles]] {k}"
        for key in table:
            if key not in _OBSTACLE_KEYS:
                raise ProblemFileError(
                    f"{at}: unknown key {_show(key)}{_suggest(key, _OBSTACLE_KEYS)}"
                )
        if "center" not in table:
            raise ProblemFileError(f"{at}: missing key center ({dim} numbers, m)")
        center = _vector(table["center"], at, "center", dim)
        radius = _number(table.get("radius", 0.0), at, "radius")
        if radius < 0.0:
            raise ProblemFileError(f"{at}: radius must be >= 0 m; got {_show(radius)}")
        weights = _vector(table["weights"], at, "weights") if "weights" in table else None
        powers = _vector(table["powers"], at, "powers") if "powers" in table else None
        # two numbers (checked)
        beta = cast("tuple[float, float]", _vector(table["beta"], at, "beta", 2)) if "beta" in table else None
        try:
            out.append(Obstacle(center, radius, weights, powers, beta))
        except ObstacleSpecError as exc:
            raise ProblemFileError(f"{at}: {exc}") from None
    return tuple(out)


def _stat_input(path: Path, text: str) -> os.stat_result | None:
    """``os.stat`` of a problem file (symlinks followed), None if nothing is there.

    Raises:
        ProblemFileError: the file system refuses to look (no permission on a folder above it,
            a name too long, a symbolic-link loop).
    """
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:
        raise ProblemFileError(
            f"problem file {_show(text)}: cannot read: {exc.strerror or exc}"
        ) from None


def resolve_problem_path(name_or_path: str | Path) -> Path:
    """A problem file path, or the name of a shipped example (``example1``).

    Raises:
        ProblemFileError: neither is there; the path is a folder, a device, a FIFO or a socket
            (which would block or never end); the file system refuses to look.
    """
    from ..output import file_kind

    text = str(name_or_path)
    path = Path(text).expanduser()
    st = _stat_input(path, text) if text else None
    if st is not None and stat.S_ISREG(st.st_mode):
        return path
    if text and "/" not in text:
        shipped = examples_dir() / (text if text.endswith(".toml") else f"{text}.toml")
        shipped_st = _stat_input(shipped, text)
        if shipped_st is not None and stat.S_ISREG(shipped_st.st_mode):
            return shipped
    if st is not None:
        raise ProblemFileError(
            f"problem file {_show(text)} is {file_kind(st)}, not a regular file; give a .toml file"
        )
    names = ", ".join(sorted(p.stem for p in examples_dir().glob("*.toml")))
    raise ProblemFileError(
        f"problem file {_show(text)} not found (shipped examples: {names or 'none'})"
    )


#: largest problem file read, bytes (the shipped ones are under 2 kB; 1 MiB holds some 30000
#: joint waypoints)
MAX_FILE_BYTES = 1 << 20
#: deepest nesting of arrays and tables (a problem file needs 4: [path] waypoints [[...]])
MAX_NESTING = 16


def _nesting(data) -> int:
    """Deepest nesting of lists and dicts in ``data`` (a parsed TOML document), iteratively."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth <= MAX_NESTING:
            children = value.values() if isinstance(value, dict) else value
            stack.extend((v, depth + 1) for v in children if isinstance(v, (dict, list)))
    return deepest


def _parse(path: Path, raw: bytes) -> dict:
    """Decode and parse a problem file's bytes.

    Raises:
        ProblemFileError: not UTF-8, not valid TOML, nested too deeply, an integer with more
            digits than Python converts.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemFileError(
            f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); save "
            f"it as UTF-8"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:
        data = None
    except ValueError as exc:  # an integer beyond Python's int/str conversion limit
        digits = "digits" in str(exc)
        raise ProblemFileError(
            f"{path}: " + ("an integer has more digits than can be read (4300); write numbers "
                           "with at most 17 significant digits" if digits else
                           f"a value cannot be read: {exc}")
        ) from None
    if data is None or _nesting(data) > MAX_NESTING:
        raise ProblemFileError(
            f"{path}: arrays or tables nested more than {MAX_NESTING} deep; a problem file needs "
            f"at most 4 levels (a list of waypoints)"
        )
    return data


def load_problem(name_or_path: str | Path) -> Problem:
    """Read and check a problem file (or a shipped example by name).

    At most :data:`MAX_FILE_BYTES` are read, and arrays and tables nested at most
    :data:`MAX_NESTING` deep are accepted.

    Raises:
        ProblemFileError: the file is missing, not a regular file, unreadable, too large, not
            UTF-8, not valid TOML, nested too deeply, or fails a check.
    """
    path = resolve_problem_path(name_or_path)
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemFileError(
            f"{path}: larger than {MAX_FILE_BYTES // 1024} KiB; a problem file is a few hundred "
            f"bytes of TOML"
        )
    return problem_from_dict(_parse(path, raw), source=path.resolve())
