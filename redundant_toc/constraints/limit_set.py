r"""A robot's limits from a joint-limits file (MoveIt's ``joint_limits.yaml``) and its URDF.

:func:`load_joint_limits` turns the file (read by
:func:`redundant_toc.model.limits_file.read_joint_limits`) and the robot's URDF into the list of
constraints the solvers take, in this order and only those that apply:

- :class:`~.torque.ConstantTorqueLimits`: |tau| <= max_effort (N*m), the file's, else the URDF's;
- :class:`~.joint_limits.JointVelocityLimits`: |qd| <= max_velocity (rad/s), the file's, else the
  URDF's;
- :class:`~.joint_limits.JointAccelerationLimits`: |qdd| <= max_acceleration (rad/s^2), file only;
- :class:`~.third_order.JointJerkLimits`: |qddd| <= max_jerk (rad/s^3), file only;
- :class:`~.third_order.TorqueRateLimits`: |d tau/dt| <= max_effort_rate (N*m/s), file only.

A limit that only the file gives is ``inf`` (not limited) for the joints it does not give it
for. The file's joints are matched to the URDF by name: a joint the URDF does not have is
refused (with a "did you mean"), a joint of the URDF that is not part of the arm (a locked one,
such as the Panda's fingers) is ignored. A file that turns a limit off (``has_*: false``) leaves
the URDF's value, where the URDF has one, in force.

The file's ``default_velocity_scaling_factor`` and ``default_acceleration_scaling_factor`` are
MoveIt's per-request planning defaults (0.1 in most MoveIt configurations), not the robot's
limits: they are applied (velocity and acceleration limits multiplied by them) only with
``apply_scaling=True``.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import LimitsFileError
from ..model.limits_file import JointLimitsTable, read_joint_limits
from .base import Constraint
from .joint_limits import JointAccelerationLimits, JointVelocityLimits
from .third_order import JointJerkLimits, TorqueRateLimits
from .torque import ConstantTorqueLimits

if TYPE_CHECKING:
    from ..model.robot import RobotModel

TableOrPath = JointLimitsTable | str | Path


def _table(path_or_table: TableOrPath) -> JointLimitsTable:
    if isinstance(path_or_table, JointLimitsTable):
        return path_or_table
    return read_joint_limits(path_or_table)


def _where(table: JointLimitsTable) -> str:
    text = str(table.source)
    return text if text.isprintable() else repr(text)[1:-1]


def _robot_name(robot: RobotModel) -> str:
    """The URDF's robot name and file name, e.g. ``panda, panda.urdf``."""
    urdf = getattr(robot, "urdf_path", None)
    name = getattr(robot, "name", None)
    return ", ".join(str(x) for x in (name, urdf and Path(urdf).name) if x) or "the robot"


def _check_joints(table: JointLimitsTable, robot: RobotModel) -> None:
    """Refuse a joint of the file that the URDF does not have at all (locked ones are known).

    Raises:
        LimitsFileError: naming the joint, with the closest URDF joint name.
    """
    urdf = list(robot.full_model.names[1:])
    known = set(urdf)
    for joint in table.joints:
        if joint in known:
            continue
        close = difflib.get_close_matches(joint, urdf, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}?" if close else f"its joints are {', '.join(urdf)}"
        shown = joint if joint.isprintable() else repr(joint)[1:-1]
        raise LimitsFileError(
            f"{_where(table)}: joint_limits.{shown} names a joint that the robot "
            f"({_robot_name(robot)}) does not have; {hint}", joint=joint)


def _file_values(table: JointLimitsTable, names: Sequence[str], field: str) -> np.ndarray:
    """The file's ``field`` per arm joint, NaN where it gives none."""
    out = np.full(len(names), np.nan)
    for i, name in enumerate(names):
        entry = table.joints.get(name)
        value = None if entry is None else getattr(entry, field)
        if value is not None:
            out[i] = value
    return out


def _usable(x: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.isfinite(x) & (x > 0.0)
    return out


def _file_over_urdf(table: JointLimitsTable, names: Sequence[str], field: str,
                    urdf: np.ndarray) -> np.ndarray:
    given = _file_values(table, names, field)
    return np.where(np.isnan(given), np.asarray(urdf, dtype=float), given)


def _missing(table: JointLimitsTable, robot: RobotModel, field: str, unit: str, values: np.ndarray,
             urdf_attr: str) -> LimitsFileError:
    j = int(np.flatnonzero(~_usable(values))[0])
    joint = robot.joints.names[j]
    return LimitsFileError(
        f"{_where(table)}: joint {joint} has no {field} ({unit}): the file does not give it "
        f"(joint_limits.{joint}.{field}) and the URDF's {urdf_attr} is {values[j]:g}; give it in "
        f"the file", joint=joint, key=field)


def load_joint_limits(path_or_table: TableOrPath, robot: RobotModel,
                      apply_scaling: bool = False) -> list[Constraint]:
    """The constraints a joint-limits file and ``robot``'s URDF give the arm.

    Args:
        path_or_table: the file (MoveIt's ``joint_limits.yaml``), or a table read from it.
        robot: a :class:`~redundant_toc.RobotModel`; its arm joints are
            ``robot.joints.names`` (the order of every vector built here).
        apply_scaling: multiply the velocity and acceleration limits by the file's
            ``default_velocity_scaling_factor`` and ``default_acceleration_scaling_factor``
            (where it gives them). Off by default: they are MoveIt's planning defaults.

    Returns:
        in this order, those that apply: :class:`ConstantTorqueLimits` (N*m),
        :class:`JointVelocityLimits` (rad/s; omitted when neither the file nor the URDF limits
        any joint's velocity), :class:`JointAccelerationLimits` (rad/s^2),
        :class:`JointJerkLimits` (rad/s^3), :class:`TorqueRateLimits` (N*m/s); the last three
        only when the file gives the limit for some arm joint (``inf`` for the others).

    Raises:
        LimitsFileError: the file is refused (see
            :func:`~redundant_toc.model.limits_file.read_joint_limits`), names a joint the URDF
            does not have, or leaves an arm joint without a positive finite effort limit, or
            without a velocity limit while others have one.
    """
    table = _table(path_or_table)
    _check_joints(table, robot)
    names = robot.joints.names
    out: list[Constraint] = []

    effort = _file_over_urdf(table, names, "max_effort", robot.joints.effort_nm)
    if not _usable(effort).all():
        raise _missing(table, robot, "max_effort", "N*m", effort, "effort limit")
    out.append(ConstantTorqueLimits(effort))

    velocity = _file_over_urdf(table, names, "max_velocity", robot.joints.velocity_rad_s)
    if _usable(velocity).any():
        if not _usable(velocity).all():
            raise _missing(table, robot, "max_velocity", "rad/s", velocity, "velocity limit")
        if apply_scaling and table.velocity_scaling is not None:
            velocity = velocity * table.velocity_scaling
        out.append(JointVelocityLimits(velocity))

    for field, cls, scaling in (
        ("max_acceleration", JointAccelerationLimits,
         table.acceleration_scaling if apply_scaling else None),
        ("max_jerk", JointJerkLimits, None),
        ("max_effort_rate", TorqueRateLimits, None),
    ):
        given = _file_values(table, names, field)
        if np.isnan(given).all():
            continue
        limits = np.where(np.isnan(given), np.inf, given)
        if scaling is not None:
            limits = limits * scaling
        out.append(cls(limits))
    return out


def position_limits(path_or_table: TableOrPath, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """The arm's joint ranges: the file's min/max_position where given, else the URDF's.

    The file may narrow or widen the URDF's range; each bound is taken as given.

    Args:
        path_or_table: the file, or a table read from it.
        robot: a :class:`~redundant_toc.RobotModel`.

    Returns:
        (lower, upper), each (n,) in rad (m for a prismatic joint), arm joints in order.

    Raises:
        LimitsFileError: the file is refused, names a joint the URDF does not have, or the
            bounds taken from file and URDF together leave a joint with lower >= upper.
    """
    table = _table(path_or_table)
    _check_joints(table, robot)
    names = robot.joints.names
    lower = _file_over_urdf(table, names, "min_position", robot.joints.lower_rad)
    upper = _file_over_urdf(table, names, "max_position", robot.joints.upper_rad)
    bad = np.flatnonzero(~(lower < upper))
    if bad.size:
        j = int(bad[0])
        raise LimitsFileError(
            f"{_where(table)}: joint {names[j]} would range from {lower[j]:g} to {upper[j]:g} "
            f"rad (the file's bound with the URDF's other one); give both min_position and "
            f"max_position for it", joint=names[j], key="min_position")
    return lower, upper


def describe_scaling(table: JointLimitsTable, applied: bool) -> str:
    """One line on the file's default scaling factors and whether they were applied."""
    parts = [f"{what} {value:g}" for what, value in (("velocity", table.velocity_scaling),
                                                     ("acceleration", table.acceleration_scaling))
             if value is not None]
    if not parts:
        return "no default scaling factors in the file"
    plural = "s" if len(parts) > 1 else ""
    head = f"default scaling factor{plural} of the file: {', '.join(parts)}"
    if applied:
        return f"{head} (applied)"
    they = "they are" if plural else "it is"
    return (f"{head} (not applied: {they} MoveIt's planning default{plural}; set "
            f"robot.apply_scaling_factors = true to apply {'them' if plural else 'it'})")

