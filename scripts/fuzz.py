"""Fuzz the problem-file loader and the whole pipeline: every case ends in a result or a refusal.

    python scripts/fuzz.py [--cases 3000] [--seed 0] [--bound-s 30] [--json OUT.json]

Draws cases with hypothesis from the strategies of :mod:`redundant_toc.testing.fuzz` (which
tests/test_fuzz.py runs derandomized, fewer), solves each, and prints the counts, refusals by
class, the slowest cases and every failure; exits 1 on a failure.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time

try:
    from hypothesis import HealthCheck, Phase, given, seed, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover
    sys.exit("scripts/fuzz.py needs hypothesis: pip install hypothesis (or pip install -e '.[test]')")

from redundant_toc.output import write_json
from redundant_toc.testing.fuzz import (
    BOUND_S,
    Outcome,
    hostile_urdf,
    perturbed,
    run_case,
    toml_text,
    valid_odd,
)


def run_many(strategy, cases: int, seed_value: int, record) -> None:
    """Draw ``cases`` cases from ``strategy`` with hypothesis (no shrinking) and record each."""

    @seed(seed_value)
    @settings(max_examples=cases, phases=[Phase.generate], deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def body(case):
        record(run_case(case))

    body()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=3000, help="cases to run (default 3000)")
    parser.add_argument("--seed", type=int, default=0, help="hypothesis seed (default 0)")
    kinds = ["perturbed", "valid_odd", "toml_text", "hostile_urdf"]
    parser.add_argument("--kinds", nargs="+", default=kinds, choices=kinds,
                        help="kinds of cases (default all four, mixed)")
    parser.add_argument("--bound-s", type=float, default=BOUND_S,
                        help=f"a case taking longer (CPU time) fails (default {BOUND_S:g} s)")
    parser.add_argument("--json", metavar="OUT.json", help="write the counts and failures")
    args = parser.parse_args(argv)
    strategies = {"perturbed": perturbed(), "valid_odd": valid_odd(), "toml_text": toml_text(),
                  "hostile_urdf": hostile_urdf()}
    strategy = st.one_of(*(strategies[k] for k in args.kinds))
    outcomes: list[Outcome] = []
    t0 = time.perf_counter()

    def record(outcome: Outcome) -> None:
        if outcome.status != "failed" and outcome.seconds > args.bound_s:
            outcome = Outcome(outcome.case, "failed", "TooSlow",
                              f"{outcome.seconds:.1f} s > {args.bound_s:g} s ({outcome.status})",
                              outcome.seconds)
        outcomes.append(outcome)
        if len(outcomes) % 100 == 0:
            print(f"  {len(outcomes)} cases, {time.perf_counter() - t0:.0f} s", file=sys.stderr,
                  flush=True)

    run_many(strategy, args.cases, args.seed, record)
    wall = time.perf_counter() - t0
    status = collections.Counter(o.status for o in outcomes)
    by_kind = collections.Counter((o.case.kind, o.status) for o in outcomes)
    refused = collections.Counter(o.error_class for o in outcomes if o.status == "refused")
    failed = [o for o in outcomes if o.status == "failed"]
    print(f"fuzz: {len(outcomes)} cases in {wall:.0f} s (seed {args.seed}): "
          f"{status['solved']} solved, {status['refused']} refused, {status['failed']} failed")
    for kind in args.kinds:
        print(f"  {kind:10s} " + ", ".join(f"{by_kind[(kind, s)]} {s}"
                                           for s in ("solved", "refused", "failed")))
    print("  refused by class:")
    for cls, count in refused.most_common():
        print(f"    {cls:28s} {count}")
    slowest = sorted(outcomes, key=lambda o: -o.seconds)[:3]
    print("  slowest: " + "; ".join(f"{o.seconds:.1f} s ({o.status}, {o.case.description})"
                                    for o in slowest))
    for o in failed:
        print(f"  FAILED {o.case.kind}: {o.case.description}: {o.error_class}: {o.message}")
        print(f"         {o.case.data if o.case.text is None else o.case.text!r}")
    if args.json:
        write_json(args.json, {
            "cases": len(outcomes), "seed": args.seed, "wall_time_s": wall,
            "solved": status["solved"], "refused": status["refused"], "failed": status["failed"],
            "refused_by_class": dict(refused),
            "failures": [{"kind": o.case.kind, "case": o.case.description,
                          "error_class": o.error_class, "message": o.message,
                          "problem": repr(o.case.data if o.case.text is None else o.case.text)}
                         for o in failed],
        })
        print(f"  wrote {args.json}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
