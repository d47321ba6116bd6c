"""``examples`` and ``inspect``: the shipped examples, and what a robot or problem is."""

from __future__ import annotations

from ..output import write_json
from ..resources import examples_dir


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
    from ..inspection import format_inspection, inspect_target, parse_angles

    q = None if args.q is None else parse_angles(args.q)
    figures = inspect_target(args.target, q)
    print(format_inspection(figures))
    if args.json:
        write_json(args.json, figures.to_dict())
        print(f"  wrote             {args.json}")
    return 0
