r"""Seeded random problems on an arm, solved by our solver and by toppra on the same joint path.

Used by the robustness tests and ``scripts/robustness.py``. A case draws a start configuration
(uniform inside 90 % of the joint ranges, away from singularities), then a line (random direction,
length 0.05-1.0 m) or an arc (centre 0.08-0.6 m from the start in a random direction, random
signed angle, at most 1.2 m long), with constant torque limits. Cases whose joint path is refused
(reach, singularity, joint range) are drawn again; the outcome of the solvers is classified.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass

import numpy as np

from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.errors import RedundantTocError
from redundant_toc.model.robot import RobotModel
from redundant_toc.paths.task import ArcPath, LinePath, TaskPath
from redundant_toc.redundancy.pseudoinverse import resolve_pseudoinverse
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.toppra_adapter import solve_toppra


class Outcome(str, enum.Enum):
    """How a random case ended."""

    AGREE = "agree"  #: both solved, durations within the tolerance
    BOTH_REFUSED = "both_refused"  #: both refused it (each with its reason)
    DISAGREE = "disagree"  #: both solved, durations differ beyond the tolerance
    ONE_REFUSED = "one_refused"  #: one solved, the other refused
    FAILURE = "failure"  #: an exception outside the package's family, or a NaN


@dataclass(frozen=True)
class CaseResult:
    """One random case: inputs, both durations (NaN when refused), reasons, outcome, and the
    toppra grid that gave its duration."""

    seed: int
    description: str
    ours_s: float
    toppra_s: float
    rel_diff: float
    ours_error: str | None
    toppra_error: str | None
    outcome: Outcome
    switches: int
    wall_time_s: float
    toppra_grid: int
    path_refusals: tuple[str, ...] = ()


def random_path(robot: RobotModel, rng: np.random.Generator) -> tuple[np.ndarray, TaskPath]:
    """A start configuration and a task path from it (not yet checked for reach or singularity)."""
    lo, hi = robot.joints.lower_rad, robot.joints.upper_rad
    mid, half = 0.5 * (lo + hi), 0.45 * (hi - lo)
    while True:
        q0 = rng.uniform(mid - half, mid + half)
        if np.linalg.svd(robot.jacobian(q0), compute_uv=False)[-1] > 0.05:
            break
    p0 = robot.fk(q0)
    if rng.random() < 0.5:
        phi = rng.uniform(-math.pi, math.pi)
        return q0, LinePath(p0, [math.cos(phi), math.sin(phi)], rng.uniform(0.05, 1.0))
    phi = rng.uniform(-math.pi, math.pi)
    radius = rng.uniform(0.08, 0.6)
    center = p0 + radius * np.array([math.cos(phi), math.sin(phi)])
    max_angle = min(1.2 / radius, 1.9 * math.pi)
    angle = rng.uniform(0.2, 1.0) * max_angle * rng.choice([-1.0, 1.0])
    return q0, ArcPath(p0, center, angle)


def draw_case(robot: RobotModel, seed: int, max_draws: int = 200):
    """(q0, task path, joint path, refusals) for ``seed``: redrawn until the joint path is
    accepted; ``refusals`` lists the error class of every rejected draw (before either solver
    runs, so both would refuse it: reach, singularity, joint range)."""
    rng = np.random.default_rng(seed)
    refusals: list[str] = []
    for _ in range(max_draws):
        q0, task = random_path(robot, rng)
        try:
            return q0, task, resolve_pseudoinverse(robot, task, q0), tuple(refusals)
        except RedundantTocError as exc:
            refusals.append(type(exc).__name__)
    raise RuntimeError(f"seed {seed}: no acceptable path in {max_draws} draws")


def run_case(
    robot: RobotModel,
    seed: int,
    limits: ConstantTorqueLimits,
    ours_grid: int = 1000,
    toppra_grid: int = 2000,
    tolerance: float = 3e-3,
    toppra_refinements: tuple[int, ...] = (4, 10),
) -> CaseResult:
    """Solve one random case with both solvers and classify the outcome.

    toppra's first-order discretization converges like 1/N, slowly near singular configurations
    (large q''); when its duration on ``toppra_grid`` points is outside ``tolerance``, it is
    solved again on ``toppra_grid`` times each factor of ``toppra_refinements`` and the first grid
    that agrees (or the finest) is kept.
    """
    t0 = time.perf_counter()
    q0, task, path, refusals = draw_case(robot, seed)
    ours = theirs = float("nan")
    ours_err = theirs_err = None
    switches = 0
    failure = None
    try:
        dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, ours_grid))
        sol = solve_bobrow(PhasePlane(limits.rows(dyn)))
        ours, switches = sol.duration_s, len(sol.switches)
    except RedundantTocError as exc:
        ours_err = f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001 - classified, not hidden
        failure = f"ours raised {type(exc).__name__}: {exc}"
    grid_used = toppra_grid
    try:
        theirs = solve_toppra(robot, path, limits, toppra_grid).duration_s
        for factor in toppra_refinements:
            if not math.isfinite(ours) or abs(ours - theirs) <= tolerance * theirs:
                break
            grid_used = toppra_grid * factor
            theirs = solve_toppra(robot, path, limits, grid_used).duration_s
    except RedundantTocError as exc:
        theirs_err = f"{type(exc).__name__}: {exc}"
    except Exception as exc:  # noqa: BLE001
        failure = failure or f"toppra raised {type(exc).__name__}: {exc}"
    rel = abs(ours - theirs) / theirs if math.isfinite(ours) and math.isfinite(theirs) else float("nan")
    if failure is not None:
        outcome = Outcome.FAILURE
    elif ours_err is None and theirs_err is None:
        if not (math.isfinite(ours) and math.isfinite(theirs)):
            outcome, failure = Outcome.FAILURE, "NaN duration"
        else:
            outcome = Outcome.AGREE if rel <= tolerance else Outcome.DISAGREE
    elif ours_err is not None and theirs_err is not None:
        outcome = Outcome.BOTH_REFUSED
    else:
        outcome = Outcome.ONE_REFUSED
    return CaseResult(
        seed=seed,
        description=f"q0 = {np.round(q0, 3).tolist()} rad, {task.describe()}",
        ours_s=ours,
        toppra_s=theirs,
        rel_diff=rel,
        ours_error=ours_err or failure,
        toppra_error=theirs_err,
        outcome=outcome,
        switches=switches,
        wall_time_s=time.perf_counter() - t0,
        toppra_grid=grid_used,
        path_refusals=refusals,
    )
