r"""Time-optimal timing under third-order limits: sequential linear programming on the s-grid.

The state of a jerk-limited motion along a path is (s, sd, sdd); its control is the path jerk
sddd. On a grid s_0 = 0 < s_1 < ... < s_N = L the solver's unknowns are, at every node,
x_k = sd_k^2 and u_k = sdd_k, and the motion between nodes is fixed by them:

- on an interior interval, sdd is linear in s: u(s) = u_k + u'_k (s - s_k) with
  u'_k = (u_{k+1} - u_k) / ds_k, so x = sd^2 (dx/ds = 2u) is quadratic and
  x_{k+1} = x_k + ds_k (u_k + u_{k+1}) (linear). In time, s obeys s'' = u_k + u'_k (s - s_k),
  a linear equation solved in closed form (:class:`JerkProfile`); sddd = sd u'_k.
- the first interval is a constant jerk from rest (x_0 = u_0 = 0): s = j t^3 / 6, so
  u(s) ~ s^(1/3) and x_1 = 1.5 ds_0 u_1 (linear again); the last interval likewise to rest.
  (A piecewise-linear u(s) cannot leave rest with zero acceleration in finite time.) The grid
  is graded geometrically towards both ends, so the constant-jerk pieces are short.

Every constraint is then a condition at the nodes:

- first order, lo <= e sd <= hi: a bound x_k <= min (hi/e)^2 (exact);
- second order, lo <= a u + b x + e sqrt(x) + c <= hi: linear in (u, x) for e = 0; for the
  velocity-dependent torque limits (e != 0) sqrt(x) is replaced by its tangent at the current
  iterate (exact where the iterate is, second-order error elsewhere: the step is shortened until
  the rows hold exactly);
- third order, lo <= A sddd + B sd sdd + C sd^3 + D sd <= hi: at node k on either side of it,
  sd_k (A u' + B u_k + C x_k + D) in [lo, hi], i.e. |L(u, x)| <= hi / sqrt(x_k). The right-hand
  side is convex in x, so its tangent at the current iterate x-bar lies below it:
  L <= (hi / sqrt(x-bar)) (3/2 - x / (2 x-bar)) is a *conservative* linear row (Lee, Bylard,
  Sun & Sentis 2024): every point it admits satisfies the true row, and x-bar itself is admitted.

Sequential linear programming: linearize at the current feasible iterate z, minimize the
first-order change of the exact duration t_f(z) (linear objective; HiGHS's dual simplex, warm
started from the previous basis, with the rows that are near active at z and any the solution
breaks added until none is broken), then search the segment from z to the LP solution for the
smallest t_f: t_f = sum of integrals of ds / sqrt(x(s)) is convex in (x, u), and every point of
the segment is feasible (both ends are, and the linearized set is convex and inside the true
one). t_f decreases monotonically; the iteration stops when it no longer does (relative change
below ``rtol``). A fixed point is a KKT point of the discretized problem: there the linearized
rows are the true ones to first order.

The second-order optimum under the same first- and second-order limits (Bobrow's, pointwise the
largest feasible sd) is the lower bound of t_f, the upper bound of every x_k, and the start.

This module knows nothing of robots: it takes rows on the grid. Units: s in the path's unit
(m on a task path), sd per s, sdd per s^2, sddd per s^3; t in s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal, TypeVar, cast, overload

import numpy as np
import numpy.typing as npt

from ..constraints.base import ConstraintRows, ThirdOrderRows, VelocityRows
from ..errors import ConstraintError, SolverError
from .result import Switch

#: a column index or indices of the LP
_K = TypeVar("_K", int, np.ndarray)

#: Gauss-Legendre nodes and weights of the interval durations (exact to ~1e-14 on the grid)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)

#: the smallest interval at a path end, as a fraction of the path length (above the float
#: resolution of s near s = L by four orders of magnitude)
MIN_END_INTERVAL = 1e-12

#: a row's violation below this (in units of its half-width) counts as satisfied by the LP
ROW_TOLERANCE = 1e-9


@dataclass(frozen=True)
class ThirdOrderOptions:
    """Settings of the third-order solver.

    Attributes:
        max_iterations: at most this many linearizations (each one LP and a line search).
        rtol: stop when an iteration shortens t_f by less than this fraction.
        end_levels: intervals of geometric grading (halving) towards each path end; None
            chooses them so that the constant-jerk end pieces cost less than 1e-7 t_f.
        near_active: rows within this fraction of their range from a bound at the current
            iterate enter the LP at once (the others only if the LP's solution breaks them).
        coarse_points: a grid with more uniform points than twice this is first solved on a
            subset of its nodes (every fourth uniform one, recursively), whose solution starts
            the fine one: the LP then needs few rows and few rounds.
        midpoints: enforce the second-order and velocity rows at the intervals' midpoints too
            (a first remedy, before a finer grid, when the motion between nodes breaks them;
            it costs a little time where it is not needed).
    """

    max_iterations: int = 60
    rtol: float = 1e-10
    end_levels: int | None = None
    near_active: float = 0.1
    coarse_points: int = 150
    midpoints: bool = False


@dataclass(frozen=True)
class ThirdOrderRowsOnGrid:
    """Everything the solver takes: the grid and the stacked rows of each order on it.

    Attributes:
        s: (N+1,) grid, increasing from 0 to L.
        ds: (N,) interval lengths (exact also where s rounds near L).
        second: the second-order rows (stacked), or None.
        velocity: the first-order rows (stacked), or None.
        third: the third-order rows (stacked).
    """

    s: np.ndarray
    ds: np.ndarray
    second: ConstraintRows | None
    velocity: VelocityRows | None
    third: ThirdOrderRows

    def subset(self, nodes: np.ndarray) -> ThirdOrderRowsOnGrid:
        """The rows at the given nodes (increasing, the first and the last included)."""
        ds = np.add.reduceat(self.ds, nodes[:-1])

        def pick(rows: Any, names: tuple[str, ...]) -> Any:
            return None if rows is None else replace(
                rows, s=rows.s[nodes], **{k: getattr(rows, k)[nodes] for k in names})

        second = pick(self.second, ("a", "b", "e", "c", "lo", "hi"))
        velocity = pick(self.velocity, ("e", "lo", "hi"))
        third = pick(self.third, ("A", "B", "C", "D"))
        return ThirdOrderRowsOnGrid(self.s[nodes], ds, second, velocity, third)


def coarse_nodes(ds: np.ndarray, factor: int = 4) -> np.ndarray:
    """Nodes of a coarser grid: both ends, every node next to an interval shorter than half
    the typical one (the graded ends, the kinks' brackets), and every ``factor``-th other one."""
    N = ds.shape[0]
    h = float(np.median(ds))
    short = ds < 0.5 * h
    special = np.zeros(N + 1, dtype=bool)
    special[[0, N]] = True
    special[:-1] |= short
    special[1:] |= short
    plain = np.flatnonzero(~special)
    keep = special.copy()
    keep[plain[::factor]] = True
    return np.flatnonzero(keep)


def graded_grid(length: float, points: int, inner: Iterable[float] = (), end_levels: int = 20,
                nodes: Iterable[float] = ()) -> tuple[np.ndarray, np.ndarray]:
    """The solver's grid: ``points`` uniform points on [0, L], each of the ``inner`` points
    (kinks, where q''' jumps) bracketed by two nodes 1e-9 L apart and each of ``nodes`` made
    one (uniform points within a quarter step of either dropped), and ``end_levels`` nodes
    halving the first and the last interval towards each end, down to at least
    :data:`MIN_END_INTERVAL` * L.

    Returns:
        (s (N+1,), ds (N,)): ds is exact near L, where L - s rounds.
    """
    L = float(length)
    h = L / max(int(points) - 1, 1)
    base = np.linspace(0.0, L, max(int(points), 2))
    d = h * 0.5 ** np.arange(1, max(int(end_levels), 0) + 1)
    d = d[d >= MIN_END_INTERVAL * L]                 # distances from an end
    gap = 1e-9 * L
    inner = [float(b) for b in inner if 2.0 * gap < b < L - 2.0 * gap]
    single = [float(b) for b in nodes if h < b < L - h
              and all(abs(b - k) >= 0.25 * h for k in inner)]
    keep = np.ones(base.shape, dtype=bool)
    for b in inner:
        keep &= np.abs(base - b) >= 0.375 * h
    for b in single:
        keep &= np.abs(base - b) >= 0.25 * h
    keep[0] = True
    # a kink is bracketed by two nodes, with nodes a 1/8 and 1/4 step on either side: where
    # q''' jumps the profile's sdd turns fast, and the rows between nodes need them
    offsets = np.array([-gap, gap, -h / 8, h / 8, -h / 4, h / 4])
    near_end = [b for b in inner if L - b < 0.75 * h]
    brackets = np.array([b + offsets for b in inner if b not in near_end]).ravel()
    brackets = brackets[(brackets > 0.0) & (brackets < L - 0.75 * h)]
    head = np.unique(np.concatenate((base[keep], d, brackets, np.array(single))))
    head = head[head < L - 0.75 * h]                 # up to the last uniform point before L
    # the last nodes by their distances from L (exact there): the end's grading, and the
    # brackets of a kink within 0.75 h of L
    tail = [d] + [(L - b) - offsets for b in near_end]
    dist = np.unique(np.concatenate(tail))
    dist = dist[(dist > 0.0) & (dist < L - head[-1])][::-1]   # decreasing, towards L
    s = np.concatenate((head, L - dist, [L]))
    ds = np.diff(s)
    dist = np.concatenate(([L - head[-1]], dist))   # distances from L of the last nodes
    m = dist.shape[0] - 1
    ds[-(m + 1):] = np.concatenate((dist[:-1] - dist[1:], dist[-1:]))
    return s, ds


def end_levels_for(length: float, points: int, duration_s: float, sdd_scale: float) -> int:
    r"""Grading levels so that each constant-jerk end piece costs at most 1e-7 t_f.

    A constant jerk over the first interval ds_0 reaches sdd = u at the time sqrt(6 ds_0 / u)
    instead of a jump's sqrt(2 ds_0 / u): (sqrt 3 - 1) sqrt(2 ds_0 / u) lost at most.
    """
    h = length / max(points - 1, 1)
    target = 1e-7 * duration_s / (math.sqrt(3.0) - 1.0)
    ds0 = 0.5 * max(sdd_scale, 1e-300) * target * target
    ds0 = max(ds0, MIN_END_INTERVAL * length)
    return int(min(max(math.ceil(math.log2(max(h / ds0, 1.0))), 4), 44))


# --------------------------------------------------------------------------- interval shapes
#: how sdd varies along an interval: linearly in s, or linearly in the cube root of the distance
#: from the path's start (or end) -- the shape of a constant jerk leaving (reaching) rest
LINEAR, FROM_START, TO_END = 0, 1, 2


class IntervalShapes:
    r"""How sdd = u(s) runs between the nodes, interval by interval.

    On interval j, u(s) = u_j + (u_{j+1} - u_j) phi_j(sigma), sigma = (s - s_j) / ds_j in [0, 1]:

    - LINEAR, phi = sigma: a constant jerk in time is nearly this where sd barely changes;
    - FROM_START, phi linear in rho = s^(1/3), TO_END in rho = -(L - s)^(1/3): near rest a
      constant jerk j gives s = j t^3 / 6 and sdd = j t = j^(2/3) (6 s)^(1/3), exactly linear in
      rho; a linear u(s) there would slow the jerk ramp by a quarter on a halving grid. The
      first and last intervals (from and to rest) are a constant jerk exactly, over the whole
      interval, or -- where the ramp a jerk limit allows is shorter than the interval (huge
      limits) -- over its first (last) ``ramp`` fraction, with sdd constant on the rest.

    With Psi_j(sigma) = int_0^sigma phi_j, x = sd^2 (dx/ds = 2u) is
    x(sigma) = x_j + 2 ds_j (u_j (sigma - Psi_j) + u_{j+1} Psi_j), linear in the unknowns, and
    x_{j+1} = x_j + 2 ds_j (u_j (1 - Phi_j) + u_{j+1} Phi_j) with Phi_j = Psi_j(1). The slopes
    du/ds at the interval's ends are (u_{j+1} - u_j) phi_j'(0 or 1) / ds_j.

    Args:
        s: (N+1,) grid.   ds: (N,) interval lengths.   reach: (reach at the start, reach at
            the end), the distances from each end within which the cube-root shapes are used
            (the jerk ramps from and to rest lie there).   ramp: (the length of the jerk ramp
            from rest, of the one to rest), clipped to the first and last interval.

    Attributes:
        kind: (N,) LINEAR, FROM_START or TO_END.   dphi0, dphi1: (N,) phi'(0), phi'(1) (inf
            where phi' is singular: at s = 0 and s = L).   Phi: (N,) Psi(1).
    """

    def __init__(self, s: np.ndarray, ds: np.ndarray, reach: tuple[float, float],
                 ramp: tuple[float, float] = (math.inf, math.inf)) -> None:
        N = ds.shape[0]
        self.s, self.ds = s, ds
        #: the fraction of the first / last interval that its jerk ramp takes (1: all of it)
        self.r0 = float(min(1.0, max(ramp[0] / ds[0], 1e-12)))
        self.r1 = float(min(1.0, max(ramp[1] / ds[-1], 1e-12)))
        self.to_end = np.concatenate((np.cumsum(ds[::-1])[::-1], [0.0]))  # L - s_j, exact
        kind = np.full(N, LINEAR)
        from_start, to_end = s[1:] <= reach[0], self.to_end[:-1] <= reach[1]
        nearer_start = s[:-1] + s[1:] < self.to_end[:-1] + self.to_end[1:]
        kind[from_start & (nearer_start | ~to_end)] = FROM_START   # overlapping reaches: the
        kind[to_end & (~nearer_start | ~from_start)] = TO_END      # nearer end's shape
        kind[0], kind[-1] = FROM_START, TO_END
        self.kind = kind
        self.dphi0, self.dphi1, self.Phi = np.ones(N), np.ones(N), np.full(N, 0.5)
        for which in (FROM_START, TO_END):
            sel = kind == which
            # the distance from that end of the path runs over [a, b] on the interval
            a = s[:-1][sel] if which == FROM_START else self.to_end[1:][sel]
            b = s[1:][sel] if which == FROM_START else self.to_end[:-1][sel]
            ra, rb, h = np.cbrt(a), np.cbrt(b), ds[sel]
            span = rb - ra
            with np.errstate(divide="ignore"):
                at_a, at_b = h / (3.0 * ra * ra * span), h / (3.0 * rb * rb * span)
            mean = (0.75 * (b * rb - a * ra) - ra * (b - a)) / (span * h)  # of (rho - ra)/span
            if which == FROM_START:   # sigma = 0 at a
                self.dphi0[sel], self.dphi1[sel], self.Phi[sel] = at_a, at_b, mean
            else:                     # sigma = 0 at b (the far side from the end)
                self.dphi0[sel], self.dphi1[sel], self.Phi[sel] = at_b, at_a, 1.0 - mean
        # the end intervals: a constant jerk over the ramp fraction r, then a constant sdd
        self.dphi1[0] = 1.0 / 3.0 if self.r0 == 1.0 else 0.0
        self.Phi[0] = 1.0 - self.r0 / 4.0
        self.dphi0[-1] = 1.0 / 3.0 if self.r1 == 1.0 else 0.0
        self.Phi[-1] = self.r1 / 4.0
        sig = 0.5 * (_GL_X + 1.0)
        self.gl_sigma, self.gl_weight = sig, 0.5 * _GL_W
        self.gl_psi = self.psi(np.arange(N)[:, None], sig[None, :])   # (N, 8)

    def _dist(self, j: np.ndarray, sigma: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For cube-root intervals: (distance a at the near end of the path, b, distance at
        sigma) -- from the start for FROM_START, from the end for TO_END."""
        s, ds, to_end = self.s, self.ds, self.to_end
        start = self.kind[j] == FROM_START
        a = np.where(start, s[j], to_end[j + 1])
        b = np.where(start, s[j + 1], to_end[j])
        d = np.where(start, s[j] + sigma * ds[j], to_end[j] - sigma * ds[j])
        return start, a, b, np.maximum(d, 0.0)

    def phi(self, j: npt.ArrayLike, sigma: npt.ArrayLike) -> np.ndarray:
        """phi_j(sigma), (K,) for interval indices j (K,) and sigma (K,)."""
        j, sigma = np.broadcast_arrays(np.asarray(j), np.asarray(sigma, dtype=float))
        out = sigma.astype(float).copy()
        cube = (self.kind[j] != LINEAR) & ~self._ends(j)
        if np.any(cube):
            start, a, b, d = self._dist(j[cube], sigma[cube])
            frac = (np.cbrt(d) - np.cbrt(a)) / (np.cbrt(b) - np.cbrt(a))  # 0 at a, 1 at b
            out[cube] = np.where(start, frac, 1.0 - frac)
        first, last = j == 0, j == self.ds.shape[0] - 1
        out[first] = np.cbrt(np.minimum(sigma[first] / self.r0, 1.0))
        out[last] = 1.0 - np.cbrt(np.minimum((1.0 - sigma[last]) / self.r1, 1.0))
        ret: np.ndarray = out
        return ret

    def end_pieces(self) -> list[tuple[float, float, float]]:
        """For the first and the last interval: (C, rho, s_r), with the interval's time
        C / sqrt(x) (x the sd^2 at its inner node), rho = x_r / x at the ramp's end, and the
        ramp's length s_r."""
        out = []
        for r, h in ((self.r0, self.ds[0]), (self.r1, self.ds[-1])):
            # the ramp ends at x_r = 1.5 r h |u|, the interval at x = 2 h (1 - r/4) |u|
            rho = 0.75 * r / (1.0 - 0.25 * r)
            C = 3.0 * r * h / math.sqrt(rho) + 2.0 * (1.0 - r) * h / (math.sqrt(rho) + 1.0)
            out.append((C, rho, r * h))
        return out

    def _ends(self, j: np.ndarray) -> np.ndarray:
        out: np.ndarray = (j == 0) | (j == self.ds.shape[0] - 1)
        return out

    def dphi(self, j: npt.ArrayLike, sigma: npt.ArrayLike) -> np.ndarray:
        """d phi_j / d sigma."""
        j, sigma = np.broadcast_arrays(np.asarray(j), np.asarray(sigma, dtype=float))
        out = np.ones(sigma.shape)
        cube = (self.kind[j] != LINEAR) & ~self._ends(j)
        if np.any(cube):
            start, a, b, d = self._dist(j[cube], sigma[cube])
            with np.errstate(divide="ignore"):
                out[cube] = self.ds[j[cube]] / (3.0 * np.cbrt(d) ** 2 * (np.cbrt(b) - np.cbrt(a)))
        first, last = j == 0, j == self.ds.shape[0] - 1
        with np.errstate(divide="ignore"):
            f = sigma[first] / self.r0
            out[first] = np.where(f < 1.0, 1.0 / (3.0 * self.r0 * np.cbrt(f) ** 2), 0.0)
            g = (1.0 - sigma[last]) / self.r1
            out[last] = np.where(g < 1.0, 1.0 / (3.0 * self.r1 * np.cbrt(g) ** 2), 0.0)
        return out

    def psi(self, j: npt.ArrayLike, sigma: npt.ArrayLike) -> np.ndarray:
        """Psi_j(sigma) = int_0^sigma phi_j."""
        j, sigma = np.broadcast_arrays(np.asarray(j), np.asarray(sigma, dtype=float))
        out = 0.5 * sigma * sigma
        cube = (self.kind[j] != LINEAR) & ~self._ends(j)
        first, last = j == 0, j == self.ds.shape[0] - 1
        r0, r1 = self.r0, self.r1
        f = np.minimum(sigma[first] / r0, 1.0)
        out[first] = 0.75 * r0 * f * np.cbrt(f) + np.maximum(sigma[first] - r0, 0.0)
        g = np.minimum((1.0 - sigma[last]) / r1, 1.0)
        out[last] = np.maximum(sigma[last] - (1.0 - r1) - 0.75 * r1 * (1.0 - g * np.cbrt(g)),
                               0.0)
        if np.any(cube):
            jc, sc = j[cube], sigma[cube]
            start, a, b, d = self._dist(jc, sc)
            ra, rb, rd = np.cbrt(a), np.cbrt(b), np.cbrt(d)
            span = rb - ra
            h = self.ds[jc]
            # from the start: int_a^d (rho - ra) / span = (3/4 (d rd - a ra) - ra (d - a)) / span
            fs = (0.75 * (d * rd - a * ra) - ra * (d - a)) / (span * h)
            # towards the end sigma runs from b down to d: int_d^b (1 - (rho - ra) / span)
            fe = ((b - d) - (0.75 * (b * rb - d * rd) - ra * (b - d)) / span) / h
            out[cube] = np.where(start, fs, fe)
        ret: np.ndarray = out
        return ret


# --------------------------------------------------------------------------- the profile
def _hyperbolic(lam: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C = cosh(sqrt(lam) t) (cos for lam < 0), S = sinh(.) / sqrt(lam), E = (C - 1) / lam:
    the solution of s'' = u + lam s is s = v S + u E, s' = v C + u S; series for small lam t^2."""
    z = lam * t * t
    small = np.abs(z) < 1e-3
    C, S, E = np.empty_like(z), np.empty_like(z), np.empty_like(z)
    zs, ts = z[small], t[small]
    C[small] = 1.0 + zs / 2.0 + zs * zs / 24.0 + zs ** 3 / 720.0
    S[small] = ts * (1.0 + zs / 6.0 + zs * zs / 120.0 + zs ** 3 / 5040.0)
    E[small] = ts * ts * (0.5 + zs / 24.0 + zs * zs / 720.0 + zs ** 3 / 40320.0)
    big = ~small
    lb, tb = lam[big], t[big]
    r = np.sqrt(np.abs(lb))
    pos = lb > 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        Cb = np.where(pos, np.cosh(r * tb), np.cos(r * tb))
        Sb = np.where(pos, np.sinh(r * tb), np.sin(r * tb)) / r
    C[big], S[big], E[big] = Cb, Sb, (Cb - 1.0) / lb
    return C, S, E


class JerkProfile:
    r"""The timing s(t) of the third-order solution, sampled at any t (with sddd).

    Built from the nodal (x_k, u_k) and the interval shapes (:class:`IntervalShapes`): a
    constant jerk on the first and the last interval; on a LINEAR interval s obeys
    s'' = u_j + u'_j (s - s_j), solved in closed form; on a cube-root interval t(s) is the
    integral of ds / sqrt(x(s)) (Gauss-Legendre), inverted by Newton's method.

    Attributes:
        duration_s: t_f, s.   switches: () (a third-order profile has no bang-bang switches).
        s, x, u: the grid and the nodal sd^2, sdd.   t: (N+1,) node times, s.
    """

    switches: tuple[Switch, ...] = ()

    def __init__(self, shapes: IntervalShapes, x: np.ndarray, u: np.ndarray) -> None:
        self.shapes = shapes
        self.s, self.ds = shapes.s, shapes.ds
        N = self.N = self.s.shape[0] - 1
        self.x = np.maximum(np.asarray(x, dtype=float), 0.0)
        self.u = np.asarray(u, dtype=float).copy()
        self.x[0] = self.x[N] = self.u[0] = self.u[N] = 0.0
        self.v = np.sqrt(self.x)
        if not (np.all(self.x[1:N] > 0.0) and self.u[1] > 0.0 and self.u[N - 1] < 0.0):
            raise SolverError(
                "the third-order profile stops inside the path or does not leave rest (sd = 0 "
                "at an inner grid point); the limits barely allow motion: check them"
            )
        self.lam = np.diff(self.u) / self.ds
        dt = np.empty(N)
        (C0, rho0, sr0), (C1, rho1, sr1) = shapes.end_pieces()
        dt[0] = C0 / self.v[1]
        dt[-1] = C1 / self.v[N - 1]
        # the end pieces: a constant jerk over the ramp, then a constant sdd (none when r = 1)
        v0, v1 = math.sqrt(rho0) * self.v[1], math.sqrt(rho1) * self.v[N - 1]
        self._ramp = ((3.0 * sr0 / v0, v0, sr0), (3.0 * sr1 / v1, v1, sr1))
        inner = np.arange(1, N - 1)
        linear = inner[shapes.kind[inner] == LINEAR]
        cube = inner[shapes.kind[inner] != LINEAR]
        dt[linear] = self._linear_times(linear)
        dt[cube] = self._cube_time(cube, np.ones(cube.shape[0]))
        self.dt = dt
        self.t = np.concatenate(([0.0], np.cumsum(dt)))
        self.duration_s = float(self.t[-1])
        self.j_start = self.u[1] / self._ramp[0][0]         # sddd of the ramp from rest
        self.j_end = -self.u[N - 1] / self._ramp[1][0]      # of the ramp to rest (> 0)

    def _x(self, j: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """x = sd^2 at sigma in interval j."""
        psi = self.shapes.psi(j, sigma)
        out: np.ndarray = self.x[j] + 2.0 * self.ds[j] * (self.u[j] * (sigma - psi) + self.u[j + 1] * psi)
        return out

    def _linear_times(self, k: np.ndarray) -> np.ndarray:
        v0, v1, u0, lam, ds = self.v[k], self.v[k + 1], self.u[k], self.lam[k], self.ds[k]
        t = 2.0 * ds / (v0 + v1)
        for _ in range(50):
            C, S, E = _hyperbolic(lam, t)
            step = (v0 * S + u0 * E - ds) / (v0 * C + u0 * S)
            t = t - step
            if np.all(np.abs(step) <= 1e-15 * t):
                break
        out: np.ndarray = t
        return out

    def _cube_time(self, j: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """The time from s_j to sigma on cube-root intervals j: ds_j int_0^sigma x^(-1/2)."""
        sh = self.shapes
        points = sigma[:, None] * sh.gl_sigma[None, :]
        x = self._x(np.broadcast_to(j[:, None], points.shape), points)
        out: np.ndarray = self.ds[j] * sigma * (sh.gl_weight[None, :] / np.sqrt(x)).sum(axis=1)
        return out

    def sample3(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s, sd, sdd, sddd at times t (K,) in s, clipped to [0, t_f]."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration_s)
        N, sh = self.N, self.shapes
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, N - 1)
        tau = t - self.t[k]
        s, sd, sdd, sddd = (np.empty_like(t) for _ in range(4))
        first, last = k == 0, k == N - 1
        linear = (sh.kind[k] == LINEAR) & ~(first | last)
        cube = ~(first | last | linear)
        (tr0, vr0, sr0), (tr1, vr1, sr1) = self._ramp
        j, tf = self.j_start, tau[first]
        ramp, u1 = tf < tr0, self.u[1]
        c = np.maximum(tf - tr0, 0.0)   # after the ramp: a constant sdd u_1
        s[first] = np.where(ramp, j * tf ** 3 / 6, sr0 + vr0 * c + 0.5 * u1 * c * c)
        sd[first] = np.where(ramp, j * tf ** 2 / 2, vr0 + u1 * c)
        sdd[first] = np.where(ramp, j * tf, u1)
        sddd[first] = np.where(ramp, j, 0.0)
        j, r = self.j_end, np.maximum(self.dt[-1] - tau[last], 0.0)
        ramp, uN = r < tr1, self.u[N - 1]
        c = np.maximum(r - tr1, 0.0)    # before the ramp (in reversed time): a constant sdd
        to_end = np.where(ramp, j * r ** 3 / 6, sr1 + vr1 * c - 0.5 * uN * c * c)
        s[last] = self.s[-2] + (self.ds[-1] - to_end)
        sd[last] = np.where(ramp, j * r ** 2 / 2, vr1 - uN * c)
        sdd[last] = np.where(ramp, -j * r, uN)
        sddd[last] = np.where(ramp, j, 0.0)
        km, tm = k[linear], tau[linear]
        C, S, E = _hyperbolic(self.lam[km], tm)
        v0, u0, lam = self.v[km], self.u[km], self.lam[km]
        sigma = v0 * S + u0 * E
        s[linear] = self.s[km] + sigma
        sd[linear] = v0 * C + u0 * S
        sdd[linear] = u0 + lam * sigma
        sddd[linear] = lam * sd[linear]
        if np.any(cube):
            kc, tc = k[cube], tau[cube]
            sig = np.clip(tc / self.dt[kc], 0.0, 1.0)
            for _ in range(60):   # Newton on the time to sigma: d t / d sigma = ds / sqrt(x)
                x = np.maximum(self._x(kc, sig), 1e-300)
                step = (self._cube_time(kc, sig) - tc) * np.sqrt(x) / self.ds[kc]
                sig = np.clip(sig - step, 0.0, 1.0)
                if np.all(np.abs(step) <= 1e-15):
                    break
            x = np.maximum(self._x(kc, sig), 0.0)
            du = self.u[kc + 1] - self.u[kc]
            s[cube] = self.s[kc] + sig * self.ds[kc]
            sd[cube] = np.sqrt(x)
            sdd[cube] = self.u[kc] + du * sh.phi(kc, sig)
            sddd[cube] = sd[cube] * du * sh.dphi(kc, sig) / self.ds[kc]
        np.clip(s, 0.0, self.s[-1], out=s)
        np.maximum(sd, 0.0, out=sd)
        return s, sd, sdd, sddd

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, sd, sdd at times t (K,) in s (the profile contract of every solver)."""
        return self.sample3(t)[:3]

    def state_at(self, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """x = sd^2 and u = sdd at path positions s (K,), through the interval shapes."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.s[-1])
        j = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, self.N - 1)
        sigma = np.clip((s - self.s[j]) / self.ds[j], 0.0, 1.0)
        x = np.maximum(self._x(j, sigma), 0.0)
        u = self.u[j] + (self.u[j + 1] - self.u[j]) * self.shapes.phi(j, sigma)
        return x, u


# --------------------------------------------------------------------------- the duration
@overload
def _durations(shapes: IntervalShapes, x: np.ndarray, u: np.ndarray,
               grad: Literal[False] = False) -> float: ...
@overload
def _durations(shapes: IntervalShapes, x: np.ndarray, u: np.ndarray,
               grad: Literal[True]) -> tuple[float, np.ndarray | None, np.ndarray | None]: ...
def _durations(shapes: IntervalShapes, x: np.ndarray, u: np.ndarray, grad: bool = False
               ) -> float | tuple[float, np.ndarray | None, np.ndarray | None]:
    """t_f of nodal (x, u) (the model above) and, with ``grad``, its gradient (dx, du)."""
    N, ds = x.shape[0] - 1, shapes.ds
    k = np.arange(1, N - 1)
    psi, sig = shapes.gl_psi[k], shapes.gl_sigma[None, :]
    h = ds[k][:, None]
    xg = x[k][:, None] + 2.0 * h * (u[k][:, None] * (sig - psi) + u[k + 1][:, None] * psi)
    w = h * shapes.gl_weight[None, :]
    if not (x[1] > 0.0 and x[N - 1] > 0.0 and np.all(xg > 0.0)):
        return (np.inf, None, None) if grad else np.inf
    f = xg ** -0.5
    (C0, _, _), (C1, _, _) = shapes.end_pieces()
    total = float((w * f).sum()) + C0 / math.sqrt(x[1]) + C1 / math.sqrt(x[N - 1])
    if not grad:
        return total
    g = -0.5 * w * f ** 3
    gx, gu = np.zeros(N + 1), np.zeros(N + 1)
    gx[1] += -0.5 * C0 * x[1] ** -1.5
    gx[N - 1] += -0.5 * C1 * x[N - 1] ** -1.5
    gx[k] += g.sum(axis=1)
    gu[k] += (g * 2.0 * h * (sig - psi)).sum(axis=1)
    gu[k + 1] += (g * 2.0 * h * psi).sum(axis=1)
    return total, gx, gu


# --------------------------------------------------------------------------- the LP
class _Rows:
    """Rows of the LP in the variables z = (x_0..x_N, u_0..u_N): each row has up to four
    nonzeros (``cols`` (R, 4), ``vals`` (R, 4)) and bounds lo <= row <= hi."""

    def __init__(self) -> None:
        self.parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def add(self, cols: Sequence[np.ndarray], vals: Sequence[np.ndarray | float], lo: npt.ArrayLike,
            hi: npt.ArrayLike) -> None:
        lo = np.asarray(lo, dtype=float)
        R = lo.shape[0]
        C, V = np.zeros((R, 4), dtype=np.int64), np.zeros((R, 4))
        for j, (c, v) in enumerate(zip(cols, vals)):
            C[:, j], V[:, j] = c, v
        self.parts.append((C, V, lo, np.broadcast_to(np.asarray(hi, dtype=float), (R,))))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(C (R, 4), V (R, 4), lo (R,), hi (R,)): every row's columns and values."""
        C = np.concatenate([p[0] for p in self.parts])
        V = np.concatenate([p[1] for p in self.parts])
        lo = np.concatenate([p[2] for p in self.parts])
        hi = np.concatenate([p[3] for p in self.parts])
        return C, V, lo, hi


class _ThirdOrderLP:
    """The linearized problem at an iterate, solved with HiGHS (warm started between calls)."""

    def __init__(self, rows: ThirdOrderRowsOnGrid, shapes: IntervalShapes, x_cap: np.ndarray,
                 x_scale: np.ndarray, u_scale: np.ndarray, near_active: float,
                 midpoints: bool = False) -> None:
        import highspy

        self.hs = highspy
        self.rows = rows
        self.shapes = shapes
        self.N = N = rows.s.shape[0] - 1
        self.near_active = near_active
        self.scale = np.concatenate((x_scale, u_scale))
        self.scale[[0, N, N + 1, 2 * N + 1]] = 1.0
        self.lower, self.upper = self._column_bounds(x_cap)
        self.mid = _midpoints(rows, shapes) if midpoints else None
        self.highs = _quiet_highs(highspy)
        self.highs.setOptionValue("presolve", "off")
        # Dantzig pricing: the rows added between warm solves would make HiGHS recompute its
        # dual steepest-edge weights from scratch every time (100 ms on 5000 rows)
        self.highs.setOptionValue("simplex_dual_edge_weight_strategy", 0)
        self._status: tuple[np.ndarray, np.ndarray] | None = None  # col status, row status
        self.lp_solves = 0
        self.simplex_iterations = 0
        self.log: list[tuple[int, int, int]] = []   # per solve: rows used, rows in all, rounds

    # variables
    def X(self, k: _K) -> _K:
        return k

    def U(self, k: _K) -> _K:
        out: _K = self.N + 1 + k
        return out

    def _column_bounds(self, x_cap: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N, _ds, third = self.N, self.rows.ds, self.rows.third
        xl, xu = np.zeros(N + 1), np.asarray(x_cap, dtype=float).copy()
        xu[0] = xu[N] = 0.0
        ul, uu = np.full(N + 1, -np.inf), np.full(N + 1, np.inf)
        ul[0] = uu[0] = ul[N] = uu[N] = 0.0
        # the end ramps' jerk j = |u|^(3/2) / (2 sqrt(1.5 s_r)), s_r the ramp's length: the rows
        # at s = 0 and s = L read A j
        for k, node, sign in ((1, 0, 1.0), (N - 1, N, -1.0)):
            A = third.A[node]
            with np.errstate(divide="ignore"):
                jmax = np.where(A > 0, third.hi / A, np.where(A < 0, third.lo / A, np.inf))
            jm = float(np.min(np.abs(jmax)))
            ramp = self.shapes.end_pieces()[0 if k == 1 else 1][2]   # its length
            bound = (2.0 * math.sqrt(1.5 * ramp) * jm) ** (2.0 / 3.0)
            if sign > 0:
                uu[k] = min(uu[k], bound)
                ul[k] = 0.0
            else:
                ul[k] = max(ul[k], -bound)
                uu[k] = 0.0
        return np.concatenate((xl, ul)), np.concatenate((xu, uu))

    def catalogue(self, xbar: np.ndarray, ubar: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
        """Every row of the LP linearized at ``xbar`` (and ``ubar``, for the midpoints' sd^2):
        (A (R, 2N+2), lo, hi, equalities)."""
        rows, N, ds, sh = self.rows, self.N, self.rows.ds, self.shapes
        out = _Rows()
        j = np.arange(N)   # x_{j+1} = x_j + 2 ds_j ((1 - Phi_j) u_j + Phi_j u_{j+1}), over ds_j
        out.add([self.X(j + 1), self.X(j), self.U(j), self.U(j + 1)],
                [1.0 / ds, -1.0 / ds, -2.0 * (1.0 - sh.Phi), -2.0 * sh.Phi], np.zeros(N), 0.0)
        n_eq = N
        nodes = np.arange(1, N)
        xb = xbar[nodes]
        sq = np.sqrt(xb)
        sec = rows.second
        if sec is not None:
            for i in range(sec.m):
                lo, hi = sec.lo[nodes, i], sec.hi[nodes, i]
                w = 0.5 * (hi - lo)
                e = sec.e[nodes, i]
                shift = sec.c[nodes, i] + 0.5 * e * sq   # the tangent of e sqrt(x) at xbar
                out.add([self.U(nodes), self.X(nodes)],
                        [sec.a[nodes, i] / w, (sec.b[nodes, i] + 0.5 * e / sq) / w],
                        (lo - shift) / w, (hi - shift) / w)
        mid = self.mid
        if mid is not None:   # the second-order and velocity rows at the intervals' midpoints
            j, k0, k1 = mid.j, mid.k0, mid.k1
            ub = np.zeros(N + 1) if ubar is None else ubar
            xm = np.maximum(xbar[j] + k0 * ub[j] + k1 * ub[j + 1], 1e-300)
            sqm = np.sqrt(xm)
            for i in range(mid.a.shape[1]):
                lo, hi = mid.lo[:, i], mid.hi[:, i]
                w = 0.5 * (hi - lo)
                a, e = mid.a[:, i], mid.e[:, i]
                B = mid.b[:, i] + 0.5 * e / sqm
                shift = mid.c[:, i] + 0.5 * e * sqm
                out.add([self.X(j), self.U(j), self.U(j + 1)],
                        [B / w, (a * (1.0 - mid.phi) + B * k0) / w, (a * mid.phi + B * k1) / w],
                        (lo - shift) / w, (hi - shift) / w)
            if mid.cap is not None:
                cap = mid.cap
                out.add([self.X(j), self.U(j), self.U(j + 1)], [1.0 / cap, k0 / cap, k1 / cap],
                        np.full(j.shape[0], -np.inf), 1.0)
        third = rows.third
        for side in (-1, 1):
            j = nodes - 1 if side < 0 else nodes        # the interval on that side of the node
            slope = (sh.dphi1[j] if side < 0 else sh.dphi0[j]) / ds[j]   # du/ds per (u_j+1 - u_j)
            for i in range(third.m):
                A, B = third.A[nodes, i], third.B[nodes, i]
                C, D = third.C[nodes, i], third.D[nodes, i]
                for bound, sign in ((third.hi[i], 1.0), (-third.lo[i], -1.0)):
                    f = sign * sq / bound
                    out.add([self.U(j), self.U(j + 1), self.U(nodes), self.X(nodes)],
                            [-f * A * slope, f * A * slope, f * B, f * C + 0.5 / xb],
                            np.full(nodes.shape[0], -np.inf), 1.5 - f * D)
        C, V, lo, hi = out.arrays()
        # the end nodes are fixed at rest: their columns carry nothing
        fixed = np.isin(C, [self.X(0), self.X(N), self.U(0), self.U(N)])
        V = np.where(fixed, 0.0, V)
        return C, V, lo, hi, n_eq

    def solve(self, xbar: np.ndarray, ref: np.ndarray, cost: np.ndarray) -> np.ndarray:
        """The LP's solution z (physical units) at the linearization ``xbar``, its rows chosen
        near ``ref``, minimizing ``cost`` @ z."""
        import scipy.sparse as sp

        hs = self.hs
        C, V, lo, hi, n_eq = self.catalogue(np.maximum(xbar, 1e-300), ref[self.N + 1:])
        # each row divided by its largest coefficient in the scaled variables
        Vs = V * self.scale[C]
        norm = np.maximum(np.abs(Vs).max(axis=1), 1e-300)
        R, nz = lo.shape[0], 2 * self.N + 2
        rows4 = np.repeat(np.arange(R), 4)
        A = sp.csr_matrix(((V / norm[:, None]).ravel(), (rows4, C.ravel())), shape=(R, nz))
        Asc = sp.csr_matrix(((Vs / norm[:, None]).ravel(), (rows4, C.ravel())), shape=(R, nz))
        for M in (A, Asc):
            M.sum_duplicates()
            M.eliminate_zeros()   # the fixed end columns
        # a row's room, as built (a half-width of 1 for the second-order rows, 1 of the 1.5 a
        # tangent row allows), then in the rows' normalized units
        width = np.where(np.isfinite(hi - lo), hi - lo, 1.0) / norm
        lo, hi = lo / norm, hi / norm
        value = A @ ref
        slack = np.minimum(hi - value, value - lo)
        chosen = slack < self.near_active * width
        chosen[:n_eq] = True
        if self._status is not None and self._status[1].shape[0] == lo.shape[0]:
            chosen |= self._status[1] != 1       # rows active at the last solution
        sel = np.flatnonzero(chosen)
        c = cost * self.scale
        c = c / max(float(np.abs(c).max()), 1e-300)
        h = self.highs
        sub = Asc[sel].tocsc()
        lp = hs.HighsLp()
        lp.num_col_, lp.num_row_ = sub.shape[1], sub.shape[0]
        lp.col_cost_ = c
        lp.col_lower_, lp.col_upper_ = self.lower / self.scale, self.upper / self.scale
        lp.row_lower_, lp.row_upper_ = lo[sel], hi[sel]
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = (
            sub.indptr, sub.indices, sub.data)
        h.passModel(lp)
        if self._status is not None and self._status[1].shape[0] == lo.shape[0]:
            basis = hs.HighsBasis()
            S = hs.HighsBasisStatus
            basis.col_status = [S(int(v)) for v in self._status[0]]
            basis.row_status = [S(int(v)) for v in self._status[1][sel]]
            basis.valid = True
            h.setBasis(basis)
        self._run()
        z = self._solution()
        self.rounds = 0
        for self.rounds in range(1, 201):  # add the rows the solution breaks, solve on (warm)
            v = A @ z
            bad = (v > hi + ROW_TOLERANCE) | (v < lo - ROW_TOLERANCE)
            if not np.any(bad & ~chosen):
                break
            # the broken rows, and those close to breaking at this solution (the next LP would
            # likely break them): fewer rounds
            near = np.minimum(hi - v, v - lo) < self.near_active * width
            broken = np.flatnonzero((bad | near) & ~chosen)
            chosen[broken] = True
            add = Asc[broken]
            h.addRows(broken.shape[0], lo[broken], hi[broken], add.nnz, add.indptr,
                      add.indices, add.data)
            sel = np.concatenate((sel, broken))
            self._run()
            z = self._solution()
        else:
            raise SolverError("the third-order LP keeps breaking rows it left out; please report")
        self.log.append((int(sel.shape[0]), int(lo.shape[0]), self.rounds))
        basis = h.getBasis()
        rows_status = np.ones(lo.shape[0], dtype=np.int8)
        rows_status[sel] = [int(v) for v in basis.row_status]
        self._status = (np.array([int(v) for v in basis.col_status], dtype=np.int8), rows_status)
        return z

    def _run(self) -> None:
        h = self.highs
        h.run()
        self.lp_solves += 1
        self.simplex_iterations += int(h.getInfo().simplex_iteration_count)
        status = h.getModelStatus()
        if status != self.hs.HighsModelStatus.kOptimal:
            raise SolverError(
                f"the third-order LP was not solved: HiGHS reports "
                f"{h.modelStatusToString(status)}; the limits may admit no motion at all"
            )

    def _solution(self) -> np.ndarray:
        out: np.ndarray = np.asarray(self.highs.getSolution().col_value, dtype=float) * self.scale
        return out


@dataclass(frozen=True)
class _Midpoints:
    """The second-order and velocity rows at the midpoints of the inner intervals j, where
    x = x_j + k0 u_j + k1 u_{j+1} and u = (1 - phi) u_j + phi u_{j+1} (the interval shapes at
    sigma = 1/2); the rows' coefficients there are cubic splines of the nodes' (linear across a
    kink's bracket). Enforcing the rows there as well as at the nodes keeps what the motion does
    between nodes within them without a finer grid."""

    j: np.ndarray
    k0: np.ndarray
    k1: np.ndarray
    phi: np.ndarray
    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    c: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    cap: np.ndarray | None


def _midpoints(rows: ThirdOrderRowsOnGrid, shapes: IntervalShapes) -> _Midpoints | None:
    from .phase_plane import piecewise_cubic

    sec = rows.second
    N = rows.s.shape[0] - 1
    if sec is None or N < 4:
        return None
    s, ds = rows.s, rows.ds
    j = np.arange(1, N - 1)
    half = np.full(j.shape[0], 0.5)
    psi, phi = shapes.psi(j, half), shapes.phi(j, half)
    h = float(np.median(ds))
    breaks = tuple(int(k) for k in np.flatnonzero(ds < 1e-6 * h))
    m = sec.a.shape[1]
    parts = [sec.a, sec.b, sec.e, sec.c, sec.lo, sec.hi]
    vel = rows.velocity
    if vel is not None:
        parts += [vel.e, vel.lo, vel.hi]
    spline = piecewise_cubic(s, np.hstack(parts), breaks)
    at = spline(s[j] + 0.5 * ds[j])
    a, b, e, c, lo, hi = (at[:, k * m:(k + 1) * m] for k in range(6))
    cap = None
    if vel is not None:
        mv = vel.e.shape[1]
        ve, vlo, vhi = (at[:, 6 * m + k * mv:6 * m + (k + 1) * mv] for k in range(3))
        with np.errstate(divide="ignore", invalid="ignore"):
            lim = np.where(ve > 0, vhi / ve, np.where(ve < 0, vlo / ve, np.inf))
        cap = np.min(lim, axis=1) ** 2
        cap = np.where(np.isfinite(cap), cap, 1e300)
    k0 = 2.0 * ds[j] * (half - psi)
    k1 = 2.0 * ds[j] * psi
    return _Midpoints(j=j, k0=k0, k1=k1, phi=phi, a=a, b=b, e=e, c=c, lo=lo, hi=hi, cap=cap)


def _quiet_highs(highspy: Any) -> Any:
    """A HiGHS instance with its output off. HiGHS prints its banner on file descriptor 1 when
    it is created (past Python's ``sys.stdout``): fd 1 points at the null device meanwhile, so
    that a command's summary or ``--json -`` on standard output stays clean."""
    import os
    import sys

    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        pass
    try:
        saved = os.dup(1)
    except OSError:            # no fd 1 at all: nothing to keep clean
        saved = None
    null = os.open(os.devnull, os.O_WRONLY) if saved is not None else None
    try:
        if saved is not None:
            assert null is not None  # opened with saved
            os.dup2(null, 1)
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    finally:
        if saved is not None:
            assert null is not None  # opened with saved
            os.dup2(saved, 1)
            os.close(saved)
            os.close(null)
    return h


def _diag(v: np.ndarray) -> Any:
    import scipy.sparse as sp

    return sp.diags(v)


# --------------------------------------------------------------------------- the solver
@dataclass(frozen=True)
class ThirdOrderSolution:
    """The third-order time-optimal timing.

    Attributes:
        duration_s: t_f, s.
        profile: s(t) (:class:`JerkProfile`).
        lower_bound_s: the second-order optimum under the same first- and second-order limits
            (t_f is never below it).
        iterations: linearizations done.   lp_solves: HiGHS runs (rows added count as runs).
        simplex_iterations: in all.   grid_points: nodes of the graded grid.
        history: t_f after each iteration, s.
    """

    duration_s: float
    profile: JerkProfile
    lower_bound_s: float
    iterations: int
    lp_solves: int
    simplex_iterations: int
    grid_points: int
    history: tuple[float, ...] = field(default=())

    @property
    def switches(self) -> tuple[Switch, ...]:
        return ()

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.profile.sample(t)

    def sample3(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.profile.sample3(t)


def _max_violation(lp: _ThirdOrderLP, x: np.ndarray, u: np.ndarray) -> float:
    """The largest violation of the true second-order rows at the nodes and the midpoints (in
    half-widths): the only rows the linearization does not keep exactly (their e sqrt(x)
    term)."""
    sec = lp.rows.second
    if sec is None or not np.any(sec.e):
        return 0.0
    k = np.arange(1, x.shape[0] - 1)
    value = (sec.a[k] * u[k, None] + sec.b[k] * x[k, None] + sec.e[k] * np.sqrt(x[k, None])
             + sec.c[k])
    w = 0.5 * (sec.hi[k] - sec.lo[k])
    worst = float(np.max(np.maximum(value - sec.hi[k], sec.lo[k] - value) / w))
    mid = lp.mid
    if mid is not None:
        j = mid.j
        xm = np.maximum(x[j] + mid.k0 * u[j] + mid.k1 * u[j + 1], 0.0)[:, None]
        um = ((1.0 - mid.phi) * u[j] + mid.phi * u[j + 1])[:, None]
        value = mid.a * um + mid.b * xm + mid.e * np.sqrt(xm) + mid.c
        w = 0.5 * (mid.hi - mid.lo)
        worst = max(worst, float(np.max(np.maximum(value - mid.hi, mid.lo - value) / w)))
    return worst


def _feasible_along(lp: _ThirdOrderLP, z0: np.ndarray, z1: np.ndarray, N: int,
                    alphas: Iterable[float]) -> Iterator[tuple[float, np.ndarray]]:
    """The alphas (in the given order) at which z0 + alpha (z1 - z0) keeps every row."""
    for alpha in alphas:
        z = z0 + alpha * (z1 - z0)
        if _max_violation(lp, z[:N + 1], z[N + 1:]) <= 0.0:
            yield alpha, z


def _third_violation(lp: _ThirdOrderLP, x: np.ndarray, u: np.ndarray) -> float:
    """The largest violation of the true third-order rows at the nodes, on either side (in
    units of their bounds): kept by every LP solution (conservative rows), but not by a time
    scaling, under which a row with D != 0 is not monotone."""
    third, ds, sh = lp.rows.third, lp.rows.ds, lp.shapes
    N = x.shape[0] - 1
    k = np.arange(1, N)
    worst = 0.0
    for side in (-1, 1):
        j = k - 1 if side < 0 else k
        slope = (sh.dphi1[j] if side < 0 else sh.dphi0[j]) / ds[j] * (u[j + 1] - u[j])
        value = np.sqrt(np.maximum(x[k], 0.0))[:, None] * (
            third.A[k] * slope[:, None] + third.B[k] * u[k, None] + third.C[k] * x[k, None]
            + third.D[k])
        over = np.maximum(value / third.hi, value / third.lo) - 1.0
        worst = max(worst, float(np.max(over)))
    return worst


def _scaled_to_feasible(lp: _ThirdOrderLP, z: np.ndarray, N: int) -> np.ndarray:
    """z time-scaled (x, u -> g x, g u, g <= 1) until the second-order rows hold (g = 0, rest,
    always does: the holding torque is inside the bounds, checked before)."""
    def bad(x: np.ndarray, u: np.ndarray) -> bool:   # beyond the LP's own feasibility tolerance
        return _max_violation(lp, x, u) > 0.0 or _third_violation(lp, x, u) > 1e-6

    if not bad(z[:N + 1], z[N + 1:]):
        return z
    lo, hi = 0.0, 1.0
    for _ in range(40):
        g = 0.5 * (lo + hi)
        if not bad(g * z[:N + 1], g * z[N + 1:]):
            lo = g
        else:
            hi = g
    out: np.ndarray = lo * z
    return out


def solve_third_order(rows: ThirdOrderRowsOnGrid, x_upper: np.ndarray, lower_bound_s: float,
                      sdd_scale: float, options: ThirdOrderOptions = ThirdOrderOptions(),
                      end_sdd: tuple[float, float] | None = None) -> ThirdOrderSolution:
    r"""Minimize t_f on the grid under every row (the module docstring's method).

    Args:
        rows: the grid and the rows on it.
        x_upper: (N+1,) an upper bound of sd^2 at the nodes: the second-order optimum's
            (pointwise the largest feasible), capped by the velocity rows.
        lower_bound_s: the second-order optimum's t_f, s.
        sdd_scale: a typical |sdd| of the motion (the second-order optimum's largest), for the
            variables' scales.
        options: iteration limits.
        end_sdd: the |sdd| the second-order optimum leaves rest with and comes to rest with
            (default ``sdd_scale``): the jerk ramps at the ends reach them within
            sdd^3 / (6 j^2).

    Raises:
        ConstraintError: no third-order row.
        SolverError: an LP fails, or the profile cannot leave rest.
    """
    s, ds = rows.s, rows.ds
    N = s.shape[0] - 1
    if rows.third.m == 0:
        raise ConstraintError("no third-order row: use the second-order solver")
    if N < 4:
        raise ConstraintError(
            f"the third-order solver needs a grid of at least 5 nodes; got {N + 1}")
    # near rest a constant path jerk j gives x = (j^2/4) (6 d / j)^(4/3) and u = j^(2/3) (6 d)^(1/3)
    # at the distance d from the end; it reaches sdd_scale within d = sdd_scale^3 / (6 j^2)
    j_start, j_end = _rest_jerk(rows.third)
    h = float(np.median(ds))
    ends = end_sdd if end_sdd is not None else (sdd_scale, sdd_scale)
    # (start, end) pairs: zip over two
    ramps = cast("tuple[float, float]",
                 tuple(max(u, 1e-300) ** 3 / (6.0 * j * j) for u, j in zip(ends, (j_start, j_end))))
    reach = cast("tuple[float, float]", tuple(max(3.0 * r, 1.0001 * h) for r in ramps))
    shapes = IntervalShapes(s, ds, reach, ramps)
    d = np.minimum(s, shapes.to_end)
    j_near = np.where(s <= shapes.to_end, j_start, j_end)
    x_jerk = (j_near ** 2 / 4.0) * (6.0 * d / j_near) ** (4.0 / 3.0)
    u_jerk = j_near ** (2.0 / 3.0) * (6.0 * d) ** (1.0 / 3.0)
    x_cap = np.asarray(x_upper, dtype=float) * (1.0 + 1e-9) + 1e-300
    if rows.velocity is not None:
        v = rows.velocity
        with np.errstate(divide="ignore"):
            cap = np.where(v.e > 0, (v.hi / np.where(v.e > 0, v.e, 1.0)) ** 2,
                           np.where(v.e < 0, (v.lo / np.where(v.e < 0, v.e, 1.0)) ** 2, np.inf))
        x_cap = np.minimum(x_cap, cap.min(axis=1))
    x_scale = np.maximum(np.minimum(x_cap, x_jerk), 1e-300)
    # cruising at sd leaves D sd of a third-order row (a torque rate's c' sd, the holding
    # torque's change): the first linearization must not sit where that alone breaks the row
    third = rows.third
    with np.errstate(divide="ignore"):
        cruise = (np.minimum(third.hi, -third.lo)[None, :] / np.abs(third.D)) ** 2
    x_scale = np.maximum(np.minimum(x_scale, 0.8 * cruise.min(axis=1)), 1e-300)
    u_scale = np.maximum(np.minimum(sdd_scale, u_jerk), 1e-300)
    lp = _ThirdOrderLP(rows, shapes, x_cap, x_scale, u_scale, options.near_active,
                       options.midpoints)

    nodes = coarse_nodes(ds)
    coarse = None
    if nodes.shape[0] < N + 1 and N + 1 - np.count_nonzero(ds < 0.5 * h) > 2 * options.coarse_points:
        try:
            coarse = solve_third_order(rows.subset(nodes), x_upper[nodes], lower_bound_s,
                                       sdd_scale, options, end_sdd)
        except SolverError:   # the fine grid is then started cold
            coarse = None
    if coarse is None:  # start from the scales: the first LP maximizes the speed
        xbar = x_scale.copy()
        ref = np.concatenate((x_scale, np.zeros(N + 1)))
        weights = np.zeros(N + 1)    # t_f's gradient at x_scale (the nodes' share)
        weights[1:N] = np.gradient(s)[1:N] * x_scale[1:N] ** -1.5
        cost = np.concatenate((-weights, np.zeros(N + 1)))
    else:               # start from the coarse grid's solution, interpolated
        xbar, u0 = coarse.profile.state_at(s)
        xbar[[0, N]] = 0.0
        xbar = np.maximum(xbar, 1e-300)
        ref = np.concatenate((xbar, u0))
        _, gx, gu = _durations(shapes, xbar, u0, grad=True)
        if gx is None:
            gx, gu = -np.gradient(s) * x_scale ** -1.5, np.zeros(N + 1)
        assert gu is not None  # _durations gives both or neither
        cost = np.concatenate((gx, gu))
    # from the coarse solution the rows that bind are known well: a tighter choice of the first
    # LP's rows spares the cold simplex most of its work (a sixth of the time on the Panda)
    lp.near_active = options.near_active if coarse is None else 0.2 * options.near_active
    z = lp.solve(xbar, ref, cost)
    lp.near_active = options.near_active
    z = _scaled_to_feasible(lp, z, N)
    t_f = _durations(shapes, z[:N + 1], z[N + 1:])
    if not np.isfinite(t_f):
        raise SolverError(
            "the third-order limits admit no motion that leaves rest on this grid (the first "
            "linearization gave sd = 0 inside the path); check the limits or the grid"
        )
    history = [t_f]
    iterations = 1
    for _ in range(2, options.max_iterations + 1):
        iterations += 1
        _, gx, gu = _durations(shapes, z[:N + 1], z[N + 1:], grad=True)
        assert gx is not None and gu is not None  # z has a finite duration
        z_lp = lp.solve(z[:N + 1], z, np.concatenate((gx, gu)))
        best: tuple[float, np.ndarray | None] = (t_f, None)
        for alpha, z_a in _feasible_along(lp, z, z_lp, N, (1.0, 0.5, 0.25, 0.1, 0.03, 0.01)):
            t_a = _durations(shapes, z_a[:N + 1], z_a[N + 1:])
            if t_a < best[0]:
                best = (t_a, z_a)
            if best[1] is not None and alpha < 1.0:
                break
        if best[1] is None:
            break
        gain = t_f - best[0]
        t_f, z = best[0], best[1]
        history.append(t_f)
        if gain <= options.rtol * t_f:
            break
    profile = JerkProfile(shapes, z[:N + 1], z[N + 1:])
    return ThirdOrderSolution(
        duration_s=profile.duration_s, profile=profile, lower_bound_s=float(lower_bound_s),
        iterations=iterations, lp_solves=lp.lp_solves,
        simplex_iterations=lp.simplex_iterations, grid_points=N + 1, history=tuple(history),
    )


def _rest_jerk(third: ThirdOrderRows) -> tuple[float, float]:
    """The largest sddd that the third-order rows allow at rest at the start and at the end
    (min over the rows of |bound / A|): the scale of the jerk ramps from and to rest."""
    out = []
    for k in (0, -1):
        A = np.abs(third.A[k])
        with np.errstate(divide="ignore"):
            lim = float(np.min(np.minimum(third.hi, -third.lo) / A))
        out.append(lim if np.isfinite(lim) and lim > 0.0 else 1.0)
    return out[0], out[1]
