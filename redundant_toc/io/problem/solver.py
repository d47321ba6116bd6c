"""The [solver] table: the time-optimal method and the grid of the path."""

from __future__ import annotations

from ...constants import DEFAULT_GRID_POINTS, GRID_POINTS_RANGE
from ...errors import ProblemFileError
from ...problem import SOLVERS
from .checks import _choice, _show, _table

SCHEMA = {"solver": {"method": str, "grid_points": int}}


def solver_fields(data: dict, where: str) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [solver]."""
    stab = _table(SCHEMA, data, "solver", where, required=False)
    solver = _choice(stab.get("method", "bobrow"), where, "solver.method", SOLVERS)
    grid = stab.get("grid_points", DEFAULT_GRID_POINTS)
    if isinstance(grid, bool) or not isinstance(grid, int):
        raise ProblemFileError(f"{where}: solver.grid_points must be an integer; got {_show(grid)}")
    lo, hi = GRID_POINTS_RANGE
    if not lo <= grid <= hi:
        raise ProblemFileError(
            f"{where}: solver.grid_points must be in [{lo}, {hi}]; got {_show(grid)}"
        )
    return {"solver": solver, "grid_points": grid}
