"""``examples`` and ``inspect``: the shipped examples, and what a robot or problem is."""

from __future__ import annotations

from ..output import check_output_file, write_json
from ..resources import examples_dir
from .outputs import _summary_stream, _wrote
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
    from pathlib import Path

    from ..inspection import format_inspection, inspect_target, parse_angles

    def checked(inputs):
        return None if args.json is None else check_output_file(args.json, "--json", inputs,
                                                                 stdout=True)

    checked([])  # a bad output path costs nothing
    q = None if args.q is None else parse_angles(args.q)
    figures = inspect_target(args.target, q)
    # the inspected files are inputs: --json must not overwrite them
    inputs = [("the URDF", Path(figures.urdf))]
    if figures.path is not None:
        inputs.append(("the problem file", Path(figures.path.source)))
    target = checked(inputs)
    say = _summary_stream(target)  # standard error when the JSON goes to standard output
    print(format_inspection(figures, text=_text), file=say)
    if target is not None:
        write_json(target.path or "-", figures.to_dict())
        if not target.is_stdout:
            print(_wrote(target), file=say)
    return 0
