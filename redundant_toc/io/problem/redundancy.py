"""The [redundancy] table and the [[obstacles]] tables: the resolution method and its options,
what the null-space motion climbs, the coefficients of a null-space spline, the obstacles, and
the checks that method, objectives and obstacles agree.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

from ...errors import ObstacleSpecError, ProblemFileError
from .checks import _choice, _number, _show, _suggest, _table, _vector

if TYPE_CHECKING:  # imported where used: it loads scipy, which a refused file never needs
    from ...obstacles.obstacle import Obstacle

RESOLUTIONS = ("pseudoinverse", "inverse_function", "null_space", "null_space_spline")
ACCELERATION_FORMS = ("consistent", "minimum_norm")
#: largest redundancy.correction_gain, 1/m: a task error decays within 1 mm already; larger gains
#: only amplify integration noise into q'' (torque overshoots) and stiffen the integration
MAX_CORRECTION_GAIN = 1e3
#: largest redundancy.null_space_gain, rad^2/m (default 3): larger gains make the self-motion so
#: stiff that the joint path's q'' is mostly noise
MAX_NULL_SPACE_GAIN = 100.0
#: what the null-space motion can climb (redundancy.objectives)
NULL_SPACE_OBJECTIVES = ("clearance", "joint_range")
#: keys of one [[obstacles]] table
_OBSTACLE_KEYS = ("center", "radius", "weights", "powers", "beta")

SCHEMA = {
    "redundancy": {"method": str, "singularity_threshold": float, "correction_gain": float,
                   "acceleration": str, "null_space_gain": float,
                   "conditioning_threshold": float, "search_budget": int, "objectives": list,
                   "coefficients": list},
    "obstacles": list,
}


def _positive_keys(rtab: dict, where: str, into: dict,
                   keys: tuple[tuple[str, str, float | None], ...]) -> None:
    """Put the positive numbers of [redundancy] named in ``keys`` (key, unit shown, maximum or
    None) that the table gives into ``into``."""
    for key, unit, maximum in keys:
        if key in rtab:
            into[key] = _number(rtab[key], where, f"redundancy.{key}{unit}", positive=True,
                                maximum=maximum)


def resolution_fields(data: dict, where: str) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [redundancy] but the objectives and
    the coefficients (:func:`avoidance_fields`, once the joints are known)."""

    rtab = _table(SCHEMA, data, "redundancy", where, required=False)
    resolution: dict = {}
    method = _choice(rtab.get("method", "pseudoinverse"), where, "redundancy.method", RESOLUTIONS)
    _positive_keys(rtab, where, resolution, (("singularity_threshold", "", None),
                                             ("correction_gain", " (1/m)", MAX_CORRECTION_GAIN)))
    if "acceleration" in rtab:
        resolution["acceleration"] = _choice(
            rtab["acceleration"], where, "redundancy.acceleration", ACCELERATION_FORMS
        )
        if method != "pseudoinverse" and resolution["acceleration"] != "consistent":
            raise ProblemFileError(
                f"{where}: redundancy.acceleration = \"minimum_norm\" applies to the "
                f"pseudoinverse only; the {method} resolution always uses the consistent q''"
            )
    avoidance: dict = {}
    _positive_keys(rtab, where, avoidance, (("null_space_gain", " (rad^2/m)", MAX_NULL_SPACE_GAIN),
                                            ("conditioning_threshold", "", None)))
    if avoidance.get("conditioning_threshold", 0.0) >= 1.0:
        raise ProblemFileError(
            f"{where}: redundancy.conditioning_threshold must be below 1 (it is the sine of an "
            f"angle); got {_show(avoidance['conditioning_threshold'])}"
        )
    if "search_budget" in rtab:
        budget = rtab["search_budget"]
        if isinstance(budget, bool) or not isinstance(budget, int) or not 8 <= budget <= 10_000:
            raise ProblemFileError(
                f"{where}: redundancy.search_budget must be an integer in [8, 10000] (joint paths "
                f"tried by the search for obstacle constants); got {_show(budget)}"
            )
        avoidance["search_budget"] = budget
    return {"resolution_method": method, "resolution": resolution, "avoidance": avoidance}


def avoidance_fields(data: dict, where: str, method: str, avoidance: dict, joints: int,
                     dim: int) -> dict:
    """``avoidance`` with redundancy.objectives and redundancy.coefficients (rows of ``joints``
    numbers), the [[obstacles]] tables (centres of ``dim`` numbers), checked against ``method``.
    """
    rtab = data.get("redundancy", {})  # a table: resolution_fields checked it
    avoidance = dict(avoidance)
    if "objectives" in rtab:
        avoidance["objectives"] = _objectives(rtab["objectives"], where, method)
    if "coefficients" in rtab or method == "null_space_spline":
        avoidance["coefficients"] = _coefficients(rtab, where, method, joints)
    obstacles = _obstacles(data.get("obstacles", []), where, dim)
    if method == "inverse_function" and not obstacles:
        raise ProblemFileError(
            f"{where}: redundancy.method = {_show(method)} avoids obstacles but the file has no "
            f"[[obstacles]] table; add one or use method = \"pseudoinverse\""
        )
    if method == "null_space":
        chosen = avoidance.get("objectives", ("clearance",) if obstacles else None)
        if chosen is None:
            raise ProblemFileError(
                f"{where}: redundancy.method = \"null_space\" avoids obstacles but the file has "
                f"no [[obstacles]] table; add one, set redundancy.objectives = [\"joint_range\"] "
                f"(the self-motion then keeps the joints near the middle of their ranges), or "
                f"use method = \"pseudoinverse\""
            )
        if "clearance" in chosen and not obstacles:
            raise ProblemFileError(
                f"{where}: redundancy.objectives has \"clearance\" but the file has no "
                f"[[obstacles]] table; add one or drop \"clearance\""
            )
        if obstacles and "clearance" not in chosen:
            raise ProblemFileError(
                f"{where}: the file has [[obstacles]] but redundancy.objectives has no "
                f"\"clearance\": the motion would ignore them; add \"clearance\""
            )
    return {"avoidance": avoidance, "obstacles": obstacles}


def _coefficients(rtab: dict, where: str, method: str, joints: int) -> tuple:
    """redundancy.coefficients: (m, n) numbers, rad/m, of method = "null_space_spline"."""
    if method != "null_space_spline":
        raise ProblemFileError(
            f"{where}: redundancy.coefficients belong to method = \"null_space_spline\"; the "
            f"{method} resolution takes none"
        )
    raw = rtab.get("coefficients")
    if raw is None:
        raise ProblemFileError(
            f"{where}: redundancy.method = \"null_space_spline\" needs redundancy.coefficients, "
            f"a list of at least 4 rows of {joints} numbers (rad/m), the control points of the "
            f"null-space rate z(s)"
        )
    if not isinstance(raw, list) or len(raw) < 4 or len(raw) > 1000:
        raise ProblemFileError(
            f"{where}: redundancy.coefficients must be a list of 4 to 1000 rows (control points) "
            f"of {joints} numbers; got {_show(raw)}"
        )
    rows = tuple(_vector(row, where, f"redundancy.coefficients[{k}]", joints)
                 for k, row in enumerate(raw))
    return rows


def _objectives(raw, where: str, method: str) -> tuple[str, ...]:
    """redundancy.objectives: what the null-space motion climbs.

    Raises:
        ProblemFileError: another method, not a non-empty list of distinct known names.
    """
    if method != "null_space":
        raise ProblemFileError(
            f"{where}: redundancy.objectives applies to method = \"null_space\" only (what its "
            f"self-motion climbs); the {method} resolution takes none"
        )
    if not isinstance(raw, list) or not raw:
        raise ProblemFileError(
            f"{where}: redundancy.objectives must be a non-empty list among "
            f"{', '.join(map(repr, NULL_SPACE_OBJECTIVES))}; got {_show(raw)}"
        )
    out = tuple(_choice(x, where, f"redundancy.objectives[{k}]", NULL_SPACE_OBJECTIVES)
                for k, x in enumerate(raw))
    if len(set(out)) != len(out):
        raise ProblemFileError(f"{where}: redundancy.objectives names one twice: {_show(raw)}")
    return out


def _obstacles(raw, where: str, dim: int, max_count: int = 20) -> tuple[Obstacle, ...]:
    """Check the [[obstacles]] tables (centre, radius, weights, powers, beta).

    ``max_count`` bounds the work: each obstacle adds a clearance guard to every step of the
    joint-path integration (about 0.5 s per obstacle with the null-space method on example 1),
    and the avoiding methods are meant for a few obstacles near the arm.
    """
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise ProblemFileError(
            f"{where}: obstacles must be an array of tables, written [[obstacles]] (one per "
            f"obstacle); got {_show(raw)}"
        )
    if len(raw) > max_count:
        raise ProblemFileError(
            f"{where}: {len(raw)} [[obstacles]] tables, more than the {max_count} a problem file "
            f"may have (each one adds a clearance check to every step of the joint path); keep "
            f"the {max_count} nearest the arm"
        )
    from ...obstacles.obstacle import Obstacle

    out = []
    for k, table in enumerate(raw, 1):
        at = f"{where}: [[obstacles]] {k}"
        for key in table:
            if key not in _OBSTACLE_KEYS:
                raise ProblemFileError(
                    f"{at}: unknown key {_show(key)}{_suggest(key, _OBSTACLE_KEYS)}"
                )
        if "center" not in table:
            raise ProblemFileError(f"{at}: missing key center ({dim} numbers, m)")
        center = _vector(table["center"], at, "center", dim)
        radius = _number(table.get("radius", 0.0), at, "radius")
        if radius < 0.0:
            raise ProblemFileError(f"{at}: radius must be >= 0 m; got {_show(radius)}")
        weights = _vector(table["weights"], at, "weights") if "weights" in table else None
        powers = _vector(table["powers"], at, "powers") if "powers" in table else None
        # two numbers (checked)
        beta = cast("tuple[float, float]", _vector(table["beta"], at, "beta", 2)) if "beta" in table else None
        try:
            out.append(Obstacle(center, radius, weights, powers, beta))
        except ObstacleSpecError as exc:
            raise ProblemFileError(f"{at}: {exc}") from None
    return tuple(out)
