"""The package's exception family.

Every refusal the package makes is a :class:`RedundantTocError`. Subclasses say what kind of
problem it is; each carries an ``exit_code`` that the CLI uses, and a message that says what is
wrong, where (file, key, s, t, q as applies) and what to change.

Exit codes:
    2: bad input (problem file, URDF, path geometry, start point, command-line option, output
       path).
    3: infeasible problem (singularity, joint range, reach, torque limits, solver cannot proceed),
       or a run that cannot be completed (a Dask cluster that loses its scheduler or its workers).
    4: internal error (a bug: anything that is not a RedundantTocError; printed by the CLI).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

import numpy as np

_E = TypeVar("_E", bound="RedundantTocError")

EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_INTERNAL = 4


class RedundantTocError(Exception):
    """Root of every error the package raises on purpose.

    Args:
        message: what is wrong, where, and what to change.
        s_m: where along the path it happened (the path parameter s), if it has a place.
        q_rad: the joint angles there, rad, if known.
        joint: the name of the joint it is about, if one.
        constraint: the constraint it is about (its ``kind``: ``"torque"``,
            ``"joint_velocity"``, ...), if one.
        parameters: the names of the arguments the message advises changing, as the library
            calls them (``"method"``, ``"null_space_gain"``): the problem-file and command-line
            layers name their keys and options for them (:meth:`advised`).
    """

    exit_code = EXIT_BAD_INPUT

    def __init__(self, message: str, *, s_m: float | None = None, q_rad=None,
                 joint: str | None = None, constraint: str | None = None,
                 parameters: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.s_m = None if s_m is None else float(s_m)
        self.q_rad = None if q_rad is None else tuple(float(x) for x in np.ravel(q_rad))
        self.joint, self.constraint = joint, constraint
        self.parameters = tuple(parameters)

    def advised(self: _E, advice: str) -> _E:
        """The same error (its class and every field) with ``advice`` after its message: how a
        layer above the library says where to make the change (a problem-file key, an option)."""
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)
        new.args = (f"{self.args[0]} {advice}", *self.args[1:])
        return new


class ProblemFileError(RedundantTocError):
    """A problem file (TOML) is missing, malformed, or has a wrong key or value."""


class LimitsFileError(ProblemFileError):
    """A joint-limits file (MoveIt's joint_limits.yaml) is missing, malformed, names a joint the
    robot does not have, or gives a limit that is not a positive number.

    Attributes:
        key: the key of the joint's table, or None.
    """

    def __init__(self, message: str, *, joint: str | None = None, key: str | None = None) -> None:
        super().__init__(message, joint=joint)
        self.key = key


class UrdfError(RedundantTocError):
    """A URDF cannot be found, parsed or validated, or lacks what the package needs."""


class PathGeometryError(RedundantTocError):
    """A task path is ill-defined (zero length, non-unit direction, bad arc) or starts wrong."""


class OptionError(RedundantTocError):
    """A command-line option or API argument is out of range (grid size, frame rate, gains)."""


class ConstraintError(RedundantTocError):
    """A constraint is ill-defined (wrong number of values, non-positive or non-finite limits)."""


class OutputError(RedundantTocError):
    """An output file cannot be written (a folder in the way, no permission, disk full)."""


class InfeasibleError(RedundantTocError):
    """The problem is well formed but cannot be solved as posed."""

    exit_code = EXIT_INFEASIBLE


class ClusterError(RedundantTocError):
    """A Dask cluster fails a search that had started: its scheduler or its last worker went
    away, or no candidate finished within the task time-out (an unreachable, foreign or empty
    scheduler at the start is an :class:`OptionError`)."""

    exit_code = EXIT_INFEASIBLE


class WorkspaceError(InfeasibleError):
    """The task path leaves the arm's reach."""


class SingularConfigurationError(InfeasibleError):
    """The joint path comes too near a kinematic singularity."""


class JointLimitError(InfeasibleError):
    """The joint path drives a joint past its range."""


class TorqueInfeasibleError(InfeasibleError):
    """The torque limits cannot move (or hold) the arm along the path.

    Args:
        message: the message.
        s_m: the path end where it happens.
        q_rad: the joint angles there, if known.
        failure: "hold", "start" or "stop" (what the limits cannot do at rest there).
        row: 0-based row (joint) whose torque at rest is farthest outside its bounds.
        holding: that row's torque at rest (its c), N*m.
        bounds: its (lo, hi) there, N*m.
    """

    def __init__(self, message: str, *, s_m: float | None = None, q_rad=None,
                 joint: str | None = None, constraint: str | None = None,
                 failure: str | None = None, row: int | None = None,
                 holding: float | None = None, bounds: tuple[float, float] | None = None) -> None:
        super().__init__(message, s_m=s_m, q_rad=q_rad, joint=joint, constraint=constraint)
        self.failure, self.row, self.holding, self.bounds = failure, row, holding, bounds


class SolverError(InfeasibleError):
    """The time-optimal solver cannot produce a parameterization for this path."""


class LimitsExceededError(SolverError):
    """A solved motion exceeds one of its limits by more than the tolerance where it is checked
    (at the controller's rate, at the path's own breakpoints and knots, at the profile's switch
    and grid points, or as the controller sees the stream): the result is refused, never
    returned.

    Args:
        message: the message.
        s_m: where along the path the limit is exceeded most, in the path's unit.
        q_rad: the joint angles there, rad.
        joint: the joint whose row is exceeded most, if the constraint has one row per joint.
        constraint: the constraint's ``kind`` ("torque", "joint_velocity", ...).
        t_s: when the motion passes there, s.
        ratio: |value - mid| / half-width there (1 at the bound).
        solver: the solver that made the motion ("bobrow", "slp", "toppra").
    """

    def __init__(self, message: str, *, s_m: float | None = None, q_rad=None,
                 joint: str | None = None, constraint: str | None = None,
                 t_s: float | None = None, ratio: float | None = None,
                 solver: str | None = None) -> None:
        super().__init__(message, s_m=s_m, q_rad=q_rad, joint=joint, constraint=constraint)
        self.t_s = None if t_s is None else float(t_s)
        self.ratio = None if ratio is None else float(ratio)
        self.solver = solver


class NeedsMultipleSwitchingError(SolverError):
    """A phase-plane curve meets the maximum velocity curve before the curves cross."""


class BoundarySpeedError(InfeasibleError):
    """A boundary state of the motion cannot be kept: a start or end path speed above the speed
    limit there, a start speed from which the arm cannot slow to the end speed within the path,
    or a state to re-time or stop from that lies off the path or above its speed limit.

    Attributes:
        end: "start", "end" or "state" (a state inside the path).
        sd_m_per_s: the speed asked for, m/s (None when it was not a number).
        limit_m_per_s: the largest admissible speed there, m/s, when known (for
            ``"cannot_reach"`` the largest the arm can reach).
        reason: "above_limit" (above the speed limit there), "cannot_slow" (the arm cannot brake
            from it to the end speed, or to rest, within the path), "cannot_reach" (the end
            speed is out of reach), "off_path" or "leaves_limits" (braking leaves the limits).
    """

    def __init__(self, message: str, *, s_m: float | None = None, q_rad=None,
                 end: str | None = None, sd_m_per_s: float | None = None,
                 limit_m_per_s: float | None = None, reason: str | None = None) -> None:
        super().__init__(message, s_m=s_m, q_rad=q_rad)
        self.end, self.sd_m_per_s, self.limit_m_per_s = end, sd_m_per_s, limit_m_per_s
        self.reason = reason


class ObstacleSpecError(RedundantTocError):
    """An obstacle is ill-defined (bad centre, radius, weights, powers or beta)."""


class ObstacleError(InfeasibleError):
    """An obstacle makes the problem unsolvable as posed (on the path, on a joint, unclearable)."""


class CollisionError(ObstacleError):
    """A motion brings a link onto an obstacle (negative clearance)."""


class ClearanceMarginError(ObstacleError):
    """A candidate of the redundancy search brings a link closer to an obstacle than the
    search's clearance margin (``clearance_m`` the smallest clearance, ``margin_m`` the margin)."""

    def __init__(self, message: str, *, clearance_m: float, margin_m: float) -> None:
        super().__init__(message)
        self.clearance_m, self.margin_m = clearance_m, margin_m


class TrackingError(InfeasibleError):
    """A joint path leaves its task path by more than the tolerance (``error`` in m, or rad for
    the orientation of a pose task)."""

    def __init__(self, message: str, *, error: float) -> None:
        super().__init__(message)
        self.error = error


def fmt_q(q) -> str:
    """Joint angles as ``(a, b, c) rad`` for messages."""
    return "(" + ", ".join(f"{x:.4f}" for x in np.asarray(q, dtype=float)) + ") rad"
