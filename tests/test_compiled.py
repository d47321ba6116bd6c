"""The compiled phase-plane core (numba) against the pure-Python one (scipy's solve_ivp and the
numpy MVC): the same durations, switches, MVC, f, g and velocity-limit curve on every shipped
example."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.dynamics import compute_path_dynamics
from redundant_toc.io.problem import load_problem
from redundant_toc.io.resources import examples_dir
from redundant_toc.pipeline import build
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


@pytest.fixture
def numpy_only(monkeypatch):
    """The pure-numpy MVC, f, g and VLC (as without numba)."""
    monkeypatch.setattr(phase_plane, "_COMPILED", False)


@pytest.mark.parametrize("name", EXAMPLES)
def test_compiled_and_python_durations_agree(planes, name):
    plane = planes[name]
    ours = solve_bobrow(plane, BobrowOptions(integrator="compiled", **TIGHT))
    python = solve_bobrow(plane, BobrowOptions(integrator="dop853", **TIGHT))
    # on a path with clothoid blends the MVC's slope jumps at the blends' kinks, where the two
    # locate their events a little differently: 7e-10 there
    tol = 2e-9 if name.endswith("waypoints_franka") else 1e-10
    assert abs(ours.duration_s - python.duration_s) <= tol * python.duration_s
    assert [sw.kind for sw in ours.switches] == [sw.kind for sw in python.switches]
    for a, b in zip(ours.switches, python.switches):
        assert a.s_m == pytest.approx(b.s_m, abs=1e-8 * plane.length)


@pytest.mark.parametrize("name", EXAMPLES)
def test_compiled_plane_functions_equal_numpy(planes, name, monkeypatch):
    plane = planes[name]
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, plane.length, 2000)
    sd = rng.uniform(0.0, 2.0, 2000)
    compiled = plane.mvc(s), plane.limits(s, sd), plane.vlc_slope(s)
    monkeypatch.setattr(phase_plane, "_COMPILED", False)
    numpy = plane.mvc(s), plane.limits(s, sd), plane.vlc_slope(s)
    assert np.allclose(compiled[0], numpy[0], rtol=1e-12, atol=1e-12)
    for c, n in zip(compiled[1] + compiled[2], numpy[1] + numpy[2]):
        finite = np.isfinite(n)
        assert np.array_equal(finite, np.isfinite(c))
        assert np.allclose(c[finite], n[finite], rtol=1e-9, atol=1e-9)


def test_pure_python_solver_still_solves(planes, numpy_only):
    """Without numba (numpy MVC, scipy curves) the solver gives the same example 1."""
    plane = planes["example1"]
    a = solve_bobrow(plane, BobrowOptions(integrator="dop853"))
    assert a.duration_s == pytest.approx(1.211971, abs=2e-6)
