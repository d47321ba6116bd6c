r"""Obstacle avoidance in the null space of the task Jacobian (gradient projection, Liegeois 1977).

The tip follows the path by the pseudoinverse; the self-motion climbs a clearance potential

.. math::
    q' = J^+ (u - J z) + z,\quad u = v + K (r - \mathrm{fk}(q)),\quad z = k\,\nabla H(q)^T,
    \qquad H(q) = \sum_{\text{obstacles}} \sum_{\text{links}} \ln d_{jk}(q),

i.e. q' = J^+ u + (I - J^+ J) z, with d_{jk} the clearance of link segment j from obstacle k
(:mod:`.clearance`), so that the nearest links are pushed hardest (grad ln d = grad d / d). Any
number of obstacles and any degree of redundancy. k (``gain``, rad^2/m) sets how hard.

With y = (J J^T)^{-1} (u - J z), q' = J^T y + z and its consistent derivative along the path is

.. math::
    q'' = J'^T y + J^T y' + z',\quad
    y' = (J J^T)^{-1}\bigl(u' - J' z - J z' - (J' J^T + J J'^T) y\bigr),\quad
    u' = w + K (v - J q'),

which satisfies J q'' + J' q' = u'; z' = k (grad H)' with
(grad H)' = sum [(grad d)'/d - grad d (grad d . q')/d^2]. z' jumps where a segment's closest
point reaches or leaves a joint (the clamp of :mod:`.clearance`), so q'' can jump there.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ..errors import CollisionError, ObstacleSpecError, fmt_q
from ..model.link_chain import LinkChain
from ..obstacles.clearance import segment_distance_terms
from ..obstacles.obstacle import Obstacle
from .base import Guard, ResolvedJointPath, integrate_rates, standard_guards
from .pseudoinverse import ResolutionOptions

#: gain k of the null-space term, rad^2/m. On example 3 it lifts link 2's clearance from 6 cm
#: (pseudoinverse) to 21 cm (1 rad^2/m: 12 cm; 10 rad^2/m: the self-motion swings the arm so
#: far that the motion is 14 % slower than the pseudoinverse one).
DEFAULT_NULL_SPACE_GAIN = 3.0

#: an integration failure with a link closer than this to an obstacle is reported as a collision
NEAR_CONTACT_M = 0.02


class ClearancePotential:
    r"""H(q) = sum_k sum_j ln d_jk(q) over the link segments j and the obstacles k."""

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        if not obstacles:
            raise ObstacleSpecError("the null-space resolution needs at least one obstacle")
        self.obstacles = tuple(obstacles)

    def terms(self, P, Jp, dJp=None, dq=None):
        """H, grad H (nq,) and (grad H)' along dq (nq,) or None; smallest clearance d (m)."""
        nq = Jp.shape[2]
        H, grad = 0.0, np.zeros(nq)
        dgrad = None if dJp is None else np.zeros(nq)
        d_min = np.inf
        for obs in self.obstacles:
            d, g, dg = segment_distance_terms(P, Jp, dJp, dq, np.asarray(obs.center), obs.radius)
            d_min = min(d_min, float(d.min()))
            if np.any(d <= 0.0):
                return -np.inf, grad, dgrad, d_min
            H += float(np.sum(np.log(d)))
            grad += np.sum(g / d[:, None], axis=0)
            if dgrad is not None:
                rate = g @ dq
                dgrad += np.sum(dg / d[:, None] - g * (rate / d**2)[:, None], axis=0)
        return H, grad, dgrad, d_min


class NullSpaceJointPath(ResolvedJointPath):
    """Joint path of the null-space resolution; build it with :func:`resolve_null_space`."""

    def __init__(self, robot, task_path, solution, options, chain, potential, gain,
                 check_points: int = 2001) -> None:
        super().__init__(robot, task_path, solution, options, check_points)
        self.chain = chain
        self.potential = potential
        self.gain = float(gain)

    def _rates(self, s, q):
        K, k = self.options.correction_gain, self.gain
        path = self.task_path
        r, v, w = path.position(s), path.tangent(s), path.curvature(s)
        P, Jp, _ = self.chain.jacobians(q)
        J = Jp[-1]
        z = k * self.potential.terms(P, Jp)[1]
        JJt = J @ J.T
        y = np.linalg.solve(JJt, v + K * (r - P[-1]) - J @ z)
        dq = J.T @ y + z
        _, _, dJp = self.chain.jacobians(q, dq)
        dJ = dJp[-1]
        dz = k * self.potential.terms(P, Jp, dJp, dq)[2]
        du = w + K * (v - J @ dq)
        dy = np.linalg.solve(JJt, du - dJ @ z - J @ dz - (dJ @ J.T + J @ dJ.T) @ y)
        return dq, dJ.T @ y + J.T @ dy + dz


def resolve_null_space(
    robot,
    task_path,
    q0,
    obstacles: Sequence[Obstacle],
    options: ResolutionOptions = ResolutionOptions(),
    gain: float = DEFAULT_NULL_SPACE_GAIN,
    check_points: int = 2001,
    chain: Optional[LinkChain] = None,
) -> NullSpaceJointPath:
    r"""Integrate q' = J^+ u + (I - J^+ J) k grad H from q0 along ``task_path``.

    Args:
        robot: the arm (any degree of redundancy).
        task_path: r(s), starting at fk(q0).
        q0: (n,) initial joint angles, rad.
        obstacles: at least one obstacle (weights, powers and beta are not used).
        options: tolerances, task correction gain K (1/m), singularity threshold.
        gain: k, rad^2/m; positive.
        check_points: grid on which the tracking error is recorded.
        chain: the arm's link chain (built when omitted).

    Raises:
        ObstacleSpecError: no obstacle or a gain that is not positive.
        CollisionError: a link reaches an obstacle (s, q named).
        SingularConfigurationError, JointLimitError, WorkspaceError: as the pseudoinverse.
    """
    if not np.isfinite(gain) or gain <= 0.0:
        raise ObstacleSpecError(f"the null-space gain must be positive (rad^2/m); got {gain!r}")
    chain = chain or LinkChain(robot)
    potential = ClearancePotential(obstacles)
    K = options.correction_gain

    def rate(s, q):
        P, Jp, _ = chain.jacobians(q)
        J = Jp[-1]
        z = gain * potential.terms(P, Jp)[1]
        u = task_path.tangent(s) + K * (task_path.position(s) - P[-1])
        return J.T @ np.linalg.solve(J @ J.T, u - J @ z) + z

    def d_min(q):
        P, Jp, _ = chain.jacobians(q)
        return potential.terms(P, Jp)[3]

    def refuse_contact(s, q):
        raise CollisionError(
            f"the null_space joint path reaches an obstacle at s = {s:.4f} m, q = {fmt_q(q)} "
            f"(clearance {d_min(q):.4f} m): the null-space push (gain {gain:g} rad^2/m) cannot "
            f"hold it off; raise [redundancy] null_space_gain or use method = \"inverse_function\""
        )

    def explain_failure(s, q):
        if d_min(q) < NEAR_CONTACT_M:
            raise CollisionError(
                f"the null_space joint path cannot be integrated past s = {s:.4f} m, "
                f"q = {fmt_q(q)}: a link is {d_min(q):.4f} m from an obstacle and the push "
                f"grad ln d (gain {gain:g} rad^2/m) becomes stiff there; use [redundancy] "
                f"method = \"inverse_function\", change null_space_gain, or move the obstacle"
            )

    guards = standard_guards(robot, options) + [Guard(lambda s, q: d_min(q), refuse_contact)]
    sol = integrate_rates(robot, task_path, q0, rate, guards, options, explain_failure)
    return NullSpaceJointPath(robot, task_path, sol, options, chain, potential, gain, check_points)
