"""One candidate of the search: its problem, its joint path, its time-optimal duration.

:func:`evaluate` is what the workers run. It is a plain function of picklable arguments (the
space, which carries the problem, the settings and x), so that a local process pool and a Dask
cluster run the very same code; a worker builds the arm once and keeps it
(:data:`_ROBOTS`). A candidate is feasible when its joint path is built (the path tracked, every
joint in range, away from singularities, no link on an obstacle), its links keep
``clearance_margin`` from every obstacle, and the time-optimal solve succeeds with every torque
within its limits (the arm can be held along the whole path); otherwise the refusal's class and
message are recorded and the candidate is never chosen. A candidate's duration is the
phase-plane solution on the search grid, within its limits at every grid point; the winner is
re-solved on the problem's own grid and checked at 1 kHz (:mod:`.report`).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..errors import ClearanceMarginError, RedundantTocError, TrackingError
from .settings import SearchSettings

#: a candidate whose tracking error exceeds this is infeasible, m (rad for a pose task's
#: orientation)
TRACKING_TOLERANCE_M = 1e-6
#: objective value of an infeasible candidate, s, before the distance term: above any
#: time-optimal duration this package plans
PENALTY_S = 1e6
#: arms kept per worker thread (a Dask worker runs several threads; an arm's Pinocchio data is
#: not shared between them), by the problem's robot keys
_LOCAL = threading.local()


@dataclass(frozen=True)
class Evaluation:
    """What one candidate gave.

    Attributes:
        x: (d,) its coordinates (the space's x0 for the problem as given).
        duration_s: its time-optimal duration on the search grid, s (nan when infeasible).
        refusal: the class of the refusal ("" when feasible).   message: its message.
        min_clearance_m: smallest clearance from any obstacle, m (nan without obstacles or
            before the joint path exists).
        wall_time_s: the evaluation's wall time, s (recorded only; the search never uses it).
        generation: the optimizer's generation that asked for it (0: the problem as given and
            the space's starting point).
        given: whether it is the problem as given (evaluated as written, not through the space).
    """

    x: tuple[float, ...]
    duration_s: float
    refusal: str = ""
    message: str = ""
    min_clearance_m: float = math.nan
    wall_time_s: float = 0.0
    generation: int = 0
    given: bool = False

    @property
    def feasible(self) -> bool:
        return not self.refusal


def robot_for(problem):
    """The problem's arm, built once per worker thread."""
    from ..pipeline import make_robot

    robots = _LOCAL.__dict__.setdefault("robots", {})
    key = (problem.urdf, str(problem.folder), problem.tip_frame, problem.task_axes, problem.task,
           problem.locked_joints, problem.link_radii)
    if key not in robots:
        robots[key] = make_robot(problem)
    return robots[key]


def candidate_parts(problem, robot):
    """The parts of a candidate's problem (:func:`~redundant_toc.pipeline.build`) and its
    smallest clearance from the obstacles (m, nan without any).

    Raises:
        RedundantTocError: the candidate is infeasible before any timing.
    """
    from ..pipeline import build

    parts = build(problem, robot=robot, progress=False)
    clearance = math.nan
    if parts.avoidance is not None and parts.avoidance.clearance is not None:
        clearance = float(parts.avoidance.clearance.min_clearance_m)
    path = parts.joint_path
    for error, unit in ((getattr(path, "max_task_error_m", 0.0), "m"),
                        (getattr(path, "max_orientation_error_rad", None) or 0.0, "rad")):
        if error > TRACKING_TOLERANCE_M:
            raise TrackingError(
                f"the joint path leaves the task path by {error:.3g} {unit} (tolerance "
                f"{TRACKING_TOLERANCE_M:g} {unit})", error=error)
    return parts, clearance


def evaluate(space, settings: SearchSettings, x, given: bool = False) -> Evaluation:
    """Build and time the candidate x of ``space``, or with ``given`` the problem as given (a
    worker's whole job)."""
    from ..constraints.base import third_order
    from ..jerk_limited import jerk_limited_profile, second_order_bound
    from ..solver import solve_profile

    t0 = time.perf_counter()
    x = tuple(float(v) for v in np.asarray(x, dtype=float).ravel())
    clearance = math.nan
    try:
        robot = robot_for(space.base)
        problem = space.base if given else space.problem(np.asarray(x))
        parts, clearance = candidate_parts(problem, robot)
        if clearance < settings.clearance_margin:
            raise ClearanceMarginError(
                f"a link comes within {clearance:.4f} m of an obstacle, below the margin "
                f"{settings.clearance_margin:g} m", clearance_m=clearance,
                margin_m=settings.clearance_margin)
        if third_order(parts.constraints):   # jerk or torque-rate limits: the third-order time
            lower = second_order_bound(robot, parts.joint_path, parts.constraints,
                                       settings.grid_points)
            _, profile = jerk_limited_profile(robot, parts.joint_path, parts.constraints,
                                              settings.grid_points, lower)
        else:
            _, profile = solve_profile(robot, parts.joint_path, parts.constraints,
                                       settings.grid_points)
        duration = float(profile.duration_s)
    except RedundantTocError as exc:
        return Evaluation(x, math.nan, type(exc).__name__, _short(str(exc)), clearance,
                          time.perf_counter() - t0, given=given)
    return Evaluation(x, duration, "", "", clearance, time.perf_counter() - t0, given=given)


def _short(text: str, limit: int = 300) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def penalty(e: Evaluation, x0, scale) -> float:
    """The objective value of a candidate: its duration (s) when feasible; otherwise
    :data:`PENALTY_S` (1 + |x - x0|), the distance in the box scaled by ``scale``: above every
    feasible duration, and lower nearer the problem as given, which leads the optimizer back
    toward admissible ground."""
    if e.feasible:
        return e.duration_s
    return PENALTY_S * (1.0 + float(np.linalg.norm((np.asarray(e.x) - x0) / scale)))
