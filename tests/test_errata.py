"""Errata of the thesis's printed closed forms (docs/errata.md): each claim with a test that fails
if the claim were false. Exact means < 1e−11, i.e. round-off (or ≤ 1e−10 against Pinocchio); "fails" means a
relative body-acceleration error > 1e−3 (metric ``accel_error``: ‖(L Δω̇, Δv̇)‖ / max(‖(L ω̇, v̇)‖, g)).

States (defined once here, used in docs/errata.md):
* hover: level (R_sb = 1), V_b = 0, θ̈ = 0, θ̇ = hover speeds of the exact model, θ_i = 0.3 + 0.7 i;
* fast manoeuvre: roll 30°, pitch −20°, ω = (3, −3, 1.5) rad/s, v = (8, −3, 2) m/s,
  θ̇_i = hover·(1.25, 0.8, 1.25, 0.8, …), θ̈_i = ±3000 rad/s² alternating, θ_i as above.
"""
import numpy as np
import pinocchio as pin
import pytest

from mavpin import lie
from mavpin.dynamics import closed_form as cf
from mavpin.dynamics import thesis_forms as tf
from test_closed_form_vehicles import (RotorSpec, accel_error, hover_speeds, make_tiltrotor, make_vehicle, pin_hybrid,
                                       pin_tiltrotor, principal_inertia, random_body, random_rotor, rotation_taking_z_to)

D, KL, KD = 0.175, 3.8305e-6, 2.2518e-8  # Table 4.1
EXACT, FAILS = 1e-11, 1e-3  # round-off level (θ̇² ~ 1e6 amplifies it) vs. a real error


def hover_state(params):
    n = params.n_rotors
    th = 0.3 + 0.7 * np.arange(n)
    return np.eye(3), np.zeros(6), th, hover_speeds(params, theta=th), np.zeros(n)


def fast_state(params):
    n = params.n_rotors
    R = pin.rpy.rpyToMatrix(np.pi / 6, -np.pi / 9, 0.0)
    th = 0.3 + 0.7 * np.arange(n)
    w = hover_speeds(params, theta=th)
    w = np.where(w > 0, w, w.max())
    return (R, np.array([3.0, -3.0, 1.5, 8.0, -3.0, 2.0]), th, w * np.resize([1.25, 0.8], n),
            3000.0 * np.resize([1.0, -1.0], n))


def err(veh, state, assume, D_b=None):
    """Error of a simplified eq. 3.1.12 against the exact one (which equals Pinocchio)."""
    exact = cf.body_acceleration(veh.params, *state, D_b=D_b)
    assert accel_error(exact, pin_hybrid(veh, *state, body_wrench=D_b)[0], veh.arm) < 1e-10
    return accel_error(cf.body_acceleration(veh.params, *state, D_b=D_b, assume=assume), exact, veh.arm)


def quad_specs(m_r=0.03, I_r=(3e-5, 3e-5, 6e-5), com=(0, 0, 0), axis_tilt=0.0):
    """Standard quadrotor of §3.3.1 (eq. 3.3.28), rotor frames aligned with {b} at the rotor COM."""
    out = []
    for i, p in enumerate(tf.quad_positions(D), start=1):
        s = (-1) ** i
        R_I = pin.exp3(np.array([axis_tilt, 0, 0]))
        out.append(RotorSpec(lie.se3(np.eye(3), p), np.array([0, 0, s]), np.zeros(3), m_r, np.asarray(com, float),
                             R_I @ np.diag(I_r) @ R_I.T, np.array([0, 0, KL]), np.array([0, 0, KD]), s, f"rotor{i}"))
    return out


QUAD_BODY = (1.0, np.zeros(3), np.diag([0.081, 0.081, 0.142]))  # Table 4.1


# -- E1: gravity in eq. 3.1.12 ------------------------------------------------------------------

def test_gravity_on_the_left_of_3_1_12_is_the_whole_vehicle():
    rng = np.random.default_rng(1)
    veh = make_vehicle(random_body(rng), [random_rotor(rng, i, mass=0.05) for i in range(4)])
    R, V, th, thd, thdd = fast_state(veh.params)
    ref = pin_hybrid(veh, R, V, th, thd, thdd)[0]
    assert accel_error(cf.body_acceleration(veh.params, R, V, th, thd, thdd), ref, veh.arm) < 1e-13
    # body-only gravity G_b (0, R^T g) in place of the whole vehicle's: wrong by the rotor weights
    t = cf.wingless_terms(veh.params, th, V)
    body_only = cf.gravity_wrench(veh.params.G_b, R, veh.params.gravity_world)
    whole = cf.gravity_wrench(t.G_T, R, veh.params.gravity_world)
    Vd = cf.body_acceleration(veh.params, R, V, th, thd, thdd, D_b=body_only - whole)
    assert accel_error(Vd, ref, veh.arm) > 1e-2
    # G (0, a) = (m c × a, m a): the gravity wrench of a body with COM c, for any c
    m, c = t.G_T[3, 3], np.array([t.G_T[2, 4], t.G_T[0, 5], t.G_T[1, 3]]) / t.G_T[3, 3]
    a = R.T @ veh.params.gravity_world
    np.testing.assert_allclose(whole, np.concatenate([m * np.cross(c, a), m * a]), atol=1e-14)


# -- E2: Table 3.1 "parallel rotor axes" → Y_i = C_i^b ---------------------------------------

def test_Y_residual_vanishes_iff_com_on_axis_and_axis_principal():
    rng = np.random.default_rng(2)
    r = np.array([0.0, 0.0, 1.0])
    S = np.concatenate([r, np.zeros(3)])
    res = lambda m, c, I: np.linalg.norm(lie.ad(S).T @ lie.spatial_inertia(m, c, I) @ S)  # noqa: E731
    I_pr = principal_inertia(rng, 2e-5, r, "principal")
    assert res(0.03, [0, 0, 0.01], I_pr) < 1e-20                         # balanced: exact
    assert res(0.03, [1e-4, 0, 0.01], I_pr) > 1e-7                       # COM 0.1 mm off the axis
    I_tilted = rotation_taking_z_to([np.sin(0.02), 0, np.cos(0.02)]) @ np.diag([1e-5, 2e-5, 3e-5])
    I_tilted = I_tilted @ rotation_taking_z_to([np.sin(0.02), 0, np.cos(0.02)]).T
    assert res(0.03, [0, 0, 0], I_tilted) > 1e-8                         # axis 1.1° off a principal axis


def test_parallel_axes_simplification_is_exact_for_balanced_rotors_on_random_axes():
    rng = np.random.default_rng(3)
    veh = make_vehicle(random_body(rng), [random_rotor(rng, i, balanced=True) for i in range(5)])
    assert err(veh, fast_state(veh.params), [cf.PARALLEL_AXES]) < EXACT


@pytest.mark.parametrize("defect", ["com_off_axis", "axis_not_principal"])
def test_parallel_axes_simplification_fails_on_parallel_axes_with_unbalanced_rotors(defect):
    specs = quad_specs(com=(1e-4, 0, 0) if defect == "com_off_axis" else (0, 0, 0),
                       I_r=(1e-5, 5e-5, 6e-5), axis_tilt=0.02 if defect == "axis_not_principal" else 0.0)
    veh = make_vehicle(QUAD_BODY, specs)
    assert err(veh, hover_state(veh.params), [cf.PARALLEL_AXES]) > FAILS


# -- E3: Table 3.1 "symmetry about x-y" → Z_i = [ad_Vb]ᵀ G_i^b S_i^b ----------------------------

def test_symmetry_simplification_is_exact_for_axisymmetric_rotors_on_an_asymmetric_body():
    rng = np.random.default_rng(4)
    body = random_body(rng, at_com=False, symmetric_xy=False)  # frame off the COM, I_xx ≠ I_yy
    assert abs(body[2][0, 0] - body[2][1, 1]) > 1e-3 and np.linalg.norm(body[1]) > 1e-2
    veh = make_vehicle(body, [random_rotor(rng, i, axisymmetric=True) for i in range(4)])
    assert err(veh, fast_state(veh.params), [cf.SYMMETRY_XY]) < EXACT
    assert err(veh, fast_state(veh.params), [cf.PARALLEL_AXES, cf.SYMMETRY_XY]) < EXACT


def test_symmetry_simplification_fails_for_two_blade_rotors_on_a_symmetric_body():
    """Body frame at the COM with I_xx = I_yy (the thesis's condition), balanced two-blade rotors."""
    veh = make_vehicle(QUAD_BODY, quad_specs(I_r=(1e-7, 6e-5, 6e-5)))
    assert err(veh, fast_state(veh.params), [cf.PARALLEL_AXES]) < EXACT  # balanced → Y exact
    assert err(veh, fast_state(veh.params), [cf.SYMMETRY_XY]) > FAILS


def test_dropped_terms_are_the_rotation_derivative_of_the_rotor_inertia():
    """Exact 3.1.12 = simplified (Y = C^b, Z = [ad]ᵀG^bS^b) + Σ θ̇_i L_i V_i^b with
    L_i = [ad_{S_i^b}]ᵀ G_i^b + G_i^b [ad_{S_i^b}] = −∂G_i^b/∂θ_i and V_i^b = V_b + S_i^b θ̇_i."""
    rng = np.random.default_rng(5)
    veh = make_vehicle(random_body(rng), [random_rotor(rng, i) for i in range(4)])
    R, V, th, thd, thdd = fast_state(veh.params)
    t = cf.wingless_terms(veh.params, th, V)
    extra = np.zeros(6)
    for i, rot in enumerate(veh.params.rotors):
        S, G = t.S_b[i], t.G_bi[i]
        L = lie.ad(S).T @ G + G @ lie.ad(S)
        h = 1e-6
        dG = (cf.rotor_in_body(cf.ops(th), rot, th[i] + h)[2] - cf.rotor_in_body(cf.ops(th), rot, th[i] - h)[2]) / (2 * h)
        np.testing.assert_allclose(L, -dG, rtol=1e-6, atol=1e-7 * np.abs(L).max())
        extra += thd[i] * L @ (V + S * thd[i])
    simp = cf.body_acceleration(veh.params, R, V, th, thd, thdd, D_b=extra, assume=[cf.PARALLEL_AXES, cf.SYMMETRY_XY])
    exact = cf.body_acceleration(veh.params, R, V, th, thd, thdd)
    assert accel_error(simp, exact, veh.arm) < EXACT
    assert accel_error(cf.body_acceleration(veh.params, R, V, th, thd, thdd,
                                            assume=[cf.PARALLEL_AXES, cf.SYMMETRY_XY]), exact, veh.arm) > FAILS


# -- E4: Table 3.1 "ignore rotor masses" ---------------------------------------------------------

def test_massless_rotor_form_is_exact_iff_rotors_are_massless():
    rng = np.random.default_rng(6)
    body = random_body(rng)
    massless = make_vehicle(body, [random_rotor(rng, i, massless=True) for i in range(4)])
    st = fast_state(massless.params)
    assert err(massless, st, [cf.PARALLEL_AXES, cf.SYMMETRY_XY, cf.MASSLESS_ROTORS], D_b=np.ones(6)) < EXACT
    assert err(massless, st, cf.TABLE_3_1) < EXACT  # eq. 3.1.21, no drag
    veh = make_vehicle(QUAD_BODY, quad_specs(m_r=0.005, I_r=(1e-6, 1e-6, 2e-6)))  # 2 % of the mass
    assert err(veh, hover_state(veh.params), [cf.MASSLESS_ROTORS]) > FAILS


# -- E5: eq. 3.3.29, the standard quadrotor ------------------------------------------------------

def test_printed_quadrotor_matrices_are_the_computed_terms():
    I_rz = 6e-5
    veh = make_vehicle(QUAD_BODY, quad_specs(I_r=(3e-5, 3e-5, I_rz)))
    p = tf.standard_quadrotor(D, KL, KD, 1.0, (0.081, 0.081, 0.142), 0.03, (3e-5, 3e-5, I_rz))
    np.testing.assert_allclose(p.G_b, veh.params.G_b, atol=0)
    V = np.array([0.7, -1.1, 0.4, 1.0, 2.0, 3.0])
    t = cf.wingless_terms(p, 0.3 + 0.7 * np.arange(4), V)
    K, X = tf.quadrotor_matrices(D, KL, KD, I_rz)
    np.testing.assert_allclose(np.column_stack(t.C_b), K, atol=1e-20)
    np.testing.assert_allclose(np.column_stack(t.X), X, atol=1e-12 * I_rz)
    gyro = np.column_stack([lie.ad(V).T @ t.G_bi[i] @ t.S_b[i] for i in range(4)])
    np.testing.assert_allclose(tf.quadrotor_gyro_matrix(V, I_rz), gyro, atol=1e-12 * I_rz)
    no_transpose = np.column_stack([lie.ad(V) @ t.G_bi[i] @ t.S_b[i] for i in range(4)])
    assert np.abs(no_transpose - gyro).max() > 0.5 * np.abs(gyro).max()


@pytest.mark.parametrize("inertia", [(0.081, 0.081, 0.142), (0.06, 0.09, 0.142)])
def test_3_3_29_is_exact_with_the_transpose_for_axisymmetric_rotors(inertia):
    """Exact for balanced axisymmetric rotors whatever the body's I_x, I_y; printed (no ᵀ) is not."""
    body = (1.0, np.zeros(3), np.diag(inertia))
    veh = make_vehicle(body, quad_specs(I_r=(3e-5, 3e-5, 6e-5)))
    R, V, th, thd, thdd = fast_state(veh.params)
    ref = pin_hybrid(veh, R, V, th, thd, thdd)[0]
    Vd = tf.quadrotor_3329(veh.params, R, V, thd, thdd, D, KL, KD, 6e-5)
    assert accel_error(Vd, ref, D) < 1e-10
    Vd_printed = tf.quadrotor_3329(veh.params, R, V, thd, thdd, D, KL, KD, 6e-5, printed_gyro=True)
    assert accel_error(Vd_printed, ref, D) > FAILS


def test_3_3_30_is_exact_only_for_massless_rotors():
    massless = make_vehicle(QUAD_BODY, quad_specs(m_r=0.0))
    st = fast_state(massless.params)
    ref = pin_hybrid(massless, *st)[0]
    assert accel_error(tf.quadrotor_3330(massless.params, st[0], st[1], st[3], D, KL, KD), ref, D) < 1e-12
    veh = make_vehicle(QUAD_BODY, quad_specs(m_r=0.03))
    st = fast_state(veh.params)
    assert accel_error(tf.quadrotor_3330(veh.params, st[0], st[1], st[3], D, KL, KD),
                       pin_hybrid(veh, *st)[0], D) > FAILS


# -- E6: eq. 3.3.31, motor voltage of the standard quadrotor -------------------------------------

def test_3_3_31_misses_the_rotor_spin_up_term():
    I_rz, Rm, km = 6e-5, 0.2, 0.0103
    veh = make_vehicle(QUAD_BODY, quad_specs(I_r=(3e-5, 3e-5, I_rz)))
    R, V, th, thd, thdd = fast_state(veh.params)
    Vd, tau = pin_hybrid(veh, R, V, th, thd, thdd)
    exact = Rm / km * tau + km * thd  # eq. 3.1.22 with τ_i = S_iᵀ B_i from Pinocchio
    printed = tf.quadrotor_motor_voltages_3331(Rm, km, KD, I_rz, Vd, thd)
    fixed = tf.quadrotor_motor_voltages_3331(Rm, km, KD, I_rz, Vd, thd, theta_ddot=thdd)
    np.testing.assert_allclose(fixed, exact, rtol=1e-10)
    # the missing term is (R/k) I_rz θ̈_i: 3.5 V at 3000 rad/s²
    np.testing.assert_allclose(exact - printed, Rm / km * I_rz * thdd, rtol=1e-9)
    assert np.abs(exact - printed).max() > 1.0


# -- E7: units and printed numbers of chapter 4 --------------------------------------------------

def test_hover_and_max_speeds_are_in_rad_per_s():
    # ω_hv = sqrt(m g / (4 k_l)): [kg m s⁻² / (N s² rad⁻²)]^½ = rad/s, not rad/s²
    veh = make_vehicle(QUAD_BODY, quad_specs(m_r=0.0))
    w = hover_speeds(veh.params)
    np.testing.assert_allclose(w, np.sqrt(9.81 / (4 * KL)), rtol=1e-12)
    assert abs(w[0] - 800.1628) / 800.1628 < 1e-5  # printed value; k_l has 5 digits (±1.3e−5 rel.)
    assert abs(1047.197 - 10000 * 2 * np.pi / 60) < 1e-3  # ω_max = 10 000 rpm in rad/s


# -- E8: Rot(z, θ) ------------------------------------------------------------------------------

def test_printed_rot_z_is_rotation_by_minus_theta_and_printed_T_b1_is_consistent():
    th = 0.7
    printed = np.array([[np.cos(th), np.sin(th), 0], [-np.sin(th), np.cos(th), 0], [0, 0, 1]])
    np.testing.assert_allclose(printed, lie.exp3(np.array([0, 0, -th])), atol=1e-15)
    # printed T_b1 (§3.3.1) = M_1 e^{[S_1] θ} with S_1 = (0, 0, (−1)¹, 0, 0, 0): consistent
    T_b1 = np.eye(4)
    T_b1[:3, :3], T_b1[:3, 3] = printed, (-D, 0, 0)
    S1 = np.array([0, 0, -1.0, 0, 0, 0])
    np.testing.assert_allclose(lie.se3(np.eye(3), (-D, 0, 0)) @ lie.exp6(S1 * th), T_b1, atol=1e-15)


# -- E9: eq. 3.1.11 -----------------------------------------------------------------------------

def test_eq_3_1_11_sign_by_finite_differences():
    """V̇_i = [ad_{V_i}] S_i θ̇_i + [Ad_{T_ib}] V̇_b + S_i θ̈_i, with S_i (in {ri}) constant for any
    rotor T_bi = M_i e^{[S_i]θ_i}; the opposite sign of the ad term is wrong."""
    rng = np.random.default_rng(9)
    rot = random_rotor(rng)
    xi0, xi1, xi2 = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    T_sb = lambda t: lie.exp6(xi0 + xi1 * t + xi2 * t * t)  # noqa: E731
    theta = lambda t: 0.4 + 50.0 * t + 30.0 * t * t  # noqa: E731
    T_si = lambda t: T_sb(t) @ rot.M @ lie.exp6(rot.S * theta(t))  # noqa: E731

    def twist(T, t, h=1e-5):
        return _vee(np.linalg.inv(T(t)) @ (T(t + h) - T(t - h)) / (2 * h))  # [V] = T⁻¹Ṫ

    t0, h = 0.3, 1e-4
    V_b, V_i = twist(T_sb, t0), twist(T_si, t0)
    Vd_b = (twist(T_sb, t0 + h) - twist(T_sb, t0 - h)) / (2 * h)
    Vd_i = (twist(T_si, t0 + h) - twist(T_si, t0 - h)) / (2 * h)
    thd, thdd = 50.0 + 60.0 * t0, 60.0
    Ad_ib = lie.adjoint(lie.inverse(rot.M @ lie.exp6(rot.S * theta(t0))))
    np.testing.assert_allclose(V_i, Ad_ib @ V_b + rot.S * thd, rtol=1e-6)  # (3.1.10)
    rhs = lie.ad(V_i) @ rot.S * thd + Ad_ib @ Vd_b + rot.S * thdd
    assert np.linalg.norm(Vd_i - rhs) < 1e-4 * np.linalg.norm(Vd_i)
    wrong = -lie.ad(V_i) @ rot.S * thd + Ad_ib @ Vd_b + rot.S * thdd
    assert np.linalg.norm(Vd_i - wrong) > 0.1 * np.linalg.norm(Vd_i)


def _vee(Vm):
    return np.array([Vm[2, 1], Vm[0, 2], Vm[1, 0], Vm[0, 3], Vm[1, 3], Vm[2, 3]])


# -- E10: eqs. 3.3.33–3.3.35, the tilt-rotor quadrotor -------------------------------------------

from test_closed_form_thesis_forms import ARM, TILT_BODY, quad_tilts, tilt_state, wing_vehicle  # noqa: E402


def _tilt_err(rotor, assembly, phi_dot, phi_ddot, form, seed=0, **kw):
    rng = np.random.default_rng(seed)
    tilts = quad_tilts(rng, rotor, assembly, **kw)
    params, model = make_tiltrotor(TILT_BODY, tilts)
    st = tilt_state(rng, phi_dot, phi_ddot)
    ref = pin_tiltrotor(model, tilts, *st)[0]
    return accel_error(tf.tiltrotor_acceleration(params, *st, form=form), ref, ARM)


def test_3_3_33_is_exact_for_axisymmetric_rotors_while_the_tilt_rate_is_zero():
    assert _tilt_err("axisymmetric", "general", 0.0, 5.0, "3.3.33") < 1e-10   # any φ̈


def test_3_3_33_fails_when_tilting_an_assembly_not_invariant_about_its_tilt_axis():
    assert _tilt_err("axisymmetric", "general", 2.0, 5.0, "3.3.33") > FAILS


def test_3_3_33_is_exact_when_tilting_an_assembly_invariant_about_its_tilt_axis():
    assert _tilt_err("isotropic", "invariant", 2.0, 5.0, "3.3.33") < 1e-10


def test_3_3_33_fails_for_two_blade_rotors_even_at_fixed_tilt():
    assert _tilt_err("two_blade", "general", 0.0, 0.0, "3.3.33") > FAILS


def test_3_3_33_dropped_terms_are_the_rotation_derivatives_of_the_inertias():
    """Pinocchio = printed 3.3.33 + Σ θ̇_i L_{S_i}(G_i^b) V_i^b + Σ φ̇_α L_{S_α}(G_α^b + G_i^b) V_α^b,
    L_S(G) = [ad_S]ᵀ G + G [ad_S], V_α^b = V_b + S_α^b φ̇_α, V_i^b = V_α^b + S_i^b θ̇_i (all in {b})."""
    rng = np.random.default_rng(3)
    tilts = quad_tilts(rng, "two_blade", "general")
    params, model = make_tiltrotor(TILT_BODY, tilts)
    R, V, phi, phid, phidd, th, thd, thdd = st = tilt_state(rng, 2.0, 5.0)
    L = lambda S, G: lie.ad(S).T @ G + G @ lie.ad(S)  # noqa: E731
    extra = np.zeros(6)
    for k, a in enumerate(params.assemblies):
        T_ba = a.M_alpha @ lie.exp6(a.S_alpha * phi[k])
        T_bi = T_ba @ a.rotor.M @ lie.exp6(a.rotor.S * th[k])
        S_a, S_i = lie.adjoint(T_ba) @ a.S_alpha, lie.adjoint(T_bi) @ a.rotor.S
        G_a = lie.transform_inertia(a.G_alpha, lie.inverse(T_ba))
        G_i = lie.transform_inertia(a.rotor.G, lie.inverse(T_bi))
        V_a = V + S_a * phid[k]
        extra += thd[k] * L(S_i, G_i) @ (V_a + S_i * thd[k]) + phid[k] * L(S_a, G_a + G_i) @ V_a
    ref = pin_tiltrotor(model, tilts, *st)[0]
    assert accel_error(tf.tiltrotor_acceleration(params, *st, D_b=extra, form="3.3.33"), ref, ARM) < 1e-10
    assert accel_error(tf.tiltrotor_acceleration(params, *st, form="3.3.33"), ref, ARM) > FAILS


def test_3_3_34_is_exact_only_without_tilt_motion():
    assert _tilt_err("axisymmetric", "general", 0.0, 0.0, "3.3.34") < 1e-10
    # a tilt servo slewing 90° in 0.5 s needs |φ̈| ≈ 25 rad/s²; the dropped term is linear in φ̈
    assert _tilt_err("axisymmetric", "general", 0.0, 20.0, "3.3.34") > FAILS


def test_3_3_35_needs_massless_tilt_assemblies_too():
    assert _tilt_err("massless", "massless", 0.0, 0.0, "3.3.35") < 1e-10
    # "rotor masses much smaller than the body": but 3.3.35 also drops the tilt assemblies
    assert _tilt_err("massless", "general", 0.0, 0.0, "3.3.35") > FAILS
    assert _tilt_err("massless", "general", 0.0, 0.0, "3.3.34") < 1e-10


# -- E11: eq. 3.3.37, the quadrotor with two fixed wings -----------------------------------------

def test_3_3_37_simplified_form_is_exact_iff_rotors_are_massless():
    for rotor_mass, expect_exact in ((0.0, True), (0.03, False)):
        rng = np.random.default_rng(4)
        veh, body_only, wings = wing_vehicle(rng, rotor_mass)
        A = [rng.normal(size=6) for _ in wings]
        A_b = sum(lie.transform_wrench(a, lie.inverse(T)) for (T, _), a in zip(wings, A))
        R, V = pin.rpy.rpyToMatrix(0.2, -0.1, 0.4), np.array([0.5, -1.0, 0.3, 12.0, 0.5, -1.0])
        th, thd, thdd = np.array([0.1, 0.9, 2.0, 3.1]), np.array([800.0, 750.0, 820.0, 700.0]), np.array([2e3, -1e3, 0, 5e2])
        ref = pin_hybrid(veh, R, V, th, thd, thdd, body_wrench=A_b)[0]
        e = accel_error(tf.fixed_wing_acceleration(body_only, wings, A, R, V, th, thd, thdd, simplified=True), ref, 0.3)
        assert (e < 1e-10) if expect_exact else (e > FAILS)


# -- E12: Table 3.1 on the bundled vehicles -----------------------------------------------------

import mavpin  # noqa: E402

BUNDLED = ["phantom2", "quad_x", "hexarotor", "octorotor"]


def rotor_variant(p, kind):
    """The vehicle with each rotor's inertia replaced (same mass and axial moment I_a):
    "two_blade" (balanced, transverse moments 0.03 I_a and 0.98 I_a), "imbalance" (COM 50 µm off
    the axis), "tilted_axis" (disc whose symmetry axis is 0.5° off the spin axis)."""
    rotors = []
    for r in p.rotors:
        G, m = r.G, r.G[5, 5]
        axis = r.S[:3]
        Rz = rotation_taking_z_to(axis)
        I_a = float(axis @ G[:3, :3] @ axis)  # bundled rotors: COM at the {ri} origin
        if kind == "two_blade":
            G = lie.spatial_inertia(m, np.zeros(3), Rz @ np.diag([0.03 * I_a, 0.98 * I_a, I_a]) @ Rz.T)
        elif kind == "imbalance":
            G = lie.spatial_inertia(m, Rz @ np.array([5e-5, 0, 0]), G[:3, :3])
        elif kind == "tilted_axis":
            Rt = Rz @ lie.exp3(np.array([np.deg2rad(0.5), 0, 0]))
            G = lie.spatial_inertia(m, np.zeros(3), Rt @ np.diag([0.5 * I_a, 0.5 * I_a, I_a]) @ Rt.T)
        rotors.append(cf.RotorParams(r.name, r.M, r.S, G, r.C))
    return cf.WinglessParams.make(p.G_b, rotors, p.gravity_world)


def table_3_1_errors(p):
    """{(state, assumption): ε} for the hover and fast states."""
    L = max(np.linalg.norm(r.M[:3, 3]) for r in p.rotors)
    out = {}
    for sname, st in (("hover", hover_state(p)), ("fast", fast_state(p))):
        exact = cf.body_acceleration(p, *st)
        for a in (cf.PARALLEL_AXES, cf.SYMMETRY_XY, cf.MASSLESS_ROTORS):
            out[sname, a] = accel_error(cf.body_acceleration(p, *st, assume=[a]), exact, L)
    return out


@pytest.mark.parametrize("name", BUNDLED)
def test_table_3_1_on_bundled_vehicles(name):
    p = cf.WinglessParams.from_vehicle(mavpin.load_vehicle(name, drag=False))
    e = table_3_1_errors(p)  # bundled rotors: balanced axisymmetric discs
    for s in ("hover", "fast"):
        assert e[s, cf.PARALLEL_AXES] < EXACT and e[s, cf.SYMMETRY_XY] < EXACT
        assert e[s, cf.MASSLESS_ROTORS] > 1e-2  # rotors are 2–4 % of the mass
    e = table_3_1_errors(rotor_variant(p, "two_blade"))
    assert e["hover", cf.SYMMETRY_XY] < EXACT  # Z_i is linear in V_b: no error at rest
    assert e["fast", cf.SYMMETRY_XY] > FAILS and e["fast", cf.PARALLEL_AXES] < EXACT
    for kind in ("imbalance", "tilted_axis"):
        e = table_3_1_errors(rotor_variant(p, kind))
        assert e["hover", cf.PARALLEL_AXES] > FAILS


def test_imbalance_error_of_Y_averages_to_zero_over_a_revolution():
    """ad_{S^b}ᵀ G^b S^b rotates with the rotor: a once-per-revolution force/moment of zero mean."""
    p = rotor_variant(cf.WinglessParams.from_vehicle(mavpin.load_vehicle("phantom2")), "imbalance")
    rot = p.rotors[0]
    o = cf.ops(0.0)
    res = []
    for th in np.linspace(0, 2 * np.pi, 64, endpoint=False):
        S_b, _, G_bi, _ = cf.rotor_in_body(o, rot, th)
        res.append(lie.ad(S_b).T @ G_bi @ S_b)
    res = np.array(res)
    assert np.linalg.norm(res, axis=1).min() > 1e-7
    assert np.linalg.norm(res.mean(axis=0)) < 1e-12 * np.linalg.norm(res, axis=1).max()


def test_tilt_forms_on_the_bundled_tiltrotor():
    """Bundled tiltrotor (disc rotors 2 cm above the tilt axis; servo limit 7.5 rad/s)."""
    from test_closed_form_thesis_forms import bundled_tiltrotor_case

    def e(phi_dot, phi_ddot, form):
        p, st, ref = bundled_tiltrotor_case(phi_dot, phi_ddot)
        return accel_error(tf.tiltrotor_acceleration(p, *st, form=form), ref, 0.175)

    assert e(0.0, 25.0, "3.3.33") < 1e-10 and e(0.0, 0.0, "3.3.34") < 1e-10
    assert e(7.5, 0.0, "3.3.33") > 1e-2      # tilting at the servo's speed limit
    assert e(0.0, 25.0, "3.3.34") > FAILS    # 90° in 0.5 s
    assert e(0.0, 0.0, "3.3.35") > 0.1       # tilt assemblies and rotors are 24 % of the mass


# -- E13: eq. 3.1.12 has no rotor drag term --------------------------------------------------------

def test_rotor_drag_enters_3_1_12_as_the_sum_of_its_body_frame_wrenches():
    """E_i = G_i + T_i + D_i (eq. 3.1.4) carries a drag wrench D_i on each rotor body, which 3.1.12
    does not show: it enters as Σ [Ad_{T_ib}]ᵀ D_i beside D_b (or D_b must mean the total drag)."""
    from test_closed_form_vehicles import pin_hybrid_joints

    rng = np.random.default_rng(13)
    veh = make_vehicle(random_body(rng), [random_rotor(rng, i) for i in range(3)])
    R, V, th, thd, thdd = fast_state(veh.params)
    D_i = [rng.normal(size=6) * 0.5 for _ in range(3)]  # in {ri}
    joints = {f"j{i}": (th[i], thd[i], thdd[i]) for i in range(3)}
    fj = {f"j{i}": lie.transform_wrench(rs.C * thd[i] ** 2 + D_i[i], lie.se3(np.eye(3), rs.q))
          for i, rs in enumerate(veh.rotors)}
    ref, tau_ref = pin_hybrid_joints(veh.model, R, V, joints, fj)
    D_sum = sum(lie.transform_wrench(D_i[i], lie.inverse(cf.rotor_pose(cf.ops(th), r, th[i])))
                for i, r in enumerate(veh.params.rotors))
    Vd = cf.body_acceleration(veh.params, R, V, th, thd, thdd, D_b=D_sum)
    assert accel_error(Vd, ref, veh.arm) < 1e-10
    tau = cf.wingless_rotor_torques(veh.params, R, V, Vd, th, thd, thdd, D=D_i)
    np.testing.assert_allclose(tau, [tau_ref[f"j{i}"] for i in range(3)], rtol=1e-10)
    assert accel_error(cf.body_acceleration(veh.params, R, V, th, thd, thdd), ref, veh.arm) > FAILS
