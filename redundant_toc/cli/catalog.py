"""``examples`` and ``inspect``: the shipped examples, and what a robot or problem is."""

from __future__ import annotations

from pathlib import Path

from ..output import check_output_file, write_json
from ..resources import examples_dir
from .outputs import _outputs, _summary_stream, _wrote
from .text import _text


def _cmd_examples(args) -> int:
    paths = sorted(examples_dir().glob("*.toml"))
    width = max((len(p.stem) for p in paths), default=0) + 2
    for path in paths:
        print(f"{path.stem:{width}s}{_description(path)}")
    print(f"\n({len(paths)} examples in {examples_dir()}; solve one with: redundant-toc solve NAME)")
    return 0


def _description(path) -> str:
    """The ``description`` (else ``name``) of a shipped example, for the listing."""
    from ..io.problem import tomllib  # tomllib, or tomli before Python 3.11

    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return "(unreadable)"
    text = data.get("description") or data.get("name") or ""
    return str(text).replace("\n", " ")


def _cmd_inspect(args) -> int:
    from ..inspection import format_inspection, inspect_problem, inspect_target, parse_angles

    def checked(inputs):
        return None if args.json is None else check_output_file(args.json, "--json", inputs,
                                                                 stdout=True)

    what, path, note = _inspected(args.target, checked)
    inputs: list[tuple[str, Path | None]] = [
        ("the URDF" if what == "robot" else "the problem file", path)]
    checked(inputs)  # a bad output path costs nothing: the file is not even read
    q = None if args.q is None else parse_angles(args.q)
    if what == "robot":
        figures = inspect_target(args.target, q)
    else:  # read once; its URDF and joint-limits file are inputs too, checked before they are read
        from ..io.problem import load_problem
        from .outputs import _inputs

        problem = load_problem(path)
        inputs = _inputs(path, problem)
        checked(inputs)
        figures = inspect_problem(problem, q, note)
    target = checked([*inputs, ("the URDF", Path(figures.urdf))])
    say = _summary_stream(target)  # standard error when the JSON goes to standard output
    print(format_inspection(figures, text=_text), file=say)
    if target is not None:
        with _outputs(target):
            write_json(target, figures.to_dict())
        if not target.is_stdout:
            print(_wrote(target), file=say)
    return 0


def _inspected(text: str, checked) -> tuple[str, Path, str | None]:
    """What the inspect argument names (:func:`~redundant_toc.inspection.resolve_target`).

    Raises:
        RedundantTocError: it names nothing (after ``checked([])`` has refused a bad output
            path, which is said first).
    """
    from ..errors import RedundantTocError
    from ..inspection import resolve_target

    try:
        return resolve_target(text)
    except RedundantTocError:
        checked([])
        raise
