"""Fuzzing: 580 hypothesis cases end in a result or in the package's own error, fast.

The strategies live in redundant_toc.testing.fuzz (scripts/fuzz.py runs them longer and reports
the counts):
perturbed shipped examples (keys dropped, NaN/inf/negative/huge/tiny numbers, booleans, strings,
dates, wrong lengths, tables for scalars, typos of keys, scaled values), valid-but-odd problems
drawn from scratch (most reach the solver), and garbled TOML text read from a file. Every case
goes through ``problem_from_dict`` (or ``load_problem``) and ``pipeline.solve`` on a 50-200 point
grid; it must end solved (finite report, positive duration, torque ratio within 1.001, path
error below 1e-6 m) or refused by a ``RedundantTocError`` with a one-line message, within
``BOUND_S`` = 60 s of CPU time (a loaded machine slows every case alike; the bound is about
runaway cases, not speed). The examples are derandomized (the same cases on every run).
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, Phase, given, settings

from redundant_toc.testing import fuzz

#: derandomized, and without the shrink phase: a failing case is reported as drawn (shrinking one
#: re-solves it hundreds of times, minutes for a slow one)
FUZZ = settings(deadline=None, derandomize=True, database=None, print_blob=True,
                suppress_health_check=list(HealthCheck),
                phases=[Phase.explicit, Phase.reuse, Phase.generate])

#: outcomes of the valid-but-odd cases, for the last test
VALID_ODD: list = []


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


@pytest.fixture(scope="module")
def valid_odd():
    """The outcomes of the 130 derandomized valid-but-odd cases, each checked as it ends (a
    failing case is shrunk by hypothesis and fails the tests that use this): run once per
    process that runs a test of them, whatever ran before."""
    outcomes = []

    @settings(FUZZ, max_examples=130)
    @given(fuzz.valid_odd())
    def run(case):
        outcome = fuzz.run_case(case)
        check(outcome)
        outcomes.append(outcome)

    run()
    return outcomes


def test_valid_but_odd_problems_end_in_a_result_or_a_refusal(valid_odd):
    assert len(valid_odd) >= 100  # each was checked as it ended


#: refusals of the time-optimal stage (the path and its resolution were fine)
SOLVER_STAGE = ("SolverError", "LimitsExceededError", "TorqueInfeasibleError",
                "BoundarySpeedError", "NeedsMultipleSwitchingError")


def test_valid_but_odd_problems_mostly_reach_the_solver(valid_odd):
    # the derandomized cases are hypothesis's, and change with its version: with 6.155 48 of
    # the 130 solve and 13 more are refused by the solver's check, with 6.177 36 and 16 (most
    # of the rest leave the workspace)
    n = len(valid_odd)
    solved = sum(o.status == "solved" for o in valid_odd)
    reached = solved + sum(o.error_class in SOLVER_STAGE for o in valid_odd)
    past_validation = sum(o.error_class not in ("ProblemFileError",) for o in valid_odd)
    assert solved >= 0.2 * n and reached >= 0.3 * n, f"{solved} solved, {reached} reached of {n}"
    assert past_validation == n  # drawn within the schema: never a file error
