r"""Obstacle avoidance by an inverse-kinematic function (docs/theory.md §4.3, Pang 1991 ch. 5).

With s_{k,i} = |p_i(q) - c_k| the distance from the end point of link i to the centre of obstacle
k [5.2, 5.3], the function

.. math::
    F(q) = \sum_k \sum_i \alpha_{k,i}\, s_{k,i}^{a_{k,i}}                         \quad [5.1]

is held to F(q(s)) = F_t(s) = beta0 + beta1 s + beta2 s^2 in the *path parameter* s (beta0 = F(q0);
beta1, beta2 the sums over the obstacles), which keeps the joint path geometric (the source's
polynomial in time [5.5] couples it to the timing). One extra equation in total, so one degree of
redundancy (n = m + 1) makes the augmented Jacobian A = [J; grad F] square and the joint path
unique [§5.2.2]. With the closed-loop correction on both rows,

.. math::
    A(q)\, q' = u = \begin{bmatrix} v + K (r - \mathrm{fk}(q)) \\
                     F_t' + K_F (F_t - F(q)) \end{bmatrix},

integrated with DOP853 and dense output. Differentiating A q' = u along the path gives the
consistent

.. math::
    q'' = A^{-1}\bigl(u' - A' q'\bigr),\quad
    u' = \begin{bmatrix} w + K (v - J q') \\ 2\beta_2 + K_F (F_t' - \nabla F\, q') \end{bmatrix},
    \quad A' = \begin{bmatrix} J' \\ (\nabla F)' \end{bmatrix}.

Closed forms, with d_i = p_i - c, J_i the Jacobian of p_i (Pinocchio joint Jacobians), J_i' its
derivative along q', g_i = grad s_i = d_i^T J_i / s_i and s_i' = g_i q':

.. math::
    \nabla F = \sum \alpha_i a_i s_i^{a_i-1} g_i,\qquad
    (\nabla F)' = \sum \alpha_i a_i \bigl[(a_i - 1) s_i^{a_i-2} s_i' g_i + s_i^{a_i-1} g_i'\bigr],
    \qquad g_i' = \bigl((J_i q')^T J_i + d_i^T J_i' - s_i' g_i\bigr) / s_i .

Conditioning: with J of full rank and n its unit null vector, A is singular exactly when grad F
is normal to n; the scale-free measure kappa = |grad F . n| / |grad F| (1 when F changes only along
the self-motion, 0 when A is singular) must stay above ``conditioning_threshold``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from ..errors import ObstacleSpecError, SingularConfigurationError, fmt_q
from ..model.link_chain import LinkChain
from ..obstacles.obstacle import Obstacle
from .base import Guard, ResolvedJointPath, integrate_rates, standard_guards
from .pseudoinverse import ResolutionOptions

#: smallest admissible kappa = |grad F . n| / |grad F| (sine of the angle between grad F and the
#: rows of J); below it the self-motion rate needed to hold F exceeds ~20x the tip's joint rates
DEFAULT_CONDITIONING_THRESHOLD = 0.05


@dataclass(frozen=True)
class FunctionTerms:
    """F, grad F and its derivative along q' at one configuration.

    Attributes:
        F: value of F (units of s^a).   grad: (nq,) grad F.   dgrad: (nq,) (grad F)' or None.
    """

    F: float
    grad: np.ndarray
    dgrad: np.ndarray | None


class ObstacleFunction:
    r"""F(q) = sum_k sum_i alpha_{k,i} s_{k,i}^(a_{k,i}) over obstacles with all constants given.

    Args:
        obstacles: obstacles whose weights, powers and beta are set (n weights/powers each).

    Raises:
        ObstacleSpecError: an obstacle lacks constants.
    """

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        if not obstacles:
            raise ObstacleSpecError("the inverse-function resolution needs at least one obstacle")
        for k, obs in enumerate(obstacles, 1):
            if not obs.has_constants:
                raise ObstacleSpecError(
                    f"obstacle {k}: the inverse-kinematic function needs weights, powers and "
                    f"beta (or let them be found: see obstacle_tuning)"
                )
        self.obstacles = tuple(obstacles)
        self.centers = np.array([o.center for o in obstacles], dtype=float)
        self.alpha = np.array([o.weights for o in obstacles], dtype=float)  # (K, n)
        self.power = np.array([o.powers for o in obstacles], dtype=float)
        betas = [cast("tuple[float, float]", o.beta) for o in obstacles]  # has_constants above
        self.beta1 = float(sum(b[0] for b in betas))
        self.beta2 = float(sum(b[1] for b in betas))

    def value(self, P: np.ndarray) -> float:
        """F at points P (n + 1, m) of the link chain."""
        s = np.linalg.norm(P[None, 1:, :] - self.centers[:, None, :], axis=-1)
        return float(np.sum(self.alpha * s**self.power))

    def terms(
        self,
        P: np.ndarray,
        Jp: np.ndarray,
        dJp: np.ndarray | None = None,
        dq: np.ndarray | None = None,
    ) -> FunctionTerms:
        """F, grad F and (with dJp, dq) (grad F)' from the chain's points and Jacobians."""
        nq = Jp.shape[2]
        F, grad = 0.0, np.zeros(nq)
        dgrad = None if dJp is None else np.zeros(nq)
        for c, alpha, power in zip(self.centers, self.alpha, self.power):
            for i in range(P.shape[0] - 1):
                if alpha[i] == 0.0:
                    continue
                d = P[i + 1] - c
                s = float(np.linalg.norm(d))
                J = Jp[i + 1]
                g = d @ J / s
                a = power[i]
                F += alpha[i] * s**a
                grad += alpha[i] * a * s ** (a - 1.0) * g
                if dgrad is None:
                    continue
                assert dJp is not None  # dgrad is computed with dJp only
                ds = float(g @ dq)
                dg = ((J @ dq) @ J + d @ dJp[i + 1] - ds * g) / s
                dgrad += alpha[i] * a * ((a - 1.0) * s ** (a - 2.0) * ds * g + s ** (a - 1.0) * dg)
        return FunctionTerms(F, grad, dgrad)

    def target(self, beta0: float, s: float) -> tuple[float, float]:
        """F_t(s) and F_t'(s)."""
        return (
            beta0 + self.beta1 * s + self.beta2 * s * s,
            self.beta1 + 2.0 * self.beta2 * s,
        )


def check_one_degree(robot) -> None:
    """Refuse an arm and task without exactly one degree of redundancy, or a pose task.

    Raises:
        ObstacleSpecError: naming the joints and task rows, and the method to use instead.
    """
    if robot.task == "pose":
        raise ObstacleSpecError(
            "the inverse-kinematic function is for position tasks; for a pose task use "
            "method=\"null_space\"", parameters=("method",),
        )
    if robot.nq != robot.task_dim + 1:
        raise ObstacleSpecError(
            f"the inverse-kinematic function adds one equation, so it needs exactly one degree "
            f"of redundancy; {robot.name} has {robot.nq} joints for {robot.task_dim} task "
            f"coordinates ({robot.nq - robot.task_dim} degrees of redundancy): use "
            f"method=\"null_space\"", parameters=("method",),
        )


def conditioning(J: np.ndarray, grad: np.ndarray) -> float:
    r"""kappa = |grad F . n| / |grad F| with n the unit null vector of J (n = m + 1)."""
    norm = float(np.linalg.norm(grad))
    if norm == 0.0:
        return 0.0
    null = np.linalg.svd(J)[2][-1]
    return abs(float(grad @ null)) / norm


class InverseFunctionJointPath(ResolvedJointPath):
    """Joint path holding F(q(s)) = F_t(s); build it with :func:`resolve_inverse_function`.

    Attributes:
        function: the obstacle function F.
        beta0: F(q0).
        min_conditioning: smallest kappa on the check grid (see the module docstring).
        max_function_error: largest |F(q(s)) - F_t(s)| on the check grid.
    """

    def __init__(self, robot, task_path, solution, options, chain, function, beta0, gain_F,
                 check_points: int = 2001) -> None:
        super().__init__(robot, task_path, solution, options, check_points)
        self.chain = chain
        self.function = function
        self.beta0 = float(beta0)
        self.function_gain = float(gain_F)
        grid = np.linspace(0.0, self.length, check_points)
        kappa, ferr = [], []
        for s, q in zip(grid, self._sol(grid).T):
            P, Jp, _ = chain.jacobians(q)
            terms = function.terms(P, Jp)
            kappa.append(conditioning(Jp[-1], terms.grad))
            ferr.append(abs(terms.F - function.target(self.beta0, s)[0]))
        self.min_conditioning = float(min(kappa))
        self.max_function_error = float(max(ferr))

    def _system(self, s, q, dq=None):
        P, Jp, dJp = self.chain.jacobians(q, dq)
        return P, Jp, dJp, self.function.terms(P, Jp, dJp, dq)

    def _rates(self, s, q):
        K, KF = self.options.correction_gain, self.function_gain
        path = self.task_path
        r, v, w = path.position(s), path.tangent(s), path.curvature(s)
        Ft, dFt = self.function.target(self.beta0, s)
        P, Jp, _, terms = self._system(s, q)
        J = Jp[-1]
        A = np.vstack((J, terms.grad))
        u = np.concatenate((v + K * (r - P[-1]), [dFt + KF * (Ft - terms.F)]))
        dq = np.linalg.solve(A, u)
        _, Jp, dJp, terms = self._system(s, q, dq)
        dA = np.vstack((dJp[-1], terms.dgrad))
        du = np.concatenate(
            (w + K * (v - J @ dq), [2.0 * self.function.beta2 + KF * (dFt - terms.grad @ dq)])
        )
        ddq = np.linalg.solve(A, du - dA @ dq)
        return dq, ddq


def resolve_inverse_function(
    robot,
    task_path,
    q0,
    obstacles: Sequence[Obstacle],
    options: ResolutionOptions = ResolutionOptions(),
    conditioning_threshold: float = DEFAULT_CONDITIONING_THRESHOLD,
    function_gain: float | None = None,
    check_points: int = 2001,
    chain: LinkChain | None = None,
) -> InverseFunctionJointPath:
    r"""Integrate [J; grad F] q' = [v + K e; F_t' + K_F (F_t - F)] from q0 along ``task_path``.

    Args:
        robot: the arm, with exactly one degree of redundancy (n = m + 1).
        task_path: r(s), starting at fk(q0).
        q0: (n,) initial joint angles, rad.
        obstacles: obstacles with weights, powers and beta set.
        options: tolerances, task correction gain K (1/m), singularity threshold.
        conditioning_threshold: smallest admissible kappa of [J; grad F].
        function_gain: K_F of the correction on F, 1/m (default: K).
        check_points: grid on which tracking error, kappa and |F - F_t| are recorded.
        chain: the arm's link chain (built when omitted).

    Returns:
        The joint path q(s).

    Raises:
        ObstacleSpecError: no obstacle, constants missing, or not one degree of redundancy.
        SingularConfigurationError: sigma_min(J) or kappa falls below its threshold (s, q named).
        JointLimitError: a joint leaves its range.
        WorkspaceError: the path leaves the arm's reach.
    """
    check_one_degree(robot)
    chain = chain or LinkChain(robot)
    function = ObstacleFunction(obstacles)
    q0 = np.asarray(q0, dtype=float)
    K = options.correction_gain
    KF = K if function_gain is None else float(function_gain)
    beta0 = function.value(chain.points(q0))

    def rate(s, q):
        P, Jp, _ = chain.jacobians(q)
        terms = function.terms(P, Jp)
        Ft, dFt = function.target(beta0, s)
        A = np.vstack((Jp[-1], terms.grad))
        u = np.concatenate(
            (task_path.tangent(s) + K * (task_path.position(s) - P[-1]),
             [dFt + KF * (Ft - terms.F)])
        )
        return np.linalg.solve(A, u)

    def kappa(q):
        P, Jp, _ = chain.jacobians(q)
        return conditioning(Jp[-1], function.terms(P, Jp).grad)

    def refuse_conditioning(s, q):
        raise SingularConfigurationError(
            f"the augmented Jacobian [J; grad F] becomes singular at s = {s:.4f} m, "
            f"q = {fmt_q(q)}: grad F is nearly normal to the self-motion "
            f"(kappa = {kappa(q):.3g} < {conditioning_threshold:g}), so F cannot be held; "
            f"change the obstacle's weights, powers or beta (or omit them to have them found)",
            s_m=s, q_rad=q,
        )

    guards = standard_guards(robot, options) + [
        Guard(lambda s, q: kappa(q) - conditioning_threshold, refuse_conditioning)
    ]
    sol = integrate_rates(robot, task_path, q0, rate, guards, options)
    return InverseFunctionJointPath(
        robot, task_path, sol, options, chain, function, beta0, KF, check_points
    )
