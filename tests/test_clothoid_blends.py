"""Clothoid corner blends of BlendedWaypointPath (``blend="clothoid"``): positions against a
quadrature of the tangent, derivatives against finite differences, the curvature against its
closed form and continuous across the blends, the blends leaving the segments where the circular
blends of the same radius do, in the plane and in space, for turns from 1e-6 rad to pi - 1e-3 rad;
the circular blend unchanged; kinks and breakpoints.

The references are computed here, not taken from the path: the turning angle from the waypoints
(by atan2 of the cross and dot products), the half length Lc by Gauss-Legendre quadrature of the
cos and sin of the tangent angle (not by Fresnel integrals), the positions by quadrature of v(s).
Tolerances are rounding bounds: of the coordinates (EPS times their size), of s (EPS s), and of
the corner itself, which its rounded waypoints define only to a few EPS rad (:func:`rel_geometry`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pytest
from scipy.integrate import quad_vec

from redundant_toc.errors import PathGeometryError
from redundant_toc.paths.spatial import STRAIGHT_RAD, BlendedWaypointPath, PosePath

EPS = np.finfo(float).eps
#: turning angles of the single-corner cases, rad: near straight, moderate, right, obtuse, near
#: a reversal
ALPHAS = [1e-6, 0.3, math.pi / 2, 2.5, math.pi - 1e-3]


class Case(NamedTuple):
    start: np.ndarray  # (m,) m
    points: np.ndarray  # (K, m) m
    radius: float  # m


def in_plane_frame(rng, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """A random orthonormal pair (e1, e2): in the plane either sense of turn, in space any
    plane."""
    e1 = rng.normal(size=dim)
    e1 /= np.linalg.norm(e1)
    if dim == 2:
        return e1, rng.choice([-1.0, 1.0]) * np.array([-e1[1], e1[0]])
    e2 = rng.normal(size=dim)
    e2 -= (e2 @ e1) * e1
    return e1, e2 / np.linalg.norm(e2)


def corner_case(dim: int, alpha: float, seed: int, scale: str) -> Case:
    """One corner turning by alpha. ``local``: the corner at the origin and the segments 1.5 to 3
    tangent lengths long, so that every length is on the blend's own scale (1e-5 m for the 1e-6
    rad turn) and the finite differences and one-ulp steps in s resolve even that blend.
    ``workspace``: a corner somewhere in a 0.6 m box, segments 0.2 to 0.4 m, radius 0.05 m (less
    where it must fit)."""
    rng = np.random.default_rng(seed)
    e1, e2 = in_plane_frame(rng, dim)
    d_out = math.cos(alpha) * e1 + math.sin(alpha) * e2
    t = math.tan(alpha / 2)
    if scale == "local":
        # consecutive waypoints must be 1e-6 m apart: a 1e-6 rad turn needs a large radius
        radius = 20.0 if alpha < 1e-3 else 1e-4 if alpha > 3.0 else 0.05
        corner = np.zeros(dim)
        L_in, L_out = radius * t * rng.uniform(1.5, 3.0, 2)
    else:
        corner = rng.uniform(-0.6, 0.6, dim)
        L_in, L_out = rng.uniform(0.2, 0.4, 2)
        radius = min(0.05, 0.9 * min(L_in, L_out) / t)
    return Case(corner - L_in * e1, np.array([corner, corner + L_out * d_out]), radius)


def random_case(dim: int, seed: int) -> Case:
    """Five random waypoints after a random start, radius 60 % of the largest that fits."""
    rng = np.random.default_rng(seed)
    while True:
        P = rng.uniform(-0.5, 0.5, (6, dim))
        d = np.diff(P, axis=0)
        L = np.linalg.norm(d, axis=1)
        d /= L[:, None]
        alphas = [turning_angle(a, b) for a, b in zip(d[:-1], d[1:])]
        if min(L) > 0.05 and max(alphas) < math.pi - 1e-2:
            break
    t = [0.0] + [math.tan(a / 2) for a in alphas] + [0.0]
    largest = min(Lk / (t[k] + t[k + 1]) for k, Lk in enumerate(L))
    return Case(P[0], P[1:], min(0.1, 0.6 * largest))


def turning_angle(d_in: np.ndarray, d_out: np.ndarray) -> float:
    """The angle between two unit vectors, rad, by atan2 (accurate near 0 and near pi)."""
    if d_in.shape[0] == 2:
        cross = abs(d_in[0] * d_out[1] - d_in[1] * d_out[0])
    else:
        cross = float(np.linalg.norm(np.cross(d_in, d_out)))
    return math.atan2(cross, float(d_in @ d_out))


class Corner(NamedTuple):
    """The reference geometry of one blended corner."""

    P: np.ndarray  # the corner, m
    d_in: np.ndarray  # unit direction of the segment before it
    d_out: np.ndarray  # unit direction of the segment after it
    alpha: float  # turning angle, rad
    l: float  # tangent length r tan(alpha / 2), m
    Lc: float  # length of each clothoid half, m

    @property
    def kappa_max(self) -> float:
        return self.alpha / self.Lc

    def e2(self) -> np.ndarray:
        """Unit in-plane normal to d_in toward d_out."""
        n = self.d_out - (self.d_out @ self.d_in) * self.d_in
        return n / np.linalg.norm(n)

    def h(self) -> np.ndarray:
        """Unit in-plane normal to d_out toward d_in."""
        n = self.d_in - (self.d_in @ self.d_out) * self.d_out
        return n / np.linalg.norm(n)


def half_length(alpha: float, l: float) -> float:
    """Lc from the tangent length l: a half of unit length ends at (X1, Y1), the integrals over
    [0, 1] of the cos and sin of its tangent angle alpha t^2 / 2 (60-point Gauss-Legendre: exact
    to rounding for these entire integrands, alpha <= pi), and l = Lc (X1 + Y1 tan(alpha / 2))."""
    x, weights = np.polynomial.legendre.leggauss(60)
    t = 0.5 * (x + 1.0)
    X1 = 0.5 * float(weights @ np.cos(alpha * t**2 / 2))
    Y1 = 0.5 * float(weights @ np.sin(alpha * t**2 / 2))
    return l / (X1 + Y1 * math.tan(alpha / 2))


def corners_of(case: Case) -> list[Corner]:
    P = np.vstack((case.start, case.points))
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    d /= L[:, None]
    out = []
    for k in range(1, len(L)):
        alpha = turning_angle(d[k - 1], d[k])
        l = case.radius * math.tan(alpha / 2)
        out.append(Corner(P[k], d[k - 1], d[k], alpha, l, half_length(alpha, l)))
    return out


CASES = {
    **{f"{scale} {dim}-D alpha={alpha:.6g}": corner_case(dim, alpha, 10 * i + dim, scale)
       for scale in ("local", "workspace") for dim in (2, 3) for i, alpha in enumerate(ALPHAS)},
    **{f"random {dim}-D seed={seed}": random_case(dim, seed)
       for dim in (2, 3) for seed in (1, 2, 3)},
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    """(case, clothoid path, reference corners)."""
    c = CASES[request.param]
    return c, BlendedWaypointPath(c.start, c.points, c.radius, blend="clothoid"), corners_of(c)


def scale_of(case: Case) -> float:
    """The size of the coordinates, m: rounding errors of positions are EPS times this."""
    return float(np.abs(np.vstack((case.start, case.points))).max())


def blends(path, corners):
    """Per blend: (s at its start, s at its middle, s at its end, its Corner), the s the path's
    (the reference Lc differs from the path's by the conditioning of alpha: rel_geometry)."""
    bounds = path.blend_bounds
    assert len(bounds) == len(corners)
    return [(lo, 0.5 * (lo + hi), hi, c) for (lo, hi), c in zip(bounds, corners)]


def rel_geometry(corner: Corner) -> float:
    """How well the waypoints define a corner, relative: rounded to EPS, they fix its directions,
    so alpha, to ~EPS rad (by any formula: the path's and the reference's differ by that); l =
    r tan(alpha / 2) and Lc then to EPS / sin(alpha) relative (1e-10 at 1e-6 rad, 1e-13 near a
    reversal). Taken as 2 EPS rad of alpha, with a factor 4 of margin."""
    return 4 * 2 * EPS / math.sin(corner.alpha)


def in_plane_rotation(v: np.ndarray, c: Corner) -> np.ndarray:
    """J v: v (N, m) in the corner's plane turned by +90 degrees, from d_in toward d_out."""
    e1, e2 = c.d_in, c.e2()
    return (v @ e1)[:, None] * e2 - (v @ e2)[:, None] * e1


def interior_points(lo, mid, hi, n=7):
    """n values of s inside each half of a blend, away from its kinks (by 1 / (n + 1) of a
    half, far more than the finite-difference steps)."""
    return np.concatenate((np.linspace(lo, mid, n + 2)[1:-1], np.linspace(mid, hi, n + 2)[1:-1]))


# ----------------------------------------------------------------------- (a) position
def test_positions_are_the_integral_of_the_tangent(case):
    c, path, corners = case
    nodes = {0.0, path.length}
    for lo, mid, hi, _ in blends(path, corners):
        nodes |= {lo, mid, hi, *interior_points(lo, mid, hi, 5)}
    nodes = np.array(sorted(nodes))
    # quadrature between consecutive nodes: each interval is inside one smooth piece
    steps = [quad_vec(path.tangent, a, b, epsabs=1e-16, epsrel=1e-14, norm="max")[0]
             for a, b in zip(nodes[:-1], nodes[1:])]
    reference = c.start + np.vstack((np.zeros(path.dim), np.cumsum(steps, axis=0)))
    # 1e-10 m, and tighter where the case is small: 1e-12 of its coordinates (2e-17 m for the
    # 1e-6 rad local corner, whose coordinates are 2e-5 m)
    np.testing.assert_allclose(path.position(nodes), reference, rtol=0,
                               atol=min(1e-10, 1e-12 * scale_of(c)))


# ----------------------------------------------------------------------- (b) derivatives
def test_tangent_is_unit_and_derivatives_are_finite_differences(case):
    c, path, corners = case
    s_all = np.linspace(0.0, path.length, 20_001)
    np.testing.assert_allclose(np.linalg.norm(path.tangent(s_all), axis=1), 1.0, rtol=0,
                               atol=1e-12)
    for lo, mid, hi, corner in blends(path, corners):
        s = interior_points(lo, mid, hi)
        h = 1e-4 * corner.Lc
        sp, sm = s + h, s - h
        span = (sp - sm)[:, None]  # the step actually taken (s +- h is rounded)
        alpha, Lc = corner.alpha, corner.Lc
        # central differences: truncation h^2 / 6 |f'''| plus rounding ~4 EPS |f| / h, times 10.
        # |r'''| = |w'| <= kappa' + kappa^2 <= (1 + alpha) alpha / Lc^2;
        # |w''| <= 3 kappa kappa' + kappa^3 <= (3 + alpha) alpha^2 / Lc^3
        r_mag = float(np.abs(path.position(s)).max())
        tol_v = 10 * (h**2 / 6 * (1 + alpha) * alpha / Lc**2 + 4 * EPS * r_mag / h)
        tol_w = 10 * (h**2 / 6 * (3 + alpha) * alpha**2 / Lc**3 + 4 * EPS / h)
        np.testing.assert_allclose(path.tangent(s), (path.position(sp) - path.position(sm)) / span,
                                   rtol=0, atol=tol_v)
        np.testing.assert_allclose(path.curvature(s), (path.tangent(sp) - path.tangent(sm)) / span,
                                   rtol=0, atol=tol_w)


# ----------------------------------------------------------------------- (c) curvature
def test_tangent_and_curvature_follow_the_closed_form(case):
    r"""On the first half v = cos(theta) d_in + sin(theta) e2 with theta = alpha sigma^2 / (2 Lc^2);
    on the second v = cos(theta(t)) d_out + sin(theta(t)) h with t from the blend's end; and
    w = kappa J v everywhere, kappa = (alpha / Lc) (1 - |s - s_mid| / Lc): linear in s."""
    c, path, corners = case
    for lo, mid, hi, corner in blends(path, corners):
        alpha, Lc = corner.alpha, corner.Lc
        # s is resolved to EPS s, which is EPS s / Lc of a half: the closed forms below are
        # evaluated at the rounded s, so allow that (it matters for the 1e-6 rad workspace
        # blend); and the reference alpha and Lc are as uncertain as the corner is defined
        tol = 1e-12 + 8 * EPS * hi / Lc + rel_geometry(corner)
        first = np.linspace(lo, mid, 41)
        sigma = first - lo
        theta = alpha * sigma**2 / (2 * Lc**2)
        v = np.cos(theta)[:, None] * corner.d_in + np.sin(theta)[:, None] * corner.e2()
        np.testing.assert_allclose(path.tangent(first), v, rtol=0, atol=tol)
        second = np.linspace(mid, hi, 41)[1:]
        t = 2 * Lc - (second - lo)
        theta = alpha * t**2 / (2 * Lc**2)
        v = np.cos(theta)[:, None] * corner.d_out + np.sin(theta)[:, None] * corner.h()
        np.testing.assert_allclose(path.tangent(second), v, rtol=0, atol=tol)
        s = np.concatenate((first, second))
        kappa = corner.kappa_max * (1 - np.abs(s - lo - Lc) / Lc)
        w = kappa[:, None] * in_plane_rotation(path.tangent(s), corner)
        np.testing.assert_allclose(path.curvature(s), w, rtol=0, atol=tol * corner.kappa_max)
        # the peak curvature, alpha / Lc, and its value against 1/r (between 1.38 and 2 / r)
        np.testing.assert_allclose(np.linalg.norm(path.curvature(mid)), corner.kappa_max,
                                   rtol=tol)
        assert 1.37 / c.radius < corner.kappa_max <= 2.0 / c.radius * (1 + 1e-12)


def test_curvature_is_continuous_across_every_blend(case):
    """Left and right limits of w agree at each blend's start, middle and end: within 1e-9 of
    the peak curvature beyond what w can change over the step between them (|dw/ds| <=
    kappa' + kappa^2; the step is one ulp of s where 1e-10 Lc is less); w is 0 at the ends."""
    c, path, corners = case
    for lo, mid, hi, corner in blends(path, corners):
        alpha, Lc = corner.alpha, corner.Lc
        slope = (1 + alpha) * alpha / Lc**2
        for k in (lo, mid, hi):
            left = min(k - 1e-10 * Lc, np.nextafter(k, -np.inf))
            right = max(k + 1e-10 * Lc, np.nextafter(k, np.inf))
            jump = np.abs(path.curvature(right) - path.curvature(left)).max()
            assert jump <= 1e-9 * corner.kappa_max + slope * (right - left) * (1 + 1e-6)
            np.testing.assert_allclose(path.tangent(right), path.tangent(left), rtol=0,
                                       atol=1e-12 + (alpha / Lc) * (right - left))
        for k in (lo, hi):
            np.testing.assert_array_equal(path.curvature(k), 0.0)
            for x in (min(k - 1e-10 * Lc, np.nextafter(k, -np.inf)),
                      max(k + 1e-10 * Lc, np.nextafter(k, np.inf))):
                assert np.linalg.norm(path.curvature(x)) <= (
                    1e-9 * corner.kappa_max + corner.kappa_max / Lc * abs(x - k) * (1 + 1e-6))


def test_the_second_half_mirrors_the_first_about_the_bisector(case):
    c, path, corners = case
    for lo, mid, hi, corner in blends(path, corners):
        n = corner.d_in + corner.d_out  # |d_in + d_out| = 2 cos(alpha / 2): n is known to
        n /= np.linalg.norm(n)  # EPS / cos(alpha / 2) rad (2e-13 rad near a reversal)
        dn = 2 * EPS / math.cos(corner.alpha / 2)
        u = np.linspace(0.0, 0.5 * (hi - lo), 11)
        before = path.position(mid - u) - corner.P
        after = path.position(mid + u) - corner.P
        mirrored = before - 2 * (before @ n)[:, None] * n
        # rounding of the coordinates and of s (along v, unit), and the reflection's error
        tol = 16 * EPS * scale_of(c) + 4 * EPS * hi + 4 * dn * np.abs(before).max()
        np.testing.assert_allclose(after, mirrored, rtol=0, atol=tol)
        # the middle tangent is along n (each half turns by alpha / 2)
        np.testing.assert_allclose(path.tangent(mid), n, rtol=0,
                                   atol=1e-12 + 8 * EPS * hi / corner.Lc + 4 * dn)


# ----------------------------------------------------------------------- (d) ends and length
def test_the_path_runs_from_start_to_the_last_waypoint(case):
    c, path, corners = case
    np.testing.assert_array_equal(path.position(0.0), c.start)
    np.testing.assert_allclose(path.end, c.points[-1], rtol=0, atol=4 * EPS * scale_of(c))
    segments = np.linalg.norm(np.diff(np.vstack((c.start, c.points)), axis=0), axis=1).sum()
    expected = segments - sum(2 * k.l - 2 * k.Lc for k in corners)
    assert path.length == pytest.approx(
        expected, rel=1e-13, abs=sum(4 * (k.l + k.Lc) * rel_geometry(k) for k in corners))
    for lo, _mid, hi, corner in blends(path, corners):
        assert hi - lo == pytest.approx(2 * corner.Lc, rel=1e-13 + rel_geometry(corner),
                                        abs=4 * EPS * hi)


# ----------------------------------------------------------------------- (e) same footprint
def test_the_blends_leave_the_segments_where_the_circular_blends_do(case):
    c, path, corners = case
    circular = BlendedWaypointPath(c.start, c.points, c.radius)
    assert len(circular.blend_bounds) == len(path.blend_bounds)
    for (lo, hi), (clo, chi), corner in zip(path.blend_bounds, circular.blend_bounds, corners):
        a, b = corner.P - corner.l * corner.d_in, corner.P + corner.l * corner.d_out
        # against the tangent points of the reference corner: rounding of the coordinates, and
        # l as well defined as alpha is (rel_geometry)
        tol = 8 * EPS * scale_of(c) + corner.l * rel_geometry(corner)
        np.testing.assert_allclose(path.position(lo), a, rtol=0, atol=tol)
        np.testing.assert_allclose(path.position(hi), b, rtol=0, atol=tol)
        # against the circular blend: it takes alpha from acos(d_in . d_out), which is off by
        # up to ~EPS / sin(alpha) rad (1e-10 rad at 1e-6 rad, a relative 1e-4), moving its l by
        # r / (2 cos^2(alpha / 2)) times that
        acos_dl = c.radius / (2 * math.cos(corner.alpha / 2) ** 2) * 2 * EPS / math.sin(
            corner.alpha)
        np.testing.assert_allclose(circular.position(clo), path.position(lo), rtol=0,
                                   atol=tol + 2 * acos_dl)
        np.testing.assert_allclose(circular.position(chi), path.position(hi), rtol=0,
                                   atol=tol + 2 * acos_dl)
    for (_, l_clo), (a_cir, l_cir) in zip(path.corners, circular.corners):
        assert l_clo == pytest.approx(l_cir, rel=1e-12 + 4 * EPS / math.sin(a_cir) ** 2)


def test_a_clothoid_blend_fits_where_the_circular_one_does():
    """Same footprint, same check: the same refusal word for word, and the offered radius fits."""
    start, points = [0.0, 0.0, 0.0], [[0.3, 0.0, 0.0], [0.3, 0.2, 0.0], [0.0, 0.25, 0.1]]
    messages = []
    for blend in ("circular", "clothoid"):
        with pytest.raises(PathGeometryError, match="do not fit on the segment") as info:
            BlendedWaypointPath(start, points, 0.5, blend=blend)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    largest = float(messages[1].split("blend_radius <= ")[1].split(" m")[0])
    path = BlendedWaypointPath(start, points, largest, blend="clothoid")
    assert len(path.blend_bounds) == 2


# ----------------------------------------------------------------------- (g) the circular blend
@pytest.mark.parametrize("name", ["workspace 3-D alpha=1.5708", "random 3-D seed=1",
                                  "random 2-D seed=2"])
def test_the_circular_blend_is_the_default_and_unchanged(name):
    c = CASES[name]
    default = BlendedWaypointPath(c.start, c.points, c.radius)
    circular = BlendedWaypointPath(c.start, c.points, c.radius, blend="circular")
    s = np.linspace(0.0, default.length, 5001)
    for method in ("position", "tangent", "curvature"):
        assert np.array_equal(getattr(default, method)(s), getattr(circular, method)(s))
    assert default.blend == circular.blend == "circular"
    assert default.corners == circular.corners and default.length == circular.length
    assert default.blend_bounds == circular.blend_bounds
    assert default.breakpoints == circular.breakpoints and circular.kinks == ()
    assert "clothoid" not in circular.describe() and "blend(s) of radius" in circular.describe()
    # and it is still the circle: |w| = 1 / r on every blend
    for lo, hi in circular.blend_bounds:
        np.testing.assert_allclose(
            np.linalg.norm(circular.curvature(np.linspace(lo, hi, 9)[1:-1]), axis=1), 1 / c.radius)


@pytest.mark.parametrize("blend", ["x", "Clothoid", "", None])
def test_an_unknown_blend_is_refused(blend):
    with pytest.raises(PathGeometryError,
                       match=f'blend must be "circular" or "clothoid"; got {blend!r}'):
        BlendedWaypointPath([0.0, 0.0], [[0.1, 0.0], [0.1, 0.1]], 0.02, blend=blend)


# ----------------------------------------------------------------------- (h) kinks, breakpoints
def test_kinks_and_breakpoints(case):
    c, path, corners = case
    assert path.blend == "clothoid" and path.breakpoints == ()
    expected = sorted(x for lo, mid, hi, _ in blends(path, corners) for x in (lo, mid, hi))
    assert len(path.kinks) == len(expected) == 3 * len(corners)
    np.testing.assert_allclose(path.kinks, expected, rtol=0, atol=4 * EPS * path.length)
    assert list(path.kinks) == sorted(path.kinks) and all(isinstance(x, float) for x in path.kinks)
    assert all(0.0 < x < path.length for x in path.kinks)
    assert f"{len(corners)} clothoid blend(s) sized like radius {c.radius:.4g} m" in path.describe()
    circular = BlendedWaypointPath(c.start, c.points, c.radius)
    assert circular.kinks == ()
    assert circular.breakpoints == tuple(x for b in circular.blend_bounds for x in b)


def test_the_pose_path_passes_the_kinks_on():
    c = CASES["random 3-D seed=3"]
    path = BlendedWaypointPath(c.start, c.points, c.radius, blend="clothoid")
    pose = PosePath(path, np.eye(3), [0.0, 0.0, 0.5])
    assert pose.kinks == path.kinks and pose.breakpoints == ()


@pytest.mark.parametrize("dim", [2, 3])
def test_a_straight_continuation_gets_no_clothoid(dim):
    rng = np.random.default_rng(dim)
    alpha = 0.5 * STRAIGHT_RAD  # below the threshold: no blend, as for the circular blend
    e1, e2 = in_plane_frame(rng, dim)
    points = [0.2 * e1, 0.2 * e1 + 0.3 * (math.cos(alpha) * e1 + math.sin(alpha) * e2)]
    path = BlendedWaypointPath(np.zeros(dim), points, 0.05, blend="clothoid")
    assert path.blend_bounds == [] and path.kinks == () and path.breakpoints == ()
    assert path.length == pytest.approx(0.5, rel=1e-15)
    assert "blend" not in path.describe()
    single = BlendedWaypointPath(np.zeros(dim), [0.1 * e1], blend="clothoid")
    assert single.kinks == () and single.length == pytest.approx(0.1)
