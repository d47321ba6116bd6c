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
from dataclasses import replace

import numpy as np

from ..errors import ProblemFileError
from ..io.problem import Problem
from .settings import GAIN_BOUNDS, SearchSettings


class SearchSpace(ABC):
    """A box lower <= x <= upper of d coordinates, each x a problem.

    Attributes:
        name: the space's name (:data:`~.settings.SPACES`).
        lower, upper: (d,) the box.   x0: (d,) the problem as given.
        labels: d column names of the evaluations table.
        unit: the coordinates' unit, for messages.
    """

    name: str
    unit: str

    def __init__(self, problem: Problem, lower, upper, x0, labels) -> None:
        self.base = problem
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.x0 = np.clip(np.asarray(x0, dtype=float), self.lower, self.upper)
        self.labels = tuple(labels)

    @property
    def dim(self) -> int:
        return int(self.lower.shape[0])

    @abstractmethod
    def problem(self, x: np.ndarray) -> Problem:
        """The problem that x stands for.

        Raises:
            RedundantTocError: x stands for no admissible problem (a start outside the joint
                ranges, ...); the candidate is then infeasible.
        """

    def describe(self, x: np.ndarray) -> dict:
        """What x sets, in the problem file's terms (for the JSON summary)."""
        p = self.problem(x)
        return {"initial.joint_angles": list(p.joint_angles),
                "redundancy.method": p.resolution_method, **{
                    f"redundancy.{k}": v for k, v in p.avoidance.items()}}


class StartConfigurationSpace(SearchSpace):
    """The start configuration on the self-motion manifold of the start point."""

    name = "start_configuration"
    unit = "rad"

    def __init__(self, problem: Problem, robot, task_path) -> None:
        from ..redundancy.base import DEFAULT_SINGULARITY_THRESHOLD
        from .start import StartManifold

        threshold = problem.resolution.get("singularity_threshold", DEFAULT_SINGULARITY_THRESHOLD)
        self.manifold = StartManifold(robot, task_path, problem.joint_angles, threshold)
        m = self.manifold
        super().__init__(problem, m.lower, m.upper, np.zeros(m.dim),
                         [f"u{i}_rad" for i in range(m.dim)])

    def problem(self, x) -> Problem:
        q = self.manifold.configuration(x)
        return replace(self.base, joint_angles=tuple(float(v) for v in q))


class NullSpaceSpace(SearchSpace):
    """The null-space rate z(s) = N0 w(s): w (m, r) control points, rad/m, with N0 (n, r) an
    orthonormal basis of the null space of J(q0); the coefficients of z are C = w N0^T (m, n)."""

    name = "null_space"
    unit = "rad/m"

    def __init__(self, problem: Problem, robot, settings: SearchSettings) -> None:
        from .start import null_basis

        self.basis = null_basis(robot.jacobian(np.asarray(problem.joint_angles, dtype=float)))
        m, r, bound = settings.control_points, self.basis.shape[1], settings.coefficient_bound
        labels = [f"w{j}_{i}" for j in range(m) for i in range(r)]
        self.shape = (m, r)
        super().__init__(problem, np.full(m * r, -bound), np.full(m * r, bound),
                         np.zeros(m * r), labels)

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

    def __init__(self, problem: Problem, robot, task_path) -> None:
        self.method = problem.resolution_method
        self.length = float(task_path.length)
        if self.method == "null_space":
            from ..redundancy.null_space import DEFAULT_NULL_SPACE_GAIN

            self.unit = "log10(rad^2/m)"
            gain = problem.avoidance.get("null_space_gain", DEFAULT_NULL_SPACE_GAIN)
            lo, hi = np.log10(GAIN_BOUNDS)
            super().__init__(problem, [lo], [hi], [np.log10(gain)], ["log10_null_space_gain"])
            return
        from ..model.link_chain import LinkChain
        from ..redundancy.tuning import ConstantSpace

        self.unit = "1 (scaled constants)"
        free = tuple(replace(o, weights=None, powers=None, beta=None) for o in problem.obstacles)
        chain = LinkChain(robot)
        self.constants = ConstantSpace(free, chain.links, chain.points(problem.joint_angles))
        given = problem.obstacles
        x0 = (self.constants.encode(given, self.length) if all(o.has_constants for o in given)
              else np.full(self.constants.dim, 0.5))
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

    def describe(self, x) -> dict:
        p = self.problem(x)
        if self.method == "null_space":
            return {"redundancy.null_space_gain": p.avoidance["null_space_gain"]}
        return {"obstacles": [{"weights": list(o.weights), "powers": list(o.powers),
                               "beta": list(o.beta)} for o in p.obstacles]}


def make_space(problem: Problem, robot, task_path, settings: SearchSettings) -> SearchSpace:
    """The space ``settings.space`` of ``problem``.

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
    return ObstacleConstantSpace(problem, robot, task_path)
