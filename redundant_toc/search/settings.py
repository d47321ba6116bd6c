"""What a time-optimal redundancy search is asked to do: the ``[search]`` table of a problem file.

Kept free of numerical imports so that the problem-file reader can check the table without
loading the search itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..constants import GRID_POINTS_RANGE
from ..errors import ProblemFileError

#: the search spaces (docs/theory.md §14)
SPACES = ("start_configuration", "null_space", "obstacle_constants")
#: the optimizers: CMA-ES (the ``cma`` package) and scipy's differential evolution
OPTIMIZERS = ("cma", "differential_evolution")

#: default number of candidate motions evaluated (the pseudoinverse one included)
DEFAULT_BUDGET = 200
#: grid of the path coefficients on which a candidate's duration is computed; the shipped
#: examples' durations agree with the converged ones to about 1e-6 at this grid
DEFAULT_SEARCH_GRID = 200
#: control points of the null-space rate w(s) (z = N0 w), a clamped cubic B-spline
DEFAULT_CONTROL_POINTS = 4
#: bound of the null-space control points, rad/m (joint rate per metre of path): over the
#: reference arm's half-metre paths the self-motion can then turn the arm by a few radians
DEFAULT_COEFFICIENT_BOUND = 8.0
#: bounds of the null-space gain searched with method = "null_space", rad^2/m
GAIN_BOUNDS = (0.1, 30.0)
#: largest budget a problem file or the command line may ask for
MAX_BUDGET = 100_000
#: largest seed (numpy's and cma's seeds are 32-bit)
MAX_SEED = 2**31 - 2
#: the keys of the [search] table (the problem-file reader refuses any other)
TABLE_KEYS = {"space": str, "budget": int, "seed": int, "optimizer": str, "grid_points": int,
              "control_points": int, "coefficient_bound": float, "clearance_margin": float}


@dataclass(frozen=True)
class SearchSettings:
    """How to search.

    Attributes:
        space: one of :data:`SPACES`.
        budget: candidate motions evaluated at most (the pseudoinverse one included).
        seed: seed of the optimizer; the same seed gives the same search on any number of
            workers.
        optimizer: one of :data:`OPTIMIZERS`, or None (CMA-ES, or differential evolution when
            the space has one dimension, which CMA-ES does not handle).
        grid_points: grid of each candidate's time-optimal solve.
        control_points: control points of w(s), z = N0 w (``null_space``).
        coefficient_bound: bound of the control points of w(s), z = N0 w, rad/m (``null_space``).
        clearance_margin: a candidate whose links come closer than this to an obstacle is
            infeasible, m.
    """

    space: str = "null_space"
    budget: int = DEFAULT_BUDGET
    seed: int = 0
    optimizer: str | None = None
    grid_points: int = DEFAULT_SEARCH_GRID
    control_points: int = DEFAULT_CONTROL_POINTS
    coefficient_bound: float = DEFAULT_COEFFICIENT_BOUND
    clearance_margin: float = 0.0

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _integer(table: dict, key: str, where: str, lo: int, hi: int, what: str) -> int | None:
    if key not in table:
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ProblemFileError(
            f"{where}: search.{key} must be an integer in [{lo}, {hi}] ({what}); got {value!r}"
        )
    return value


def _real(table: dict, key: str, where: str, lo: float, hi: float, what: str) -> float | None:
    if key not in table:
        return None
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and lo <= value <= hi):
        raise ProblemFileError(
            f"{where}: search.{key} must be a number in [{lo:g}, {hi:g}] ({what}); got {value!r}"
        )
    return float(value)


def search_from_table(table, where: str) -> SearchSettings:
    """The settings of a problem file's [search] table (its keys already checked against
    :data:`TABLE_KEYS`).

    Raises:
        ProblemFileError: a value of the wrong type or out of range, naming the key.
    """
    if not isinstance(table, dict):
        raise ProblemFileError(f"{where}: [search] must be a table")
    given: dict = {}
    for key, choices in (("space", SPACES), ("optimizer", OPTIMIZERS)):
        if key in table:
            if table[key] not in choices:
                raise ProblemFileError(
                    f"{where}: search.{key} must be one of {', '.join(map(repr, choices))}; got "
                    f"{table[key]!r}"
                )
            given[key] = table[key]
    checks = {
        "budget": _integer(table, "budget", where, 1, MAX_BUDGET, "candidates evaluated"),
        "seed": _integer(table, "seed", where, 0, MAX_SEED, "the optimizer's seed"),
        "grid_points": _integer(table, "grid_points", where, *GRID_POINTS_RANGE,
                                "grid of each candidate's solve"),
        "control_points": _integer(table, "control_points", where, 4, 64,
                                   "control points of w(s)"),
        "coefficient_bound": _real(table, "coefficient_bound", where, 1e-6, 1e3, "rad/m"),
        "clearance_margin": _real(table, "clearance_margin", where, 0.0, 1e3, "m"),
    }
    given.update({k: v for k, v in checks.items() if v is not None})
    return SearchSettings(**given)
