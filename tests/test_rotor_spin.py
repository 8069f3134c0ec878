"""Lumped rotors that keep their spin (``TreeDynamics.from_vehicle(..., rotor_spin_inertias)``,
``Plant.with_rotor_spin``): for rotors symmetric about their axes, the lumped model with the spin
torques ``−(h θ̈ + θ̇ ω × h)`` on each carrier equals Pinocchio's multibody model with rotor bodies."""
import casadi as ca
import numpy as np
import pytest

import mavpin
from mavpin.check import random_states
from mavpin.description.parameters import rotor_spin_inertias
from mavpin.dynamics import pinocchio_dynamics as pd
from mavpin.dynamics.recursive import TreeDynamics
from mavpin.spatial import motion_from_pin


def _pairs(name, n_states, seed):
    """Random states of ``name`` with rotor bodies, Pinocchio's accelerations there, and what the
    lumped tree needs: the non-rotor joints, the rotor speeds and accelerations (``direction`` ·
    joint velocity and acceleration)."""
    full = mavpin.load_vehicle(name, rotors="bodies", drag=False)
    lumped = mavpin.load_vehicle(name, rotors="lumped", drag=False)
    s = random_states(full, TreeDynamics.from_vehicle(full), n_states, np.random.default_rng(seed))
    names = [j.name for j in full.joints]
    keep = [names.index(j.name) for j in lumped.joints]
    rot = [names.index(r.joint_name) for r in full.rotors]
    sign = np.array([r.direction for r in full.rotors], dtype=float)
    out = []
    for i in range(n_states):
        tau = s["tau"][i]
        a = pd.forward_dynamics(full, s["q"][i], s["v"][i], np.concatenate([np.zeros(6), tau]), s["omega_in"][i])
        th, thd, qdd = s["theta"][i], s["theta_dot"][i], a[6:]
        out.append(dict(R=s["R_sb"][i], V=s["V_b"][i], theta=th[keep], theta_dot=thd[keep], qdd=qdd[keep],
                        tau=tau[keep], speeds=sign * thd[rot], wdd=sign * qdd[rot], Vd=motion_from_pin(a[0:6])))
    return full, lumped, out


@pytest.mark.parametrize("name", ["tiltrotor", "phantom2", "quad_tilt_wing"])
def test_lumped_rotors_with_spin_equal_rotor_bodies(name):
    """Hybrid and forward dynamics of the lumped tree with spin against Pinocchio's ABA with rotor
    bodies (random states: attitudes, twists, tilt angles and rates, rotor speeds and torques),
    to 1e-12 relative; without the spin they differ by percents."""
    full, lumped, states = _pairs(name, 6, sum(map(ord, name)))
    spin = TreeDynamics.from_vehicle(lumped, rotor_spin_inertias(full))
    plain = TreeDynamics.from_vehicle(lumped)
    worst, plain_worst = 0.0, 0.0
    for x in states:
        scale = 1.0 + np.abs(x["Vd"]).max()
        args = (x["R"], x["V"], x["theta"], x["theta_dot"])
        Vd, tau = spin.hybrid(*args, x["qdd"], x["speeds"], rotor_accelerations=x["wdd"])
        Vd_f, qdd = spin.forward(*args, x["tau"], x["speeds"], rotor_accelerations=x["wdd"])
        worst = max(worst, np.abs(Vd - x["Vd"]).max() / scale, np.abs(Vd_f - x["Vd"]).max() / scale,
                    np.abs(tau - x["tau"]).max(initial=0.0) / (1.0 + np.abs(x["tau"]).max(initial=0.0)),
                    np.abs(qdd - x["qdd"]).max(initial=0.0) / (1.0 + np.abs(x["qdd"]).max(initial=0.0)))
        plain_worst = max(plain_worst, np.abs(plain.hybrid(*args, x["qdd"], x["speeds"])[0] - x["Vd"]).max() / scale)
    assert worst < 1e-12
    assert plain_worst > 1e-3


def test_spin_torques_on_casadi_equal_numpy():
    full, lumped, states = _pairs("tiltrotor", 1, 7)
    tree = TreeDynamics.from_vehicle(lumped, rotor_spin_inertias(full))
    x = states[0]
    m, n = len(x["theta"]), len(x["speeds"])
    R, V = ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6)
    th, thd, qdd, w, wdd = (ca.SX.sym(k, d) for k, d in (("th", m), ("thd", m), ("qdd", m), ("w", n), ("wdd", n)))
    Vd, tau = tree.hybrid(R, V, th, thd, qdd, w, rotor_accelerations=wdd)
    f = ca.Function("f", [R, V, th, thd, qdd, w, wdd], [Vd, tau])
    out = f(x["R"], x["V"], x["theta"], x["theta_dot"], x["qdd"], x["speeds"], x["wdd"])
    ref = tree.hybrid(x["R"], x["V"], x["theta"], x["theta_dot"], x["qdd"], x["speeds"], rotor_accelerations=x["wdd"])
    for a, b in zip(out, ref):
        np.testing.assert_allclose(np.array(a).ravel(), b, rtol=1e-12, atol=1e-12)


def test_spin_inertias_errors_name_what_is_wrong():
    lumped = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    with pytest.raises(ValueError, match="no rotor bodies.*rotors='bodies'"):
        rotor_spin_inertias(lumped)
    with pytest.raises(ValueError, match="rotor_spin_inertias names \\['nope'\\]"):
        TreeDynamics.from_vehicle(lumped, {"nope": 1e-5})
    tree = TreeDynamics.from_vehicle(lumped, {"rotor1": 1e-5})
    with pytest.raises(ValueError, match="rotor_accelerations has shape"):
        tree.hybrid(np.eye(3), np.zeros(6), np.zeros(4), np.zeros(4), np.zeros(4), np.ones(4),
                    rotor_accelerations=np.zeros(3))


def test_rigid_plant_fast_path_with_spin_equals_rotor_bodies():
    """The rigid plant's ``body_acceleration`` with the spin torques (numpy and CasADi) against
    Pinocchio's ABA of phantom2 with rotor bodies."""
    from optimal_control.plant import Plant

    full, lumped, states = _pairs("phantom2", 4, 11)
    plant = Plant.from_vehicle(lumped).with_rotor_spin(rotor_spin_inertias(full))
    assert plant.rigid and plant.spinning_rotors
    R, V, w, wdd = ca.SX.sym("R", 3, 3), ca.SX.sym("V", 6), ca.SX.sym("w", 4), ca.SX.sym("wdd", 4)
    f = ca.Function("f", [R, V, w, wdd], [plant.body_acceleration(R, V, w * w, speeds=w, rotor_accelerations=wdd)])
    for x in states:
        Vd = plant.body_acceleration(x["R"], x["V"], x["speeds"] ** 2, speeds=x["speeds"],
                                     rotor_accelerations=x["wdd"])
        scale = 1.0 + np.abs(x["Vd"]).max()
        assert np.abs(Vd - x["Vd"]).max() < 1e-12 * scale
        assert np.abs(np.array(f(x["R"], x["V"], x["speeds"], x["wdd"])).ravel() - x["Vd"]).max() < 1e-12 * scale
    with pytest.raises(ValueError, match="needs the rotor speeds"):
        plant.body_acceleration(np.eye(3), np.zeros(6), np.ones(4))


def test_asymmetric_rotors_are_refused_strictly_and_given_their_axial_moment_otherwise():
    """iris's two-blade propellers (imported from PX4's SDF) are not symmetric about their axes:
    the strict call says so; ``strict=False`` (the MPC's) gives their axial moments."""
    iris = mavpin.load_vehicle("iris")
    with pytest.raises(ValueError, match="rotor_0.*not symmetric about its axis"):
        rotor_spin_inertias(iris)
    J = rotor_spin_inertias(iris, strict=False)
    assert sorted(J) == sorted(r.name for r in iris.rotors)
    assert all(np.isclose(j, 2.74004e-4, rtol=1e-9, atol=0) for j in J.values())  # izz of its SDF
