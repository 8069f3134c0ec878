"""The bundled vehicles (``urdf/``): every file loads in Pinocchio and yourdfpy, its mavpin elements
are well-formed and name existing joints/links, the sidecars point at existing example-robot-data
files, and every vehicle can hover within its rotor speed limits.

The hover check here is computed *from the file values only* (an independent little allocation:
Pinocchio for the kinematics at the neutral configuration, the XML/TOML for the rotor data,
conventions of docs/conventions.md), so that it tests the data, not the description layer.
The same vehicles are also loaded through ``mavpin.load_vehicle`` in all three
rotor modes (thesis Table 3.1).
"""
from __future__ import annotations

import math
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from scipy.optimize import lsq_linear

import mavpin
import mavpin.aero as aero
import mavpin.wrenches as wrenches

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
NS = "https://mavpin.readthedocs.io/urdf/1"
# example-robot-data is a cmeel wheel: its files live under <site-packages>/cmeel.prefix/share
ERD = next((Path(e) / "cmeel.prefix/share/example-robot-data/robots" for e in sys.path
            if (Path(e) / "cmeel.prefix/share/example-robot-data/robots").is_dir()),
           Path(pin.__file__).resolve().parents[4] / "share/example-robot-data/robots")

URDFS = sorted(p.stem for p in URDF_DIR.glob("*.urdf"))
SIDECARS = sorted(p.stem for p in URDF_DIR.glob("*.toml"))
EXPECTED_URDFS = ["hexarotor", "octorotor", "phantom2", "quad_arm", "quad_fixed_wing",
                  "quad_tilt_wing", "quad_x", "tiltrotor"]
EXPECTED_SIDECARS = ["hector", "hextilt_flying_arm_5", "iris"]

ALLOWED = {  # docs/vehicle-format.md: element -> allowed attributes
    "vehicle": {"air_density", "gravity"},
    "rotor": {"name", "joint", "link", "xyz", "rpy", "axis", "direction", "spin", "k_thrust",
              "k_drag", "speed_min", "speed_max", "model", "radius", "pitch", "profile_factor",
              "rotor_drag", "table", "table_outside"},
    "motor": {"rotor", "joint", "resistance", "torque_constant", "voltage_max", "current_max"},
    "servo": {"joint", "time_constant", "rate_max", "command_lower", "command_upper"},
    "wing": {"name", "link", "rpy", "area", "chord", "span", "slipstream_rotor", "slipstream_fraction"},
    "analytic": {"CL0", "CL_alpha", "CL_q", "CD0", "oswald", "CD_q", "alpha_stall", "blend_rate",
                 "CD_plate", "Cm0", "Cm_alpha", "Cm_q", "CY_beta", "CY_p", "CY_r", "Cl_beta",
                 "Cl_p", "Cl_r", "Cn_beta", "Cn_p", "Cn_r"},
    "table": {"file", "outside"},
    "body_drag": {"link", "linear", "quadratic", "angular_linear", "angular_quadratic"},
}


def _vec(text, n=3):
    v = np.array([float(x) for x in str(text).split()]) if isinstance(text, str) else np.array(text, float)
    assert v.shape == (n,), text
    return v


def _coef(x):
    """A scalar coefficient k means K = k·1; three numbers are the diagonal (vehicle-format.md)."""
    v = np.array([float(t) for t in x.split()]) if isinstance(x, str) else np.atleast_1d(np.array(x, float))
    assert v.shape in ((1,), (3,)), x
    return np.broadcast_to(v, (3,)).copy()


def _rpy(rpy):
    return pin.rpy.rpyToMatrix(*_vec(rpy))


# ------------------------------------------------------------------ reading the vehicle files
def vehicle_spec(name):
    """(urdf_path, vehicle dict, rotor dicts, other mavpin elements) from a URDF or a sidecar."""
    toml_path = URDF_DIR / f"{name}.toml"
    if toml_path.exists():
        data = tomllib.loads(toml_path.read_text())
        ref = data["urdf"]
        assert ref.startswith("erd:"), ref
        return ERD / ref[4:], data.get("vehicle", {}), data.get("rotor", []), data
    path = URDF_DIR / f"{name}.urdf"
    root = ET.parse(path).getroot()
    vehicle, rotors = {}, []
    for el in root:
        if el.tag == f"{{{NS}}}vehicle":
            vehicle = {k: float(v) for k, v in el.attrib.items()}
        elif el.tag == f"{{{NS}}}rotor":
            rotors.append(dict(el.attrib))
    return path, vehicle, rotors, root


def urdf_joints(path):
    root = ET.parse(path).getroot()
    joints = {}
    for j in root.findall("joint"):
        ax = j.find("axis")
        joints[j.get("name")] = {
            "type": j.get("type"), "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            "axis": _vec(ax.get("xyz")) if ax is not None else np.array([1.0, 0, 0]),
            "limit": j.find("limit"),
        }
    links = {ln.get("name") for ln in root.findall("link")}
    return joints, links


def build_model(path):
    return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())


def allocation_from_files(name):
    """Allocation A (6 x n, thesis order (τ, f), in {b}, per θ̇²), gravity wrench at {b}, bounds.

    Conventions of docs/conventions.md: r_i = direction · joint axis (or the declared axis),
    C_i = (−K_d r_i, ε_i K_l r_i) in {ri}, mapped to {b} at the neutral configuration.
    """
    path, vehicle, rotors, _ = vehicle_spec(name)
    model = build_model(path)
    data = model.createData()
    q0 = pin.neutral(model)
    pin.forwardKinematics(model, data, q0)
    pin.updateFramePlacements(model, data)
    joints, _ = urdf_joints(path)
    cols, lo, hi = [], [], []
    for r in rotors:
        if "joint" in r:
            jid = model.getJointId(r["joint"])
            T = data.oMi[jid]  # rotor frame {ri} = joint frame, in {b} (= world at the neutral pose)
            axis = float(r.get("direction", 1)) * joints[r["joint"]]["axis"]
        else:
            fid = model.getFrameId(r["link"])
            T = data.oMf[fid] * pin.SE3(_rpy(r.get("rpy", [0, 0, 0])), _vec(r.get("xyz", [0, 0, 0])))
            axis = _vec(r.get("axis", [0, 0, 1]))
        axis = axis / np.linalg.norm(axis)
        kl, kd = _coef(r["k_thrust"]), _coef(r["k_drag"])
        eps = float(r["spin"])
        f_b = T.rotation @ (eps * kl * axis)
        tau_b = T.rotation @ (-kd * axis) + np.cross(T.translation, f_b)
        cols.append(np.concatenate([tau_b, f_b]))
        lo.append(float(r.get("speed_min", 0.0)))
        hi.append(float(r["speed_max"]))
    A = np.array(cols).T
    g = float(vehicle.get("gravity", 9.81))
    mass = pin.computeTotalMass(model)
    com = pin.centerOfMass(model, data, q0)
    f_grav = np.array([0.0, 0.0, -mass * g])
    G = np.concatenate([np.cross(com, f_grav), f_grav])
    return A, G, np.array(lo), np.array(hi), mass


def hover_from_files(name):
    """Rotor speeds with A θ̇² + G = 0 and speed_min ≤ θ̇ ≤ speed_max (bounded least squares)."""
    A, G, lo, hi, _ = allocation_from_files(name)
    sol = lsq_linear(A, -G, bounds=(lo**2, hi**2), lsmr_tol="auto", tol=1e-14)
    return np.sqrt(sol.x), A @ sol.x + G, A, lo, hi


# ------------------------------------------------------------------ tests
def test_every_expected_vehicle_is_bundled():
    assert URDFS == EXPECTED_URDFS
    assert SIDECARS == EXPECTED_SIDECARS
    assert (URDF_DIR / "__init__.py").exists()
    assert (URDF_DIR / "README.md").exists()


@pytest.mark.parametrize("name", EXPECTED_URDFS)
def test_urdf_loads_in_pinocchio_with_free_flyer(name):
    model = build_model(URDF_DIR / f"{name}.urdf")
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert model.names[1] == "root_joint"
    assert pin.computeTotalMass(model) > 0.5


@pytest.mark.parametrize("name", EXPECTED_URDFS)
def test_urdf_loads_in_yourdfpy(name):
    u = yourdfpy.URDF.load(str(URDF_DIR / f"{name}.urdf"), build_scene_graph=True, load_meshes=False)
    assert u.robot.name == name
    joints, links = urdf_joints(URDF_DIR / f"{name}.urdf")
    assert set(u.joint_map) == set(joints)
    assert set(u.link_map) == links


@pytest.mark.parametrize("name", EXPECTED_URDFS)
def test_mavpin_elements_are_well_formed(name):
    path = URDF_DIR / f"{name}.urdf"
    text = path.read_text()
    assert f'xmlns:mavpin="{NS}"' in text
    root = ET.parse(path).getroot()
    joints, links = urdf_joints(path)
    mav = [el for el in root.iter() if el.tag.startswith(f"{{{NS}}}")]
    assert mav, "no mavpin element"
    assert all(not el.tag.startswith("{") or el.tag.startswith(f"{{{NS}}}") for el in root.iter()), \
        "elements of a foreign namespace"
    rotor_names = set()
    for el in mav:
        tag = el.tag.split("}")[1]
        assert tag in ALLOWED, tag
        assert set(el.attrib) <= ALLOWED[tag], (tag, set(el.attrib) - ALLOWED[tag])
        for v in el.attrib.values():  # every numeric attribute parses and is finite
            for tok in v.split():
                try:
                    assert math.isfinite(float(tok))
                except ValueError:
                    pass
        if tag == "rotor":
            assert ("joint" in el.attrib) != ("link" in el.attrib)
            if "joint" in el.attrib:
                j = joints[el.get("joint")]
                assert j["type"] in ("continuous", "revolute")
                assert not {"xyz", "rpy", "axis"} & set(el.attrib)
            else:
                assert el.get("link") in links
            assert el.get("spin") in ("1", "-1")
            assert float(el.get("k_thrust")) > 0 and float(el.get("k_drag")) > 0
            assert 0 <= float(el.get("speed_min", 0)) < float(el.get("speed_max"))
            assert el.get("name") not in rotor_names
            rotor_names.add(el.get("name"))
        elif tag == "motor":
            target = el.get("rotor") or el.get("joint")
            assert target in (rotor_names if "rotor" in el.attrib else joints), target
            assert float(el.get("resistance")) > 0 and float(el.get("torque_constant")) > 0
        elif tag == "wing":
            assert el.get("link") in links
            assert len(list(el)) == 1 and list(el)[0].tag in (f"{{{NS}}}analytic", f"{{{NS}}}table")
            assert min(float(el.get(k)) for k in ("area", "chord", "span")) > 0
    # every rotor joint of the URDF is declared as a rotor (nothing spins unpowered)
    declared = {el.get("joint") for el in mav if el.tag == f"{{{NS}}}rotor"}
    assert {n for n, j in joints.items() if j["type"] == "continuous"} <= declared


@pytest.mark.parametrize("name", EXPECTED_URDFS)
def test_inertias_are_physical(name):
    model = build_model(URDF_DIR / f"{name}.urdf")
    for i, inertia in enumerate(model.inertias[1:], start=1):
        assert inertia.mass > 0, model.names[i]
        ev = np.linalg.eigvalsh(inertia.inertia)
        assert ev.min() > 0, model.names[i]
        assert ev.sum() - 2 * ev.max() > 0, (model.names[i], ev)  # strict triangle inequality


@pytest.mark.parametrize("name", EXPECTED_SIDECARS)
def test_sidecar_names_exist_in_its_example_robot_data_urdf(name):
    path, vehicle, rotors, data = vehicle_spec(name)
    assert path.is_file(), path
    joints, links = urdf_joints(path)
    assert rotors
    for r in rotors:
        if "joint" in r:
            assert r["joint"] in joints, r["joint"]
            assert joints[r["joint"]]["type"] in ("continuous", "revolute")
        else:
            assert r["link"] in links, r["link"]
        assert r["spin"] in (1, -1)
    model = build_model(path)
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    for key in data:
        assert key in {"urdf", "name", "vehicle", "rotor", "motor", "wing", "body_drag"}, key
    assert "mavpin" not in path.read_text()  # a sidecar's URDF must not carry mavpin elements


def test_phantom2_is_table_4_1():
    path, vehicle, rotors, _ = vehicle_spec("phantom2")
    model = build_model(path)
    data = model.createData()
    q0 = pin.neutral(model)
    assert pin.computeTotalMass(model) == pytest.approx(1.0, abs=1e-12)
    # total inertia about the COM (rotors included) is Table 4.1's diag(0.081, 0.081, 0.142)
    pin.ccrba(model, data, q0, np.zeros(model.nv))
    Ig = data.Ig
    np.testing.assert_allclose(Ig.lever, 0.0, atol=1e-15)
    np.testing.assert_allclose(Ig.inertia, np.diag([0.081, 0.081, 0.142]), atol=1e-12)
    assert [r["name"] for r in rotors] == ["rotor1", "rotor2", "rotor3", "rotor4"]
    d = 0.175
    pin.forwardKinematics(model, data, q0)
    for i, p in enumerate([(-d, 0, 0), (0, -d, 0), (d, 0, 0), (0, d, 0)], start=1):
        np.testing.assert_allclose(data.oMi[model.getJointId(f"rotor{i}_joint")].translation, p, atol=1e-15)
    joints, _ = urdf_joints(path)
    for i, r in enumerate(rotors, start=1):
        assert float(r["k_thrust"]) == 3.8305e-6 and float(r["k_drag"]) == 2.2518e-8
        assert float(r["speed_max"]) == 1047.197 and float(r.get("speed_min", 0)) == 0.0
        assert int(r["spin"]) == (-1) ** i
        np.testing.assert_array_equal(joints[r["joint"]]["axis"], [0, 0, (-1) ** i])


def test_phantom2_hover_speed_is_the_thesis_value():
    path, vehicle, rotors, _ = vehicle_spec("phantom2")
    m = pin.computeTotalMass(build_model(path))
    g = vehicle["gravity"]
    k = float(rotors[0]["k_thrust"])
    w = math.sqrt(m * g / (4 * k))
    assert w == pytest.approx(800.16, abs=0.01)  # thesis §4.3: 800.1628 rad/s
    speeds, residual, A, lo, hi = hover_from_files("phantom2")
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)
    np.testing.assert_allclose(speeds, w, rtol=1e-9)


def test_phantom2_allocation_is_thesis_eq_3_3_29():
    """Σ C_i^b θ̇_i² of thesis §3.3.1 (NOTES.md restored matrix), thesis order (τ, f)."""
    A, _, _, _, _ = allocation_from_files("phantom2")
    d, kl, kd = 0.175, 3.8305e-6, 2.2518e-8
    expected = np.array([[0, -d * kl, 0, d * kl], [d * kl, 0, -d * kl, 0], [kd, -kd, kd, -kd],
                         [0, 0, 0, 0], [0, 0, 0, 0], [kl, kl, kl, kl]])
    np.testing.assert_allclose(A, expected, atol=1e-18, rtol=1e-12)


ALL = EXPECTED_URDFS + EXPECTED_SIDECARS


@pytest.mark.parametrize("name", ALL)
def test_vehicle_can_hover_within_speed_limits(name):
    speeds, residual, A, lo, hi = hover_from_files(name)
    assert np.linalg.matrix_rank(A) >= 4
    np.testing.assert_allclose(residual, 0.0, atol=1e-8 * np.abs(A).max() * hi.max() ** 2)
    assert np.all(speeds >= lo - 1e-9) and np.all(speeds <= hi + 1e-9)
    # a margin for manoeuvres: no rotor needs more than 90 % of its maximum speed to hover
    assert speeds.max() < 0.9 * hi.min(), speeds / hi


def test_hextilt_is_fully_actuated_and_quadrotors_are_not():
    A, *_ = allocation_from_files("hextilt_flying_arm_5")
    assert np.linalg.matrix_rank(A) == 6
    for name in ("phantom2", "quad_x", "iris", "hector"):
        A, *_ = allocation_from_files(name)
        assert np.linalg.matrix_rank(A) == 4, name


def test_iris_hover_cancels_yaw_and_matches_px4_constants():
    speeds, residual, A, lo, hi = hover_from_files("iris")
    # front arms are 0.22 m and back arms 0.20 m long, but in mirrored CCW/CW pairs
    # (rotor_0 (0.13, -0.22) with rotor_2 (0.13, 0.22), rotor_1 with rotor_3): equal speeds hover
    np.testing.assert_allclose(speeds, speeds.mean(), rtol=1e-9)
    # equal-speed yaw torque cancels (two CCW, two CW)
    assert A[2] @ np.ones(4) == pytest.approx(0.0, abs=1e-15)
    m = 1.5 + 0.015 + 4 * 0.005  # iris.urdf: base, imu, four rotors
    assert A[5].sum() / 4 * speeds.mean() ** 2 * 4 == pytest.approx(m * 9.81, rel=1e-3)


def test_hector_matches_crocoddyl_actuation():
    """Crocoddyl's tau_f (per unit thrust, Pinocchio order (f, τ)) from the sidecar values."""
    A, *_ = allocation_from_files("hector")
    cf, cm, d = 6.6e-5, 1e-6, 0.1525
    tau_f = np.array([[0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1], [0, d, 0, -d], [-d, 0, d, 0],
                      [-cm / cf, cm / cf, -cm / cf, cm / cf]])
    np.testing.assert_allclose(np.vstack([A[3:], A[:3]]) / cf, tau_f, atol=1e-12)


@pytest.mark.parametrize("name", ["tiltrotor", "quad_tilt_wing"])
def test_tilt_joints(name):
    joints, _ = urdf_joints(URDF_DIR / f"{name}.urdf")
    tilts = {n: j for n, j in joints.items() if j["type"] == "revolute"}
    assert len(tilts) == 4
    root = ET.parse(URDF_DIR / f"{name}.urdf").getroot()
    motor_joints = {el.get("joint") for el in root.findall(f"{{{NS}}}motor") if el.get("joint")}
    assert motor_joints == set(tilts)
    motor_rotors = {el.get("rotor") for el in root.findall(f"{{{NS}}}motor") if el.get("rotor")}
    assert len(motor_rotors) == 4
    for j in tilts.values():
        assert float(j["limit"].get("upper")) == pytest.approx(math.pi / 2)


def test_tiltrotor_tilt_axes_are_the_arms():
    path = URDF_DIR / "tiltrotor.urdf"
    model = build_model(path)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    joints, _ = urdf_joints(path)
    for i in range(1, 5):
        T = data.oMi[model.getJointId(f"tilt{i}_joint")]
        arm = T.translation / np.linalg.norm(T.translation)
        np.testing.assert_allclose(T.rotation @ joints[f"tilt{i}_joint"]["axis"], arm, atol=1e-15)
        assert float(joints[f"tilt{i}_joint"]["limit"].get("lower")) == pytest.approx(-math.pi / 2)


def test_quad_tilt_wing_rotors_turn_from_up_to_forward():
    path = URDF_DIR / "quad_tilt_wing.urdf"
    model = build_model(path)
    data = model.createData()
    joints, _ = urdf_joints(path)
    for angle, direction in ((0.0, [0, 0, 1]), (math.pi / 2, [1, 0, 0])):
        q = pin.neutral(model)
        for i in range(1, 5):
            q[model.joints[model.getJointId(f"wing{i}_joint")].idx_q] = angle
        pin.forwardKinematics(model, data, q)
        for i in range(1, 5):
            T = data.oMi[model.getJointId(f"rotor{i}_joint")]
            thrust = (-1) ** i * T.rotation @ joints[f"rotor{i}_joint"]["axis"]  # ε_i r_i
            np.testing.assert_allclose(thrust, direction, atol=1e-12)


def test_quad_fixed_wing_layout():
    path = URDF_DIR / "quad_fixed_wing.urdf"
    model = build_model(path)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    p1 = data.oMi[model.getJointId("rotor1_joint")].translation
    assert p1[0] < 0 and p1[1] > 0 and p1[2] > 0  # rotor 1 at (−d, h, w), thesis §3.3.3
    root = ET.parse(path).getroot()
    wings = root.findall(f"{{{NS}}}wing")
    assert [w.get("name") for w in wings] == ["left", "right"]
    for w in wings:  # incidence: the chord (x of {wα'}) points slightly up
        R = _rpy(w.get("rpy"))
        assert 0 < (R @ [1, 0, 0])[2] < 0.1


# ------------------------------------------------------------------ through mavpin.load_vehicle
@pytest.mark.parametrize("mode", ["bodies", "lumped", "ignored"])
@pytest.mark.parametrize("name", ALL)
def test_loads_through_mavpin(name, mode):
    vehicle = mavpin.load_vehicle(name, rotors=mode)
    _, _, rotors, _ = vehicle_spec(name)
    assert vehicle.n_rotors == len(rotors)
    assert vehicle.model.joints[1].shortname() == "JointModelFreeFlyer"
    joint_rotors = [r for r in rotors if "joint" in r]
    if mode == "bodies":
        assert len(vehicle.body_rotors) == len(joint_rotors)
    else:
        assert len(vehicle.body_rotors) == 0
        assert len(vehicle.input_rotors) == len(rotors)
    mass_files = allocation_from_files(name)[4]
    if mode == "ignored":
        rotor_mass = sum(build_model(vehicle.urdf_path).inertias[
            build_model(vehicle.urdf_path).getJointId(r["joint"])].mass for r in joint_rotors)
        assert vehicle.mass == pytest.approx(mass_files - rotor_mass, rel=1e-12)
    else:
        assert vehicle.mass == pytest.approx(mass_files, rel=1e-12)


def test_list_vehicles_has_every_bundled_vehicle():
    assert set(ALL) <= set(mavpin.list_vehicles())


@pytest.mark.parametrize("mode", ["bodies", "lumped", "ignored"])
@pytest.mark.parametrize("name", ALL)
def test_mavpin_allocation_and_hover_agree_with_the_files(name, mode):
    """mavpin.wrenches (owner lead) on the loaded vehicle vs the file-only computation above."""
    vehicle = mavpin.load_vehicle(name, rotors=mode)
    A_files, G_files, lo, hi, mass_files = allocation_from_files(name)
    np.testing.assert_allclose(wrenches.allocation_matrix(vehicle), A_files, rtol=1e-12,
                               atol=1e-12 * np.abs(A_files).max())
    sol = wrenches.hover(vehicle)
    assert sol.feasible, sol.message
    if mode != "ignored":  # same mass and centre of mass as the full model
        np.testing.assert_allclose(wrenches.gravity_wrench_body(vehicle), G_files, atol=1e-12)
        if sol.rank == A_files.shape[1]:  # square and full rank: the hover is unique
            np.testing.assert_allclose(sol.speeds, hover_from_files(name)[0], rtol=1e-7)


def test_quad_fixed_wing_wings_can_carry_it_in_level_flight():
    """At 20 m/s with the body 5° nose-up, the two wings' lift (mavpin.aero) exceeds the weight."""
    vehicle = mavpin.load_vehicle("quad_fixed_wing")
    q = vehicle.neutral()
    pitch = math.radians(5.0)
    R_sb = pin.rpy.rpyToMatrix(0.0, -pitch, 0.0)  # nose up: x_b turns towards +z_s
    q[3:7] = pin.Quaternion(R_sb).coeffs()
    v = np.zeros(vehicle.model.nv)
    v[0:3] = R_sb.T @ np.array([20.0, 0.0, 0.0])  # level flight, body-frame velocity
    fext = aero.aero_wrenches(vehicle, q, v)
    data = vehicle.data()
    pin.forwardKinematics(vehicle.model, data, q)
    lift = sum((data.oMi[j].rotation @ fext[j].linear)[2] for j in range(1, vehicle.model.njoints))
    assert lift > vehicle.mass * 9.81
    # and without incidence or pitch there would be no lift: the 3° incidence is what lifts at 0°
    q[3:7] = [0, 0, 0, 1]
    v[0:3] = [20.0, 0.0, 0.0]
    fext = aero.aero_wrenches(vehicle, q, v)
    lift0 = sum(fext[j].linear[2] for j in range(1, vehicle.model.njoints))
    assert 0 < lift0 < lift


def test_readme_documents_every_vehicle():
    """urdf/README.md has a section with a parameter table for every bundled vehicle."""
    text = (URDF_DIR / "README.md").read_text()
    for name in ALL:
        head = f"### `{name}`"
        assert head in text, name
        section = text.split(head, 1)[1].split("\n### ", 1)[0]
        assert "| parameter | value | unit | source / reason |" in section, name
