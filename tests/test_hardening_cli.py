"""Hardening of simulate, trim, their statuses, the compile cache and the wingless closed form
(mavpin issue 11): bad numbers and paths are refused before any work with a message naming the
option, the value and what is allowed; a status never claims more than the run achieved."""
import json
import math
import os
import re
import sys

import casadi as ca
import numpy as np
import pytest

import mavpin
from mavpin.cli import main
from mavpin.description.registry import bundled_file
from mavpin import simulation
from mavpin.simulation import hover_initial_condition, simulate
from mavpin.steady_flight import trim
from mavpin.wrenches import hover

PHANTOM2 = bundled_file("phantom2").read_text()


def phantom2_variant(tmp_path, name, *replacements):
    """phantom2's URDF with ``(old, new)`` text replacements (each must match), in ``tmp_path``."""
    text = PHANTOM2
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    return path


ROTOR1_JOINT = '''<joint name="rotor1_joint" type="continuous">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="-0.175 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
  </joint>'''
LIMITED_ROTOR1_JOINT = '''<joint name="rotor1_joint" type="revolute">
    <parent link="base_link"/>
    <child link="rotor1"/>
    <origin xyz="-0.175 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.01" upper="0.01" effort="10" velocity="1"/>
  </joint>'''


@pytest.fixture
def limited_rotor(tmp_path):
    """phantom2 whose rotor1 is on a revolute joint limited to ±0.01 rad and 1 rad/s."""
    return phantom2_variant(tmp_path, "limited_rotor", (ROTOR1_JOINT, LIMITED_ROTOR1_JOINT))


@pytest.fixture
def weak_rotors(tmp_path):
    """phantom2 with a thrust coefficient 100 times too small to hover within speed_max."""
    return phantom2_variant(tmp_path, "weak", *[(f'name="rotor{i}" joint="rotor{i}_joint" spin="{s}" '
                                                 'k_thrust="3.8305e-06"',
                                                 f'name="rotor{i}" joint="rotor{i}_joint" spin="{s}" '
                                                 'k_thrust="3.8305e-08"')
                                                for i, s in zip(range(1, 5), (-1, 1, -1, 1))])


def cli(capsys, *args):
    """``mavpin ARGS`` in-process: ``(exit code, stdout, stderr)``; argparse exits are caught."""
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


# -- 1. numbers: clear errors, exit 2, nothing run ---------------------------------------------

@pytest.mark.parametrize("option,value", [("--duration", "-1"), ("--duration", "nan"),
                                          ("--duration", "inf"), ("--dt", "0"), ("--dt", "-0.01")])
def test_simulate_refuses_bad_times(capsys, option, value):
    code, out, err = cli(capsys, "simulate", "phantom2", option, value)
    assert code == 2 and out == ""
    assert "Traceback" not in err
    assert f"argument {option}: {value}: must be a finite number > 0 [s]" in err


def test_simulate_bounds_the_number_of_output_times(capsys):
    code, out, err = cli(capsys, "simulate", "phantom2", "--duration", "1e9", "--json")
    assert code == 2 and out == ""
    assert "--duration/--dt" in err and "1e+11 output times" in err
    assert "at most 1,000,000 are allowed" in err and simulation.MAX_OUTPUT_SAMPLES == 1_000_000
    # the library refuses the same before allocating anything
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    with pytest.raises(ValueError, match="at most 1,000,000"):
        simulate(veh, 1e9, speeds=[800.0] * 4, dt=0.01)


@pytest.mark.parametrize("value", ["nan", "-5", "inf"])
def test_trim_refuses_bad_speeds(capsys, value):
    code, out, err = cli(capsys, "trim", "phantom2", "--speed", value)
    assert code == 2 and out == "" and "Traceback" not in err
    assert f"argument --speed: {value}: the airspeed must be a finite number >= 0 [m/s]" in err


def test_climb_of_trim_is_an_angle_in_radians_below_90_degrees(capsys):
    code, out, err = cli(capsys, "trim", "phantom2", "--climb", "10")
    assert code == 2 and out == ""
    assert "argument --climb: 10: the climb angle of the flight path is in radians" in err
    assert "-1.5708 .. 1.5708 rad" in err
    assert "for 10 deg write 0.174533" in err  # the likely intent
    code, _, err = cli(capsys, "trim", "phantom2", "--climb", str(math.pi / 2))
    assert code == 2 and "strictly between -pi/2 and pi/2" in err
    code, _, err = cli(capsys, "simulate", "phantom2", "--climb", "0.1")
    assert code == 2 and "--climb 0.1: only meaningful with --trim V" in err


# -- 2. output paths: checked before the run, written files named -------------------------------

@pytest.mark.parametrize("option,name", [("--csv", "missing/out.csv"), ("--npz", "missing/out.npz"),
                                         ("--plot", "missing/out.png")])
def test_simulate_refuses_an_output_in_a_missing_folder_before_running(capsys, tmp_path, option, name):
    path = tmp_path / name
    code, out, err = cli(capsys, "simulate", "phantom2", "--duration", "0.05", option, str(path))
    assert code == 2 and out == ""  # no summary: nothing was simulated
    assert f"{option} {path}: the folder {str(path.parent)!r} does not exist" in err


def test_simulate_refuses_unwritable_and_folder_and_unknown_type_outputs(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    code, out, err = cli(capsys, "simulate", "phantom2", "--csv", str(blocker / "out.csv"))
    assert code == 2 and out == "" and "does not exist" in err  # a file is not a folder
    code, out, err = cli(capsys, "simulate", "phantom2", "--csv", str(tmp_path))
    assert code == 2 and out == "" and "is a directory; give a file name" in err
    code, out, err = cli(capsys, "simulate", "phantom2", "--plot", str(tmp_path / "p.xyz"))
    assert code == 2 and out == "" and "unsupported file type '.xyz'" in err and ".png" in err
    if os.path.isdir("/sys") and not _writable("/sys"):  # a folder even root cannot write in
        code, out, err = cli(capsys, "simulate", "phantom2", "--csv", "/sys/out.csv")
        assert code == 2 and out == "" and "--csv /sys/out.csv: cannot write this file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # the probes left nothing


def _writable(folder) -> bool:
    try:
        with open(os.path.join(folder, ".mavpin-probe"), "w"):
            pass
    except OSError:
        return False
    os.unlink(os.path.join(folder, ".mavpin-probe"))
    return True


def test_simulate_prints_the_files_it_writes(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    csv, npz, png = tmp_path / "t.csv", tmp_path / "t", tmp_path / "t.png"
    code, out, err = cli(capsys, "simulate", "phantom2", "--duration", "0.05", "--csv", str(csv),
                         "--npz", str(npz), "--plot", str(png))
    assert code == 0, err
    assert re.search(rf"wrote csv\s+{re.escape(str(csv))}\n", out)
    assert re.search(rf"wrote npz\s+{re.escape(str(npz))}\.npz\n", out)  # numpy adds .npz
    assert re.search(rf"wrote plot\s+{re.escape(str(png))}\n", out)
    assert csv.stat().st_size > 0 and (tmp_path / "t.npz").stat().st_size > 0 and png.stat().st_size > 0
    code, out, err = cli(capsys, "simulate", "phantom2", "--duration", "0.05", "--csv", str(csv), "--json")
    assert code == 0 and json.loads(out)["files"] == {"csv": str(csv)}


# -- 3. statuses ------------------------------------------------------------------------------

def test_simulate_fails_when_the_vehicle_cannot_hover(capsys, weak_rotors):
    code, out, err = cli(capsys, "simulate", str(weak_rotors), "--duration", "0.2", "--json")
    s = json.loads(out)
    assert code == 1
    assert s["integration_ok"] and not s["success"]
    assert any(v.startswith("hover not held: hover needs rotor speeds outside their limits")
               for v in s["violations"]), s["violations"]
    assert s["final_position"][2] < -0.1  # it falls: ½ g t² ≈ 0.2 m
    assert s["message"].startswith("integration reached the final time, but the run breaks a limit: ")


def test_simulate_fails_at_a_thousand_times_speed_max(capsys):
    w = str(1000 * 1047.197)
    code, out, err = cli(capsys, "simulate", "phantom2", "--rotors", "lumped", "--speeds", w, w, w, w,
                         "--duration", "0.01", "--dt", "0.005", "--json")
    s = json.loads(out)
    assert code == 1 and not s["success"] and s["integration_ok"]
    speed = [v for v in s["violations"] if " speed " in v]
    assert len(speed) == 4
    assert all(re.fullmatch(r"rotor\d: speed 1\.0472e\+06 rad/s outside its limits \[0, 1047\.2\] rad/s "
                            r"\(first at t = 0 s\)", v) for v in speed), speed
    # and the motors would need far more than their 12.6 V
    assert sum("motor voltage" in v and "beyond voltage_max 12.6 V" in v for v in s["violations"]) == 4


def test_simulate_reports_motor_saturation(tmp_path):
    veh = mavpin.load_vehicle("phantom2")  # voltage_max 12.6 V; hover needs 8.58 V
    ic = hover_initial_condition(veh)
    res = simulate(veh, 0.01, q0=ic["q0"], v0=ic["v0"], torques=50.0 * ic["torques"], dt=0.01)
    assert res.integration_ok and not res.success
    assert any("motor voltage" in v and "beyond voltage_max 12.6 V (saturation" in v
               for v in res.violations), res.violations
    ok = simulate(veh, 0.02, q0=ic["q0"], v0=ic["v0"], torques=ic["torques"], dt=0.01)
    assert ok.success and ok.violations == ()
    z = np.load(_npz(ok, tmp_path))
    assert bool(z["success"]) and bool(z["integration_ok"]) and z["violations"].size == 0


def _npz(res, tmp_path):
    res.to_npz(tmp_path / "r.npz")
    return tmp_path / "r.npz"


def test_failed_trim_has_no_derived_figures(capsys):
    code, out, err = cli(capsys, "trim", "quad_fixed_wing", "--speed", "1000", "--json")
    d = json.loads(out)
    assert code == 1 and not d["success"] and not d["feasible"]
    for key in ("power", "power_saved", "roll", "pitch", "angle_of_attack", "rotor_speeds",
                "joint_angles", "joint_torques", "residual", "voltages"):
        assert d[key] is None, key
    assert d["hover_power"] > 0  # a figure of the hover, which exists
    code, out, _ = cli(capsys, "trim", "quad_fixed_wing", "--speed", "1000")
    assert code == 1 and "NO TRIM" in out and "saved" not in out and "rotor speeds" not in out


def test_hover_infeasibility_names_a_speed_that_is_really_outside(weak_rotors):
    h = hover(mavpin.load_vehicle(weak_rotors))
    assert not h.feasible
    m = re.search(r"rotor '(rotor\d)' would need ([\d.]+) rad/s \(limits ([\d.]+)\.\.([\d.]+) rad/s\)",
                  h.message)
    assert m, h.message
    assert float(m.group(2)) == pytest.approx(800.16 * 10, rel=1e-3)  # k 100x smaller: 10x faster
    assert float(m.group(2)) > float(m.group(4))


def test_hover_that_needs_a_reversed_thrust_says_so(tmp_path):
    # every rotor's thrust points down (spins flipped): no speed holds the vehicle up
    flips = [(f'name="rotor{i}" joint="rotor{i}_joint" spin="{s}"',
              f'name="rotor{i}" joint="rotor{i}_joint" spin="{-s}"')
             for i, s in zip(range(1, 5), (-1, 1, -1, 1))]
    h = hover(mavpin.load_vehicle(phantom2_variant(tmp_path, "down", *flips)))
    assert not h.feasible
    assert "would need 0.0 rad/s" not in h.message
    assert len(re.findall(r"rotor 'rotor\d' would need a reversed thrust \(-6\.40\d*e\+05 rad\^2/s\^2",
                          h.message)) == 4, h.message
    assert "limits 0.0..1047.2 rad/s" in h.message
    # the centre of mass far outside the rotors: one rotor too fast, the opposite one reversed
    path = phantom2_variant(tmp_path, "offset", (
        '<origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="0.96"/>',
        '<origin xyz="0.5 0 0" rpy="0 0 0"/>\n      <mass value="0.96"/>'))
    h = hover(mavpin.load_vehicle(path))
    assert not h.feasible
    assert re.search(r"rotor 'rotor3' would need 2037\.\d rad/s \(limits 0\.0\.\.1047\.2 rad/s\)", h.message)
    assert re.search(r"rotor 'rotor1' would need a reversed thrust", h.message), h.message


# -- 4. rotor joint limits ----------------------------------------------------------------------

def test_trim_enforces_the_joint_limits_of_rotor_joints(capsys, limited_rotor):
    veh = mavpin.load_vehicle(limited_rotor)
    h = hover(veh)  # 800 rad/s needed, 1 rad/s allowed by the joint
    assert not h.feasible
    assert ("rotor 'rotor1' would need 800.2 rad/s (limits 0.0..1.0 rad/s: speed_max 1047.2, but its "
            "joint 'rotor1_joint' has <limit velocity=\"1\">)") in h.message, h.message
    r = trim(veh)
    assert not r.feasible and not r.success
    assert any("rotor1: its joint rotor1_joint only turns within [-0.01, 0.01] rad (less than one turn)"
               in v for v in r.violations), r.violations
    code, out, err = cli(capsys, "trim", str(limited_rotor), "--json")
    d = json.loads(out)
    assert code == 1 and not d["feasible"] and d["rotor_speeds"] is None
    assert any("rotor1_joint only turns within" in v for v in d["violations"]), d["violations"]


def test_forward_flight_trim_bounds_a_rotor_by_its_joint_velocity_limit(tmp_path):
    # a velocity limit (continuous joint, so it can spin) below the hover speed of 800 rad/s
    path = phantom2_variant(tmp_path, "slow_joint", (ROTOR1_JOINT, ROTOR1_JOINT.replace(
        '<axis xyz="0 0 -1"/>', '<axis xyz="0 0 -1"/>\n    <limit effort="10" velocity="700"/>')))
    veh = mavpin.load_vehicle(path, drag=False)
    r = trim(veh, 2.0, relax=False)
    assert not (r.success and r.feasible)
    r = trim(veh, 2.0)  # found only in the relaxed problem, with what it breaks
    assert r.success and not r.feasible and "no trim within the limits" in r.message
    assert r.violations == ('rotor1: speed 800.16 rad/s above the <limit velocity="700"> of its joint '
                            "rotor1_joint",), r.violations


def test_simulate_reports_rotor_joint_limits(capsys, limited_rotor):
    w = "800.16"
    code, out, err = cli(capsys, "simulate", str(limited_rotor), "--speeds", w, w, w, w,
                         "--duration", "0.05", "--json")
    s = json.loads(out)
    assert code == 1 and not s["success"] and s["integration_ok"]
    assert any(v.startswith("joint rotor1_joint: position") and "outside its <limit> [-0.01, 0.01]" in v
               for v in s["violations"]), s["violations"]
    assert any(re.match(r'joint rotor1_joint: velocity -?800\.16 beyond its <limit velocity="1"> '
                        r"\(first at t = 0 s\)", v) for v in s["violations"]), s["violations"]
    code, out, err = cli(capsys, "simulate", str(limited_rotor), "--duration", "0.05", "--json")
    s = json.loads(out)
    assert code == 1 and any(v.startswith("hover not held") for v in s["violations"])


# -- 5. compile cache -----------------------------------------------------------------------------

def _tiny(name="mavpin_hardening_twice", factor=2):
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [factor * x])


def _unwritable_cache_dirs(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    dirs = [blocker / "cache"]  # cannot be created: its parent is a file
    if os.path.isdir("/sys") and not _writable("/sys"):
        dirs.append("/sys")  # exists, and no one may write in it (EACCES/EROFS)
    return dirs


def test_unwritable_compile_cache_falls_back_before_compiling(tmp_path, monkeypatch, capsys):
    from optimal_control import compiled

    for d in _unwritable_cache_dirs(tmp_path):
        monkeypatch.setenv("MAVPIN_CACHE", str(d))
        compiled._fallback_dir.cache_clear()
        obj, ext = compiled.compile_object([_tiny()], f"hardening_{abs(hash(str(d)))}")
        assert float(ext["mavpin_hardening_twice"](3.0)) == 6.0
        assert not str(obj).startswith(str(d)) and obj.exists()
        lib = compiled.link_library([_tiny("mavpin_hardening_thrice", 3)], "hardening_link", [obj])
        assert lib.exists() and lib.parent == obj.parent
        err = capsys.readouterr().err
        assert err.count("mavpin: note: the compile cache") == 1, err
        assert f"the compile cache {d} cannot be written" in err and "temporary directory" in err


def test_read_only_compile_cache_is_still_read(tmp_path, monkeypatch, capsys):
    from optimal_control import compiled

    monkeypatch.setenv("MAVPIN_CACHE", str(tmp_path))
    compiled._fallback_dir.cache_clear()
    obj, _ = compiled.compile_object([_tiny()], "hardening_ro")
    assert obj.parent == tmp_path
    capsys.readouterr()
    monkeypatch.setattr(compiled, "_unwritable", lambda path: "Read-only file system")
    compiled._fallback_dir.cache_clear()
    obj2, ext = compiled.compile_object([_tiny()], "hardening_ro")
    assert obj2 == obj and float(ext["mavpin_hardening_twice"](2.0)) == 4.0
    assert capsys.readouterr().err == ""  # nothing compiled, nothing to note
    compiled._fallback_dir.cache_clear()


# -- 6. wingless closed form refuses what it cannot represent -------------------------------------

def test_wingless_closed_form_refuses_a_payload_joint(tmp_path):
    from mavpin.dynamics.closed_form import WinglessParams
    from mavpin.dynamics.recursive import TreeDynamics

    path = phantom2_variant(tmp_path, "payload", ('<mass value="0.96"/>', '<mass value="1.0"/>'), (
        "</robot>", '''<link name="payload"><inertial><origin xyz="0 0 -0.2"/><mass value="0.5"/>
    <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="payload_joint" type="revolute"><parent link="base_link"/><child link="payload"/>
    <origin xyz="0 0 -0.05"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="5"/>
  </joint>
</robot>'''))
    veh = mavpin.load_vehicle(path)
    assert veh.mass == pytest.approx(1.54)
    with pytest.raises(ValueError) as exc:
        WinglessParams.from_vehicle(veh)
    msg = str(exc.value)
    assert "joint 'payload_joint'" in msg and "carries no rotor" in msg and "0.5 kg" in msg
    assert "mavpin.dynamics.recursive.TreeDynamics" in msg
    TreeDynamics.from_vehicle(veh)  # the form it points to takes the vehicle
    # a vehicle whose joints are all rotors' is still accepted
    assert WinglessParams.from_vehicle(mavpin.load_vehicle("phantom2")).n_rotors == 4
