r"""Null-space motion: the self-motion climbs an objective (gradient projection, Liegeois 1977).

The tip follows the path by the pseudoinverse; the self-motion climbs a potential H(q):

.. math::
    q' = J^+ (u - J z) + z,\quad u = v + K e(s, q),\quad z = k\,\nabla H(q)^T,

i.e. q' = J^+ u + (I - J^+ J) z (e the task error of
:meth:`~redundant_toc.model.robot.RobotModel.task_error`: position, or position and orientation).
H is the sum of the chosen ``objectives``:

- ``"clearance"``: :class:`ClearancePotential`, H = sum over obstacles k and links j of
  ln d_jk(q), d_jk the clearance of link segment j from obstacle k (:mod:`.clearance`), so that
  the nearest links are pushed hardest (grad ln d = grad d / d);
- ``"joint_range"``: :class:`JointRangePotential`, H = -sum_i ((q_i - mid_i) / h_i)^2 over the
  joints with a finite range, h_i the half-range (Liegeois's joint-range criterion), pulling
  every joint toward the middle of its range.

Any number of obstacles and any degree of redundancy. k (``gain``, rad^2/m) sets how hard.

With y = (J J^T)^{-1} (u - J z), q' = J^T y + z and its consistent derivative along the path is

.. math::
    q'' = J'^T y + J^T y' + z',\quad
    y' = (J J^T)^{-1}\bigl(u' - J' z - J z' - (J' J^T + J J'^T) y\bigr),\quad
    u' = w + K (v - J q'),

which satisfies J q'' + J' q' = u'; z' = k (grad H)' with
(grad H)' = sum [(grad d)'/d - grad d (grad d . q')/d^2]. z' jumps where a segment's closest
point reaches or leaves a joint (the clamp of :mod:`.clearance`), so q'' can jump there.

:func:`null_space_rate` and :func:`null_space_rates` hold this algebra for any z(s, q); the
self-motion prescribed along the path by a B-spline (:mod:`.null_space_spline`) uses them too.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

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

#: the objectives the self-motion can climb
OBJECTIVES = ("clearance", "joint_range")


def _task_rate(robot, task_path, correction_gain, s, q, z):
    """v, J, J J^T, y = (J J^T)^{-1} (u - J z) and q' = J^T y + z at (s, q), for z (n,)."""
    fk, J, _ = robot.kinematics(q)
    v = task_path.tangent(s)
    u = v + correction_gain * robot.task_error(task_path, s, q, fk)
    JJt = J @ J.T
    y = np.linalg.solve(JJt, u - J @ z)
    return v, J, JJt, y, J.T @ y + z


def null_space_rate(robot, task_path, correction_gain: float, s: float, q: np.ndarray,
                    z: Callable[[float, np.ndarray], np.ndarray]) -> np.ndarray:
    r"""q' = J^+ u + (I - J^+ J) z(s, q), u = v + K e(s, q): the rate of every null-space
    resolution (rad/m).

    Args:
        robot: the arm.   task_path: r(s).   correction_gain: K, 1/m.
        s: path parameter, m.   q: (n,) joint angles, rad.
        z: (s, q) -> (n,) the self-motion term, rad/m.
    """
    return _task_rate(robot, task_path, correction_gain, s, q, z(s, q))[-1]


def null_space_rates(
    robot, task_path, correction_gain: float, s: float, q: np.ndarray,
    z: Callable[[float, np.ndarray], np.ndarray],
    dz: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    r"""q' (rad/m) of :func:`null_space_rate` and its consistent derivative q'' (rad/m^2).

    With y = (J J^T)^{-1} (u - J z), q' = J^T y + z and
    q'' = J'^T y + J^T y' + z', y' = (J J^T)^{-1} (u' - J' z - J z' - (J' J^T + J J'^T) y),
    u' = w + K (v - J q'), so that J q'' + J' q' = u'.

    Args:
        robot, task_path, correction_gain, s, q, z: as :func:`null_space_rate`.
        dz: (s, q, q') -> (n,) z' = dz/ds along the path, rad/m^2.
    """
    zq = z(s, q)
    v, J, JJt, y, dq = _task_rate(robot, task_path, correction_gain, s, q, zq)
    _, _, dJ = robot.kinematics(q, dq)
    dzq = dz(s, q, dq)
    du = task_path.curvature(s) + correction_gain * (v - J @ dq)
    dy = np.linalg.solve(JJt, du - dJ @ zq - J @ dzq - (dJ @ J.T + J @ dJ.T) @ y)
    return dq, dJ.T @ y + J.T @ dy + dzq


class ClearancePotential:
    r"""H(q) = sum_k sum_j ln d_jk(q) over the link capsules j (segments of radius
    ``link_radii``, 0 by default) and the obstacles k."""

    def __init__(self, obstacles: Sequence[Obstacle], link_radii=None) -> None:
        if not obstacles:
            raise ObstacleSpecError("the null-space resolution needs at least one obstacle")
        self.obstacles = tuple(obstacles)
        self.link_radii = None if link_radii is None else np.asarray(link_radii, dtype=float)

    def terms(self, P, Jp, dJp=None, dq=None):
        """H, grad H (nq,) and (grad H)' along dq (nq,) or None; smallest clearance d (m)."""
        nq = Jp.shape[2]
        H, grad = 0.0, np.zeros(nq)
        dgrad = None if dJp is None else np.zeros(nq)
        d_min = np.inf
        for obs in self.obstacles:
            d, g, dg = segment_distance_terms(P, Jp, dJp, dq, np.asarray(obs.center), obs.radius,
                                              self.link_radii)
            d_min = min(d_min, float(d.min()))
            if np.any(d <= 0.0):
                return -np.inf, grad, dgrad, d_min
            H += float(np.sum(np.log(d)))
            grad += np.sum(g / d[:, None], axis=0)
            if dgrad is not None:
                rate = g @ dq
                dgrad += np.sum(dg / d[:, None] - g * (rate / d**2)[:, None], axis=0)
        return H, grad, dgrad, d_min


class JointRangePotential:
    r"""H(q) = -sum_i ((q_i - mid_i) / h_i)^2 with h_i = (hi_i - lo_i) / 2 the half-range (a term
    0 for an unbounded joint): 0 with every joint at the middle of its range, -1 for each joint at
    an end of its range.

    Args:
        lower, upper: (n,) joint ranges, rad (or m).
    """

    def __init__(self, lower, upper) -> None:
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        finite = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
        span = np.where(finite, upper - lower, 1.0)
        self.mid = np.where(finite, 0.5 * (lower + upper), 0.0)
        self.weight = np.where(finite, 4.0 / span**2, 0.0)  # 1 / half-range^2

    def terms(self, q, dq=None):
        """H, grad H (n,) in 1/rad and (grad H)' = Hess H q' along dq (n,) or None."""
        d = np.asarray(q, dtype=float) - self.mid
        grad = -2.0 * self.weight * d
        dgrad = None if dq is None else -2.0 * self.weight * np.asarray(dq, dtype=float)
        return float(-np.sum(self.weight * d * d)), grad, dgrad


class NullSpaceObjective:
    """The sum of the chosen objectives: z = k grad H, its derivative along the path, the
    smallest clearance (inf without obstacles).

    Args:
        robot: the arm.   chain: its link chain (needed with "clearance").
        obstacles: the obstacles ("clearance" needs at least one).
        objectives: names among :data:`OBJECTIVES`.

    Raises:
        ObstacleSpecError: an unknown or repeated objective, none, or "clearance" without
            obstacles.
    """

    def __init__(self, robot, chain, obstacles, objectives) -> None:
        objectives = tuple(objectives)
        unknown = [o for o in objectives if o not in OBJECTIVES]
        if not objectives or unknown or len(set(objectives)) != len(objectives):
            raise ObstacleSpecError(
                f"the null-space objectives must be distinct names among "
                f"{', '.join(map(repr, OBJECTIVES))}; got {list(objectives)}"
            )
        if "clearance" in objectives and not obstacles:
            raise ObstacleSpecError(
                "the null-space objective \"clearance\" needs at least one obstacle; add one or "
                "use objectives = [\"joint_range\"]"
            )
        if obstacles and "clearance" not in objectives:
            raise ObstacleSpecError(
                "obstacles are given but the null-space objectives do not include "
                "\"clearance\": add it (the motion would ignore the obstacles)"
            )
        self.objectives = objectives
        self.chain = chain
        self.clearance = (ClearancePotential(obstacles, chain.radii)
                          if "clearance" in objectives else None)
        self.joint_range = (JointRangePotential(robot.joints.lower_rad, robot.joints.upper_rad)
                            if "joint_range" in objectives else None)

    def gradient(self, q, dq=None):
        """grad H (n,), (grad H)' along dq (n,) or None, and the smallest clearance (m)."""
        q = np.asarray(q, dtype=float)
        grad = np.zeros(q.shape[0])
        dgrad = None if dq is None else np.zeros(q.shape[0])
        d_min = np.inf
        if self.clearance is not None:
            P, Jp, dJp = self.chain.jacobians(q, dq)
            _, g, dg, d_min = self.clearance.terms(P, Jp, dJp, dq)
            grad = grad + g
            if dgrad is not None:
                dgrad = dgrad + dg
        if self.joint_range is not None:
            _, g, dg = self.joint_range.terms(q, dq)
            grad = grad + g
            if dgrad is not None:
                dgrad = dgrad + dg
        return grad, dgrad, d_min

    def min_clearance(self, q) -> float:
        """Smallest clearance of any link from any obstacle at q, m (inf without obstacles)."""
        if self.clearance is None:
            return np.inf
        P, Jp, _ = self.chain.jacobians(q)
        return self.clearance.terms(P, Jp)[3]


class NullSpaceJointPath(ResolvedJointPath):
    """Joint path of the null-space resolution; build it with :func:`resolve_null_space`.

    Attributes:
        objective: the objectives climbed (:class:`NullSpaceObjective`).   gain: k, rad^2/m.
        chain: the link chain (None without the clearance objective).
        potential: the clearance potential (None without it).
    """

    def __init__(self, robot, task_path, solution, options, chain, objective, gain,
                 check_points: int = 2001) -> None:
        super().__init__(robot, task_path, solution, options, check_points)
        self.chain = chain
        self.objective = objective
        self.potential = objective.clearance
        self.gain = float(gain)

    def _rates(self, s, q):
        k, objective = self.gain, self.objective
        return null_space_rates(
            self.robot, self.task_path, self.options.correction_gain, s, q,
            lambda s, q: k * objective.gradient(q)[0],
            lambda s, q, dq: k * objective.gradient(q, dq)[1],
        )


def resolve_null_space(
    robot,
    task_path,
    q0,
    obstacles: Sequence[Obstacle] = (),
    options: ResolutionOptions = ResolutionOptions(),
    gain: float = DEFAULT_NULL_SPACE_GAIN,
    check_points: int = 2001,
    chain: LinkChain | None = None,
    objectives: Sequence[str] | None = None,
) -> NullSpaceJointPath:
    r"""Integrate q' = J^+ u + (I - J^+ J) k grad H from q0 along ``task_path``.

    Args:
        robot: the arm (any degree of redundancy; a position or a pose task).
        task_path: r(s), starting at fk(q0).
        q0: (n,) initial joint angles, rad.
        obstacles: the obstacles of the "clearance" objective (weights, powers and beta are not
            used).
        options: tolerances, task correction gain K (1/m), singularity threshold.
        gain: k, rad^2/m; positive.
        check_points: grid on which the tracking error is recorded.
        chain: the arm's link chain (built when omitted and needed).
        objectives: names among :data:`OBJECTIVES`; default ("clearance",) with obstacles,
            ("joint_range",) without.

    Raises:
        ObstacleSpecError: a gain that is not positive, bad objectives (see
            :class:`NullSpaceObjective`).
        CollisionError: a link reaches an obstacle (s, q named).
        SingularConfigurationError, JointLimitError, WorkspaceError: as the pseudoinverse.
    """
    if not np.isfinite(gain) or gain <= 0.0:
        raise ObstacleSpecError(f"the null-space gain must be positive (rad^2/m); got {gain!r}")
    obstacles = tuple(obstacles)
    if objectives is None:
        objectives = ("clearance",) if obstacles else ("joint_range",)
    if "clearance" in tuple(objectives):
        chain = chain or LinkChain(robot)
    objective = NullSpaceObjective(robot, chain, obstacles, objectives)
    K = options.correction_gain

    def rate(s, q):
        return null_space_rate(robot, task_path, K, s, q,
                               lambda s, q: gain * objective.gradient(q)[0])

    d_min = objective.min_clearance

    def refuse_contact(s, q):
        raise CollisionError(
            f"the null_space joint path reaches an obstacle at s = {s:.4f} m, q = {fmt_q(q)} "
            f"(clearance {d_min(q):.4f} m): the null-space push (gain {gain:g} rad^2/m) cannot "
            f"hold it off; raise null_space_gain or use method=\"inverse_function\"",
            s_m=s, q_rad=q, parameters=("null_space_gain", "method"),
        )

    def explain_failure(s, q):
        if d_min(q) < NEAR_CONTACT_M:
            raise CollisionError(
                f"the null_space joint path cannot be integrated past s = {s:.4f} m, "
                f"q = {fmt_q(q)}: a link is {d_min(q):.4f} m from an obstacle and the push "
                f"grad ln d (gain {gain:g} rad^2/m) becomes stiff there; use "
                f"method=\"inverse_function\", change null_space_gain, or move the obstacle",
                s_m=s, q_rad=q, parameters=("method", "null_space_gain"),
            )

    guards = standard_guards(robot, options)
    if objective.clearance is not None:
        guards.append(Guard(lambda s, q: d_min(q), refuse_contact))
    sol = integrate_rates(robot, task_path, q0, rate, guards, options, explain_failure)
    return NullSpaceJointPath(robot, task_path, sol, options, chain, objective, gain, check_points)
