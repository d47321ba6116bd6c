r"""The time-optimal step under third-order limits (joint jerk, torque rate), verified.

1. The second-order optimum under the same first- and second-order limits, by our Bobrow
   solver (:func:`redundant_toc.solver.solve_time_optimal`): the lower bound of t_f, and
   pointwise the largest feasible sd, which caps the third-order solver's sd and seeds it.
2. The path dynamics on the third-order solver's grid (uniform, graded geometrically towards
   both ends, the kinks of the path bracketed), with q''' and the coefficients' derivatives
   a', b', c' (exact, from Pinocchio's RNEA derivatives) that the third-order rows need.
3. Sequential linear programming (:mod:`redundant_toc.timing.third_order`), then the trajectory
   resampled at the check rate and measured against every constraint, and streamed to the
   controller; while some limit is exceeded by more than ``max_ratio``, the solve is repeated
   with the second-order rows enforced at the intervals' midpoints too, then on a grid twice
   as fine.

A path whose q'' jumps (a task path with circular blends: its curvature jumps where a blend
meets a segment) is refused: the joint accelerations would jump there at any speed but zero, so
no motion within a jerk or torque-rate limit passes it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import cast

import numpy as np

from .constants import CONTROLLER_RATE_HZ
from .constraints.base import (
    Constraint,
    ConstraintRows,
    PathDynamics,
    ThirdOrderRows,
    VelocityRows,
    first_order,
    of_type,
    second_order,
    stack_rows,
    stack_third_rows,
    stack_velocity_rows,
    third_order,
)
from .constraints.third_order import TorqueRateLimits
from .dynamics import compute_path_dynamics
from .errors import ConstraintError, PathGeometryError, fmt_q
from .model.robot import RobotModel
from .paths.joint import JointPath
from .progress import progress_bar
from .timing.result import BobrowOptions
from .timing.third_order import (
    ThirdOrderOptions,
    ThirdOrderRowsOnGrid,
    end_levels_for,
    graded_grid,
    solve_third_order,
)
from .trajectory import Trajectory


def third_order_dynamics(robot: RobotModel, path: JointPath, s: np.ndarray,
                         rates: bool) -> PathDynamics:
    """The path dynamics on ``s`` with q''' and, with ``rates``, a', b', c' (torque rates)."""
    dyn = compute_path_dynamics(robot, path, s)
    dddq = np.atleast_2d(path.third_derivative(s))
    da = db = dc = None
    if rates:
        da, db, dc = robot.coefficient_rates(dyn.q, dyn.dq, dyn.ddq, dddq)
    return PathDynamics(s=dyn.s, q=dyn.q, dq=dyn.dq, ddq=dyn.ddq, a=dyn.a, b=dyn.b, c=dyn.c,
                        dddq=dddq, da=da, db=db, dc=dc)


def refuse_breakpoints(path: JointPath, constraints: Sequence[Constraint]) -> None:
    """Refuse a path whose q'' jumps inside (see the module docstring).

    Raises:
        PathGeometryError: naming the first breakpoint s and q there.
    """
    inner = [b for b in path.breakpoints if 0.0 < b < path.length]
    if not inner:
        return
    b = float(inner[0])
    kinds = " and ".join(sorted({c.kind.replace("_", " ") for c in third_order(constraints)}))
    raise PathGeometryError(
        f"the joint path's q'' jumps at s = {b:.6g} (q = {fmt_q(path.q(b))}; a blend of the "
        f"task path starts or ends there): the joint accelerations would jump at any speed but "
        f"zero, so no motion within the {kinds} limits passes it; round the corners with "
        f"curvature-continuous blends (path.blend = \"clothoid\") or drop the third-order limits",
        s_m=b, q_rad=path.q(b),
    )


#: a change of q'' over a grid interval that q''' does not account for, beyond this fraction of
#: the largest |q''|, is a jump of q'' the path does not declare
HIDDEN_JUMP_RTOL = 1e-3


def refuse_hidden_jumps(path: JointPath, dyn: PathDynamics, constraints) -> None:
    """Refuse a joint path whose q'' jumps where it declares no breakpoint (a null-space
    objective that switches, say, between the links nearest an obstacle): across a grid
    interval, q'' must change by what q''' integrates to (trapezoid rule) up to
    :data:`HIDDEN_JUMP_RTOL` of its largest magnitude.

    Raises:
        PathGeometryError: naming where (found to 1e-9 of the path by bisection) and by how much.
    """
    ddq, dddq, ds = dyn.ddq, dyn.dddq, np.diff(dyn.s)
    assert dddq is not None  # third_order_dynamics computes it
    change = ddq[1:] - ddq[:-1]
    expected = 0.5 * ds[:, None] * (dddq[1:] + dddq[:-1])
    scale = max(float(np.abs(ddq).max()), 1e-12)
    miss = np.abs(change - expected).max(axis=1)
    bad = np.flatnonzero(miss > HIDDEN_JUMP_RTOL * scale)
    if bad.size == 0:
        return
    k = int(bad[np.argmax(miss[bad])])
    lo, hi = float(dyn.s[k]), float(dyn.s[k + 1])
    for _ in range(40):   # where q'' changes most, to 1e-9 of the path: bisect on its change
        mid = 0.5 * (lo + hi)
        left = np.abs(path.derivatives(mid)[2] - path.derivatives(lo)[2]).max()
        right = np.abs(path.derivatives(hi)[2] - path.derivatives(mid)[2]).max()
        lo, hi = (lo, mid) if left >= right else (mid, hi)
        if hi - lo < 1e-9 * path.length:
            break
    at = 0.5 * (lo + hi)
    jump = float(np.abs(path.derivatives(hi)[2] - path.derivatives(lo)[2]).max())
    kinds = " and ".join(sorted({c.kind.replace("_", " ") for c in third_order(constraints)}))
    raise PathGeometryError(
        f"the joint path's q'' jumps by {jump:.3g} at s = {at:.6g} (q = {fmt_q(path.q(at))}), "
        f"where the path declares no breakpoint (a null-space objective that switches, e.g. "
        f"between the links nearest an obstacle, or a resolution that is not twice smooth): "
        f"the joint accelerations would jump there at any speed but zero, so no motion within "
        f"the {kinds} limits passes it; use a resolution whose joint path is smooth there (the "
        f"pseudoinverse, or other obstacle constants) or drop the third-order limits",
        s_m=at, q_rad=path.q(at),
    )


def _rows_on_grid(constraints, dyn, ds) -> ThirdOrderRowsOnGrid:
    second = [c.rows(dyn) for c in second_order(constraints)]
    first = [c.rows(dyn) for c in first_order(constraints)]
    third = [c.rows(dyn) for c in third_order(constraints)]
    for c, r in zip(second_order(constraints), second):
        if not isinstance(r, ConstraintRows):
            raise ConstraintError(f"the {c.kind} constraint (order 2) gave {type(r).__name__}")
        if r.bounds_fn is not None:
            raise ConstraintError(
                f"the {c.kind} constraint's bounds are a function of (s, sd) "
                f"({c.describe()}); the third-order solver takes bounds affine in sd: use "
                f"constant or velocity-dependent torque limits"
            )
    for c, r in zip(first_order(constraints), first):
        if not isinstance(r, VelocityRows):
            raise ConstraintError(f"the {c.kind} constraint (order 1) gave {type(r).__name__}")
    for c, r in zip(third_order(constraints), third):
        if not isinstance(r, ThirdOrderRows):
            raise ConstraintError(f"the {c.kind} constraint (order 3) gave {type(r).__name__}")
        if not (np.all(r.lo < 0.0) and np.all(r.hi > 0.0)):
            raise ConstraintError(f"the {c.kind} constraint's rows must admit rest (lo < 0 < hi)")
    if not third:
        raise ConstraintError("the slp solver needs a third-order constraint (joint jerk or "
                              "torque-rate limits); without one, use the bobrow solver")
    # each list's row type is checked above
    return ThirdOrderRowsOnGrid(
        s=dyn.s, ds=ds, second=stack_rows(cast("list[ConstraintRows]", second)) if second else None,
        velocity=stack_velocity_rows(cast("list[VelocityRows]", first)),
        third=stack_third_rows(cast("list[ThirdOrderRows]", third)),
    )


def _upper_samples(profile):
    """The second-order optimum sampled densely in time: (s, sd, sdd), 20001 instants."""
    return profile.sample(np.linspace(0.0, profile.duration_s, 20001))


def _upper_bound(samples, s: np.ndarray):
    """sd^2 of the second-order optimum at ``s`` (its samples interpolated in s), its largest
    |sdd|, and its |sdd| at the start and at the end."""
    ss, sd, sdd = samples
    return (np.interp(s, ss, sd * sd), float(np.max(np.abs(sdd))),
            (abs(float(sdd[0])), abs(float(sdd[-1]))))


def second_order_bound(robot: RobotModel, path: JointPath, constraints: Sequence[Constraint],
                       grid_points: int, options: BobrowOptions = BobrowOptions()):
    """The second-order optimum under the first- and second-order ones of ``constraints``, on
    ``grid_points`` points and not resampled (only its timing is used): the third-order
    solver's lower bound, cap and start.

    Raises:
        PathGeometryError: the path's q'' jumps inside (:func:`refuse_breakpoints`).
        ConstraintError: no constraint bounds the acceleration.
        RedundantTocError: from the second-order solve (holding, infeasible, ...).
    """
    from .solver import solve_profile

    refuse_breakpoints(path, constraints)
    lower_constraints = [c for c in constraints if c.order < 3]
    if not second_order(lower_constraints):
        raise ConstraintError(
            "the constraints do not bound the acceleration (no torque or joint-acceleration "
            "limits); the third-order solver starts from the second-order optimum: add them"
        )
    return solve_profile(robot, path, lower_constraints, grid_points, options)[1]


def jerk_limited_profile(robot: RobotModel, path: JointPath, constraints: Sequence[Constraint],
                         grid_points: int, lower, settings: ThirdOrderOptions | None = None):
    """The third-order solution on ``grid_points`` (graded, the kinks and the second-order
    switches made nodes), not resampled or checked.

    Args:
        lower: the second-order bound (:func:`second_order_bound`).

    Returns:
        (PathDynamics on the solver's grid, ThirdOrderSolution).
    """
    from .solver import check_holding

    settings = settings or ThirdOrderOptions()
    rates = bool(of_type(constraints, TorqueRateLimits))
    switch_points = sorted({float(sw.s_m) for sw in lower.switches})
    samples = _upper_samples(lower)
    _, sdd_scale, end_sdd = _upper_bound(samples, np.zeros(1))
    levels = settings.end_levels if settings.end_levels is not None else \
        end_levels_for(path.length, grid_points, lower.duration_s, sdd_scale)
    # the kinks of the path are bracketed by nodes, and the switches of the second-order
    # optimum, where the third-order one ramps, made nodes
    s, ds = graded_grid(path.length, grid_points, path.kinks, levels, switch_points)
    dyn = third_order_dynamics(robot, path, s, rates)
    refuse_hidden_jumps(path, dyn, constraints)
    check_holding(robot, constraints, dyn.s, dyn.q, dyn.c)
    x_upper, _, _ = _upper_bound(samples, s)
    rows = _rows_on_grid(constraints, dyn, ds)
    return dyn, solve_third_order(rows, x_upper, lower.duration_s, sdd_scale, settings, end_sdd)


def solve_jerk_limited(
    robot: RobotModel,
    path: JointPath,
    constraints: Sequence[Constraint],
    grid_points: int,
    options: BobrowOptions = BobrowOptions(),
    check_rate_hz: float = CONTROLLER_RATE_HZ,
    max_ratio: float = 1.001,
    max_refinements: int = 5,
    third_order_options: ThirdOrderOptions | None = None,
):
    """The time-optimal motion under third-order limits (the module docstring's steps).

    Returns:
        TimeOptimalResult with ``solver="slp"``, the :class:`JerkProfile` as its profile and
        the second-order optimum's duration as ``lower_bound_s``.

    Raises:
        PathGeometryError: the path's q'' jumps inside.
        ConstraintError: a constraint the third-order solver cannot take.
        RedundantTocError: from the second-order solve (infeasible, holding, ...), the LP, or
            LimitsExceededError when refinement does not bring every limit within ``max_ratio``.
    """
    from .features import exceeded
    from .solver import MAX_GRID_POINTS, TimeOptimalResult, verify

    t0 = time.perf_counter()
    lower = second_order_bound(robot, path, constraints, grid_points, options)
    solve_time = time.perf_counter() - t0
    check_time = 0.0
    n = int(grid_points)
    settings = third_order_options or ThirdOrderOptions()
    with progress_bar(max_refinements + 2, "third-order solve", "pass") as bar:
        for _ in range(max_refinements + 2):
            bar.set_postfix_str(f"{n} grid points", refresh=False)
            t1 = time.perf_counter()
            dyn, solution = jerk_limited_profile(robot, path, constraints, n, lower, settings)
            t2 = time.perf_counter()
            trajectory = Trajectory(robot, path, constraints, solution)
            verified = verify(trajectory, check_rate_hz, n, dyn)
            solve_time += t2 - t1
            check_time += time.perf_counter() - t2
            if verified.ratio <= max_ratio:
                return TimeOptimalResult(
                    solution, dyn, trajectory, verified.check, tuple(constraints), "slp",
                    int(grid_points), n, solve_time, check_time,
                    lower_bound_s=lower.duration_s, controller=verified.controller,
                    features=verified.features,
                )
            bar.update(1)
            tried = n
            if not settings.midpoints:   # first remedy: the rows at the midpoints too
                settings = replace(settings, midpoints=True)
                continue
            if 2 * n > MAX_GRID_POINTS:
                break
            n *= 2
    raise exceeded(trajectory, (verified.check, verified.features), verified.controller,
                   verified.worst, "slp", tried, max_ratio,
                   f" even after refining the grid from {int(grid_points)} points"
                   if tried != int(grid_points) else "")
