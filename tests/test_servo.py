"""First-order servo joints (issue 10, build item 2): ``<mavpin:servo>`` / ``[[servo]]`` in the
vehicle description, ``actuation="servo"`` in the plant, the planned command ``θ_c = θ + T_s θ̇``
within its range, and the replay that drives each servo by its law from that command.

One real plan (the tiltrotor demonstration "3 m sideways at level attitude in 3 s", N = 20,
interpreted) with the command range narrowed to ±0.35 rad so that the command rows bind (with the
URDF's ±π/2 range the same plan commands up to 0.44 rad).
"""
from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import mavpin
from mavpin import VehicleFormatError
from mavpin.description.types import Servo
from optimal_control import Planner
from optimal_control.plant import PlantError, load_plant
from optimal_control.problem import OCProblem
from optimal_control.replay import replay
from test_description_helpers import NS, tilt_urdf, write

SERVO = '<mavpin:servo joint="tilt_joint" time_constant="0.05"/>'
COMMAND_RANGE = 0.35  # rad, the test plan's command range (see the module docstring)


def with_elements(*elements: str) -> str:
    text = tilt_urdf()
    return text.replace("</robot>", "".join(f"  {e}\n" for e in elements) + "</robot>")


# --- description -------------------------------------------------------------------------
def test_servo_element_defaults_come_from_the_urdf_limit(tmp_path):
    v = mavpin.load_vehicle(write(tmp_path, with_elements(SERVO)), rotors="lumped")
    j = v.joint("tilt_joint")
    assert j.servo == Servo(time_constant=0.05, rate_max=3.0, command_lower=-1.5, command_upper=1.5)
    assert v.joint("arm2_joint").servo is None


def test_servo_element_explicit_values_and_a_prismatic_joint(tmp_path):
    v = mavpin.load_vehicle(write(tmp_path, with_elements(
        '<mavpin:servo joint="tilt_joint" time_constant="0.02" rate_max="10.5" command_lower="-1" '
        'command_upper="0.5"/>',
        '<mavpin:servo joint="arm2_joint" time_constant="0.1"/>')), rotors="lumped")
    assert v.joint("tilt_joint").servo == Servo(0.02, 10.5, -1.0, 0.5)
    assert v.joint("arm2_joint").servo == Servo(0.1, 1.0, 0.0, 0.1)  # m/s and m of the prismatic <limit>


def test_documented_example_has_a_servo(tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "vehicle-format.md").read_text(encoding="utf-8")
    tail = text[text.index("## Complete example"):]
    start = tail.index("```xml\n") + 7
    v = mavpin.load_vehicle(write(tmp_path, tail[start:tail.index("```", start)], "example.urdf"))
    assert v.joint("tilt1_joint").servo == Servo(0.05, 5.0, -1.57, 1.57)


SIDECAR_URDF = """<?xml version="1.0"?>
<robot name="plain_tilt">
  <link name="base_link"><inertial><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <link name="arm"><inertial><mass value="0.05"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="tilt" type="revolute"><parent link="base_link"/><child link="arm"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0.5" velocity="4"/></joint>
</robot>
"""
SIDECAR = """urdf = "plain.urdf"
[[rotor]]
name = "r"
link = "arm"
spin = 1
k_thrust = [0, 0, 1e-5]
k_drag = [0, 0, 1e-7]
speed_max = 900
"""


def sidecar(tmp_path, servo: str):
    (tmp_path / "plain.urdf").write_text(SIDECAR_URDF)
    path = tmp_path / "side.toml"
    path.write_text(SIDECAR + servo)
    return path


def test_servo_table_in_a_sidecar(tmp_path):
    v = mavpin.load_vehicle(sidecar(tmp_path, '[[servo]]\njoint = "tilt"\ntime_constant = 0.05\nrate_max = 2.5\n'))
    assert v.joint("tilt").servo == Servo(0.05, 2.5, -1.0, 1.0)


@pytest.mark.parametrize("element, value, says", [
    ('<mavpin:servo joint="nope" time_constant="0.05"/>', "nope", "unknown joint"),
    ('<mavpin:servo joint="wing_joint" time_constant="0.05"/>', "fixed", "revolute, continuous or prismatic"),
    ('<mavpin:servo joint="prop_joint" time_constant="0.05"/>', "prop_joint", "rotor"),
    ('<mavpin:servo joint="tilt_joint"/>', "time_constant", "missing required attribute"),
    ('<mavpin:servo joint="tilt_joint" time_constant="-0.05"/>', 'time_constant="-0.05"', "positive number (s)"),
    ('<mavpin:servo joint="tilt_joint" time_constant="5_0"/>', 'time_constant="5_0"', "ASCII"),
    ('<mavpin:servo joint="tilt_joint" time_constant="0.05" rate_max="0"/>', 'rate_max="0"', "positive number (rad/s)"),
    ('<mavpin:servo joint="tilt_joint" time_constant="0.05" command_lower="2"/>', "2", "command_lower must be below"),
    ('<mavpin:servo joint="tilt_joint" time_constant="0.05" gain="3"/>', "gain", "allowed: command_lower"),
])
def test_bad_servo_elements_are_refused_in_one_line(tmp_path, element, value, says):
    with pytest.raises(VehicleFormatError) as info:
        mavpin.load_vehicle(write(tmp_path, with_elements(element), "bad.urdf"))
    msg = str(info.value)
    assert msg.startswith("bad.urdf:") and "<mavpin:servo joint=" in msg, msg
    assert value in msg and says in msg and "\n" not in msg, msg


def test_a_second_servo_on_a_joint_is_refused(tmp_path):
    with pytest.raises(VehicleFormatError, match='joint "tilt_joint" already has a servo'):
        mavpin.load_vehicle(write(tmp_path, with_elements(SERVO, SERVO)))


def test_sidecar_servo_number_written_as_string_is_refused(tmp_path):
    with pytest.raises(VehicleFormatError) as info:
        mavpin.load_vehicle(sidecar(tmp_path, '[[servo]]\njoint = "tilt"\ntime_constant = "0.05"\n'))
    msg = str(info.value)
    assert msg.startswith("side.toml") and '[[servo]] #1 joint="tilt"' in msg and "is a string" in msg, msg


# --- plant and problem -------------------------------------------------------------------
def test_servo_actuation_needs_servo_data_for_every_joint():
    assert load_plant("tiltrotor").actuation == "acceleration"  # the demos stay as they were
    with pytest.raises(PlantError) as info:
        load_plant("quad_arm", actuation="servo")
    assert "arm_joint1" in str(info.value) and "<mavpin:servo" in str(info.value)


def test_servo_rate_max_bounds_the_joint_rates():
    plant = load_plant("tiltrotor", actuation="servo")
    problem = OCProblem.point_to_point(plant, (0.0, 1.0, 0.0), duration=2.0)
    assert np.all(problem.joint_rate_limits == 7.5)  # URDF velocity and servo rate_max agree
    slow = plant.with_servos(Servo(0.05, 2.0, -1.0, 1.0))
    assert np.all(OCProblem.point_to_point(slow, (0.0, 1.0, 0.0), duration=2.0).joint_rate_limits == 2.0)
    for bad in (Servo(0.0), Servo(0.05, 0.0), Servo(0.05, 1.0, 0.5, 0.5)):
        with pytest.raises(PlantError, match="positive finite time_constant"):
            plant.with_servos(bad)
    with pytest.raises(PlantError, match="no joint"):
        plant.with_servos({"nope": Servo(0.05)})
    # the acceleration actuation ignores the servo data
    assert np.all(OCProblem.point_to_point(slow.with_actuation("acceleration"), (0.0, 1.0, 0.0),
                                           duration=2.0).joint_rate_limits == 7.5)


def test_cli_refuses_servo_actuation_without_servo_data():
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "plan", "quad_arm", "--actuation", "servo"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "arm_joint1" in lines[0] and "Traceback" not in out.stderr, out.stderr


# --- a real plan ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def plan():
    plant = load_plant("tiltrotor", actuation="servo")
    plant = plant.with_servos({j.name: replace(j.servo, command_lower=-COMMAND_RANGE, command_upper=COMMAND_RANGE)
                               for j in plant.joints})
    problem = OCProblem.point_to_point(plant, (0.0, 3.0, 0.0), 0.0, duration=3.0, hold_level=True)
    return Planner(plant, 20, compiled=False).solve(problem)


@pytest.mark.xdist_group("servo-plan")  # the module's plan is solved once
def test_servo_plan_is_verified_by_the_servo_law(plan):
    r = plan
    assert r.success, r.summary()
    assert r.max_constraint_violation <= 1e-8
    assert r.replay.position_error <= 1e-3 and r.replay.rotation_error <= 1e-3
    assert not r.replay.limit_violations
    assert np.all(np.abs(r.joint_rates) <= 7.5 + 1e-9)
    for j, tau in zip(r.plant.joints, r.replay.max_joint_torques):
        assert tau <= j.effort


@pytest.mark.xdist_group("servo-plan")  # the module's plan is solved once
def test_servo_command_stays_within_its_range_and_the_range_binds(plan):
    cmd = plan.servo_command
    t = np.linspace(0.0, plan.duration, 2001)
    c = np.array([cmd(x) for x in t])
    h = plan.duration / plan.N
    between = np.abs(cmd.theta_ddot).max() * h * h / 512  # a parabola sampled every h/8 (shooting rows)
    assert np.all(np.abs(c) <= COMMAND_RANGE + between + 1e-9)
    assert np.abs(cmd.nodes).max() >= COMMAND_RANGE - 1e-6  # the command rows are active


@pytest.mark.xdist_group("servo-plan")  # the module's plan is solved once
def test_the_command_makes_the_servo_law_reproduce_the_plan(plan):
    """θ_c = θ + T_s θ̇: integrating the servo law θ̇ = (θ_c − θ)/T_s from θ(0) with the plan's
    command (RK4 on each interval, apart from Pinocchio) lands on the plan's joint nodes; the
    command starts at θ(0) + T_s θ̇(0) and is continuous at the nodes."""
    cmd, r = plan.servo_command, plan
    T = r.plant.servo_time_constants
    assert np.all(T == 0.05) and np.allclose(cmd.time_constants, T)
    np.testing.assert_allclose(cmd(0.0), r.joint_positions[0] + T * r.joint_rates[0], rtol=0, atol=1e-15)
    for k in range(1, r.N):
        np.testing.assert_allclose(cmd.local(k - 1, r.times[k])[0], cmd.local(k, r.times[k])[0],
                                   rtol=0, atol=1e-9)
    th = r.joint_positions[0].copy()
    sub = 200  # RK4 steps per interval (its error ~ (h/T_s)⁴: 2e−7 rad with 20 steps, 2e−11 with 200)
    for k in range(r.N):
        h = (r.times[k + 1] - r.times[k]) / sub
        for i in range(sub):
            t0 = r.times[k] + i * h

            def f(t, x):
                return (cmd.local(k, t)[0] - x) / T

            k1 = f(t0, th)
            k2 = f(t0 + h / 2, th + h / 2 * k1)
            k3 = f(t0 + h / 2, th + h / 2 * k2)
            k4 = f(t0 + h, th + h * k3)
            th = th + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        np.testing.assert_allclose(th, r.joint_positions[k + 1], rtol=0, atol=1e-9)
        np.testing.assert_allclose((cmd.nodes[k + 1] - th) / T, r.joint_rates[k + 1], rtol=0, atol=1e-7)


@pytest.mark.xdist_group("servo-plan")  # the module's plan is solved once
def test_plan_trajectory_carries_the_command(plan):
    tr = plan.trajectory
    cmd = plan.servo_command
    assert tr.input_rules["servo_command"] == "hermite"
    assert tuple(tr.input_names["servo_command"]) == plan.joint_names
    np.testing.assert_array_equal(tr.inputs["servo_command"], cmd.nodes)
    f = tr.input_function("servo_command")
    h = plan.duration / plan.N
    jump = np.abs(np.diff(cmd.theta_ddot, axis=0)).max()
    for t in np.linspace(0.0, plan.duration, 401):  # the documented bound of the Hermite cubic
        assert np.abs(f(t) - cmd(t)).max() <= 0.15 * h * cmd.time_constants.max() * jump + 1e-12
    assert "servo_command" in plan.as_dict()
    cols = tr.csv_columns()[0]
    assert [c for c in cols if c.startswith("qcmd_") and "_slope" not in c] == \
        [f"qcmd_{j} [rad]" for j in plan.joint_names]
    assert [c for c in cols if c.startswith("qcmd_") and "_slope" in c] == \
        [f"qcmd_{j}_slope [rad/s]" for j in plan.joint_names]


@pytest.mark.xdist_group("servo-plan")  # the module's plan is solved once
def test_replay_with_another_time_constant_misses(plan):
    """The replay feeds the planned command to the servos of ``result.plant``: servos 20 % slower
    than those the plan was made for lag behind it, and the plan no longer verifies."""
    r = plan
    good = r.plant
    try:
        r.plant = good.with_servos({j.name: replace(j.servo, time_constant=0.06) for j in good.joints})
        rep = replay(r)
        assert rep.position_error > 1e-3 or rep.rotation_error > 1e-3
        assert not r.success
    finally:
        r.plant = good
        replay(r)
    assert r.success
