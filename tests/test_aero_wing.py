"""Wing aerodynamics (thesis §3.2.1; Beard & McLain ch. 4 model): literature cases, conventions,
smoothness at zero airspeed and across ±180°, numpy = CasADi."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from mavpin import lie
from mavpin.aero import (air_data, analytic_aero, analytic_coefficients, default_lift_slope,
                         wind_to_wing_rotation, wing_coefficients, wing_wrench)
from mavpin.aero.coefficients import prestall_weight
from mavpin.aero.hooks import frame_motion, wrench_to_body
from mavpin.description.types import Wing

RHO = 1.225
AREA, CHORD, SPAN = 0.12, 0.2, 0.6  # AR 3


def make_wing(placement=None, **params) -> Wing:
    return Wing("w", "wing_link", 1, np.eye(4) if placement is None else placement, AREA, CHORD,
                SPAN, analytic_aero(SPAN**2 / AREA, **params), 0)


def twist(v, omega=(0.0, 0.0, 0.0)):
    return np.concatenate([omega, v])


def qbar(V):
    return 0.5 * RHO * AREA * V * V


ALL_TERMS = dict(CL0=0.1, CL_q=3.0, CD0=0.03, CD_q=0.2, Cm0=-0.02, Cm_alpha=-0.4, Cm_q=-5.0,
                 CY_beta=-0.6, CY_p=0.1, CY_r=0.3, Cl_beta=-0.1, Cl_p=-0.5, Cl_r=0.2,
                 Cn_beta=0.15, Cn_p=-0.05, Cn_r=-0.2)


def test_flat_plate_at_90_degrees_gives_pure_drag():
    wing = make_wing(CD0=0.02, CD_plate=1.98)
    V = 7.0
    F = wing_wrench(wing, twist([0.0, 0.0, -V]), air_density=RHO)  # air from below: α = +90°
    assert air_data(twist([0.0, 0.0, -V]))["alpha"] == pytest.approx(math.pi / 2, abs=1e-15)
    # drag along −v_a = +z_w, magnitude ½ρaV²(C_D0 + C_D,plate); no lift, side force or moment
    np.testing.assert_allclose(F, [0, 0, 0, 0, 0, qbar(V) * (0.02 + 1.98)], rtol=1e-13,
                               atol=1e-15 * qbar(V))  # cos(π/2) = 6e−17 in floating point
    CL, CD, *_ = analytic_coefficients(wing.aero, wing.aspect_ratio, math.pi / 2, 0.0, 0, 0, 0)
    assert abs(CL) < 1e-15 and CD == pytest.approx(2.0, rel=1e-14)


def test_symmetric_wing_at_zero_angles_has_no_lift_no_side_force():
    terms = {k: v for k, v in ALL_TERMS.items() if k not in ("CL0", "Cm0")}
    wing = make_wing(**terms)
    V = 12.0
    F = wing_wrench(wing, twist([V, 0.0, 0.0]), air_density=RHO)
    CD = 0.03 + 0.0  # no induced drag at C_L = 0
    np.testing.assert_allclose(F, [0, 0, 0, -qbar(V) * CD, 0, 0], rtol=1e-13, atol=1e-16)
    # a cambered wing (C_L0 ≠ 0) does lift at α = 0: the test above can fail
    F_c = wing_wrench(make_wing(CL0=0.2), twist([V, 0.0, 0.0]), air_density=RHO)
    assert F_c[5] > 0.19 * qbar(V)


def test_small_alpha_lift_slope_equals_CL_alpha():
    wing = make_wing()
    CLa = default_lift_slope(3.0)
    assert wing.aero.get("CL_alpha") == CLa
    w0 = prestall_weight(0.0, wing.aero.get("alpha_stall"), wing.aero.get("blend_rate"))
    assert 1 - w0 < 1e-7  # the blend's weight at α = 0: the slope is C_Lα to 1e-7
    a = ca.SX.sym("a")
    CL = analytic_coefficients(wing.aero, wing.aspect_ratio, a, 0.0, 0.0, 0.0, 0.0)[0]
    slope = float(ca.Function("s", [a], [ca.jacobian(CL, a)])(0.0))
    assert slope == pytest.approx(w0 * CLa, rel=1e-14)
    assert slope == pytest.approx(CLa, rel=2e-7)
    # the same slope from the wrench: lift per dynamic pressure, by central differences in α
    V, h = 10.0, 1e-5

    def lift(al):  # wing moving at V with angle of attack al: v_a = V(cos al, 0, −sin al)
        d = air_data(twist([V * math.cos(al), 0.0, -V * math.sin(al)]))
        F = wing_wrench(wing, twist([V * math.cos(al), 0.0, -V * math.sin(al)]), air_density=RHO)
        return float(F[3:] @ d["e_L"]) / qbar(V)

    assert (lift(h) - lift(-h)) / (2 * h) == pytest.approx(CLa, rel=1e-6)


def test_wind_axes_rotation_matches_angles():
    rng = np.random.default_rng(1)
    for _ in range(20):
        v = rng.normal(size=3) * 5
        d = air_data(twist(v))
        a, b = d["alpha"], d["beta"]
        R = wind_to_wing_rotation(twist(v))
        ref = np.array([[math.cos(a) * math.cos(b), -math.cos(a) * math.sin(b), -math.sin(a)],
                        [-math.sin(b), -math.cos(b), 0.0],
                        [-math.sin(a) * math.cos(b), math.sin(a) * math.sin(b), -math.cos(a)]])
        np.testing.assert_allclose(R, ref, atol=1e-10)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-10)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-10)
        np.testing.assert_allclose(R[:, 0], v / np.linalg.norm(v), atol=1e-10)  # x_W along airspeed


def test_sign_conventions_wing_frame_vs_beard_mclain():
    """Wing frame x forward, y left, z up; B&M x forward, y right, z down."""
    wing = make_wing(CY_beta=-0.6, Cl_p=-0.5, Cm_q=-5.0, Cn_r=-0.2)
    V = 10.0
    # air from below (wing sinking): positive α, lift up (+z)
    assert air_data(twist([V, 0, -1.0]))["alpha"] > 0
    assert wing_wrench(wing, twist([V, 0, -1.0]), air_density=RHO)[5] > 0
    # moving to the right (−y): positive B&M sideslip; C_Yβ < 0 pushes back to the left (+y)
    assert air_data(twist([V, -1.0, 0]))["beta"] > 0
    assert wing_wrench(wing, twist([V, -1.0, 0]), air_density=RHO)[4] > 0
    # roll, pitch and yaw rates are damped (moments oppose ω in the wing frame)
    for k in range(3):
        om = np.zeros(3)
        om[k] = 0.5
        F = wing_wrench(wing, twist([V, 0, 0], om), air_density=RHO)
        assert F[k] < 0, k


def test_wind_is_relative_motion():
    wing = make_wing(**ALL_TERMS)
    rng = np.random.default_rng(2)
    for _ in range(10):
        V, w = rng.normal(size=6) * 4, rng.normal(size=3) * 3
        moved = V.copy()
        moved[3:] -= w
        np.testing.assert_allclose(wing_wrench(wing, V, w, air_density=RHO),
                                   wing_wrench(wing, moved, air_density=RHO), rtol=1e-13, atol=1e-13)


def test_numpy_and_casadi_agree_on_every_regime():
    for wing in (make_wing(**ALL_TERMS), make_wing()):
        x, w = ca.SX.sym("V", 6), ca.SX.sym("w", 3)
        f = ca.Function("F", [x, w], [wing_wrench(wing, x, w, air_density=RHO)])
        rng = np.random.default_rng(3)
        for scale in (1e-3, 1.0, 20.0):
            for _ in range(10):
                V, wind = rng.normal(size=6) * scale, rng.normal(size=3) * scale
                ref = wing_wrench(wing, V, wind, air_density=RHO)
                np.testing.assert_allclose(np.array(f(V, wind)).ravel(), ref, rtol=1e-12,
                                           atol=1e-14 * max(1.0, np.abs(ref).max()))


def _jac_hess(wing):
    x = ca.SX.sym("V", 6)
    F = wing_wrench(wing, x, air_density=RHO)
    J = ca.jacobian(F, x)
    H = ca.jacobian(ca.sumsqr(J), x)  # a second-derivative quantity
    return ca.Function("f", [x], [F, J, H])


def test_finite_and_smooth_at_zero_airspeed():
    f = _jac_hess(make_wing(**ALL_TERMS))
    F, J, H = (np.array(o) for o in f(np.zeros(6)))
    assert np.all(F == 0) and np.all(np.isfinite(J)) and np.all(np.isfinite(H))
    assert np.abs(J[:, 3:]).max() < 1e-10  # wrench ~ V²: no first-order term in the airspeed
    # approaching zero from every direction, the wrench falls like V² and the Jacobian like V
    rng = np.random.default_rng(4)
    for _ in range(10):
        d = np.concatenate([rng.normal(size=3) * 0.1, rng.normal(size=3)])
        for s in (1e-2, 1e-3, 1e-4):
            F, J, _ = (np.array(o) for o in f(s * d))
            assert np.all(np.isfinite(J))
            assert np.abs(F).max() < 50 * s * s and np.abs(J).max() < 50 * s


def test_continuous_and_c1_across_plus_minus_180_degrees():
    wing = make_wing(**ALL_TERMS)
    f = _jac_hess(wing)
    V = 8.0
    for d in (1e-6, 1e-9):
        left = twist([-V, 0.3, V * math.sin(d)])   # α = −π + d·…  (w > 0)
        right = twist([-V, 0.3, -V * math.sin(d)])  # α = +π − d·…
        a_l, a_r = air_data(left)["alpha"], air_data(right)["alpha"]
        assert a_l < -3.14 and a_r > 3.14
        Fl, Jl, _ = (np.array(o) for o in f(left))
        Fr, Jr, _ = (np.array(o) for o in f(right))
        np.testing.assert_allclose(Fl, Fr, atol=30 * d * V * V * AREA)
        np.testing.assert_allclose(Jl, Jr, atol=1e-4 + 30 * d * V)
    # also across α = 0 and in a small-blend-rate model (residual weight e^{−M(π−α₀)} visible)
    c = analytic_coefficients(make_wing(blend_rate=15.0).aero, 3.0, math.pi, 0.0, 0, 0, 0)
    c2 = analytic_coefficients(make_wing(blend_rate=15.0).aero, 3.0, -math.pi, 0.0, 0, 0, 0)
    np.testing.assert_allclose(c, c2, atol=1e-15)


def test_continuous_when_flow_turns_spanwise():
    """β → ±90°: α undefined; the analytic model's wrench still has one limit."""
    wing = make_wing(**ALL_TERMS)
    V = 6.0
    limit = wing_wrench(wing, twist([0.0, V, 0.0]), air_density=RHO)
    for d in (1e-3, 1e-5):
        for dirn in ([1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, 0, -1]):
            v = np.array([0.0, V, 0.0]) + d * np.array(dirn, float)
            F = wing_wrench(wing, twist(v), air_density=RHO)
            assert np.abs(F - limit).max() < 40 * d * V, (d, dirn)


def test_mirrored_wings_cancel_side_force_and_roll_in_symmetric_flight():
    """Left and right wings, mirror images about the body x–z plane (dihedral ±Γ, sweep ±Λ)."""
    gamma, lam, y0 = 0.15, 0.2, 0.4
    T_left = lie.se3(lie.exp3(np.array([gamma, 0, 0])) @ lie.exp3(np.array([0, 0, lam])),
                     np.array([0.05, y0, 0.02]))
    T_right = lie.se3(lie.exp3(np.array([-gamma, 0, 0])) @ lie.exp3(np.array([0, 0, -lam])),
                      np.array([0.05, -y0, 0.02]))
    wl, wr = make_wing(T_left, **ALL_TERMS), make_wing(T_right, **ALL_TERMS)
    rng = np.random.default_rng(5)
    R_sb = lie.exp3(np.array([0.0, 0.3, 0.0]))  # pitched, wings level
    for _ in range(10):
        # symmetric flight: body twist and wind in the body's x–z plane, pitch rate only
        V_b = np.array([0.0, rng.normal(), 0.0, 10 + rng.normal(), 0.0, rng.normal()])
        wind_b = np.array([rng.normal(), 0.0, rng.normal()])
        wind_s = R_sb @ wind_b
        F = [wrench_to_body(wing_wrench(w, *frame_motion(V_b, R_sb, None, w.placement, wind_s),
                                        air_density=RHO), w.placement) for w in (wl, wr)]
        total = F[0] + F[1]
        assert abs(F[0][4]) > 1e-2 and abs(F[0][0]) > 1e-3  # each wing alone: side force, roll
        # body roll and yaw moments and side force cancel; the rest adds up
        np.testing.assert_allclose(total[[0, 2, 4]], 0.0, atol=1e-13 * np.abs(F[0]).max())
        np.testing.assert_allclose(total[[1, 3, 5]], 2 * F[0][[1, 3, 5]], rtol=1e-12)


def test_rates_enter_nondimensionally():
    """p̂ = b p/(2V): a rate term at twice the speed and twice the rate is the same coefficient."""
    wing = make_wing(CL_q=4.0, Cl_p=-0.5)
    c1 = wing_coefficients(wing, twist([5.0, 0, -0.5], [0.2, 0.3, 0]))
    c2 = wing_coefficients(wing, twist([10.0, 0, -1.0], [0.4, 0.6, 0]))
    np.testing.assert_allclose(c1, c2, rtol=1e-12)
    # q > 0 in the wing frame is nose-down: B&M q̂ < 0, lift decreases for C_Lq > 0
    base = wing_coefficients(wing, twist([5.0, 0, -0.5]))
    assert c1[0] < base[0] and c1[3] < base[3]


def test_blend_is_beard_mclain_sigmoid_and_drag_polar():
    """w = 1 − σ with B&M eq. 4.10's σ; below stall C_D = C_D0 + C_L²/(π e AR) (B&M eq. 4.11)."""
    M, a0 = 50.0, 0.4712
    for a in np.linspace(-1.2, 1.2, 25):
        e1, e2 = math.exp(-M * (a - a0)), math.exp(M * (a + a0))
        sigma = (1 + e1 + e2) / ((1 + e1) * (1 + e2))
        assert prestall_weight(a, a0, M) == pytest.approx(1 - sigma, abs=1e-14)
    # B&M's finite-wing slope πAR/(1 + √(1 + (AR/2)²)) → 2π for AR → ∞
    for AR in (2.5, 6.0, 20.0):
        assert default_lift_slope(AR) == pytest.approx(math.pi * AR / (1 + math.sqrt(1 + (AR / 2) ** 2)),
                                                       rel=1e-15)
    assert default_lift_slope(1e8) == pytest.approx(2 * math.pi, rel=1e-7)
    wing = make_wing(CL0=0.1, CD0=0.03, oswald=0.8)
    for a in (-0.1, 0.0, 0.05, 0.1):  # 1 − w ≤ e^{−M(α₀ − |α|)} ≈ 4e−6 here
        CL, CD, *_ = analytic_coefficients(wing.aero, 3.0, a, 0.0, 0.0, 0.0, 0.0)
        assert CL == pytest.approx(0.1 + default_lift_slope(3.0) * a, rel=1e-5)
        assert CD == pytest.approx(0.03 + CL**2 / (math.pi * 0.8 * 3.0), rel=1e-5)


def test_longitudinal_wrench_is_beard_mclain_eq_4_18():
    """At β = 0, B&M's body-axis forces (x fwd, z down): f_x = −D cos α + L sin α,
    f_z = −D sin α − L cos α, pitching moment m = ½ρV²a c̄ C_m; flipped into the wing frame."""
    wing = make_wing(**ALL_TERMS)
    V, q_rate = 9.0, 0.4
    for a in np.linspace(-3.1, 3.1, 32):
        v = [V * math.cos(a), 0.0, -V * math.sin(a)]
        F = wing_wrench(wing, twist(v, [0.0, q_rate, 0.0]), air_density=RHO)
        q_hat = CHORD * (-q_rate) / (2 * V)
        CL, CD, CY, Cl, Cm, Cn = analytic_coefficients(wing.aero, wing.aspect_ratio, a, 0.0, 0.0,
                                                       q_hat, 0.0)
        L, D, m = qbar(V) * CL, qbar(V) * CD, qbar(V) * CHORD * Cm
        fx_bm, fz_bm = -D * math.cos(a) + L * math.sin(a), -D * math.sin(a) - L * math.cos(a)
        np.testing.assert_allclose(F, [0.0, -m, 0.0, fx_bm, 0.0, -fz_bm], rtol=1e-12,
                                   atol=1e-12 * qbar(V))
