"""The limit tables: [torque_limits] (constant or velocity-dependent), [velocity_limits] and the
rate limits [acceleration_limits], [jerk_limits] and [torque_rate_limits].
"""

from __future__ import annotations

from ...errors import ProblemFileError
from .checks import _choice, _number, _show, _table, _vector

LIMIT_KINDS = ("constant", "velocity_dependent")
#: the tables of third- and second-order limits beyond torque and velocity: (key, unit)
RATE_LIMIT_TABLES = (("acceleration_limits", "rad/s^2"), ("jerk_limits", "rad/s^3"),
                     ("torque_rate_limits", "N*m/s"))

SCHEMA = {
    "torque_limits": {"kind": str, "limits": list, "coefficient": (float, list)},
    "velocity_limits": {"limits": list},
    **{key: {"limits": list} for key, _ in RATE_LIMIT_TABLES},
}


def torque_limit_fields(data: dict, where: str) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [torque_limits]."""
    ltab = _table(SCHEMA, data, "torque_limits", where, required=False)
    lkind = _choice(ltab.get("kind", "velocity_dependent"), where, "torque_limits.kind", LIMIT_KINDS)
    limits = None
    if "limits" in ltab:
        limits = _vector(ltab["limits"], where, "torque_limits.limits")
        if any(x <= 0.0 for x in limits):
            raise ProblemFileError(
                f"{where}: torque_limits.limits must be positive (N*m); got {_show(list(limits))}"
            )
    coefficient: tuple[float, ...] | float = 1.0
    if "coefficient" in ltab:
        if lkind != "velocity_dependent":
            raise ProblemFileError(
                f"{where}: torque_limits.coefficient applies to kind = \"velocity_dependent\" only"
            )
        raw = ltab["coefficient"]
        coefficient = (
            _vector(raw, where, "torque_limits.coefficient")
            if isinstance(raw, list)
            else _number(raw, where, "torque_limits.coefficient")
        )
    return {"limits_kind": lkind, "limits": limits, "coefficient": coefficient}


def joint_limit_fields(data: dict, where: str) -> dict:
    """The :class:`~redundant_toc.problem.Problem` fields of [velocity_limits] and the rate-limit
    tables (``"urdf"`` for a [velocity_limits] without limits, None for a table not given)."""
    velocity_limits: str | tuple[float, ...] | None = None
    if "velocity_limits" in data:
        vtab = _table(SCHEMA, data, "velocity_limits", where, required=False)
        velocity_limits = "urdf"
        if "limits" in vtab:
            velocity_limits = _vector(vtab["limits"], where, "velocity_limits.limits")
            if any(x <= 0.0 for x in velocity_limits):
                raise ProblemFileError(
                    f"{where}: velocity_limits.limits must be positive (rad/s); got "
                    f"{_show(list(velocity_limits))}"
                )
    fields: dict = {"velocity_limits": velocity_limits}
    for key, unit in RATE_LIMIT_TABLES:
        fields[key] = None
        if key in data:
            tab = _table(SCHEMA, data, key, where, required=False)
            if "limits" not in tab:
                raise ProblemFileError(f"{where}: [{key}] needs limits = [...] ({unit}, one per "
                                       f"joint)")
            fields[key] = _vector(tab["limits"], where, f"{key}.limits")
            if any(x <= 0.0 for x in fields[key]):
                raise ProblemFileError(
                    f"{where}: {key}.limits must be positive ({unit}); got "
                    f"{_show(list(fields[key]))}"
                )
    return fields
