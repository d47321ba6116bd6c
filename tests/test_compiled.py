"""The compiled phase-plane core (the extension module built at install) against independent
references on every shipped example: the curves integrated with the right-hand side and the
events evaluated in Python from the rows (numpy; the same durations and switches), the rows
evaluated by numpy (f, g), a scan and bisection of the margin (the MVC's
closed form), the velocity rows' bounds and their finite differences (the VLC and its slope)."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.pipeline import build
from redundant_toc.resources import examples_dir
from redundant_toc.timing import phase_plane
from redundant_toc.timing.bobrow import solve_bobrow
from redundant_toc.timing.phase_plane import PhasePlane
from redundant_toc.timing.result import BobrowOptions

EXAMPLES = sorted(p.stem for p in examples_dir().glob("*.toml"))
#: both integrations converged well below the agreement asked for (1e-10 relative)
TIGHT = dict(rtol=1e-12, atol=1e-14)


@pytest.fixture(scope="module")
def planes():
    out = {}
    for name in EXAMPLES:
        parts = build(load_problem(name))
        grid = np.linspace(0.0, parts.joint_path.length, 300)
        dyn = compute_path_dynamics(parts.robot, parts.joint_path, grid)
        out[name] = PhasePlane.from_constraints(parts.constraints, dyn)
    return out


@pytest.mark.parametrize("name", EXAMPLES)
def test_compiled_and_python_durations_agree(planes, name):
    plane = planes[name]
    ours = solve_bobrow(plane, BobrowOptions(integrator="compiled", **TIGHT))
    python = solve_bobrow(plane, BobrowOptions(integrator="dop853", **TIGHT))
    # two implementations of DOP853 at rtol 1e-12 (compiled; numpy's operations in Python) that
    # locate their events to 4 eps on slightly different dense outputs: 1.5e-10 on example 3;
    # on a path with clothoid blends the MVC's slope jumps at the blends' kinks: 7e-10 there
    tol = 2e-9 if name.endswith("waypoints_franka") else 3e-10
    assert abs(ours.duration_s - python.duration_s) <= tol * python.duration_s
    assert [sw.kind for sw in ours.switches] == [sw.kind for sw in python.switches]
    for a, b in zip(ours.switches, python.switches):
        assert a.s_m == pytest.approx(b.s_m, abs=1e-8 * plane.length)


@pytest.mark.parametrize("name", EXAMPLES)
def test_compiled_limits_are_the_rows_evaluated_by_numpy(planes, name):
    plane = planes[name]
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, plane.length, 2000)
    sd = rng.uniform(0.0, 2.0, 2000)
    f, g, z = plane.limits(s, sd)
    low, up, slack = plane.row_ends(s, sd)  # numpy, from the spline's own evaluation
    for ours, ref in ((f, low.max(axis=1)), (g, up.min(axis=1)), (z, slack.min(axis=1))):
        finite = np.isfinite(ref)
        assert np.array_equal(finite, np.isfinite(ours))
        assert np.allclose(ours[finite], ref[finite], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("name", EXAMPLES)
def test_compiled_mvc_is_where_the_margin_turns_negative(planes, name):
    """The closed form against a scan and bisection of the margin g - f (numpy)."""
    plane = planes[name]
    s = np.random.default_rng(3).uniform(0.0, plane.length, 300)
    ours = plane.mvc(s)
    scanned = plane._mvc_numeric(s, 1e3)
    assert np.allclose(ours, scanned, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", [n for n in EXAMPLES if "velocity" in n or "franka" in n
                                  or "moveit" in n])
def test_compiled_vlc_is_the_tightest_velocity_row(planes, name):
    plane = planes[name]
    assert plane.has_velocity_limits
    s = np.random.default_rng(5).uniform(1e-3, plane.length - 1e-3, 500)
    v, p = plane.vlc_slope(s)
    rows = plane._vspline(s)
    m = plane.mv
    e, lo, hi = rows[:, :m], rows[:, m:2 * m], rows[:, 2 * m:]
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(e > 0, hi / e, np.where(e < 0, lo / e, np.inf)).min(axis=1)
    assert np.allclose(v, np.minimum(bound, phase_plane.VLC_CAP), rtol=1e-12)
    h = 1e-6 * plane.length  # p = sd_v sd_v', by central differences away from the kinks
    dv = (plane.vlc(s + h) - plane.vlc(s - h)) / (2.0 * h)
    smooth = np.abs(plane.vlc(s + h) - 2.0 * v + plane.vlc(s - h)) < 1e-6 * np.maximum(v, 1.0)
    assert smooth.mean() > 0.9
    assert np.allclose(p[smooth], (v * dv)[smooth], rtol=1e-4, atol=1e-6 * np.abs(p).max())
