"""After the search: the winner verified, written as a problem file, every evaluation as a table.

Verification re-solves the winner as ``solve`` would (the problem's own grid and solver, every
constraint checked at 1 kHz), solves its joint path again with constant limits +/-T by our solver
and by toppra (the independent check; toppra takes no velocity-dependent limits), and simulates
the planned torques open loop with the forward dynamics.

The winner's problem file is the given file with what the space searched spelled out
(``initial.joint_angles``, ``redundancy.method`` and ``redundancy.coefficients``, the obstacle
constants, ``redundancy.null_space_gain``), every float written exactly (shortest round-trip
form), so that ``redundant-toc solve WINNER.toml`` reproduces the winner.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ..errors import InfeasibleError
from ..io.output import write_atomic
from ..io.problem import Problem
from ..io.resources import ROBOT_DATA_PREFIX, models_dir
from .optimize import SearchResult

#: toppra's grid in the winner's check
TOPPRA_CHECK_GRID = 4000


@dataclass
class Verification:
    """The winner, and the problem as given, solved and checked.

    Attributes:
        problem: the winner's problem.
        winner: its solution (``pipeline.solve``).   baseline: the given problem's.
        constant_ours_s, constant_toppra_s: the winner's joint path under constant limits +/-T,
            our solver on the problem's grid and toppra on :data:`TOPPRA_CHECK_GRID`, s.
        simulation: the open-loop run of the winner's torques.
    """

    problem: Problem
    winner: object
    baseline: object
    constant_ours_s: float
    constant_toppra_s: float
    simulation: object

    @property
    def toppra_difference(self) -> float:
        """|ours - toppra| / toppra under constant limits."""
        return abs(self.constant_ours_s - self.constant_toppra_s) / self.constant_toppra_s


def winner_problem(result: SearchResult) -> Problem:
    """The best candidate's problem.

    Raises:
        InfeasibleError: no candidate was feasible.
    """
    best = result.best
    if best is None:
        counts = ", ".join(f"{n} {name}" for name, n in sorted(result.refusals.items()))
        raise InfeasibleError(
            f"no candidate of the {result.space.name} search was feasible ({counts}) in "
            f"{len(result.evaluations)} evaluations; the given problem is refused too: "
            f"{result.baseline.message}"
        )
    return result.space.problem(best.x)


def verify(result: SearchResult, simulate: bool = True) -> Verification:
    """Solve, check and simulate the winner (see the module docstring)."""
    from ..compare import constant_parts
    from ..pipeline import build, solve
    from .evaluate import robot_for

    problem = winner_problem(result)
    robot = robot_for(problem)
    parts = build(problem, robot=robot)
    winner = solve(problem, parts=parts)
    baseline = solve(result.space.base, parts=build(result.space.base, robot=robot))
    const = constant_parts(parts)
    const_problem = _constant(problem)
    ours = solve(const_problem, parts=const, solver="bobrow")
    theirs = solve(const_problem, parts=const, solver="toppra", grid_points=TOPPRA_CHECK_GRID)
    sim = None
    if simulate and parts.task_path is not None:
        from ..simulation import SimulationMode
        from ..simulation import simulate as run

        sim = run(winner.trajectory, parts.task_path, SimulationMode.OPEN_LOOP)
    return Verification(problem, winner, baseline, ours.report.duration_s,
                        theirs.report.duration_s, sim)


def _constant(problem: Problem) -> Problem:
    from dataclasses import replace

    return replace(problem, limits_kind="constant", coefficient=1.0)


# ------------------------------------------------------------------ files
def winner_toml(result: SearchResult, problem: Problem) -> str:
    """The winner's problem file: the given file's tables with the searched values set."""
    base = result.space.base
    data = tomllib.loads(base.source.read_text(encoding="utf-8")) if base.source else {}
    arm = data.setdefault("robot", {})
    urdf = str(arm.get("urdf", problem.urdf))
    shipped = (models_dir() / f"{urdf}.urdf").is_file() and "/" not in urdf
    if not shipped and not urdf.startswith(ROBOT_DATA_PREFIX) and base.folder is not None:
        arm["urdf"] = str((base.folder / urdf).resolve())  # the winner file may live elsewhere
    data["name"] = f"{base.name} (optimized)"
    best = result.best
    data["description"] = (
        f"written by redundant-toc optimize: the {result.space.name} search's best of "
        f"{len(result.evaluations)} candidates, {best.duration_s:.6f} s on its search grid "
        f"against {result.baseline.duration_s:.6f} s for the problem as given"
    )
    data.setdefault("initial", {})["joint_angles"] = [float(v) for v in problem.joint_angles]
    red = data.setdefault("redundancy", {})
    red["method"] = problem.resolution_method
    for key, value in problem.avoidance.items():
        red[key] = [list(row) for row in value] if key == "coefficients" else (
            list(value) if isinstance(value, tuple) else value)
    if problem.obstacles:
        tables = data.get("obstacles", [])
        for table, obs in zip(tables, problem.obstacles):
            if obs.has_constants:
                table.update(weights=list(obs.weights), powers=list(obs.powers),
                             beta=list(obs.beta))
    import tomli_w

    header = (f"# {data['description']}\n# reproduce it: redundant-toc solve THIS_FILE\n")
    return header + tomli_w.dumps(data)


def evaluations_csv(result: SearchResult) -> str:
    """Every evaluation, one row each: index, generation, the coordinates, duration (s),
    feasible, refusal class, smallest clearance (m), wall time (s), message."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["index", "generation", *result.space.labels, "duration_s", "feasible",
                     "refusal", "min_clearance_m", "wall_time_s", "message"])
    for k, (e, g) in enumerate(zip(result.evaluations, result.generation)):
        writer.writerow([k, g, *(repr(v) for v in e.x),
                         "" if math.isnan(e.duration_s) else repr(e.duration_s),
                         int(e.feasible), e.refusal,
                         "" if math.isnan(e.min_clearance_m) else repr(e.min_clearance_m),
                         f"{e.wall_time_s:.4f}", e.message])
    return out.getvalue()


def write_text(path: Path | str, text: str) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def summary(result: SearchResult, check: Optional[Verification]) -> dict:
    """The JSON of ``optimize``."""
    best = result.best
    base = result.baseline
    out = {
        "name": result.space.base.name,
        "space": result.space.name,
        "dimensions": result.space.dim,
        "settings": result.settings.to_dict(),
        "optimizer": result.optimizer,
        "executor": result.executor,
        "evaluations": len(result.evaluations),
        "feasible_evaluations": sum(e.feasible for e in result.evaluations),
        "refusals": result.refusals,
        "search_wall_time_s": result.wall_time_s,
        "search_grid_points": result.settings.grid_points,
        "given_duration_search_grid_s": None if not base.feasible else base.duration_s,
        "given_refusal": base.refusal or None,
        "best_duration_search_grid_s": None if best is None else best.duration_s,
        "best_index": result.best_index,
        "best_x": None if best is None else list(best.x),
        "best_x_labels": list(result.space.labels),
    }
    if check is not None:
        w, b = check.winner.report, check.baseline.report
        sim = check.simulation
        out.update({
            "grid_points": w.grid_points,
            "given_duration_s": b.duration_s,
            "best_duration_s": w.duration_s,
            "improvement": 1.0 - w.duration_s / b.duration_s,
            "best_max_ratio": w.max_torque_ratio,
            "best_max_velocity_ratio": getattr(w, "max_velocity_ratio", None),
            "best_setting": result.space.describe(result.best.x),
            "check_constant_limits": {
                "ours_s": check.constant_ours_s, "toppra_s": check.constant_toppra_s,
                "toppra_grid_points": TOPPRA_CHECK_GRID,
                "relative_difference": check.toppra_difference,
            },
            "simulation_open_loop": None if sim is None else {
                "max_joint_error_rad": sim.max_joint_error_rad,
                "max_path_deviation_m": sim.max_path_deviation_m,
                "final_position_error_m": sim.final_position_error_m,
            },
            "best_report": w.to_dict(),
        })
    return out


def optimize(problem: Problem, settings=None, executor=None, progress: Optional[bool] = None,
             check: bool = True):
    """Search a problem's redundancy for the shortest time-optimal motion, and verify the winner:
    what ``redundant-toc optimize`` does, without the files.

    Args:
        problem: the problem (:func:`~redundant_toc.load_problem`).
        settings: a :class:`~.settings.SearchSettings` (default: the problem's [search] table,
            else the defaults).
        executor: where candidates are evaluated (:func:`~.executors.make_executor`; default
            this process). A process pool starts its workers with "spawn": call this under
            ``if __name__ == "__main__":`` in a script, as concurrent.futures requires.
        progress: progress bar on stderr (None: on a terminal only).
        check: verify the winner (:func:`verify`).

    Returns:
        (SearchResult, Verification or None).

    Raises:
        RedundantTocError: the problem or the space is refused; InfeasibleError when no
            candidate is feasible (with ``check``).
    """
    from ..pipeline import build
    from .optimize import search
    from .settings import SearchSettings
    from .spaces import make_space

    settings = settings or problem.search or SearchSettings()
    parts = build(problem)
    space = make_space(problem, parts.robot, parts.task_path, settings)
    result = search(space, settings, executor, progress)
    return result, (verify(result) if check else None)
