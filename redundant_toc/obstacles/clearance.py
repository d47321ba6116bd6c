r"""Clearance between the links and the obstacles (docs/theory.md §4.1).

The clearance of link j from obstacle k is the distance from the link *segment* (joint j to joint
j + 1, the last joint to the tip; not only its end points) to the obstacle's centre, minus the
obstacle's radius and the link's capsule radius (0 unless the robot has ``link_radii``): the
distance from the capsule to the circle (a sphere in space), negative inside it. Along a joint path it is
evaluated on a grid of s and each link's minimum is refined by a bounded scalar search.

For the segment a -> b (e = b - a) and centre c, the closest point is p = a + lambda e with
lambda = clip((c - a).e / e.e, 0, 1); d = |p - c| - radius. Its gradient in q is
grad d = n^T ((1 - lambda) J_a + lambda J_b) with n = (p - c)/|p - c| (the d/dlambda term
vanishes: n is normal to e when 0 < lambda < 1, and lambda is constant when clamped), and its
derivative along the path, needed by the null-space resolution's consistent q'', follows by the
product rule (:func:`segment_distance_terms`). grad d is continuous; its derivative jumps where
lambda starts or stops being clamped.

Shapes: n links, K obstacles, m task axes, N samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import CollisionError, fmt_q
from .obstacle import Obstacle

#: grid on which a joint path's clearance is evaluated before refinement
CLEARANCE_SAMPLES = 2001


def obstacle_arrays(obstacles: Sequence[Obstacle]) -> tuple[np.ndarray, np.ndarray]:
    """Centres (K, m) in m and radii (K,) in m."""
    centers = np.array([o.center for o in obstacles], dtype=float)
    radii = np.array([o.radius for o in obstacles], dtype=float)
    return centers, radii


def segment_clearances(P: np.ndarray, centers: np.ndarray, radii: np.ndarray,
                       link_radii: np.ndarray | None = None) -> np.ndarray:
    r"""Clearance of every link capsule from every obstacle circle (sphere), in m.

    Args:
        P: (..., n + 1, m) joint origins and tip, m.
        centers: (K, m) obstacle centres, m.
        radii: (K,) obstacle radii, m.
        link_radii: (n,) capsule radius of each link about its segment, m (None: 0).

    Returns:
        (..., n, K) distances from capsule j to circle k (negative inside).
    """
    a = P[..., :-1, None, :]  # (..., n, 1, m)
    e = (P[..., 1:, :] - P[..., :-1, :])[..., None, :]
    rel = centers - a  # (..., n, K, m)
    ee = np.sum(e * e, axis=-1)
    lam = np.where(ee > 0.0, np.sum(rel * e, axis=-1) / np.where(ee > 0.0, ee, 1.0), 0.0)
    lam = np.clip(lam, 0.0, 1.0)
    gap = a + lam[..., None] * e - centers
    clear = np.linalg.norm(gap, axis=-1) - radii
    return clear if link_radii is None else clear - np.asarray(link_radii)[:, None]


def segment_distance_terms(
    P: np.ndarray,
    Jp: np.ndarray,
    dJp: np.ndarray | None,
    dq: np.ndarray | None,
    center: np.ndarray,
    radius: float,
    link_radii: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    r"""Clearances of the n links from one obstacle, their gradients and path derivatives.

    Args:
        P: (n + 1, m) points, m.   Jp: (n + 1, m, nq) their Jacobians, m/rad.
        dJp: (n + 1, m, nq) the Jacobians' derivative along dq, or None.
        dq: (nq,) q'(s), rad/m (needed with dJp).
        center: (m,) obstacle centre, m.   radius: m.
        link_radii: (n,) capsule radius of each link, m (None: 0); it shifts d only.

    Returns:
        d (n,) in m, grad d (n, nq) in m/rad, d/ds grad d (n, nq) in 1/rad (None without dJp).
    """
    n = P.shape[0] - 1
    nq = Jp.shape[2]
    d = np.empty(n)
    grad = np.empty((n, nq))
    dgrad = None if dJp is None else np.empty((n, nq))
    for j in range(n):
        a, b = P[j], P[j + 1]
        e = b - a
        ee = float(e @ e)
        lam_raw = float((center - a) @ e / ee) if ee > 0.0 else 0.0
        interior = 0.0 < lam_raw < 1.0
        lam = min(max(lam_raw, 0.0), 1.0)
        delta = a + lam * e - center
        dist = float(np.linalg.norm(delta))
        nrm = delta / dist
        J_lam = (1.0 - lam) * Jp[j] + lam * Jp[j + 1]
        d[j] = dist - radius
        grad[j] = nrm @ J_lam
        if dgrad is None:
            continue
        assert dJp is not None  # dgrad is computed with dJp only
        da, db = Jp[j] @ dq, Jp[j + 1] @ dq
        de = db - da
        dlam = 0.0
        if interior:
            dlam = (-(da @ e) + (center - a) @ de - 2.0 * lam_raw * (e @ de)) / ee
        dp = (1.0 - lam) * da + lam * db + dlam * e
        dn = (dp - nrm * (nrm @ dp)) / dist
        dJ_lam = (1.0 - lam) * dJp[j] + lam * dJp[j + 1] + dlam * (Jp[j + 1] - Jp[j])
        dgrad[j] = dn @ J_lam + nrm @ dJ_lam
    if link_radii is not None:
        d = d - np.asarray(link_radii)
    return d, grad, dgrad


@dataclass(frozen=True)
class LinkClearance:
    """The smallest clearance of one link along a motion, and where it occurs.

    Attributes:
        link: link name.
        clearance_m: smallest distance from the link segment to any obstacle circle, m.
        obstacle: 1-based index of the obstacle it is measured to.
        s_m: path parameter where it occurs, m.
        t_s: time where it occurs, s (None until the motion is timed).
        q_rad: joint angles there, rad.
    """

    link: str
    clearance_m: float
    obstacle: int
    s_m: float
    q_rad: tuple[float, ...]
    t_s: float | None = None

    def to_dict(self) -> dict:
        return {
            "link": self.link,
            "clearance_m": self.clearance_m,
            "obstacle": self.obstacle,
            "s_m": self.s_m,
            "t_s": self.t_s,
            "q_rad": list(self.q_rad),
        }


@dataclass(frozen=True)
class ClearanceProfile:
    """Clearance of a joint path from the obstacles.

    Attributes:
        links: per link, its smallest clearance and where.
        s: (N,) grid, m.   clearance: (N, n, K) link-obstacle clearances on the grid, m.
    """

    links: tuple[LinkClearance, ...]
    s: np.ndarray
    clearance: np.ndarray

    @property
    def min_clearance_m(self) -> float:
        """Smallest clearance over links, obstacles and the whole path, m."""
        return min(lc.clearance_m for lc in self.links)

    @property
    def by_link_m(self) -> list[float]:
        """Smallest clearance of each link, m."""
        return [lc.clearance_m for lc in self.links]

    @property
    def worst(self) -> LinkClearance:
        """The link whose clearance is smallest."""
        return min(self.links, key=lambda lc: lc.clearance_m)

    def timed(self, time_at) -> ClearanceProfile:
        """The same profile with t_s filled by ``time_at(s) -> t``."""
        links = tuple(replace(lc, t_s=float(time_at(lc.s_m))) for lc in self.links)
        return replace(self, links=links)


def clearance_on_grid(chain, joint_path, obstacles: Sequence[Obstacle], s: np.ndarray):
    """Joint angles (N, nq) and clearances (N, n, K) of ``joint_path`` on the grid ``s``."""
    centers, radii = obstacle_arrays(obstacles)
    q = np.atleast_2d(joint_path.q(s))
    return q, segment_clearances(chain.points_many(q), centers, radii, chain.radii)


def compute_clearance(
    chain, joint_path, obstacles: Sequence[Obstacle], samples: int = CLEARANCE_SAMPLES
) -> ClearanceProfile:
    """Each link's smallest clearance along ``joint_path``, refined between grid points.

    Args:
        chain: the arm's :class:`~.link_chain.LinkChain`.
        joint_path: q(s).
        obstacles: at least one obstacle.
        samples: grid size before refinement.
    """
    centers, radii = obstacle_arrays(obstacles)
    s = np.linspace(0.0, joint_path.length, samples)
    q, clear = clearance_on_grid(chain, joint_path, obstacles, s)
    links = []
    for j, name in enumerate(chain.link_names):
        per_s = clear[:, j, :].min(axis=1)
        k = int(np.argmin(per_s))
        best_s, best = float(s[k]), float(per_s[k])

        def link_clearance(x, j=j):
            return float(
                segment_clearances(chain.points(joint_path.q(x)), centers, radii,
                                   chain.radii)[j].min()
            )

        lo, hi = s[max(k - 1, 0)], s[min(k + 1, samples - 1)]
        from scipy.optimize import (
            minimize_scalar,  # imported here: only this step needs it
        )
        res = minimize_scalar(link_clearance, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-8})
        if res.fun < best:
            best_s, best = float(res.x), float(res.fun)
        q_at = np.asarray(joint_path.q(best_s))
        obstacle = int(np.argmin(
            segment_clearances(chain.points(q_at), centers, radii, chain.radii)[j])) + 1
        links.append(LinkClearance(name, best, obstacle, best_s, tuple(q_at.tolist())))
    return ClearanceProfile(tuple(links), s, clear)


def check_collision(profile: ClearanceProfile, obstacles: Sequence[Obstacle], method: str,
                    inverse_function: bool = True) -> None:
    """Refuse a joint path whose clearance goes negative (or reaches 0).

    Args:
        inverse_function: whether the inverse-kinematic function can take this arm (one degree
            of redundancy in a position task), so that the advice may name it.

    Raises:
        CollisionError: naming the link, the obstacle, s, q, how deep, and what to change.
    """
    worst = profile.worst
    if worst.clearance_m > 0.0:  # a link touching a point obstacle (0 m) is a collision too
        return
    obs = obstacles[worst.obstacle - 1]
    if not inverse_function:
        advice = {
            "pseudoinverse": "use method=\"null_space\"",
            "null_space": "raise null_space_gain or add \"joint_range\" to the objectives",
            "null_space_spline": "change the null-space spline coefficients",
        }.get(method, "use another resolution")
        parameters = {"null_space": ("null_space_gain", "objectives"),
                      "null_space_spline": ("coefficients",)}.get(method, ("method",))
        raise CollisionError(
            f"the {method} joint path collides: {worst.link} enters obstacle {worst.obstacle} "
            f"({obs.describe()}) by {-worst.clearance_m:.4f} m at s = {worst.s_m:.4f} m, "
            f"q = {fmt_q(np.asarray(worst.q_rad))}; {advice}, or move the obstacle",
            s_m=worst.s_m, q_rad=worst.q_rad, parameters=parameters,
        )
    advice = {
        "pseudoinverse": "use method=\"inverse_function\" (omit weights, powers and beta to have "
        "them found) or \"null_space\"",
        "inverse_function": "omit the obstacles' weights, powers and beta to have them found, "
        "change them, or use method=\"null_space\"",
        "null_space": "raise null_space_gain or use method=\"inverse_function\"",
        "null_space_spline": "change the null-space spline coefficients",
    }.get(method, "use another redundancy resolution")
    parameters = {"null_space": ("null_space_gain", "method"),
                  "null_space_spline": ("coefficients",)}.get(method, ("method",))
    raise CollisionError(
        f"the {method} joint path collides: {worst.link} enters obstacle {worst.obstacle} "
        f"({obs.describe()}) by {-worst.clearance_m:.4f} m at s = {worst.s_m:.4f} m, "
        f"q = {fmt_q(np.asarray(worst.q_rad))}; {advice}, or move the obstacle",
        s_m=worst.s_m, q_rad=worst.q_rad, parameters=parameters,
    )


def time_at(profile, s_m: float) -> float:
    """Time (s) at which a timing profile (``sample(t) -> s, sd, sdd``) reaches s_m."""
    T = float(profile.duration_s)

    def gap(t):
        return float(profile.sample(np.array([t]))[0][0]) - s_m

    if gap(0.0) >= 0.0:
        return 0.0
    if gap(T) <= 0.0:
        return T
    from scipy.optimize import brentq  # imported here: only this step needs it
    return float(brentq(gap, 0.0, T, xtol=1e-10))


def format_clearance(report) -> str:
    """Human lines for a report's clearance (for the CLI summary), or '' without obstacles."""
    if getattr(report, "min_clearance_m", None) is None:
        return ""
    lines = [f"  min clearance     {report.min_clearance_m:.4f} m ({report.resolution_method})"]
    for lc in report.clearance_where:
        t = "" if lc["t_s"] is None else f", t = {lc['t_s']:.4f} s"
        lines.append(
            f"    {lc['link']:14s}  {lc['clearance_m']:.4f} m to obstacle {lc['obstacle']} at "
            f"s = {lc['s_m']:.4f} m{t}"
        )
    return "\n".join(lines)
