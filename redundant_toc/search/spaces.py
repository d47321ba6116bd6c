r"""The search spaces: a box of coordinates x, and the problem each x stands for.

A point x of a space is turned into a whole problem (:meth:`SearchSpace.problem`) that differs
from the given one only in what the space searches, so that the winner is written as a problem
file and ``solve`` reproduces it exactly. Each space contains the problem as given (``x0``):

- ``start_configuration``: the start q(0) on the self-motion manifold of the path's start point
  (:class:`~.start.StartManifold`), the problem's own resolution method from there (the
  pseudoinverse, or the obstacle-avoiding one). x0 = 0 is the given start.
- ``null_space``: the start fixed, q' = J^+ u + (I - J^+ J) z(s) with z(s) a clamped cubic
  B-spline of ``control_points`` control points (redundancy method ``null_space_spline``, which
  replaces the problem's method; obstacles are kept, their clearance measured). Only the part of
  z in the null space moves the arm, so z is searched in it: z(s) = N0 w(s), N0 (n, r) an
  orthonormal basis of the null space of J(q0), w's control points in +/- ``coefficient_bound``
  rad/m; m r coordinates instead of m n (4 instead of 12 on the reference arm). x0 = 0 is the
  pseudoinverse.
- ``obstacle_constants``: with method ``inverse_function``, the weights alpha_i in [-1, 1], the
  powers a_i in [1/4, 3] (log scale) and beta of every obstacle (only the sum of the betas over
  obstacles matters, so one pair is searched); with method ``null_space``, log10 of the gain in
  :data:`~.settings.GAIN_BOUNDS`. x0 is the file's constants (or the default gain).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import replace
from typing import cast

import numpy as np

from ..errors import ProblemFileError
from ..problem import Problem
from .settings import GAIN_BOUNDS, SearchSettings


class SearchSpace(ABC):
    """A box lower <= x <= upper of d coordinates, each x a problem.

    Attributes:
        name: the space's name (:data:`~.settings.SPACES`).
        base: the problem as given.
        lower, upper: (d,) the box (widened to hold x0).   x0: (d,) the point that stands for
            the problem as given (or comes nearest to it), the optimizer's seed.
        labels: d column names of the evaluations table, with their units.
        step: CMA-ES's initial step, a fraction of the box.
    """

    name: str
    step: float = 0.25

    def __init__(self, problem: Problem, lower, upper, x0, labels) -> None:
        self.base = problem
        self.x0 = np.asarray(x0, dtype=float)
        self.lower = np.minimum(np.asarray(lower, dtype=float), self.x0)
        self.upper = np.maximum(np.asarray(upper, dtype=float), self.x0)
        self.labels = tuple(labels)

    @property
    def dim(self) -> int:
        return int(self.lower.shape[0])

    @abstractmethod
    def problem(self, x: np.ndarray | Sequence[float]) -> Problem:
        """The problem that x stands for.

        Raises:
            RedundantTocError: x stands for no admissible problem (a start outside the joint
                ranges, ...); the candidate is then infeasible.
        """

    def describe(self, p: Problem) -> dict:
        """What a candidate's problem sets, in the problem file's terms (for the JSON summary)."""
        return {"initial.joint_angles": list(p.joint_angles),
                "redundancy.method": p.resolution_method, **{
                    f"redundancy.{k}": v for k, v in p.avoidance.items()}}


class StartConfigurationSpace(SearchSpace):
    """The start configuration on the self-motion manifold of the start point."""

    name = "start_configuration"

    def __init__(self, problem: Problem, robot, task_path) -> None:
        from ..redundancy.base import DEFAULT_SINGULARITY_THRESHOLD
        from .start import StartManifold

        threshold = problem.resolution.get("singularity_threshold", DEFAULT_SINGULARITY_THRESHOLD)
        self.manifold = StartManifold(robot, task_path, problem.joint_angles, threshold)
        m = self.manifold
        super().__init__(problem, m.lower, m.upper, np.zeros(m.dim),
                         [f"u{i}_rad" for i in range(m.dim)])

    def problem(self, x) -> Problem:
        from .evaluate import robot_for

        q = self.manifold.configuration(x, robot_for(self.base))
        return replace(self.base, joint_angles=tuple(float(v) for v in q))


class NullSpaceSpace(SearchSpace):
    """The null-space rate z(s) = N0 w(s): w (m, r) control points, rad/m, with N0 (n, r) an
    orthonormal basis of the null space of J(q0); the coefficients of z are C = w N0^T (m, n)."""

    name = "null_space"
    #: 0.02 of the box (0.16 rad/m by default): the whole joint path follows z, and a fast
    #: motion (the Panda's) only gets slower under large self-motions; CMA-ES widens its step
    #: where larger ones pay (the reference arm's best turn the arm by a few radians)
    step = 0.02

    def __init__(self, problem: Problem, robot, settings: SearchSettings) -> None:
        from .start import null_basis

        self.basis = null_basis(robot.jacobian(np.asarray(problem.joint_angles, dtype=float)))
        m, r, bound = settings.control_points, self.basis.shape[1], settings.coefficient_bound
        labels = [f"w{j}_{i}_rad_per_m" for j in range(m) for i in range(r)]
        self.shape = (m, r)
        x0 = np.zeros((m, r))
        given = problem.avoidance.get("coefficients")
        if problem.resolution_method == "null_space_spline":
            assert given is not None  # the problem loader requires them for this method
            if len(given) == m:
                x0 = np.asarray(given) @ self.basis  # the file's own z, projected
        super().__init__(problem, np.full(m * r, -bound), np.full(m * r, bound),
                         x0.ravel(), labels)

    def coefficients(self, x) -> np.ndarray:
        """C (m, n) of x, rad/m."""
        return np.asarray(x, dtype=float).reshape(self.shape) @ self.basis.T

    def problem(self, x) -> Problem:
        C = self.coefficients(x)
        return replace(self.base, resolution_method="null_space_spline",
                       avoidance={"coefficients": tuple(tuple(float(v) for v in row)
                                                        for row in C)})


class ObstacleConstantSpace(SearchSpace):
    """The constants of the obstacle-avoiding resolution (inverse function or null space)."""

    name = "obstacle_constants"

    def __init__(self, problem: Problem, robot, task_path, tuned=None) -> None:
        self.method = problem.resolution_method
        self.length = float(task_path.length)
        if self.method == "null_space":
            from ..redundancy.null_space import DEFAULT_NULL_SPACE_GAIN

            gain = problem.avoidance.get("null_space_gain", DEFAULT_NULL_SPACE_GAIN)
            lo, hi = np.log10(GAIN_BOUNDS)
            super().__init__(problem, [lo], [hi], [np.log10(gain)],
                             ["log10_null_space_gain_rad2_per_m"])
            return
        from ..model.link_chain import LinkChain
        from ..redundancy.tuning import ConstantSpace

        free = tuple(replace(o, weights=None, powers=None, beta=None) for o in problem.obstacles)
        chain = LinkChain(robot)
        self.constants = ConstantSpace(free, chain.links, chain.points(problem.joint_angles))
        given = problem.obstacles if all(o.has_constants for o in problem.obstacles) else tuned
        if given is not None:
            x0 = self.constants.encode(given, self.length)
        else:  # the constants the file omits were not found: the source's rule
            x0 = self.constants.encode_rule((1.0,) * (chain.links - 1) + (-1.0,))
        labels = []
        for k, what in self.constants.slots:
            width = 2 if what == "beta" else chain.links
            labels += [f"obstacle{k}_{what}{i}" for i in range(width)]
        super().__init__(problem, np.zeros(self.constants.dim), np.ones(self.constants.dim),
                         x0, labels)

    def problem(self, x) -> Problem:
        if self.method == "null_space":
            gain = float(10.0 ** float(np.asarray(x)[0]))
            return replace(self.base, avoidance={**self.base.avoidance, "null_space_gain": gain})
        return replace(self.base, obstacles=self.constants.decode(x, self.length))

    def describe(self, p: Problem) -> dict:
        if self.method == "null_space":
            return {"redundancy.null_space_gain": p.avoidance["null_space_gain"]}
        # decoded: every constant set
        return {"obstacles": [{"weights": list(cast("tuple[float, ...]", o.weights)),
                               "powers": list(cast("tuple[float, ...]", o.powers)),
                               "beta": list(cast("tuple[float, float]", o.beta))}
                              for o in p.obstacles]}


def make_space(problem: Problem, robot, task_path, settings: SearchSettings,
               tuned=None) -> SearchSpace:
    """The space ``settings.space`` of ``problem``.

    Args:
        problem: the problem as given.   robot: its arm.   task_path: its task path.
        settings: the settings.
        tuned: the obstacles with the constants the automatic search found for the given
            problem, where the file omits some (the ``obstacle_constants`` space starts there).

    Raises:
        ProblemFileError: the space does not fit the problem (a joint-waypoint path, no
            obstacles for obstacle_constants, ...), naming what to change.
    """
    where = problem.source or "problem"
    if task_path is None:
        raise ProblemFileError(
            f"{where}: a joint_waypoints path has no redundancy left to search (the joint path "
            f"is given); give a task path (line, arc, waypoints)"
        )
    if robot.nq <= robot.task_dim:
        raise ProblemFileError(
            f"{where}: {robot.name} has {robot.nq} joints for {robot.task_dim} task "
            f"coordinates: no redundancy to search (unlock a joint, or use a smaller task)"
        )
    if settings.space == "start_configuration":
        return StartConfigurationSpace(problem, robot, task_path)
    if settings.space == "null_space":
        return NullSpaceSpace(problem, robot, settings)
    if problem.resolution_method not in ("inverse_function", "null_space") or (
            problem.resolution_method == "inverse_function" and not problem.obstacles):
        raise ProblemFileError(
            f"{where}: search.space = \"obstacle_constants\" searches the constants of "
            f"redundancy.method = \"inverse_function\" or \"null_space\" with [[obstacles]]; the "
            f"file has method {problem.resolution_method!r} and {len(problem.obstacles)} "
            f"obstacle(s)"
        )
    return ObstacleConstantSpace(problem, robot, task_path, tuned)
