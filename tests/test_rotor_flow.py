"""Rotors in moving air (issue 12): the physics of :mod:`mavpin.aero.rotor`, its agreement between
the Pinocchio path and the closed form, the trim's power split, tables and bad input.

Rotors for the physics checks are the bundled ``quad_tilt_wing``'s (10 x 4.7 in propeller, radius
0.127 m, pitch 0.119 m, thesis Table 4.1 coefficients) with the model replaced as a test needs.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import mavpin
from mavpin.aero.rotor import (INFLOW_EPS, VRS_KAPPA, disc_flow, momentum_constants, rotor_loads,
                               rotor_wrench, thrust_and_torque_axes)
from mavpin.description.errors import VehicleFormatError
from mavpin.description.rotor_table import read_rotor_table, write_rotor_table_csv
from mavpin.description.types import RotorFlow
from random_vehicles import random_vehicle
from test_aero_conformance import RTOL, _compare, gust

RHO = 1.225
URDF = Path(mavpin.__file__).resolve().parent.parent / "urdf"
TABLE = URDF / "prop_10x4.7.csv"


@pytest.fixture(scope="module")
def rotor():
    """A momentum rotor of quad_tilt_wing (massless: lumped)."""
    r = mavpin.load_vehicle("quad_tilt_wing", rotors="lumped").rotors[0]
    assert r.flow.model == "momentum"
    return r


def _axial(rotor, Vc, Vp=0.0):
    """A twist of {ri} whose hub moves at ``Vc`` along the thrust and ``Vp`` in the disc plane."""
    n = thrust_and_torque_axes(rotor)[0]
    e = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e /= np.linalg.norm(e)
    V = np.zeros(6)
    V[3:6] = Vc * n + Vp * e
    return V


def test_still_air_momentum_and_table_equal_static(rotor):
    """In still air (any rotor motion without translation of the hub, no wind) every model gives
    the thesis's wrench C_i θ̇² to 1e-12, on rotors of random axis, spin and coefficients, at
    speeds from 1 rad/s."""
    rng = np.random.default_rng(7)
    tab = read_rotor_table(TABLE, "clamp", "test", None, None)
    worst = 0.0
    for _ in range(200):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        kT = rng.uniform(2e-6, 8e-6, 3) if rng.random() < 0.5 else np.full(3, rng.uniform(2e-6, 8e-6))
        kQ = rng.uniform(4e-8, 8e-8, 3)
        base = replace(rotor, axis=axis, spin=int(rng.choice([-1, 1])), k_thrust=kT, k_drag=kQ)
        _, kt, _, kq = thrust_and_torque_axes(base)
        beta = math.sqrt(kt / (2 * RHO * math.pi * 0.25 ** 2))
        assert kt * beta / kq <= 1.0  # a physical rotor (figure of merit at most 1)
        V = np.concatenate([rng.normal(size=3) * 5, np.zeros(3)])  # spinning, hub at rest
        w = rng.uniform(1.0, 1100)  # the regularisation ε = 1e-9 m/s shifts it by (ε/v_h)² ≤ 1e-13
        static = base.thrust_wrench_coefficient() * w * w
        for flow in (RotorFlow("momentum", 0.25, 0.12), RotorFlow("table", 0.25, table=tab)):
            got = rotor_wrench(replace(base, flow=flow), w, V, air_density=RHO)
            worst = max(worst, np.abs(got - static).max() / np.abs(static).max())
    assert worst <= 1e-12, worst


def test_thrust_falls_as_axial_climb_speed_rises(rotor):
    for w in (300.0, 600.0, 1000.0):
        T = [rotor_loads(rotor, w, _axial(rotor, vc), air_density=RHO)["thrust"]
             for vc in np.linspace(0.0, 25.0, 251)]
        assert np.all(np.diff(T) < 0), w


def test_hover_induced_velocity_is_momentum_theory(rotor):
    for w in (200.0, 550.0, 1047.0):
        L = rotor_loads(rotor, w, np.zeros(6), air_density=RHO)
        ideal = math.sqrt(L["thrust"] / (2 * RHO * math.pi * rotor.flow.radius ** 2))
        assert L["induced_velocity"] == pytest.approx(ideal, rel=1e-12)


def _states(rng, n):
    """``n`` states (Ω, V_c, V_p): climb, hover, edgewise flight, vortex ring and windmill brake."""
    w = rng.uniform(0.0, 1100.0, n)
    Vc = np.concatenate([rng.uniform(-40, 40, n // 2), rng.uniform(-12, 2, n - n // 2)])
    Vp = np.abs(rng.normal(0, 10, n)) * (rng.random(n) < 0.7)
    return w, Vc, Vp


def test_shaft_power_is_at_least_axial_plus_ideal_induced_power(rotor):
    """P = QΩ ≥ T V_c + T v_i at 2·10⁴ sampled states, v_i the root of the momentum equation
    T = 2ρA v_i U (Glauert, with the documented descent term), which is checked to hold too."""
    rng = np.random.default_rng(3)
    A = math.pi * rotor.flow.radius ** 2
    c = momentum_constants(*[thrust_and_torque_axes(rotor)[k] for k in (1, 3)], rotor.flow.radius,
                           rotor.flow.pitch, RHO)
    worst_gap, worst_res, n_descent, n_edgewise = np.inf, 0.0, 0, 0
    for w, Vc, Vp in zip(*_states(rng, 20000)):
        L = rotor_loads(rotor, w, _axial(rotor, Vc, Vp), air_density=RHO)
        T, v = L["thrust"], L["induced_velocity"]
        worst_gap = min(worst_gap, L["shaft_power"] - (T * Vc + T * v))
        T0 = c["a1"] * w * w - c["a2"] * w * Vc
        s = 0.5 * (1 - math.tanh(Vc * T0 / (thrust_and_torque_axes(rotor)[1] * c["beta"]
                                              * (w * w + 1e-6) ** 1.5)))
        U = math.sqrt((Vc + v) ** 2 + Vp ** 2 + VRS_KAPPA * Vc * Vc * s + INFLOW_EPS ** 2)
        worst_res = max(worst_res, abs(2 * RHO * A * v * U - T) / max(abs(T), 1e-9 + 1e-6 * w * w))
        n_descent += Vc < 0 and T > 0
        n_edgewise += Vp > 1.0
    assert worst_gap >= -1e-12, worst_gap
    assert worst_res <= 1e-10, worst_res
    assert n_descent > 5000 and n_edgewise > 5000


def test_no_nan_in_values_or_casadi_derivatives_across_the_vortex_ring(rotor):
    """Values, Jacobian and Hessian of the wrench over a grid crossing the vortex-ring region
    (−2 v_h < V_c < 0), through Ω = 0 and zero airspeed: all finite."""
    for flow in (rotor.flow, RotorFlow("table", 0.127, table=read_rotor_table(TABLE, "extrapolate", "t", None, None)),
                 replace(rotor.flow, rotor_drag=0.01)):
        r = replace(rotor, flow=flow)
        x = ca.SX.sym("x", 7)
        F = rotor_wrench(r, x[0], x[1:7], air_density=RHO)
        H = ca.hessian(ca.sumsqr(F), x)[0]
        f = ca.Function("f", [x], [F, ca.jacobian(F, x), H])
        pts = [[w, 0, 0, 0, *(_axial(r, vc, vp)[3:6])] for w in (0.0, 1e-9, 50.0, 600.0)
               for vc in np.linspace(-15, 10, 26) for vp in (0.0, 1e-9, 3.0)]
        out = f.map(len(pts))(np.array(pts).T)
        for o in out:
            assert np.all(np.isfinite(np.asarray(o))), flow.model


def test_closed_form_equals_pinocchio_with_rotor_models_and_wind(tmp_path):
    """Random winged vehicles (wings, body drag) whose rotors are momentum, table or static with
    rotor drag, in a sheared gusting wind: closed form (numpy) vs Pinocchio ABA/RNEA ≤ 1e-10."""
    rng = np.random.default_rng(2026)
    shutil.copy(TABLE, tmp_path / "prop.csv")
    from test_aero_conformance import winged

    models, worst, effects, slipstreams = set(), 0.0, [], 0
    for k in range(8):
        text = winged(random_vehicle(rng, f"flow_{k}"), rng)

        def flow_attrs(m):
            kind = ["momentum", "table", "static"][int(rng.integers(3))]
            models.add(kind)
            R = rng.uniform(1.2, 2.0)  # FM < 1 for every random k_thrust/k_drag
            extra = {"momentum": f' model="momentum" radius="{R:.4g}" pitch="{rng.uniform(0.3, 1.0):.4g}"',
                     "table": f' model="table" radius="{R:.4g}" table="prop.csv" table_outside="extrapolate"',
                     "static": ""}[kind]
            return m.group(0)[:-2] + extra + f' rotor_drag="{rng.uniform(0, 0.002):.4g}"/>'

        text = re.sub(r"<mavpin:rotor [^>]*/>", flow_attrs, text)
        text, slip = _slipstream_on_body_wing(text)
        slipstreams += slip
        path = tmp_path / f"flow_{k}.urdf"
        path.write_text(text)
        shutil.copy(Path(mavpin.aero.__file__).parent / "data" / "example_wing.csv", tmp_path / "example_wing.csv")
        vehicle = mavpin.load_vehicle(path)
        assert vehicle.flow_rotors
        err, effect, _, _ = _compare(vehicle, 4, 100 + k, gust)
        worst = max(worst, err)
        effects.append(effect)
    assert models == {"momentum", "table", "static"}
    assert slipstreams >= 2  # wings in a rotor's slipstream among them
    assert worst <= RTOL, worst


def _slipstream_on_body_wing(text: str) -> tuple[str, int]:
    """Put the body wing ``body_table`` of a random vehicle in the slipstream of its first
    ``momentum`` rotor carried by the base (a massless rotor on ``base_link`` or a rotor body on a
    joint of it), over 70 % of its span; ``(text, 1)`` if there was one, else ``(text, 0)``."""
    for m in re.finditer(r'<mavpin:rotor name="(\w+)" (link="base_link"|joint="(\w+)")[^>]*model="momentum"', text):
        joint = m.group(3)
        if joint is None or re.search(rf'<joint name="{joint}" type="\w+"><parent link="base_link"/>', text):
            return text.replace('<mavpin:wing name="body_table" link="base_link"',
                                f'<mavpin:wing name="body_table" link="base_link" slipstream_rotor="{m.group(1)}" '
                                'slipstream_fraction="0.7"', 1), 1
    return text, 0


def _tilt_wing_in_slipstream(tmp_path, fraction=0.6) -> Path:
    """quad_tilt_wing with each wing in its own rotor's slipstream (rotor i rides on wing i)."""
    text = (URDF / "quad_tilt_wing.urdf").read_text()
    for i, w in enumerate(["front_left", "front_right", "rear_right", "rear_left"], start=1):
        text = text.replace(f'<mavpin:wing name="{w}" link="wing{i}"',
                            f'<mavpin:wing name="{w}" link="wing{i}" slipstream_rotor="rotor{i}" '
                            f'slipstream_fraction="{fraction}"')
    path = tmp_path / "tilt_wing_slipstream.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("mode", ["bodies", "lumped"])
def test_slipstream_closed_form_equals_pinocchio_and_acts(tmp_path, mode):
    """Wings in their rotors' slipstream: both paths agree in a gusting wind; the slipstream changes
    the wing wrench when the rotor turns and nothing when it stands still."""
    from mavpin.aero import frame_wrenches

    v = mavpin.load_vehicle(_tilt_wing_in_slipstream(tmp_path), rotors=mode)
    assert all(w.slipstream_rotor for w in v.wings)
    err, _, _, _ = _compare(v, 4, 9, gust)
    assert err <= RTOL, err
    plain = mavpin.load_vehicle("quad_tilt_wing", rotors=mode)
    q, vel = v.neutral(), np.zeros(v.model.nv)
    vel[0] = 3.0
    for w_rot, differs in ((600.0, True), (0.0, False)):
        speeds = np.full(v.n_rotors, w_rot)
        if mode == "bodies":
            for r in v.body_rotors:
                vel[v.model.joints[r.joint_id].idx_v] = r.direction * w_rot
        a = frame_wrenches(v, q, vel, speeds=speeds)["wing:front_left"]
        b = frame_wrenches(plain, q, vel, speeds=speeds)["wing:front_left"]
        assert (np.abs(a - b).max() > 1e-3) == differs, (w_rot, a, b)


@pytest.mark.parametrize("name", ["quad_tilt_wing", "quad_fixed_wing"])
def test_bundled_winged_vehicles_fly_momentum_rotors(name):
    v = mavpin.load_vehicle(name)
    assert {r.flow.model for r in v.rotors} == {"momentum"}
    err, _, _, _ = _compare(v, 4, 5, [4.0, -1.0, 0.5])
    assert err <= RTOL


@pytest.mark.parametrize("name, speed", [("quad_tilt_wing", 12.0), ("quad_fixed_wing", 8.0)])
def test_trim_power_is_split_and_honest(name, speed):
    """The trim's shaft power with momentum rotors splits into axial + induced + profile. Against a
    static-rotor trim of the same vehicle: the tilt-wing's rotors face the stream (axial flow), and
    the static model claims less power (its free thrust in a stream); the fixed wing's lift rotors
    see the stream edgewise, where momentum theory's induced velocity falls (translational lift)
    and the static model claims more."""
    from mavpin.steady_flight import trim

    r = trim(mavpin.load_vehicle(name), speed)
    assert r.success and r.feasible, r.message
    b = r.power_breakdown
    assert b["static"] == 0.0
    assert b["axial"] + b["induced"] + b["profile"] == pytest.approx(r.power, rel=1e-12)
    assert b["induced"] > 0 and b["profile"] > 0
    v_static = mavpin.load_vehicle(name)
    v_static = replace(v_static, rotors=tuple(replace(x, flow=RotorFlow()) for x in v_static.rotors))
    s = trim(v_static, speed)
    assert s.success
    if name == "quad_tilt_wing":
        assert s.power < r.power and b["axial"] > b["induced"]
    else:
        assert r.power < s.power and b["induced"] > b["axial"]
    assert s.power_breakdown["static"] == pytest.approx(s.power, rel=1e-12)


def test_trim_cli_prints_the_breakdown():
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "trim", "quad_tilt_wing", "--speed", "12", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    b = d["power_breakdown"]
    assert set(b) == {"axial", "induced", "profile", "static"}
    assert 0.2 < d["power_saved"] < 0.9  # not the static model's 95.56 %
    assert d["electrical_power"] > d["power"]
    text = subprocess.run([sys.executable, "-m", "mavpin.cli", "trim", "quad_tilt_wing", "--speed", "12"],
                          capture_output=True, text=True, timeout=120).stdout
    assert "breakdown      axial" in text and "induced" in text and "profile" in text


def test_info_shows_each_rotor_model():
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "info", "quad_fixed_wing", "--json"],
                         capture_output=True, text=True, timeout=120)
    rows = json.loads(out.stdout)["rotors"]
    assert all(r["model"]["name"] == "momentum" and r["model"]["radius"] == 0.127 for r in rows)
    text = subprocess.run([sys.executable, "-m", "mavpin.cli", "info", "phantom2"], capture_output=True,
                          text=True, timeout=120).stdout
    assert "  static" in text


def test_table_round_trips_and_matches_momentum_within_its_own_deviation(tmp_path, rotor):
    """The bundled 10 x 4.7 table is the momentum model's C_T(J) perturbed by a smooth ≤ 3 % and
    rounded to 4 digits. Its own deviation from the model at its nodes is measured; at the three
    advance ratios J = 0.125, 0.275, 0.375 (between nodes) the table rotor's thrust equals the
    momentum rotor's within that deviation (+ 0.5 % for interpolation), in thrust terms."""
    tab = read_rotor_table(TABLE, "clamp", "t", None, None)
    write_rotor_table_csv(tmp_path / "copy.csv", tab.J, tab.CT, tab.CP, comment="round trip")
    back = read_rotor_table(tmp_path / "copy.csv", "clamp", "t", None, None)
    assert np.array_equal(back.J, tab.J) and np.array_equal(back.CT, tab.CT) and np.array_equal(back.CP, tab.CP)
    tr = replace(rotor, flow=RotorFlow("table", rotor.flow.radius, table=tab))
    w = 700.0
    n, D = w / (2 * math.pi), 2 * rotor.flow.radius
    T_hover = rotor_loads(rotor, w, np.zeros(6), air_density=RHO)["thrust"]
    dev = max(abs(rotor_loads(rotor, w, _axial(rotor, J * n * D), air_density=RHO)["thrust"]
                  - rotor_loads(tr, w, _axial(rotor, J * n * D), air_density=RHO)["thrust"])
              for J in tab.J[tab.J <= 0.45])
    assert 0.002 * T_hover < dev < 0.03 * T_hover  # the table does deviate, by a few percent
    for J in (0.125, 0.275, 0.375):
        V = _axial(rotor, J * n * D)
        Tm = rotor_loads(rotor, w, V, air_density=RHO)["thrust"]
        Tt = rotor_loads(tr, w, V, air_density=RHO)["thrust"]
        assert abs(Tt - Tm) <= dev + 0.005 * T_hover, (J, Tt, Tm, dev)
        assert rotor_loads(tr, w, V, air_density=RHO)["advance_ratio"] == pytest.approx(J, rel=1e-9)


def _with_rotor_attrs(tmp_path, attrs: str, name="v") -> Path:
    text = (URDF / "quad_tilt_wing.urdf").read_text()
    text = re.sub(r' model="momentum" radius="0.127" pitch="0.119"', "", text)
    text = text.replace('<mavpin:rotor name="rotor1" joint="rotor1_joint"',
                        f'<mavpin:rotor name="rotor1" joint="rotor1_joint" {attrs}', 1)
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("attrs, words", [
    ('model="momentum"', ["needs the attribute radius"]),
    ('model="momentum" radius="0.05"', ["figure of merit", "> 1", "radius"]),
    ('model="momentum" radius="0.127" pitch="0.01"', ["pitch", "too small"]),
    ('model="table" radius="0.127"', ["needs the attribute table"]),
    ('model="static" pitch="0.1"', ["does not apply", 'model="momentum"']),
    ('model="propeller"', ["must be one of static, momentum, table"]),
    ('model="table" radius="0.127" table="../secret.csv"', ["leaves the folder"]),
    ('model="momentum" radius="0x1p3"', ["radius"]),
    ('rotor_drag="-1"', ["rotor_drag"]),
])
def test_bad_rotor_models_are_refused_clearly(tmp_path, attrs, words):
    path = _with_rotor_attrs(tmp_path, attrs)
    with pytest.raises(VehicleFormatError) as e:
        mavpin.load_vehicle(path)
    msg = str(e.value)
    assert path.name in msg and "rotor1" in msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("content, words", [
    ("J,CT\n0,0.1\n0.5,0.05\n", ["header must name the columns J, CT and CP"]),
    ("J,CT,CP\n0,0.1,0.04\n0,0.09,0.05\n", ["strictly increasing"]),
    ("J,CT,CP\n0.1,0.1,0.04\n0.5,0.09,0.05\n", ["must cover J = 0"]),
    ("J,CT,CP\n0,-0.1,0.04\n0.5,0.09,0.05\n", ["at J = 0", "> 0"]),
    ("J,CT,CP\n0,secret-text,0.04\n0.5,0.09,0.05\n", ["column CT", "not a finite number"]),
])
def test_bad_rotor_tables_are_refused_without_echoing_them(tmp_path, content, words):
    (tmp_path / "prop.csv").write_text(content)
    path = _with_rotor_attrs(tmp_path, 'model="table" radius="0.127" table="prop.csv"')
    with pytest.raises(VehicleFormatError) as e:
        mavpin.load_vehicle(path)
    msg = str(e.value)
    for w in words:
        assert w in msg, msg
    assert "secret" not in msg


def test_drag_false_turns_the_airflow_off():
    v = mavpin.load_vehicle("quad_tilt_wing", drag=False)
    assert not v.flow_rotors and not v.has_aero
    r = mavpin.load_vehicle("quad_tilt_wing").rotors[0]
    L = rotor_loads(r, 600.0, _axial(r, 10.0), air_density=RHO)
    assert L["thrust"] < 0.5 * r.k_thrust.max() * 600.0 ** 2  # the model does act when on
    assert disc_flow(r, _axial(r, 10.0))[0] == pytest.approx(10.0)


def test_aerodynamics_doc_commands_run_and_its_table_is_true():
    """Each command of docs/aerodynamics.md's rotor section runs, and the momentum figures of its
    table are what the command prints (to the digits quoted)."""
    from mavpin.cli import main

    doc = (URDF.parent / "docs" / "aerodynamics.md").read_text(encoding="utf-8")
    section = doc[doc.index("## Rotors in moving air"):]
    commands = [c for b in re.findall(r"```bash\n(.*?)```", section, re.S) for c in b.strip().splitlines()]
    assert len(commands) == 2
    rows = {m.group(1): m.group(2) for m in re.finditer(r"\| `(\w+)`, [^|]*\|[^|]*\| ([^|]*) \|", section)}
    for cmd in commands:
        args = cmd.split()[1:] + ["--json"]
        out = subprocess.run([sys.executable, "-m", "mavpin.cli", *args], capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stderr
        d = json.loads(out.stdout)
        quoted = rows[args[1]]
        nums = [float(x) for x in re.findall(r"\d+\.\d+", quoted)]
        b = d["power_breakdown"]
        assert nums == [round(d["power"], 2), round(100 * d["power_saved"], 1), round(b["axial"], 2),
                        round(b["induced"], 2), round(b["profile"], 2)], (quoted, d)


@pytest.mark.parametrize("wing_attrs, words", [
    ('slipstream_rotor="rotor9"', ["unknown rotor"]),
    ('slipstream_rotor="rotor2"', ["not carried by the wing"]),
    ('slipstream_rotor="rotor1" slipstream_fraction="1.5"', ["(0, 1]"]),
    ('slipstream_fraction="0.5"', ["needs slipstream_rotor"]),
])
def test_bad_slipstreams_are_refused_clearly(tmp_path, wing_attrs, words):
    text = (URDF / "quad_tilt_wing.urdf").read_text().replace(
        '<mavpin:wing name="front_left" link="wing1"', f'<mavpin:wing name="front_left" link="wing1" {wing_attrs}')
    path = tmp_path / "bad_slip.urdf"
    path.write_text(text)
    with pytest.raises(VehicleFormatError) as e:
        mavpin.load_vehicle(path)
    msg = str(e.value)
    assert "bad_slip.urdf" in msg and "front_left" in msg
    for w in words:
        assert w in msg, msg


def test_a_slipstream_needs_a_momentum_rotor(tmp_path):
    text = (URDF / "quad_tilt_wing.urdf").read_text().replace(
        '<mavpin:wing name="front_left" link="wing1"', '<mavpin:wing name="front_left" link="wing1" slipstream_rotor="rotor1"')
    text = text.replace('joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" '
                        'speed_max="1047.197" model="momentum" radius="0.127" pitch="0.119"',
                        'joint="rotor1_joint" spin="-1" k_thrust="3.8305e-06" k_drag="2.2518e-08" speed_min="0" '
                        'speed_max="1047.197"')
    path = tmp_path / "static_slip.urdf"
    path.write_text(text)
    with pytest.raises(VehicleFormatError, match='needs the induced velocity of a model="momentum" rotor'):
        mavpin.load_vehicle(path)


def test_planner_motor_limits_use_the_airflow_torque():
    """A plant with momentum rotors: its rotor torques equal κθ̇² in still air and follow the
    airflow in a climb, and the replay's motor check uses them: a current limit between the
    still-air and the climbing torque's current is broken only by the climbing state."""
    from optimal_control import load_plant
    from optimal_control.replay import _motor_violations

    plant = load_plant("quad_tilt_wing")
    assert plant.airflow_rotors
    v = plant.vehicle
    w = np.full(plant.n_rotors, 600.0)
    q = v.neutral()
    still, climb = np.zeros(v.model.nv), np.zeros(v.model.nv)
    climb[2] = 5.0  # 5 m/s up: axial inflow through the (vertical) rotors
    from mavpin.state import VehicleState

    torques = {}
    for name, vel in (("still", still), ("climb", climb)):
        s = VehicleState.from_pin(v, q, vel)
        torques[name] = np.array([float(x) for x in plant.rotor_torques_at(s.R_sb, s.p_sb, s.V_b, s.theta,
                                                                             s.theta_dot, w)])
    assert np.allclose(torques["still"], plant.rotor_torques(w), rtol=1e-12)
    assert np.all(torques["climb"] > 1.1 * torques["still"])
    k = plant.motors[0].torque_constant
    i_max = 0.5 * (torques["still"][0] + torques["climb"][0]) / k
    motors = tuple(replace(m, current_max=i_max, voltage_max=None) for m in plant.motors)
    limited = replace(plant, motors=motors)
    assert _motor_violations(limited, w, 0.0, q, still) == []
    broken = _motor_violations(limited, w, 0.0, q, climb)
    assert len(broken) == plant.n_rotors and "beyond" in broken[0]
