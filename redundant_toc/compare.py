r"""Ours against toppra on the same joint path and the same RNEA, in one process.

Both solvers get the problem's joint path and constant torque limits (velocity-dependent limits
are replaced by constant +/-T, since toppra cannot take them). Each solve is repeated and the
median wall time is reported; the time includes evaluating the path dynamics (RNEA on the grid)
for both solvers.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from .constraints.torque import ConstantTorqueLimits
from .dynamics import compute_path_dynamics
from .io.problem import Problem
from .pipeline import Parts, build
from .timing.bobrow import solve_bobrow
from .timing.phase_plane import PhasePlane
from .timing.result import BobrowOptions
from .timing.toppra_adapter import solve_toppra


@dataclass(frozen=True)
class SolverRun:
    """One solver's figures: duration (s), median solve time (s), grid size, repeats."""

    duration_s: float
    solve_time_s: float
    grid_points: int
    repeats: int

    def to_dict(self) -> dict:
        return {
            "duration_s": self.duration_s,
            "solve_time_s": self.solve_time_s,
            "grid_points": self.grid_points,
            "repeats": self.repeats,
        }


def constant_parts(parts: Parts) -> Parts:
    """The same parts with constant limits +/-T (T of the problem's limits)."""
    limits = parts.limits
    if isinstance(limits, ConstantTorqueLimits):
        return parts
    return replace(parts, limits=ConstantTorqueLimits(limits.T))


def run_bobrow(parts: Parts, grid_points: int, repeats: int = 5,
               options: BobrowOptions = BobrowOptions()) -> SolverRun:
    """Median time of path dynamics + phase-plane solve on ``grid_points`` points."""
    path, robot, constraints = parts.joint_path, parts.robot, parts.constraints
    times, duration = [], float("nan")
    for _ in range(repeats):
        t0 = time.perf_counter()
        dyn = compute_path_dynamics(robot, path, np.linspace(0.0, path.length, grid_points))
        duration = solve_bobrow(PhasePlane.from_constraints(constraints, dyn), options).duration_s
        times.append(time.perf_counter() - t0)
    return SolverRun(duration, statistics.median(times), grid_points, repeats)


def run_toppra(parts: Parts, grid_points: int, repeats: int = 5) -> SolverRun:
    """Median time of toppra (constraint evaluation + solve) on ``grid_points`` points."""
    times, duration = [], float("nan")
    for _ in range(repeats):
        res = solve_toppra(parts.robot, parts.joint_path, parts.constraints, grid_points)
        times.append(res.solve_time_s)
        duration = res.duration_s
    return SolverRun(duration, statistics.median(times), grid_points, repeats)


def compare(
    problem: Problem,
    bobrow_grid: int = 200,
    toppra_grid: int = 2000,
    repeats: int = 5,
    parts: Optional[Parts] = None,
) -> dict:
    """Both solvers on the problem's joint path with constant limits.

    Returns:
        ``{"name", "limits", "bobrow": {...}, "toppra": {...}, "duration_rel_diff",
        "time_ratio"}`` where time_ratio = bobrow time / toppra time.
    """
    parts = constant_parts(parts or build(problem))
    ours = run_bobrow(parts, bobrow_grid, repeats)
    theirs = run_toppra(parts, toppra_grid, repeats)
    return {
        "name": problem.name,
        "limits": "; ".join(c.describe() for c in parts.constraints),
        "bobrow": ours.to_dict(),
        "toppra": theirs.to_dict(),
        "duration_rel_diff": abs(ours.duration_s - theirs.duration_s) / theirs.duration_s,
        "time_ratio": ours.solve_time_s / theirs.solve_time_s,
    }
