"""Simulation on the Lie group (mavpin issue 4, item 6): hover, convergence order, adaptive
tolerance, inputs (speeds, torques, voltages, signals), outputs and the CLI."""
import json
import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics
from mavpin.integrate import DOPRI5, erk_step, error_norm
from mavpin.signals import as_signal
from mavpin.simulation import _scale, hover_initial_condition, motor_joints, simulate
from mavpin.wrenches import allocation_matrix


@pytest.fixture(scope="module")
def phantom2():
    return mavpin.load_vehicle("phantom2")


@pytest.fixture(scope="module")
def phantom2_lumped():
    return mavpin.load_vehicle("phantom2", rotors="lumped")


def test_phantom2_hover_stays_at_rest_for_10_s(phantom2):
    ic = hover_initial_condition(phantom2)
    assert ic["feasible"], ic["message"]
    res = simulate(phantom2, 10.0, q0=ic["q0"], v0=ic["v0"], speeds=ic["speeds"],
                   torques=ic["torques"], dt=0.01)
    assert res.success, res.message
    assert res.t[-1] == pytest.approx(10.0)
    assert len(res.t) == 1001
    drift = np.linalg.norm(res.position - res.position[0], axis=1).max()
    assert drift < 1e-9
    assert res.attitude_error().max() < 1e-9
    # the rotors keep their hover speed (rotor bodies: their joint velocity)
    np.testing.assert_allclose(res.rotor_speeds, np.tile(ic["rotor_speeds"], (1001, 1)), rtol=1e-12)


def _manoeuvre(veh):
    """A smooth tumbling flight: rotor speeds ±5 % around hover, initial twist."""
    h = hover_initial_condition(veh)["rotor_speeds"]

    def speeds(t):
        return h * (1 + 0.05 * np.array([np.sin(3 * t), np.sin(2 * t + 1), np.cos(2.5 * t),
                                         np.sin(1.7 * t + 0.3)]))
    v0 = np.array([1.0, 0.5, -0.2, 0.3, -0.2, 0.5])
    return speeds, v0


def _state_error(veh, a, b):
    return np.linalg.norm(np.concatenate([pin.difference(veh.model, a.q[-1], b.q[-1]),
                                          b.v[-1] - a.v[-1]]))


def test_rk4_is_fourth_order_on_a_smooth_manoeuvre(phantom2_lumped):
    veh = phantom2_lumped
    speeds, v0 = _manoeuvre(veh)
    T = 2.0
    ref = simulate(veh, T, v0=v0, speeds=speeds, dt=T / 800)
    assert ref.attitude_error()[-1] > 0.5  # the manoeuvre really rotates the body
    e = [_state_error(veh, ref, simulate(veh, T, v0=v0, speeds=speeds, dt=T / n)) for n in (25, 50, 100)]
    ratios = [e[0] / e[1], e[1] / e[2]]
    for r in ratios:
        assert 14.0 < r < 18.0, (e, ratios)


def test_quaternion_stays_on_the_unit_sphere(phantom2_lumped):
    speeds, v0 = _manoeuvre(phantom2_lumped)
    res = simulate(phantom2_lumped, 2.0, v0=v0, speeds=speeds, dt=0.05)
    assert np.abs(np.linalg.norm(res.q[:, 3:7], axis=1) - 1).max() < 1e-13


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_adaptive_meets_its_tolerance_against_fine_rk4(phantom2_lumped, tol):
    veh = phantom2_lumped
    speeds, v0 = _manoeuvre(veh)
    T = 2.0
    ref = simulate(veh, T, v0=v0, speeds=speeds, dt=T / 800)  # error ~1e-11
    res = simulate(veh, T, v0=v0, speeds=speeds, dt=0.25, method="adaptive", rtol=tol, atol=tol)
    assert res.success, res.message
    assert len(res.t) == 9 and res.t[-1] == pytest.approx(T)
    y = np.concatenate([pin.difference(veh.model, veh.neutral(), ref.q[-1]), ref.v[-1]])
    # tolerances bound the *local* error (next test); over ~20-60 steps the global error stays
    # within 10x the tolerance scale
    bound = 10 * (tol + tol * np.abs(y).max())
    assert _state_error(veh, ref, res) < bound
    assert res.steps < 200


@pytest.mark.parametrize("h", [0.2, 0.1, 0.05, 0.02])
def test_dopri5_error_estimate_bounds_the_true_local_error(phantom2_lumped, h):
    """The controller accepts a step when the embedded estimate is <= 1 in the scaled norm; the
    true local error of the propagated 5th-order solution (vs fine RK4) is below the estimate."""
    veh = phantom2_lumped
    speeds, v0 = _manoeuvre(veh)
    q0 = veh.neutral()

    def accel(t, q, v):
        return forward_dynamics(veh, q, v, np.zeros(veh.model.nv), speeds(t))
    st = erk_step(veh.model, DOPRI5, accel, 0.0, q0, v0, h)
    assert st.evaluations == 7
    ref = simulate(veh, h, v0=v0, speeds=speeds, dt=h / 200)
    true = np.concatenate([pin.difference(veh.model, ref.q[-1], st.q), st.v - ref.v[-1]])
    for tol in (1e-6, 1e-9):
        sc = _scale(veh.model, q0, v0, st.q, st.v, tol, tol)
        assert error_norm(true, sc) < error_norm(st.error, sc)


def test_adaptive_error_shrinks_with_the_tolerance(phantom2_lumped):
    veh = phantom2_lumped
    speeds, v0 = _manoeuvre(veh)
    ref = simulate(veh, 1.0, v0=v0, speeds=speeds, dt=1 / 400)
    loose = simulate(veh, 1.0, v0=v0, speeds=speeds, dt=0.5, method="adaptive", rtol=1e-5, atol=1e-5)
    tight = simulate(veh, 1.0, v0=v0, speeds=speeds, dt=0.5, method="adaptive", rtol=1e-9, atol=1e-9)
    assert _state_error(veh, ref, tight) < 1e-2 * _state_error(veh, ref, loose)
    assert tight.steps > loose.steps


def test_non_finite_state_stops_with_success_false(phantom2_lumped):
    res = simulate(phantom2_lumped, 1.0, speeds=np.full(4, 1e200), dt=0.01)
    assert not res.success
    assert "non-finite" in res.message
    assert res.t[-1] < 1.0
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.v))


def test_voltage_input_reproduces_the_hover(phantom2):
    ic = hover_initial_condition(phantom2)
    motors = motor_joints(phantom2)
    assert len(motors) == 4
    # eq. 3.1.22: u = (R/k) τ + k θ̇ with the hover motor torques and speeds
    u = [m.resistance / m.torque_constant * sign * ic["torques"][iv - 6]
         + m.torque_constant * sign * ic["v0"][iv] for _, iv, sign, m in motors]
    res = simulate(phantom2, 2.0, q0=ic["q0"], v0=ic["v0"], voltages=u, dt=0.01)
    assert res.success
    assert np.linalg.norm(res.position[-1]) < 1e-9
    np.testing.assert_allclose(res.joint_torques[-1], ic["torques"], rtol=1e-9)
    np.testing.assert_allclose(res.voltages[-1, :4], u, rtol=1e-12)


def test_outputs_wrenches_and_power_at_hover(phantom2_lumped):
    veh = phantom2_lumped
    ic = hover_initial_condition(veh)
    res = simulate(veh, 0.1, speeds=ic["speeds"], dt=0.05)
    w = ic["rotor_speeds"]
    # total rotor wrench in {b} = allocation matrix · θ̇² (eq. 3.1.18), and it balances gravity
    np.testing.assert_allclose(res.rotor_wrenches_b[0].sum(axis=0), allocation_matrix(veh) @ w**2,
                               atol=1e-12)
    assert res.rotor_wrenches_b[0].sum(axis=0)[5] == pytest.approx(veh.mass * 9.81, rel=1e-9)
    kd = np.array([r.k_drag[2] for r in veh.rotors])
    np.testing.assert_allclose(res.mechanical_power[0], kd * w**3, rtol=1e-12)
    # electrical power = mechanical + copper loss (u i = τ θ̇ + R i²)
    for i, r in enumerate(veh.rotors):
        tau = kd[i] * w[i] ** 2
        loss = r.motor.resistance * (tau / r.motor.torque_constant) ** 2
        assert res.electrical_power[0, i] == pytest.approx(res.mechanical_power[0, i] + loss, rel=1e-12)


def test_sampled_inputs_linear_and_hold():
    s = as_signal([[0.0, 1.0], [2.0, 3.0]], 2, "x", times=[0.0, 1.0])
    np.testing.assert_allclose(s(0.25), [0.5, 1.5])
    np.testing.assert_allclose(s(-1.0), [0.0, 1.0])
    np.testing.assert_allclose(s(5.0), [2.0, 3.0])
    z = as_signal([[0.0, 1.0], [2.0, 3.0]], 2, "x", times=[0.0, 1.0], interpolation="hold")
    np.testing.assert_allclose(z(0.999), [0.0, 1.0])
    np.testing.assert_allclose(z(1.0), [2.0, 3.0])
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        as_signal([[0.0, 1.0, 2.0]], 2, "x", times=[0.0, 1.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        as_signal([[0.0, 1.0], [2.0, 3.0]], 2, "x", times=[1.0, 1.0])
    with pytest.raises(ValueError, match="shape"):
        as_signal(lambda t: [1.0], 2, "speeds")(0.0)


def test_sampled_speeds_match_the_function_they_sample(phantom2_lumped):
    veh = phantom2_lumped
    speeds, v0 = _manoeuvre(veh)
    a = simulate(veh, 1.0, v0=v0, speeds=speeds, dt=0.01)
    # every RK4 stage time (multiples of dt/2; c = 1 one ulp below) is a sample: interpolation
    # returns the samples, to rounding
    grid = np.linspace(0, 1, 2001)
    b = simulate(veh, 1.0, v0=v0, speeds=np.array([speeds(t) for t in grid]), t_grid=grid, dt=0.01)
    assert _state_error(veh, a, b) < 1e-13
    # stage times between samples: piecewise-linear error ~ (Δt²/8)|f''| ≈ 1e-6 relative
    grid = np.linspace(0, 1, 1501)
    c = simulate(veh, 1.0, v0=v0, speeds=np.array([speeds(t) for t in grid]), t_grid=grid, dt=0.01)
    assert 0 < _state_error(veh, a, c) < 1e-5


def test_bad_inputs_are_named(phantom2, phantom2_lumped):
    with pytest.raises(ValueError, match="speeds"):
        simulate(phantom2_lumped, 1.0, speeds=np.ones(3))
    with pytest.raises(ValueError, match="no input rotors"):
        simulate(phantom2, 1.0, speeds=np.ones(4))
    with pytest.raises(ValueError, match="method"):
        simulate(phantom2, 1.0, method="euler")
    with pytest.raises(ValueError, match="duration"):
        simulate(phantom2, -1.0)


def test_mavpin_simulate_is_callable(phantom2_lumped):
    ic = hover_initial_condition(phantom2_lumped)
    res = mavpin.simulate(phantom2_lumped, 0.05, speeds=ic["speeds"], dt=0.01)
    assert res.success and len(res.t) == 6


def test_export_csv_npz(tmp_path, phantom2_lumped):
    ic = hover_initial_condition(phantom2_lumped)
    res = simulate(phantom2_lumped, 0.05, speeds=ic["speeds"], dt=0.01)
    res.to_csv(tmp_path / "a.csv")
    names, data = res.columns()
    back = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=2)  # header line, column names
    np.testing.assert_array_equal(back, data)
    res.to_npz(tmp_path / "a.npz")
    z = np.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(z["q"], res.q)


def test_cli_simulate_json_csv(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--duration", "0.5",
                          "--dt", "0.01", "--json", "--csv", str(tmp_path / "s.csv"),
                          "--plot", str(tmp_path / "s.png")],
                         capture_output=True, text=True, env=env, check=True)
    s = json.loads(out.stdout)
    assert s["success"] and s["drift"] < 1e-12 and s["steps"] == 50
    assert (tmp_path / "s.csv").stat().st_size > 0 and (tmp_path / "s.png").stat().st_size > 0
    txt = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--rotors", "lumped",
                          "--speeds", "800", "800", "800", "800", "--duration", "0.2"],
                         capture_output=True, text=True, env=env, check=True).stdout
    assert "final position" in txt and "drift" in txt and "max speed" in txt
    bad = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--speeds", "800"],
                         capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "4 rotors" in bad.stderr


@pytest.mark.parametrize("name", mavpin.list_vehicles())
def test_every_bundled_vehicle_holds_its_hover(name):
    veh = mavpin.load_vehicle(name, rotors="lumped")
    ic = hover_initial_condition(veh)
    assert ic["feasible"], ic["message"]
    res = simulate(veh, 0.5, q0=ic["q0"], v0=ic["v0"], speeds=ic["speeds"], torques=ic["torques"],
                   dt=0.01)
    assert res.success
    assert res.path_error().max() < 1e-10
    assert res.attitude_error().max() < 1e-10
    if veh.model.nv > 6:  # tilt/arm joints stay at rest
        assert np.abs(res.v[:, 6:] - ic["v0"][6:]).max() < 1e-10


def test_voltage_inputs_drive_tilt_motors_through_the_motor_model():
    veh = mavpin.load_vehicle("tiltrotor")
    ic = hover_initial_condition(veh)
    motors = motor_joints(veh)
    assert [m[0] for m in motors][:2] == ["tilt1_joint", "rotor1"]
    u0 = np.array([m.resistance / m.torque_constant * sign * ic["torques"][iv - 6]
                   + m.torque_constant * sign * ic["v0"][iv] for _, iv, sign, m in motors])
    u = u0.copy()
    u[0] += 0.5  # tilt motor 1: +0.5 V above its holding voltage
    # the back-EMF damping k²/R on the small tilt inertia is stiff (time constant ~1e-4 s): RK4
    # at dt = 5 ms diverges and says so; at 1 ms it is stable, and the adaptive method agrees
    bad = simulate(veh, 0.3, q0=ic["q0"], v0=ic["v0"], voltages=u, dt=0.005)
    assert not bad.success and "stopped" in bad.message
    res = simulate(veh, 0.3, q0=ic["q0"], v0=ic["v0"], voltages=u, dt=0.001)
    assert res.success
    ada = simulate(veh, 0.3, q0=ic["q0"], v0=ic["v0"], voltages=u, dt=0.01, method="adaptive")
    assert ada.success
    np.testing.assert_allclose(ada.v[-1], res.v[-1], rtol=1e-5, atol=1e-6)
    tilt = veh.joint("tilt1_joint")
    assert abs(res.v[-1, tilt.idx_v]) > 1e-3  # the tilt joint moves
    for (name, iv, sign, m), uk in zip(motors, u):
        # τ = (k/R)(u − k θ̇) at every output time (thesis eq. 3.1.22 solved for τ)
        expected = sign * m.torque_constant / m.resistance * (uk - m.torque_constant * sign * res.v[:, iv])
        np.testing.assert_allclose(res.joint_torques[:, iv - 6], expected, rtol=1e-12, atol=1e-15)
    k = list(res.actuator_names).index("tilt1_joint")
    np.testing.assert_allclose(res.voltages[:, k], u[0], rtol=1e-12)


def test_cli_help_states_units_and_frames():
    for cmd in ("simulate", "trim"):
        out = subprocess.run([sys.executable, "-m", "mavpin.cli", cmd, "--help"], capture_output=True,
                             text=True, check=True).stdout
        for word in ("rad/s", "{s}", "{b}", "[m/s]" if cmd == "trim" else "[s]", "z up"):
            assert word in out, (cmd, word)


def test_progress_is_printed_for_long_runs_only(capsys):
    from mavpin.cli.simulate import _progress_printer

    assert _progress_printer(False, 2000) is None
    assert _progress_printer(True, 10**6) is None
    report = _progress_printer(False, 5000)
    for t in np.linspace(0.001, 50.0, 5000):
        report(float(t), 50.0)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 10 and "100 %" in err[-1] and "of 50 s" in err[0]


def test_zero_order_hold_inputs_with_jumps_on_the_step_grid(phantom2_lumped):
    """Stages at c = 1 see the left limit: with jumps on the step grid RK4 keeps its order, and
    the adaptive method with the jumps on its output grid meets its tolerance."""
    veh = phantom2_lumped
    h = hover_initial_condition(veh)["rotor_speeds"]
    grid = [0.0, 0.25, 0.75]
    vals = np.array([h, h * [1.02, 1, 1.02, 1], h * [1, 1.01, 1, 0.99]])
    kw = dict(speeds=vals, t_grid=grid, interpolation="hold")
    ref = simulate(veh, 1.0, **kw, dt=1 / 1024)
    assert ref.summary()["drift"] > 1e-2  # the jumps really move the vehicle
    e64 = _state_error(veh, ref, simulate(veh, 1.0, **kw, dt=1 / 64))
    e32 = _state_error(veh, ref, simulate(veh, 1.0, **kw, dt=1 / 32))
    assert e64 < 1e-9 and 12 < e32 / e64 < 20
    ada = simulate(veh, 1.0, **kw, dt=0.25, method="adaptive", rtol=1e-9, atol=1e-9)
    assert _state_error(veh, ref, ada) < 1e-9
    # jumps inside steps: RK4 drops to first order, the adaptive method still converges
    assert _state_error(veh, ref, simulate(veh, 1.0, **kw, dt=0.1)) > 1e-3
    loose = simulate(veh, 1.0, **kw, dt=0.5, method="adaptive", rtol=1e-6, atol=1e-6)
    tight = simulate(veh, 1.0, **kw, dt=0.5, method="adaptive", rtol=1e-9, atol=1e-9)
    assert _state_error(veh, ref, tight) < 1e-2 * _state_error(veh, ref, loose)
    assert tight.rejected > 0


def test_cli_simulate_engines_agree(tmp_path):
    """``mavpin simulate --engine compiled`` (issue 13): the compiled RK4 step gives the Pinocchio
    engine's trajectory to rounding; an option it cannot serve is refused in one line."""
    env = dict(os.environ, MPLBACKEND="Agg")
    ends = {}
    for engine in ("pinocchio", "compiled"):
        out = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "quad_tilt_wing", "--trim", "8",
                              "--duration", "0.3", "--dt", "0.002", "--engine", engine, "--csv",
                              str(tmp_path / f"{engine}.csv"), "--json"],
                             capture_output=True, text=True, env=env, check=True)
        s = json.loads(out.stdout)
        assert s["success"] and s["engine"] == engine
        ends[engine] = np.loadtxt(tmp_path / f"{engine}.csv", delimiter=",", skiprows=2)[-1]  # meta, header
    assert np.abs(ends["pinocchio"] - ends["compiled"]).max() <= 1e-9 * max(1.0, np.abs(ends["pinocchio"]).max())
    bad = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--duration", "0.1",
                          "--engine", "compiled", "--method", "adaptive"], capture_output=True, text=True, env=env)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    # the default (auto) takes the compiled step where it applies, else says why it did not
    auto = json.loads(subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--duration", "0.1",
                                      "--json"], capture_output=True, text=True, env=env, check=True).stdout)
    assert auto["engine"] == "compiled" and "engine_note" not in auto
    adaptive = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "phantom2", "--duration", "0.1",
                               "--method", "adaptive", "--json"], capture_output=True, text=True, env=env, check=True)
    s = json.loads(adaptive.stdout)
    assert s["engine"] == "pinocchio" and "RK4" in s["engine_note"] and "RK4" in adaptive.stderr
