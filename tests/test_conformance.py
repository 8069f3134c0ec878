"""Conformance: the recursive closed form (numpy, and CasADi evaluated numerically) vs Pinocchio.

Random vehicles (``tests/random_vehicles.py``: real URDF files with mavpin elements, loaded by
``mavpin.load_vehicle``) and every bundled vehicle, on seeded random states; every equation
family of :func:`mavpin.check.check_vehicle` must be within ``1e-10`` relative (``1e-9`` absolute
near zero). Vehicles with wings or body drag use ``mavpin.aero.aero_hooks`` in the closed form
and ``mavpin.aero.aero_wrenches`` on the Pinocchio side. The hook test checks the extra-wrench interface against Pinocchio's ``fext``.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.backend import ops
from mavpin.check import check_vehicle
from mavpin.dynamics import casadi_functions as cf
from mavpin.dynamics import pinocchio_dynamics as pd
from mavpin.dynamics.recursive import TreeDynamics
from random_vehicles import vehicle_features, write_random_vehicles

N_VEHICLES, N_STATES, SEED = 50, 20, 20261214


@pytest.fixture(scope="module")
def random_paths(tmp_path_factory):
    return write_random_vehicles(tmp_path_factory.mktemp("random_vehicles"), N_VEHICLES, SEED)


def _failures(report):
    return [f"{report.vehicle}: {r.family} [{r.backend}] abs {r.max_abs:.2e} rel {r.max_rel:.2e}"
            for r in report.rows if not r.passed]


def test_random_vehicles_conform(random_paths):
    failures, states, features, worst_rel = [], 0, set(), 0.0
    for k, path in enumerate(random_paths):
        vehicle = mavpin.load_vehicle(path)
        features |= vehicle_features(vehicle)
        features |= {"prismatic"} if any(b.kind == "prismatic" for b in
                                         TreeDynamics.from_vehicle(vehicle).bodies) else set()
        report = check_vehicle(vehicle, samples=N_STATES, seed=SEED + k)
        families = {r.family for r in report.rows}
        assert {"forward: body acceleration", "hybrid: rotor motor torques",
                "inverse: body wrench residual"} <= families or not vehicle.body_rotors
        assert {r.backend for r in report.rows} == {"numpy", "casadi"}
        failures += _failures(report)
        worst_rel = max([worst_rel] + [r.max_rel for r in report.rows])
        states += report.samples
    assert states >= 1000
    # the pass rule also admits |e| <= 1e-9 near zero; here no sample needs it: every family is
    # within 1e-10 relative (normwise per sample; measured 1.1e-11)
    assert worst_rel <= 1e-10, worst_rel
    # the generator really exercises tilt and arm joints, prismatic joints, frame rotors, motors,
    # wings and body drag (closed-form aero hooks vs mavpin.aero's Pinocchio forces)
    assert {"rotor", "tilt", "arm", "joint", "frame", "motor", "prismatic", "wing",
            "body_drag", "pure_frame_link"} <= features
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("mode", ["lumped", "ignored"])
def test_random_vehicles_rotor_modes(random_paths, mode):
    failures, checked = [], 0
    for k, path in enumerate(random_paths[:10]):
        text = path.read_text()
        if mode == "ignored" and any(f'<link name="tilt{i}"></link>' in text for i in range(8)):
            # a pure-frame tilt link whose rotor body is ignored moves nothing: refused on load
            with pytest.raises(mavpin.VehicleFormatError, match="moves no mass"):
                mavpin.load_vehicle(path, rotors=mode)
            continue
        vehicle = mavpin.load_vehicle(path, rotors=mode)
        assert not vehicle.body_rotors
        failures += _failures(check_vehicle(vehicle, samples=5, seed=k))
        checked += 1
    assert checked >= 6 and not failures, "\n".join(failures)


@pytest.mark.parametrize("name", mavpin.list_vehicles())
@pytest.mark.parametrize("mode", ["bodies", "lumped"])
def test_bundled_vehicles_conform(name, mode):
    report = check_vehicle(mavpin.load_vehicle(name, rotors=mode), samples=20, seed=7)
    assert not _failures(report), "\n".join(_failures(report))


def _drag_hook(c):
    """A twist- and attitude-dependent wrench, as an aero model would produce (backend-generic)."""
    def hook(m):
        g = m.R_s.T @ np.array([0.0, 0.0, 1.0])  # world z in the body frame
        return 0.1 * (c + 1) * m.V * m.V[3] + 0.3 * ops(m.V).vec(np.zeros(3), g) * (c + 2)
    return hook


def test_wrench_hooks_match_pinocchio_fext(random_paths):
    """Hooks receive each body's twist and pose; the same wrench as Pinocchio fext agrees."""
    rng = np.random.default_rng(3)
    for path in random_paths[:6]:
        vehicle = mavpin.load_vehicle(path, drag=False)  # only the test's wrenches besides rotors
        tree = TreeDynamics.from_vehicle(vehicle)
        model, data = vehicle.model, vehicle.data()
        hooks = {j: _drag_hook(j) for j in range(1, model.njoints)}
        f_hooked = cf.forward_dynamics_function(tree, hooks=hooks)
        for _ in range(3):
            R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
            V, th, thd = rng.normal(size=6), rng.uniform(-1, 1, tree.n), rng.normal(size=tree.n)
            om, tau = rng.uniform(300, 900, tree.n_inputs), rng.normal(size=tree.n) * 0.01
            q, v = tree.state_to_pin(rng.normal(size=3), R, V, th, thd)
            pin.forwardKinematics(model, data, q, v)
            fext = pin.StdVec_Force()
            fext.append(pin.Force.Zero())
            for j in range(1, model.njoints):
                Vj = np.concatenate([data.v[j].angular, data.v[j].linear])
                mo = type("M", (), {"V": Vj, "R_s": data.oMi[j].rotation})
                F = _drag_hook(j)(mo)
                fext.append(pin.Force(np.concatenate([F[3:], F[:3]])))
            a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), om,
                                    fext_extra=fext)
            Vd, qdd = tree.forward(R, V, th, thd, tau, om, hooks)
            ref = np.concatenate([a[3:6], a[0:3], a[6:]])
            got = np.concatenate([Vd, qdd])
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
            args = [R, V, th, thd, tau] + ([om] if tree.n_inputs else [])
            out = f_hooked.call(args)
            got_ca = np.concatenate([np.array(o).ravel() for o in out])
            np.testing.assert_allclose(got_ca, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
            # the same wrenches as constant per-body inputs (fext mapping, thesis order)
            fmap = {j: np.concatenate([fext[j].angular, fext[j].linear]) for j in range(1, model.njoints)}
            Vd2, qdd2 = tree.forward(R, V, th, thd, tau, om, fext=fmap)
            np.testing.assert_allclose(np.concatenate([Vd2, qdd2]), ref, rtol=0,
                                       atol=1e-10 * np.abs(ref).max())


def test_hook_pose_and_position(random_paths):
    """``BodyMotion`` carries T_b, R_s and p_s of each body consistent with Pinocchio's kinematics."""
    vehicle = mavpin.load_vehicle(random_paths[1])
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(4)
    R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
    p, V, th, thd = rng.normal(size=3), rng.normal(size=6), rng.normal(size=tree.n), rng.normal(size=tree.n)
    q, v = tree.state_to_pin(p, R, V, th, thd)
    data = vehicle.data()
    pin.forwardKinematics(vehicle.model, data, q, v)
    seen = {}

    def record(m):
        seen[m.joint_id] = m
        return np.zeros(6)

    tree.inverse(R, V, th, thd, np.zeros(6), np.zeros(tree.n), np.full(tree.n_inputs, 500.0),
                 hooks={j: record for j in range(1, vehicle.model.njoints)}, p_sb=p)
    assert sorted(seen) == list(range(1, vehicle.model.njoints))
    for j, m in seen.items():
        oMj = data.oMi[j]
        np.testing.assert_allclose(m.R_s, oMj.rotation, atol=1e-12)
        np.testing.assert_allclose(m.p_s, oMj.translation, atol=1e-12)
        np.testing.assert_allclose(m.T_b, (data.oMi[1].inverse() * oMj).homogeneous, atol=1e-12)
        np.testing.assert_allclose(m.V, np.concatenate([data.v[j].angular, data.v[j].linear]),
                                   atol=1e-12)


def test_bad_input_shapes_are_named():
    tree = TreeDynamics.from_vehicle(mavpin.load_vehicle("phantom2", rotors="lumped"))
    ok = dict(R_sb=np.eye(3), V_b=np.zeros(6), theta=np.zeros(0), theta_dot=np.zeros(0),
              tau=np.zeros(0), omega_inputs=np.full(4, 500.0))
    Vd, _ = tree.forward(**ok)
    assert Vd[5] < 0  # falls, rotors too slow to hover at 500 rad/s
    for name, bad in (("theta", np.zeros(3)), ("omega_inputs", None), ("R_sb", np.eye(4)),
                      ("V_b", np.zeros((6, 1)))):
        with pytest.raises(ValueError, match=f"{name} has shape .* expected"):
            tree.forward(**{**ok, name: bad})
    with pytest.raises(ValueError, match="free flyer|FreeFlyer"):
        TreeDynamics.from_model(pin.buildModelFromXML(
            '<robot name="r"><link name="a"/></robot>'))


def test_hybrid_agrees_with_the_wingless_closed_form_eq_3_1_12():
    """Two closed forms: the recursion vs the explicit X_i, Y_i, Z_i form of eq. 3.1.12
    (:mod:`mavpin.dynamics.closed_form`, rotor angles/speeds/torques about ``r_i``, rotor order)."""
    from mavpin.dynamics import closed_form as cfm

    rng = np.random.default_rng(17)
    compared = 0
    for name in mavpin.list_vehicles():
        vehicle = mavpin.load_vehicle(name, drag=False)
        if vehicle.input_rotors or any(j.role != "rotor" for j in vehicle.joints) or any(
                vehicle.model.parents[r.joint_id] != 1 for r in vehicle.rotors):
            continue  # rotors on tilt or arm links: outside the wingless form of §3.1
        params = cfm.WinglessParams.from_vehicle(vehicle)
        tree = TreeDynamics.from_vehicle(vehicle)
        idx = [r.joint_id - 2 for r in vehicle.rotors]
        sign = np.array([r.direction for r in vehicle.rotors], dtype=float)
        for _ in range(5):
            R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
            V, th, qdd = rng.normal(size=6), rng.uniform(-3, 3, tree.n), rng.normal(size=tree.n) * 50
            thd = np.array([r.direction * rng.uniform(300, 1000) for r in vehicle.rotors])
            Vd, tau = tree.hybrid(R, V, th, thd, qdd)
            Vd2, tau2 = cfm.wingless_hybrid_dynamics(params, R, V, sign * th[idx], sign * thd[idx], sign * qdd[idx])
            np.testing.assert_allclose(Vd, np.asarray(Vd2).ravel(), rtol=0, atol=1e-10 * np.abs(Vd).max())
            np.testing.assert_allclose(sign * tau[idx], np.asarray(tau2).ravel(), rtol=0,
                                       atol=1e-10 * max(1.0, np.abs(tau).max()))
        compared += 1
    assert compared >= 5  # phantom2, quad_x, hexarotor, octorotor, iris, quad_fixed_wing


def test_random_vehicles_have_the_promised_properties(random_paths):
    """Valid, non-axisymmetric inertias; rotor axes off the body origin; 1–8 rotors."""
    from mavpin.wrenches import rotor_poses_in_body

    counts, offsets = set(), []
    for path in random_paths:
        vehicle = mavpin.load_vehicle(path)
        counts.add(vehicle.n_rotors)
        for j in range(1, vehicle.model.njoints):
            I = vehicle.model.inertias[j]
            if I.mass == 0.0:  # a pure frame (massless tilt link)
                assert np.all(I.inertia == 0.0)
                continue
            ev = np.linalg.eigvalsh(I.inertia)
            assert ev.min() > 0 and ev[0] + ev[1] >= ev[2] * (1 - 1e-12), (path.name, j)
        for r in vehicle.body_rotors:
            ev = np.linalg.eigvalsh(vehicle.model.inertias[r.joint_id].inertia)
            assert np.diff(ev).min() > 1e-6 * ev.max()  # Ixx ≠ Iyy in every frame: no symmetry axis
        for T, r in zip(rotor_poses_in_body(vehicle), vehicle.rotors):
            a = T.rotation @ r.axis
            offsets.append(np.linalg.norm(np.cross(T.translation, a)))  # distance of the axis line
    assert min(counts) == 1 and max(counts) == 8
    assert min(offsets) > 1e-3  # q_i ≠ 0: no rotor axis passes through the body origin
