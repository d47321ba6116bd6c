"""The search: a seeded, bounded, gradient-free optimizer over a space, evaluated in parallel.

The optimizer works on the space's box scaled to [0, 1]^d and sees a candidate's time-optimal
duration, or for an infeasible one a penalty above every feasible duration
(:func:`~.evaluate.penalty`). The problem as given (x0) is evaluated first and seeds the
optimizer, so the winner is never slower than it. Candidates are evaluated a generation at a time
through the executor, in order; an x evaluated before is not evaluated again. Two optimizers:

- ``"cma"``: CMA-ES (the ``cma`` package) from x0 with step 0.25 of the box, bounded by its
  boundary transformation, seeded; the default.
- ``"differential_evolution"``: scipy's, with x0 in its initial population, ``deferred``
  updating (a generation is evaluated at once), seeded, no polishing; the default for a
  one-dimensional space.

The budget counts the candidates evaluated; a generation that would exceed it is not started.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import partial
from typing import Optional

import numpy as np

from ..errors import OptionError
from ..progress import progress_bar
from .evaluate import Evaluation, evaluate, penalty
from .executors import Executor, SerialExecutor
from .settings import OPTIMIZERS, SearchSettings
from .spaces import SearchSpace

#: CMA-ES initial step, as a fraction of the box
CMA_STEP = 0.25
#: differential evolution's population, a multiple of the dimension (scipy's popsize)
DE_POPSIZE = 10
#: seeds of the cma package: 0 means "from the clock", so ours are shifted by this
_CMA_SEED_OFFSET = 1


@dataclass
class SearchResult:
    """Every candidate the search evaluated, and the best.

    Attributes:
        space: the space searched.   settings: the settings.
        evaluations: every candidate, in the order evaluated (the given problem first).
        generation: (len(evaluations),) the optimizer generation of each (0: the given one).
        optimizer: the optimizer used.   executor: what evaluated them.
        wall_time_s: the search's wall time, s.
    """

    space: SearchSpace
    settings: SearchSettings
    evaluations: list[Evaluation] = field(default_factory=list)
    generation: list[int] = field(default_factory=list)
    optimizer: str = ""
    executor: str = ""
    wall_time_s: float = 0.0

    @property
    def baseline(self) -> Evaluation:
        """The problem as given."""
        return self.evaluations[0]

    @property
    def best_index(self) -> Optional[int]:
        """Index of the shortest feasible candidate (the first of equals), or None."""
        best = None
        for k, e in enumerate(self.evaluations):
            if e.feasible and (best is None or e.duration_s < self.evaluations[best].duration_s):
                best = k
        return best

    @property
    def best(self) -> Optional[Evaluation]:
        k = self.best_index
        return None if k is None else self.evaluations[k]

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
        self.reference: Optional[float] = None
        self.generation = 0

    def natural(self, y) -> np.ndarray:
        return self.space.lower + np.clip(np.asarray(y, dtype=float), 0.0, 1.0) * self.width

    def __call__(self, ys) -> list[float]:
        xs = [tuple(self.natural(y)) for y in ys]
        todo = list(dict.fromkeys(x for x in xs if x not in self.memo))
        fn = partial(evaluate, self.space, self.settings)
        for x, e in zip(todo, self.executor.map(fn, todo)):
            self.memo[x] = e
            self.result.evaluations.append(e)
            self.result.generation.append(self.generation)
        if self.reference is None:
            base = self.result.evaluations[0]
            self.reference = base.duration_s if base.feasible else None
        self.generation += 1
        self.bar.update(len(todo))
        best = self.result.best
        if best is not None:
            self.bar.set_postfix_str(f"best {best.duration_s:.6f} s", refresh=False)
        return [penalty(self.memo[x], self.reference, self.space.x0, self.width) for x in xs]

    @property
    def used(self) -> int:
        return len(self.result.evaluations)


def search(space: SearchSpace, settings: SearchSettings, executor: Optional[Executor] = None,
           progress: Optional[bool] = None) -> SearchResult:
    """Search ``space`` for the shortest feasible time-optimal duration.

    Args:
        space: the space (:func:`~.spaces.make_space`).
        settings: budget, seed, optimizer, grid.
        executor: where candidates are evaluated (default: this process).
        progress: progress bar on stderr (None: on a terminal only).

    Raises:
        OptionError: an unknown optimizer.
    """
    optimizer = settings.optimizer or ("differential_evolution" if space.dim == 1 else "cma")
    if optimizer not in OPTIMIZERS:
        raise OptionError(f"search.optimizer must be one of {', '.join(OPTIMIZERS)}; got "
                          f"{optimizer!r}")
    executor = executor or SerialExecutor()
    result = SearchResult(space, settings, optimizer=optimizer, executor=executor.describe())
    t0 = time.perf_counter()
    bar = progress_bar(settings.budget, f"search {space.name}", "candidate", progress)
    objective = _Objective(space, settings, executor, bar, result)
    y0 = (space.x0 - space.lower) / objective.width
    try:
        objective([y0])  # the problem as given: evaluated first, seeds the optimizer
        if optimizer == "cma":
            _run_cma(objective, y0, settings)
        else:
            _run_de(objective, y0, settings, space.dim)
    finally:
        bar.close()
    result.wall_time_s = time.perf_counter() - t0
    return result


def _run_cma(objective: _Objective, y0: np.ndarray, settings: SearchSettings) -> None:
    import cma  # imported here: only this optimizer needs it

    es = cma.CMAEvolutionStrategy(
        list(y0) if y0.size > 1 else [float(y0[0])], CMA_STEP,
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
        polish=False, init="sobol" if _power_of_two(population) else "latinhypercube",
    )


def _power_of_two(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0
