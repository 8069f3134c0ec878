"""Loading vehicles: rotor modes, placements of rotor/wing frames, FK cross-check, sidecars."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.description import registry
from mavpin.description.crosscheck import kinematics_mismatch, pin_configuration
from mavpin.description.urdf_tree import origin_matrix
from test_description_helpers import BASE_MASS, ROTOR_MASS, ROTOR_XYZ, quad_urdf, tilt_urdf, write

MODES = ("bodies", "lumped", "ignored")
IRIS_ROTORS = "\n".join(
    f"""[[rotor]]
name = "r{i}"
joint = "iris__rotor_{i}_joint"
spin = 1
direction = {1 if i < 2 else -1}
k_thrust = 5.84e-6
k_drag = 3.5e-7
speed_max = 1100.0
""" for i in range(4))
IRIS_MASS = 1.5 + 0.015 + 4 * 0.005


@pytest.fixture
def quad(tmp_path):
    return write(tmp_path, quad_urdf(), "quad.urdf")


@pytest.fixture
def tilt(tmp_path):
    return write(tmp_path, tilt_urdf(), "tilt.urdf")


def _fk(vehicle, q):
    data = vehicle.data()
    pin.framesForwardKinematics(vehicle.model, data, q)
    return data


def test_quad_bodies_mode_has_rotor_joints(quad):
    v = mavpin.load_vehicle(quad)
    assert isinstance(v, mavpin.Vehicle)
    assert (v.model.nq, v.model.nv) == (7 + 4 * 2, 6 + 4)
    assert v.mass == pytest.approx(BASE_MASS + 4 * ROTOR_MASS, abs=1e-15)
    assert [r.name for r in v.rotors] == ["rotor0", "rotor1", "rotor2", "rotor3"]
    assert v.body_rotors == v.rotors and v.input_rotors == ()
    for i, r in enumerate(v.rotors):
        assert r.kind == "joint" and r.joint_id == v.model.getJointId(f"rotor{i}_joint")
        assert r.parent_joint_id == r.joint_id
        np.testing.assert_array_equal(r.placement, np.eye(4))
        np.testing.assert_array_equal(r.axis, [0, 0, 1 if i % 2 == 0 else -1])
        assert r.direction == (1 if i % 2 == 0 else -1) and r.spin == 1
        np.testing.assert_array_equal(r.k_thrust, [3.8e-6] * 3)
        assert (r.speed_min, r.speed_max) == (0.0, 1000.0)
        assert r.motor == mavpin.description.types.Motor(0.2, 0.01)
        assert v.model.frames[r.frame_id].name == f"rotor:{r.name}"
        assert v.model.frames[r.frame_id].type == pin.FrameType.OP_FRAME
    assert v.air_density == 1.2
    np.testing.assert_array_equal(v.gravity_world, [0, 0, -9.8])
    np.testing.assert_array_equal(v.model.gravity.linear, [0, 0, -9.8])
    (d,) = v.body_drag
    np.testing.assert_array_equal(d.linear, [0.1, 0.1, 0.2])
    np.testing.assert_array_equal(d.quadratic, [0.01] * 3)
    np.testing.assert_array_equal(d.angular_linear, [0, 0, 0])
    assert d.parent_joint_id == 1 and v.model.frames[d.frame_id].name == "base_link"


@pytest.mark.parametrize("mode, nv, mass", [("bodies", 10, 1.04), ("lumped", 6, 1.04), ("ignored", 6, 1.0)])
def test_rotor_modes_change_mass_and_nv(quad, mode, nv, mass):
    v = mavpin.load_vehicle(quad, rotors=mode)
    assert v.rotor_mode == mode and v.model.nv == nv
    assert v.mass == pytest.approx(mass, abs=1e-14)
    assert all(r.joint_id is None and r.kind == "joint" for r in v.rotors) == (mode != "bodies")
    if mode != "bodies":
        assert v.input_rotors == v.rotors and v.joints == ()


def test_lumped_inertia_is_the_locked_composite_inertia(quad):
    """Locking rotors at 0 (thesis Table 3.1) leaves the base block of the full mass matrix."""
    full = mavpin.load_vehicle(quad)
    lumped = mavpin.load_vehicle(quad, rotors="lumped")
    ignored = mavpin.load_vehicle(quad, rotors="ignored")
    M_full = pin.crba(full.model, full.data(), full.neutral())
    M_lumped = pin.crba(lumped.model, lumped.data(), lumped.neutral())
    M_ignored = pin.crba(ignored.model, ignored.data(), ignored.neutral())
    np.testing.assert_allclose(M_lumped, M_full[:6, :6], rtol=0, atol=1e-14)
    base = pin.Inertia(BASE_MASS, np.zeros(3), np.diag([0.01, 0.01, 0.018]))
    np.testing.assert_allclose(M_ignored, base.matrix(), rtol=0, atol=1e-15)
    # the rotor mass sits at the rotor positions: lumped COM height = mean rotor z · m_r / m
    com = pin.centerOfMass(lumped.model, lumped.data(), lumped.neutral())
    np.testing.assert_allclose(com, [0, 0, 4 * ROTOR_MASS * 0.02 / 1.04], atol=1e-15)


@pytest.mark.parametrize("mode", MODES)
def test_rotor_frames_are_at_the_rotor_joints(quad, mode):
    v = mavpin.load_vehicle(quad, rotors=mode)
    data = _fk(v, v.neutral())
    for r, xyz in zip(v.rotors, ROTOR_XYZ):
        np.testing.assert_allclose(data.oMf[r.frame_id].translation, xyz, atol=1e-15)
        np.testing.assert_allclose(data.oMf[r.frame_id].homogeneous,
                                   data.oMi[r.parent_joint_id].homogeneous @ r.placement, atol=1e-15)


def test_tilt_vehicle_placements_in_every_mode(tilt):
    T_base_arm = origin_matrix((0.3, 0, 0), (0, 0, 0.5))
    T_arm_prop = origin_matrix((0, 0, 0.1), (0.1, 0, 0))
    T_base_wing = origin_matrix((0, 0.1, 0.05), (0, 0.05, 0))
    T_wing_aero = origin_matrix((0.02, 0.1, 0), (0, 0, 0.1))
    poses = {}
    for mode in MODES:
        v = mavpin.load_vehicle(tilt, rotors=mode)
        tilted, fixed = v.rotors
        assert fixed.kind == "frame" and fixed.joint_id is None and fixed.parent_joint_id == 1
        np.testing.assert_allclose(fixed.placement, origin_matrix((-0.3, 0, 0.02), (0, 0.2, 0)), atol=1e-15)
        np.testing.assert_allclose(fixed.axis, [0, 0, 1], atol=1e-15)
        np.testing.assert_allclose(tilted.axis, [0, 0, -1], atol=1e-15)  # direction −1, axis 0 0 2
        assert tilted.parent_joint_id == (v.model.getJointId("prop_joint") if mode == "bodies"
                                          else v.model.getJointId("tilt_joint"))
        (wing,) = v.wings
        assert wing.parent_joint_id == 1 and v.model.frames[wing.frame_id].name == "wing:left"
        np.testing.assert_allclose(wing.placement, T_base_wing @ T_wing_aero, atol=1e-15)
        q = pin_configuration(v, {"tilt_joint": 0.7, "arm2_joint": 0.05})
        data = _fk(v, q)
        T_tilt = origin_matrix((0, 0, 0), (0, 0.7, 0))  # rotation about the tilt axis y
        np.testing.assert_allclose(data.oMf[tilted.frame_id].homogeneous,
                                   T_base_arm @ T_tilt @ T_arm_prop, atol=1e-14)
        poses[mode] = [data.oMf[f].homogeneous.copy() for f in (tilted.frame_id, fixed.frame_id, wing.frame_id)]
    for mode in ("lumped", "ignored"):
        np.testing.assert_allclose(poses[mode], poses["bodies"], atol=1e-15)


def test_joint_infos_roles_motors_limits(tilt):
    v = mavpin.load_vehicle(tilt)
    assert set(v.joint_names) == {"tilt_joint", "prop_joint", "arm2_joint"}
    tilt_j, prop, arm = v.joint("tilt_joint"), v.joint("prop_joint"), v.joint("arm2_joint")
    assert (tilt_j.role, prop.role, arm.role) == ("tilt", "rotor", "arm")
    assert tilt_j.motor == mavpin.description.types.Motor(2.0, 0.05, 12.0, None)
    assert prop.motor is None and arm.motor is None
    assert (tilt_j.lower, tilt_j.upper, tilt_j.effort) == (-1.5, 1.5, 2.0)
    assert (arm.lower, arm.upper, arm.effort) == (0.0, 0.1, math.inf)  # effort="0": no limit
    assert (tilt_j.velocity, arm.velocity, prop.velocity) == (3.0, 1.0, math.inf)
    assert (prop.lower, prop.upper, prop.nq) == (-math.inf, math.inf, 2)
    for j in v.joints:
        pj = v.model.joints[j.joint_id]
        assert (j.idx_q, j.nq, j.idx_v) == (pj.idx_q, pj.nq, pj.idx_v) and v.model.names[j.joint_id] == j.name
        assert v.idx_q(j.name) == slice(pj.idx_q, pj.idx_q + pj.nq)
        assert v.idx_v(j.name) == slice(pj.idx_v, pj.idx_v + pj.nv)
    assert [j.joint_id for j in v.joints] == list(range(2, v.model.njoints))
    assert mavpin.load_vehicle(tilt, rotors="lumped").joint_names == ("arm2_joint", "tilt_joint")


def test_wing_analytic_defaults(tilt, tmp_path):
    (wing,) = mavpin.load_vehicle(tilt).wings
    assert (wing.area, wing.chord, wing.span) == (0.12, 0.2, 0.6)
    assert wing.aspect_ratio == pytest.approx(3.0)
    p = wing.aero
    assert (p.get("CL0"), p.get("CD0"), p.get("oswald"), p.get("alpha_stall")) == (0.1, 0.03, 0.8, 0.35)
    assert p.get("CL_alpha") == pytest.approx(2 * math.pi * 3 / (2 + math.sqrt(13)))
    text = tilt_urdf().replace(' span="0.6"', "")
    (wing,) = mavpin.load_vehicle(write(tmp_path, text, "nospan.urdf")).wings
    assert wing.span == pytest.approx(math.sqrt(6 * 0.12)) and wing.aspect_ratio == pytest.approx(6.0)


def test_wing_coefficient_tables(tmp_path):
    rows = ["alpha,CL,CD,CY,Cl,Cm,Cn"] + [f"{a},{2 * a},{0.02 + a * a},0,0,{-0.1 * a},0" for a in (-0.2, 0, 0.2, 0.4)]
    (tmp_path / "c1.csv").write_text("# lift curve\n" + "\n".join(rows) + "\n")
    grid = ["beta,alpha,CL,CD,CY,Cl,Cm,Cn"] + [f"{b},{a},{a + b},0.1,{b},0,0,0" for a in (0, 0.1, 0.2) for b in (0.1, -0.1)]
    (tmp_path / "c2.csv").write_text("\n".join(grid) + "\n")
    for fname, outside in (("c1.csv", "clamp"), ("c2.csv", "extrapolate")):
        text = tilt_urdf().replace('<mavpin:analytic CL0="0.1" CD0="0.03" oswald="0.8"/>',
                                   f'<mavpin:table file="{fname}" outside="{outside}"/>')
        (wing,) = mavpin.load_vehicle(write(tmp_path, text)).wings
        t = wing.aero
        assert t.outside == outside
        if fname == "c1.csv":
            np.testing.assert_array_equal(t.alpha, [-0.2, 0, 0.2, 0.4])
            assert t.beta is None and t.coefficients.shape == (4, 6)
            np.testing.assert_allclose(t.coefficients[:, 0], 2 * t.alpha)
            np.testing.assert_allclose(t.coefficients[:, 4], -0.1 * t.alpha)
        else:
            np.testing.assert_array_equal(t.beta, [-0.1, 0.1])
            assert t.coefficients.shape == (3, 2, 6)
            np.testing.assert_allclose(t.coefficients[:, :, 0], t.alpha[:, None] + t.beta[None, :])
            np.testing.assert_allclose(t.coefficients[:, :, 2], np.broadcast_to(t.beta, (3, 2)))


@pytest.mark.parametrize("mode", MODES)
def test_forward_kinematics_matches_yourdfpy(tilt, quad, mode):
    for path in (tilt, quad):
        v = mavpin.load_vehicle(path, rotors=mode)
        assert kinematics_mismatch(v) <= 1e-12
    rng = np.random.default_rng(7)
    v = mavpin.load_vehicle(tilt, rotors=mode)
    angles = {"tilt_joint": rng.uniform(-1.5, 1.5), "arm2_joint": rng.uniform(0, 0.1)}
    if mode == "bodies":
        angles["prop_joint"] = rng.uniform(-np.pi, np.pi)
    assert kinematics_mismatch(v, angles) <= 1e-12


def test_vehicle_is_frozen_and_arrays_read_only(quad):
    v = mavpin.load_vehicle(quad)
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.rotors[0].spin = -1
    for arr in (v.rotors[0].axis, v.rotors[0].placement, v.rotors[0].k_drag, v.gravity_world,
                v.body_drag[0].linear, v.body_drag[0].placement):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    assert isinstance(v.rotors, tuple) and isinstance(v.joints, tuple)


def test_thrust_wrench_coefficient(quad):
    r = mavpin.load_vehicle(quad).rotors[1]  # direction −1: axis (0, 0, −1)
    np.testing.assert_allclose(r.thrust_wrench_coefficient(), [0, 0, 2.2e-8, 0, 0, -3.8e-6])


def test_drag_flag_is_recorded(quad):
    assert mavpin.load_vehicle(quad).drag is True
    v = mavpin.load_vehicle(quad, drag=False)
    assert v.drag is False and len(v.body_drag) == 1


def test_sidecar_erd_iris_revolute_rotor_joints(tmp_path):
    toml = tmp_path / "myiris.toml"
    toml.write_text(f'urdf = "erd:iris_description/robots/iris.urdf"\n\n[vehicle]\ngravity = 9.80665\n\n'
                    f"{IRIS_ROTORS}\n[[motor]]\nrotor = \"r0\"\nresistance = 0.1\ntorque_constant = 0.0077\n\n"
                    '[[body_drag]]\nlink = "iris__base_link"\nlinear = [0.1, 0.1, 0.2]\n')
    v = mavpin.load_vehicle(toml)
    assert v.name == "myiris" and v.source == toml and v.urdf_path.name == "iris.urdf"
    assert (v.model.nq, v.model.nv) == (7 + 4, 6 + 4)  # revolute rotor joints: one q each
    assert v.mass == pytest.approx(IRIS_MASS, abs=1e-14)
    assert [r.joint_name for r in v.rotors] == [f"iris__rotor_{i}_joint" for i in range(4)]
    assert [r.axis[2] for r in v.rotors] == [1, 1, -1, -1]
    assert v.rotors[0].motor.torque_constant == 0.0077 and v.rotors[1].motor is None
    assert v.joint("iris__rotor_0_joint").role == "rotor"
    assert v.joint("iris__rotor_0_joint").effort == math.inf  # effort="0.0" in the ERD file
    np.testing.assert_allclose(v.gravity_world, [0, 0, -9.80665])
    assert v.body_drag[0].linear.tolist() == [0.1, 0.1, 0.2]
    assert kinematics_mismatch(v) <= 1e-12
    lumped = mavpin.load_vehicle(toml, rotors="lumped")
    ignored = mavpin.load_vehicle(toml, rotors="ignored")
    assert lumped.model.nv == ignored.model.nv == 6
    assert lumped.mass == pytest.approx(IRIS_MASS, abs=1e-14)
    assert ignored.mass == pytest.approx(IRIS_MASS - 4 * 0.005, abs=1e-14)
    data = _fk(lumped, lumped.neutral())
    np.testing.assert_allclose(data.oMf[lumped.rotors[0].frame_id].translation, [0.13, -0.22, 0.023], atol=1e-15)


def test_sidecar_keyword_and_relative_urdf(tmp_path):
    erd = registry.example_robot_data_dir()
    iris = erd / "iris_description" / "robots" / "iris.urdf"
    (tmp_path / "plain.urdf").write_text(iris.read_text())
    (tmp_path / "rel.toml").write_text(f'urdf = "plain.urdf"\nname = "iris_copy"\n{IRIS_ROTORS}')
    v = mavpin.load_vehicle(tmp_path / "rel.toml", rotors="lumped")
    assert v.name == "iris_copy" and v.urdf_path == tmp_path / "plain.urdf" and v.n_rotors == 4
    (tmp_path / "bare.toml").write_text(IRIS_ROTORS)
    v2 = mavpin.load_vehicle(iris, sidecar=tmp_path / "bare.toml")
    assert v2.n_rotors == 4 and v2.name == "iris" and v2.urdf_path == iris


def test_erd_prefix_loads_a_plain_urdf():
    v = mavpin.load_vehicle("erd:iris_description/robots/iris.urdf")
    assert v.name == "iris" and v.n_rotors == 0 and v.model.nv == 10
    assert v.mass == pytest.approx(IRIS_MASS, abs=1e-14)


def test_registry_bundled_names(tmp_path, monkeypatch):
    (tmp_path / "quadA.urdf").write_text(quad_urdf())
    (tmp_path / "tiltB.urdf").write_text(tilt_urdf())
    (tmp_path / "iris.urdf").write_text(quad_urdf())  # shadowed by the sidecar of the same stem
    (tmp_path / "iris.toml").write_text(f'urdf = "erd:iris_description/robots/iris.urdf"\n{IRIS_ROTORS}')
    (tmp_path / "README.md").write_text("not a vehicle")
    monkeypatch.setattr(registry, "bundled_dir", lambda: tmp_path)
    assert mavpin.list_vehicles() == ["iris", "quadA", "tiltB"]
    assert mavpin.load_vehicle("quadA").n_rotors == 4
    v = mavpin.load_vehicle("iris")
    assert v.source == tmp_path / "iris.toml" and v.name == "iris" and v.model.nv == 10
    with pytest.raises(mavpin.VehicleFormatError, match=r'"quadC" is neither a bundled vehicle.*iris, quadA, tiltB'):
        mavpin.load_vehicle("quadC")


def test_bundled_dir_is_the_urdf_folder():
    d = registry.bundled_dir()
    assert d is not None and d.name in ("urdf", "mavpin_vehicles") and (d / "__init__.py").is_file()
    assert mavpin.list_vehicles() == sorted({p.stem for p in d.iterdir() if p.suffix in (".urdf", ".toml")})


def test_invalid_rotor_mode_is_a_value_error(quad):
    with pytest.raises(ValueError, match="rotors='lumpy' must be one of 'bodies', 'lumped', 'ignored'"):
        mavpin.load_vehicle(quad, rotors="lumpy")


def _doc_block(lang: str, after: str) -> str:
    text = (Path(__file__).resolve().parents[1] / "docs" / "vehicle-format.md").read_text()
    tail = text[text.index(after):]
    start = tail.index(f"```{lang}\n") + len(lang) + 4
    return tail[start:tail.index("```", start)]


def test_documented_complete_example_loads(tmp_path):
    path = write(tmp_path, _doc_block("xml", "## Complete example"), "example.urdf")
    v = mavpin.load_vehicle(path)
    assert [r.name for r in v.rotors] == ["rotor1", "rotor2", "rotor3"]
    assert [r.kind for r in v.rotors] == ["joint", "frame", "joint"]
    assert v.rotor("rotor3").axis.tolist() == [0, 0, -1] and v.rotor("rotor1").motor.voltage_max == 12.6
    assert {j.name: j.role for j in v.joints} == {"rotor1_joint": "rotor", "tilt1_joint": "tilt", "rotor3_joint": "rotor"}
    assert v.joint("tilt1_joint").motor.torque_constant == 0.05
    assert v.wing("left").aero.get("CL_alpha") == 4.8 and v.wing("left").aspect_ratio == pytest.approx(3.0)
    np.testing.assert_allclose(v.wing("left").placement[:3, 3], [0, 0.2, 0], atol=1e-15)  # COM of the wing
    assert v.mass == pytest.approx(1.2 + 0.01 + 0.05 + 0.01 + 0.08)
    assert kinematics_mismatch(v, {"tilt1_joint": 0.3, "rotor1_joint": 1.0}) <= 1e-12


def test_documented_sidecar_example_loads(tmp_path):
    path = tmp_path / "iris.toml"
    path.write_text(_doc_block("toml", "## Sidecar TOML"))
    v = mavpin.load_vehicle(path)
    assert v.name == "iris" and [r.name for r in v.rotors] == ["rotor_0", "rotor_1"]
    np.testing.assert_array_equal(v.rotor("rotor_1").k_thrust, [0, 0, 5.84e-6])
    assert v.wing("imu_fin").span == pytest.approx(math.sqrt(0.06))
    assert v.rotor("rotor_0").motor.resistance == 0.1 and v.body_drag[0].link_name == "iris__base_link"


def test_analytic_defaults_agree_with_the_aero_layer(tilt):
    """One set of defaults (docs/vehicle-format.md): the loader's and mavpin.aero's agree."""
    from mavpin.aero.coefficients import ANALYTIC_DEFAULTS, validate_analytic
    from mavpin.description.extension import ANALYTIC_PARAMS

    assert {k: d for k, (d, _) in ANALYTIC_PARAMS.items() if k != "CL_alpha"} == ANALYTIC_DEFAULTS
    validate_analytic(mavpin.load_vehicle(tilt).wing("left").aero)


def test_utf8_bom_and_comments_are_accepted(tmp_path):
    path = tmp_path / "bom.urdf"
    text = quad_urdf().replace('<mavpin:vehicle', '<!-- a comment, <mavpin:rotor> inside is ignored -->\n  <mavpin:vehicle')
    path.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    assert mavpin.load_vehicle(path).n_rotors == 4
