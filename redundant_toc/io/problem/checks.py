"""The checks every section of a problem file shares: where a message points, a value echoed in
it (summarized when long), unknown keys (with a "did you mean" hint), finite numbers within
+/-:data:`MAX_MAGNITUDE`, lists of them, choices and tables.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path

from ...constants import MAX_MAGNITUDE
from ...errors import ProblemFileError


def _where(source: Path | None) -> str:
    return f"{source}" if source is not None else "problem"


#: longest echo of a value in a message, characters; longer values are summarized
SHOWN_CHARS = 200


def _show(value, limit: int = SHOWN_CHARS) -> str:
    """A value of the file for a message: its repr (control characters escaped), or a summary
    when that is longer than ``limit`` characters (``[20000 numbers]``, a string cut with its
    length, ``an integer of 5000 digits``)."""
    if isinstance(value, str):
        if len(value) <= limit:
            return repr(value)
        return f"{value[:limit]!r}…({len(value)} characters)"
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 3 * limit:
        try:
            return f"an integer of {len(str(abs(value)))} digits"
        except ValueError:  # beyond Python's int/str conversion limit
            return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an integer beyond Python's conversion limit inside
        text = None
    if text is not None and len(text) <= limit:
        return text
    if isinstance(value, (list, tuple)):
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            what = "numbers"
        elif all(isinstance(v, list) for v in value):
            what = "lists"
        elif all(isinstance(v, dict) for v in value):
            what = "tables"
        else:
            what = "values"
        return f"[{len(value)} {what}]"
    if isinstance(value, dict):
        return f"{{a table of {len(value)} key{'s' if len(value) != 1 else ''}}}"
    return f"a {type(value).__name__} of {len(text) if text else 'many'} characters"


def _suggest(key: str, allowed) -> str:
    close = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else f"; allowed keys: {', '.join(allowed)}"


def _check_keys(table: dict, schema: dict, where: str, prefix: str) -> None:
    for key in table:
        if key not in schema:
            raise ProblemFileError(
                f"{where}: unknown key {prefix}{_show(key)}{_suggest(key, schema)}"
            )


def _number(
    value, where: str, key: str, positive: bool = False, maximum: float | None = None
) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemFileError(f"{where}: {key} must be a number; got {_show(value)}")
    try:
        x = float(value)
    except OverflowError:  # a TOML integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        raise ProblemFileError(f"{where}: {key} must be finite; got {_show(value)}")
    if abs(x) > MAX_MAGNITUDE:
        raise ProblemFileError(
            f"{where}: {key} = {_show(value)} is out of range: every number of a problem file "
            f"must be within +/-{MAX_MAGNITUDE:g} (SI units)"
        )
    if positive and x <= 0.0:
        raise ProblemFileError(f"{where}: {key} must be positive; got {_show(value)}")
    if maximum is not None and x > maximum:
        raise ProblemFileError(f"{where}: {key} must be at most {maximum:g}; got {_show(value)}")
    return x


def _vector(value, where: str, key: str, length: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise ProblemFileError(f"{where}: {key} must be a list of numbers; got {_show(value)}")
    if length is not None and len(value) != length:
        raise ProblemFileError(
            f"{where}: {key} must have {length} numbers; got {len(value)} ({_show(value)})"
        )
    return tuple(_number(v, where, f"{key}[{k}]") for k, v in enumerate(value))


def _choice(value, where: str, key: str, choices) -> str:
    if not isinstance(value, str) or value not in choices:
        hint = ""
        if isinstance(value, str):
            close = difflib.get_close_matches(value, choices, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ProblemFileError(
            f"{where}: {key} must be one of {', '.join(map(repr, choices))}; got "
            f"{_show(value)}{hint}"
        )
    return value


def _table(schema: dict, data: dict, key: str, where: str, required: bool) -> dict:
    """The table ``data[key]``, its keys checked against ``schema[key]`` ({} when absent)."""
    if key not in data:
        if required:
            raise ProblemFileError(f"{where}: missing table [{key}]")
        return {}
    table = data[key]
    if not isinstance(table, dict):
        raise ProblemFileError(f"{where}: [{key}] must be a table; got {_show(table)}")
    _check_keys(table, schema[key], where, f"{key}.")
    return table
