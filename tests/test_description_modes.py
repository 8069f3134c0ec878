"""Rotor modes (thesis Table 3.1) on every bundled vehicle and on seeded random vehicles.

Locking rotor joints at angle 0 must leave exactly the sub-matrix of the full mass matrix on the
remaining joints (at any configuration of those joints), keep the mass ("lumped") or remove the
rotor bodies' mass ("ignored"), and must not move any rotor, wing or drag frame. The loaded
kinematics and the total spatial inertia must agree with yourdfpy's independent reading of each
URDF.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.description.crosscheck import inertia_mismatch, kinematics_mismatch, pin_configuration
from random_vehicles import write_random_vehicles


@pytest.fixture(scope="module")
def random_paths(tmp_path_factory):
    return write_random_vehicles(tmp_path_factory.mktemp("random_vehicles"), 8, seed=11)


def _random_angles(vehicle, rng):
    out = {}
    for j in vehicle.joints:
        lo, hi = max(j.lower, -np.pi), min(j.upper, np.pi)
        out[j.name] = rng.uniform(lo, hi)
    return out


def _rotor_link_masses(vehicle) -> float:
    """Total mass of the rotor bodies (rotor link and its fixed children), from the model."""
    return sum(vehicle.model.inertias[r.joint_id].mass for r in vehicle.body_rotors)


def check_modes(source, rng) -> None:
    full = mavpin.load_vehicle(source, rotors="bodies")
    lumped = mavpin.load_vehicle(source, rotors="lumped")
    ignored = mavpin.load_vehicle(source, rotors="ignored")
    n_body = len(full.body_rotors)
    assert lumped.model.nv == ignored.model.nv == full.model.nv - n_body
    assert lumped.mass == pytest.approx(full.mass, rel=1e-13)
    assert ignored.mass == pytest.approx(full.mass - _rotor_link_masses(full), rel=1e-13)
    angles = {k: a for k, a in _random_angles(full, rng).items() if full.joint(k).role != "rotor"}
    q_full = pin_configuration(full, angles)
    M_full = pin.crba(full.model, full.data(), q_full)
    M_full = np.triu(M_full) + np.triu(M_full, 1).T
    kept = list(range(6)) + [i for j in lumped.joints for i in range(
        full.joint(j.name).idx_v, full.joint(j.name).idx_v + lumped.model.joints[j.joint_id].nv)]
    for reduced in (lumped, ignored):
        q = pin_configuration(reduced, angles)
        M = pin.crba(reduced.model, reduced.data(), q)
        M = np.triu(M) + np.triu(M, 1).T
        if reduced is lumped:
            np.testing.assert_allclose(M, M_full[np.ix_(kept, kept)], rtol=0, atol=1e-12 * np.abs(M_full).max())
        poses = {}
        for veh, qq in ((full, q_full), (reduced, q)):
            data = veh.data()
            pin.framesForwardKinematics(veh.model, data, qq)
            poses[veh.rotor_mode] = np.array([data.oMf[x.frame_id].homogeneous for x in (*veh.rotors, *veh.wings, *veh.body_drag)])
            for x in (*veh.rotors, *veh.wings, *veh.body_drag):  # placement = pose in the parent joint
                np.testing.assert_allclose(data.oMf[x.frame_id].homogeneous,
                                           data.oMi[x.parent_joint_id].homogeneous @ x.placement, atol=1e-13)
        np.testing.assert_allclose(poses[reduced.rotor_mode], poses["bodies"], atol=1e-13)
    all_angles = _random_angles(full, rng)
    assert kinematics_mismatch(full, all_angles) <= 1e-12
    assert kinematics_mismatch(lumped, angles) <= 1e-12
    for veh in (full, lumped, ignored):  # total spatial inertia vs yourdfpy's link inertials
        assert inertia_mismatch(veh) <= 1e-12


@pytest.mark.parametrize("name", mavpin.list_vehicles())
def test_rotor_modes_of_bundled_vehicle(name):
    check_modes(name, np.random.default_rng(3))


def test_rotor_modes_of_random_vehicles(random_paths):
    rng = np.random.default_rng(5)
    for path in random_paths:
        check_modes(path, rng)
