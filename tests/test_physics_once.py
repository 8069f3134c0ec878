"""Physics written once (issue 11, build item 3): one implementation of each formula.

* The copies are gone (read from the sources): one constant lift (``backend.lift``), one
  gravity wrench (``closed_form.gravity_wrench``), the DC-motor formulas only in
  ``mavpin/motor.py``, one ``dexp⁻¹`` series (``lie.dexp_inv_series``), one Lie-group
  Runge–Kutta step (``integrate.erk_step``), one ``log3``.
* The single sources agree with the formulas they replaced, re-typed here as references, on
  seeded random inputs, numpy and CasADi.
"""
from __future__ import annotations

import inspect
import math
import re
from fractions import Fraction
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin import lie, motor
from mavpin.backend import CASADI, NUMPY, lift
from mavpin.description.types import Motor
from mavpin.dynamics import closed_form as cf
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics
from mavpin.dynamics.pinocchio_dynamics import motor_voltages as pin_motor_voltages
from mavpin.dynamics.recursive import TreeDynamics
from mavpin.integrate import RK4, erk_step
from mavpin.wrenches import composite_inertia, gravity_wrench_body

ROOT = Path(__file__).resolve().parents[1]
LIBRARY = [p for d in ("mavpin", "optimal_control", "benchmarks") for p in sorted((ROOT / d).rglob("*.py"))]


def _sources():
    return {p.relative_to(ROOT).as_posix(): p.read_text(encoding="utf-8") for p in LIBRARY}


def _defined_in(pattern: str) -> list[str]:
    """Library files that match the regular expression ``pattern``."""
    rx = re.compile(pattern, re.M)
    return sorted(name for name, text in _sources().items() if rx.search(text))


# -- the copies are gone ------------------------------------------------------------------------
def test_one_constant_lift_in_the_backend():
    assert _defined_in(r"^def lift\(") == ["mavpin/backend.py"]
    assert _defined_in(r"^def (_lift|constant|_as_ca_2d)\(") == []


def test_motor_formulas_only_in_motor_py():
    # (R/k) τ, (k/R)(u − k θ̇), (u − k θ̇)/R typed with the motor's attributes
    pattern = r"resistance\s*/|/\s*[\w.]*resistance|torque_constant\s*\*\s*\w|torque_constant\s*/"
    assert _defined_in(pattern) == ["mavpin/motor.py"]


def test_one_gravity_wrench():
    assert _defined_in(r"^def gravity_wrench\(") == ["mavpin/dynamics/closed_form.py"]
    from optimal_control.plant import Plant

    for fn in (gravity_wrench_body, Plant.gravity_wrench, Plant.hover_speeds):
        assert "gravity_wrench(" in inspect.getsource(fn), fn.__qualname__
        assert "np.cross" not in inspect.getsource(fn), fn.__qualname__


def test_one_dexp_inv_series_one_rkmk_step_one_log3():
    assert _defined_in(r"^def dexp_inv_series\(") == ["mavpin/lie.py"]
    assert _defined_in(r"^def (_dexpinv|_log3_batch)\(") == []
    assert _defined_in(r"\.cross\(pin\.Motion") == []  # the replay's own ad_Ω is gone
    replay = (ROOT / "optimal_control/replay.py").read_text(encoding="utf-8")
    assert "erk_step(" in replay and "pin.dIntegrate" not in replay


# -- the unified functions agree with the formulas they replaced ---------------------------------
def _old_lie_lift(o, x):  # mavpin/lie.py before
    if o is NUMPY:
        return np.asarray(x, dtype=float)
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return x
    a = np.asarray(x, dtype=float)
    return ca.DM(a.reshape(-1, 1) if a.ndim <= 1 else a)


def _old_hooks_lift(o, x):  # mavpin/aero/hooks.py before
    if o is NUMPY:
        return np.asarray(x, dtype=float)
    if isinstance(x, (np.ndarray, list, tuple, float, int)):
        return ca.DM(np.asarray(x, dtype=float))
    return x


def test_lift_equals_the_helpers_it_replaced():
    rng = np.random.default_rng(11)
    for shape in ((3,), (6,), (3, 3), (6, 4)):
        x = rng.normal(size=shape)
        for old in (_old_lie_lift, _old_hooks_lift):
            np.testing.assert_array_equal(lift(NUMPY, x), old(NUMPY, x))
            new, ref = lift(CASADI, x), old(CASADI, x)
            assert isinstance(new, ca.DM) and new.shape == ref.shape
            np.testing.assert_array_equal(new.full(), ref.full())
    s = ca.SX.sym("s", 3)
    assert lift(CASADI, s) is s
    assert lift(CASADI, [1.0, 2.0]).shape == (2, 1)


def _old_gravity_body(vehicle, q):  # mavpin/wrenches.py before: Σ_j (c_j × m_j g_b, m_j g_b)
    model, data = vehicle.model, vehicle.model.createData()
    pin.forwardKinematics(model, data, q)
    oMb = data.oMi[1]
    g_b = oMb.rotation.T @ vehicle.gravity_world
    F = np.zeros(6)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        if inertia.mass == 0.0:
            continue
        c_b = (oMb.inverse() * data.oMi[j]).act(inertia.lever)
        f = inertia.mass * g_b
        F += np.concatenate([np.cross(c_b, f), f])
    return F


@pytest.mark.parametrize("name", ["phantom2", "quad_arm", "tiltrotor", "hextilt_flying_arm_5"])
def test_gravity_wrench_body_equals_the_sum_over_bodies(name):
    vehicle = mavpin.load_vehicle(name)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = pin.integrate(vehicle.model, vehicle.neutral(), rng.normal(size=vehicle.model.nv))
        F, ref = gravity_wrench_body(vehicle, q), _old_gravity_body(vehicle, q)
        np.testing.assert_allclose(F, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        G = composite_inertia(vehicle, q)
        assert G[3, 3] == pytest.approx(sum(I.mass for I in vehicle.model.inertias), rel=1e-14)


def test_plant_gravity_equals_mass_and_centre_of_mass_formula_numpy_and_casadi():
    from optimal_control.plant import load_plant

    plant = load_plant("quad_arm")
    rng = np.random.default_rng(7)
    R_sym = ca.SX.sym("R", 3, 3)
    f = ca.Function("g", [R_sym], [plant.gravity_wrench(R_sym)])
    for _ in range(5):
        R = lie.exp3(rng.normal(size=3))
        fg = plant.mass * (R.T @ plant.gravity_world)  # before: (c × f, f), f = m R_sbᵀ g_s
        ref = np.concatenate([np.cross(plant.com, fg), fg])
        np.testing.assert_allclose(plant.gravity_wrench(R), ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(f(R).full().ravel(), ref, rtol=0, atol=1e-13)


def test_motor_formulas_of_every_path_equal_eq_3_1_22():
    rng = np.random.default_rng(3)
    R, k = 0.3, 0.02
    m = Motor(R, k)
    rp = cf.RotorParams("r", np.eye(4), np.array([0, 0, 1.0, 0, 0, 0]), np.zeros((6, 6)), np.zeros(6), R, k)
    tau, w = rng.normal(size=8), rng.uniform(0, 900, size=8)
    ref_u = R / k * tau + k * w
    for mot in (m, rp):  # a Motor, or a closed-form rotor with the same attributes
        np.testing.assert_array_equal(motor.motor_voltage(mot, tau, w), ref_u)
        np.testing.assert_allclose(motor.motor_torque(mot, ref_u, w), tau, rtol=1e-12, atol=1e-12)
    T, W = ca.SX.sym("t"), ca.SX.sym("w")
    fu = ca.Function("u", [T, W], [motor.motor_voltage(m, T, W)])
    assert float(fu(tau[0], w[0])) == pytest.approx(ref_u[0], rel=1e-15)
    np.testing.assert_allclose(motor.current_from_voltage(m, ref_u, w), tau / k, rtol=1e-12)


def test_closed_form_tree_and_pinocchio_motor_voltages_agree():
    vehicle = mavpin.load_vehicle("phantom2")
    rng = np.random.default_rng(9)
    q = pin.integrate(vehicle.model, vehicle.neutral(), rng.normal(size=vehicle.model.nv))
    v = rng.normal(size=vehicle.model.nv) * 100
    tau = rng.normal(size=vehicle.model.nv) * 0.01
    pin_u = pin_motor_voltages(vehicle, q, v, tau)
    tree = TreeDynamics.from_vehicle(vehicle)
    th = tree.state_from_pin(q, v)
    names, values = tree.motor_voltages(th["theta_dot"], tau[6:])
    assert names and set(names) == set(pin_u)
    for n, u in zip(names, values):
        r = vehicle.rotor(n)
        iv = vehicle.model.joints[r.joint_id].idx_v
        assert u == pytest.approx(r.motor.resistance / r.motor.torque_constant * r.direction * tau[iv]
                                  + r.motor.torque_constant * r.direction * v[iv], rel=1e-12)
        assert u == pytest.approx(pin_u[n], rel=1e-12)


def _old_dexp_inv_series(Omega, V):  # optimal_control/transcriptions/shooting.py before
    adO = lie.ad(Omega)
    w1 = adO @ V
    return V + 0.5 * w1 + (adO @ w1) / 12.0


def test_dexp_inv_series_order_2_is_the_shooting_formula_bit_for_bit():
    rng = np.random.default_rng(13)
    for _ in range(20):
        S, V = rng.normal(size=6) * rng.uniform(0.01, 1.0), rng.normal(size=6)
        np.testing.assert_array_equal(lie.dexp_inv_series(S, V, order=2), _old_dexp_inv_series(S, V))
    Ss, Vs = ca.SX.sym("S", 6), ca.SX.sym("V", 6)
    new = ca.Function("new", [Ss, Vs], [lie.dexp_inv_series(Ss, Vs, order=2)])
    old = ca.Function("old", [Ss, Vs], [_old_dexp_inv_series(Ss, Vs)])
    assert new.n_instructions() <= old.n_instructions()  # the stage code must not grow
    np.testing.assert_array_equal(new(S, V).full(), old(S, V).full())


def test_dexp_inv_series_converges_to_the_exact_operator():
    rng = np.random.default_rng(17)
    S, V = rng.normal(size=6) * 0.3, rng.normal(size=6)
    exact = lie.dexp_inv(S) @ V
    errors = [np.linalg.norm(lie.dexp_inv_series(S, V, order=k) - exact) for k in (0, 2, 4, 8, 12)]
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1e-14 * np.linalg.norm(exact)
    assert lie.dexp_inv_series(S, V, order=1) == pytest.approx(V + 0.5 * lie.ad(S) @ V, abs=1e-15)
    # the coefficients are (−1)^k B_k / k!: 1, ½, 1/12, 0, −1/720
    assert [(-1) ** k * lie._bernoulli(k) / Fraction(math.factorial(k)) for k in range(5)] == \
        [1, Fraction(1, 2), Fraction(1, 12), 0, Fraction(-1, 720)]
    with pytest.raises(ValueError, match="order"):
        lie.dexp_inv_series(S, V, order=-1)


def _old_replay_rkmk4(model, q, v, h, accel):  # optimal_control/replay.py before
    def dexpinv(Om, vv):
        O = pin.Motion(Om[:6])
        c1 = O.cross(pin.Motion(vv[:6]))
        c2 = O.cross(c1)
        out = np.array(vv, dtype=float)
        out[:6] += 0.5 * c1.vector + c2.vector / 12.0
        return out

    Ks, As = [], []
    for i, c in enumerate((0.0, 0.5, 0.5, 1.0)):
        if i == 0:
            Om, vi, qi = np.zeros(len(v)), v, q
        else:
            Om = c * h * Ks[-1]
            vi = v + c * h * As[-1]
            qi = pin.integrate(model, q, Om)
        As.append(accel(qi, vi, c))
        Ks.append(vi if i == 0 else dexpinv(Om, vi))
    Om = h / 6 * (Ks[0] + 2 * Ks[1] + 2 * Ks[2] + Ks[3])
    return pin.integrate(model, q, Om), v + h / 6 * (As[0] + 2 * As[1] + 2 * As[2] + As[3])


@pytest.mark.parametrize("name", ["phantom2", "tiltrotor", "quad_arm"])
def test_erk_step_with_the_series_is_the_old_replay_step(name):
    vehicle = mavpin.load_vehicle(name, rotors="lumped")
    model = vehicle.model
    rng = np.random.default_rng(19)
    omega = np.full(len(vehicle.input_rotors), 600.0)
    h = 0.02
    for _ in range(3):
        q = pin.integrate(model, vehicle.neutral(), rng.normal(size=model.nv) * 0.3)
        v = rng.normal(size=model.nv)
        tau = rng.normal(size=model.nv) * 0.01

        def accel_t(t, qi, vi):
            return forward_dynamics(vehicle, qi, vi, tau, omega_inputs=omega * (1 + t))

        def accel_c(qi, vi, c):
            return forward_dynamics(vehicle, qi, vi, tau, omega_inputs=omega * (1 + c * h))

        step = erk_step(model, RK4, accel_t, 0.0, q, v, h, dexp_order=2)
        q_old, v_old = _old_replay_rkmk4(model, q, v, h, accel_c)
        np.testing.assert_allclose(pin.difference(model, q_old, step.q), 0.0, atol=1e-13)
        np.testing.assert_allclose(step.v, v_old, rtol=0, atol=1e-12 * max(1.0, np.abs(v_old).max()))
        exact = erk_step(model, RK4, accel_t, 0.0, q, v, h)  # exact dexp⁻¹: the same to O(h⁵)
        assert np.abs(pin.difference(model, exact.q, step.q)).max() < 1e-8


def test_erk_step_series_refuses_a_model_without_free_flyer():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(ValueError, match="free-flyer"):
        erk_step(model, RK4, lambda t, q, v: np.zeros(3), 0.0, pin.neutral(model), np.zeros(3), 0.1,
                 dexp_order=2)


def _old_log3_batch(R):  # optimal_control/guess.py before
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    sn = np.linalg.norm(w, axis=1)
    cs = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)
    big = sn > 1e-6
    f = np.where(big, np.arctan2(sn, cs) / np.where(big, sn, 1.0), 1.0 + sn**2 / 6.0)
    out = w * f[:, None]
    for k in np.flatnonzero(cs < 0.0):
        out[k] = lie.log3(R[k])
    return out


def test_log3_equals_the_guess_batch_it_replaced():
    rng = np.random.default_rng(23)
    axes = rng.normal(size=(60, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    angles = np.concatenate([[0.0, 1e-9, 1e-7, 1e-5, 1e-3], rng.uniform(0, np.pi - 1e-3, 55)])
    Rs = np.array([lie.exp3(a * x) for a, x in zip(angles, axes)])
    new = np.array([lie.log3(R) for R in Rs])
    np.testing.assert_allclose(new, _old_log3_batch(Rs), rtol=0, atol=1e-15)
    near_pi = np.array([lie.exp3((np.pi - d) * x) for d, x in zip([1e-9, 1e-6, 1e-3, 0.3], axes[:4])])
    stack = np.concatenate([Rs, near_pi])
    np.testing.assert_allclose(lie.log3_batch(stack), [lie.log3(R) for R in stack], rtol=0, atol=1e-15)
    assert _defined_in(r"^def log3_batch\(") == ["mavpin/lie.py"]
    guess = (ROOT / "optimal_control/guess.py").read_text(encoding="utf-8")
    assert "lie.log3_batch(" in guess and "def _log3" not in guess
    with pytest.raises(ValueError, match="stack of rotations"):
        lie.log3_batch(np.eye(3))


def test_one_cayley_map_batch():
    """The MPC's batched Cayley map is mavpin.lie's, equal to cayley3 row by row."""
    assert _defined_in(r"^def (_cay_batch|cayley3_batch)\(") == ["mavpin/lie.py"]
    from mavpin import lie

    g = np.random.default_rng(5).normal(size=(7, 3)) * 2.0
    B = lie.cayley3_batch(g)
    for k in range(len(g)):
        assert np.allclose(B[k], lie.cayley3(g[k]), rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match="K, 3"):
        lie.cayley3_batch(np.zeros(3))
