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

import copy
import csv
import io
import math
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InfeasibleError, RedundantTocError
from ..output import write_atomic
from ..pipeline import Solution
from ..problem import Problem
from ..resources import ROBOT_DATA_PREFIX, models_dir, resolve_urdf
from ..simulation import SimulationMode, SimulationResult
from ..simulation import simulate as run_simulation
from .optimize import SearchResult

#: toppra's grid in the winner's check
TOPPRA_CHECK_GRID = 4000


@dataclass(frozen=True)
class Verification:
    """The winner, and the problem as given, solved and checked.

    Attributes:
        problem: the winner's problem.
        winner: its solution (:func:`~redundant_toc.pipeline.solve`).
        baseline: the given problem's solution, or None when it is refused.
        baseline_refusal: the given problem's refusal ("Class: message"), or "".
        pseudoinverse: the pseudoinverse from the given start, when the given problem resolves
            its redundancy otherwise (None when it does not, or when that is refused:
            ``pseudoinverse_refusal``).
        constant_ours_s, constant_toppra_s: the winner's joint path under constant limits +/-T,
            our solver on the problem's grid and toppra on :data:`TOPPRA_CHECK_GRID`, s.
        simulation: the open-loop run of the winner's torques (None without a task path or
            when not asked for).
    """

    problem: Problem
    winner: Solution
    baseline: Solution | None
    baseline_refusal: str
    pseudoinverse: Solution | None
    pseudoinverse_refusal: str
    constant_ours_s: float
    constant_toppra_s: float
    simulation: SimulationResult | None

    @property
    def toppra_difference(self) -> float:
        """|ours - toppra| / toppra under constant limits."""
        return abs(self.constant_ours_s - self.constant_toppra_s) / self.constant_toppra_s


def no_winner(result: SearchResult) -> InfeasibleError:
    """The error of a search in which no candidate was feasible, the refusals counted."""
    counts = ", ".join(f"{n} {name}" for name, n in sorted(result.refusals.items()))
    return InfeasibleError(
        f"no candidate of the {result.space.name} search was feasible ({counts}) in "
        f"{len(result.evaluations)} evaluations; the problem as given is refused too: "
        f"{result.baseline.message}"
    )


def winner_problem(result: SearchResult) -> Problem:
    """The best candidate's problem (the problem as given when it is the best).

    Raises:
        InfeasibleError: no candidate was feasible (:func:`no_winner`).
    """
    best = result.best
    if best is None:
        raise no_winner(result)
    return result.space.base if best.given else result.space.problem(best.x)


def verify_winner(result: SearchResult, simulate: bool = True) -> Verification:
    """Solve, check and simulate the winner (see the module docstring).

    Raises:
        InfeasibleError: no candidate was feasible.
        RedundantTocError: the winner is refused when solved on the problem's grid.
    """
    from ..compare import constant_parts
    from ..pipeline import build, solve
    from .evaluate import robot_for

    problem = winner_problem(result)
    robot = robot_for(problem)
    parts = build(problem, robot=robot, progress=False)
    winner = solve(problem, parts=parts)
    base = result.space.base
    assert result.best is not None  # winner_problem raised otherwise
    baseline, refusal = (winner, "") if result.best.given else _solved(base, robot)
    pinv, pinv_refusal = None, ""
    if base.resolution_method != "pseudoinverse":
        pinv, pinv_refusal = _solved(replace(base, resolution_method="pseudoinverse",
                                             avoidance={}), robot)
    const = constant_parts(parts)
    const_problem = _constant(problem)
    ours = solve(const_problem, parts=const, solver="bobrow")
    theirs = solve(const_problem, parts=const, solver="toppra", grid_points=TOPPRA_CHECK_GRID)
    sim = None
    if simulate and parts.task_path is not None:
        sim = run_simulation(winner.trajectory, parts.task_path, SimulationMode.OPEN_LOOP)
    return Verification(problem, winner, baseline, refusal, pinv, pinv_refusal,
                        ours.report.duration_s, theirs.report.duration_s, sim)


def _solved(problem: Problem, robot) -> tuple[Solution | None, str]:
    """The problem solved, or None and its refusal ("Class: message")."""
    from ..pipeline import build, solve

    try:
        return solve(problem, parts=build(problem, robot=robot, progress=False)), ""
    except RedundantTocError as exc:
        return None, f"{type(exc).__name__}: {exc}"


def _constant(problem: Problem) -> Problem:
    return replace(problem, limits_kind="constant", coefficient=1.0)


# ------------------------------------------------------------------ files
#: the [redundancy] keys of each method (besides method itself and the pseudoinverse's options)
_METHOD_KEYS = {
    "pseudoinverse": (),
    "inverse_function": ("conditioning_threshold", "search_budget"),
    "null_space": ("null_space_gain", "objectives"),
    "null_space_spline": ("coefficients",),
}


def winner_toml(result: SearchResult, problem: Problem) -> str:
    """The winner's problem file: the given file's tables (as read at the start of the run:
    :attr:`Problem.document`) with the searched values set, the keys of another redundancy
    method dropped (``optimize`` checks that it loads back)."""
    base = result.space.base
    data = copy.deepcopy(base.document) if base.document is not None else {}
    arm = data.setdefault("robot", {})
    resolved = resolve_urdf(problem.urdf, base.folder)
    if not problem.urdf.startswith(ROBOT_DATA_PREFIX) and resolved.parent != models_dir():
        arm["urdf"] = str(resolved.resolve())  # a file: the winner file may live elsewhere
    limits = problem.joint_limits
    if limits is not None and Path(limits).parent != models_dir() / "limits":
        arm["joint_limits"] = str(Path(limits).resolve())  # a file, as the URDF
    if problem.package_dirs:  # absolute, as the URDF's
        arm["package_dirs"] = [str(Path(d).resolve()) for d in problem.package_dirs]
    data["name"] = f"{base.name} (optimized)"
    best, given = result.best, result.baseline
    assert best is not None  # the winner's problem is the best candidate's
    against = (f"{given.duration_s:.6f} s for the problem as given" if given.feasible else
               f"the problem as given refused ({given.refusal})")
    data["description"] = (
        f"written by redundant-toc optimize: the {result.space.name} search's best of "
        f"{len(result.evaluations)} candidates, {best.duration_s:.6f} s on its search grid, "
        f"against {against}"
    )
    data.setdefault("initial", {})["joint_angles"] = [float(v) for v in problem.joint_angles]
    red = data.setdefault("redundancy", {})
    method = problem.resolution_method
    for key in [k for keys in _METHOD_KEYS.values() for k in keys]:
        red.pop(key, None)
    if method != "pseudoinverse":
        red.pop("acceleration", None)  # the other methods always use the consistent q''
    red["method"] = method
    for key in _METHOD_KEYS[method]:
        if key in problem.avoidance:
            value = problem.avoidance[key]
            red[key] = [list(row) for row in value] if key == "coefficients" else (
                list(value) if isinstance(value, tuple) else value)
    for table, obs in zip(data.get("obstacles", []), problem.obstacles):
        for key in ("weights", "powers", "beta"):
            table.pop(key, None)
        if method == "inverse_function":
            # the winner's inverse function has every constant (given or found)
            assert obs.weights is not None and obs.powers is not None and obs.beta is not None
            table.update(weights=list(obs.weights), powers=list(obs.powers), beta=list(obs.beta))
    import tomli_w

    return (f"# {data['description']}\n# reproduce it: redundant-toc solve THIS_FILE\n"
            + tomli_w.dumps(data))


def evaluations_csv(result: SearchResult) -> str:
    """Every evaluation, one row each: index, generation, "given" (the problem as written, with
    the coordinates of x0) or "searched", the coordinates, duration (s), feasible, refusal
    class, smallest clearance (m), wall time (s), message."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["index", "generation", "candidate", *result.space.labels, "duration_s",
                     "feasible", "refusal", "min_clearance_m", "wall_time_s", "message"])
    for k, e in enumerate(result.evaluations):
        writer.writerow([k, e.generation, "given" if e.given else "searched",
                         *(repr(v) for v in e.x),
                         "" if math.isnan(e.duration_s) else repr(e.duration_s),
                         int(e.feasible), e.refusal,
                         "" if math.isnan(e.min_clearance_m) else repr(e.min_clearance_m),
                         f"{e.wall_time_s:.4f}", e.message])
    return out.getvalue()


def write_text(path: Path | str, text: str) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def summary(result: SearchResult, check: Verification | None) -> dict:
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
        w = check.winner.report
        assert result.best is not None  # a check is of the best candidate
        given = None if check.baseline is None else check.baseline.report.duration_s
        sim = check.simulation
        out.update({
            "grid_points": w.grid_points,
            "given_duration_s": given,
            "given_refusal_on_its_grid": check.baseline_refusal or None,
            "pseudoinverse_duration_s": (None if check.pseudoinverse is None else
                                         check.pseudoinverse.report.duration_s),
            "pseudoinverse_refusal": check.pseudoinverse_refusal or None,
            "best_duration_s": w.duration_s,
            "improvement": None if given is None else 1.0 - w.duration_s / given,
            "best_is_given": result.best.given,
            "best_max_ratio": w.max_torque_ratio,
            "best_max_velocity_ratio": w.max_velocity_ratio,
            "best_setting": result.space.describe(check.problem),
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

