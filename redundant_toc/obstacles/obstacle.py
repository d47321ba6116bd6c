r"""Obstacles in the task plane (docs/theory.md §4) and the checks on where they are.

An obstacle is a circle (a point when its radius is 0) in the task coordinates: (x, y) for the
planar reference arm (a sphere for a 3-D task). The inverse-kinematic function
F(q) = sum_i alpha_i s_i^(a_i) [5.1] uses its centre; clearance (:mod:`.clearance`) is measured
from every link segment to the circle.

:func:`check_placement` refuses, before any joint path is computed, an obstacle that no
redundancy resolution can avoid for geometric reasons: one on or next to the end-effector path
(the tip must pass there), and one on top of a joint of the start configuration (s_i = 0 makes
[J; grad F] singular, and the arm would start inside it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..brent import fminbound
from ..errors import ObstacleError, ObstacleSpecError, fmt_q

#: An obstacle circle closer than this to the end-effector path is refused, in m: the tip passes
#: within this distance whatever the resolution, and s_n -> 0 makes [J; grad F] singular.
PATH_MARGIN_M = 0.01

#: An obstacle circle closer than this to a joint of the start configuration is refused, in m.
JOINT_MARGIN_M = 0.01


def _finite_tuple(values, what: str, length: int | None = None) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ObstacleSpecError(f"{what} must be a list of numbers; got {values!r}") from None
    if not out or (length is not None and len(out) != length):
        want = f"{length} numbers" if length is not None else "a non-empty list of numbers"
        raise ObstacleSpecError(f"{what} must be {want}; got {values!r}")
    if not all(math.isfinite(v) for v in out):
        raise ObstacleSpecError(f"{what} must be finite; got {values!r}")
    return out


@dataclass(frozen=True)
class Obstacle:
    r"""A circular obstacle in the task plane.

    Attributes:
        center: (x_c, y_c) in m (one number per task axis).
        radius: m; 0 for a point obstacle. Clearance is measured to the circle.
        weights: alpha_i of F, one per link end point (n numbers), or None (found automatically).
        powers: a_i of F (n non-zero numbers), or None (found automatically).
        beta: (beta1, beta2) of F(q(s)) = beta0 + beta1 s + beta2 s^2 (beta0 = F(q0)), in units
            of F per m and per m^2, or None (found automatically).

    Raises:
        ObstacleSpecError: a non-finite or negative radius, a power equal to 0 (s^0 = 1 gives F no
            gradient: [J; grad F] is singular), all weights 0, or a wrong length.
    """

    center: tuple[float, ...]
    radius: float = 0.0
    weights: tuple[float, ...] | None = None
    powers: tuple[float, ...] | None = None
    beta: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "center", _finite_tuple(self.center, "obstacle center"))
        radius = float(self.radius)
        if not math.isfinite(radius) or radius < 0.0:
            raise ObstacleSpecError(f"obstacle radius must be finite and >= 0 m; got {self.radius!r}")
        set_(self, "radius", radius)
        if self.weights is not None:
            w = _finite_tuple(self.weights, "obstacle weights")
            if not any(w):
                raise ObstacleSpecError(
                    "obstacle weights are all 0: F(q) is constant and [J; grad F] singular; "
                    "give at least one non-zero weight (or omit weights to have them found)"
                )
            set_(self, "weights", w)
        if self.powers is not None:
            a = _finite_tuple(self.powers, "obstacle powers")
            zero = [i + 1 for i, x in enumerate(a) if x == 0.0]
            if zero:
                raise ObstacleSpecError(
                    f"obstacle power a_{zero[0]} = 0: s^0 = 1 has no gradient, so "
                    f"[J; grad F] is singular; use a_i > 1 for a push that fades with distance "
                    f"or 0 < a_i < 1 for a stronger one (docs/theory.md §4.3)"
                )
            set_(self, "powers", a)
        if self.weights is not None and self.powers is not None:
            if len(self.weights) != len(self.powers):
                raise ObstacleSpecError(
                    f"obstacle weights and powers must have the same length (one per link); got "
                    f"{len(self.weights)} and {len(self.powers)}"
                )
        if self.beta is not None:
            set_(self, "beta", _finite_tuple(self.beta, "obstacle beta (beta1, beta2)", 2))

    @property
    def has_constants(self) -> bool:
        """True when weights, powers and beta are all given (nothing to search)."""
        return self.weights is not None and self.powers is not None and self.beta is not None

    def describe(self) -> str:
        c = ", ".join(f"{x:.4g}" for x in self.center)
        return f"obstacle at ({c}) m, radius {self.radius:.4g} m"


def check_obstacle_sizes(obstacles: Sequence[Obstacle], links: int, task_dim: int) -> None:
    """Refuse obstacles whose centre, weights or powers have the wrong length for the arm.

    Raises:
        ObstacleSpecError: naming the obstacle (1-based) and what to change.
    """
    for k, obs in enumerate(obstacles, 1):
        if len(obs.center) != task_dim:
            raise ObstacleSpecError(
                f"obstacle {k}: center has {len(obs.center)} numbers but the task has "
                f"{task_dim} axes"
            )
        for what, vals in (("weights", obs.weights), ("powers", obs.powers)):
            if vals is not None and len(vals) != links:
                raise ObstacleSpecError(
                    f"obstacle {k}: {what} has {len(vals)} numbers but the arm has {links} links "
                    f"(one per link end point)"
                )


def path_distance(task_path, center: np.ndarray, samples: int = 2001) -> tuple[float, float]:
    """Smallest distance (m) from the task path to ``center`` and the s (m) where it occurs."""
    s = np.linspace(0.0, task_path.length, samples)
    dist = np.linalg.norm(task_path.position(s) - center, axis=1)
    k = int(np.argmin(dist))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, samples - 1)]
    if hi > lo:  # refined between the neighbouring samples (scipy's bounded minimize_scalar)
        x, fun = fminbound(lambda x: float(np.linalg.norm(task_path.position(x) - center)),
                           lo, hi, xatol=1e-9)
        if fun < dist[k]:
            return float(fun), float(x)
    return float(dist[k]), float(s[k])


def check_placement(chain, task_path, q0, obstacles: Sequence[Obstacle]) -> None:
    """Refuse obstacles on or next to the end-effector path, or on top of a start joint.

    Args:
        chain: the arm's :class:`~.link_chain.LinkChain`.
        task_path: r(s), starting at fk(q0).
        q0: (n,) start joint angles, rad.
        obstacles: the obstacles.

    Raises:
        ObstacleError: naming the obstacle, the s or joint, the distance and what to change.
    """
    P0 = chain.points(q0)
    names = [chain.model.names[j] for j in chain.chain] + [chain.robot.tip_frame]
    for k, obs in enumerate(obstacles, 1):
        c = np.asarray(obs.center)
        dist, s_at = path_distance(task_path, c)
        dist -= float(chain.radii[-1])  # the last link's capsule is about the tip
        capsule = (f" (less the last link's capsule radius {chain.radii[-1]:.4g} m)"
                   if chain.radii[-1] > 0.0 else "")
        if dist - obs.radius < PATH_MARGIN_M:
            where = "on" if dist - obs.radius < 1e-3 else "next to"
            raise ObstacleError(
                f"obstacle {k} ({obs.describe()}) is {where} the end-effector path: the path "
                f"passes {dist - obs.radius:.4f} m from it{capsule} at s = {s_at:.4f} m "
                f"(r = {np.round(task_path.position(s_at), 4).tolist()} m), and the tip must "
                f"follow the path whatever the redundancy resolution (margin "
                f"{PATH_MARGIN_M:g} m); move the obstacle or the path", s_m=s_at,
            )
        gaps = np.linalg.norm(P0 - c, axis=1) - obs.radius
        j = int(np.argmin(gaps))
        if gaps[j] < JOINT_MARGIN_M:
            raise ObstacleError(
                f"obstacle {k} ({obs.describe()}) is on top of {names[j]} of the start "
                f"configuration q0 = {fmt_q(np.asarray(q0))}: {gaps[j]:.4f} m away (margin "
                f"{JOINT_MARGIN_M:g} m), where the distance s_i has no gradient and "
                f"[J; grad F] is singular; move the obstacle or change the initial joint angles",
                q_rad=q0, joint=names[j],
            )
