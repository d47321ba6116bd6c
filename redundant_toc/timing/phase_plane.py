r"""The phase plane (s, sd) of a path: admissible accelerations and the maximum velocity curve.

This module knows nothing of robots. A path constraint is a set of m rows, each

.. math::
    lo_j \le a_j(s)\,\ddot s + b_j(s)\,\dot s^2 + e_j(s)\,\dot s + c_j(s) \le hi_j(s),

given on a grid of s and interpolated between grid points by not-a-knot cubic splines. Torque
limits give such rows (docs/theory.md §6): constant limits have e = 0; the source's velocity-dependent
limits tau_max = k qd + T, tau_min = k qd - T become e = -k q' with lo = -T, hi = T. A general
callable bound instead supplies ``bounds_fn(s, sd) -> (lo, hi)``.

For a row with a_j != 0 the row gives an interval of sdd [4.9, 4.10]; f(s, sd) is the largest of
the lower ends, g(s, sd) the smallest of the upper ends. A row with a_j = 0 (a zero-inertia point)
constrains sd only. The maximum velocity curve (MVC) is the smallest sd > 0 at which f <= g stops
holding (the feasible region that the motion, starting at rest, can reach).

First-order rows lo_j <= e_j(s) sd <= hi_j (joint-velocity limits: e = q', lo = -v, hi = v) cap sd
at the velocity-limit curve (VLC) sd_v(s) = min_j hi_j / e_j (e_j > 0) or lo_j / e_j (e_j < 0).
Unlike the MVC, the VLC can be followed: sliding along it needs sdd = sd_v sd_v' (=: p(s)), which
is admissible where f <= p <= g. The speed limit of the plane is min(MVC, VLC).

Units: s in m, sd in m/s, sdd in m/s^2; rows in whatever unit the constraint has (N*m for torque).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Iterable
from dataclasses import replace
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from ..constraints.base import (
    Constraint,
    ConstraintRows,
    PathDynamics,
    VelocityRows,
    first_order,
    second_order,
    stack_rows,
    stack_velocity_rows,
)
from ..errors import ConstraintError
from ..splines import PiecewisePolynomial, cubic_spline, not_a_knot_coefficients
from . import compiled as _core

_R = TypeVar("_R", ConstraintRows, VelocityRows)

#: a row with |a_j| below this fraction of max |a| over the grid counts as zero-inertia.
ZERO_INERTIA_RTOL = 1e-9

#: the VLC is reported as at most this speed where no first-order row binds (finite, for events)
VLC_CAP = 1e12


def piecewise_cubic(x: np.ndarray, y: np.ndarray, breaks: Iterable[int] = ()) -> PiecewisePolynomial:
    """Not-a-knot cubic splines of y (N, P) over x (N,), fitted separately on each side of every
    break interval [x_k, x_k+1] (k in ``breaks``) and linear across it: a jump of the data
    inside such an interval rings nowhere. Without breaks, one spline
    (:func:`redundant_toc.splines.cubic_spline`)."""
    if not breaks:
        return cubic_spline(x, y)
    n = x.shape[0]
    coef = np.zeros((4, n - 1, y.shape[1]))
    edges = [-1] + sorted(int(k) for k in breaks) + [n - 1]
    for lo, hi in zip(edges[:-1], edges[1:]):  # the smooth run x[lo + 1] ... x[hi]
        i0, i1 = lo + 1, hi
        if i1 > i0:
            coef[:, i0:i1] = not_a_knot_coefficients(x[i0:i1 + 1], y[i0:i1 + 1])
        if hi < n - 1:  # the break interval [x_hi, x_hi+1]: a straight line
            coef[2, hi] = (y[hi + 1] - y[hi]) / (x[hi + 1] - x[hi])
            coef[3, hi] = y[hi]
    return PiecewisePolynomial(coef, x)


class PhasePlane:
    """Continuous view of the rows: f, g, feasibility margin, MVC and VLC at any (s, sd).

    Args:
        rows: the second-order rows (at least one).
        velocity: the first-order rows, or None.
        breaks: grid intervals across which the rows jump (:attr:`PathDynamics.breaks`); the
            rows are interpolated on each side separately (:func:`piecewise_cubic`).
    """

    def __init__(self, rows: ConstraintRows, velocity: VelocityRows | None = None,
                 breaks: Iterable[int] = ()) -> None:
        self.rows = rows
        self.velocity = velocity
        self.s_grid = np.ascontiguousarray(rows.s, dtype=float)
        self.length = float(self.s_grid[-1])
        self.m = rows.a.shape[1]
        self.affine = rows.bounds_fn is None
        packed = [rows.a, rows.b, rows.e, rows.c]
        if self.affine:
            packed += [rows.lo, rows.hi]
        self.breaks = tuple(breaks)
        self._spline = piecewise_cubic(self.s_grid, np.hstack(packed), self.breaks)
        # for the scalar fast path: breakpoints as a list (bisect) and the cubic coefficients
        self._knots = self.s_grid.tolist()
        self._coef = np.ascontiguousarray(self._spline.c.transpose(1, 0, 2))  # (N-1, 4, P)
        self._a_eps = ZERO_INERTIA_RTOL * max(float(np.abs(rows.a).max()), 1e-300)
        self.mv = 0 if velocity is None else velocity.m
        if velocity is not None:
            self._vspline = piecewise_cubic(
                self.s_grid, np.hstack((velocity.e, velocity.lo, velocity.hi)), self.breaks
            )
            self._vcoef = np.ascontiguousarray(self._vspline.c.transpose(1, 0, 2))

    @classmethod
    def from_constraints(cls, constraints: Iterable[Constraint], dyn: PathDynamics) -> PhasePlane:
        """The phase plane of a list of :class:`~redundant_toc.constraints.base.Constraint`.

        Args:
            constraints: the constraints, at least one of order 2.
            dyn: the path dynamics on the grid.

        Raises:
            ConstraintError: no constraint bounds the acceleration, or one gives rows of the
                wrong kind or shape.
        """
        constraints = list(constraints)
        for c in constraints:
            if not isinstance(c, Constraint):
                raise ConstraintError(
                    f"{c!r} is not a Constraint (redundant_toc.Constraint); constraints must "
                    f"produce phase-plane rows"
                )
        second, first = second_order(constraints), first_order(constraints)
        if not second:
            what = ", ".join(c.kind for c in constraints) or "no constraint"
            raise ConstraintError(
                f"the constraints ({what}) do not bound the acceleration, so the time-optimal "
                f"motion would jump in speed; add torque or joint-acceleration limits"
            )
        rows = [_checked_rows(c, dyn, ConstraintRows) for c in second]
        vrows = [_checked_rows(c, dyn, VelocityRows) for c in first]
        return cls(stack_rows(rows), stack_velocity_rows(vrows), getattr(dyn, "breaks", ()))

    def restricted(self, s0: float) -> PhasePlane:
        """The plane of the rest of the path, [s0, s_f], with s measured from s0: the same rows,
        exactly (the grid interval holding s0 is re-expanded about it), so that a profile from
        a state at s0 needs no new path dynamics.

        Raises:
            ValueError: s0 not inside [0, s_f).
        """
        s0 = float(s0)
        if not 0.0 <= s0 < self.length:
            raise ValueError(f"s0 = {s0!r} is not inside the path [0, {self.length!r})")
        if s0 == 0.0:
            return self
        k = min(bisect_right(self._knots, s0) - 1, len(self._knots) - 2)
        x = np.concatenate(([0.0], self.s_grid[k + 1:] - s0))
        new = object.__new__(PhasePlane)
        new.__dict__.update(self.__dict__)
        new.s_grid, new.length, new._knots = x, float(x[-1]), x.tolist()
        new.breaks = tuple(b - k for b in self.breaks if b >= k)
        new._spline = _shifted(self._spline, k, s0, x)
        new._coef = np.ascontiguousarray(new._spline.c.transpose(1, 0, 2))
        if self.velocity is not None:
            new._vspline = _shifted(self._vspline, k, s0, x)
            new._vcoef = np.ascontiguousarray(new._vspline.c.transpose(1, 0, 2))
        if not self.affine:
            fn = self.rows.bounds_fn
            assert fn is not None  # not affine: the bounds are a function
            new.rows = replace(self.rows, s=x,
                               bounds_fn=lambda s, sd: fn(np.asarray(s) + s0, sd))
        new.offset = getattr(self, "offset", 0.0) + s0
        return new

    #: where this plane's s = 0 lies on the path it was restricted from (:meth:`restricted`), m
    offset = 0.0

    # ------------------------------------------------------------------ velocity-limit curve
    @property
    def has_velocity_limits(self) -> bool:
        """True when first-order rows (a velocity-limit curve) are present."""
        return self.velocity is not None

    def vlc(self, s: npt.ArrayLike) -> np.ndarray:
        """Velocity-limit curve sd_v(s), (K,) at s (K,); :data:`VLC_CAP` where nothing binds."""
        return self.vlc_slope(s)[0]

    def vlc_slope(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        r"""sd_v(s) and p(s) = sd_v sd_v', the acceleration that slides along the VLC; (K,) each."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self.velocity is None:
            return np.full(s.shape, VLC_CAP), np.zeros(s.shape)
        return _core.vlc_many(self._vcoef, self.s_grid, self.mv, s)

    def vlc_at(self, s: float) -> tuple[float, float]:
        """Scalar fast path of :meth:`vlc_slope`: (sd_v, p) at s."""
        if self.velocity is None:
            return VLC_CAP, 0.0
        k = min(max(bisect_right(self._knots, s) - 1, 0), len(self._knots) - 2)
        d = s - self._knots[k]
        c = self._vcoef[k]
        v = (((c[0] * d + c[1]) * d + c[2]) * d + c[3]).tolist()
        dv = ((3.0 * c[0] * d + 2.0 * c[1]) * d + c[2]).tolist()
        m = self.mv
        best, slope = VLC_CAP, 0.0
        for j in range(m):
            e = v[j]
            if e > 0.0:
                num, dnum = v[2 * m + j], dv[2 * m + j]
            elif e < 0.0:
                num, dnum = v[m + j], dv[m + j]
            else:
                continue
            bound = num / e
            if bound < best:
                best = bound
                slope = (dnum * e - num * dv[j]) / (e * e)
        return best, best * slope

    def speed_limit(self, s: npt.ArrayLike) -> np.ndarray:
        """min(MVC, VLC) at s (K,): the largest admissible sd, m/s."""
        out: np.ndarray = np.minimum(self.mvc(s), self.vlc(s))
        return out

    # ------------------------------------------------------------------ coefficients
    def coefficients(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                           np.ndarray | None, np.ndarray | None]:
        """Rows at s (K,): a, b, e, c, lo, hi each (K, m) (lo, hi None for callable bounds)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        vals = self._spline(s)
        m = self.m
        a, b, e, c = (vals[:, k * m : (k + 1) * m] for k in range(4))
        if self.affine:
            return a, b, e, c, vals[:, 4 * m : 5 * m], vals[:, 5 * m : 6 * m]
        return a, b, e, c, None, None

    def _bounds(self, s: np.ndarray, sd: np.ndarray, lo: np.ndarray | None,
                hi: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        if self.affine:
            assert lo is not None and hi is not None  # affine: coefficients gives them
            return lo, hi
        assert self.rows.bounds_fn is not None  # not affine: the bounds are a function
        return self.rows.bounds_fn(s, sd)

    def row_ends(self, s: npt.ArrayLike, sd: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Each row's sdd interval and zero-inertia slack at (s, sd).

        Args:
            s, sd: arrays (K,) (or floats) of path position (m) and speed (m/s).

        Returns:
            low (K, m), up (K, m): each row's lower and upper end of sdd, m/s^2 (-inf/+inf for a
            zero-inertia row); slack (K, m): a zero-inertia row's distance to its bounds (+inf
            for the other rows).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        sd = np.atleast_1d(np.asarray(sd, dtype=float))
        a, b, e, c, lo, hi = self.coefficients(s)
        lo, hi = self._bounds(s, sd, lo, hi)
        r = (b * sd[:, None] + e) * sd[:, None] + c
        small = np.abs(a) <= self._a_eps
        a_safe = np.where(small, 1.0, a)
        x1 = (lo - r) / a_safe
        x2 = (hi - r) / a_safe
        low = np.where(small, -np.inf, np.minimum(x1, x2))
        up = np.where(small, np.inf, np.maximum(x1, x2))
        slack = np.where(small, np.minimum(hi - r, r - lo), np.inf)
        return low, up, slack

    def limits(self, s: npt.ArrayLike, sd: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Admissible sdd interval [f, g] and the zero-inertia residual at (s, sd).

        Args:
            s, sd: arrays (K,) (or floats) of path position (m) and speed (m/s).

        Returns:
            f (K,), g (K,) in m/s^2, and z (K,) >= 0 where every zero-inertia row holds
            (z is the smallest slack of those rows; +inf where there are none).
        """
        if self.affine:
            s = np.atleast_1d(np.asarray(s, dtype=float))
            sd = np.broadcast_to(np.asarray(sd, dtype=float), s.shape).astype(float)
            return _core.limits_many(self._coef, self.s_grid, self.m, self._a_eps, s, sd)
        low, up, slack = self.row_ends(s, sd)
        return low.max(axis=1), up.min(axis=1), slack.min(axis=1)

    def limits_at(self, s: float, sd: float) -> tuple[float, float, float]:
        """Scalar fast path of :meth:`limits` (the integrators call it at every stage).

        Same arithmetic as :meth:`limits`, on Python floats: for m of a few rows that is several
        times faster than numpy's per-call overhead.
        """
        k = min(max(bisect_right(self._knots, s) - 1, 0), len(self._knots) - 2)
        d = s - self._knots[k]
        c = self._coef[k]
        v = (((c[0] * d + c[1]) * d + c[2]) * d + c[3]).tolist()
        m = self.m
        if self.affine:
            lo, hi = v[4 * m : 5 * m], v[5 * m : 6 * m]
        else:
            assert self.rows.bounds_fn is not None  # not affine: the bounds are a function
            lo_a, hi_a = self.rows.bounds_fn(np.array([s]), np.array([sd]))
            lo, hi = lo_a[0].tolist(), hi_a[0].tolist()
        eps = self._a_eps
        f, g, z = -math.inf, math.inf, math.inf
        for j in range(m):
            a = v[j]
            r = (v[m + j] * sd + v[2 * m + j]) * sd + v[3 * m + j]
            if abs(a) <= eps:
                z = min(z, hi[j] - r, r - lo[j])
                continue
            x1 = (lo[j] - r) / a
            x2 = (hi[j] - r) / a
            if a < 0.0:
                x1, x2 = x2, x1
            if x1 > f:
                f = x1
            if x2 < g:
                g = x2
        return f, g, z

    def margin_at(self, s: float, sd: float) -> float:
        """Scalar fast path of :meth:`margin`."""
        f, g, z = self.limits_at(s, sd)
        return z if z < 0.0 else g - f

    def margin(self, s: npt.ArrayLike, sd: npt.ArrayLike) -> np.ndarray:
        """g - f where the zero-inertia rows hold, else their (negative) slack; (K,)."""
        f, g, z = self.limits(s, sd)
        return np.where(z < 0.0, z, g - f)

    # ------------------------------------------------------------------ MVC
    def mvc(self, s: npt.ArrayLike, sd_cap: float = 1e3) -> np.ndarray:
        r"""Maximum velocity curve sd_max(s), (K,) in m/s, at s (K,).

        Affine rows: closed form (in the compiled core), the first positive root of the pairwise
        quadratics U_k(sd) - L_j(sd) (and of the zero-inertia rows' slacks). Callable bounds:
        scan and bisection on the margin. Values are capped at ``sd_cap`` (no constraint binds there).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if not self.affine:
            return self._mvc_numeric(s, sd_cap)
        return _core.mvc_many(self._coef, self.s_grid, self.m, self._a_eps, s, float(sd_cap))

    def _mvc_numeric(self, s: np.ndarray, sd_cap: float) -> np.ndarray:
        """First sd where the margin turns negative, for every s at once: scan, then bisect."""
        trial = np.concatenate(([0.0], np.geomspace(1e-4, sd_cap, 48)))
        K = s.shape[0]
        ok = np.empty((trial.shape[0], K), dtype=bool)
        for i, sd in enumerate(trial):
            ok[i] = self.margin(s, np.full(K, sd)) >= 0.0
        bad = ~ok
        first_bad = np.where(bad.any(axis=0), bad.argmax(axis=0), trial.shape[0])
        out = np.where(first_bad >= trial.shape[0], sd_cap, 0.0)
        todo = (first_bad > 0) & (first_bad < trial.shape[0])
        lo_v = np.where(todo, trial[np.maximum(first_bad - 1, 0)], 0.0)
        hi_v = np.where(todo, trial[np.minimum(first_bad, trial.shape[0] - 1)], 0.0)
        idx = np.nonzero(todo)[0]
        for _ in range(48):
            mid = 0.5 * (lo_v[idx] + hi_v[idx])
            good = self.margin(s[idx], mid) >= 0.0
            lo_v[idx] = np.where(good, mid, lo_v[idx])
            hi_v[idx] = np.where(good, hi_v[idx], mid)
        out[idx] = lo_v[idx]
        return out


def _shifted(spline: PiecewisePolynomial, k: int, s0: float, x: np.ndarray) -> PiecewisePolynomial:
    """``spline`` from interval k on, its polynomials about s0 (inside interval k) and the next
    knots, over the breakpoints ``x`` (measured from s0)."""
    c = spline.c[:, k:].copy()           # (4, N-1-k, P), highest power first
    d = s0 - spline.x[k]
    c3, c2, c1, c0 = spline.c[:, k]      # p = c3 u^3 + c2 u^2 + c1 u + c0, u = s - x_k
    c[1, 0] = c2 + 3.0 * c3 * d
    c[2, 0] = c1 + (2.0 * c2 + 3.0 * c3 * d) * d
    c[3, 0] = c0 + (c1 + (c2 + c3 * d) * d) * d
    return PiecewisePolynomial(c, x)


def _checked_rows(constraint: Constraint, dyn: PathDynamics, kind: type[_R]) -> _R:
    rows = constraint.rows(dyn)
    if not isinstance(rows, kind):
        want = "ConstraintRows (order 2)" if kind is ConstraintRows else "VelocityRows (order 1)"
        raise ConstraintError(
            f"the {constraint.kind} constraint has order {constraint.order} but its rows() gave "
            f"{type(rows).__name__}; return {want}"
        )
    n = dyn.s.shape[0]
    fields = ("a", "b", "e", "c", "lo", "hi") if kind is ConstraintRows else ("e", "lo", "hi")
    for name in fields:
        arr = np.asarray(getattr(rows, name))
        if arr.ndim != 2 or arr.shape[0] != n:
            raise ConstraintError(
                f"the {constraint.kind} constraint's rows.{name} has shape {arr.shape}; it must be "
                f"(N, m) with N = {n} grid points"
            )
        if name not in ("lo", "hi") or getattr(rows, "bounds_fn", None) is None:
            if not np.all(np.isfinite(arr)):
                raise ConstraintError(
                    f"the {constraint.kind} constraint's rows.{name} is not finite on the grid"
                )
    if kind is VelocityRows and (np.any(rows.lo >= 0.0) or np.any(rows.hi <= 0.0)):
        raise ConstraintError(
            f"the {constraint.kind} constraint's first-order rows must admit rest "
            f"(lo < 0 < hi everywhere)"
        )
    return rows
