"""Task paths: r, v = dr/ds, w = dv/ds against finite differences; arc-length parameterization."""

from __future__ import annotations

import numpy as np
import pytest

from redundant_toc.errors import PathGeometryError
from redundant_toc.paths.task import ArcPath, LinePath

PATHS = {
    "line": lambda: LinePath([1.0, 0.6], [0.6, -0.8], 0.5),
    "arc ccw": lambda: ArcPath([1.0, 0.6], [0.8, 0.45], 2.0),
    "arc cw": lambda: ArcPath([0.4, 0.4], [0.3, 0.1], -1.2),
}


@pytest.mark.parametrize("name", PATHS)
def test_derivatives_equal_finite_differences(name):
    path = PATHS[name]()
    s = np.linspace(0.01, path.length - 0.01, 25)
    h = 1e-6
    np.testing.assert_allclose(path.tangent(s),
                               (path.position(s + h) - path.position(s - h)) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(path.curvature(s),
                               (path.tangent(s + h) - path.tangent(s - h)) / (2 * h), atol=1e-7)


@pytest.mark.parametrize("name", PATHS)
def test_arc_length_parameterization(name):
    path = PATHS[name]()
    s = np.linspace(0.0, path.length, 2001)
    np.testing.assert_allclose(np.linalg.norm(path.tangent(s), axis=1), 1.0, atol=1e-14)
    chord = np.linalg.norm(np.diff(path.position(s), axis=0), axis=1).sum()
    assert chord == pytest.approx(path.length, rel=1e-6)
    np.testing.assert_allclose(path.position(0.0), path.start, atol=1e-15)


def test_arc_geometry():
    arc = ArcPath([1.0, 0.0], [0.0, 0.0], np.pi / 2)
    assert arc.radius == pytest.approx(1.0)
    assert arc.length == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(arc.end, [0.0, 1.0], atol=1e-15)  # counter-clockwise
    np.testing.assert_allclose(arc.curvature(0.3), -arc.position(0.3), atol=1e-15)
    cw = ArcPath([1.0, 0.0], [0.0, 0.0], -np.pi / 2)
    np.testing.assert_allclose(cw.end, [0.0, -1.0], atol=1e-15)


def test_scalar_and_array_shapes():
    line = PATHS["line"]()
    assert line.position(0.1).shape == (2,)
    assert line(np.array([0.1, 0.2]), 2).shape == (2, 2)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: LinePath([0, 0], [1, 1], 0.5), "unit vector"),
        (lambda: LinePath([0, 0], [1, 0], 0.0), "length must be positive"),
        (lambda: LinePath([0, 0], [1, 0, 0], 1.0), "2 finite numbers"),
        (lambda: ArcPath([0, 0], [0, 0], 1.0), "radius"),
        (lambda: ArcPath([1, 0], [0, 0], 0.0), "non-zero"),
        (lambda: LinePath([0, np.nan], [1, 0], 1.0), "finite"),
    ],
)
def test_bad_geometry_is_refused(make, match):
    with pytest.raises(PathGeometryError, match=match):
        make()
