r"""Redundancy resolution with obstacles: pick the method, find missing constants, check clearance.

:func:`resolve_with_obstacles` is what :func:`redundant_toc.pipeline.build` calls when a problem
has obstacles (or asks for an obstacle-avoiding method):

1. refuse obstacles of the wrong size, on or next to the end-effector path, or on top of a joint
   of the start configuration (:func:`.obstacles.check_placement`), and a start configuration
   that already touches one;
2. resolve: ``pseudoinverse`` (:mod:`.redundancy`), ``inverse_function``
   (:mod:`.inverse_function`; omitted constants found by :mod:`.obstacle_tuning` first),
   ``null_space`` (:mod:`.null_space`) or ``null_space_spline`` (:mod:`.null_space_spline`: the
   self-motion prescribed by B-spline coefficients, blind to the obstacles like the
   pseudoinverse);
3. measure the clearance of every link along the joint path (:mod:`.clearance`); a negative one
   is refused, as :class:`~.errors.ObstacleError` when the self-motion scan (:mod:`.self_motion`)
   shows that no resolution can clear the obstacles, as :class:`~.errors.CollisionError`
   otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import (
    CollisionError,
    ObstacleError,
    ObstacleSpecError,
    OptionError,
    RedundantTocError,
    fmt_q,
)
from ..model.link_chain import LinkChain
from ..obstacles.clearance import (
    ClearanceProfile,
    check_collision,
    compute_clearance,
    obstacle_arrays,
    segment_clearances,
    time_at,
)
from ..obstacles.obstacle import Obstacle, check_obstacle_sizes, check_placement
from ..obstacles.self_motion import (
    SelfMotionBound,
    refuse_unclearable,
    scan_self_motion,
)
from ..paths.joint import JointPath
from .inverse_function import (
    DEFAULT_CONDITIONING_THRESHOLD,
    check_one_degree,
    resolve_inverse_function,
)
from .null_space import DEFAULT_NULL_SPACE_GAIN, resolve_null_space
from .null_space_spline import resolve_null_space_spline
from .pseudoinverse import ResolutionOptions, resolve_pseudoinverse
from .tuning import DEFAULT_BUDGET, TuningResult, tune_obstacle_constants

METHODS = ("pseudoinverse", "inverse_function", "null_space", "null_space_spline")


@dataclass(frozen=True)
class AvoidanceResult:
    """A joint path resolved among obstacles, and its clearance.

    Attributes:
        method: the resolution method.
        joint_path: q(s).
        obstacles: the obstacles with the constants used (found ones included).
        clearance: each link's smallest clearance along the path (t_s not yet filled).
        tuning: what the search for constants did, or None when none was searched.
        chain: the arm's link chain (None without obstacles, for null-space motion).
    """

    method: str
    joint_path: JointPath
    obstacles: tuple[Obstacle, ...]
    clearance: ClearanceProfile | None
    tuning: TuningResult | None
    chain: LinkChain | None

    def report_fields(self, profile=None) -> dict:
        """The Report's clearance fields; with a timing ``profile`` the t of each minimum."""
        if self.clearance is None:
            return {}
        clearance = self.clearance
        if profile is not None:
            clearance = clearance.timed(lambda s: time_at(profile, s))
        obstacles = []
        for k, obs in enumerate(self.obstacles):
            entry = {"center_m": list(obs.center), "radius_m": obs.radius}
            if self.method == "inverse_function":
                # the inverse function ran with every constant (given or found)
                assert obs.weights is not None and obs.powers is not None and obs.beta is not None
                entry.update(weights=list(obs.weights), powers=list(obs.powers),
                             beta=list(obs.beta))
                if self.tuning is not None:
                    entry["found_automatically"] = list(self.tuning.searched[k])
            obstacles.append(entry)
        return {
            "obstacle_search": None if self.tuning is None else self.tuning.to_dict(),
            "min_clearance_m": clearance.min_clearance_m,
            "clearance_by_link_m": clearance.by_link_m,
            "clearance_where": [lc.to_dict() for lc in clearance.links],
            "obstacles": obstacles,
        }


def check_start_clearance(chain: LinkChain, q0, obstacles: Sequence[Obstacle]) -> None:
    """Refuse a start configuration whose links already touch an obstacle.

    Raises:
        ObstacleError: naming the link, the obstacle and q0.
    """
    centers, radii = obstacle_arrays(obstacles)
    clear = segment_clearances(chain.points(q0), centers, radii, chain.radii)
    j, k = np.unravel_index(int(np.argmin(clear)), clear.shape)
    if clear[j, k] <= 0.0:
        raise ObstacleError(
            f"the arm starts inside obstacle {k + 1} ({obstacles[int(k)].describe()}): "
            f"{chain.link_names[j]} is {-clear[j, k]:.4f} m inside it at q0 = {fmt_q(q0)}; "
            f"move the obstacle or change the initial joint angles", q_rad=q0,
        )


def resolve_with_obstacles(
    robot,
    task_path,
    q0,
    obstacles: Sequence[Obstacle],
    method: str = "pseudoinverse",
    options: ResolutionOptions = ResolutionOptions(),
    null_space_gain: float = DEFAULT_NULL_SPACE_GAIN,
    conditioning_threshold: float = DEFAULT_CONDITIONING_THRESHOLD,
    search_budget: int = DEFAULT_BUDGET,
    progress: bool | None = None,
    objectives: Sequence[str] | None = None,
    coefficients=None,
) -> AvoidanceResult:
    """The joint path of ``method`` among ``obstacles``, checked for clearance.

    Args:
        robot: the arm.   task_path: r(s) from fk(q0).   q0: (n,) start joint angles, rad.
        obstacles: the obstacles (may be empty for the pseudoinverse).
        method: "pseudoinverse", "inverse_function", "null_space" or "null_space_spline".
        options: tolerances, task correction gain, singularity threshold.
        null_space_gain: k of the null-space resolution, rad^2/m.
        conditioning_threshold: smallest admissible kappa of [J; grad F].
        search_budget: joint paths the search for omitted constants may try.
        progress: progress bar of the search on stderr (None: when stderr is a terminal).
        objectives: what the null-space motion climbs (``"clearance"``, ``"joint_range"``;
            default: clearance with obstacles, the joint ranges without).
        coefficients: (m, n) control points of z(s) for "null_space_spline", rad/m
            (:func:`~.null_space_spline.resolve_null_space_spline`).

    Raises:
        ObstacleSpecError: an obstacle has the wrong size, the method cannot take this arm, or
            coefficients for another method than "null_space_spline".
        OptionError: "null_space_spline" without coefficients, or bad ones.
        ObstacleError: an obstacle on or next to the path, on top of a joint, touching the start
            configuration, or one that no resolution can clear.
        CollisionError: the joint path of this method comes onto an obstacle.
        RedundantTocError: the resolution itself is refused (singularity, joint range, reach).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}; got {method!r}")
    q0 = np.asarray(q0, dtype=float)
    obstacles = tuple(obstacles)
    if objectives is not None and method != "null_space":
        raise ObstacleSpecError(
            f"objectives are what the null-space motion climbs; the {method} resolution takes "
            f"none (use method=\"null_space\")", parameters=("method", "objectives"),
        )
    if coefficients is not None and method != "null_space_spline":
        raise ObstacleSpecError(
            f"coefficients are the control points of the null_space_spline self-motion; the "
            f"{method} resolution takes none (use method=\"null_space_spline\")",
            parameters=("method", "coefficients"),
        )
    if coefficients is None and method == "null_space_spline":
        raise OptionError(
            "the null_space_spline resolution needs coefficients: an (m, n) array of the "
            "spline's control points, rad/m (all zero: the pseudoinverse)"
        )
    if method == "inverse_function":
        check_one_degree(robot)
    # the link chain measures clearance and builds F; a joint-range objective needs neither
    chain = LinkChain(robot) if obstacles or method == "inverse_function" else None
    if obstacles:
        assert chain is not None  # made above for obstacles
        check_obstacle_sizes(obstacles, chain.links, robot.position_dim)
        check_placement(chain, task_path, q0, obstacles)
        check_start_clearance(chain, q0, obstacles)
    tuning = None
    joint_path: JointPath
    if method == "pseudoinverse":
        joint_path = resolve_pseudoinverse(robot, task_path, q0, options)
    elif method == "null_space_spline":
        joint_path = resolve_null_space_spline(robot, task_path, q0, coefficients, options)
    elif method == "null_space":
        try:
            joint_path = resolve_null_space(
                robot, task_path, q0, obstacles, options, null_space_gain, chain=chain,
                objectives=objectives,
            )
        except CollisionError:
            _refuse_if_unclearable(robot, chain, task_path, q0, obstacles, options)
            raise
    else:
        if not all(o.has_constants for o in obstacles):
            _refuse_if_unclearable(robot, chain, task_path, q0, obstacles, options)
            tuning = tune_obstacle_constants(
                robot, chain, task_path, q0, obstacles, options, conditioning_threshold,
                search_budget, progress=progress,
            )
            obstacles = tuning.obstacles
        joint_path = resolve_inverse_function(
            robot, task_path, q0, obstacles, options, conditioning_threshold, chain=chain
        )
    clearance = compute_clearance(chain, joint_path, obstacles) if obstacles else None
    if clearance is not None and clearance.min_clearance_m <= 0.0:
        if tuning is None:
            _refuse_if_unclearable(robot, chain, task_path, q0, obstacles, options)
        check_collision(clearance, obstacles, method,
                        robot.task == "position" and robot.nq == robot.task_dim + 1)
    return AvoidanceResult(method, joint_path, obstacles, clearance, tuning, chain)


def _scan(robot, chain, task_path, q0, obstacles, options) -> SelfMotionBound | None:
    reference = resolve_pseudoinverse(robot, task_path, q0, options)
    return scan_self_motion(
        robot, chain, task_path, reference, obstacles,
        singularity_threshold=options.singularity_threshold,
    )


def _refuse_if_unclearable(robot, chain, task_path, q0, obstacles, options) -> None:
    try:
        bound = _scan(robot, chain, task_path, q0, obstacles, options)
    except RedundantTocError:  # the scan is a diagnostic: without it, report the collision
        return
    refuse_unclearable(bound, chain, task_path, obstacles)


def resolve(
    robot,
    task_path,
    q0,
    method: str = "pseudoinverse",
    obstacles: Sequence[Obstacle] = (),
    options: ResolutionOptions = ResolutionOptions(),
    **method_options,
) -> JointPath:
    """The joint path q(s) that moves the tip along ``task_path``: the one dispatcher.

    Args:
        robot: the arm.
        task_path: r(s), starting at fk(q0).
        q0: (n,) start joint angles, rad.
        method: "pseudoinverse", "inverse_function", "null_space" or "null_space_spline".
        obstacles: obstacles in the task space (inverse_function needs at least one; null_space
            climbs their clearance, or the joint ranges without any; the pseudoinverse and
            null_space_spline ignore them, and their clearance is checked).
        options: tolerances, task correction gain, singularity threshold.
        **method_options: ``null_space_gain``, ``objectives``, ``conditioning_threshold``,
            ``search_budget``, ``progress`` of :func:`resolve_with_obstacles`; for
            "null_space_spline" only ``coefficients``, the (m, n) control points of the
            self-motion z(s), rad/m (:func:`~.null_space_spline.resolve_null_space_spline`).

    Raises:
        ObstacleSpecError: unknown method, or options of the wrong method.
        OptionError: "null_space_spline" without coefficients, or bad ones.
        RedundantTocError: the resolution is refused (singular, out of range, collision, ...).
    """
    if method not in METHODS:
        raise ObstacleSpecError(
            f"redundancy resolution method must be one of {', '.join(METHODS)}; got {method!r}"
        )
    if method == "pseudoinverse" and not obstacles:
        if method_options:
            raise ObstacleSpecError(
                f"the pseudoinverse takes no {', '.join(sorted(method_options))}; those are "
                f"options of the obstacle-avoiding methods"
            )
        return resolve_pseudoinverse(robot, task_path, q0, options)
    others = sorted(set(method_options) - {"coefficients"})
    if method == "null_space_spline" and others:
        raise ObstacleSpecError(
            f"the null_space_spline resolution takes no {', '.join(others)}; it takes "
            f"coefficients only"
        )
    return resolve_with_obstacles(
        robot, task_path, q0, obstacles, method, options, **method_options
    ).joint_path
