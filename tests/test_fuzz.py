"""Fuzzing: 530 hypothesis cases end in a result or in the package's own error, fast.

The strategies live in scripts/fuzz.py (which runs them longer and reports the counts):
perturbed shipped examples (keys dropped, NaN/inf/negative/huge/tiny numbers, booleans, strings,
dates, wrong lengths, tables for scalars, typos of keys, scaled values), valid-but-odd problems
drawn from scratch (most reach the solver), and garbled TOML text read from a file. Every case
goes through ``problem_from_dict`` (or ``load_problem``) and ``pipeline.solve`` on a 50-200 point
grid; it must end solved (finite report, positive duration, torque ratio within 1.001, path
error below 1e-6 m) or refused by a ``RedundantTocError`` with a one-line message, within
``BOUND_S`` = 30 s. The examples are derandomized (the same cases on every run).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from hypothesis import HealthCheck, given, settings

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "fuzz.py"
_spec = importlib.util.spec_from_file_location("redundant_toc_fuzz_script", SCRIPT)
fuzz = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = fuzz  # dataclasses look their module up by name
_spec.loader.exec_module(fuzz)

FUZZ = settings(deadline=None, derandomize=True, database=None, print_blob=True,
                suppress_health_check=list(HealthCheck))

def check(outcome) -> None:
    case = outcome.case
    detail = (f"{case.kind}: {case.description}: {outcome.status} {outcome.error_class}: "
              f"{outcome.message}\n{case.data if case.text is None else case.text!r}")
    assert outcome.status in ("solved", "refused"), detail
    assert outcome.seconds < fuzz.BOUND_S, f"{outcome.seconds:.1f} s: {detail}"


@settings(FUZZ, max_examples=250)
@given(fuzz.perturbed())
def test_perturbed_examples_end_in_a_result_or_a_refusal(case):
    check(fuzz.run_case(case))


@settings(FUZZ, max_examples=120)
@given(fuzz.toml_text())
def test_garbled_toml_ends_in_a_result_or_a_refusal(case):
    check(fuzz.run_case(case))


@settings(FUZZ, max_examples=80)
@given(fuzz.hostile_urdf())
def test_hostile_urdfs_end_in_a_result_or_a_refusal(case):
    check(fuzz.run_case(case))


def test_valid_but_odd_problems_end_in_a_result_or_a_refusal_and_mostly_reach_the_solver():
    """80 valid-but-odd problems (derandomized): each ends in a result or a refusal within the bound,
    none is refused by the problem-file checks (they are drawn within the schema), and at least
    30 % are solved. One test, so that the count never depends on which tests ran before."""
    outcomes: list = []

    @settings(FUZZ, max_examples=80)
    @given(fuzz.valid_odd())
    def body(case):
        outcome = fuzz.run_case(case)
        outcomes.append(outcome)
        check(outcome)

    body()
    assert len(outcomes) >= 60   # hypothesis draws the cases (derandomized: the same each run)
    solved = sum(o.status == "solved" for o in outcomes)
    past_validation = sum(o.error_class not in ("ProblemFileError",) for o in outcomes)
    assert solved >= 0.3 * len(outcomes), f"{solved} of {len(outcomes)} solved"
    assert past_validation == len(outcomes)  # drawn within the schema: never a file error
