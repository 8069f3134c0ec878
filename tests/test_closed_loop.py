"""Closed-loop flight (issue 13, parts 1-2): the SE(3) controller, its allocation and saturation,
the closed-loop runner and its disturbances, on real Pinocchio models of bundled vehicles."""
from dataclasses import replace

import numpy as np
import pytest

import mavpin
from mavpin.control import (AllocationError, FixedTarget, SE3Controller, TrajectoryReference,
                            controller_names, make_controller, register_controller, run_closed_loop)
from mavpin.control.closed_loop import Disturbances
from mavpin.control.models import scaled_vehicle, with_body_drag
from mavpin.control.se3 import authority, saturate
from mavpin.simulation import hover_initial_condition
from mavpin.trajectory import Trajectory
from mavpin.wind import OneMinusCosineGust, as_wind


@pytest.fixture(scope="module")
def phantom2():
    return mavpin.load_vehicle("phantom2")


@pytest.fixture(scope="module")
def phantom2_lumped():
    return mavpin.load_vehicle("phantom2", rotors="lumped")


def test_hover_command_is_the_hover_solution(phantom2):
    ic = hover_initial_condition(phantom2)
    c = SE3Controller(phantom2, FixedTarget([0.0, 0.0, 0.0]))(0.0, ic["q0"], ic["v0"])
    assert not c.saturated
    assert np.allclose(c.rotor_speeds, ic["rotor_speeds"], rtol=1e-12)
    assert c.thrust == pytest.approx(phantom2.mass * 9.81, rel=1e-12)


def test_vehicle_without_yaw_authority_is_refused_with_the_rank(phantom2):
    # every rotor turning the same way: the drag torques all point one way, yaw is lost
    same = tuple(replace(r, axis=np.abs(r.axis), spin=1) for r in phantom2.rotors)
    veh = replace(phantom2, rotors=same)
    assert authority(veh)[0] == 3
    with pytest.raises(AllocationError, match="allocation_rank 3"):
        SE3Controller(veh, [0.0, 0.0, 1.0])


def test_saturation_keeps_thrust_then_roll_pitch_then_yaw(phantom2):
    ctrl = SE3Controller(phantom2, [0, 0, 0])
    _, A4 = authority(phantom2)
    P = np.linalg.pinv(A4)
    f = phantom2.mass * 9.81
    parts = (np.array([0, 0, 0, f]), np.array([1.0, 0.0, 0.0, 0.0]), np.array([0, 0, 0.5, 0.0]))
    u, scales, clipped = saturate(P, parts, ctrl.u_lo, ctrl.u_hi)
    w = A4 @ u
    assert not clipped and np.all(u <= ctrl.u_hi * (1 + 1e-12)) and np.all(u >= ctrl.u_lo)
    assert w[3] == pytest.approx(f, rel=1e-12)                  # thrust kept exactly
    assert 0 < scales[0] < 1 and 0 < scales[1] < 1             # roll scaled down to fit, yaw gets what is left
    assert w[0] == pytest.approx(1.0 * scales[0], rel=1e-9) and w[2] == pytest.approx(0.5 * scales[1], rel=1e-9)
    assert np.isclose(u, ctrl.u_hi, rtol=1e-9).sum() + np.isclose(u, ctrl.u_lo, atol=1e-6).sum() >= 1  # a limit binds
    # a moment that fits passes unchanged
    small = (parts[0], 0.01 * parts[1], 0.001 * parts[2])
    u, scales, _ = saturate(P, small, ctrl.u_lo, ctrl.u_hi)
    assert scales == [1.0, 1.0] and np.allclose(A4 @ u, [0.01, 0, 0.0005, f], rtol=1e-9)


def test_hover_at_the_start_stays_there(phantom2_lumped):
    ic = hover_initial_condition(phantom2_lumped)
    r = run_closed_loop(phantom2_lumped, 0.5, SE3Controller(phantom2_lumped, [0, 0, 0]),
                        q0=ic["q0"], v0=ic["v0"], control_rate=100, dt=2e-3)
    assert r.success and r.position_error.max() < 1e-9 and r.tracking()["saturation_fraction"] == 0.0
    assert r.run.t[-1] == pytest.approx(0.5) and r.command_times.size == 50


@pytest.fixture(scope="module")
def gusty_plant(phantom2):
    """phantom2 (rotor bodies) 10 % heavier and with 10 % more inertia than its controller's model,
    with body drag for the wind to act on, in a 3 m/s 1-cosine gust."""
    plant = scaled_vehicle(with_body_drag(phantom2, 0.05, 0.02), 0.1, 0.1)
    return plant, OneMinusCosineGust((3.0, 0.0, 0.0), start=1.0, length=1.0)


def test_step_with_gust_mass_error_noise_and_delay_converges(phantom2, gusty_plant):
    """To a point 0.39 m away, through the gust, with 2 rad/s rotor noise and 10 ms delay: it gets
    there (integral action removes the mass error) within every limit."""
    plant, gust = gusty_plant
    assert plant.mass == pytest.approx(1.1 * phantom2.mass)
    ic = hover_initial_condition(phantom2)
    r = run_closed_loop(plant, 4.0, SE3Controller(phantom2, FixedTarget([0.3, 0.0, 0.25], yaw=0.2)),
                        q0=ic["q0"], v0=ic["v0"], control_rate=200, dt=1e-3, wind=gust,
                        disturbances=Disturbances(rotor_noise=2.0, rotor_delay=0.01, seed=3), engine="compiled")
    tr = r.tracking()
    assert r.success, r.run.message
    assert r.position_error[0] == pytest.approx(np.hypot(0.3, 0.25), rel=1e-12)  # the start
    assert tr["max_position_error_m"] < 0.45                   # the heavier plant sags a little first
    assert tr["final_position_error_m"] < 0.05
    # the commands are delayed by two control periods and noisy
    assert np.allclose(r.applied[5:], r.commanded[3:-2], atol=5 * 2.0 * 3)
    assert not np.allclose(r.applied[5:], r.commanded[3:-2], atol=1e-9)


def test_engines_agree_in_closed_loop(phantom2, gusty_plant):
    plant, gust = gusty_plant
    ic = hover_initial_condition(phantom2)
    runs = [run_closed_loop(plant, 0.3, SE3Controller(phantom2, [0.2, 0.1, 0.1]), q0=ic["q0"], v0=ic["v0"],
                            wind=gust, disturbances=Disturbances(3.0, 0.005, 1), engine=e)
            for e in ("pinocchio", "compiled")]
    assert np.abs(runs[0].run.q - runs[1].run.q).max() < 1e-9
    assert np.array_equal(runs[0].commanded, runs[1].commanded) or \
        np.abs(runs[0].commanded - runs[1].commanded).max() < 1e-6


def test_speed_loop_follows_the_command_like_a_first_order_lag(phantom2):
    ic = hover_initial_condition(phantom2)
    w0 = ic["rotor_speeds"][0]
    cmd = ic["rotor_speeds"] * np.array([1.05, 1, 1, 1])
    r = run_closed_loop(phantom2, 0.06, lambda t, q, v: cmd, q0=ic["q0"], v0=ic["v0"], control_rate=100,
                        dt=1e-3, motor_time_constant=0.02)
    # after one time constant ~63 % of the step (the body's motion couples a little)
    k = int(np.argmin(np.abs(r.run.t - 0.02)))
    frac = (r.run.rotor_speeds[k, 0] - w0) / (cmd[0] - w0)
    assert 0.55 < frac < 0.72


def test_gust_shape_and_symbolic_form():
    import casadi as ca

    g = OneMinusCosineGust((3.0, 0.0, -1.0), start=1.0, length=2.0, base=(1.0, 0.0, 0.0))
    at = [g(np.zeros(3), t) for t in (0.0, 1.0, 2.0, 3.0, 4.0)]
    assert np.allclose(at, [[1, 0, 0], [1, 0, 0], [4, 0, -1], [1, 0, 0], [1, 0, 0]], atol=1e-15)
    assert np.allclose(g(np.zeros(3), 1.5), [1 + 1.5, 0, -0.5])
    t = ca.SX.sym("t")
    f = ca.Function("w", [t], [as_wind(g).at(ca.SX.zeros(3), t)])
    assert np.allclose(np.asarray(f(1.5)).ravel(), g(np.zeros(3), 1.5), atol=1e-15)
    with pytest.raises(ValueError, match="length"):
        OneMinusCosineGust(length=0.0)


def test_trajectory_reference_velocity_and_acceleration(phantom2_lumped):
    """p(t) = (t², 0, 0.5 t) with the body yawed by 0.3 rad: v_s = (2t, 0, 0.5), a = (2, 0, 0)."""
    veh = phantom2_lumped
    t = np.linspace(0.0, 2.0, 41)
    yaw = 0.3
    quat = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    q = np.column_stack([t ** 2, 0 * t, 0.5 * t, np.tile(quat, (t.size, 1))])
    v_s = np.column_stack([2 * t, 0 * t, 0.5 + 0 * t])
    v = np.column_stack([v_s @ R, np.zeros((t.size, 3))])   # body frame: R^T v_s
    traj = Trajectory.from_vehicle(veh, t, q, v, {"rotor_speeds": np.full((t.size, 4), 800.0)},
                                   {"rotor_speeds": tuple(r.name for r in veh.rotors)}, {"rotor_speeds": "linear"})
    ref = TrajectoryReference(traj)
    r = ref(1.234)
    assert np.allclose(r.velocity, [2.468, 0, 0.5], atol=1e-3)
    assert np.allclose(r.acceleration, [2, 0, 0], atol=1e-2)
    assert r.yaw == pytest.approx(yaw, abs=1e-12)
    end = ref(5.0)
    assert np.allclose(end.position, [4, 0, 1]) and not end.velocity.any()


def test_simulate_takes_a_controller(phantom2_lumped):
    ic = hover_initial_condition(phantom2_lumped)
    r = mavpin.simulate(phantom2_lumped, 0.2, q0=ic["q0"], v0=ic["v0"],
                        controller=SE3Controller(phantom2_lumped, [0.0, 0.0, 0.1]), control_rate=100, dt=5e-3)
    assert r.success and r.run.steps == 40 and r.tracking()["final_position_error_m"] < 0.1
    with pytest.raises(ValueError, match="controller"):
        mavpin.simulate(phantom2_lumped, 0.2, speeds=ic["speeds"], controller=lambda t, q, v: ic["speeds"])


def test_registry_is_the_extension_point(phantom2_lumped):
    assert "se3" in controller_names()
    register_controller("hold_test", lambda vehicle, reference: (lambda t, q, v: np.full(4, 800.0)))
    c = make_controller("hold_test", phantom2_lumped, FixedTarget([0, 0, 0]))
    assert np.array_equal(c(0.0, None, None), np.full(4, 800.0))
    with pytest.raises(ValueError, match="known: .*se3"):
        make_controller("nope", phantom2_lumped, FixedTarget([0, 0, 0]))


def test_tilt_joints_are_held_while_the_vehicle_climbs():
    """tiltrotor with its rotors lumped (with rotor bodies the reaction of the rotors' speed loops
    on the light tilt links couples tilt and yaw, and the SE(3) hold does not damp it: a known
    limitation, docs/simulation.md)."""
    veh = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    ic = hover_initial_condition(veh)
    r = run_closed_loop(veh, 6.0, SE3Controller(veh, FixedTarget([0.0, 0.0, 0.3])), q0=ic["q0"], v0=ic["v0"],
                        control_rate=50, dt=0.02)
    assert r.success, r.run.message
    assert r.tracking()["final_position_error_m"] < 0.03
    tilt = [j for j in veh.joints if j.role == "tilt"]
    assert tilt and max(abs(r.run.q[-1, j.idx_q]) for j in tilt) < 0.02   # held near neutral


def test_the_closed_loop_example_of_the_simulation_doc_runs():
    """docs/simulation.md's closed-loop block (its commands run in tests/test_simulate_docs.py and
    tests/test_cli_trajectory.py)."""
    from pathlib import Path

    from doc_examples import python_blocks

    doc = (Path(__file__).resolve().parents[1] / "docs" / "simulation.md").read_text(encoding="utf-8")
    section = doc.split("## Closed-loop flight", 1)[1].split("\n### ", 1)[0]
    blocks = python_blocks(section)
    assert len(blocks) == 1
    ns = {}
    exec(compile(blocks[0], "docs/simulation.md", "exec"), ns)
    tr = ns["flight"].tracking()
    assert ns["flight"].success and tr["final_position_error_m"] < 0.05 < tr["max_position_error_m"]
