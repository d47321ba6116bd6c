"""The search: a seeded, bounded, gradient-free optimizer over a space, evaluated in parallel.

The optimizer works on the space's box scaled to [0, 1]^d and sees a candidate's time-optimal
duration, or for an infeasible one a penalty above every feasible duration
(:func:`~.evaluate.penalty`). The problem as given is evaluated first, as written (candidate 0),
then the space's point x0 that stands for it (the seed of the optimizer); the winner is the
shortest feasible candidate of all, so it is never slower than the problem as given. Candidates
are evaluated a generation at a time through the executor, in order; an x evaluated before is not
evaluated again. Two optimizers:

- ``"cma"``: CMA-ES (the ``cma`` package) from x0 with the space's initial step (a quarter of
  the box; 0.02 of it for the null space), bounded by its boundary transformation, seeded; the
  default.
- ``"differential_evolution"``: scipy's, with x0 in its initial population, ``deferred``
  updating (a generation is evaluated at once), seeded, no polishing; the default for a
  one-dimensional space.

The budget counts the candidates evaluated; a generation that would exceed it is not started, and
a budget below the first generation is refused (:func:`minimum_budget`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from ..errors import OptionError, RedundantTocError
from ..progress import progress_bar
from .evaluate import Evaluation, evaluate, penalty
from .executors import Executor, SerialExecutor
from .settings import OPTIMIZERS, SearchSettings
from .spaces import SearchSpace

#: differential evolution's population, a multiple of the dimension (scipy's popsize)
DE_POPSIZE = 10
#: seeds of the cma package: 0 means "from the clock", so ours are shifted by this
_CMA_SEED_OFFSET = 1


@dataclass
class SearchResult:
    """Every candidate the search evaluated, and the best.

    Attributes:
        space: the space searched.   settings: the settings.
        evaluations: every candidate, in the order evaluated (the problem as given first).
        optimizer: the optimizer used.   executor: what evaluated them.
        wall_time_s: the search's wall time, s.
    """

    space: SearchSpace
    settings: SearchSettings
    evaluations: list[Evaluation] = field(default_factory=list)
    optimizer: str = ""
    executor: str = ""
    wall_time_s: float = 0.0

    @property
    def baseline(self) -> Evaluation:
        """The problem as given."""
        return self.evaluations[0]

    @property
    def best_index(self) -> int | None:
        """Index of the shortest feasible candidate (the first of equals), or None."""
        best = None
        for k, e in enumerate(self.evaluations):
            if e.feasible and (best is None or e.duration_s < self.evaluations[best].duration_s):
                best = k
        return best

    @property
    def best(self) -> Evaluation | None:
        k = self.best_index
        return None if k is None else self.evaluations[k]

    def trace(self) -> list[tuple]:
        """(x, duration or None, refusal, message) of every candidate in order: what must not
        depend on the executor (a refused duration is nan, and nan != nan, hence None)."""
        return [(e.x, None if e.refusal else e.duration_s, e.refusal, e.message)
                for e in self.evaluations]

    @property
    def refusals(self) -> dict[str, int]:
        """How many candidates each refusal class rejected."""
        out: dict[str, int] = {}
        for e in self.evaluations:
            if not e.feasible:
                out[e.refusal] = out.get(e.refusal, 0) + 1
        return out


class _Objective:
    """Evaluates generations through the executor, records them, returns the objective values."""

    def __init__(self, space, settings, executor, bar, result) -> None:
        self.space, self.settings, self.executor = space, settings, executor
        self.bar, self.result = bar, result
        self.width = np.where(space.upper > space.lower, space.upper - space.lower, 1.0)
        self.memo: dict[tuple, Evaluation] = {}
        self.generation = 0

    def natural(self, y) -> np.ndarray:
        return self.space.lower + np.clip(np.asarray(y, dtype=float), 0.0, 1.0) * self.width

    def record(self, evaluations) -> None:
        for e in evaluations:
            self.result.evaluations.append(replace(e, generation=self.generation))
        self.bar.update(len(evaluations))
        best = self.result.best
        if best is not None:
            self.bar.set_postfix_str(f"best {best.duration_s:.6f} s", refresh=False)

    def given(self) -> None:
        """The problem as given, as written (candidate 0)."""
        self.record(self.executor.map(partial(evaluate, self.space, self.settings, given=True),
                                      [tuple(self.space.x0)]))

    def __call__(self, ys) -> list[float]:
        xs = [tuple(self.natural(y)) for y in ys]
        todo = list(dict.fromkeys(x for x in xs if x not in self.memo))
        done = self.executor.map(partial(evaluate, self.space, self.settings), todo)
        self.memo.update(zip(todo, done))
        self.record(done)
        self.generation += 1
        return [penalty(self.memo[x], self.space.x0, self.width) for x in xs]

    @property
    def used(self) -> int:
        return len(self.result.evaluations)


def choose_optimizer(settings: SearchSettings, dim: int) -> str:
    """The settings' optimizer, or the default: CMA-ES, differential evolution in one dimension.

    Raises:
        OptionError: an unknown one, or CMA-ES asked for a one-dimensional space.
    """
    optimizer = settings.optimizer or ("differential_evolution" if dim == 1 else "cma")
    if optimizer not in OPTIMIZERS:
        raise OptionError(f"search.optimizer must be one of {', '.join(OPTIMIZERS)}; got "
                          f"{optimizer!r}")
    if optimizer == "cma" and dim == 1:
        raise OptionError("CMA-ES (search.optimizer = \"cma\") takes two or more dimensions; "
                          "this space has one: use \"differential_evolution\"")
    return optimizer


def minimum_budget(optimizer: str, dim: int) -> int:
    """The smallest useful budget: the problem as given, x0 and one whole generation."""
    if optimizer == "cma":
        return 2 + 4 + int(3 * math.log(dim))  # CMA-ES's default population
    return 1 + DE_POPSIZE * dim  # x0 is in differential evolution's first population


def search(space: SearchSpace, settings: SearchSettings, executor: Executor | None = None,
           progress: bool | None = None) -> SearchResult:
    """Search ``space`` for the shortest feasible time-optimal duration.

    Args:
        space: the space (:func:`~.spaces.make_space`).
        settings: budget, seed, optimizer, grid.
        executor: where candidates are evaluated (default: this process).
        progress: progress bar on stderr (None: on a terminal only).

    Raises:
        OptionError: an unknown optimizer, or a budget below one generation.
    """
    optimizer = choose_optimizer(settings, space.dim)
    least = minimum_budget(optimizer, space.dim)
    if settings.budget < least:
        raise OptionError(
            f"a budget of {settings.budget} candidate(s) (search.budget, --budget) runs no "
            f"{optimizer} generation on this {space.dim}-dimensional space; give at least {least}"
        )
    executor = executor or SerialExecutor()
    result = SearchResult(space, settings, optimizer=optimizer, executor=executor.describe())
    t0 = time.perf_counter()
    bar = progress_bar(settings.budget, f"search {space.name}", "candidate", progress)
    objective = _Objective(space, settings, executor, bar, result)
    y0 = (space.x0 - space.lower) / objective.width
    try:
        objective.given()
        objective([y0])  # the space's point for it: the optimizer's seed
        if optimizer == "cma":
            _run_cma(objective, y0, settings, space.step)
        else:
            _run_de(objective, y0, settings, space.dim)
    finally:
        bar.close()
    result.wall_time_s = time.perf_counter() - t0
    return result


def _run_cma(objective: _Objective, y0: np.ndarray, settings: SearchSettings,
             step: float) -> None:
    import cma  # imported here: only this optimizer needs it

    es = cma.CMAEvolutionStrategy(
        list(y0), step,
        {"bounds": [0.0, 1.0], "seed": settings.seed + _CMA_SEED_OFFSET, "verbose": -9,
         "verb_log": 0, "verb_disp": 0, "maxfevals": settings.budget},
    )
    while not es.stop():
        ys = es.ask()
        if objective.used + len(ys) > settings.budget:
            break
        es.tell(ys, objective(ys))


def _run_de(objective: _Objective, y0: np.ndarray, settings: SearchSettings, dim: int) -> None:
    from scipy.optimize import (
        differential_evolution,  # imported here: only this one needs it
    )

    population = DE_POPSIZE * dim
    generations = (settings.budget - objective.used - population) // population
    if generations < 0:
        return

    def mapper(_func, ys):  # scipy's map-like "workers": one generation at once
        return objective([np.asarray(y) for y in ys])

    differential_evolution(
        lambda y: math.nan, [(0.0, 1.0)] * dim, x0=y0, seed=settings.seed,
        popsize=DE_POPSIZE, maxiter=int(generations), workers=mapper, updating="deferred",
        polish=False, init="latinhypercube",
    )


def optimize(problem, settings: SearchSettings | None = None,
             executor: Executor | None = None, progress: bool | None = None
             ) -> SearchResult:
    """Search a problem's redundancy for the shortest time-optimal motion: what
    ``redundant-toc optimize`` does before it verifies the winner
    (:func:`~.report.verify_winner`) and writes the files.

    Args:
        problem: the problem (:func:`~redundant_toc.load_problem`); it may itself be refused
            (a start that collides, ...): it is then candidate 0, refused like any other.
        settings: the settings (default: the problem's [search] table, else the defaults).
        executor: where candidates are evaluated (:func:`~.executors.make_executor`; default
            this process). A process pool starts its workers with "spawn": a script that makes
            one runs under ``if __name__ == "__main__":``, as concurrent.futures requires. On a
            Dask cluster every worker must find the problem's URDF at the same path.
        progress: progress bar on stderr (None: on a terminal only).

    Raises:
        RedundantTocError: the problem's arm, start or path is refused, or the space does not
            fit the problem.
    """
    from ..pipeline import build, task_path_of
    from .evaluate import robot_for
    from .spaces import make_space

    settings = settings or problem.search or SearchSettings()
    robot = robot_for(problem)
    task_path = None  # a joint_waypoints path: refused by make_space
    if problem.path.kind != "joint_waypoints":
        _, task_path, _ = task_path_of(problem, robot)
    tuned = None
    if settings.space == "obstacle_constants" and not all(
            o.has_constants for o in problem.obstacles):
        try:  # the constants the given problem's own search finds: the starting point
            tuned = build(problem, robot=robot, progress=progress).obstacles
        except RedundantTocError:
            tuned = None
    space = make_space(problem, robot, task_path, settings, tuned)
    return search(space, settings, executor, progress)
