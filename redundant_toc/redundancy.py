r"""Redundancy resolution: from a task path r(s) to a joint path q(s) (SPEC section 3).

Pseudoinverse resolution [4.11] with a closed-loop correction on the task error:

.. math::
    q'(s) = J^+(q)\,\bigl(v(s) + K\,(r(s) - \mathrm{fk}(q))\bigr),\qquad q(0) = q_0,

integrated with an adaptive 8th-order Runge-Kutta method (DOP853) with dense output, so that
|fk(q(s)) - r(s)| stays far below 1e-6 m (the source's first-order increments [4.11.4] drift).
J^+ = J^T (J J^T)^{-1} (full row rank is guaranteed by the singularity guard).

q''(s) is the derivative of the same q'(s) along the path (the consistent form, SPEC section 3):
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

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .errors import JointLimitError, SingularConfigurationError, WorkspaceError
from .joint_path import JointPath
from .robot_model import RobotModel
from .task_path import TaskPath

#: Smallest admissible singular value of the task Jacobian, in m/rad. On the reference arm
#: (reach 1.28 m) the examples keep sigma_min above 0.1; 0.01 m/rad is about 0.8 % of the
#: reach, where the joint rates for a unit tip speed exceed 100 rad/m.
DEFAULT_SINGULARITY_THRESHOLD = 0.01

#: Gain K of the closed-loop correction, in 1/m: a task error decays like exp(-K s).
DEFAULT_CORRECTION_GAIN = 20.0


@dataclass(frozen=True)
class ResolutionOptions:
    """Options of the pseudoinverse resolution.

    Attributes:
        singularity_threshold: smallest admissible sigma_min(J), m/rad.
        correction_gain: K of the task-error feedback, 1/m.
        rtol: relative tolerance of the ODE integration.
        atol: absolute tolerance of the ODE integration, rad.
        acceleration: ``"consistent"`` (derivative of q') or ``"minimum_norm"`` (the source's
            [4.7.3], for comparison).
    """

    singularity_threshold: float = DEFAULT_SINGULARITY_THRESHOLD
    correction_gain: float = DEFAULT_CORRECTION_GAIN
    rtol: float = 1e-11
    atol: float = 1e-12
    acceleration: str = "consistent"


def _fmt_q(q: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in q) + ") rad"


class PseudoinverseJointPath(JointPath):
    """Joint path of the pseudoinverse resolution; build it with :func:`resolve_pseudoinverse`.

    Attributes:
        robot: the arm.
        task_path: the task path r(s).
        options: the resolution options used.
        max_task_error_m: largest |fk(q(s)) - r(s)| found on a check grid, m.
        min_singular_value: smallest sigma_min(J) on the check grid, m/rad.
    """

    def __init__(self, robot, task_path, solution, options, check_points: int) -> None:
        self.robot = robot
        self.task_path = task_path
        self.options = options
        self._sol = solution
        self._length = float(task_path.length)
        grid = np.linspace(0.0, self._length, check_points)
        q = self._sol(grid).T
        err = np.linalg.norm(robot.fk_many(q) - task_path.position(grid), axis=1)
        self.max_task_error_m = float(err.max())
        self.min_singular_value = float(
            min(np.linalg.svd(robot.jacobian(qi), compute_uv=False)[-1] for qi in q)
        )

    @property
    def length(self) -> float:
        return self._length

    @property
    def dof(self) -> int:
        return self.robot.nq

    def derivatives(self, s):
        s_arr = np.asarray(s, dtype=float)
        scalar = s_arr.ndim == 0
        s_arr = np.clip(np.atleast_1d(s_arr), 0.0, self._length)
        q = np.atleast_2d(self._sol(s_arr).T)
        r = self.task_path.position(s_arr)
        v = self.task_path.tangent(s_arr)
        w = self.task_path.curvature(s_arr)
        dq = np.empty_like(q)
        ddq = np.empty_like(q)
        for k in range(s_arr.shape[0]):
            dq[k], ddq[k] = self._rates(q[k], r[k], v[k], w[k])
        if scalar:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq

    def _rates(self, q, r, v, w) -> tuple[np.ndarray, np.ndarray]:
        gain = self.options.correction_gain
        fk, J, _ = self.robot.kinematics(q)
        u = v + gain * (r - fk)
        y = np.linalg.solve(J @ J.T, u)
        dq = J.T @ y
        _, _, dJ = self.robot.kinematics(q, dq)
        if self.options.acceleration == "minimum_norm":
            ddq = J.T @ np.linalg.solve(J @ J.T, w - dJ @ dq)
            return dq, ddq
        rhs = dJ @ dq + J @ (dJ.T @ y) - w - gain * (v - J @ dq)
        ddq = dJ.T @ y - J.T @ np.linalg.solve(J @ J.T, rhs)
        return dq, ddq


def check_reach(robot: RobotModel, task_path: TaskPath, samples: int = 2001) -> None:
    """Refuse a task path that leaves the ball the arm can reach.

    Raises:
        WorkspaceError: naming the first s where |r(s) - base| exceeds the reach radius.
    """
    s = np.linspace(0.0, task_path.length, samples)
    dist = np.linalg.norm(task_path.position(s) - robot.base_position(), axis=1)
    reach = robot.reach_radius()
    outside = np.nonzero(dist > reach)[0]
    if outside.size:
        k = outside[0]
        raise WorkspaceError(
            f"the path leaves the arm's reach at s = {s[k]:.4f} m: the point "
            f"{np.round(task_path.position(s[k]), 4).tolist()} m is {dist[k]:.4f} m from the base, "
            f"beyond the reach of {reach:.4f} m; shorten the path or move it inward"
        )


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
    q0 = np.asarray(q0, dtype=float)
    if options.acceleration not in ("consistent", "minimum_norm"):
        raise ValueError("acceleration must be 'consistent' or 'minimum_norm'")
    check_reach(robot, task_path)
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    names = robot.joints.names
    threshold = options.singularity_threshold
    gain = options.correction_gain

    def sigma_min(q):
        return np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1]

    def refuse_singular(s, q, sig):
        raise SingularConfigurationError(
            f"the joint path comes near a kinematic singularity at s = {s:.4f} m, "
            f"q = {_fmt_q(q)}: sigma_min(J) = {sig:.3g} m/rad reaches the threshold {threshold:g} m/rad "
            f"(arm stretched out or folded back); change the path or the initial joint angles"
        )

    def refuse_limit(s, q):
        margins = np.minimum(q - lower, upper - q)
        j = int(np.argmin(margins))
        raise JointLimitError(
            f"{names[j]} leaves its range [{np.degrees(lower[j]):.1f}, "
            f"{np.degrees(upper[j]):.1f}] deg at s = {s:.4f} m, q = {_fmt_q(q)}; "
            f"change the path or the initial joint angles"
        )

    if np.any(q0 < lower) or np.any(q0 > upper):
        refuse_limit(0.0, q0)
    if sigma_min(q0) < threshold:
        refuse_singular(0.0, q0, sigma_min(q0))

    def rhs(s, q):
        fk, J, _ = robot.kinematics(q)
        u = task_path.tangent(s) + gain * (task_path.position(s) - fk)
        return J.T @ np.linalg.solve(J @ J.T, u)

    def singular_event(s, q):
        return sigma_min(q) - threshold

    def limit_event(s, q):
        return float(np.min(np.minimum(q - lower, upper - q)))

    singular_event.terminal = True
    limit_event.terminal = True
    sol = solve_ivp(
        rhs,
        (0.0, task_path.length),
        q0,
        method="DOP853",
        rtol=options.rtol,
        atol=options.atol,
        dense_output=True,
        events=(singular_event, limit_event),
    )
    if sol.t_events[0].size:
        s_hit, q_hit = sol.t_events[0][0], sol.y_events[0][0]
        refuse_singular(s_hit, q_hit, sigma_min(q_hit))
    if sol.t_events[1].size:
        refuse_limit(sol.t_events[1][0], sol.y_events[1][0])
    if sol.status != 0:
        raise SingularConfigurationError(
            f"the joint path integration failed at s = {sol.t[-1]:.4f} m, "
            f"q = {_fmt_q(sol.y[:, -1])}: {sol.message}"
        )
    return PseudoinverseJointPath(robot, task_path, sol.sol, options, check_points)
