r"""Path constraints: each turns the joint path, sampled on a grid, into phase-plane rows.

A time-optimal solver sees a path constraint only through its rows. With qd = q' sd and
qdd = q' sdd + q'' sd^2, every constraint of interest becomes, along the path, either

- **second order** (:class:`ConstraintRows`): lo <= a(s) sdd + b(s) sd^2 + e(s) sd + c(s) <= hi,
  which bounds sdd at a given (s, sd) -- joint torques (a = M q', b = M q'' + C(q, q') q',
  c = g(q)), joint accelerations (a = q', b = q''), or
- **first order** (:class:`VelocityRows`): lo <= e(s) sd <= hi with lo < 0 < hi, which bounds sd
  alone -- joint velocities (e = q'), a tip speed (e = |J q'|). It caps sd at the velocity-limit
  curve sd_v(s) = min_j hi_j / e_j (e_j > 0) or lo_j / e_j (e_j < 0), or
- **third order** (:class:`ThirdOrderRows`): lo <= A(s) sddd + B(s) sd sdd + C(s) sd^3 + D(s) sd
  <= hi with lo < 0 < hi, which bounds the path jerk sddd at a given (s, sd, sdd) -- joint jerks
  (qddd = q' sddd + 3 q'' sd sdd + q''' sd^3: A = q', B = 3 q'', C = q''', D = 0) and torque
  rates (d tau/dt = a sddd + (a' + 2 b) sd sdd + b' sd^3 + c' sd, primes d/ds). A bang-bang
  profile breaks every such row at its switches, so only a solver with a third-order state
  (:mod:`redundant_toc.timing.third_order`) takes them.

:class:`Constraint` is the base of every constraint, the package's and a user's: it produces its
rows from :class:`~redundant_toc.dynamics.PathDynamics` (the path and its dynamics coefficients on
the grid) and measures a sampled trajectory against itself (:meth:`Constraint.ratio`), so the
solvers, the trajectory check, the toppra boundary and the report iterate over a list of them.

Units: s in the path's unit (m on a task path, rad on a joint-waypoint path), sd in that unit per
s; rows in the constraint's own unit (N*m for torque, rad/s for joint velocity).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import numpy as np
import numpy.typing as npt

from ..errors import ConstraintError
from ..splines import PiecewisePolynomial, cubic_spline

if TYPE_CHECKING:
    from ..model.robot import RobotModel
    from ..paths.joint import JointPath

BoundsFn = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class PathDynamics:
    """Path coefficients on a grid of s.

    Attributes:
        s: (N,) grid of the path parameter, m, increasing from 0 to the path length.
        q: (N, n) joint angles, rad.
        dq: (N, n) q'(s), rad/m.
        ddq: (N, n) q''(s), rad/m^2.
        a: (N, n) a(s) = M q', N*m*s^2/m (torque per unit sdd).
        b: (N, n) b(s) = M q'' + C(q, q') q', N*m*s^2/m^2 (torque per unit sd^2).
        c: (N, n) c(s) = g(q), N*m.
        breaks: indices k of the grid intervals [s_k, s_k+1] across which the coefficients
            jump (a breakpoint of the joint path inside): the phase plane interpolates each
            side separately, and linearly across such an interval.
        dddq: (N, n) q'''(s), rad/m^3, or None (only third-order constraints need it).
        da, db, dc: (N, n) a'(s), b'(s), c'(s), the coefficients' derivatives along s, or None
            (only torque-rate limits need them).
    """

    s: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    breaks: tuple[int, ...] = ()
    dddq: np.ndarray | None = None
    da: np.ndarray | None = None
    db: np.ndarray | None = None
    dc: np.ndarray | None = None

    @property
    def grid_points(self) -> int:
        return int(self.s.shape[0])


class Sampled(Protocol):
    """What a constraint measures: a trajectory at K instants (a
    :class:`~redundant_toc.trajectory.TrajectorySample`).

    Attributes:
        s, sd, sdd: (K,) path position, speed, acceleration.
        q, qd, qdd: (K, n) joint angles, rates, accelerations (rad, rad/s, rad/s^2).
        tau: (K, n) joint torques, N*m.
        sddd, qddd, tau_rate: (K,), (K, n), (K, n) path jerk, joint jerks (rad/s^3) and torque
            rates (N*m/s); None for a profile without a bounded third derivative (bang-bang).
    """

    # read-only: a frozen TrajectorySample is one
    @property
    def s(self) -> np.ndarray: ...

    @property
    def sd(self) -> np.ndarray: ...

    @property
    def sdd(self) -> np.ndarray: ...

    @property
    def q(self) -> np.ndarray: ...

    @property
    def qd(self) -> np.ndarray: ...

    @property
    def qdd(self) -> np.ndarray: ...

    @property
    def tau(self) -> np.ndarray: ...

    @property
    def sddd(self) -> np.ndarray | None: ...

    @property
    def qddd(self) -> np.ndarray | None: ...

    @property
    def tau_rate(self) -> np.ndarray | None: ...


@dataclass(frozen=True)
class ConstraintRows:
    r"""Second-order rows lo <= a sdd + b sd^2 + e sd + c <= hi on a grid.

    Attributes:
        s: (N,) increasing grid.
        a, b, e, c: (N, m) coefficients.
        lo, hi: (N, m) bounds (ignored where ``bounds_fn`` is given).
        bounds_fn: optional ``(s (K,), sd (K,)) -> (lo (K, m), hi (K, m))`` for bounds that are not
            affine in sd (a user's torque-speed callable).
    """

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    c: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    bounds_fn: BoundsFn | None = None

    @property
    def m(self) -> int:
        """Number of rows."""
        return int(self.a.shape[1])


@dataclass(frozen=True)
class VelocityRows:
    r"""First-order rows lo <= e sd <= hi on a grid, with lo < 0 < hi (rest is admissible).

    Attributes:
        s: (N,) increasing grid.
        e: (N, m) coefficients (q' for joint velocities).
        lo, hi: (N, m) bounds.
    """

    s: np.ndarray
    e: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @property
    def m(self) -> int:
        """Number of rows."""
        return int(self.e.shape[1])


@dataclass(frozen=True)
class ThirdOrderRows:
    r"""Third-order rows lo <= A sddd + B sd sdd + C sd^3 + D sd <= hi on a grid, lo < 0 < hi.

    With sddd = sd u'(s) (u(s) = sdd along the path) every term carries a factor sd: the row is
    sd (A u' + B u + C sd^2 + D), the form the third-order solver linearizes.

    Attributes:
        s: (N,) increasing grid.
        A, B, C, D: (N, m) coefficients (joint jerks: q', 3 q'', q''', 0).
        lo, hi: (m,) bounds, lo < 0 < hi (rest, sd = 0, is admissible).
    """

    s: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @property
    def m(self) -> int:
        """Number of rows."""
        return int(self.A.shape[1])


Rows = ConstraintRows | VelocityRows | ThirdOrderRows


class Constraint(ABC):
    """A constraint along the path, in the phase plane's terms.

    Subclasses set :attr:`kind` and :attr:`order`, and implement :meth:`rows` and
    :meth:`describe`. :meth:`ratio` measures a sampled trajectory; its default evaluates the rows
    themselves exactly at the sampled s (a subclass with an independent measure, such as torques
    from RNEA, overrides it).
    """

    #: short name used in reports, JSON keys (``max_<kind>_ratio``) and messages
    kind: str = "constraint"
    #: 1: bounds sd only (:class:`VelocityRows`); 2: bounds sdd at (s, sd) (:class:`ConstraintRows`);
    #: 3: bounds sddd at (s, sd, sdd) (:class:`ThirdOrderRows`)
    order: int = 2

    @abstractmethod
    def rows(self, dyn: PathDynamics) -> Rows:
        """Phase-plane rows of the constraint on the grid ``dyn.s``."""

    @abstractmethod
    def describe(self) -> str:
        """One line with units, for reports."""

    def ratio(self, sample: Sampled, dyn: PathDynamics | None) -> np.ndarray:
        r"""How close a sampled trajectory comes to the bounds, (K, m): 1 at a bound, > 1 beyond.

        The default is the rows' value v against [lo, hi] as |v - mid| / half-width, with the rows
        evaluated on ``dyn``, the path dynamics at the sampled s (so it is exact, not
        interpolated).

        Args:
            sample: the trajectory at K instants.
            dyn: the path and its dynamics coefficients at ``sample.s``.
        """
        assert dyn is not None  # Trajectory.sample computes it for a constraint that uses this
        rows = self.rows(dyn)
        sd, sdd = sample.sd[:, None], sample.sdd[:, None]
        if isinstance(rows, VelocityRows):
            value, lo, hi = rows.e * sd, rows.lo, rows.hi
        elif isinstance(rows, ThirdOrderRows):
            if sample.sddd is None:
                raise ConstraintError(
                    f"the {self.kind} limits bound the jerk of the path parameter, which this "
                    f"profile does not have (a bang-bang one jumps in sdd); solve with a "
                    f"third-order solver"
                )
            value = (rows.A * sample.sddd[:, None] + rows.B * sd * sdd
                     + (rows.C * sd * sd + rows.D) * sd)
            lo, hi = rows.lo, rows.hi
        else:
            value = rows.a * sdd + (rows.b * sd + rows.e) * sd + rows.c
            lo, hi = rows.lo, rows.hi
            if rows.bounds_fn is not None:
                lo, hi = rows.bounds_fn(sample.s, sample.sd)
        return interval_ratio(value, lo, hi)

    def toppra_constraint(self, robot: RobotModel, path: JointPath) -> Any:
        """This constraint as a toppra constraint object, for the independent check.

        The default, None, asks the toppra boundary to hand toppra the rows on toppra's own
        grid (:func:`redundant_toc.timing.toppra_adapter.rows_constraint`); the package's
        constraints give toppra its own classes instead (``JointTorqueConstraint`` with
        Pinocchio's RNEA, ``JointVelocityConstraint``, ``JointAccelerationConstraint``).

        Raises:
            ConstraintError: a constraint toppra cannot take (see :func:`not_for_toppra`).
        """
        return None


def not_for_toppra(constraint: Constraint, why: str) -> ConstraintError:
    """The error for a constraint toppra cannot take (its constraints are linear in sd^2)."""
    return ConstraintError(
        f"toppra takes only constraints linear in sd^2; the {constraint.kind} constraint "
        f"({constraint.describe()}) {why}: use constant limits or the bobrow solver"
    )


def interval_ratio(value: npt.ArrayLike, lo: npt.ArrayLike, hi: npt.ArrayLike) -> np.ndarray:
    r"""|value - mid| / half-width of [lo, hi], elementwise: 1 at a bound, > 1 outside."""
    v, l_, h = (np.asarray(x, dtype=float) for x in (value, lo, hi))
    out: np.ndarray = np.abs(v - 0.5 * (l_ + h)) / (0.5 * (h - l_))
    return out


C = TypeVar("C", bound=Constraint)


def of_type(constraints: Iterable[Constraint], cls: type[C]) -> list[C]:
    """The constraints that are a ``cls`` (its subclasses included), in list order: how a stage
    finds every constraint of the kind it handles (all the torque limits, ...)."""
    return [c for c in constraints if isinstance(c, cls)]


def second_order(constraints: Sequence[Constraint]) -> list[Constraint]:
    """The constraints that bound sdd (order 2), in list order."""
    return [c for c in constraints if c.order == 2]


def first_order(constraints: Sequence[Constraint]) -> list[Constraint]:
    """The constraints that bound sd only (order 1), in list order."""
    return [c for c in constraints if c.order == 1]


def third_order(constraints: Sequence[Constraint]) -> list[Constraint]:
    """The constraints that bound the path jerk sddd (order 3), in list order."""
    return [c for c in constraints if c.order == 3]


def stack_rows(rows: Sequence[ConstraintRows]) -> ConstraintRows:
    """Second-order rows of several constraints on one grid, as one set of rows.

    Where some have a ``bounds_fn`` the stacked rows get one that evaluates each part (affine parts
    through cubic splines of their lo, hi).
    """
    if len(rows) == 1:
        return rows[0]
    s = rows[0].s
    a, b, e, c, lo, hi = (np.hstack([getattr(r, k) for r in rows]) for k in "a b e c lo hi".split())
    bounds_fn: BoundsFn | None = None
    if any(r.bounds_fn is not None for r in rows):
        parts: list[BoundsFn] = []
        for r in rows:
            if r.bounds_fn is not None:
                parts.append(r.bounds_fn)
            else:
                spline = cubic_spline(s, np.hstack((r.lo, r.hi)))
                parts.append(_affine_bounds(spline, r.m))

        def combined(s_q: np.ndarray, sd_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            got = [p(s_q, sd_q) for p in parts]
            return np.hstack([g[0] for g in got]), np.hstack([g[1] for g in got])

        bounds_fn = combined

    return ConstraintRows(s=s, a=a, b=b, e=e, c=c, lo=lo, hi=hi, bounds_fn=bounds_fn)


def stack_velocity_rows(rows: Sequence[VelocityRows]) -> VelocityRows | None:
    """First-order rows of several constraints as one set, or None when there are none."""
    if not rows:
        return None
    if len(rows) == 1:
        return rows[0]
    return VelocityRows(
        s=rows[0].s,
        e=np.hstack([r.e for r in rows]),
        lo=np.hstack([r.lo for r in rows]),
        hi=np.hstack([r.hi for r in rows]),
    )


def stack_third_rows(rows: Sequence[ThirdOrderRows]) -> ThirdOrderRows:
    """Third-order rows of several constraints on one grid, as one set of rows."""
    if len(rows) == 1:
        return rows[0]
    A, B, C, D = (np.hstack([getattr(r, k) for r in rows]) for k in "ABCD")
    return ThirdOrderRows(s=rows[0].s, A=A, B=B, C=C, D=D,
                          lo=np.concatenate([r.lo for r in rows]),
                          hi=np.concatenate([r.hi for r in rows]))


def _affine_bounds(spline: PiecewisePolynomial, m: int) -> BoundsFn:
    def fn(s: np.ndarray, sd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vals = spline(np.atleast_1d(s))
        return vals[:, :m], vals[:, m:]

    return fn
