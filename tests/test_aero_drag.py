"""Body drag (eq. 3.1.7's D_b), the Pinocchio force path, and bad wing / drag input."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin import lie
from mavpin.aero import aero_wrenches, body_drag_wrench, frame_wrenches, wing_wrench
from mavpin.aero.coefficients import analytic_aero
from mavpin.aero.hooks import aero_wrench_on_joint
from mavpin.aero.wing import validate_wing
from mavpin.description.types import BodyDrag, Wing
from mavpin.dynamics.recursive import TreeDynamics


def drag(**kw) -> BodyDrag:
    c = dict(linear=np.array([0.1, 0.2, 0.3]), quadratic=np.array([0.01, 0.02, 0.03]),
             angular_linear=np.array([0.001, 0.002, 0.003]), angular_quadratic=np.array([1e-4, 2e-4, 3e-4]))
    c.update({k: np.asarray(v, float) for k, v in kw.items()})
    return BodyDrag("base_link", 1, np.eye(4), frame_id=0, **c)


def test_body_drag_per_axis_values():
    V = np.array([1.0, -2.0, 3.0, 4.0, -5.0, 6.0])
    F = body_drag_wrench(drag(), V)
    tau = -(np.array([0.001, 0.002, 0.003]) * V[:3] + np.array([1e-4, 2e-4, 3e-4]) * np.abs(V[:3]) * V[:3])
    f = -(np.array([0.1, 0.2, 0.3]) * V[3:] + np.array([0.01, 0.02, 0.03]) * np.abs(V[3:]) * V[3:])
    np.testing.assert_allclose(F, np.concatenate([tau, f]), rtol=1e-15)
    # the wind enters as relative velocity; the air does not rotate
    w = np.array([0.5, 0.5, -1.0])
    Vr = V.copy()
    Vr[3:] -= w
    np.testing.assert_allclose(body_drag_wrench(drag(), V, w), body_drag_wrench(drag(), Vr), rtol=1e-15)


def test_body_drag_is_dissipative_and_casadi_equal():
    rng = np.random.default_rng(0)
    x, wind = ca.SX.sym("V", 6), ca.SX.sym("w", 3)
    f = ca.Function("F", [x, wind], [body_drag_wrench(drag(), x, wind)])
    for _ in range(50):
        V, w = rng.normal(size=6) * 5, rng.normal(size=3) * 2
        F = body_drag_wrench(drag(), V, w)
        Va = V.copy()
        Va[3:] -= w
        assert F @ Va < 0  # power of the drag in the frame moving with the air
        np.testing.assert_allclose(np.array(f(V, w)).ravel(), F, rtol=1e-14, atol=1e-16)


def test_pinocchio_forces_are_local_joint_forces():
    """aero_wrenches = frame wrenches moved to the joints; the Pinocchio twist of each frame agrees
    with the closed-form hook's, and the total wrench at {b} is the same either way."""
    vehicle = mavpin.load_vehicle("quad_tilt_wing")
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(1)
    R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
    p, V = rng.normal(size=3), rng.normal(size=6) * 4
    th, thd = rng.uniform(-1, 1, tree.n), rng.normal(size=tree.n)
    q, v = tree.state_to_pin(p, R, V, th, thd)
    wind = [3.0, -1.0, 0.2]
    fext = aero_wrenches(vehicle, q, v, wind=wind)
    per_frame = frame_wrenches(vehicle, q, v, wind=wind)
    model, data = vehicle.model, vehicle.data()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    used = set()
    for wing in vehicle.wings:
        j = wing.parent_joint_id
        used.add(j)
        # the joint's force in its LOCAL frame, from the sum of its wings' frame wrenches
        tot = sum(lie.transform_wrench(per_frame[f"wing:{w.name}"], lie.inverse(w.placement))
                  for w in vehicle.wings if w.parent_joint_id == j)
        np.testing.assert_allclose(np.concatenate([fext[j].angular, fext[j].linear]), tot, atol=1e-12)
        # the same from the closed-form hook fed with Pinocchio's joint twist and pose
        Vj = np.concatenate([data.v[j].angular, data.v[j].linear])
        hook = aero_wrench_on_joint(vehicle, j, Vj, data.oMi[j].rotation, data.oMi[j].translation, wind=wind)
        np.testing.assert_allclose(hook, tot, atol=1e-12)
        assert np.abs(tot).max() > 1e-3
    # the rotor joints carry what the airflow adds to the (momentum) rotors' wrenches; nothing else
    from mavpin.aero.rotor import rotor_wrench_correction
    from mavpin.wrenches import rotor_speeds

    speeds = rotor_speeds(vehicle, v)
    for i, r in enumerate(vehicle.rotors):
        j = r.parent_joint_id
        used.add(j)
        Vr = pin.getFrameVelocity(model, data, r.frame_id, pin.LOCAL)
        w_r = data.oMf[r.frame_id].rotation.T @ np.asarray(wind)
        F = rotor_wrench_correction(r, speeds[i], np.concatenate([Vr.angular, Vr.linear]), w_r,
                                    air_density=vehicle.air_density)
        np.testing.assert_allclose(np.concatenate([fext[j].angular, fext[j].linear]),
                                   lie.transform_wrench(F, lie.inverse(r.placement)), atol=1e-12)
        assert np.abs(F).max() > 1e-5  # the 4 m/s random motion: ~1e-4 N·m, N here
    for j in set(range(model.njoints)) - used:
        assert np.all(fext[j].vector == 0)


@pytest.mark.parametrize("field, value, message", [
    ("area", -0.1, r"wing 'w' \(link 'l'\): area = -0.1 m²; it must be a finite number > 0"),
    ("chord", 0.0, r"chord = 0.0 m; it must be a finite number > 0"),
    ("span", float("nan"), r"span = nan m"),
])
def test_bad_wing_geometry(field, value, message):
    wing = Wing("w", "l", 1, np.eye(4), 0.1, 0.2, 0.5, analytic_aero(2.5), 0)
    with pytest.raises(ValueError, match=message):
        validate_wing(dataclasses.replace(wing, **{field: value}))


@pytest.mark.parametrize("params, message", [
    (dict(alpha_stall=2.0), r"alpha_stall = 2.0; it must be in \(0, π/2\) rad"),
    (dict(oswald=1.5), r"oswald = 1.5; it must be in \(0, 1\]"),
    (dict(blend_rate=-1.0), "blend_rate = -1.0"),
    (dict(CD0=-0.01), "CD0 = -0.01"),
    (dict(Cl_p=float("inf")), "Cl_p = inf must be finite"),
    (dict(CLalpha=3.0), r"unknown parameter\(s\) \['CLalpha'\]"),
])
def test_bad_analytic_parameters(params, message):
    with pytest.raises(ValueError, match=message):
        analytic_aero(3.0, **params)


def test_bad_drag_and_bad_twist():
    with pytest.raises(ValueError, match=r"body drag of link 'base_link': quadratic = \[-1.0, 0.0, 0.0\]"):
        from mavpin.aero.drag import validate_body_drag
        validate_body_drag(drag(quadratic=[-1.0, 0, 0]))
    wing = Wing("w", "l", 1, np.eye(4), 0.1, 0.2, 0.5, analytic_aero(2.5), 0)
    with pytest.raises(ValueError, match=r"wing twist V must be a 6-vector"):
        wing_wrench(wing, np.zeros(3), air_density=1.2)
    vehicle = mavpin.load_vehicle("quad_fixed_wing")
    with pytest.raises(ValueError, match=r"aero_wrenches: q has shape \(3,\)"):
        aero_wrenches(vehicle, np.zeros(3), np.zeros(vehicle.model.nv))
    with pytest.raises(ValueError, match=r"wind: .*returned an array of shape \(2,\)"):
        aero_wrenches(vehicle, vehicle.neutral(), np.zeros(vehicle.model.nv), wind=lambda p, t: p[:2])


def test_small_blend_rate_is_said_to_break_periodicity():
    with pytest.warns(UserWarning, match=r"blend_rate·\(π − alpha_stall\) = 14.2 < 36"):
        analytic_aero(3.0, blend_rate=5.0, alpha_stall=0.3)
