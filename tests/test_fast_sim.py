"""The fast simulation paths agree with the Pinocchio path (issue 13, part 4).

* :class:`mavpin.dynamics.pinocchio_dynamics.ForwardDynamics` (one workspace, rotor wrenches as one
  matrix product) against :func:`forward_dynamics`;
* the RK4 step of the closed form (:func:`mavpin.compiled_step.rk4_step_function`, CasADi) against
  :func:`mavpin.integrate.erk_step` on the Pinocchio ABA, on random states of bundled vehicles with
  rotor bodies, wings, tilt and arm joints, massless rotors, in a gust;
* the compiled C library against the same function, one vehicle and batched;
* ``simulate(engine="compiled")`` against the default engine; the vectorised recording of the
  outputs against the row-by-row one.
"""
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin import simulate_outputs as so
from mavpin.compiled_step import CompiledStepper
from mavpin.dynamics.pinocchio_dynamics import ForwardDynamics, forward_dynamics
from mavpin.integrate import RK4, erk_step
from mavpin.signals import as_signal
from mavpin.simulation import _Controls, hover_initial_condition, motor_joints
from mavpin.wind import OneMinusCosineGust

# rotor bodies + nothing else; wings + tilt joints; arm joints + massless rotors; wings; tilt only
VEHICLES = [("phantom2", "bodies"), ("quad_tilt_wing", "bodies"), ("hextilt_flying_arm_5", "bodies"),
            ("quad_fixed_wing", "bodies"), ("tiltrotor", "bodies"), ("hexarotor", "lumped")]
GUST = OneMinusCosineGust((3.0, -1.0, 0.5), start=0.0, length=1.0, base=(1.0, 0.0, 0.0))


def _random_state(veh, rng):
    ic = hover_initial_condition(veh)
    m = veh.model
    q = pin.normalize(m, ic["q0"] + 0.3 * rng.normal(size=m.nq))
    v = ic["v0"] + rng.normal(size=m.nv)
    tau = ic["torques"] + 0.01 * rng.normal(size=m.nv - 6)
    om = None if ic["speeds"] is None else ic["speeds"] * (1 + 0.05 * rng.normal(size=ic["speeds"].size))
    return q, v, tau, om


@pytest.fixture(scope="module")
def vehicles():
    return {key: mavpin.load_vehicle(key[0], rotors=key[1]) for key in VEHICLES}


@pytest.mark.parametrize("key", VEHICLES, ids=[f"{n}-{m}" for n, m in VEHICLES])
def test_forward_dynamics_workspace_equals_forward_dynamics(vehicles, key):
    veh = vehicles[key]
    rng = np.random.default_rng(11)
    fd = ForwardDynamics(veh, wind=GUST)
    for _ in range(4):
        q, v, tau, om = _random_state(veh, rng)
        T = np.concatenate([np.zeros(6), tau])
        t = float(rng.uniform(0, 1))
        a_ref = forward_dynamics(veh, q, v, T, om, wind=GUST, t=t)
        a = fd(q, v, T, om, t)
        assert np.abs(a - a_ref).max() <= 1e-10 * np.abs(a_ref).max()


@pytest.mark.parametrize("key", VEHICLES, ids=[f"{n}-{m}" for n, m in VEHICLES])
def test_closed_form_rk4_step_equals_pinocchio_rk4_step(vehicles, key):
    """One step of h = 2 ms from random states: the same configuration (tangent difference) and
    velocity to 1e-10 relative."""
    veh = vehicles[key]
    rng = np.random.default_rng(12)
    stepper = CompiledStepper(veh, wind=GUST, compile=False)  # CasADi's interpreter: the same function
    for _ in range(3):
        q, v, tau, om = _random_state(veh, rng)
        T = np.concatenate([np.zeros(6), tau])
        t0 = float(rng.uniform(0, 0.5))
        ref = erk_step(veh.model, RK4, lambda t, qq, vv: forward_dynamics(veh, qq, vv, T, om, wind=GUST, t=t),
                       t0, q, v, 2e-3)
        qn, vn = stepper.step(q, v, tau, om, t0, 2e-3)
        scale = max(1.0, np.abs(ref.v).max())
        assert np.abs(pin.difference(veh.model, ref.q, qn)).max() <= 1e-10 * scale
        assert np.abs(vn - ref.v).max() <= 1e-10 * scale


@pytest.fixture(scope="module")
def phantom2_compiled(vehicles):
    veh = vehicles[("phantom2", "bodies")]
    return veh, CompiledStepper(veh, wind=[1.0, 0.5, 0.0])


def test_compiled_library_equals_interpreted_function(phantom2_compiled):
    veh, stepper = phantom2_compiled
    assert stepper.compiled and stepper.library.exists()
    interpreted = CompiledStepper(veh, wind=[1.0, 0.5, 0.0], compile=False)
    rng = np.random.default_rng(13)
    q, v, tau, _ = _random_state(veh, rng)
    qs, vs, done = stepper.run(q, v, 50, tau, None, 0.0, 1e-3)
    qi, vi, _ = interpreted.run(q, v, 50, tau, None, 0.0, 1e-3)
    assert done == 50
    assert np.abs(qs - qi).max() <= 1e-12 and np.abs(vs - vi).max() <= 1e-10
    # batched: 7 vehicles from different states, each equal to its own run
    Q, V = [], []
    for _ in range(7):
        qq, vv, _, _ = _random_state(veh, rng)
        Q.append(qq), V.append(vv)
    from mavpin.compiled_step import simd_isa

    for simd in (False, True):  # one vehicle at a time; 8 or 4 per vector instruction (AVX-512, AVX2)
        Qn, Vn, ok = stepper.batch(np.array(Q + Q[:4]), np.array(V + V[:4]), tau, None, 0.0, 1e-3, steps=5,
                                   threads=2, simd=simd)
        assert ok.all() and Qn.shape == (11, veh.model.nq)
        assert stepper.lanes == (0 if simd_isa() is None else {"e": 8, "d": 4}[simd_isa()]) or not simd
        for k in range(7):
            qk, vk, _ = stepper.run(Q[k], V[k], 5, tau, None, 0.0, 1e-3)
            assert np.abs(Qn[k] - qk[-1]).max() <= 1e-13 and np.abs(Vn[k] - vk[-1]).max() <= 1e-12 * np.abs(vk[-1]).max()
            assert np.array_equal(Qn[k], Qn[7 + k]) if k < 4 else True


def test_compiled_run_stops_at_a_non_finite_state(phantom2_compiled):
    veh, stepper = phantom2_compiled
    ic = hover_initial_condition(veh)
    v = ic["v0"].copy()
    v[0] = 1e300  # overflows within the first steps
    _, _, done = stepper.run(ic["q0"], v, 20, ic["torques"], None, 0.0, 1e-3)
    assert done < 20


def test_simulate_compiled_engine_equals_pinocchio_engine(phantom2_compiled):
    veh, _ = phantom2_compiled
    ic = hover_initial_condition(veh)
    v0 = ic["v0"].copy()
    v0[:6] += [0.3, -0.2, 0.1, 0.2, -0.1, 0.3]
    kw = dict(q0=ic["q0"], v0=v0, speeds=ic["speeds"], torques=ic["torques"] * 1.01, dt=1e-3)
    a = mavpin.simulate(veh, 0.3, engine="compiled", **kw)
    b = mavpin.simulate(veh, 0.3, **kw)
    assert a.success and b.success and a.steps == b.steps == 300
    assert np.abs(a.q - b.q).max() <= 1e-10 and np.abs(a.v - b.v).max() <= 1e-10 * np.abs(b.v).max()
    assert np.abs(a.rotor_wrenches_b - b.rotor_wrenches_b).max() <= 1e-10 * np.abs(b.rotor_wrenches_b).max()
    assert a.settings["engine"] == "compiled"


def test_compiled_engine_refuses_inputs_that_vary_within_a_step(vehicles):
    veh = vehicles[("phantom2", "bodies")]
    with pytest.raises(ValueError, match="holds the inputs over each step"):
        mavpin.simulate(veh, 0.1, torques=lambda t: np.zeros(4), engine="compiled", dt=1e-3)
    with pytest.raises(ValueError, match="engine="):
        mavpin.simulate(veh, 0.1, engine="fast")


def test_without_a_compiler_the_interpreter_gives_the_same_step(vehicles, monkeypatch, capsys):
    veh = vehicles[("phantom2", "bodies")]
    monkeypatch.setenv("CC", "/nonexistent/cc")
    slow = CompiledStepper(veh)
    assert not slow.compiled and "not compiled" in capsys.readouterr().err
    fast = CompiledStepper(veh, compile=False)
    ic = hover_initial_condition(veh)
    a = slow.step(ic["q0"], ic["v0"], ic["torques"])
    b = fast.step(ic["q0"], ic["v0"], ic["torques"])
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize("key", VEHICLES[:4], ids=[f"{n}-{m}" for n, m in VEHICLES[:4]])
def test_vectorised_outputs_equal_row_by_row(vehicles, key):
    veh = vehicles[key]
    rng = np.random.default_rng(14)
    m, N = veh.model, 5
    states = [_random_state(veh, rng) for _ in range(N)]
    q = np.array([s[0] for s in states])
    v = np.array([s[1] for s in states])
    t = np.linspace(0.0, 1.0, N)
    tau, om = states[0][2], states[0][3]
    n_in = len(veh.input_rotors)
    controls = _Controls(veh, as_signal(om, n_in, "speeds") if n_in else None,
                         as_signal(tau, m.nv - 6, "torques"), None, motor_joints(veh))
    others = [j for j in veh.joints if j.role != "rotor"]
    n_act = veh.n_rotors + len(others)
    coeff = [r.thrust_wrench_coefficient() for r in veh.rotors]
    has_aero = veh.drag and (veh.wings or veh.body_drag)

    def arrays():
        return [np.zeros((N, n_in)), np.zeros((N, m.nv - 6)), np.zeros((N, veh.n_rotors)),
                np.zeros((N, veh.n_rotors, 6)), np.zeros((N, 6)), np.zeros((N, n_act))] + \
               [np.full((N, n_act), np.nan) for _ in range(3)]

    one, alls = arrays(), arrays()
    for k in range(N):
        so._record_one(veh, k, t, q, v, controls, GUST, coeff, others, has_aero, *one)
    so._record_all(veh, t, q, v, controls, GUST, coeff, others, has_aero, *alls)
    for a, b in zip(one, alls):
        assert np.array_equal(np.isnan(a), np.isnan(b))
        if a.size and np.isfinite(a).any():
            assert np.nanmax(np.abs(a - b)) <= 1e-12 * max(1.0, np.nanmax(np.abs(a)))
