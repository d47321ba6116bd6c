"""The duration of every shipped example, to the last digit, and how far it moved from a run before.

    python scripts/durations.py [--examples NAME ...] [--json OUT.json] [--against OLD.json]

Solves each example of examples/ as ``redundant-toc solve NAME`` does (``pipeline.solve`` on the
problem's grid, its refinement and checks), prints its duration (s, repr: every digit) and, with
``--against`` (the ``--json`` of an earlier run, say on another revision), the relative change.
A translation of the numerics (a compiled core, another sum order) should move no duration by
more than the conditioning of its problem allows; the worst change is printed last.
"""

from __future__ import annotations

import argparse
import json
import sys

from redundant_toc.io.problem import load_problem
from redundant_toc.output import write_json
from redundant_toc.pipeline import solve
from redundant_toc.resources import examples_dir


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    names = sorted(p.stem for p in examples_dir().glob("*.toml"))
    parser.add_argument("--examples", nargs="+", default=names, choices=names)
    parser.add_argument("--json", metavar="OUT.json", help="write {example: duration_s}")
    parser.add_argument("--against", metavar="OLD.json", help="a --json of an earlier run")
    args = parser.parse_args(argv)
    old = {}
    if args.against:
        with open(args.against, encoding="utf-8") as f:
            old = json.load(f)
    durations, worst = {}, (0.0, None)
    print("| example | duration (s) |" + (" before (s) | relative change |" if old else ""))
    print("|---|---:|" + ("---:|---:|" if old else ""))
    for name in args.examples:
        t_f = solve(load_problem(name)).report.duration_s
        durations[name] = t_f
        row = f"| {name} | {t_f!r} |"
        if name in old:
            change = abs(t_f - old[name]) / abs(old[name])
            if change >= worst[0]:
                worst = (change, name)
            row += f" {old[name]!r} | {change:.2e} |"
        print(row, flush=True)
    if old:
        print(f"\nworst relative change {worst[0]:.2e} ({worst[1]})")
    if args.json:
        write_json(args.json, durations)
    return 0


if __name__ == "__main__":
    sys.exit(main())
