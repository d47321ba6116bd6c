r"""Switch points on the maximum velocity curve, for multiple switching (docs/theory.md §8.3, [Section 4.7]).

On the MVC the admissible interval shrinks to one value, f = g = alpha(s), so an integral curve
through an MVC point has slope alpha / sd. With m(s) the MVC's slope, let

.. math::
    \Delta(s) = \frac{\alpha(s)}{\dot s_{\max}(s)} - m(s).

Where Delta > 0 a deceleration curve integrated backward (to smaller s) from the MVC stays below
it; where Delta < 0 an acceleration curve integrated forward does. A switch point, where the
optimal profile touches the MVC and the control switches from deceleration to acceleration, is
therefore where Delta changes sign from + to - as s grows (Pfeiffer & Johanni 1987; Slotine & Yang
1989; Shiller & Lu 1992; Pham 2014). Its kind:

- ``tangent``: Delta is continuous there (the profile touches the MVC tangentially);
- ``discontinuity``: the MVC has a kink (its slope jumps, the active constraint pair changes);
- ``singular``: a zero-inertia point, some a_j(s) = 0, where alpha is 0/0 and the MVC dips to the
  speed that row j alone allows. The curves are started just beside it, at the dip's speed.

Where the rows jump (a break interval of the plane: the path's curvature jumps, as where a
circular blend starts or ends), the MVC jumps too; a ``discontinuity`` point sits there at the
lower of the two one-sided limits (Kunz & Stilman 2012's discontinuity switching points): the
deceleration curve is integrated backward from the left end of the interval, the acceleration
curve forward from its right end, bridged at that speed. Points the Delta scan finds within
:data:`JUMP_MARGIN` of a break interval (its central differences straddle the jump) are dropped.

On the velocity-limit curve (VLC) sd_v(s) of first-order rows, the profile can slide where
f <= p = sd_v sd_v' <= g. Where p < f the VLC falls faster than the arm can decelerate; a
``velocity_limit`` switch point is where that ends as s grows (p - f turns from - to +): a
deceleration curve integrated backward from there stays below the VLC, and the profile slides on
from it (Kunz & Stilman 2012; Pham 2014). Torque-MVC points above the VLC are unreachable and
dropped.

Units: s in m, sd in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import compiled as _core
from .compiled import brentq
from .phase_plane import PhasePlane


@dataclass(frozen=True)
class SwitchPoint:
    """A candidate switch point on the MVC.

    Attributes:
        s_m: position of the point, m.
        sd_m_per_s: MVC speed there, m/s.
        kind: "tangent", "discontinuity", "singular" or "velocity_limit".
        s_left_m, s_right_m: where the backward (deceleration) and forward (acceleration) curves
            start; equal to s_m except beside a singular point.
        sd_start_m_per_s: speed at which both curves start (just below the MVC).
    """

    s_m: float
    sd_m_per_s: float
    kind: str
    s_left_m: float
    s_right_m: float
    sd_start_m_per_s: float


#: curves start this fraction below the MVC, so that they do not begin outside the feasible set
START_BELOW_MVC = 1e-7
#: half-width of the gap left around a singular point, as a fraction of the path length
SINGULAR_GAP = 1e-6
#: Delta-scan points closer than this fraction of the path length to a break interval are dropped
JUMP_MARGIN = 1e-6


def mvc_slope_terms(plane: PhasePlane, s: np.ndarray, h: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MVC speed v, its slope m (central differences of width 2h) and alpha at s (K,)."""
    if plane.affine:
        return _core.mvc_terms_many(plane._coef, plane.s_grid, plane.m, plane._a_eps,
                              np.atleast_1d(np.asarray(s, dtype=float)), float(h),
                              plane.length, 1e3)
    v = plane.mvc(s)
    vp = plane.mvc(np.minimum(s + h, plane.length))
    vm = plane.mvc(np.maximum(s - h, 0.0))
    width = np.minimum(s + h, plane.length) - np.maximum(s - h, 0.0)
    slope = (vp - vm) / width
    f, g, _ = plane.limits(s, v * (1.0 - 1e-9))
    alpha = 0.5 * (f + g)
    return v, slope, alpha


def find_switch_points(
    plane: PhasePlane, samples: int = 0, sd_cap: float = 1e3
) -> list[SwitchPoint]:
    """All candidate switch points, in increasing s.

    Args:
        plane: the phase plane.
        samples: points on which Delta is scanned (default: 4x the grid, at least 2000).
        sd_cap: MVC values at this cap (no constraint binds) are ignored.
    """
    length = plane.length
    n = samples or max(2000, 4 * plane.s_grid.shape[0])
    s = np.linspace(0.0, length, n)
    points = _mvc_points(plane, s, sd_cap)
    jumps = _jump_points(plane, sd_cap)
    if jumps:
        margin = JUMP_MARGIN * length
        spans = [(plane.s_grid[k] - margin, plane.s_grid[k + 1] + margin) for k in plane.breaks]
        points = sorted([p for p in points if not any(lo <= p.s_m <= hi for lo, hi in spans)]
                        + jumps, key=lambda p: p.s_m)
    if plane.has_velocity_limits:
        below = [p for p in points if p.sd_m_per_s <= float(plane.vlc(p.s_m)[0])]
        points = sorted(below + _vlc_points(plane, s, sd_cap), key=lambda p: p.s_m)
    return points


def _jump_points(plane: PhasePlane, sd_cap: float) -> list[SwitchPoint]:
    """Switch points where the MVC jumps, one per break interval below the cap."""
    points = []
    for k in getattr(plane, "breaks", ()):
        s_l, s_r = float(plane.s_grid[k]), float(plane.s_grid[k + 1])
        if s_l <= 0.0 or s_r >= plane.length:
            continue
        v = plane.mvc(np.array([s_l, s_r]))
        sd = float(v.min())
        if not 0.0 < sd < 0.999 * sd_cap:
            continue
        points.append(SwitchPoint(0.5 * (s_l + s_r), sd, "discontinuity", s_l, s_r,
                                  sd * (1.0 - START_BELOW_MVC)))
    return points


def _vlc_points(plane: PhasePlane, s: np.ndarray, sd_cap: float) -> list[SwitchPoint]:
    """Switch points on the VLC, where sliding along it turns admissible (p - f from - to +)."""
    def delta(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v, p = plane.vlc_slope(x)
        f, _, _ = plane.limits(x, v * (1.0 - 1e-9))
        return v, p - f

    v, d = delta(s)
    active = (v < plane.mvc(s)) & (v < sd_cap)
    n = s.shape[0]
    points = []
    for k in np.nonzero(active[:-1] & active[1:] & (d[:-1] < 0.0) & (d[1:] >= 0.0))[0]:
        if k + 1 == n - 1:
            continue
        try:
            s_star = brentq(lambda x: float(delta(np.array([x]))[1][0]), s[k], s[k + 1],
                            xtol=1e-13)
        except ValueError:
            s_star = float(s[k + 1])
        # start just past the point, where sliding is admissible
        s_star = min(s_star + 1e-12 * plane.length, float(s[k + 1]))
        v_star = float(plane.vlc(s_star)[0])
        points.append(SwitchPoint(float(s_star), v_star, "velocity_limit", float(s_star),
                                  float(s_star), v_star * (1.0 - START_BELOW_MVC)))
    return points


def _mvc_points(plane: PhasePlane, s: np.ndarray, sd_cap: float) -> list[SwitchPoint]:
    """Switch points on the torque MVC (tangent, discontinuity, singular)."""
    length = plane.length
    n = s.shape[0]
    h = 1e-7 * length
    v, slope, alpha = mvc_slope_terms(plane, s, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = alpha / v - slope
    valid = np.isfinite(delta) & (v < 0.999 * sd_cap) & (v > 0.0)
    points: list[SwitchPoint] = []
    for k in np.nonzero(valid[:-1] & valid[1:] & (delta[:-1] > 0.0) & (delta[1:] <= 0.0))[0]:
        s_lo, s_hi = s[k], s[k + 1]
        if k == 0 or k + 1 == n - 1:
            continue  # the path ends are handled by the curves from rest
        a_ends = plane.coefficients(np.array([s_lo, s_hi]))[0]
        flips = np.nonzero(np.sign(a_ends[0]) != np.sign(a_ends[1]))[0]
        if flips.size:
            j = int(flips[0])
            def a_j(x: float, j: int = j) -> float:  # (a def: mypy types no lambda with defaults)
                a_x: float = plane.coefficients(x)[0][0, j]
                return a_x

            s_star = brentq(a_j, s_lo, s_hi, xtol=1e-14)
            points.append(_singular_point(plane, s_star, length))
            continue

        def delta_at(x: float) -> float:
            vv, mm, aa = mvc_slope_terms(plane, np.array([x]), h)
            return float(aa[0] / vv[0] - mm[0])

        try:
            s_star = brentq(delta_at, s_lo, s_hi, xtol=1e-13)
        except ValueError:
            s_star = 0.5 * (s_lo + s_hi)
        v_star = float(plane.mvc(np.array([s_star]))[0])
        kink = _has_kink(plane, s_star, 1e3 * h)
        points.append(
            SwitchPoint(
                s_m=float(s_star),
                sd_m_per_s=v_star,
                kind="discontinuity" if kink else "tangent",
                s_left_m=float(s_star),
                s_right_m=float(s_star),
                sd_start_m_per_s=v_star * (1.0 - START_BELOW_MVC),
            )
        )
    return points


def _singular_point(plane: PhasePlane, s_star: float, length: float) -> SwitchPoint:
    gap = SINGULAR_GAP * length
    s_l, s_r = max(s_star - gap, 0.0), min(s_star + gap, length)
    v = plane.mvc(np.array([s_l, s_star, s_r]))
    sd0 = float(v.min()) * (1.0 - START_BELOW_MVC)
    return SwitchPoint(float(s_star), float(v[1]), "singular", s_l, s_r, sd0)


def _has_kink(plane: PhasePlane, s_star: float, width: float) -> bool:
    """True where the MVC's one-sided slopes differ by an amount that does not shrink with the
    window (a kink); on a smooth MVC the difference falls in proportion to the window."""

    def jump(w: float) -> tuple[float, float]:
        v = plane.mvc(np.array([s_star - w, s_star, s_star + w]))
        left, right = (v[1] - v[0]) / w, (v[2] - v[1]) / w
        return abs(right - left), abs(left) + abs(right)

    wide, scale = jump(width)
    narrow, _ = jump(0.1 * width)
    kinked: bool = narrow > 0.5 * wide and narrow > 1e-6 * (1.0 + scale)
    return kinked
