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

One module per section, each with its schema piece (the keys it takes) and its parser:
:mod:`.robot` ([robot]), :mod:`.path` ([path], [initial]), :mod:`.limits` (the limit tables),
:mod:`.solver` ([solver]), :mod:`.redundancy` ([redundancy], [[obstacles]]); the [search] table
is read by :mod:`redundant_toc.search.settings`. :mod:`.checks` holds the checks they share,
:mod:`.load` the reading of the file. :func:`problem_from_dict` composes the sections in the
file's order and makes the checks that span two of them.
"""

from __future__ import annotations

import copy
from pathlib import Path

from ...constants import MAX_MAGNITUDE, MIN_PATH_LENGTH_M
from ...errors import ProblemFileError
from ...problem import JOINT_WAYPOINTS, SEGMENTS, SOLVERS, PathSpec, Problem, joint_path_from_spec
from ...search.settings import TABLE_KEYS as SEARCH_KEYS
from ...search.settings import search_from_table
from . import limits, path, redundancy, robot, solver
from .checks import SHOWN_CHARS, _check_keys, _show, _table, _where
from .limits import LIMIT_KINDS, RATE_LIMIT_TABLES
from .load import MAX_FILE_BYTES, MAX_NESTING, read_problem_file, resolve_problem_path, tomllib
from .path import (
    BLENDS,
    MAX_ARC_ANGLE_RAD,
    MAX_SEGMENTS,
    ORIENTATIONS,
    PATH_KINDS,
)
from .redundancy import (
    ACCELERATION_FORMS,
    MAX_CORRECTION_GAIN,
    MAX_NULL_SPACE_GAIN,
    NULL_SPACE_OBJECTIVES,
    RESOLUTIONS,
)
from .robot import TASKS

__all__ = [
    "ACCELERATION_FORMS", "BLENDS", "JOINT_WAYPOINTS", "LIMIT_KINDS", "MAX_ARC_ANGLE_RAD",
    "MAX_CORRECTION_GAIN", "MAX_FILE_BYTES", "MAX_MAGNITUDE", "MAX_NESTING", "MAX_NULL_SPACE_GAIN",
    "MAX_SEGMENTS", "MIN_PATH_LENGTH_M", "NULL_SPACE_OBJECTIVES", "ORIENTATIONS", "PATH_KINDS",
    "RATE_LIMIT_TABLES", "RESOLUTIONS", "SEGMENTS", "SHOWN_CHARS", "SOLVERS", "TASKS", "PathSpec",
    "Problem", "joint_path_from_spec", "load_problem", "problem_from_dict",
    "resolve_problem_path", "tomllib",
]

#: every key of a problem file, each from the section that reads it (in the order a message on an
#: unknown key lists them)
_SCHEMA: dict = {"name": str, "description": str, **robot.SCHEMA, **path.SCHEMA, **limits.SCHEMA,
                 **solver.SCHEMA, **redundancy.SCHEMA, "search": SEARCH_KEYS}


def problem_from_dict(data: dict, source: Path | None = None) -> Problem:
    """Check a parsed problem dictionary and build a :class:`Problem`.

    The sections are read in a fixed order (so that a file with several faults is refused for the
    same one every time): [robot], [path] and [initial], [torque_limits], [solver], [redundancy],
    [velocity_limits] and the rate limits, then the objectives, coefficients and obstacles (which
    need the joints and the task's axes), then [search].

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
    fields = robot.robot_fields(data, where, source)
    dim = len(fields["task_axes"])
    fields.update(path.path_fields(data, where, dim, fields["task"] == "pose"))
    fields.update(limits.torque_limit_fields(data, where))
    fields.update(solver.solver_fields(data, where))
    fields.update(redundancy.resolution_fields(data, where))
    fields.update(limits.joint_limit_fields(data, where))
    # across sections: toppra's constraints are second order
    rates = (fields["jerk_limits"], fields["torque_rate_limits"])
    if fields["solver"] == "toppra" and any(x is not None for x in rates):
        raise ProblemFileError(
            f"{where}: solver.method = \"toppra\" takes no jerk or torque-rate limits (toppra's "
            f"constraints are second order); use method = \"bobrow\"")
    fields.update(redundancy.avoidance_fields(data, where, fields["resolution_method"],
                                              fields["avoidance"], len(fields["joint_angles"]),
                                              dim))
    search = (search_from_table(_table(_SCHEMA, data, "search", where, required=False), where)
              if "search" in data else None)
    return Problem(name=name, source=source, search=search, document=copy.deepcopy(data), **fields)


def load_problem(name_or_path: str | Path) -> Problem:
    """Read and check a problem file (or a shipped example by name).

    At most :data:`MAX_FILE_BYTES` are read, and arrays and tables nested at most
    :data:`MAX_NESTING` deep are accepted.

    Raises:
        ProblemFileError: the file is missing, not a regular file, unreadable, too large, not
            UTF-8, not valid TOML, nested too deeply, or fails a check.
    """
    data, source = read_problem_file(name_or_path)
    return problem_from_dict(data, source=source)
