"""Trim (mavpin issue 4, item 7): hover, level and climbing flight, the Pinocchio re-check,
honest failure, a simulation that stays in trim, and the CLI."""
import json
import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.aero.pinocchio_path import aero_wrenches
from mavpin.description.registry import bundled_file
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics
from mavpin.simulation import simulate
from mavpin.spatial import force_from_pin
from mavpin.steady_flight import RESIDUAL_TOL, attitude, trim
from mavpin.wrenches import allocation_matrix, gravity_wrench_body, hover

LEVEL_SPEED = 8.0  # m/s: the documented level-flight trim of quad_fixed_wing (docs/simulation.md)


@pytest.fixture(scope="module")
def qfw():
    return mavpin.load_vehicle("quad_fixed_wing")


@pytest.fixture(scope="module")
def qfw_trim(qfw):
    return trim(qfw, LEVEL_SPEED)


@pytest.fixture(scope="module")
def qfw_static():
    """quad_fixed_wing with the thesis's static rotors (its bundled rotors are momentum rotors)."""
    from dataclasses import replace

    from mavpin.description.types import STATIC_FLOW

    v = mavpin.load_vehicle("quad_fixed_wing")
    return replace(v, rotors=tuple(replace(r, flow=STATIC_FLOW) for r in v.rotors))


def test_quad_fixed_wing_level_flight_trim(qfw, qfw_trim):
    r = qfw_trim
    assert r.success and r.feasible, r.message
    assert r.solver_status == "Solve_Succeeded"
    assert r.residual <= RESIDUAL_TOL
    assert abs(r.roll) < 1e-9
    assert r.pitch > 0  # nose down: the rotors' thrust must also pull forward
    # the wings carry part of the weight: rotor power below hover
    assert r.power < r.hover_power
    assert r.power_saved > 0.05
    assert r.hover_power == pytest.approx(sum(
        float(ro.axis @ (ro.k_drag * ro.axis)) * w**3 for ro, w in zip(qfw.rotors, hover(qfw).speeds)))


def test_trim_is_an_equilibrium_of_the_pinocchio_dynamics(qfw, qfw_trim):
    r = qfw_trim
    # state consistent with the flight path: body velocity R_sbᵀ v_s, no rotation
    R = pin.Quaternion(r.q[3:7]).matrix()
    np.testing.assert_allclose(R @ r.v[0:3], [LEVEL_SPEED, 0, 0], atol=1e-12)
    np.testing.assert_allclose(r.v[3:6], 0, atol=0)
    tau = np.concatenate([np.zeros(6), r.joint_torques])
    a = forward_dynamics(qfw, r.q, r.v, tau, r.omega_inputs)
    assert np.abs(a).max() <= RESIDUAL_TOL


def test_level_trim_matches_an_independent_force_balance(qfw_static):
    """With body-fixed rotor axes along z_b, the rotors make no x_b force: the pitch is the root
    of the x_b balance of aerodynamics and gravity alone, and the speeds then solve the linear
    allocation A θ̇² = −(aero + gravity) (static rotors: their thrust is A θ̇² in any flow)."""
    qfw = qfw_static
    qfw_trim = trim(qfw, LEVEL_SPEED)
    def body_wrenches(pitch):
        q = qfw.neutral()
        q[3:7] = pin.Quaternion(attitude(0.0, pitch)).coeffs()
        v = np.zeros(qfw.model.nv)
        v[0:3] = attitude(0.0, pitch).T @ np.array([LEVEL_SPEED, 0, 0])
        fext = aero_wrenches(qfw, q, v)
        data = qfw.data()
        pin.forwardKinematics(qfw.model, data, q)
        F = pin.Force.Zero()
        for j in range(1, qfw.model.njoints):
            F += (data.oMi[1].inverse() * data.oMi[j]).act(fext[j])
        return force_from_pin(F.vector) + gravity_wrench_body(qfw, q), q

    lo, hi = 0.0, 0.2
    assert body_wrenches(lo)[0][3] < 0 < body_wrenches(hi)[0][3]  # drag vs gravity along x_b
    for _ in range(80):  # bisection on f_x(pitch)
        mid = 0.5 * (lo + hi)
        if body_wrenches(mid)[0][3] < 0:
            lo = mid
        else:
            hi = mid
    pitch = 0.5 * (lo + hi)
    assert qfw_trim.pitch == pytest.approx(pitch, abs=1e-9)
    W, q = body_wrenches(pitch)
    u = np.linalg.lstsq(allocation_matrix(qfw, q), -W, rcond=None)[0]
    np.testing.assert_allclose(qfw_trim.rotor_speeds, np.sqrt(u), rtol=1e-9)


def test_simulation_from_the_trim_stays_in_trim_for_10_s(qfw, qfw_trim):
    res = simulate(qfw, 10.0, **qfw_trim.initial_condition(), dt=0.01)
    assert res.success, res.message
    path_error = res.path_error(qfw_trim.velocity_world())
    assert res.position[-1][0] == pytest.approx(10 * LEVEL_SPEED, abs=1e-7)
    assert path_error.max() < 1e-7  # measured 2e-10 m
    assert res.attitude_error().max() < 1e-9  # measured 5e-12 rad


def test_climbing_flight_trim(qfw, qfw_trim):
    r = trim(qfw, LEVEL_SPEED, climb=0.1)
    assert r.success and r.feasible, r.message
    assert r.residual <= RESIDUAL_TOL
    R = pin.Quaternion(r.q[3:7]).matrix()
    np.testing.assert_allclose(R @ r.v[0:3], LEVEL_SPEED * np.array([np.cos(0.1), 0, np.sin(0.1)]),
                               atol=1e-12)
    assert r.power > qfw_trim.power  # climbing costs power


def test_multirotor_trim_is_the_hover(qfw):
    veh = mavpin.load_vehicle("phantom2")
    r = trim(veh)
    assert r.success and r.feasible
    np.testing.assert_allclose(r.rotor_speeds, hover(veh).speeds, rtol=0, atol=0)
    assert r.power == pytest.approx(4 * 2.2518e-8 * 800.1599**3, rel=1e-6)
    assert r.power_saved == pytest.approx(0.0, abs=1e-15)
    assert r.residual < 1e-12
    # phantom2 has motors: voltages u = (R/k) τ + k θ̇ are reported for every rotor
    assert sorted(r.voltages) == ["rotor1", "rotor2", "rotor3", "rotor4"]


def test_no_trim_within_limits_is_reported_not_claimed(qfw):
    r = trim(qfw, 25.0)
    assert r.success and not r.feasible  # a trim exists, but only with rotors above speed_max
    assert "no trim within the limits" in r.message
    assert r.violations and all("outside" in v for v in r.violations)
    assert r.rotor_speeds.max() > qfw.rotors[0].speed_max
    strict = trim(qfw, 25.0, relax=False)
    assert not strict.success and not strict.feasible
    assert "no trim found" in strict.message


@pytest.mark.parametrize("name", ["tiltrotor", "quad_tilt_wing"])
def test_forward_flight_trim_of_tilting_vehicles(name):
    veh = mavpin.load_vehicle(name)
    r = trim(veh, 5.0)
    assert r.success and r.feasible, r.message
    assert r.residual <= RESIDUAL_TOL
    assert set(r.joint_angles) == {j.name for j in veh.joints if j.role != "rotor"}


def test_bad_trim_arguments(qfw):
    with pytest.raises(ValueError, match="speed"):
        trim(qfw, -1.0)
    with pytest.raises(ValueError, match="climb"):
        trim(qfw, 5.0, climb=2.0)


def test_mavpin_trim_is_callable(qfw):
    assert mavpin.trim(qfw).success


def test_cli_trim():
    env = dict(os.environ, MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "mavpin.cli", "trim", "quad_fixed_wing", "--speed", str(LEVEL_SPEED)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True).stdout
    assert "trim found, within limits" in out and "saved +46." in out  # momentum rotors (docs/aerodynamics.md)
    assert "breakdown      axial" in out
    js = json.loads(subprocess.run(cmd + ["--json"], capture_output=True, text=True, env=env,
                                   check=True).stdout)
    assert js["feasible"] and js["residual"] <= RESIDUAL_TOL and js["power_saved"] > 0.05
    bad = subprocess.run([sys.executable, "-m", "mavpin.cli", "trim", "quad_fixed_wing", "--speed", "25",
                          "--json"], capture_output=True, text=True, env=env)
    assert bad.returncode == 1 and not json.loads(bad.stdout)["feasible"]


def test_trim_in_a_headwind_holds_station(qfw, qfw_trim):
    """Galilean check of the wind path: at rest in a wind of −8 m/s along x the airspeed is the
    trim's, so the trim's attitude and inputs hold the vehicle still."""
    ic = qfw_trim.initial_condition()
    ic["v0"][0:3] = 0.0
    res = simulate(qfw, 2.0, **ic, dt=0.01, wind=[-LEVEL_SPEED, 0.0, 0.0])
    assert res.success
    assert np.linalg.norm(res.position, axis=1).max() < 1e-9
    assert res.attitude_error().max() < 1e-9
    calm = simulate(qfw, 0.01, **qfw_trim.initial_condition(), dt=0.01)
    np.testing.assert_allclose(res.aero_wrench_b[0], calm.aero_wrench_b[0], rtol=1e-12, atol=1e-14)


def test_cli_simulate_from_trim():
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "quad_fixed_wing", "--trim",
                          str(LEVEL_SPEED), "--duration", "1", "--json"], capture_output=True, text=True,
                         check=True).stdout
    s = json.loads(out)
    assert s["success"] and s["drift"] < 1e-9 and s["attitude_change"] < 1e-9
    assert s["final_position"][0] == pytest.approx(LEVEL_SPEED, abs=1e-9)


def test_motor_voltage_limit_is_checked(tmp_path):
    """phantom2 with voltage_max = 8 V: its hover needs 8.58 V per motor (eq. 3.1.22)."""
    src = bundled_file("phantom2").read_text()
    assert src.count('voltage_max="12.6"') == 4
    path = tmp_path / "phantom2_8V.urdf"
    path.write_text(src.replace('voltage_max="12.6"', 'voltage_max="8.0"'))
    veh = mavpin.load_vehicle(str(path))
    r = trim(veh)  # hover: speeds within limits, voltages not
    assert r.success and not r.feasible
    assert all(r.voltages[n] == pytest.approx(8.583, abs=1e-3) for n in r.voltages)
    assert len(r.violations) == 4 and all("voltage_max 8.0 V" in v for v in r.violations)
    f = trim(veh, 5.0)  # NLP: no trim within the limits; the relaxed one breaks the voltage limit
    assert f.success and not f.feasible and "no trim within the limits" in f.message
    assert any("motor voltage" in v for v in f.violations)
