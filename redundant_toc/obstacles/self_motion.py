r"""The best clearance any redundancy resolution could reach: a scan of the self-motion manifold.

At a path point r(s), the configurations with fk(q) = r(s) form the self-motion manifold; with one
degree of redundancy (n = m + 1) it is a curve, traced here from the reference configuration q(s)
in both directions along the null vector of J (predictor) with Newton steps back onto
fk(q) = r(s) (corrector), until a singularity (sigma_min(J) below the threshold), a closed loop or
the step budget ends it. The trace goes on through configurations outside the joint ranges (the
admissible part of the curve can be in several pieces) but only configurations inside the ranges
(as given or with the angles wrapped to [-pi, pi)) count. Any continuous motion from q0 that keeps away from
singularities passes through this curve at s, so the largest clearance found on it bounds from
above the clearance that any resolution can keep at that s; the smallest of those bounds over s
bounds the whole motion. A negative bound means that no resolution can clear the obstacles.

The scan is a sampled one (``samples`` values of s, arc steps of ``step`` rad, the best sample
refined by a bounded search along the curve); it is a diagnostic for refusals and for the
automatic search of the obstacle constants, not a proof.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ObstacleError, fmt_q
from .clearance import obstacle_arrays, segment_clearances
from .obstacle import Obstacle

#: score of a configuration outside the joint ranges or singular, for the bounded refinement
_OUTSIDE = 1e3

#: arc step along the self-motion curve, rad
DEFAULT_STEP_RAD = 0.08


@dataclass(frozen=True)
class SelfMotionBound:
    """Best reachable clearance along the path.

    Attributes:
        s: (N,) path parameters scanned, m.
        best_clearance_m: (N,) largest clearance found on the self-motion curve at each s, m.
        q_best: (N, n) the configurations where it is reached, rad.
        link: (N,) 0-based link that limits the clearance there.   obstacle: (N,) 0-based.
    """

    s: np.ndarray
    best_clearance_m: np.ndarray
    q_best: np.ndarray
    link: np.ndarray
    obstacle: np.ndarray

    @property
    def bound_m(self) -> float:
        """Upper bound of the minimum clearance any resolution can keep, m."""
        return float(self.best_clearance_m.min())

    @property
    def worst_index(self) -> int:
        return int(np.argmin(self.best_clearance_m))


def scan_self_motion(
    robot,
    chain,
    task_path,
    joint_path,
    obstacles: Sequence[Obstacle],
    samples: int = 21,
    step: float = DEFAULT_STEP_RAD,
    singularity_threshold: float = 0.01,
    max_steps: int = 250,
) -> SelfMotionBound | None:
    """Largest clearance on the self-motion curve at ``samples`` values of s.

    Args:
        robot: the arm.   chain: its :class:`~.link_chain.LinkChain`.
        task_path: r(s).   joint_path: a resolution q(s) to start each curve from.
        obstacles: the obstacles.
        samples: number of s values (s = 0 is q0 itself: the start is fixed).
        step: arc step along the curve, rad.
        singularity_threshold: the curve ends where sigma_min(J) drops below this, m/rad.
        max_steps: steps per direction.

    Returns:
        The bound, or None when the arm has not exactly one degree of redundancy in a position
        task.
    """
    if robot.task != "position" or robot.nq != robot.task_dim + 1:
        return None
    centers, radii = obstacle_arrays(obstacles)
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad

    def clearance(q):
        return segment_clearances(chain.points(q), centers, radii, chain.radii)

    def wrap(q):
        return (q + np.pi) % (2.0 * np.pi) - np.pi

    def in_range(q):
        return bool(np.all((q >= lower) & (q <= upper)) or np.all((wrap(q) >= lower) & (wrap(q) <= upper)))

    def correct(q, r):
        """Newton onto fk(q) = r; returns q, sigma_min(J) and the unit null vector of J."""
        for _ in range(8):
            fk, J, _ = robot.kinematics(q)
            err = r - fk
            if np.linalg.norm(err) < 1e-11:
                break
            q = q + J.T @ np.linalg.solve(J @ J.T, err)
        _, sig, vt = np.linalg.svd(J)
        return q, sig[-1], vt[-1]

    s_grid = np.linspace(0.0, task_path.length, samples)
    q_ref = np.atleast_2d(joint_path.q(s_grid))
    best_c = np.empty(samples)
    best_q = np.empty_like(q_ref)
    link = np.empty(samples, dtype=int)
    obstacle = np.empty(samples, dtype=int)
    for k, (s, q0) in enumerate(zip(s_grid, q_ref)):
        r = task_path.position(s)
        top, top_q = float(clearance(q0).min()), q0
        _, _, null0 = correct(q0, r)
        top_dir = null0
        if k > 0:
            for sign in (1.0, -1.0):
                q, direction = q0, sign * null0
                for n_step in range(max_steps):
                    q, sigma, nxt = correct(q + step * direction, r)
                    if sigma < singularity_threshold:
                        break
                    direction = nxt if nxt @ direction >= 0.0 else -nxt
                    if in_range(q):
                        value = float(clearance(q).min())
                        if value > top:
                            top, top_q, top_dir = value, q, direction
                    if n_step > 2 and np.linalg.norm(wrap(q - q0)) < step:
                        break  # the curve closed on itself

            def neg(t, q_c=top_q, d=top_dir, r=r):  # refine between the neighbouring samples
                qt, sigma, _ = correct(q_c + t * d, r)
                if sigma < singularity_threshold or not in_range(qt):
                    return _OUTSIDE
                return -float(clearance(qt).min())

            from scipy.optimize import (
                minimize_scalar,  # imported here: only this step needs it
            )
            res = minimize_scalar(neg, bounds=(-step, step), method="bounded",
                                  options={"xatol": 1e-6})
            if res.fun < _OUTSIDE and -res.fun > top:
                top, top_q = -float(res.fun), correct(top_q + res.x * top_dir, r)[0]
        c = clearance(top_q)
        j, o = np.unravel_index(int(np.argmin(c)), c.shape)
        best_c[k], best_q[k], link[k], obstacle[k] = top, top_q, j, o
    return SelfMotionBound(s_grid, best_c, best_q, link, obstacle)


def refuse_unclearable(bound: SelfMotionBound | None, chain, task_path,
                       obstacles: Sequence[Obstacle]) -> None:
    """Refuse obstacles that no resolution can clear (a negative self-motion bound).

    Raises:
        ObstacleError: naming s, the path point, the best configuration, the link and obstacle.
    """
    if bound is None or bound.bound_m >= 0.0:
        return
    k = bound.worst_index
    o = int(bound.obstacle[k])
    s = float(bound.s[k])
    raise ObstacleError(
        f"no redundancy resolution can clear obstacle {o + 1} ({obstacles[o].describe()}): at "
        f"s = {s:.4f} m (r = {np.round(task_path.position(s), 4).tolist()} m) every configuration "
        f"of the arm's self-motion within the joint ranges keeps "
        f"{chain.link_names[int(bound.link[k])]} at least {-bound.best_clearance_m[k]:.4f} m "
        f"inside it (best q = {fmt_q(bound.q_best[k])}); move or shrink the obstacle or change "
        f"the path", s_m=s, q_rad=bound.q_best[k],
    )
