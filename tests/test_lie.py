"""Tests of mavpin.lie: identities, Pinocchio cross-checks, finite differences, CasADi symbols.

Angles ``θ = ‖r‖`` at the singular and near-singular points {0, 1e−8, 1e−4, 1, π − 1e−6}.
"""
from fractions import Fraction
from math import factorial

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from mavpin import lie
from mavpin.backend import as_numpy
from mavpin.spatial import force_from_pin, force_to_pin, motion_from_pin, motion_to_pin, \
    operator_from_pin, operator_to_pin

THETAS = [0.0, 1e-8, 1e-4, 1.0, np.pi - 1e-6]
ATOL = 1e-12


def rng(seed=0):
    return np.random.default_rng(seed)


def unit(g):
    k = g.normal(size=3)
    return k / np.linalg.norm(k)


def random_T(g):
    return lie.exp6(np.r_[unit(g) * g.uniform(0, 3), g.normal(size=3)])


def coords(theta, g):
    """Exponential coordinates with rotation angle ``theta`` and a random translation part."""
    return np.r_[theta * unit(g), g.normal(size=3)]


def pin_motion(V):
    return pin.Motion(motion_to_pin(V))


# ------------------------------------------------------------------------------ identities

def test_skew_unskew_cross():
    g = rng(1)
    a, b = g.normal(size=(2, 3))
    np.testing.assert_allclose(lie.skew(a) @ b, np.cross(a, b), atol=ATOL)
    np.testing.assert_allclose(lie.unskew(lie.skew(a)), a, atol=ATOL)


def test_adjoint_is_homomorphism_and_inverse():
    g = rng(2)
    T1, T2 = random_T(g), random_T(g)
    np.testing.assert_allclose(lie.adjoint(T1 @ T2), lie.adjoint(T1) @ lie.adjoint(T2), atol=ATOL)
    np.testing.assert_allclose(lie.inverse(T1) @ T1, np.eye(4), atol=ATOL)
    np.testing.assert_allclose(lie.adjoint(lie.inverse(T1)), np.linalg.inv(lie.adjoint(T1)), atol=1e-12)


def test_ad_properties():
    g = rng(3)
    V, W = g.normal(size=(2, 6))
    np.testing.assert_allclose(lie.ad(V) @ V, 0.0, atol=ATOL)
    # [ad_V] W is the matrix commutator [V][W] − [W][V]
    np.testing.assert_allclose(lie.twist_matrix(lie.ad(V) @ W),
                               lie.twist_matrix(V) @ lie.twist_matrix(W)
                               - lie.twist_matrix(W) @ lie.twist_matrix(V), atol=ATOL)
    # thesis eq. 2.2.13: [ad_{V_a}] = [Ad_{T_ab}] [ad_{V_b}] [Ad_{T_ba}]
    T_ab = random_T(g)
    V_a = lie.transform_twist(V, T_ab)
    np.testing.assert_allclose(lie.ad(V_a), lie.adjoint(T_ab) @ lie.ad(V) @ lie.adjoint(lie.inverse(T_ab)),
                               atol=1e-12)
    np.testing.assert_allclose(lie.coadjoint(V), lie.ad(V).T, atol=0)


def test_adjoint_and_ad_match_pinocchio():
    g = rng(4)
    T = random_T(g)
    np.testing.assert_allclose(lie.adjoint(T), operator_from_pin(pin.SE3(T).action), atol=ATOL)
    V = g.normal(size=6)
    np.testing.assert_allclose(lie.ad(V), operator_from_pin(pin_motion(V).action), atol=ATOL)
    # Pinocchio v ×* f = −[ad_v]ᵀ f
    np.testing.assert_allclose(-operator_to_pin(lie.ad(V)).T, pin_motion(V).dualAction, atol=ATOL)


def test_power_invariant_under_frame_change():
    g = rng(5)
    T_ab = random_T(g)
    V_b, F_a = g.normal(size=(2, 6))
    # F_b = [Ad_{T_ab}]ᵀ F_a (eq. 2.2.11 with the roles of a and b exchanged)
    F_b = lie.transform_wrench(F_a, T_ab)
    V_a = lie.transform_twist(V_b, T_ab)
    assert F_a @ V_a == pytest.approx(F_b @ V_b, rel=1e-12)


@pytest.mark.parametrize("theta", THETAS)
def test_exp_log_round_trips(theta):
    g = rng(6)
    S = coords(theta, g)
    T = lie.exp6(S)
    np.testing.assert_allclose(lie.log6(T), S, atol=ATOL)
    np.testing.assert_allclose(lie.exp6(lie.log6(T)), T, atol=ATOL)
    R = lie.exp3(S[0:3])
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=ATOL)
    np.testing.assert_allclose(lie.log3(R), S[0:3], atol=ATOL)


def test_log_at_pi_exactly():
    g = rng(7)
    for _ in range(5):
        k = unit(g)
        R = 2.0 * np.outer(k, k) - np.eye(3)  # rotation by π about k
        r = lie.log3(R)
        assert np.linalg.norm(r) == pytest.approx(np.pi, abs=ATOL)
        np.testing.assert_allclose(lie.exp3(r), R, atol=ATOL)
        T = lie.se3(R, g.normal(size=3))
        np.testing.assert_allclose(lie.exp6(lie.log6(T)), T, atol=ATOL)
    # axis along a coordinate axis (one diagonal entry dominates, the others are equal)
    for R in (np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])):
        np.testing.assert_allclose(lie.exp3(lie.log3(R)), R, atol=ATOL)


@pytest.mark.parametrize("theta", THETAS)
def test_exp6_log6_match_pinocchio(theta):
    g = rng(8)
    S = coords(theta, g)
    T = lie.exp6(S)
    np.testing.assert_allclose(T, pin.exp6(pin_motion(S)).homogeneous, atol=ATOL)
    np.testing.assert_allclose(lie.log6(T), motion_from_pin(pin.log6(pin.SE3(T))), atol=ATOL)
    np.testing.assert_allclose(lie.exp3(S[0:3]), pin.exp3(S[0:3]), atol=ATOL)


def test_P_Q_identities():
    g = rng(10)
    for theta in THETAS + [2.5]:
        r = theta * unit(g)
        R, P, Q = lie.exp3(r), lie.P_matrix(r), lie.Q_matrix(r)
        np.testing.assert_allclose(R.T @ P, Q, atol=ATOL)              # left vs right Jacobian
        np.testing.assert_allclose(lie.P_matrix(-r), Q, atol=ATOL)
        np.testing.assert_allclose(lie.P_inv(r) @ P, np.eye(3), atol=ATOL)
        np.testing.assert_allclose(lie.Q_inv(r) @ Q, np.eye(3), atol=ATOL)
        np.testing.assert_allclose(P, pin.Jexp3(-r), atol=ATOL)         # Jexp3 is the right Jacobian
        np.testing.assert_allclose(Q, pin.Jexp3(r), atol=ATOL)


# ------------------------------------------------------------------------ derivatives

def _fd(f, x, dx, h=1e-6):
    """Central difference (4th order) of f at x along dx."""
    return (-f(x + 2 * h * dx) + 8 * f(x + h * dx) - 8 * f(x - h * dx) + f(x - 2 * h * dx)) / (12 * h)


@pytest.mark.parametrize("theta", THETAS)
def test_exp6_dot_and_body_twist_vs_finite_differences(theta):
    g = rng(11)
    S, S_dot = coords(theta, g), g.normal(size=6)
    T_dot_fd = _fd(lie.exp6, S, S_dot)
    np.testing.assert_allclose(lie.exp6_dot(S, S_dot), T_dot_fd, atol=1e-8)
    V = lie.body_twist_from_exp_coords(S, S_dot)
    np.testing.assert_allclose(lie.twist_matrix(V), lie.inverse(lie.exp6(S)) @ T_dot_fd, atol=1e-8)
    np.testing.assert_allclose(V, lie.dexp(S) @ S_dot, atol=ATOL)
    np.testing.assert_allclose(lie.dexp_inv(S) @ V, S_dot, atol=1e-12)
    r, rd = S[0:3], S_dot[0:3]
    np.testing.assert_allclose(lie.P_dot(r, rd), _fd(lie.P_matrix, r, rd), atol=1e-8)


def test_exp6_dot_along_random_curve():
    """Ṫ(t) along S(t) = S0 + t A + t² B, compared with differences of exp6(S(t))."""
    g = rng(12)
    S0, A, B = coords(1.3, g), g.normal(size=6), 0.3 * g.normal(size=6)
    for t in np.linspace(0.0, 1.0, 5):
        S, S_dot = S0 + t * A + t * t * B, A + 2 * t * B
        h = 1e-5
        curve = lambda tt: lie.exp6(S0 + tt * A + tt * tt * B)
        fd = (-curve(t + 2 * h) + 8 * curve(t + h) - 8 * curve(t - h) + curve(t - 2 * h)) / (12 * h)
        np.testing.assert_allclose(lie.exp6_dot(S, S_dot), fd, atol=1e-8)


def test_thesis_Q_without_last_term_is_wrong():
    """The extracted text's Q (no [r]² term) does not give Ṙ = R[Qṙ]; the restored Q does."""
    g = rng(13)
    r, rd = 1.2 * unit(g), g.normal(size=3)
    R_dot_fd = _fd(lie.exp3, r, rd)
    x = np.linalg.norm(r)
    Q_printed = np.eye(3) - (1 - np.cos(x)) / x ** 2 * lie.skew(r)
    assert np.abs(lie.exp3(r) @ lie.skew(Q_printed @ rd) - R_dot_fd).max() > 1e-2
    np.testing.assert_allclose(lie.exp3(r) @ lie.skew(lie.Q_matrix(r) @ rd), R_dot_fd, atol=1e-9)


def _dexp_series(S, n=60):
    """Independent reference: right Jacobian of SE(3) = Σ_k (−[ad_S])^k / (k+1)!."""
    A, E, term = -lie.ad(S), np.eye(6), np.eye(6)
    for k in range(1, n):
        term = term @ A / (k + 1)
        E = E + term
    return E


@pytest.mark.parametrize("theta", THETAS + [1e-2, 2.0, 3.0])
def test_dexp_matches_series_and_pinocchio(theta):
    g = rng(14)
    S = coords(theta, g)
    J_ref = _dexp_series(S)
    np.testing.assert_allclose(lie.dexp(S), J_ref, atol=ATOL)
    np.testing.assert_allclose(lie.dexp_inv(S) @ J_ref, np.eye(6), atol=ATOL)
    # Pinocchio's Jexp6 / Jlog6 are LOCAL (right) Jacobians, linear-first. Pinocchio 4.1's Jexp6
    # loses accuracy for 1e-4 < θ < 0.3 (up to ~4e-8 at θ = 1e-3, docs/errata-lie.md); there it
    # is compared in the next test instead, and mavpin is held to 1e-12 by the series above.
    if not 1e-4 < theta < 0.3:
        np.testing.assert_allclose(lie.dexp(S), operator_from_pin(pin.Jexp6(pin_motion(S))), atol=ATOL)
    np.testing.assert_allclose(lie.dexp_inv(S), operator_from_pin(pin.Jlog6(pin.SE3(lie.exp6(S)))),
                               atol=ATOL)


@pytest.mark.parametrize("theta", [1e-3, 1e-2])
def test_dexp_accurate_where_pinocchio_Jexp6_is_not(theta):
    """Where Pinocchio 4.1's Jexp6 is inaccurate (docs/errata-lie.md: 5e-11 at θ = 1e-2, 4e-8 at
    1e-3), mavpin's dexp agrees with the series to rounding and is never the less accurate one."""
    g = rng(14)
    err_pin = err_lie = 0.0
    for _ in range(10):
        S = coords(theta, g)
        err_pin = max(err_pin, np.abs(operator_from_pin(pin.Jexp6(pin_motion(S))) - _dexp_series(S)).max())
        err_lie = max(err_lie, np.abs(lie.dexp(S) - _dexp_series(S)).max())
    assert err_lie < 2e-15
    assert err_lie <= err_pin


# ------------------------------------------------------------------------- CasADi symbols

def _casadi_functions():
    S, Sd = ca.SX.sym("S", 6), ca.SX.sym("Sd", 6)
    T = lie.exp6(S)
    out = {
        "exp6": ca.vec(T),
        "log6": lie.log6(T),
        "dexp": ca.vec(lie.dexp(S)),
        "dexp_inv": ca.vec(lie.dexp_inv(S)),
        "twist": lie.body_twist_from_exp_coords(S, Sd),
        "T_dot": ca.vec(lie.exp6_dot(S, Sd)),
        "J_exp6": ca.jacobian(ca.vec(T), S),
        "J_log_exp": ca.jacobian(lie.log6(T), S),
        "J_twist": ca.jacobian(lie.body_twist_from_exp_coords(S, Sd), S),
    }
    return ca.Function("lie", [S, Sd], list(out.values()), ["S", "Sd"], list(out)), list(out)


@pytest.fixture(scope="module")
def lie_casadi():
    return _casadi_functions()


@pytest.mark.parametrize("theta", THETAS)
def test_casadi_matches_numpy(theta, lie_casadi):
    f, names = lie_casadi
    g = rng(15)
    S, Sd = coords(theta, g), g.normal(size=6)
    res = dict(zip(names, (np.array(v) for v in f(S, Sd))))
    for name, v in res.items():
        assert np.isfinite(v).all(), name
    vec = lambda M: M.reshape(-1, order="F")
    np.testing.assert_allclose(res["exp6"].ravel(), vec(lie.exp6(S)), atol=ATOL)
    np.testing.assert_allclose(res["log6"].ravel(), S, atol=ATOL)
    np.testing.assert_allclose(res["dexp"].ravel(), vec(lie.dexp(S)), atol=ATOL)
    np.testing.assert_allclose(res["dexp_inv"].ravel(), vec(lie.dexp_inv(S)), atol=ATOL)
    np.testing.assert_allclose(res["twist"].ravel(), lie.body_twist_from_exp_coords(S, Sd), atol=ATOL)
    np.testing.assert_allclose(res["T_dot"].ravel(), vec(lie.exp6_dot(S, Sd)), atol=ATOL)
    # jacobians: d exp6 / dS along Sd is exp6_dot; log6 ∘ exp6 is the identity
    np.testing.assert_allclose(res["J_exp6"] @ Sd, vec(lie.exp6_dot(S, Sd)), atol=1e-12)
    np.testing.assert_allclose(res["J_log_exp"], np.eye(6), atol=ATOL)
    J_fd = np.column_stack([_fd(lambda s: lie.body_twist_from_exp_coords(s, Sd), S, e)
                            for e in np.eye(6)])
    np.testing.assert_allclose(res["J_twist"], J_fd, atol=1e-8)


def test_casadi_second_derivatives_finite_at_zero():
    S = ca.SX.sym("S", 6)
    H = ca.hessian(ca.sumsqr(lie.exp6(S)) + ca.sumsqr(lie.log6(lie.exp6(S))), S)[0]
    val = np.array(ca.Function("h", [S], [H])(np.zeros(6)))
    assert np.isfinite(val).all()
    # ‖exp6(S)‖_F² = 4 + sᵀPᵀPs with PᵀP = 1 + O(‖r‖²), and ‖log6(exp6(S))‖² = ‖S‖²:
    # the Hessian at 0 is diag(2, 2, 2, 4, 4, 4)
    np.testing.assert_allclose(val, np.diag([2.0, 2, 2, 4, 4, 4]), atol=ATOL)


def test_casadi_near_pi_log3():
    R = ca.SX.sym("R", 3, 3)
    f = ca.Function("log3", [R], [lie.log3(R)])
    g = rng(16)
    for theta in (np.pi - 1e-6, np.pi - 1e-3, 2.5, np.pi):
        r = theta * unit(g)
        Rn = lie.exp3(r)
        out = as_numpy(f(Rn))
        np.testing.assert_allclose(lie.exp3(out), Rn, atol=ATOL)
        np.testing.assert_allclose(out, lie.log3(Rn), atol=ATOL)


# ------------------------------------------------------------------------ inertia and wrench

def test_spatial_inertia_and_transform_match_pinocchio():
    g = rng(17)
    m, c = 1.7, g.normal(size=3)
    L = g.normal(size=(3, 3))
    I_com = L @ L.T + 0.1 * np.eye(3)
    G = lie.spatial_inertia(m, c, I_com)
    I_pin = pin.Inertia(m, c, I_com)
    np.testing.assert_allclose(G, operator_from_pin(I_pin.matrix()), atol=ATOL)
    T_ab = random_T(g)  # {b} in {a}; G is expressed in {b}
    G_a = lie.transform_inertia(G, lie.inverse(T_ab))
    np.testing.assert_allclose(G_a, operator_from_pin(pin.SE3(T_ab).act(I_pin).matrix()), atol=1e-12)
    np.testing.assert_allclose(G_a, operator_from_pin(I_pin.se3Action(pin.SE3(T_ab)).matrix()), atol=1e-12)


def test_transform_inertia_matches_thesis_explicit_formula():
    """§2.2: G_a = [[Rᵀ(I_b − m[p]²)R, −m Rᵀ[p]R], [m Rᵀ[p]R, m·1]] for G_b at the COM, T_ba = (R, p)."""
    g = rng(21)
    m, I_b = 1.3, np.diag([0.2, 0.3, 0.4])
    T_ba = random_T(g)
    R, P = T_ba[0:3, 0:3], lie.skew(T_ba[0:3, 3])
    G_a = np.block([[R.T @ (I_b - m * P @ P) @ R, -m * R.T @ P @ R], [m * R.T @ P @ R, m * np.eye(3)]])
    G_b = lie.spatial_inertia(m, np.zeros(3), I_b)
    np.testing.assert_allclose(lie.transform_inertia(G_b, T_ba), G_a, atol=ATOL)
    # the same body seen from {a}: COM at p_ab-coordinates −Rᵀp, inertia rotated into {a}
    np.testing.assert_allclose(lie.spatial_inertia(m, -R.T @ T_ba[0:3, 3], R.T @ I_b @ R), G_a, atol=ATOL)
    # eq. 2.1.9 is frame-covariant: F_a = [Ad_{T_ba}]ᵀ F_b with V_a = [Ad_{T_ab}] V_b (and V̇ alike)
    V_b, Vd_b = g.normal(size=(2, 6))
    T_ab = lie.inverse(T_ba)
    F_b = lie.rigid_body_wrench(G_b, V_b, Vd_b)
    F_a = lie.rigid_body_wrench(G_a, lie.transform_twist(V_b, T_ab), lie.transform_twist(Vd_b, T_ab))
    np.testing.assert_allclose(F_a, lie.transform_wrench(F_b, T_ba), atol=ATOL)


def test_rigid_body_wrench_matches_pinocchio():
    g = rng(18)
    m, c = 0.9, g.normal(size=3)
    L = g.normal(size=(3, 3))
    I_pin = pin.Inertia(m, c, L @ L.T + 0.1 * np.eye(3))
    G = operator_from_pin(I_pin.matrix())
    V, V_dot = g.normal(size=(2, 6))
    F = lie.rigid_body_wrench(G, V, V_dot)
    # Pinocchio: f = I a + v ×* (I v)
    v, a = pin_motion(V), pin_motion(V_dot)
    f_pin = I_pin * a + v.cross(I_pin * v)
    np.testing.assert_allclose(F, force_from_pin(f_pin), atol=1e-12)
    # and RNEA on a single free-flyer body, gravity off: τ = wrench in LOCAL frame
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(jid, I_pin, pin.SE3.Identity())
    model.gravity.setZero()
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(7), np.ones(7))
    tau = pin.rnea(model, data, q, motion_to_pin(V), motion_to_pin(V_dot))
    np.testing.assert_allclose(F, force_from_pin(tau), atol=1e-12)
    np.testing.assert_allclose(force_to_pin(F), tau, atol=1e-12)


def test_rigid_body_wrench_casadi():
    g = rng(19)
    G = lie.spatial_inertia(1.2, g.normal(size=3), np.diag([0.1, 0.2, 0.3]))
    V, V_dot = g.normal(size=(2, 6))
    Vs, Vds = ca.SX.sym("V", 6), ca.SX.sym("Vd", 6)
    f = ca.Function("F", [Vs, Vds], [lie.rigid_body_wrench(G, Vs, Vds)])
    np.testing.assert_allclose(as_numpy(f(V, V_dot)), lie.rigid_body_wrench(G, V, V_dot), atol=ATOL)
    ms = ca.SX.sym("m")
    Gs = lie.spatial_inertia(ms, ca.DM([0.1, 0.2, 0.3]), np.eye(3))
    np.testing.assert_allclose(as_numpy(ca.Function("G", [ms], [Gs])(2.0)),
                               lie.spatial_inertia(2.0, [0.1, 0.2, 0.3], np.eye(3)), atol=ATOL)


def _exact_sin_cos(x: Fraction, n=40):
    """sin x, cos x in exact rational arithmetic (Taylor series, error < 1e-50 for |x| ≤ 2)."""
    sin = sum(Fraction((-1) ** k, factorial(2 * k + 1)) * x ** (2 * k + 1) for k in range(n))
    cos = sum(Fraction((-1) ** k, factorial(2 * k)) * x ** (2 * k) for k in range(n))
    return sin, cos


def _exact_coefficients(x: Fraction):
    """The closed forms of the coefficient functions, evaluated exactly from sin and cos."""
    s, c = _exact_sin_cos(x)
    s2, c2 = _exact_sin_cos(x / 2)
    return {
        "_a": s / x, "_b": (1 - c) / x ** 2, "_c": (x - s) / x ** 3,
        "_d": (x * s - 2 + 2 * c) / x ** 4, "_e": (3 * s - 2 * x - x * c) / x ** 5,
        "_g": 1 / x ** 2 - c2 / (2 * x * s2),
    }


@pytest.mark.parametrize("x", [Fraction(1, 10 ** 6), Fraction(1, 1000), Fraction(1, 3), Fraction(999, 1000)])
def test_series_branch_accuracy(x):
    """Series branch (x² < 1) to 1e−15 relative against exact rational evaluation."""
    x2 = float(x * x)
    assert x2 < lie._SMALL
    for name, exact in _exact_coefficients(x).items():
        assert getattr(lie, name)(lie.NUMPY, x2) == pytest.approx(float(exact), rel=1e-15, abs=0), name


@pytest.mark.parametrize("x", [Fraction(1001, 1000), Fraction(3, 2), Fraction(2)])
def test_closed_branch_accuracy(x):
    """Closed-form branch just above the switch: cancellation costs at most ~1e−13 relative (E)."""
    x2 = float(x * x)
    for name, exact in _exact_coefficients(x).items():
        rel = 1e-13 if name in ("_d", "_e") else 1e-15
        assert getattr(lie, name)(lie.NUMPY, x2) == pytest.approx(float(exact), rel=rel, abs=0), name


def test_exp6_matches_matrix_exponential_series():
    g = rng(9)
    S = coords(2.0, g)
    X = lie.twist_matrix(S) / 64.0
    E, term = np.eye(4), np.eye(4)
    for k in range(1, 30):
        term = term @ X / k
        E = E + term
    for _ in range(6):
        E = E @ E
    np.testing.assert_allclose(lie.exp6(S), E, atol=1e-12)


def test_mx_symbols():
    S = ca.MX.sym("S", 6)
    f = ca.Function("f", [S], [lie.log6(lie.exp6(S)), ca.jacobian(lie.exp6(S)[0:3, 3], S)])
    x = coords(0.7, rng(20))
    out, J = f(x)
    np.testing.assert_allclose(as_numpy(out), x, atol=ATOL)
    np.testing.assert_allclose(as_numpy(f(np.zeros(6))[1]), np.hstack([np.zeros((3, 3)), np.eye(3)]), atol=ATOL)


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="6-vector"):
        lie.exp6(np.zeros(5))
    with pytest.raises(ValueError, match="4x4"):
        lie.adjoint(np.eye(3))
    with pytest.raises(ValueError, match="3-vector"):
        lie.skew(ca.SX.sym("w", 4))


# ------------------------------------------------------------------------------ Cayley map

@pytest.mark.parametrize("theta", [0.0, 1e-4, 1.0, 2.5, np.pi - 1e-3])
def test_cayley3_is_the_rotation_by_2_atan_half_norm(theta):
    g = rng(11)
    k = unit(g)
    c = 2.0 * np.tan(theta / 2) * k  # Cayley coordinates of the rotation θ about k
    R = lie.cayley3(c)
    np.testing.assert_allclose(R, lie.exp3(theta * k), atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(R) - 1.0) < 1e-12
    np.testing.assert_allclose(lie.cayley3_inv(R), c, rtol=1e-9, atol=1e-12)


def test_cayley3_agrees_with_exp3_to_second_order():
    g = rng(12)
    r = g.normal(size=3)
    errs = [np.abs(lie.cayley3(e * r) - lie.exp3(e * r)).max() for e in (1e-2, 1e-3)]
    assert 500 < errs[0] / errs[1] < 2000  # O(‖g‖³)


def test_dcayley3_inv_vs_finite_differences():
    """``ġ = dcayley3_inv(g, ω)`` with ``ω`` the body angular velocity of ``R₀ cay(g(t))``."""
    g = rng(13)
    for _ in range(5):
        c, cdot = g.normal(size=3), g.normal(size=3)
        e = 1e-6
        Rdot = (lie.cayley3(c + e * cdot) - lie.cayley3(c - e * cdot)) / (2 * e)
        omega = lie.unskew(lie.cayley3(c).T @ Rdot)
        np.testing.assert_allclose(lie.dcayley3_inv(c, omega), cdot, rtol=1e-8, atol=1e-8)


def test_cayley_casadi_matches_numpy():
    g = rng(14)
    c, w = g.normal(size=3), g.normal(size=3)
    R = lie.cayley3(c)
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 3)
    f = ca.Function("f", [x, y], [lie.cayley3(x), lie.cayley3_inv(lie.cayley3(x)), lie.dcayley3_inv(x, y)])
    Rc, cc, dc = f(c, w)
    np.testing.assert_allclose(as_numpy(Rc), R, atol=1e-14)
    np.testing.assert_allclose(as_numpy(cc).ravel(), c, atol=1e-13)
    np.testing.assert_allclose(as_numpy(dc).ravel(), lie.dcayley3_inv(c, w), atol=1e-14)
