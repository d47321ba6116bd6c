"""The [robot] table: the model (a URDF or xacro file, its package folders and xacro
arguments), its tip frame, the task (a position on some axes, or a pose), locked joints, the
links' radii and a joint-limits file.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from ...errors import ProblemFileError
from ...resources import XACRO_SUFFIX, resolve_limits
from ...user_path import expand_user
from .checks import _show, _table, _vector

#: robot.task values besides axis letters
TASKS = ("position", "pose")
_AXES = {"x": 0, "y": 1, "z": 2}

SCHEMA = {
    "robot": {"urdf": str, "package_dirs": list, "xacro_args": dict, "tip_frame": str,
              "task_axes": str, "task": str,
              "locked_joints": list, "link_radii": (str, list), "joint_limits": str,
              "apply_scaling_factors": bool},
}


def robot_fields(data: dict, where: str, source: Path | None) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [robot] (a joint-limits file resolved
    against ``source``'s folder)."""
    robot = _table(SCHEMA, data, "robot", where, required=False)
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
    folder = None if source is None else source.parent
    return {"urdf": urdf, "package_dirs": _package_dirs(robot, where, folder),
            "xacro_args": _xacro_args(robot, where, urdf), "tip_frame": tip, "task": task,
            "task_axes": task_axes,
            "locked_joints": locked, "link_radii": link_radii, "joint_limits": joint_limits,
            "apply_scaling_factors": scaling}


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


def _package_dirs(robot: dict, where: str, folder: Path | None) -> tuple[Path, ...]:
    """robot.package_dirs: folders holding the packages of ``package://`` URIs (or the packages
    themselves), resolved against ``folder`` (the problem file's); whether they exist is for the
    lookup to say.

    Raises:
        ProblemFileError: not a list of non-empty strings.
    """
    raw = robot.get("package_dirs", [])
    if not isinstance(raw, list) or not all(isinstance(x, str) and x.strip() and "\x00" not in x
                                            for x in raw):
        raise ProblemFileError(
            f"{where}: robot.package_dirs must be a list of folders holding the URDF's "
            f"packages, e.g. [\"../ros_ws/src\"]; got {_show(raw)}")
    out = []
    for text in raw:
        path = expand_user(text)
        out.append(path if path.is_absolute() or folder is None else folder / path)
    return tuple(out)


def _xacro_args(robot: dict, where: str, urdf: str) -> dict[str, str]:
    """robot.xacro_args: the xacro file's arguments, name -> value (a string, number or
    boolean, given to xacro as text).

    Raises:
        ProblemFileError: not a table of such values, or given for a robot.urdf that is not a
            xacro file.
    """
    raw = robot.get("xacro_args", {})
    if not isinstance(raw, dict) or not all(
            isinstance(v, (str, int, float, bool)) for v in raw.values()):
        raise ProblemFileError(
            f"{where}: robot.xacro_args must be a table of argument values, e.g. "
            f"{{ prefix = \"left_\", use_gripper = true }}; got {_show(raw)}")
    if raw and not urdf.endswith(XACRO_SUFFIX):
        raise ProblemFileError(
            f"{where}: robot.xacro_args are the arguments of a xacro file; robot.urdf = "
            f"{_show(urdf)} is not one (it does not end in {XACRO_SUFFIX})")
    return {str(k): (("true" if v else "false") if isinstance(v, bool) else str(v))
            for k, v in raw.items()}
