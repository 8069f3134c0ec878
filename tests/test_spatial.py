"""Tests of mavpin.spatial: the thesis ↔ Pinocchio ordering boundary."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from mavpin import lie
from mavpin.backend import as_numpy
from mavpin.spatial import (force_from_pin, force_to_pin, inertia_from_pin, inertia_to_pin,
                            motion_from_pin, motion_to_pin, operator_from_pin, operator_to_pin,
                            se3_from_matrix, se3_to_matrix)


def test_motion_and_force_round_trips_and_components():
    g = np.random.default_rng(0)
    V, F = g.normal(size=(2, 6))
    np.testing.assert_array_equal(motion_from_pin(motion_to_pin(V)), V)
    np.testing.assert_array_equal(force_from_pin(force_to_pin(F)), F)
    m = pin.Motion(motion_to_pin(V))
    np.testing.assert_array_equal(m.angular, V[0:3])
    np.testing.assert_array_equal(m.linear, V[3:6])
    f = pin.Force(force_to_pin(F))
    np.testing.assert_array_equal(f.angular, F[0:3])
    np.testing.assert_array_equal(f.linear, F[3:6])
    np.testing.assert_array_equal(motion_from_pin(m), V)
    np.testing.assert_array_equal(force_from_pin(f), F)


def test_power_unchanged_by_conversion():
    g = np.random.default_rng(1)
    for _ in range(5):
        V, F = g.normal(size=(2, 6))
        p_thesis = F @ V
        assert force_to_pin(F) @ motion_to_pin(V) == pytest.approx(p_thesis, rel=1e-14)
        assert pin.Force(force_to_pin(F)).dot(pin.Motion(motion_to_pin(V))) == pytest.approx(p_thesis, rel=1e-14)


def test_casadi_vectors_convert():
    V = ca.SX.sym("V", 6)
    f = ca.Function("f", [V], [motion_to_pin(V), force_from_pin(V)])
    x = np.arange(6.0)
    a, b = f(x)
    np.testing.assert_array_equal(as_numpy(a), [3, 4, 5, 0, 1, 2])
    np.testing.assert_array_equal(as_numpy(b), [3, 4, 5, 0, 1, 2])


def test_operator_conversion_consistent_with_vectors():
    g = np.random.default_rng(2)
    T = lie.exp6(g.normal(size=6))
    V = g.normal(size=6)
    A = lie.adjoint(T)
    np.testing.assert_allclose(operator_to_pin(A) @ motion_to_pin(V), motion_to_pin(A @ V), atol=1e-14)
    np.testing.assert_array_equal(operator_from_pin(operator_to_pin(A)), A)
    np.testing.assert_allclose(operator_to_pin(A), pin.SE3(T).action, atol=1e-14)


def test_inertia_round_trip():
    g = np.random.default_rng(3)
    L = g.normal(size=(3, 3))
    I_pin = pin.Inertia(2.5, g.normal(size=3), L @ L.T + 0.2 * np.eye(3))
    G = inertia_from_pin(I_pin)
    np.testing.assert_allclose(G, lie.spatial_inertia(I_pin.mass, I_pin.lever, I_pin.inertia), atol=1e-13)
    back = inertia_to_pin(G)
    assert back.mass == pytest.approx(I_pin.mass, rel=1e-15)
    np.testing.assert_allclose(back.lever, I_pin.lever, atol=1e-14)
    np.testing.assert_allclose(back.inertia, I_pin.inertia, atol=1e-13)
    # the kinetic energy ½ Vᵀ G V is the same in both orderings
    V = g.normal(size=6)
    assert V @ G @ V == pytest.approx(motion_to_pin(V) @ I_pin.matrix() @ motion_to_pin(V), rel=1e-13)


@pytest.mark.parametrize("bad, message", [
    (np.eye(5), "6x6"),
    (np.diag([1, 1, 1, -1, -1, -1.0]), "mass"),
    (np.diag([1, 1, 1, 1, 2, 1.0]), "linear block"),
])
def test_inertia_to_pin_rejects_bad_input(bad, message):
    with pytest.raises(ValueError, match=message):
        inertia_to_pin(bad)


def test_inertia_to_pin_rejects_non_skew_coupling():
    G = np.eye(6)
    G[0, 3] = G[3, 0] = 0.3
    with pytest.raises(ValueError, match="coupling"):
        inertia_to_pin(G)


def test_se3_round_trip_and_validation():
    g = np.random.default_rng(4)
    T = lie.exp6(g.normal(size=6))
    M = se3_from_matrix(T)
    np.testing.assert_allclose(M.rotation, T[0:3, 0:3], atol=0)
    np.testing.assert_allclose(M.translation, T[0:3, 3], atol=0)
    np.testing.assert_array_equal(se3_to_matrix(M), T)
    with pytest.raises(ValueError, match="rotation"):
        se3_from_matrix(np.diag([1.0, 1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="last row"):
        se3_from_matrix(np.ones((4, 4)))
    with pytest.raises(TypeError):
        se3_to_matrix(T)


def test_vector_shape_errors():
    with pytest.raises(ValueError, match="6-vector"):
        motion_to_pin(np.zeros(5))
    with pytest.raises(ValueError, match="6-vector"):
        force_from_pin(ca.SX.sym("f", 3))
