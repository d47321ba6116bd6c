"""Pinocchio on the reference URDF against the closed forms of docs/theory.md §2 and finite differences."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy

from redundant_toc.errors import RedundantTocError, UrdfError
from redundant_toc.model.robot import RobotModel
from redundant_toc.resources import models_dir

# Table 3.1, used here only as the independent reference the URDF must reproduce
L = (0.50, 0.43, 0.35)
MASS = (30.0, 25.0, 20.0)


def _mass_matrix_terms():
    """docs/theory.md §2, [3.9, 3.11], as M = M0 + c2 P2 + c3 P3 + c23 P23 (constant matrices)."""
    (l1, l2, l3), (m1, m2, m3) = L, MASS
    a1 = m3 * l3**2 / 3
    a2 = a1 + m2 * l2**2 / 3
    a3 = a2 + m1 * l1**2 / 3
    a4 = (m2 + m3) * l1**2
    a5 = (m2 + 2 * m3) * l1 * l2
    a6 = m3 * l1 * l3
    a7 = m3 * l2**2
    a8 = m3 * l2 * l3
    M0 = np.array([[a3 + a4 + a7, a2 + a7, a1], [a2 + a7, a2 + a7, a1], [a1, a1, a1]])
    P2 = np.array([[a5, a5 / 2, 0], [a5 / 2, 0, 0], [0, 0, 0]])
    P3 = np.array([[a8, a8, a8 / 2], [a8, a8, a8 / 2], [a8 / 2, a8 / 2, 0]])
    P23 = np.array([[a6, a6 / 2, a6 / 2], [a6 / 2, 0, 0], [a6 / 2, 0, 0]])
    return M0, P2, P3, P23


def closed_form_mass_matrix(q: np.ndarray) -> np.ndarray:
    M0, P2, P3, P23 = _mass_matrix_terms()
    return M0 + np.cos(q[1]) * P2 + np.cos(q[2]) * P3 + np.cos(q[1] + q[2]) * P23


def closed_form_mass_matrix_derivative(q: np.ndarray) -> np.ndarray:
    """dM[:, :, k] = dM/dq_k of the closed form, differentiated by hand."""
    _, P2, P3, P23 = _mass_matrix_terms()
    s2, s3, s23 = np.sin(q[1]), np.sin(q[2]), np.sin(q[1] + q[2])
    dM = np.zeros((3, 3, 3))
    dM[:, :, 1] = -s2 * P2 - s23 * P23
    dM[:, :, 2] = -s3 * P3 - s23 * P23
    return dM


def christoffel_torques(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    r"""C(q, qd) qd with c_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) (docs/theory.md §2)."""
    dM = closed_form_mass_matrix_derivative(q)
    n = q.shape[0]
    c = np.empty((n, n, n))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                c[i, j, k] = 0.5 * (dM[i, j, k] + dM[i, k, j] - dM[j, k, i])
    return np.einsum("ijk,j,k->i", c, qd, qd)


def test_closed_form_derivative_matches_finite_differences(random_state):
    q, _, _ = random_state
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (closed_form_mass_matrix(q + e) - closed_form_mass_matrix(q - e)) / (2 * h)
        np.testing.assert_allclose(closed_form_mass_matrix_derivative(q)[:, :, k], fd, atol=1e-8)


def closed_form_tip(q: np.ndarray) -> np.ndarray:
    l1, l2, l3 = L
    t1, t12, t123 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
    return np.array(
        [
            l1 * np.cos(t1) + l2 * np.cos(t12) + l3 * np.cos(t123),
            l1 * np.sin(t1) + l2 * np.sin(t12) + l3 * np.sin(t123),
        ]
    )


@pytest.fixture(params=range(8))
def random_state(request, robot):
    rng = np.random.default_rng(request.param)
    q = rng.uniform(robot.joints.lower_rad, robot.joints.upper_rad)
    qd = rng.uniform(-3.0, 3.0, 3)
    qdd = rng.uniform(-10.0, 10.0, 3)
    return q, qd, qdd


def test_mass_matrix_equals_closed_form(robot, random_state):
    q, _, _ = random_state
    np.testing.assert_allclose(robot.mass_matrix(q), closed_form_mass_matrix(q), rtol=0, atol=1e-10)


def test_coriolis_equals_christoffel_form(robot, random_state):
    q, qd, _ = random_state
    # RNEA with qdd = 0 is C(q, qd) qd + g(q); g is zero about vertical axes
    h = robot.rnea(q, qd, np.zeros(3)) - robot.gravity(q)
    np.testing.assert_allclose(h, christoffel_torques(q, qd), rtol=0, atol=1e-10)


def test_rnea_is_mass_matrix_times_qdd_plus_bias(robot, random_state):
    q, qd, qdd = random_state
    tau = robot.rnea(q, qd, qdd)
    bias = robot.rnea(q, qd, np.zeros(3))
    np.testing.assert_allclose(tau, robot.mass_matrix(q) @ qdd + bias, atol=1e-10)
    np.testing.assert_allclose(robot.aba(q, qd, tau), qdd, atol=1e-9)


def test_gravity_is_in_the_model_but_exerts_no_torque(robot, random_state):
    q, _, _ = random_state
    assert robot.model.gravity.linear[2] == pytest.approx(-9.81)
    np.testing.assert_allclose(robot.gravity(q), 0.0, atol=1e-12)


def test_forward_kinematics_equals_closed_form(robot, random_state):
    q, _, _ = random_state
    np.testing.assert_allclose(robot.fk(q), closed_form_tip(q), atol=1e-14)


def test_jacobian_equals_finite_differences(robot, random_state):
    q, _, _ = random_state
    h = 1e-6
    fd = np.column_stack(
        [(robot.fk(q + h * e) - robot.fk(q - h * e)) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(robot.jacobian(q), fd, atol=1e-9)


def test_jacobian_derivative_equals_finite_differences(robot, random_state):
    q, direction, _ = random_state
    _, _, dJ = robot.kinematics(q, direction)
    h = 1e-6
    fd = (robot.jacobian(q + h * direction) - robot.jacobian(q - h * direction)) / (2 * h)
    np.testing.assert_allclose(dJ, fd, atol=1e-8)


def test_urdf_carries_the_reference_data(robot):
    np.testing.assert_allclose(robot.joints.effort_nm, [50.0, 30.0, 10.0])
    np.testing.assert_allclose(np.degrees(robot.joints.upper_rad), [180.0, 120.0, 120.0])
    np.testing.assert_allclose(robot.joints.lower_rad, -robot.joints.upper_rad)
    assert robot.reach_radius() == pytest.approx(sum(L))
    urdf = yourdfpy.URDF.load(str(models_dir() / "three_link_planar.urdf"), load_meshes=False)
    assert urdf.validate()
    for name, (length, mass) in zip(("link1", "link2", "link3"), zip(L, MASS)):
        inertial = urdf.link_map[name].inertial
        assert inertial.mass == pytest.approx(mass)
        assert inertial.origin[0, 3] == pytest.approx(length / 2)
        assert inertial.inertia[2, 2] == pytest.approx(mass * length**2 / 12)


def test_malformed_urdf_is_refused(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(UrdfError, match="does not parse"):
        RobotModel(bad)
    broken_tree = tmp_path / "tree.urdf"
    broken_tree.write_text(
        "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='missing'/><axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' "
        "velocity='1'/></joint></robot>"
    )
    with pytest.raises(RedundantTocError):
        RobotModel(broken_tree)


def test_missing_model_and_frame_are_refused(tmp_path):
    with pytest.raises(UrdfError, match="neither a shipped model"):
        RobotModel("no_such_arm")
    with pytest.raises(UrdfError, match="no frame 'hand'"):
        RobotModel("three_link_planar", tip_frame="hand")
