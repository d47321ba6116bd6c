"""Seeded random problems: our solver and toppra on the same joint path agree, or both refuse.

Each case: a random start configuration, a random line or arc, constant limits (50, 30, 10) N*m.
Ours on 1000 grid points, toppra on 2000; agreement within 0.3 % (toppra's own discretization
error at 2000 points is about 0.01-0.05 %). Never an uncaught exception or a NaN; hangs are
prevented by the integrators' evaluation budgets (redundant_toc.integration).
"""

from __future__ import annotations

import math

import pytest

from redundant_toc.constraints.torque import ConstantTorqueLimits
from redundant_toc.testing.random_cases import Outcome, run_case

LIMITS = ConstantTorqueLimits([50.0, 30.0, 10.0])
SEEDS = range(1000, 1100)  # scripts/robustness.py runs seeds 0-999


@pytest.mark.parametrize("seed", SEEDS)
def test_random_case_agrees_with_toppra_or_both_refuse(robot, seed):
    result = run_case(robot, seed, LIMITS, ours_grid=1000, toppra_grid=2000, tolerance=3e-3)
    detail = (
        f"seed {seed}: {result.description}; ours {result.ours_s} s ({result.ours_error}), "
        f"toppra {result.toppra_s} s ({result.toppra_error})"
    )
    assert result.outcome in (Outcome.AGREE, Outcome.BOTH_REFUSED), detail
    if result.outcome is Outcome.AGREE:
        assert math.isfinite(result.ours_s) and result.ours_s > 0.0, detail
        assert result.rel_diff <= 3e-3, detail
    else:
        assert result.ours_error and result.toppra_error, detail
