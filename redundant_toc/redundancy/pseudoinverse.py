r"""Redundancy resolution: from a task path r(s) to a joint path q(s) (docs/theory.md §3).

Pseudoinverse resolution [4.11] with a closed-loop correction on the task error:

.. math::
    q'(s) = J^+(q)\,\bigl(v(s) + K\,e(s, q)\bigr),\qquad q(0) = q_0,

with e = r(s) - fk(q) for a position task, and e = [r - fk; log3(R_d R^T)] for a pose task
(:meth:`~redundant_toc.model.robot.RobotModel.task_error`; its derivative along the path is taken
as v - J q', exact at e = 0, and e stays near 1e-12 along the path). Any degree of redundancy
n - m >= 0 with J of full row rank.

integrated with an adaptive 8th-order Runge-Kutta method (DOP853) with dense output, so that
|fk(q(s)) - r(s)| stays far below 1e-6 m (the source's first-order increments [4.11.4] drift).
J^+ = J^T (J J^T)^{-1} (full row rank is guaranteed by the singularity guard).

q''(s) is the derivative of the same q'(s) along the path (the consistent form, docs/theory.md §3.3):
with u = v + K e, y = (J J^T)^{-1} u, q' = J^T y and J' = dJ/ds along q',

.. math::
    q'' = J'^T y - J^+ (J' q' + J J'^T y) + J^+ (w + K (v - J q')),

which satisfies J q'' + J' q' = w + K(v - J q'). The source's minimum-norm form
q'' = J^+ (w - J' q') [4.7.3] differs from it by a null-space term; it is kept as
``acceleration="minimum_norm"`` for comparison only (its torques do not drive the arm along q(s)).

Singularity guard: the smallest singular value of J (m/rad) must stay above
``singularity_threshold`` (default :data:`DEFAULT_SINGULARITY_THRESHOLD`); otherwise the path is
refused with the s, q and sigma_min where it happened.
"""

from __future__ import annotations

import numpy as np

from ..model.robot import RobotModel
from ..paths.task import TaskPath
from .base import (  # the options and the reach check belong to every resolution
    DEFAULT_CORRECTION_GAIN,
    DEFAULT_SINGULARITY_THRESHOLD,
    ResolutionOptions,
    ResolvedJointPath,
    check_reach,
    integrate_rates,
    standard_guards,
)

__all__ = [
    "DEFAULT_CORRECTION_GAIN",
    "DEFAULT_SINGULARITY_THRESHOLD",
    "PseudoinverseJointPath",
    "ResolutionOptions",
    "check_reach",
    "resolve_pseudoinverse",
]

_HINT = "change the path or the initial joint angles"


class PseudoinverseJointPath(ResolvedJointPath):
    """Joint path of the pseudoinverse resolution; build it with :func:`resolve_pseudoinverse`.

    Attributes:
        robot: the arm.
        task_path: the task path r(s).
        options: the resolution options used.
        max_task_error_m: largest |fk(q(s)) - r(s)| found on a check grid, m.
        min_singular_value: smallest sigma_min(J) on the check grid, m/rad.
    """

    def _rates(self, s: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        gain = self.options.correction_gain
        path = self.task_path
        v, w = path.tangent(s), path.curvature(s)
        fk, J, _ = self.robot.kinematics(q)
        u = v + gain * self.robot.task_error(path, s, q, fk)
        y = np.linalg.solve(J @ J.T, u)
        dq = J.T @ y
        _, _, dJ = self.robot.kinematics(q, dq)
        if self.options.acceleration == "minimum_norm":
            ddq = J.T @ np.linalg.solve(J @ J.T, w - dJ @ dq)
            return dq, ddq
        rhs = dJ @ dq + J @ (dJ.T @ y) - w - gain * (v - J @ dq)
        ddq = dJ.T @ y - J.T @ np.linalg.solve(J @ J.T, rhs)
        return dq, ddq

    def _rates_many(self, s: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_rates` at every (s_k, q_k): Pinocchio sample by sample, the path and the
        linear algebra for all samples at once (numpy's stacked solve and matmul do each sample
        as the single call does, so the values are :meth:`_rates`'s; about 3x faster)."""
        gain = self.options.correction_gain
        path, robot = self.task_path, self.robot
        kinematics = [robot.kinematics(qk) for qk in q]
        fk = np.array([k[0] for k in kinematics])
        J = np.array([k[1] for k in kinematics])  # (N, m, n)
        v, w = path.tangent(s), path.curvature(s)  # (N, m)
        if robot.task == "pose":  # the orientation error (log3) sample by sample
            e = np.array([robot.task_error(path, float(sk), qk, fk_k)
                          for sk, qk, fk_k in zip(s, q, fk)])
        else:
            e = path.position(s) - fk
        u = v + gain * e
        JT = J.transpose(0, 2, 1)
        JJt = J @ JT
        y = np.linalg.solve(JJt, u[..., None])  # (N, m, 1)
        dq = (JT @ y)[..., 0]
        dJ = np.array([robot.kinematics(qk, dqk)[2] for qk, dqk in zip(q, dq)])

        def times(A, x):  # A_k @ x_k for stacked matrices A (N, a, b) and vectors x (N, b)
            return (A @ x[..., None])[..., 0]

        if self.options.acceleration == "minimum_norm":
            return dq, times(JT, np.linalg.solve(JJt, (w - times(dJ, dq))[..., None])[..., 0])
        dJT = dJ.transpose(0, 2, 1)
        rhs = times(dJ, dq) + (J @ (dJT @ y))[..., 0] - w - gain * (v - times(J, dq))
        ddq = (dJT @ y)[..., 0] - times(JT, np.linalg.solve(JJt, rhs[..., None])[..., 0])
        return dq, ddq


def resolve_pseudoinverse(
    robot: RobotModel,
    task_path: TaskPath,
    q0,
    options: ResolutionOptions = ResolutionOptions(),
    check_points: int = 2001,
) -> PseudoinverseJointPath:
    r"""Integrate the pseudoinverse resolution q' = J^+ (v + K e) from q0 along ``task_path``.

    Args:
        robot: the arm; ``robot.task_dim`` must equal ``task_path.dim``.
        task_path: r(s) for s in [0, length] m; it should start at fk(q0).
        q0: (n,) initial joint angles, rad.
        options: tolerances, correction gain, singularity threshold, acceleration form.
        check_points: grid on which tracking error and sigma_min are recorded.

    Returns:
        The joint path q(s).

    Raises:
        WorkspaceError: the path leaves the arm's reach.
        SingularConfigurationError: sigma_min(J) drops below the threshold (s, q, sigma_min named).
        JointLimitError: a joint leaves its URDF range (joint, s, q named).
    """
    if options.acceleration not in ("consistent", "minimum_norm"):
        raise ValueError("acceleration must be 'consistent' or 'minimum_norm'")
    gain = options.correction_gain

    def rate(s, q):
        fk, J, _ = robot.kinematics(q)
        u = task_path.tangent(s) + gain * robot.task_error(task_path, s, q, fk)
        return J.T @ np.linalg.solve(J @ J.T, u)

    guards = standard_guards(robot, options, _HINT)
    solution = integrate_rates(robot, task_path, np.asarray(q0, dtype=float), rate, guards, options)
    return PseudoinverseJointPath(robot, task_path, solution, options, check_points)
