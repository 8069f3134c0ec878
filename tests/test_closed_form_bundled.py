"""Eq. 3.1.12 on the bundled wingless vehicles, built by ``WinglessParams.from_vehicle``, against
``mavpin.dynamics.pinocchio_dynamics.hybrid_dynamics`` (RNEA/CRBA with the rotor wrenches)."""
import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.dynamics import closed_form as cf
from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics, rotor_torques
from mavpin.spatial import motion_from_pin

WINGLESS = ["phantom2", "quad_x", "hexarotor", "octorotor"]


def random_pin_state(vehicle, rng):
    """Random q (pose, rotor angles), v (body twist ~ 2 rad/s, 5 m/s; rotor speeds 300–900 rad/s)."""
    q = pin.randomConfiguration(vehicle.model, -np.ones(vehicle.model.nq), np.ones(vehicle.model.nq))
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3))).coeffs()
    v = np.zeros(vehicle.model.nv)
    v[:3], v[3:6] = rng.normal(size=3) * 5, rng.normal(size=3) * 2
    for r in vehicle.body_rotors:
        j = vehicle.model.joints[r.joint_id]
        v[j.idx_v] = r.direction * rng.uniform(300, 900)
        if j.nq == 2:
            a = rng.uniform(-np.pi, np.pi)
            q[j.idx_q:j.idx_q + 2] = [np.cos(a), np.sin(a)]
    return q, v


@pytest.mark.parametrize("name", WINGLESS)
def test_eq_3_1_12_on_bundled_vehicle_with_rotor_bodies(name):
    veh = mavpin.load_vehicle(name, rotors="bodies", drag=False)
    p = cf.WinglessParams.from_vehicle(veh)
    assert p.n_rotors == veh.n_rotors and all(r.G[5, 5] > 0 for r in p.rotors)
    rng = np.random.default_rng(sum(map(ord, name)))
    for _ in range(3):
        q, v = random_pin_state(veh, rng)
        qdd = rng.normal(size=veh.model.nv - 6) * 2000
        a_pin, tau_j = hybrid_dynamics(veh, q, v, qdd)
        R, V, th, thd = p.state_from_pin(q, v)
        thdd = np.array([r.direction * qdd[r.idx_v - 6] for r in p.rotors])
        Vd, tau = cf.wingless_hybrid_dynamics(p, R, V, th, thd, thdd)
        ref = motion_from_pin(a_pin)
        assert np.linalg.norm(Vd - ref) < 1e-10 * np.linalg.norm(ref)
        tau_ref = rotor_torques(veh, np.concatenate([np.zeros(6), tau_j]))
        np.testing.assert_allclose(tau, tau_ref, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("mode", ["lumped", "ignored"])
def test_eq_3_1_12_on_bundled_vehicle_with_input_rotors(mode):
    veh = mavpin.load_vehicle("hexarotor", rotors=mode, drag=False)
    p = cf.WinglessParams.from_vehicle(veh)
    assert all(np.abs(r.G).max() == 0 for r in p.rotors)
    rng = np.random.default_rng(3)
    q, v = random_pin_state(veh, rng)
    w = rng.uniform(300, 900, veh.n_rotors)
    a_pin, _ = hybrid_dynamics(veh, q, v, np.zeros(veh.model.nv - 6), omega_inputs=w)
    R, V, th, thd = p.state_from_pin(q, v, omega_inputs=w)
    Vd = cf.body_acceleration(p, R, V, th, thd, np.zeros(veh.n_rotors))
    ref = motion_from_pin(a_pin)
    assert np.linalg.norm(Vd - ref) < 1e-10 * np.linalg.norm(ref)
    # rotors ignored/lumped: the Table 3.1 form (3.1.21) is the exact model of this Pinocchio model
    Vd21 = cf.body_acceleration(p, R, V, th, thd, np.zeros(veh.n_rotors), assume=cf.TABLE_3_1)
    assert np.linalg.norm(Vd21 - ref) < 1e-10 * np.linalg.norm(ref)


@pytest.mark.parametrize("name", WINGLESS)
def test_casadi_on_bundled_vehicle(name):
    veh = mavpin.load_vehicle(name, drag=False)
    p = cf.WinglessParams.from_vehicle(veh)
    n = p.n_rotors
    syms = [ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6)] + [ca.SX.sym(s, n) for s in ("th", "thd", "thdd")]
    f = ca.Function("f", syms, list(cf.wingless_hybrid_dynamics(p, *syms)))
    rng = np.random.default_rng(0)
    q, v = random_pin_state(veh, rng)
    qdd = rng.normal(size=n) * 2000
    R, V, th, thd = p.state_from_pin(q, v)
    thdd = np.array([r.direction * qdd[r.idx_v - 6] for r in p.rotors])
    a_pin, _ = hybrid_dynamics(veh, q, v, qdd)
    Vd = np.array(f(R, V, th, thd, thdd)[0]).ravel()
    assert np.linalg.norm(Vd - motion_from_pin(a_pin)) < 1e-10 * np.linalg.norm(a_pin)


def test_from_vehicle_rejects_rotors_on_tilt_joints():
    with pytest.raises(ValueError, match="tiltrotor.*not directly on the body"):
        cf.WinglessParams.from_vehicle(mavpin.load_vehicle("tiltrotor"))


def test_state_from_pin_names_missing_input_speeds():
    veh = mavpin.load_vehicle("quad_x", rotors="lumped")
    p = cf.WinglessParams.from_vehicle(veh)
    with pytest.raises(ValueError, match="omega_inputs has 2 entries; 4 rotors take their speed as an input"):
        p.state_from_pin(veh.neutral(), np.zeros(veh.model.nv), omega_inputs=[1.0, 2.0])


@pytest.mark.parametrize("name", ["phantom2", "octorotor"])
def test_forward_dynamics_from_voltages_on_bundled_vehicle(name):
    """§3.1.5 state-space form against pinocchio_dynamics.forward_dynamics: voltages → (V̇_b, θ̈) on
    phantom2 (it has motors), motor torques → (V̇_b, θ̈) on the octorotor (no motors declared)."""
    from mavpin.dynamics.pinocchio_dynamics import forward_dynamics

    veh = mavpin.load_vehicle(name, drag=False)
    p = cf.WinglessParams.from_vehicle(veh)
    rng = np.random.default_rng(7)
    q, v = random_pin_state(veh, rng)
    R, V, th, thd = p.state_from_pin(q, v)
    tau = np.zeros(veh.model.nv)
    if name == "phantom2":
        u = np.array([r.torque_constant * w for r, w in zip(p.rotors, thd)]) + rng.uniform(0.5, 3.0, p.n_rotors)
        Vd, thdd = cf.wingless_forward_dynamics(p, R, V, th, thd, u=u)
        for r, ui, w in zip(p.rotors, u, thd):
            tau[r.idx_v] = r.direction * r.torque_constant / r.resistance * (ui - r.torque_constant * w)
    else:
        tau_r = rng.uniform(0.0, 0.05, p.n_rotors)
        Vd, thdd = cf.wingless_forward_dynamics(p, R, V, th, thd, tau=tau_r)
        for r, t in zip(p.rotors, tau_r):
            tau[r.idx_v] = r.direction * t
    a = forward_dynamics(veh, q, v, tau)
    assert np.linalg.norm(Vd - motion_from_pin(a[:6])) < 1e-10 * np.linalg.norm(a[:6])
    thdd_ref = np.array([r.direction * a[r.idx_v] for r in p.rotors])
    np.testing.assert_allclose(thdd, thdd_ref, rtol=1e-10, atol=1e-10 * np.abs(thdd_ref).max())
