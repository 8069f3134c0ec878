"""DC motors (thesis eq. 3.1.22, 3.3.36): voltage, current, power balance, motor as a state, limits."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mavpin import motor as M
from mavpin.description.types import Motor

MOTOR = Motor(resistance=0.2, torque_constant=0.0103, voltage_max=12.6, current_max=30.0)


def test_power_balance_to_1e12():
    rng = np.random.default_rng(0)
    for _ in range(200):
        m = Motor(rng.uniform(0.01, 5.0), rng.uniform(1e-3, 0.2))
        tau, speed = rng.normal() * 0.5, rng.normal() * 800
        u, i = M.motor_voltage(m, tau, speed), M.motor_current(m, tau)
        lhs = u * i
        rhs = M.mechanical_power(tau, speed) + M.copper_loss(m, tau)
        assert abs(lhs - rhs) <= 1e-12 * max(1.0, abs(tau * speed), i * i * m.resistance)
        assert M.electrical_power(m, tau, speed) == pytest.approx(lhs, rel=1e-15)


def test_thesis_quadrotor_voltage_and_inverse():
    # eq. 3.3.31 without rotor inertia: u = (R/k) k_d θ̇² + k θ̇ at hover speed (Table 4.1 rotor)
    k_d, w = 2.2518e-8, 800.1628
    u = M.motor_voltage(MOTOR, k_d * w * w, w)
    assert u == pytest.approx(0.2 / 0.0103 * k_d * w * w + 0.0103 * w, rel=1e-15)
    # voltage → torque → voltage, and current two ways
    tau = M.motor_torque(MOTOR, u, w)
    assert tau == pytest.approx(k_d * w * w, rel=1e-12)
    assert M.current_from_voltage(MOTOR, u, w) == pytest.approx(M.motor_current(MOTOR, tau), rel=1e-12)


def test_motor_as_state_reaches_the_steady_speed():
    """θ̈ = ((k/R)(u − kθ̇) − k_d θ̇²)/J, integrated: settles where motor torque = drag torque."""
    k_d, J, u = 2.2518e-8, 3e-5, 8.0
    w, dt = 0.0, 1e-4
    for _ in range(20000):  # 2 s of explicit Euler, time constant J R / k² ≈ 57 ms
        w += dt * M.rotor_acceleration(MOTOR, u, w, k_d * w * w, J)
    assert M.motor_torque(MOTOR, u, w) == pytest.approx(k_d * w * w, rel=1e-6)
    assert M.motor_voltage(MOTOR, k_d * w * w, w) == pytest.approx(u, rel=1e-6)
    with pytest.raises(ValueError, match="inertia = 0.0 kg·m²; it must be > 0"):
        M.rotor_acceleration(MOTOR, u, w, 0.0, 0.0)


def test_casadi_same_as_numpy():
    tau, w, u = ca.SX.sym("tau"), ca.SX.sym("w"), ca.SX.sym("u")
    f = ca.Function("f", [tau, w, u], [M.motor_voltage(MOTOR, tau, w), M.electrical_power(MOTOR, tau, w),
                                       M.rotor_acceleration(MOTOR, u, w, 1e-3 * w, 2e-5),
                                       M.limit_constraints(MOTOR, u, M.current_from_voltage(MOTOR, u, w)),
                                       M.clip_voltage(MOTOR, u, w)])
    for args in ((0.01, 500.0, 7.0), (-0.02, -100.0, -13.0)):
        out = [np.array(o).ravel() for o in f(*args)]
        tau_, w_, u_ = args
        i_ = M.current_from_voltage(MOTOR, u_, w_)
        ref = [M.motor_voltage(MOTOR, tau_, w_), M.electrical_power(MOTOR, tau_, w_),
               M.rotor_acceleration(MOTOR, u_, w_, 1e-3 * w_, 2e-5),
               M.limit_constraints(MOTOR, u_, i_), M.clip_voltage(MOTOR, u_, w_)]
        for a, b in zip(out, ref):
            np.testing.assert_allclose(a, np.ravel(b), rtol=1e-14)


def test_limits():
    g = M.limit_constraints(MOTOR, 13.0, -31.0)
    np.testing.assert_allclose(g, [0.4, -25.6, -61.0, 1.0])
    assert M.limit_constraints(Motor(1.0, 0.1), 100.0, 100.0).shape == (0,)
    # admissible voltages at speed θ̇: |u| ≤ 12.6 and |u − kθ̇| ≤ R i_max = 6 V
    lo, hi = M.voltage_bounds(MOTOR, 1000.0)
    assert (lo, hi) == pytest.approx((10.3 - 6.0, 12.6))
    assert M.clip_voltage(MOTOR, 20.0, 1000.0) == pytest.approx(12.6)
    assert M.clip_voltage(MOTOR, 0.0, 1000.0) == pytest.approx(4.3)
    assert M.voltage_bounds(Motor(1.0, 0.1), 5.0) == (-np.inf, np.inf)
    M.check_limits(MOTOR, [12.0, -12.6], [29.0])
    with pytest.raises(ValueError, match=r"\|voltage\| reaches 13 V, above the limit voltage_max = 12.6 V"):
        M.check_limits(MOTOR, [12.0, -13.0], 0.0, name="rotor1 motor")
    with pytest.raises(ValueError, match=r"rotor1 motor: \|current\| reaches 40 A"):
        M.check_limits(MOTOR, 0.0, 40.0, name="rotor1 motor")


@pytest.mark.parametrize("bad, message", [
    (Motor(0.0, 0.01), r"resistance = 0.0 Ω; it must be a finite number > 0"),
    (Motor(0.1, -0.01), r"torque_constant = -0.01 N·m/A"),
    (Motor(0.1, 0.01, voltage_max=-1.0), r"voltage_max = -1.0 V"),
    (Motor(0.1, 0.01, current_max=float("nan")), r"current_max = nan A"),
])
def test_bad_motor(bad, message):
    with pytest.raises(ValueError, match=message):
        M.validate_motor(bad)


@pytest.mark.parametrize("name", ["tiltrotor", "quad_tilt_wing"])
def test_vehicle_voltages_round_trip_and_power_balance(name):
    """Voltages → joint torques → (ABA) accelerations; motor_voltages of those torques gives the
    voltages back, and every motor's power balances."""
    import pinocchio as pin

    import mavpin
    from mavpin.dynamics.pinocchio_dynamics import forward_dynamics, motor_voltages

    vehicle = mavpin.load_vehicle(name)
    rng = np.random.default_rng(7)
    q = pin.neutral(vehicle.model)
    v = rng.normal(size=vehicle.model.nv)
    for r in vehicle.body_rotors:
        v[vehicle.model.joints[r.joint_id].idx_v] = r.direction * rng.uniform(400, 900)
    motors = {r.name: r.motor for r in vehicle.body_rotors if r.motor}
    motors |= {j.name: j.motor for j in vehicle.joints if j.motor and j.role != "rotor"}
    assert any(j.role == "tilt" for j in vehicle.joints if j.name in motors)
    volts = {n: rng.uniform(-0.5, 0.5) * (m.voltage_max or 10.0) for n, m in motors.items()}
    tau = M.torques_from_voltages(vehicle, v, volts)
    back = motor_voltages(vehicle, q, v, tau)
    for n in volts:
        assert back[n] == pytest.approx(volts[n], rel=1e-12, abs=1e-12)
    a = forward_dynamics(vehicle, q, v, tau)  # the motors drive the rotors through their inertia
    assert np.all(np.isfinite(a))
    for r in vehicle.body_rotors:
        iv = vehicle.model.joints[r.joint_id].idx_v
        t_m, w = r.direction * tau[iv], r.direction * v[iv]
        i = M.motor_current(r.motor, t_m)
        assert volts[r.name] * i == pytest.approx(t_m * w + r.motor.resistance * i * i, rel=1e-12)
    with pytest.raises(ValueError, match="no motor-driven rotor body or joint named 'nope'"):
        M.torques_from_voltages(vehicle, v, {"nope": 1.0})


def test_torques_from_voltages_symbolic():
    import mavpin

    vehicle = mavpin.load_vehicle("tiltrotor")
    names = [r.name for r in vehicle.body_rotors if r.motor] + \
        [j.name for j in vehicle.joints if j.motor and j.role != "rotor"]
    u, v = ca.SX.sym("u", len(names)), ca.SX.sym("v", vehicle.model.nv)
    f = ca.Function("tau", [v, u], [M.torques_from_voltages(vehicle, v, dict(zip(names, ca.vertsplit(u))))])
    rng = np.random.default_rng(8)
    vn, un = rng.normal(size=vehicle.model.nv) * 100, rng.normal(size=len(names))
    np.testing.assert_allclose(np.array(f(vn, un)).ravel(),
                               M.torques_from_voltages(vehicle, vn, dict(zip(names, un))), rtol=1e-14)
