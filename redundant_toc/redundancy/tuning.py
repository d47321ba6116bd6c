r"""Finding the constants of the inverse-kinematic function for the user (docs/theory.md §4.5).

The weights alpha, powers a and (beta1, beta2) that an obstacle table omits are searched for the
largest minimum clearance (over links, obstacles and the path) of the inverse-function joint path
(less :data:`TIE_BREAK_M` times its rms joint rate, which only separates near-ties),
among candidates that keep the path tracked (|fk - r| <= :data:`TRACKING_TOLERANCE_M`), the joints
in range and [J; grad F] well conditioned (the guards of :mod:`.inverse_function`); a candidate
that fails a guard scores below every admissible one.

The search is small and bounded (``budget`` joint-path integrations, at a looser ODE tolerance
than the final one):

1. seeds: the source's rule [§5.2.2.1], a = 1 and beta = 0 with every sign pattern of alpha
   (the source's alpha = (1, 1, -1) among them), then quasi-random (Sobol, seeded) candidates in
   the box alpha_i in [-1, 1], a_i in [0.25, 3] (log scale), beta scaled to F's size;
2. local refine: a (1+1) evolution strategy from the best candidate, step halved on failure.

Scale: F -> c F with beta -> c beta gives the same joint path, so alpha is kept in [-1, 1] and
beta1 = b1 F_s / L, beta2 = b2 F_s / L^2 with b in [-1, 1], F_s = sum |alpha_i| s_i(q0)^a_i and L
the path length. Only beta1 + beta2 summed over obstacles matter, so at most one obstacle's beta
is searched (the other omitted betas are set to 0).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import cast

import numpy as np

from ..errors import ObstacleError, RedundantTocError
from ..obstacles.clearance import clearance_on_grid
from ..obstacles.obstacle import Obstacle
from ..progress import progress_bar
from .inverse_function import DEFAULT_CONDITIONING_THRESHOLD, resolve_inverse_function
from .pseudoinverse import ResolutionOptions

#: a candidate must track the path within this, m
TRACKING_TOLERANCE_M = 1e-6

#: weight of the rms joint rate |q'| (rad/m) subtracted from a candidate's minimum clearance, m
#: per rad/m: it only breaks near-ties (when the clearance is limited by the start configuration,
#: many candidates reach it; the one with the calmest self-motion is kept)
TIE_BREAK_M = 1e-4

#: default number of joint-path integrations of the search (seeds + Sobol + refine)
DEFAULT_BUDGET = 80

#: score of a candidate that fails a guard, before the fraction of the path it covered is added
_FAILED = -10.0

_LOG2_POWER = (-2.0, np.log2(3.0))


@dataclass(frozen=True)
class TuningResult:
    """The constants chosen and what the search saw.

    Attributes:
        obstacles: the obstacles with every constant set (as given where given).
        score_m: the chosen candidate's score (minimum clearance on the search grid less the
            tie-break term), m.
        evaluations: joint paths integrated.   failed: how many failed a guard.
        searched: per obstacle, the names of the constants that were searched.
        wall_time_s: time the search took, s.
    """

    obstacles: tuple[Obstacle, ...]
    score_m: float
    evaluations: int
    failed: int
    searched: tuple[tuple[str, ...], ...]
    wall_time_s: float

    def to_dict(self) -> dict:
        return {
            "score_m": self.score_m,
            "evaluations": self.evaluations,
            "failed": self.failed,
            "searched": [list(x) for x in self.searched],
            "wall_time_s": self.wall_time_s,
        }


class ConstantSpace:
    """The searched constants as a vector x in [0, 1]^d and back to obstacles.

    Args:
        obstacles: the obstacles; the constants that are None are searched.
        links: number of link end points (n).
        P0: (n + 1, dim) the chain's points at q0, m (they size beta, see :meth:`F_scale`).
    """

    def __init__(self, obstacles: Sequence[Obstacle], links: int, P0: np.ndarray) -> None:
        self.obstacles = tuple(obstacles)
        self.links = links
        self.P0 = np.asarray(P0, dtype=float)
        self.slots: list[tuple[int, str]] = []  # (obstacle index, "weights"|"powers"|"beta")
        beta_taken = False
        for k, obs in enumerate(obstacles):
            if obs.weights is None:
                self.slots.append((k, "weights"))
            if obs.powers is None:
                self.slots.append((k, "powers"))
            if obs.beta is None and not beta_taken:
                self.slots.append((k, "beta"))
                beta_taken = True
        self.dim = sum(2 if what == "beta" else links for _, what in self.slots)

    def searched(self) -> tuple[tuple[str, ...], ...]:
        names: list[list[str]] = [[] for _ in self.obstacles]
        for k, what in self.slots:
            names[k].append(what)
        for k, obs in enumerate(self.obstacles):
            if obs.beta is None and "beta" not in names[k]:
                names[k].append("beta (set to 0: only the sum over obstacles matters)")
        return tuple(tuple(x) for x in names)

    def F_scale(self, obstacles: Sequence[Obstacle]) -> float:
        """F_s = sum over obstacles and link end points of |alpha_i| d_i(q0)^a_i (> 0)."""
        total = 0.0
        for obs in obstacles:
            assert obs.weights is not None and obs.powers is not None  # given or decoded
            dist = np.linalg.norm(self.P0[1:] - np.asarray(obs.center), axis=1)
            total += float(np.sum(np.abs(obs.weights) * dist ** np.asarray(obs.powers)))
        return max(total, 1e-9)

    def decode(self, x: np.ndarray, length: float) -> tuple[Obstacle, ...]:
        """Obstacles with the constants of x (beta sized by :meth:`F_scale`, L = ``length``)."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        values: dict[tuple[int, str], tuple] = {}
        pos = 0
        for k, what in self.slots:
            width = 2 if what == "beta" else self.links
            chunk = x[pos:pos + width]
            pos += width
            if what == "weights":
                values[(k, what)] = tuple(2.0 * chunk - 1.0)
            elif what == "powers":
                lo, hi = _LOG2_POWER
                values[(k, what)] = tuple(2.0 ** (lo + (hi - lo) * chunk))
            else:
                values[(k, what)] = tuple(2.0 * chunk - 1.0)  # scaled below
        out = []
        for k, obs in enumerate(self.obstacles):
            weights = values.get((k, "weights"), obs.weights)
            powers = values.get((k, "powers"), obs.powers)
            out.append(replace(obs, weights=weights, powers=powers,
                               beta=obs.beta if obs.beta is not None else (0.0, 0.0)))
        for k, what in self.slots:
            if what == "beta":
                b1, b2 = values[(k, what)]
                scale = self.F_scale(out)
                out[k] = replace(out[k], beta=(b1 * scale / length, b2 * scale / length**2))
        return tuple(out)

    def encode(self, obstacles: Sequence[Obstacle], length: float) -> np.ndarray:
        """x of obstacles whose constants are all given (clipped into the box: weights to
        [-1, 1], powers to [1/4, 3], beta to +/- F_s / L and F_s / L^2); the betas of all
        obstacles go, summed, into the one beta slot."""
        lo, hi = _LOG2_POWER
        # all given (the docstring)
        beta = np.sum([cast("tuple[float, float]", obs.beta) for obs in obstacles], axis=0)
        scale = self.F_scale(obstacles)
        x = []
        for k, what in self.slots:
            obs = obstacles[k]
            if what == "weights":
                x += list((np.asarray(obs.weights) + 1.0) / 2.0)
            elif what == "powers":
                assert obs.powers is not None  # all given (the docstring)
                x += list((np.log2(np.abs(obs.powers)) - lo) / (hi - lo))
            else:
                x += [(beta[0] * length / scale + 1.0) / 2.0,
                      (beta[1] * length**2 / scale + 1.0) / 2.0]
        return np.clip(np.array(x), 0.0, 1.0)

    def encode_rule(self, signs: Sequence[float]) -> np.ndarray:
        """x of the source's rule: alpha = signs, a = 1, beta = 0 in every searched slot."""
        x = []
        lo, hi = _LOG2_POWER
        for _, what in self.slots:
            if what == "weights":
                x += [(s + 1.0) / 2.0 for s in signs]
            elif what == "powers":
                x += [(0.0 - lo) / (hi - lo)] * self.links
            else:
                x += [0.5, 0.5]
        return np.array(x)


def tune_obstacle_constants(
    robot,
    chain,
    task_path,
    q0,
    obstacles: Sequence[Obstacle],
    options: ResolutionOptions = ResolutionOptions(),
    conditioning_threshold: float = DEFAULT_CONDITIONING_THRESHOLD,
    budget: int = DEFAULT_BUDGET,
    seed: int = 0,
    grid_points: int = 201,
    progress: bool | None = None,
) -> TuningResult:
    """Search the omitted weights, powers and beta for the largest minimum clearance.

    Args:
        robot: the arm (one degree of redundancy).   chain: its link chain.
        task_path: r(s) from fk(q0).   q0: (n,) start joint angles, rad.
        obstacles: obstacles; the constants they give are kept.
        options: the resolution options of the final joint path (the search integrates at
            rtol 1e-8 and checks tracking at :data:`TRACKING_TOLERANCE_M`).
        conditioning_threshold: smallest admissible kappa of [J; grad F].
        budget: number of candidate joint paths (at least 8).
        seed: seed of the Sobol sequence and of the refine steps.
        grid_points: s grid on which a candidate's clearance is measured.
        progress: draw a progress bar on stderr (None: only when stderr is a terminal).

    Returns:
        The chosen constants.

    Raises:
        ObstacleError: no candidate passes the guards (none keeps the path tracked, the joints in
            range and [J; grad F] well conditioned).
    """
    obstacles = tuple(obstacles)
    key = _search_key(robot, task_path, q0, obstacles, options, conditioning_threshold, budget,
                      seed, grid_points)
    if key in _FOUND:   # the search is deterministic: the same inputs find the same constants
        return _FOUND[key]
    found = _tune(robot, chain, task_path, q0, obstacles, options, conditioning_threshold,
                  budget, seed, grid_points, progress)
    if len(_FOUND) >= _FOUND_SIZE:
        _FOUND.pop(next(iter(_FOUND)))
    _FOUND[key] = found
    return found


#: constants found in this process, by what the search saw (a problem solved again -- the
#: winner check of a redundancy search, a re-run -- does not search again)
_FOUND: dict = {}
_FOUND_SIZE = 32


def _search_key(robot, task_path, q0, obstacles, options, *settings) -> tuple:
    """What the search depends on: the arm, the task path (its type, length, and r, v, w at 17
    points, to the bit), q0, the obstacles, the options and the search's own settings."""
    s = np.linspace(0.0, task_path.length, 17)
    samples = np.concatenate([np.ravel(task_path(s, k)) for k in range(3)])
    return (robot.cache_key, type(task_path).__name__, float(task_path.length),
            samples.tobytes(), np.asarray(q0, dtype=float).tobytes(), obstacles, options,
            settings)


def _tune(robot, chain, task_path, q0, obstacles, options, conditioning_threshold, budget,
          seed, grid_points, progress) -> TuningResult:
    start = time.perf_counter()
    space = ConstantSpace(obstacles, chain.links, chain.points(q0))
    if space.dim == 0:
        raise ValueError("nothing to search: every obstacle gives weights, powers and beta")
    budget = max(int(budget), 8)
    search_options = replace(options, rtol=max(options.rtol, 1e-8), atol=max(options.atol, 1e-10))
    s_grid = np.linspace(0.0, task_path.length, grid_points)

    failed = 0

    def score(x) -> float:
        nonlocal failed
        candidate = space.decode(x, task_path.length)
        try:
            jp = resolve_inverse_function(
                robot, task_path, q0, candidate, search_options, conditioning_threshold,
                check_points=grid_points, chain=chain,
            )
        except RedundantTocError as exc:
            failed += 1
            reached = getattr(exc, "s_m", None)
            return _FAILED + (0.0 if reached is None else reached / task_path.length)
        if jp.max_task_error_m > TRACKING_TOLERANCE_M:
            failed += 1
            return _FAILED
        q, clear = clearance_on_grid(chain, jp, candidate, s_grid)
        rate = np.gradient(q, s_grid, axis=0)
        return float(clear.min()) - TIE_BREAK_M * float(np.sqrt(np.mean(np.sum(rate**2, axis=1))))

    bar = progress_bar(budget, "obstacle constants", "path", progress)
    best_x, best = None, -np.inf
    done = 0

    def consider(x):
        nonlocal best_x, best, done
        value = score(x)
        done += 1
        if value > best:
            best_x, best = np.asarray(x, dtype=float), value
            if best > _FAILED + 1.0:
                bar.set_postfix_str(f"best clearance {best:.4f} m", refresh=False)
        bar.update(1)
        return value

    try:
        n = chain.links
        has_weights = any(what == "weights" for _, what in space.slots)
        patterns = (
            [p for p in itertools.product((1.0, -1.0), repeat=n) if p[0] > 0 or len(obstacles) > 1]
            if has_weights else [(1.0,) * n]
        )
        seeds = [space.encode_rule(p) for p in patterns][: budget // 2]
        global_count = max(budget * 3 // 5 - len(seeds), 0)
        from scipy.stats import qmc  # imported here: only this step needs it
        sobol = qmc.Sobol(d=space.dim, scramble=True, seed=seed)
        samples = sobol.random_base2(int(np.ceil(np.log2(max(global_count, 1)))))[:global_count]
        for x in itertools.chain(seeds, samples):
            consider(x)
        rng = np.random.default_rng(seed)
        step = 0.1
        while done < budget and best_x is not None and step > 1e-3:
            trial = np.clip(best_x + step * rng.standard_normal(space.dim), 0.0, 1.0)
            before = best
            consider(trial)
            step = step * 1.5 if best > before else step * 0.8
    finally:
        bar.close()
    if best_x is None or best <= _FAILED + 1.0:
        raise ObstacleError(
            f"no constants of the inverse-kinematic function were found in {done} candidates "
            f"that keep the path tracked, the joints in range and [J; grad F] well conditioned; "
            f"give weights, powers and beta by hand, raise search_budget, or use "
            f"method=\"null_space\"", parameters=("search_budget", "method"),
        )
    chosen = space.decode(best_x, task_path.length)
    return TuningResult(chosen, best, done, failed, space.searched(), time.perf_counter() - start)
