"""The backend seam's symmetric positive-definite solve (the stage code of vehicles with joints)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from mavpin.backend import CASADI, NUMPY


def _spd(rng, n):
    M = rng.normal(size=(n, n))
    return M @ M.T + n * np.eye(n)


def test_solve_spd_matches_numpy_on_sx_dm_and_mx():
    rng = np.random.default_rng(11)
    for n, k in ((1, 1), (3, 2), (6, 1), (6, 6), (9, 3)):
        A, B = _spd(rng, n), rng.normal(size=(n, k))
        ref = np.linalg.solve(A, B)
        As, Bs = ca.SX.sym("A", n, n), ca.SX.sym("B", n, k)
        f = ca.Function("f", [As, Bs], [CASADI.solve_spd(As, Bs)])
        np.testing.assert_allclose(np.array(f(A, B)), ref, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(np.array(CASADI.solve_spd(ca.DM(A), B)), ref, rtol=1e-12, atol=1e-13)
        Am = ca.MX.sym("A", n, n)
        g = ca.Function("g", [Am], [CASADI.solve_spd(Am, B)])
        np.testing.assert_allclose(np.array(g(A)), ref, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(NUMPY.solve_spd(A, B), ref, rtol=1e-12, atol=1e-13)


def test_solve_spd_reads_the_lower_triangle_and_is_smaller_than_qr():
    rng = np.random.default_rng(12)
    A, b = _spd(rng, 6), rng.normal(size=6)
    As, bs = ca.SX.sym("A", 6, 6), ca.SX.sym("b", 6)
    low = ca.Function("low", [As, bs], [CASADI.solve_spd(As, bs)])
    upper_garbage = np.tril(A) + np.triu(rng.normal(size=(6, 6)), 1)
    np.testing.assert_allclose(np.array(low(upper_garbage, b)).ravel(), np.linalg.solve(A, b), rtol=1e-12)
    sym = (As + As.T) / 2
    qr = ca.Function("qr", [As, bs], [ca.solve(sym, bs)])
    ldl = ca.Function("ldl", [As, bs], [CASADI.solve_spd(sym, bs)])
    assert ldl.n_instructions() < 0.6 * qr.n_instructions(), (ldl.n_instructions(), qr.n_instructions())
