"""The output options of the commands: checked against the run's inputs before any work."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

from ..errors import OptionError
from ..io.problem import load_problem
from ..output import OutputSet, OutputTarget, check_distinct, check_output_file
from ..user_path import expand_user
from .text import _text, one_line


# ------------------------------------------------------------------ output options
def _inputs(problem_path: Path, problem=None) -> list[tuple[str, Path | None]]:
    """The run's input files: the problem file and, once it is read, its URDF and its
    joint-limits file. The output targets keep them (:attr:`OutputTarget.inputs`), so that the
    writes check them again when they rename their files into place."""
    found: list[tuple[str, Path | None]] = [("the problem file", problem_path)]
    if problem is not None:
        from ..resources import resolve_urdf

        found.append(("the URDF", resolve_urdf(problem.urdf, problem.folder)))
        found.append(("the joint-limits file", problem.joint_limits))
    return found


def _checked_problem(problem_arg, check: Callable, package_dirs=None):
    """Read a problem file with the run's outputs checked first; ``package_dirs``
    (``--package-dir``) go before the file's [robot] package_dirs.

    ``check(inputs, problem)`` checks the output options and returns what it checked; it runs
    before the file is read (``problem`` None: the target against the problem file) and again
    after (against the URDF too, and with the names of the files a folder option will get).

    Returns:
        (problem, what ``check`` returned).

    Raises:
        RedundantTocError: the problem file or an output is refused.
    """
    from ..io.problem import resolve_problem_path

    path = resolve_problem_path(problem_arg)
    check(_inputs(path), None)  # a bad output path costs nothing: the file is not even read
    problem = load_problem(path)
    if package_dirs:
        from dataclasses import replace

        given = tuple(expand_user(d).absolute() for d in package_dirs)
        problem = replace(problem, package_dirs=given + problem.package_dirs)
    return problem, check(_inputs(path, problem), problem)


def _file_options(args, inputs, options) -> dict[str, OutputTarget | None]:
    """Check the file options ``(attribute, option, stdout allowed)`` that ``args`` sets."""
    targets = {}
    for attr, option, stdout in options:
        given = getattr(args, attr)
        targets[attr] = (None if given is None else
                         check_output_file(given, option, inputs, stdout=stdout))
    check_distinct(list(targets.values()))
    return targets


def _outputs(targets) -> OutputSet:
    """The set that writes a command's outputs all or nothing (:class:`OutputSet`), checked
    against the inputs of ``targets`` (a dict of option -> target, or a target)."""
    given = list(targets.values()) if isinstance(targets, dict) else [targets]
    return OutputSet(given)


def _summary_stream(target: OutputTarget | None):
    """Where the human summary goes: standard error when the JSON goes to standard output."""
    return sys.stderr if target is not None and target.is_stdout else sys.stdout


def _wrote(target: OutputTarget, extra: str = "", label: str = "  wrote             ") -> str:
    return f"{label}{_text(target.given)}{extra}{one_line(target.note())}"


def _positive(flag: str, value: float, unit: str = "", maximum: float | None = None) -> None:
    """Refuse a non-finite, non-positive or too large option value."""
    if not (math.isfinite(value) and value > 0.0) or (maximum is not None and value > maximum):
        most = f" and at most {maximum:g}{unit}" if maximum is not None else ""
        raise OptionError(f"{flag} must be positive{most}; got {value}{unit}")


def _grid(flag: str, value: int | None) -> None:
    from ..constants import GRID_POINTS_RANGE

    lo, hi = GRID_POINTS_RANGE
    if value is not None and not lo <= value <= hi:
        raise OptionError(f"{flag} must be in [{lo}, {hi}]; got {value}")


def _solve_for(args, check: Callable | None = None):
    """Solve ``args.problem`` once its outputs pass ``check`` (see :func:`_checked_problem`).

    Returns:
        (solution, what ``check`` returned).
    """
    _grid("--grid-points", args.grid_points)
    problem, out = _checked_problem(args.problem, check or (lambda inputs, problem: None),
                                    args.package_dir)
    from ..pipeline import solve

    return solve(problem, grid_points=args.grid_points), out
