r"""What every redundancy resolution shares: integrating q'(s) and answering the contract.

The pseudoinverse (:mod:`.redundancy`), inverse-function (:mod:`.inverse_function`) and
null-space (:mod:`.null_space`) resolutions all integrate q'(s) = rate(s, q), with a closed-loop
correction on the task error, from q0 with DOP853 and dense output; terminal events (guards)
refuse a singular configuration, a joint leaving its range and whatever the method adds (an
ill-conditioned [J; grad F], a link reaching an obstacle); q'' is computed by the method as the
derivative of the same q' along the path.
"""

from __future__ import annotations

import functools
from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pinocchio as pin

from ..errors import (
    JointLimitError,
    PathGeometryError,
    RedundantTocError,
    SingularConfigurationError,
    WorkspaceError,
    fmt_q,
)
from ..integration import BudgetExceeded, DenseSolution, integrate_budgeted
from ..obstacles.obstacle import path_distance
from ..paths.joint import JointPath

if TYPE_CHECKING:
    from ..model.robot import RobotModel
    from ..paths.task import TaskPath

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


#: reach_annulus results by the robot's cache_key (URDF file, its mtime, tip, task, locked joints)
_ANNULUS_CACHE: dict = {}

#: right-hand-side evaluations after which a joint-path integration is given up (the shipped
#: examples need under 2000; a crawling integrator means the rates blow up)
MAX_RATE_EVALUATIONS = 100_000


def reach_annulus(robot: RobotModel) -> tuple[float, float]:
    r"""Inner and outer radius (m) of the shell around the base that the tip can reach.

    Valid for planar and spatial chains alike (necessary conditions, docs/theory.md §3.6): the
    outer radius is :meth:`RobotModel.reach_radius` (the chain stretched out, with the largest
    travel of every prismatic joint from its URDF range), an upper bound of the tip's distance
    from the first joint in any chain by the triangle inequality. The inner one
    is a guaranteed lower bound of the tip's closest approach to the first joint. For any chain
    of rigid offsets L_i it is max(0, 2 max L_i - sum L_i) (0 for the reference arm: 0.5 m <
    0.43 m + 0.35 m). With the joint ranges it is larger (0.095 m for the reference arm; the true
    closest approach is 0.119 m at |q2| = 120 deg): q1 turns the arm about the base and leaves
    the distance alone, so a grid over q2..qn gives the smallest distance up to
    sum_j (h_j / 2) R_j, the most it can change between grid points (h_j the grid step, R_j the
    chain length from joint j to the tip), which is subtracted. The inner radius is 0 when the
    task axes do not see the true distance (an arm that leaves the task plane), for prismatic
    joints, or for chains of more than five joints.
    """
    key = robot.cache_key
    if key not in _ANNULUS_CACHE:
        _ANNULUS_CACHE[key] = (_inner_radius(robot), float(robot.reach_radius()))
    return _ANNULUS_CACHE[key]


def _inner_radius(robot: RobotModel) -> float:
    model = robot.model
    frame = model.frames[robot.tip_id]
    chain: list[int] = []
    lengths = [float(np.linalg.norm(frame.placement.translation))]
    joint = frame.parentJoint
    while joint > 0:
        chain.insert(0, joint)
        if model.parents[joint] > 0:
            lengths.insert(0, float(np.linalg.norm(model.jointPlacements[joint].translation)))
        joint = model.parents[joint]
    # lengths[i]: joint chain[i] -> joint chain[i + 1] (the last: -> tip)
    if not chain or chain[0] != 1:
        return 0.0
    if any(not model.joints[j].shortname().startswith("JointModelR") or model.joints[j].nq != 1
           for j in chain):
        return 0.0
    inner = max(0.0, 2.0 * max(lengths) - sum(lengths))
    free = chain[1:]
    if not free or len(free) > 4:
        return inner
    rng = np.random.default_rng(0)
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    planar_axes = [a for a in range(3) if a not in robot.task_axes]
    for _ in range(3):  # do the task axes see the whole distance? (a planar arm in the plane)
        q = rng.uniform(np.maximum(lower, -np.pi), np.minimum(upper, np.pi))
        points = robot.joint_positions(q)[:, planar_axes]
        if planar_axes and np.ptp(points, axis=0).max() > 1e-9:
            return inner
    sizes = {1: 200, 2: 101, 3: 22, 4: 10}[len(free)]  # about 10^4 configurations at most
    axes: list[np.ndarray] = []
    steps: list[float] = []
    reach_from: list[float] = []
    for j in free:
        i = model.joints[j].idx_q
        lo, hi = float(lower[i]), float(upper[i])
        if hi - lo >= 2.0 * np.pi:
            lo, hi = -np.pi, np.pi
        axes.append(np.linspace(lo, hi, sizes))
        steps.append((hi - lo) / (sizes - 1))
        reach_from.append(sum(lengths[chain.index(j):]))
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(free), -1)
    best = float(_tip_distances(robot, free, grid).min())
    loss = sum(0.5 * h * r for h, r in zip(steps, reach_from))
    return max(inner, best - loss)


def _tip_distances(robot: RobotModel, free: list[int], values: np.ndarray) -> np.ndarray:
    """Distances (K,) in m of the tip from the first joint's origin with the revolute joints
    ``free`` (the chain after the first, in order) at ``values`` (len(free), K) rad, all at once:
    the chain's homogeneous transforms composed on the K configurations (the first joint turns the
    arm about its origin and leaves the distance alone)."""
    model = robot.model
    data = model.createData()
    k = values.shape[1]
    chain = np.broadcast_to(np.eye(4), (k, 4, 4))
    for j, v in zip(free, values):
        # the joint's axis in its own frame, from its transform at a quarter turn
        q = pin.neutral(model)
        q[model.joints[j].idx_q] = 0.5 * np.pi
        pin.forwardKinematics(model, data, q)
        placement = model.jointPlacements[j]
        axis = pin.log3(placement.rotation.T @ data.liMi[j].rotation) / (0.5 * np.pi)
        turn = np.zeros((k, 4, 4))
        turn[:, :3, :3] = _rotations(axis, v)
        turn[:, 3, 3] = 1.0
        chain = chain @ placement.homogeneous @ turn
    tip = model.frames[robot.tip_id].placement.translation
    return np.linalg.norm(chain[:, :3, :3] @ tip + chain[:, :3, 3], axis=1)


def _rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (K, 3, 3) about the unit ``axis`` (3,) by ``angles`` (K,) rad (Rodrigues)."""
    x, y, z = axis
    skew = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * skew + (1.0 - c) * (skew @ skew)


def check_reach(robot: RobotModel, task_path: TaskPath, samples: int = 2001) -> None:
    """Refuse a task path that leaves the shell the arm can reach (:func:`reach_annulus`).

    Raises:
        WorkspaceError: naming the first s where |r(s) - base| exceeds the reach radius, or the
            s where the path comes closer to the base than the tip can.
    """
    s = np.linspace(0.0, task_path.length, samples)
    base = robot.base_position()
    dist = np.linalg.norm(task_path.position(s) - base, axis=1)
    inner, reach = reach_annulus(robot)
    outside = np.nonzero(dist > reach)[0]
    if outside.size:
        k = outside[0]
        raise WorkspaceError(
            f"the path leaves the arm's reach at s = {s[k]:.4f} m: the point "
            f"{np.round(task_path.position(s[k]), 4).tolist()} m is {dist[k]:.4f} m from the base, "
            f"beyond the reach of {reach:.4f} m; shorten the path or move it inward", s_m=s[k],
        )
    if inner > 0.0:
        d_min, s_min = path_distance(task_path, base)
        if d_min < inner:
            raise WorkspaceError(
                f"the path comes within {d_min:.4f} m of the base at s = {s_min:.4f} m (the point "
                f"{np.round(task_path.position(s_min), 4).tolist()} m), closer than the arm's tip "
                f"can come ({inner:.4f} m with its joint ranges); move the path away from the base",
                s_m=s_min,
            )


@dataclass(frozen=True)
class Guard:
    """A terminal event of the integration: ``margin(s, q) > 0`` must hold along the path.

    Attributes:
        margin: (s, q) -> float, positive while the path is admissible.
        refuse: (s, q) -> None, raises the package error naming s and q.
    """

    margin: Callable[[float, np.ndarray], float]
    refuse: Callable[[float, np.ndarray], None]


def standard_guards(
    robot, options: ResolutionOptions,
    hint: str = "change the path, the initial joint angles or the obstacle constants",
) -> list[Guard]:
    """The singularity (sigma_min(J)) and joint-range guards every resolution has.

    ``hint`` ends each message: what the user can change.
    """
    lower, upper = robot.joints.lower_rad, robot.joints.upper_rad
    names = robot.joints.names
    threshold = options.singularity_threshold

    def sigma_min(q):
        return float(np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1])

    def refuse_singular(s, q):
        raise SingularConfigurationError(
            f"the joint path comes near a kinematic singularity at s = {s:.4f} m, "
            f"q = {fmt_q(q)}: sigma_min(J) = {sigma_min(q):.3g} m/rad reaches the threshold "
            f"{threshold:g} m/rad (arm stretched out or folded back); {hint}", s_m=s, q_rad=q,
        )

    def refuse_limit(s, q):
        margins = np.minimum(q - lower, upper - q)
        j = int(np.argmin(margins))
        raise JointLimitError(
            f"{names[j]} leaves its range [{np.degrees(lower[j]):.1f}, "
            f"{np.degrees(upper[j]):.1f}] deg at s = {s:.4f} m, q = {fmt_q(q)}; {hint}",
            s_m=s, q_rad=q, joint=names[j],
        )

    return [
        Guard(lambda s, q: sigma_min(q) - threshold, refuse_singular),
        Guard(lambda s, q: float(np.min(np.minimum(q - lower, upper - q))), refuse_limit),
    ]


def _refuse(guard: Guard, s: float, q: np.ndarray) -> None:
    """Raise the guard's error, with the failing s (m) and q (rad) as its context."""
    try:
        guard.refuse(s, q)
    except RedundantTocError as exc:
        if exc.s_m is not None:
            raise
        raise type(exc)(str(exc), s_m=s, q_rad=q) from None


def check_task(robot, task_path) -> None:
    """Refuse a task path whose rows do not match the robot's task.

    Raises:
        PathGeometryError: a pose path for a position task or the reverse, or a path of another
            number of coordinates than the task's position axes.
    """
    pose = robot.task == "pose"
    if pose and not task_path.has_orientation:
        raise PathGeometryError(
            "the task is a pose (position and orientation, 6 rows) but the path has no "
            "orientation: give one (a PosePath; in a problem file path.orientation)"
        )
    if not pose and task_path.has_orientation:
        raise PathGeometryError(
            f"the path has an orientation but the task is a position ({robot.position_dim} "
            f"rows); use task = \"pose\" or a position path"
        )
    if task_path.position_dim != robot.position_dim or task_path.dim != robot.task_dim:
        raise PathGeometryError(
            f"the path has {task_path.position_dim} coordinates but the task's position has "
            f"{robot.position_dim} (axes {''.join('xyz'[a] for a in robot.task_axes)}); give "
            f"the path in the task's axes"
        )


def integrate_rates(
    robot,
    task_path,
    q0: np.ndarray,
    rate: Callable[[float, np.ndarray], np.ndarray],
    guards: Sequence[Guard],
    options: ResolutionOptions,
    explain_failure: Callable[[float, np.ndarray], None] | None = None,
    breakpoints: Sequence[float] = (),
):
    """Integrate q' = rate(s, q) from q0 over [0, length] with DOP853 and dense output.

    ``explain_failure(s, q)``, when given, may raise a more precise error where the integrator
    gives up (a step size collapse) before the generic one is raised.

    ``breakpoints`` (m, inside (0, length)) are where the rate is less smooth in s (a spline's
    knots): the integration restarts there instead of stepping across, so that its error
    estimate holds (a step across a jump of a low derivative of the rate costs the 8th-order
    method about three digits).

    Returns:
        the dense output of q(s) over [0, length] (a
        :class:`~redundant_toc.integration.DenseSolution`, the pieces joined).

    Raises:
        WorkspaceError: the path leaves the arm's reach.
        RedundantTocError: a guard fails at q0 or along the path (its own error), or the
            integration fails (SingularConfigurationError).
        PathGeometryError: the path does not match the task (:func:`check_task`).
    """
    check_task(robot, task_path)
    check_reach(robot, task_path)
    q0 = np.asarray(q0, dtype=float)
    for guard in guards:
        if guard.margin(0.0, q0) <= 0.0:
            _refuse(guard, 0.0, q0)
    events = []
    for guard in guards:
        def event(s, q, guard=guard):
            return guard.margin(s, q)

        cast(Any, event).terminal = True  # solve_ivp's convention, read by the integrator
        events.append(event)
    length = float(task_path.length)
    # the task path's own breakpoints (its curvature jumps) and kinks (its curvature's slope
    # jumps) too: a joint path streamed at 1 kHz is differenced twice and thrice, so q must
    # be accurate and smooth to ~1e-11 rad on each side of them
    special = {*breakpoints, *task_path.breakpoints, *task_path.kinks}
    inner = sorted(float(b) for b in special if 0.0 < b < length)
    ends = [0.0] + inner + [length]
    pieces, q_start, evaluations = [], q0, 0
    for lo, hi in zip(ends[:-1], ends[1:]):
        sol = _integrate_piece(robot, task_path, rate, (lo, hi), q_start, events, options,
                               explain_failure, MAX_RATE_EVALUATIONS - evaluations)
        evaluations += sol.nfev
        for guard, s_hit, q_hit in zip(guards, sol.t_events, sol.y_events):
            if s_hit.size:
                _refuse(guard, float(s_hit[0]), q_hit[0])
        if sol.status != 0:
            if explain_failure is not None:
                explain_failure(float(sol.t[-1]), sol.y[:, -1])
            raise SingularConfigurationError(
                f"the joint path integration failed at s = {sol.t[-1]:.4f} m, "
                f"q = {fmt_q(sol.y[:, -1])}: {sol.message}", s_m=sol.t[-1], q_rad=sol.y[:, -1],
            )
        pieces.append(sol.sol)
        q_start = sol.y[:, -1]
    if len(pieces) == 1:
        return pieces[0]
    return DenseSolution.joined(pieces)


def _integrate_piece(robot, task_path, rate, span, q_start, events, options, explain_failure,
                     budget):
    """One DOP853 integration over ``span`` on a budget of ``budget`` rate evaluations."""
    try:
        return integrate_budgeted(
            rate, span, q_start, options.rtol, options.atol, events, max(budget, 1),
        )
    except BudgetExceeded as crawl:
        s_at, q_at = crawl.t, crawl.y
        if explain_failure is not None:
            explain_failure(s_at, q_at)
        sigma = float(np.linalg.svd(robot.jacobian(q_at), compute_uv=False)[-1])
        raise SingularConfigurationError(
            f"the joint path integration crawls: {MAX_RATE_EVALUATIONS} evaluations reached only "
            f"s = {s_at:.4f} m of {task_path.length:.4f} m, q = {fmt_q(q_at)} "
            f"(sigma_min(J) = {sigma:.3g} m/rad): the joint rates change too fast there (near a "
            f"singularity, or stiff resolution gains); change the path, the initial joint "
            f"angles or the gains",
            s_m=s_at, q_rad=q_at, parameters=("correction_gain",),
        ) from None


def max_orientation_error(robot, task_path, s: np.ndarray, q: np.ndarray) -> float:
    """Largest |log3(R_d(s) R(q)^T)| (rad) over samples s (N,) and q (N, n) of a pose task."""
    import pinocchio as pin

    R_d = task_path.rotation(np.atleast_1d(np.asarray(s, dtype=float)))  # (N, 3, 3)
    return float(max(np.linalg.norm(pin.log3(Rd @ robot.tip_rotation(qi).T))
                     for Rd, qi in zip(R_d, np.atleast_2d(q))))


class ResolvedJointPath(JointPath):
    """A joint path integrated from q0; subclasses give ``_rates(s, q) -> (q', q'')``.

    Attributes:
        robot: the arm.   task_path: r(s).   options: the resolution options used.
        max_task_error_m: largest |fk(q(s)) - r(s)| on the check grid, m.
        max_orientation_error_rad: for a pose task, the largest |log3(R_d(s) R(q(s))^T)| on the
            check grid, rad (None for a position task).
        min_singular_value: smallest sigma_min(J) on the check grid, m/rad.
    """

    def __init__(self, robot, task_path, solution, options, check_points: int = 2001) -> None:
        self.robot = robot
        self.task_path = task_path
        self.options = options
        self._sol = solution
        self._length = float(task_path.length)
        grid = np.linspace(0.0, self._length, check_points)
        q = self._sol(grid).T
        err = np.linalg.norm(robot.fk_many(q) - task_path.position(grid), axis=1)
        self.max_task_error_m = float(err.max())
        self.max_orientation_error_rad = None
        if robot.task == "pose":
            self.max_orientation_error_rad = max_orientation_error(robot, task_path, grid, q)
        self._check_q = q

    @functools.cached_property
    def min_singular_value(self) -> float:
        """Smallest sigma_min(J) on the check grid, m/rad (computed when first asked)."""
        J = np.array([self.robot.jacobian(qi) for qi in self._check_q])
        return float(np.linalg.svd(J, compute_uv=False)[:, -1].min())

    @property
    def length(self) -> float:
        return self._length

    @property
    def dof(self) -> int:
        return self.robot.nq

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Where the task path's curvature jumps: q'' jumps there too."""
        return tuple(self.task_path.breakpoints)

    @property
    def kinks(self) -> tuple[float, ...]:
        """Where the task path's dw/ds jumps: q''' jumps there too."""
        return tuple(self.task_path.kinks)

    def q(self, s) -> np.ndarray:
        """Joint angles in rad (dense output only, no rates)."""
        s_arr = np.asarray(s, dtype=float)
        q = self._sol(np.clip(s_arr, 0.0, self._length))
        return q.T if s_arr.ndim else q

    def derivatives(self, s):
        s_arr = np.asarray(s, dtype=float)
        scalar = s_arr.ndim == 0
        s_arr = np.clip(np.atleast_1d(s_arr), 0.0, self._length)
        q = np.atleast_2d(self._sol(s_arr).T)
        dq, ddq = self._rates_many(s_arr, q)
        if scalar:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq

    @abstractmethod
    def _rates(self, s: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q'(s) (rad/m) and the consistent q''(s) (rad/m^2) at (s, q)."""

    def _rates_many(self, s: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`_rates` at every (s_k, q_k), s (N,), q (N, n): q' and q'' (N, n) each. A
        subclass may do all samples at once, with the same values."""
        dq = np.empty_like(q)
        ddq = np.empty_like(q)
        for k in range(s.shape[0]):
            dq[k], ddq[k] = self._rates(float(s[k]), q[k])
        return dq, ddq
