"""The printed §3.3 forms (tilt-rotor 3.3.33–35, fixed wings 3.3.37) against Pinocchio where they
are exact, numpy and CasADi. Where they are *not* exact is tests/test_errata.py."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from mavpin import lie
from mavpin.dynamics import closed_form as cf
from mavpin.dynamics import thesis_forms as tf
from mavpin.spatial import force_from_pin
from test_closed_form_vehicles import (RotorSpec, TiltSpec, accel_error, make_tiltrotor, make_vehicle, pin_hybrid,
                                       pin_tiltrotor, principal_inertia)

ARM = 0.2


def quad_tilts(rng, rotor="axisymmetric", assembly="general", rotor_mass=0.03, tilt_mass=0.08):
    """Four tilt assemblies at (∓ARM, 0, 0), (0, ∓ARM, 0): tilt axis along the arm through the
    arm tip, rotor 3 cm above the tilt axis spinning about (0, 0, (−1)^i) of {wα}.

    rotor: "axisymmetric" | "two_blade" | "isotropic" (ball at the tilt axis) | "massless";
    assembly: "general" (COM off the tilt axis) | "invariant" (axisymmetric about the tilt axis,
    COM on it) | "massless".
    """
    out = []
    for k, p in enumerate(tf.quad_positions(ARM)):
        s = (-1) ** (k + 1)
        r_t = np.asarray(p) / ARM
        M_a = lie.se3(np.eye(3), p)
        if assembly == "invariant":
            m_a, c_a, I_a = tilt_mass, np.zeros(3), principal_inertia(rng, 1e-4, r_t, "axisymmetric")
        elif assembly == "massless":
            m_a, c_a, I_a = 0.0, np.zeros(3), np.zeros((3, 3))
        else:
            m_a, c_a, I_a = tilt_mass, rng.normal(scale=0.01, size=3), principal_inertia(rng, 1e-4)
        r = np.array([0.0, 0.0, s])
        if rotor == "isotropic":
            M_i, I = np.eye(4), 4e-5 * np.eye(3)
        elif rotor == "two_blade":
            M_i, I = lie.se3(np.eye(3), (0, 0, 0.03)), np.diag([1e-7, 6e-5, 6e-5])
        else:
            M_i, I = lie.se3(np.eye(3), (0, 0, 0.03)), np.diag([3e-5, 3e-5, 6e-5])
        m_r = 0.0 if rotor == "massless" else rotor_mass
        rs = RotorSpec(M_i, r, np.zeros(3), m_r, np.zeros(3), I if m_r > 0 else np.zeros((3, 3)),
                       np.array([0, 0, 3.8305e-6]), np.array([0, 0, 2.2518e-8]), s, f"rotor{k}")
        out.append(TiltSpec(M_a, r_t, m_a, c_a, I_a, rs))
    return out


TILT_BODY = (1.0, np.array([0.0, 0.0, -0.02]), np.diag([0.081, 0.07, 0.142]))


def tilt_state(rng, phi_dot=0.0, phi_ddot=0.0):
    """Cruise with tilted rotors: R_sb, V_b, φ, φ̇, φ̈, θ, θ̇, θ̈ (φ̇, φ̈ scale the tilt motion)."""
    return (pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([1.0, -2.0, 0.8, 6.0, -1.0, 1.5]),
            np.array([0.4, -0.3, 0.2, -0.5]), phi_dot * np.array([1.0, -1.5, 0.7, 1.2]),
            phi_ddot * np.array([1.0, 0.5, -1.0, -0.8]), np.array([0.3, 1.0, 1.7, 2.4]),
            np.array([900.0, 700.0, 900.0, 700.0]), np.array([3000.0, -3000.0, 3000.0, -3000.0]))


def test_3_3_33_matches_pinocchio_with_aero_wrenches_where_exact():
    rng = np.random.default_rng(0)
    tilts = quad_tilts(rng, "axisymmetric", "general")
    params, model = make_tiltrotor(TILT_BODY, tilts)
    st = tilt_state(rng, phi_dot=0.0, phi_ddot=5.0)
    A = [rng.normal(size=6) for _ in range(4)]
    ref = pin_tiltrotor(model, tilts, *st, A=A)[0]
    Vd = tf.tiltrotor_acceleration(params, *st, A=A, form="3.3.33")
    assert accel_error(Vd, ref, ARM) < 1e-10


def test_3_3_33_casadi_equals_numpy():
    rng = np.random.default_rng(1)
    params, _ = make_tiltrotor(TILT_BODY, quad_tilts(rng, "two_blade", "general"))
    syms = [ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6)] + [ca.SX.sym(f"x{k}", 4) for k in range(6)]
    for form in tf.TILT_FORMS:
        f = ca.Function("f", syms, [tf.tiltrotor_acceleration(params, *syms, form=form)])
        st = tilt_state(rng, 2.0, 5.0)
        np.testing.assert_allclose(np.array(f(*st)).ravel(), tf.tiltrotor_acceleration(params, *st, form=form),
                                   rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="3.3.36"):
        tf.tiltrotor_acceleration(params, *st, form="3.3.36")


def wing_vehicle(rng, rotor_mass=0.03):
    """Body with two fixed wings (links on fixed joints, merged by Pinocchio), two rotors on each
    wing (rotor joints children of the wing links), §3.3.3; rotor 1 at (−d, h, w) in {b}."""
    d, h, w = 0.15, 0.25, 0.02
    wings = []
    for k, y in enumerate((h, -h)):
        T = lie.se3(pin.rpy.rpyToMatrix(0.0, 0.05, 0.0), (0.0, y, w))
        wings.append((f"wing{k}", T, 0.12, np.array([0.01, 0.0, 0.0]), np.diag([4e-3, 2e-4, 4.1e-3])))
    rotors = []
    for i in range(4):
        s = (-1) ** (i + 1)
        name, T_bw = wings[i // 2][0], wings[i // 2][1]
        x = -d if i % 2 == 0 else d
        M = lie.se3(np.eye(3), (x, T_bw[1, 3], w))  # rotor frames aligned with {b} (§3.3.3)
        I = np.diag([3e-5, 3e-5, 6e-5]) if rotor_mass > 0 else np.zeros((3, 3))
        rotors.append(RotorSpec(M, np.array([0, 0, s]), np.zeros(3), rotor_mass, np.zeros(3), I,
                                np.array([0, 0, 3.8305e-6]), np.array([0, 0, 2.2518e-8]), s, f"rotor{i}",
                                parent=name, T_b_parent=T_bw))
    body = (0.8, np.zeros(3), np.diag([0.02, 0.01, 0.03]))
    veh = make_vehicle(body, rotors, fixed_links=wings)
    body_only = cf.WinglessParams.make(lie.spatial_inertia(*body), veh.params.rotors)
    return veh, body_only, [(T, lie.spatial_inertia(m, c, I)) for _, T, m, c, I in wings]


def test_3_3_37_is_exact_with_wings_in_G_T_and_gravity():
    rng = np.random.default_rng(2)
    veh, body_only, wings = wing_vehicle(rng)
    A = [rng.normal(size=6) for _ in wings]
    # aerodynamic wrenches moved to {b} by Pinocchio itself: bMα.act(f_α)
    A_b = sum(force_from_pin(pin.SE3(T[:3, :3], T[:3, 3]).act(pin.Force(a[3:], a[:3]))) for (T, _), a in zip(wings, A))
    R, V = pin.rpy.rpyToMatrix(0.2, -0.1, 0.4), np.array([0.5, -1.0, 0.3, 12.0, 0.5, -1.0])
    th, thd, thdd = np.array([0.1, 0.9, 2.0, 3.1]), np.array([800.0, 750.0, 820.0, 700.0]), np.array([2e3, -1e3, 0, 5e2])
    ref = pin_hybrid(veh, R, V, th, thd, thdd, body_wrench=A_b)[0]
    Vd = tf.fixed_wing_acceleration(body_only, wings, A, R, V, th, thd, thdd)
    assert accel_error(Vd, ref, 0.3) < 1e-10
    syms = [ca.SX.sym(n, k) for n, k in (("th", 4), ("thd", 4), ("thdd", 4))]
    f = ca.Function("f", syms, [tf.fixed_wing_acceleration(body_only, wings, A, R, V, *syms)])
    assert accel_error(np.array(f(th, thd, thdd)).ravel(), ref, 0.3) < 1e-10


# -- the bundled tiltrotor ------------------------------------------------------------------------

def bundled_tiltrotor_case(phi_dot, phi_ddot):
    """(params, thesis state, reference V̇_b) of the bundled tiltrotor in the fast manoeuvre of
    tests/test_errata.py (roll 30°, pitch −20°, ω = (3, −3, 1.5), v = (8, −3, 2)), tilts
    φ = (0.4, −0.3, 0.2, −0.5) rad, tilt rates ±phi_dot, tilt accelerations ±phi_ddot, rotors
    900/700 rad/s and ±3000 rad/s²; reference = pinocchio_dynamics.hybrid_dynamics."""
    import mavpin
    from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics
    from mavpin.spatial import motion_from_pin

    veh = mavpin.load_vehicle("tiltrotor", drag=False)
    p = tf.TiltRotorParams.from_vehicle(veh)
    m = veh.model
    q, v, qdd = pin.neutral(m), np.zeros(m.nv), np.zeros(m.nv - 6)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(np.pi / 6, -np.pi / 9, 0)).coeffs()
    v[:6] = [8, -3, 2, 3, -3, 1.5]
    for k, a in enumerate(p.assemblies):
        q[a.tilt_idx_q] = [0.4, -0.3, 0.2, -0.5][k]
        v[a.tilt_idx_v] = phi_dot * (-1) ** k
        qdd[a.tilt_idx_v - 6] = phi_ddot * [1, 1, -1, -1][k]
        r = a.rotor
        q[r.idx_q:r.idx_q + 2] = [np.cos(0.3 + 0.7 * k), np.sin(0.3 + 0.7 * k)]
        v[r.idx_v] = r.direction * [900, 700, 900, 700][k]
        qdd[r.idx_v - 6] = r.direction * 3000 * (-1) ** k
    ref = motion_from_pin(hybrid_dynamics(veh, q, v, qdd)[0])
    R, V, phi, phid, th, thd = p.state_from_pin(q, v)
    phidd = np.array([qdd[a.tilt_idx_v - 6] for a in p.assemblies])
    thdd = np.array([a.rotor.direction * qdd[a.rotor.idx_v - 6] for a in p.assemblies])
    return p, (R, V, phi, phid, phidd, th, thd, thdd), ref


def test_3_3_33_on_the_bundled_tiltrotor_at_zero_tilt_rate():
    p, st, ref = bundled_tiltrotor_case(0.0, 25.0)
    assert accel_error(tf.tiltrotor_acceleration(p, *st, form="3.3.33"), ref, 0.175) < 1e-10


def test_tiltrotor_from_vehicle_rejects_a_wingless_vehicle():
    import mavpin
    with pytest.raises(ValueError, match="not a rotor body on a 1-dof tilt joint"):
        tf.TiltRotorParams.from_vehicle(mavpin.load_vehicle("phantom2"))


def test_3_3_37_on_the_bundled_quad_fixed_wing_with_its_wing_aerodynamics():
    """A_α from mavpin.aero (in {wα'}) as the given inputs of eq. 3.3.37; the wings are merged into
    the body by Pinocchio, so they enter here with zero extra inertia. Reference: the Pinocchio
    path with the same aerodynamics (pinocchio_dynamics.hybrid_dynamics, drag=True)."""
    import mavpin
    from mavpin.aero.pinocchio_path import frame_wrenches
    from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics
    from mavpin.spatial import motion_from_pin

    from dataclasses import replace

    from mavpin.description.types import STATIC_FLOW

    veh = mavpin.load_vehicle("quad_fixed_wing", drag=True)
    # the printed forms have the thesis's static rotors: the bundled momentum rotors set static
    veh = replace(veh, rotors=tuple(replace(r, flow=STATIC_FLOW) for r in veh.rotors))
    p = cf.WinglessParams.from_vehicle(veh)
    q, v = pin.neutral(veh.model), np.zeros(veh.model.nv)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.1, 0.15, -0.2)).coeffs()
    v[:6] = [14.0, 1.0, 1.5, 0.4, -0.6, 0.2]  # forward flight, some sideslip and rotation
    for k, r in enumerate(veh.body_rotors):
        j = veh.model.joints[r.joint_id]
        q[j.idx_q:j.idx_q + 2] = [np.cos(k), np.sin(k)]
        v[j.idx_v] = r.direction * (600.0 + 50 * k)
    qdd = np.array([1500.0, -800.0, 0.0, 300.0])
    ref = motion_from_pin(hybrid_dynamics(veh, q, v, qdd)[0])
    A = frame_wrenches(veh, q, v)
    wings = [(w.placement, np.zeros((6, 6))) for w in veh.wings]
    A_w = [A[f"wing:{w.name}"] for w in veh.wings]
    assert all(w.parent_joint_id == 1 for w in veh.wings) and not veh.body_drag
    R, V, th, thd = p.state_from_pin(q, v)
    thdd = np.array([r.direction * qdd[r.idx_v - 6] for r in p.rotors])
    Vd = tf.fixed_wing_acceleration(p, wings, A_w, R, V, th, thd, thdd)
    assert accel_error(Vd, ref, 0.3) < 1e-10
    # the aerodynamic wrenches matter here (the test could fail): without them, off by > 1e-2
    assert accel_error(cf.body_acceleration(p, R, V, th, thd, thdd), ref, 0.3) > 1e-2


# -- the standard quadrotor on the bundled phantom2 ------------------------------------------------

def test_3_3_29_and_3_3_31_on_the_bundled_phantom2():
    """phantom2 is the §3.3.1 quadrotor (Table 4.1, disc rotors): 3.3.29 with the transpose and the
    corrected 3.3.31 are exact against Pinocchio; numpy and CasADi agree."""
    import mavpin
    from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics, rotor_torques
    from mavpin.spatial import motion_from_pin
    from test_closed_form_bundled import random_pin_state

    D, KL, KD = 0.175, 3.8305e-6, 2.2518e-8
    veh = mavpin.load_vehicle("phantom2", drag=False)
    p = cf.WinglessParams.from_vehicle(veh)
    I_rz = float(p.rotors[0].G[2, 2])
    rng = np.random.default_rng(42)
    q, v = random_pin_state(veh, rng)
    qdd = rng.normal(size=4) * 3000
    a_pin, tau_j = hybrid_dynamics(veh, q, v, qdd)
    ref = motion_from_pin(a_pin)
    R, V, th, thd = p.state_from_pin(q, v)
    thdd = np.array([r.direction * qdd[r.idx_v - 6] for r in p.rotors])
    assert accel_error(tf.quadrotor_3329(p, R, V, thd, thdd, D, KL, KD, I_rz), ref, D) < 1e-10
    assert accel_error(tf.quadrotor_3329(p, R, V, thd, thdd, D, KL, KD, I_rz, printed_gyro=True), ref, D) > 1e-3
    Rm, km = p.rotors[0].resistance, p.rotors[0].torque_constant
    u_ref = Rm / km * rotor_torques(veh, np.concatenate([np.zeros(6), tau_j])) + km * thd
    u = tf.quadrotor_motor_voltages_3331(Rm, km, KD, I_rz, ref, thd, theta_ddot=thdd)
    np.testing.assert_allclose(u, u_ref, rtol=1e-10)
    np.testing.assert_allclose(cf.wingless_motor_voltages(p, cf.wingless_rotor_torques(p, R, V, ref, th, thd, thdd), thd), u_ref, rtol=1e-10)
    # CasADi: same numbers
    syms = [ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6), ca.SX.sym("thd", 4), ca.SX.sym("thdd", 4)]
    f = ca.Function("f", syms, [tf.quadrotor_3329(p, *syms, D, KL, KD, I_rz),
                                tf.quadrotor_3330(p, syms[0], syms[1], syms[2], D, KL, KD),
                                tf.quadrotor_motor_voltages_3331(Rm, km, KD, I_rz, syms[1], syms[2], syms[3])])
    a, b, c = (np.array(x).ravel() for x in f(R, V, thd, thdd))
    np.testing.assert_allclose(a, tf.quadrotor_3329(p, R, V, thd, thdd, D, KL, KD, I_rz), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, tf.quadrotor_3330(p, R, V, thd, D, KL, KD), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c, tf.quadrotor_motor_voltages_3331(Rm, km, KD, I_rz, V, thd, thdd), rtol=1e-12)
