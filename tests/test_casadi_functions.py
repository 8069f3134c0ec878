"""CasADi factories of the recursive closed form: names, jacobians vs Pinocchio, state derivative.

Jacobians are checked against Pinocchio's analytical ABA derivatives
(``pin.computeABADerivatives``, tangent-space columns: position, local rotation ``δω`` with
``R → R e^{[δω]}``, joint angles) and against central finite differences of Pinocchio's ABA with
the speed-dependent rotor wrenches (which ``computeABADerivatives`` does not differentiate).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.dynamics import casadi_functions as cf
from mavpin.dynamics import pinocchio_dynamics as pd
from mavpin.dynamics.recursive import TreeDynamics
from mavpin.lie import skew
from random_vehicles import random_vehicle, write_random_vehicles


@pytest.fixture(scope="module")
def vehicles(tmp_path_factory):
    paths = write_random_vehicles(tmp_path_factory.mktemp("rv_casadi"), 6, 99)
    return [mavpin.load_vehicle(p, drag=False) for p in paths]  # rotors only: factories without hooks


def _random_state(tree, rng):
    R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
    return (R, rng.normal(size=6), rng.uniform(-2, 2, tree.n), rng.normal(size=tree.n) * 2,
            rng.normal(size=tree.n) * 0.1)


def _swap(x):
    """Thesis (ω, v) ↔ Pinocchio (v, ω) on the first axis's first six entries."""
    return np.concatenate([x[3:6], x[0:3], x[6:]])


def test_names_and_shapes(vehicles):
    tree = TreeDynamics.from_vehicle(vehicles[1])
    f = cf.forward_dynamics_function(tree, attitude="quaternion", fext_input=True)
    expected = ["quat_sb", "V_b", "theta", "theta_dot", "tau"] + (["omega_in"] if tree.n_inputs else []) + ["F_ext"]
    assert f.name_in() == expected and f.name_out() == ["V_b_dot", "theta_ddot"]
    assert f.size_in("F_ext") == (6, tree.n + 1) and f.size_out("theta_ddot") == (tree.n, 1)
    assert cf.hybrid_dynamics_function(tree).name_out() == ["V_b_dot", "tau"]
    assert cf.inverse_dynamics_function(tree).name_out() == ["F_b", "tau"]
    with pytest.raises(ValueError, match="attitude"):
        cf.forward_dynamics_function(tree, attitude="euler")
    with pytest.raises(ValueError, match="control"):
        cf.state_derivative_function(tree, control="voltage")


def test_quaternion_input_matches_rotation_and_is_normalised(vehicles):
    tree = TreeDynamics.from_vehicle(vehicles[2])
    rng = np.random.default_rng(1)
    R, V, th, thd, tau = _random_state(tree, rng)
    om = rng.uniform(300, 900, tree.n_inputs)
    quat = pin.Quaternion(R).coeffs()  # (x, y, z, w)
    fq = cf.forward_dynamics_function(tree, attitude="quaternion")
    ref = np.concatenate(tree.forward(R, V, th, thd, tau, om))
    rest = [V, th, thd, tau] + ([om] if tree.n_inputs else [])
    for scale in (1.0, 3.7):
        got = np.concatenate([np.array(o).ravel() for o in fq.call([scale * quat] + rest)])
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-10)


def test_jacobians_match_pinocchio_aba_derivatives():
    """d(V̇_b, θ̈)/d(attitude, θ, V_b, θ̇, τ) vs pin.computeABADerivatives with constant fext."""
    rng = np.random.default_rng(7)
    for k in range(4):
        model = pin.buildModelFromXML(random_vehicle(rng, f"jac{k}"), pin.JointModelFreeFlyer())
        data = model.createData()
        tree = TreeDynamics.from_model(model)
        f = cf.forward_dynamics_function(tree, fext_input=True)
        R, V, th, thd, tau = _random_state(tree, rng)
        F = rng.normal(size=(6, tree.n + 1))
        q, v = tree.state_to_pin(rng.normal(size=3), R, V, th, thd)
        fext = pin.StdVec_Force()
        fext.append(pin.Force.Zero())
        for c in range(tree.n + 1):
            fext.append(pin.Force(np.concatenate([F[3:, c], F[:3, c]])))
        tau_pin = np.concatenate([np.zeros(6), tau])
        ddq_dq, ddq_dv, ddq_dtau = pin.computeABADerivatives(model, data, q, v, tau_pin, fext)
        args = dict(R_sb=R, V_b=V, theta=th, theta_dot=thd, tau=tau, F_ext=F)
        jac = f.jacobian()  # d(outputs)/d(inputs), CasADi's naming "jac_<out>_<in>"
        J = jac(**args, out_V_b_dot=0, out_theta_ddot=0)

        def block(inp):  # rows: pin-ordered outputs (v̇, ω̇, θ̈); columns: the input's entries
            return _swap(np.vstack([np.array(J[f"jac_V_b_dot_{inp}"]), np.array(J[f"jac_theta_ddot_{inp}"])]))

        d_dR = block("R_sb")  # columns: vec(R) column-major
        rot = np.column_stack([d_dR @ (R @ skew(e)).ravel(order="F") for e in np.eye(3)])
        np.testing.assert_allclose(rot, ddq_dq[:, 3:6], rtol=1e-9, atol=1e-9 * np.abs(ddq_dq).max())
        assert np.abs(ddq_dq[:, 0:3]).max() < 1e-9 * np.abs(ddq_dq).max()  # no position dependence
        np.testing.assert_allclose(block("theta"), ddq_dq[:, 6:], rtol=1e-9,
                                   atol=1e-9 * np.abs(ddq_dq).max())
        d_dv = np.column_stack([block("V_b")[:, 3:6], block("V_b")[:, 0:3], block("theta_dot")])
        np.testing.assert_allclose(d_dv, ddq_dv, rtol=1e-9, atol=1e-9 * np.abs(ddq_dv).max())
        np.testing.assert_allclose(block("tau"), ddq_dtau[:, 6:], rtol=1e-9,
                                   atol=1e-9 * np.abs(ddq_dtau).max())


def test_inverse_jacobians_match_pinocchio_rnea_derivatives():
    """d(F_b, τ)/d(attitude, θ, V_b, θ̇, V̇_b, θ̈) vs pin.computeRNEADerivatives with constant fext."""
    rng = np.random.default_rng(8)
    for k in range(3):
        model = pin.buildModelFromXML(random_vehicle(rng, f"rnea{k}"), pin.JointModelFreeFlyer())
        data = model.createData()
        tree = TreeDynamics.from_model(model)
        f = cf.inverse_dynamics_function(tree, fext_input=True)
        R, V, th, thd, _ = _random_state(tree, rng)
        Vd, qdd, F = rng.normal(size=6), rng.normal(size=tree.n), rng.normal(size=(6, tree.n + 1))
        q, v = tree.state_to_pin(rng.normal(size=3), R, V, th, thd)
        fext = pin.StdVec_Force()
        fext.append(pin.Force.Zero())
        for c in range(tree.n + 1):
            fext.append(pin.Force(np.concatenate([F[3:, c], F[:3, c]])))
        a = np.concatenate([Vd[3:6], Vd[0:3], qdd])
        dtau_dq, dtau_dv, dtau_da = pin.computeRNEADerivatives(model, data, q, v, a, fext)
        J = f.jacobian()(R_sb=R, V_b=V, theta=th, theta_dot=thd, V_b_dot=Vd, theta_ddot=qdd, F_ext=F,
                         out_F_b=0, out_tau=0)

        def block(inp):  # rows in Pinocchio order: free-flyer wrench (f, τ), then joint torques
            return _swap(np.vstack([np.array(J[f"jac_F_b_{inp}"]), np.array(J[f"jac_tau_{inp}"])]))

        def pin_cols(b6, bn):  # thesis (ω, v)-ordered columns → Pinocchio (v, ω), then joints
            return np.column_stack([b6[:, 3:6], b6[:, 0:3], bn])

        scale = max(np.abs(dtau_dq).max(), np.abs(dtau_dv).max(), 1.0)
        rot = np.column_stack([block("R_sb") @ (R @ skew(e)).ravel(order="F") for e in np.eye(3)])
        np.testing.assert_allclose(rot, dtau_dq[:, 3:6], rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(block("theta"), dtau_dq[:, 6:], rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(pin_cols(block("V_b"), block("theta_dot")), dtau_dv, rtol=1e-9,
                                   atol=1e-9 * scale)
        M = pin_cols(block("V_b_dot"), block("theta_ddot"))
        np.testing.assert_allclose(M, np.triu(dtau_da) + np.triu(dtau_da, 1).T, rtol=1e-9,
                                   atol=1e-9 * np.abs(M).max())


def test_jacobians_match_finite_differences_of_pinocchio_with_rotors(vehicles):
    """Rotor wrenches C_i θ̇_i² depend on θ̇ and omega_in: central differences of pin ABA."""
    rng = np.random.default_rng(11)
    for vehicle in vehicles[:4]:
        tree = TreeDynamics.from_vehicle(vehicle)
        f = cf.forward_dynamics_function(tree)
        R, V, th, _, tau = _random_state(tree, rng)
        thd = rng.normal(size=tree.n)
        for r in vehicle.body_rotors:
            thd[r.joint_id - 2] = r.direction * rng.uniform(300, 900)
        om = rng.uniform(300, 900, tree.n_inputs)
        p = rng.normal(size=3)
        names = ["theta_dot"] + (["omega_in"] if tree.n_inputs else [])
        J = f.jacobian()(R_sb=R, V_b=V, theta=th, theta_dot=thd, tau=tau,
                         **({"omega_in": om} if tree.n_inputs else {}),
                         out_V_b_dot=0, out_theta_ddot=0)

        def aba(thd_, om_):
            q, v = tree.state_to_pin(p, R, V, th, thd_)
            a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), om_)
            return _swap(a)  # thesis order (V̇_b, θ̈)

        for name in names:
            x0 = thd if name == "theta_dot" else om
            got = np.vstack([np.array(J[f"jac_V_b_dot_{name}"]), np.array(J[f"jac_theta_ddot_{name}"])])
            fd = np.empty_like(got)
            for i in range(x0.size):
                h = 1e-4 * max(1.0, abs(x0[i]))  # quadratic in speeds: roundoff-limited
                xp, xm = x0.copy(), x0.copy()
                xp[i] += h
                xm[i] -= h
                ap = aba(xp, om) if name == "theta_dot" else aba(thd, xp)
                am = aba(xm, om) if name == "theta_dot" else aba(thd, xm)
                fd[:, i] = (ap - am) / (2 * h)
            np.testing.assert_allclose(got, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_hybrid_and_inverse_functions_are_consistent_with_forward(vehicles):
    """forward(τ) → θ̈; hybrid(θ̈) returns τ and the same V̇_b; inverse gives F_b = 0."""
    rng = np.random.default_rng(5)
    for vehicle in vehicles:
        tree = TreeDynamics.from_vehicle(vehicle)
        R, V, th, thd, tau = _random_state(tree, rng)
        om = [rng.uniform(300, 900, tree.n_inputs)] if tree.n_inputs else []
        Vd, qdd = (np.array(o).ravel() for o in cf.forward_dynamics_function(tree).call([R, V, th, thd, tau] + om))
        Vh, tau_h = (np.array(o).ravel() for o in cf.hybrid_dynamics_function(tree).call([R, V, th, thd, qdd] + om))
        F_b, tau_i = (np.array(o).ravel() for o in
                      cf.inverse_dynamics_function(tree).call([R, V, th, thd, Vd, qdd] + om))
        scale = max(1.0, np.abs(Vd).max())
        np.testing.assert_allclose(Vh, Vd, atol=1e-10 * scale)
        np.testing.assert_allclose(tau_h, tau, atol=1e-10 * max(1.0, np.abs(qdd).max()))
        np.testing.assert_allclose(tau_i, tau, atol=1e-10 * max(1.0, np.abs(qdd).max()))
        assert np.abs(F_b).max() < 1e-9 * scale


def test_state_derivative_matches_pinocchio_kinematics(vehicles):
    """ẋ: ṗ and q̇ equal d/dt of pin.integrate(q, v t) at t = 0; (V̇_b, θ̈) the forward dynamics."""
    vehicle = vehicles[3]
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(8)
    R, V, th, thd, tau = _random_state(tree, rng)
    om = [rng.uniform(300, 900, tree.n_inputs)] if tree.n_inputs else []
    p = rng.normal(size=3)
    q, v = tree.state_to_pin(p, R, V, th, thd)
    x = np.concatenate([q[0:7], V, th, thd])
    xd = np.array(cf.state_derivative_function(tree).call([x, tau] + om)[0]).ravel()
    h = 1e-6
    dq = (pin.integrate(vehicle.model, q, v * h) - pin.integrate(vehicle.model, q, -v * h)) / (2 * h)
    np.testing.assert_allclose(xd[0:7], dq[0:7], rtol=1e-7, atol=1e-8)
    a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), *om)
    ref = _swap(a)
    np.testing.assert_allclose(xd[7:13], ref[0:6], atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(xd[13:13 + tree.n], thd, atol=0)
    np.testing.assert_allclose(xd[13 + tree.n:], ref[6:], atol=1e-10 * np.abs(ref).max())
    # acceleration control: hybrid form, joint torques as a second output
    xa, tau_a = (np.array(o).ravel() for o in
                 cf.state_derivative_function(tree, control="acceleration").call([x, ref[6:]] + om))
    np.testing.assert_allclose(xa, xd, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_allclose(tau_a, tau, atol=1e-10 * np.abs(ref).max())


def test_rk4_matches_fine_pinocchio_integration(vehicles):
    """RK4 of the closed-form ẋ is fourth order and agrees with a fine Pinocchio integration
    (ABA + ``pin.integrate`` on the configuration manifold, explicit Euler, 2000 steps)."""
    vehicle = vehicles[0]
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(9)
    R, V, th, thd, tau = _random_state(tree, rng)
    om = [rng.uniform(300, 900, tree.n_inputs)] if tree.n_inputs else []
    x0 = np.concatenate([np.zeros(3), pin.Quaternion(R).coeffs(), V, th, thd])
    f = cf.state_derivative_function(tree)
    T = 0.05
    step = {s: np.array(cf.rk4_function(f, T, steps=s).call([x0, tau] + om)[0]).ravel()
            for s in (2, 4, 16)}
    e2, e4 = (np.abs(step[s] - step[16]).max() for s in (2, 4))
    assert e4 < e2 / 8  # fourth order: ≈ 16× smaller per halving
    assert abs(np.linalg.norm(step[16][3:7]) - 1.0) < 1e-12
    q, v = tree.state_to_pin(np.zeros(3), R, V, th, thd)
    n_steps = 2000
    dt = T / n_steps
    tau_pin = np.concatenate([np.zeros(6), tau])
    for _ in range(n_steps):
        a = pd.forward_dynamics(vehicle, q, v, tau_pin, *om)
        q = pin.integrate(vehicle.model, q, v * dt)
        v = v + a * dt
    st = tree.state_from_pin(q, v)
    ref = np.concatenate([st["p_sb"], q[3:7], st["V_b"], st["theta"], st["theta_dot"]])
    scale = max(1.0, np.abs(ref).max())
    assert np.abs(step[16] - ref).max() < 2e-3 * scale  # Euler error O(dt)
    assert np.abs(step[16] - ref).max() > np.abs(step[16] - step[4]).max()  # RK4 is the finer one


@pytest.mark.parametrize("symbol", [ca.SX, ca.MX])
def test_bundled_tilt_wing_with_aero_hooks_on_sx_and_mx(symbol):
    """The same source builds SX and MX functions; with mavpin.aero hooks (wings, body drag) they
    reproduce Pinocchio's ABA with mavpin.aero's external forces."""
    from mavpin.aero import aero_hooks

    vehicle = mavpin.load_vehicle("quad_tilt_wing")
    assert vehicle.wings
    tree = TreeDynamics.from_vehicle(vehicle)
    f = cf.forward_dynamics_function(tree, symbol=symbol, hooks=aero_hooks(vehicle))
    assert f.is_a("MXFunction" if symbol is ca.MX else "SXFunction")
    rng = np.random.default_rng(12)
    for _ in range(3):
        R, V, th, thd, tau = _random_state(tree, rng)
        V[3:6] += np.array([8.0, 0.0, 1.0])  # forward flight: the wings carry load
        om = [rng.uniform(300, 900, tree.n_inputs)] if tree.n_inputs else []
        q, v = tree.state_to_pin(rng.normal(size=3), R, V, th, thd)
        ref = _swap(pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), *om))
        got = np.concatenate([np.array(o).ravel() for o in f.call([R, V, th, thd, tau] + om)])
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
        without_aero = np.concatenate(tree.forward(R, V, th, thd, tau, *(om or [None])))
        assert np.abs(without_aero - ref).max() > 1e-3 * np.abs(ref).max()  # aero matters here


def test_position_input_with_a_wind_field():
    """``position_input=True`` feeds ``p_sb`` to the hooks: a position-dependent wind field gives
    the same accelerations as Pinocchio with mavpin.aero's forces in that field."""
    from mavpin.aero import aero_hooks
    from mavpin.backend import ops

    def gust(p, t):
        o = ops(p)
        return o.vec(2.0 + 0.5 * p[2], o.sin(p[0]), -0.3 * p[1])

    vehicle = mavpin.load_vehicle("quad_fixed_wing")
    tree = TreeDynamics.from_vehicle(vehicle)
    f = cf.forward_dynamics_function(tree, hooks=aero_hooks(vehicle, wind=gust), position_input=True)
    assert f.name_in()[-1] == "p_sb"
    rng = np.random.default_rng(13)
    for _ in range(3):
        R, V, th, thd, tau = _random_state(tree, rng)
        V[3:6] += np.array([10.0, 0.0, 0.0])
        p = rng.normal(size=3) * 3
        om = [rng.uniform(300, 900, tree.n_inputs)] if tree.n_inputs else []
        q, v = tree.state_to_pin(p, R, V, th, thd)
        ref = _swap(pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), *om,
                                        wind=gust))
        got = np.concatenate([np.array(o).ravel() for o in f.call([R, V, th, thd, tau] + om + [p])])
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
        calm = _swap(pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), *om))
        assert np.abs(calm[:6] - ref[:6]).max() > 1e-2 * np.abs(ref[:6]).max()  # the gust matters


def test_module_docstring_example_runs():
    import doctest

    result = doctest.testmod(cf, verbose=False)
    assert result.attempted >= 7 and result.failed == 0
