"""Thesis eq. 3.1.12 (generic wingless MAV, hybrid form) against Pinocchio, numpy and CasADi.

Random vehicles (random axes, axis offsets q_i ≠ 0, non-axisymmetric unbalanced rotors, body
COM off the body origin, anisotropic K_l, K_d) are generated as URDF text and loaded by
Pinocchio; the reference is RNEA/CRBA with the rotor thrust wrenches as external forces.
"""
import casadi as ca
import numpy as np
import pytest

from mavpin.dynamics import closed_form as cf
from test_closed_form_vehicles import pin_hybrid, random_state, random_vehicle

RTOL = 1e-10


def _rel(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


@pytest.mark.parametrize("seed", range(8))
def test_eq_3_1_12_is_exact_on_random_vehicles(seed):
    veh = random_vehicle(seed)
    rng = np.random.default_rng(1000 + seed)
    for _ in range(3):
        state = random_state(rng, veh.params.n_rotors)
        Vd, tau = cf.wingless_hybrid_dynamics(veh.params, *state)
        Vd_ref, tau_ref = pin_hybrid(veh, *state)
        assert _rel(Vd, Vd_ref) < RTOL
        assert _rel(tau, tau_ref) < RTOL  # eq. 3.1.6 with B_i of eq. 3.1.4


def test_eq_3_1_12_with_massless_rotors_and_drag_wrench():
    """Massless rotors (G_i = 0) mixed with rotor bodies; a body drag wrench D_b."""
    rng = np.random.default_rng(5)
    from test_closed_form_vehicles import make_vehicle, random_body, random_rotor
    rotors = [random_rotor(rng, i, massless=(i % 2 == 0)) for i in range(5)]
    veh = make_vehicle(random_body(rng), rotors)
    D_b = rng.normal(size=6)
    state = random_state(rng, 5)
    Vd = cf.body_acceleration(veh.params, *state, D_b=D_b)
    Vd_ref, _ = pin_hybrid(veh, *state, body_wrench=D_b)
    assert _rel(Vd, Vd_ref) < RTOL
    # and "ignore_drag" removes exactly that wrench
    Vd0 = cf.body_acceleration(veh.params, *state, D_b=D_b, assume=[cf.IGNORE_DRAG])
    assert _rel(Vd0, pin_hybrid(veh, *state)[0]) < RTOL
    assert _rel(Vd0, Vd_ref) > 1e-3


@pytest.mark.parametrize("seed", [0, 3])
def test_casadi_evaluates_to_the_numpy_result(seed):
    veh = random_vehicle(seed)
    n = veh.params.n_rotors
    R, V = ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6)
    th, thd, thdd, D = (ca.SX.sym(s, k) for s, k in (("th", n), ("thd", n), ("thdd", n), ("D", 6)))
    Vd, tau = cf.wingless_hybrid_dynamics(veh.params, R, V, th, thd, thdd, D_b=D)
    assert isinstance(Vd, ca.SX) and Vd.shape == (6, 1) and tau.shape == (n, 1)
    f = ca.Function("hybrid", [R, V, th, thd, thdd, D], [Vd, tau])
    rng = np.random.default_rng(7 + seed)
    for _ in range(2):
        state = random_state(rng, n)
        D_b = rng.normal(size=6)
        a, b = (np.array(x).ravel() for x in f(*state, D_b))
        Vd_np, tau_np = cf.wingless_hybrid_dynamics(veh.params, *state, D_b=D_b)
        assert _rel(a, Vd_np) < 1e-12 and _rel(b, tau_np) < 1e-12
        Vd_ref, tau_ref = pin_hybrid(veh, *state, body_wrench=D_b)
        assert _rel(a, Vd_ref) < RTOL and _rel(b, tau_ref) < RTOL


def test_casadi_dm_inputs_give_dm():
    veh = random_vehicle(2)
    state = random_state(np.random.default_rng(3), veh.params.n_rotors)
    Vd = cf.body_acceleration(veh.params, *(ca.DM(np.asarray(s)) for s in state))
    assert isinstance(Vd, ca.DM)
    assert _rel(np.array(Vd).ravel(), cf.body_acceleration(veh.params, *state)) < 1e-12


def test_casadi_derivative_matches_finite_difference():
    """The symbolic form is differentiable (series branch of exp6 at θ = 0 included)."""
    veh = random_vehicle(4, n=3)
    th = ca.SX.sym("th", 3)
    rng = np.random.default_rng(9)
    R, V, _, thd, thdd = random_state(rng, 3)
    Vd = cf.body_acceleration(veh.params, R, V, th, thd, thdd)
    J = ca.Function("J", [th], [ca.jacobian(Vd, th)])
    for th0 in (np.zeros(3), np.array([0.4, -1.0, 2.5])):
        h = 1e-6
        fd = np.column_stack([(cf.body_acceleration(veh.params, R, V, th0 + h * e, thd, thdd)
                               - cf.body_acceleration(veh.params, R, V, th0 - h * e, thd, thdd)) / (2 * h)
                              for e in np.eye(3)])
        np.testing.assert_allclose(np.array(J(th0)), fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_motor_voltages_eq_3_1_22():
    veh = random_vehicle(6, n=2)
    p = veh.params
    rotors = [cf.RotorParams(r.name, r.M, r.S, r.G, r.C, resistance=0.2 + i, torque_constant=0.01 * (i + 1))
              for i, r in enumerate(p.rotors)]
    p2 = cf.WinglessParams.make(p.G_b, rotors, p.gravity_world)
    state = random_state(np.random.default_rng(1), 2)
    _, tau = cf.wingless_hybrid_dynamics(p2, *state)
    _, tau_ref = pin_hybrid(veh, *state)
    u = cf.wingless_motor_voltages(p2, tau, state[3])
    expected = [(0.2 + i) / (0.01 * (i + 1)) * tau_ref[i] + 0.01 * (i + 1) * state[3][i] for i in range(2)]
    np.testing.assert_allclose(u, expected, rtol=1e-10)
    with pytest.raises(ValueError, match="has no motor"):
        cf.wingless_motor_voltages(p, tau, state[3])


def test_bad_inputs_are_named():
    veh = random_vehicle(1, n=2)
    state = random_state(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="unknown assumption.*parallel_axis"):
        cf.body_acceleration(veh.params, *state, assume=["parallel_axis"])
    r = veh.params.rotors[0]
    with pytest.raises(ValueError, match="rotor 0.*not a pure rotation"):
        cf.WinglessParams.make(veh.params.G_b, [cf.RotorParams(r.name, r.M, 2 * r.S, r.G, r.C)])


def test_casadi_mx_symbols_work_too():
    veh = random_vehicle(0, n=3)
    syms = [ca.MX.sym("R", 3, 3), ca.MX.sym("V", 6)] + [ca.MX.sym(s, 3) for s in ("th", "thd", "thdd")]
    f = ca.Function("f", syms, list(cf.wingless_hybrid_dynamics(veh.params, *syms)))
    state = random_state(np.random.default_rng(0), 3)
    Vd_ref, tau_ref = pin_hybrid(veh, *state)
    Vd, tau = (np.array(x).ravel() for x in f(*state))
    assert _rel(Vd, Vd_ref) < RTOL and _rel(tau, tau_ref) < RTOL


def test_from_vehicle_on_the_shared_random_urdf_vehicles(tmp_path):
    """Random mavpin URDF vehicles of tests/random_vehicles.py (loaded by mavpin.load_vehicle) whose
    rotors all sit on the body: massless frame rotors, direction = −1, offset placements."""
    import mavpin
    from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics, rotor_torques
    from mavpin.spatial import motion_from_pin
    from random_vehicles import write_random_vehicles
    from test_closed_form_bundled import random_pin_state

    checked = 0
    for path in write_random_vehicles(tmp_path, 40, seed=123):
        veh = mavpin.load_vehicle(path, drag=False)
        try:
            p = cf.WinglessParams.from_vehicle(veh)
        except ValueError as e:
            assert "not directly on the body" in str(e) or "is not on the body" in str(e)
            continue
        rng = np.random.default_rng(checked)
        q, v = random_pin_state(veh, rng)
        w = rng.uniform(300, 900, len(veh.input_rotors))
        qdd = rng.normal(size=veh.model.nv - 6) * 2000
        a_pin, tau_j = hybrid_dynamics(veh, q, v, qdd, omega_inputs=w)
        R, V, th, thd = p.state_from_pin(q, v, omega_inputs=w)
        thdd = np.array([0.0 if r.idx_v is None else r.direction * qdd[r.idx_v - 6] for r in p.rotors])
        Vd, tau = cf.wingless_hybrid_dynamics(p, R, V, th, thd, thdd)
        assert _rel(Vd, motion_from_pin(a_pin)) < RTOL
        body = [k for k, r in enumerate(p.rotors) if r.idx_v is not None]
        tau_ref = rotor_torques(veh, np.concatenate([np.zeros(6), tau_j]))
        np.testing.assert_allclose(tau[body], tau_ref, rtol=1e-10, atol=1e-12)
        checked += 1
    assert checked >= 3


def _pin_forward(veh, R_sb, V_b, th, thd, tau):
    """Pinocchio ABA with the thrust wrenches; rotor joint torques ``tau`` (direction +1)."""
    import pinocchio as pin
    from mavpin import lie
    from mavpin.spatial import force_to_pin, motion_from_pin, motion_to_pin

    m = veh.model
    q, v, tq = pin.neutral(m), np.zeros(m.nv), np.zeros(m.nv)
    q[3:7] = pin.Quaternion(np.asarray(R_sb)).coeffs()
    v[:6] = motion_to_pin(V_b)
    fext = pin.StdVec_Force()
    for _ in range(m.njoints):
        fext.append(pin.Force.Zero())
    idx = []
    for i, rs in enumerate(veh.rotors):
        jm = m.joints[m.getJointId(f"j{i}")]
        q[jm.idx_q:jm.idx_q + 2] = [np.cos(th[i]), np.sin(th[i])]
        v[jm.idx_v], tq[jm.idx_v] = thd[i], tau[i]
        F = lie.transform_wrench(rs.C * thd[i] ** 2, lie.se3(np.eye(3), rs.q))
        fext[m.getJointId(f"j{i}")] = pin.Force(force_to_pin(F))
        idx.append(jm.idx_v)
    a = pin.aba(m, m.createData(), q, v, tq, fext)
    return motion_from_pin(a[:6]), a[idx]


@pytest.mark.parametrize("seed", range(4))
def test_forward_dynamics_from_torques_and_voltages(seed):
    """§3.1.5 state-space form against Pinocchio ABA; voltages through eq. 3.1.22."""
    veh = random_vehicle(seed)
    n = veh.params.n_rotors
    rng = np.random.default_rng(50 + seed)
    R, V, th, thd, _ = random_state(rng, n)
    tau = rng.normal(size=n) * 0.05
    Vd_ref, thdd_ref = _pin_forward(veh, R, V, th, thd, tau)
    Vd, thdd = cf.wingless_forward_dynamics(veh.params, R, V, th, thd, tau=tau)
    assert _rel(Vd, Vd_ref) < RTOL and _rel(thdd, thdd_ref) < RTOL
    # hybrid dynamics at the resulting θ̈ gives back the torques
    assert _rel(cf.wingless_hybrid_dynamics(veh.params, R, V, th, thd, thdd)[1], tau) < RTOL
    rotors = [cf.RotorParams(r.name, r.M, r.S, r.G, r.C, resistance=0.2, torque_constant=0.01) for r in veh.params.rotors]
    p = cf.WinglessParams.make(veh.params.G_b, rotors, veh.params.gravity_world)
    u = cf.wingless_motor_voltages(p, tau, thd)
    Vd_u, thdd_u = cf.wingless_forward_dynamics(p, R, V, th, thd, u=u)
    assert _rel(Vd_u, Vd_ref) < RTOL and _rel(thdd_u, thdd_ref) < RTOL
    syms = [ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6)] + [ca.SX.sym(s, n) for s in ("th", "thd", "u")]
    f = ca.Function("f", syms, list(cf.wingless_forward_dynamics(p, *syms[:4], u=syms[4])))
    a, b = (np.array(x).ravel() for x in f(R, V, th, thd, u))
    assert _rel(a, Vd_ref) < RTOL and _rel(b, thdd_ref) < RTOL


def test_forward_dynamics_needs_rotor_inertia_and_one_input():
    veh = random_vehicle(1, n=2)
    R, V, th, thd, _ = random_state(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="exactly one of tau"):
        cf.wingless_forward_dynamics(veh.params, R, V, th, thd)
    r = veh.params.rotors[0]
    p = cf.WinglessParams.make(veh.params.G_b, [cf.RotorParams("m0", r.M, r.S, np.zeros((6, 6)), r.C)])
    with pytest.raises(ValueError, match=r"rotors \['m0'\] have no axial inertia"):
        cf.wingless_forward_dynamics(p, R, V, th[:1], thd[:1], tau=[0.0])
