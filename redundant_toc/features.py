r"""The check of a solved motion at the instants a uniform resampling cannot see.

A check at the controller's rate (1 kHz) sees the motion every millisecond; a feature of the path
shorter than that -- a corner blend of 1e-9 m, the pieces of a spline through 10 000 waypoints,
the interval between two grid points of the solver -- can lie between two instants and hold a
torque far beyond its bound (the source's §6.3 check and toppra's interpolation constraint alike
see only their own instants). :func:`feature_sample` therefore samples the motion also

- on each side of where the path's q'' may jump or its q''' may
  (:attr:`~redundant_toc.JointPath.breakpoints`: where a blend starts or ends, a segment joint;
  :attr:`~redundant_toc.JointPath.kinks`: a spline's knots, the turns of a clothoid blend), just
  outside the solvers' bracket of it, and midway between consecutive ones (inside each blend
  however short, inside each spline piece),
- on both sides of each switch of the control (sdd jumps there), unless inside the solver's
  bracket of a breakpoint (:func:`in_bracket`, where the plan bridges the jump of q''),
- at every grid point of the solved profile (where the solver's coefficients are exact; our
  solver's path dynamics there are reused, so no path evaluation is repeated), at the time the
  profile passes it, but the two that bracket a breakpoint (a bridge of the plan across the
  jump may start there; the sides of the breakpoint are sampled just outside instead).

:func:`exceeded` turns the largest ratio of that check, of the uniform one and of the
controller's view into the refusal the package makes of a motion beyond its limits: a
:class:`~redundant_toc.errors.LimitsExceededError` saying which limit, how far, where (s, t, q)
and for which joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .dynamics import BREAK_GAP
from .errors import LimitsExceededError, fmt_q
from .trajectory import Trajectory, TrajectorySample

if TYPE_CHECKING:
    from .constraints.base import PathDynamics
    from .stream import ControllerCheck

#: a switch is sampled this fraction of the duration before and after it (sdd jumps there)
SWITCH_GAP = 1e-9


#: a breakpoint or kink b is sampled at b -/+ this times the length: on each side just outside
#: the solvers' bracket of it (grid points b -/+ :data:`~redundant_toc.dynamics.BREAK_GAP` times
#: the length), where the profile and the path are on the same side of the jump
BREAK_SIDE = 2.0 * BREAK_GAP


def path_features(path, jerk: bool = False) -> np.ndarray:
    r"""The path points a check must see, in the path's unit, sorted: each side of every
    breakpoint (b -/+ :data:`BREAK_SIDE` times the length: q'' jumps there), every kink (its
    sides likewise with ``jerk``, a profile whose jerk is checked: q''' jumps there), and the
    midpoint of each interval between consecutive ones (the inside of a
    blend however short, of each spline piece; the ends count as interval bounds, not as
    points).

    Inside the solvers' bracket of such a point b, [b - BREAK_GAP L, b + BREAK_GAP L] (our
    solver's grid, the third-order solver's nodes), the plan passes from one side's
    acceleration (or jerk) to the other's (the torque, or its rate, jumps at b at any speed but
    zero): only a midpoint that lies there is sampled there, for a feature shorter than the
    bracket itself (a blend of 1e-9 m), where the q'' sd^2 term alone decides.
    """
    L = float(path.length)
    special = _special(path)
    if not special.size:
        return special
    edges = np.concatenate(([0.0], special, [L]))
    mid = 0.5 * (edges[:-1] + edges[1:])
    kinks = np.array([x for x in path.kinks if 0.0 < x < L])
    jumps = special if jerk else np.array([x for x in path.breakpoints if 0.0 < x < L])
    side = BREAK_SIDE * L
    sides = np.concatenate((jumps - side, jumps + side))
    # a side beyond the next feature belongs to it, not to this one: dropped
    nearest = _distance(sides, edges)
    sides = sides[(nearest >= side * (1.0 - 1e-9)) & (sides > 0.0) & (sides < L)]
    return _sorted_set(np.concatenate((sides, mid, [] if jerk else kinks)))


def _special(path) -> np.ndarray:
    """The breakpoints and kinks inside the path, sorted."""
    L = float(path.length)
    return _sorted_set([x for x in (*path.breakpoints, *path.kinks) if 0.0 < x < L])


def feature_sample(trajectory: Trajectory, reference: TrajectorySample,
                   dyn: PathDynamics | None = None) -> TrajectorySample | None:
    """The motion at the instants of the module docstring (path features, switches, grid).

    Args:
        trajectory: the solved motion.
        reference: its uniform sample (in time order), to bracket the points' times.
        dyn: the path dynamics on the solver's grid (reused there); None: the profile's own
            grid times when it has them (toppra's ``t``), else none.

    Returns:
        the sample (instants not in time order), or None when there is nothing to add.
    """
    parts = []
    points = path_features(trajectory.path, jerk=hasattr(trajectory.profile, "sample3"))
    if points.size:   # at s(t) itself: the side of a breakpoint the profile's sdd is on
        parts.append(trajectory.sample(trajectory.times_at(points, reference)))
    T = trajectory.duration_s
    times = [t for sw in trajectory.switches
             for t in (sw.t_s - SWITCH_GAP * T, sw.t_s + SWITCH_GAP * T)]
    grid_t = getattr(trajectory.profile, "t", None)   # toppra's grid times, exact
    if dyn is None and isinstance(grid_t, np.ndarray):
        times.extend(grid_t.tolist())
    if times:
        sample = trajectory.sample(np.clip(times, 0.0, T))
        keep = ~in_bracket(trajectory.path, sample.s)
        if keep.any():
            parts.append(sample if keep.all() else _take(sample, keep))
    if dyn is not None and dyn.s.ndim == 1:
        keep = ~in_bracket(trajectory.path, dyn.s)   # b -/+ gap: a bridge may start there
        on = dyn if keep.all() else _dyn_take(dyn, keep)
        parts.append(trajectory.sample_at(on.s, dyn=on, reference=reference))
    return TrajectorySample.concatenate(parts) if parts else None


def _sorted_set(values) -> np.ndarray:
    """The distinct values, sorted (np.unique without its first-call import of numpy.ma,
    20-60 ms in a fresh process)."""
    x = np.sort(np.asarray(values, dtype=float).ravel())
    out: np.ndarray = x[np.concatenate(([True], x[1:] != x[:-1]))] if x.size else x
    return out


def in_bracket(path, s: np.ndarray) -> np.ndarray:
    """(K,) whether each s lies in the solvers' bracket of a breakpoint or kink of ``path``,
    within 1.5 :data:`~redundant_toc.dynamics.BREAK_GAP` times the length of it: where the plan
    passes from one side's acceleration (or jerk) to the other's (a bridge across the jump of
    q'' or q''')."""
    special = _special(path)
    if not special.size or not s.size:
        return np.zeros(s.shape, dtype=bool)
    out: np.ndarray = _distance(s, special) <= 1.5 * BREAK_GAP * float(path.length)
    return out


def _distance(x: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(K,) distance of each x to the nearest of the sorted ``points`` (at least one)."""
    k = np.clip(np.searchsorted(points, x), 1, max(points.size - 1, 1))
    below = np.abs(x - points[k - 1])
    above = np.abs(points[np.minimum(k, points.size - 1)] - x)
    out: np.ndarray = np.minimum(below, above)
    return out


def _dyn_take(dyn: PathDynamics, keep: np.ndarray) -> PathDynamics:
    """The grid points of ``dyn`` where ``keep`` is True (no interval marked as a break)."""
    arrays = {name: getattr(dyn, name)[keep] for name in
              ("s", "q", "dq", "ddq", "a", "b", "c", "dddq", "da", "db", "dc")
              if getattr(dyn, name) is not None}
    return replace(dyn, breaks=(), **arrays)


def _take(sample: TrajectorySample, keep: np.ndarray) -> TrajectorySample:
    """The instants of ``sample`` where ``keep`` is True."""
    fields: dict[str, Any] = {
        name: (None if getattr(sample, name) is None else getattr(sample, name)[keep])
        for name in sample.__dataclass_fields__ if name != "ratios"}
    return TrajectorySample(ratios={k: v[keep] for k, v in sample.ratios.items()}, **fields)


class Worst(NamedTuple):
    """Where a limit is exceeded most.

    Attributes:
        kind: the constraint's kind.   ratio: its ratio there (1 at the bound).
        t_s: when, s.   s_m: where on the path (its unit).   row: the row (joint) or None.
        q_rad: (n,) the joint angles there.   seen_by: "exact" or "controller".
    """

    kind: str
    ratio: float
    t_s: float
    s_m: float
    row: int | None
    q_rad: np.ndarray
    seen_by: str


def worst(trajectory: Trajectory, samples: Sequence[TrajectorySample | None],
          controller: ControllerCheck | None, kind: str) -> Worst:
    """Where the limit ``kind`` comes closest to (or goes farthest past) its bound, over the
    samples' instants and the controller's view."""
    best = Worst(kind, -np.inf, 0.0, 0.0, None, trajectory.path.q(0.0), "exact")
    for smp in samples:
        if smp is None or kind not in smp.ratios or not smp.ratios[kind].size:
            continue
        r = smp.ratios[kind]
        k, j = np.unravel_index(int(np.argmax(r)), r.shape)
        if r[k, j] > best.ratio:
            best = Worst(kind, float(r[k, j]), float(smp.t[k]), float(smp.s[k]), int(j),
                         smp.q[k], "exact")
    if controller is not None and kind in controller.ratios:
        value = float(controller.ratios[kind])
        if value > best.ratio:
            t, j = controller.worst[kind]
            t = float(np.clip(t, 0.0, trajectory.duration_s))
            s = float(trajectory.profile.sample(np.array([t]))[0][0])
            best = Worst(kind, value, t, s, int(j), trajectory.path.q(s), "controller")
    return best


def exceeded(trajectory: Trajectory, samples: Sequence[TrajectorySample | None],
             controller: ControllerCheck | None, kind: str, solver: str,
             grid_points: int, tolerance: float, after: str = "") -> LimitsExceededError:
    """The refusal of a motion whose ``kind`` limit is exceeded beyond ``tolerance`` (a ratio).

    Args:
        trajectory: the motion.   samples: its checks.   controller: the controller's view.
        kind: the limit exceeded most.   solver: who made the motion.
        grid_points: the grid it was solved on.   tolerance: the largest admissible ratio.
        after: what was tried already, for the message (e.g. " even after refining the grid").
    """
    w = worst(trajectory, samples, controller, kind)
    names = trajectory.robot.joints.names
    joint = names[w.row] if w.row is not None and w.row < len(names) and _per_joint(
        trajectory, samples, kind) else None
    what = kind.replace("_", " ")
    of = f"{joint}'s" if joint else "its"
    seen = " as the controller sees the stream" if w.seen_by == "controller" else ""
    return LimitsExceededError(
        f"{solver}'s motion on {grid_points} grid points exceeds the {what} limits{after}: "
        f"{what} {100 * w.ratio:.4g} % of {of} limit{seen} at s = {w.s_m:.6g} "
        f"(t = {w.t_s:.6g} s, q = {fmt_q(w.q_rad)}), where at most {100 * tolerance:.4g} % "
        f"is accepted; the path has a feature there shorter than the solver's grid resolves "
        f"(a tiny blend, closely spaced waypoints): refine the grid or smooth the path",
        s_m=w.s_m, q_rad=w.q_rad, joint=joint, constraint=kind, t_s=w.t_s, ratio=w.ratio,
        solver=solver)


def _per_joint(trajectory: Trajectory, samples, kind: str) -> bool:
    """Whether the ``kind`` ratios have one column per joint (so a row is a joint)."""
    for smp in samples:
        if smp is not None and kind in smp.ratios:
            return bool(smp.ratios[kind].shape[1] == trajectory.robot.nq)
    return True


__all__ = ["BREAK_SIDE", "SWITCH_GAP", "Worst", "exceeded", "feature_sample", "in_bracket",
           "path_features", "worst"]
