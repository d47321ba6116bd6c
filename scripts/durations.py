"""The duration of every shipped example, to the last digit, and how far it moved from a run before.

    python scripts/durations.py [--examples NAME ...] [--json OUT.json] [--against OLD.json]
                                [--perturb RAD]

Solves each example of examples/ as ``redundant-toc solve NAME`` does (``pipeline.solve`` on the
problem's grid, its refinement and checks), prints its duration (s, repr: every digit) and, with
``--against`` (the ``--json`` of an earlier run, say on another revision), the relative change.
A translation of the numerics (a compiled core, another sum order) should move no duration by
more than the conditioning of its problem allows; the worst change is printed last.

``--perturb RAD`` measures that conditioning: each example is solved again, on the same code,
with its initial joint angles (the first joint waypoint of a joint path) moved by RAD (say
1e-15, the size of a rounding difference in q(s)), and the relative change is printed.
"""

from __future__ import annotations

import argparse
import dataclasses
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
    parser.add_argument("--perturb", metavar="RAD", type=float,
                        help="also solve with the start joint angles moved by RAD")
    args = parser.parse_args(argv)
    old = {}
    if args.against:
        with open(args.against, encoding="utf-8") as f:
            old = json.load(f)
    durations, worst = {}, (0.0, None)
    moved_head = f" moved {args.perturb:g} rad: relative change |" if args.perturb else ""
    print("| example | duration (s) |" + moved_head
          + (" before (s) | relative change |" if old else ""))
    print("|---|---:|" + ("---:|" if args.perturb else "") + ("---:|---:|" if old else ""))
    for name in args.examples:
        problem = load_problem(name)
        t_f = solve(problem).report.duration_s
        durations[name] = t_f
        row = f"| {name} | {t_f!r} |"
        if args.perturb:
            moved = solve(_moved(problem, args.perturb)).report.duration_s
            row += f" {abs(moved - t_f) / t_f:.2e} |"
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


def _moved(problem, rad: float):
    """``problem`` with its start joint angles (a joint path: its first waypoint) moved by rad."""
    path = problem.path
    if path.waypoints is not None:
        first = tuple(q + rad for q in path.waypoints[0])
        path = dataclasses.replace(path, waypoints=(first, *path.waypoints[1:]))
    return dataclasses.replace(problem, path=path,
                               joint_angles=tuple(q + rad for q in problem.joint_angles))


if __name__ == "__main__":
    sys.exit(main())
