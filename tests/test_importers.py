"""``mavpin import`` and :mod:`mavpin.importers`: each source format maps its parameters with the
documented unit and sign conventions, reports what it lacks, round-trips (import → load →
``mavpin info``) and gives the hover speeds and allocation matrix of a hand-written mavpin file
of the same vehicle to 1e-12; bad input is one line naming file, element and value.

The source files in tests/data/importers/ are written for these tests after each format's
schema (gym-pybullet-drones assets, PX4 SITL SDF models, RotorS xacro, eagle_mpc platform YAML);
the hand-written mavpin equivalents are in tests/data/importers/expected/.
"""
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import mavpin
from mavpin.cli import main
from mavpin.description.errors import VehicleFormatError
from mavpin.importers import detect_format, import_vehicle, read_source
from mavpin.wrenches import allocation_matrix, hover

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "importers"
EXPECTED = DATA / "expected"

CASES = {
    "pybullet-drones": ("cf2x.urdf", {}, "cf2x_mavpin.urdf"),
    "sdf": ("quad_sitl.sdf", {}, "quad_sitl_mavpin.urdf"),
    "xacro": ("hexa.xacro", {"xacro_args": {"namespace": "hexa"}}, "hexa_mavpin.urdf"),
    "eagle-mpc": ("hexacopter.yaml", {"urdf": DATA / "hexacopter.urdf"}, "hexacopter_mavpin.urdf"),
}


@pytest.fixture
def data(tmp_path):
    """A copy of the importer fixtures in a temporary folder (outputs are written beside them)."""
    d = tmp_path / "importers"
    shutil.copytree(DATA, d)
    return d


def _options(opts, d):
    return {k: (d / Path(v).name if k == "urdf" else v) for k, v in opts.items()}


def _same_vehicle(a, b):
    """Hover speeds and allocation matrix equal to 1e-12 (relative to their size)."""
    Aa, Ab = allocation_matrix(a), allocation_matrix(b)
    assert Aa.shape == Ab.shape
    np.testing.assert_allclose(Aa, Ab, rtol=0, atol=1e-12 * np.abs(Ab).max())
    ha, hb = hover(a), hover(b)
    assert ha.feasible and hb.feasible, (ha.message, hb.message)
    np.testing.assert_allclose(ha.speeds, hb.speeds, rtol=1e-12, atol=0)


@pytest.mark.parametrize("fmt", sorted(CASES))
@pytest.mark.parametrize("suffix", [".toml", ".urdf"])
def test_import_matches_hand_written_file(fmt, suffix, data, capsys):
    source, opts, expected = CASES[fmt]
    assert detect_format(data / source) == fmt
    out = data / f"imported{suffix}"
    imp, files = import_vehicle(data / source, out, **_options(opts, data))
    assert files[-1] == out and all(f.is_file() for f in files)
    _same_vehicle(mavpin.load_vehicle(out), mavpin.load_vehicle(EXPECTED / expected))
    # the report is in the output file, as comments
    text = out.read_text()
    assert "missing in the source (not invented):" in text and imp.report.format in text
    # `mavpin info` runs on it
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "hover feasible" in printed and f"rotors    {len(imp.sections['rotor'])}" in printed


def test_gazebo_urdf_from_expanded_xacro(data):
    """A RotorS URDF (what `xacro` writes) imports as a sidecar naming it, rotors by joint."""
    from lxml import etree

    from mavpin.importers import xacro

    root, _ = xacro.expand(data / "hexa.xacro", {"namespace": "hexa"})
    (data / "hexa_expanded.urdf").write_text(etree.tostring(root, encoding="unicode"))
    assert detect_format(data / "hexa_expanded.urdf") == "gazebo-urdf"
    imp, files = import_vehicle(data / "hexa_expanded.urdf", data / "hexa.toml")
    assert files == [data / "hexa.toml"] and 'urdf = "hexa_expanded.urdf"' in files[0].read_text()
    _same_vehicle(mavpin.load_vehicle(files[0]), mavpin.load_vehicle(EXPECTED / "hexa_mavpin.urdf"))


def test_px4_sdf_without_the_camera_is_the_bundled_iris(data):
    """The SITL-style SDF minus its camera is PX4's iris: the same vehicle as the bundled, hand-written
    urdf/iris.toml on example-robot-data's iris.urdf (masses, rotor poses, spins, constants)."""
    text = (data / "quad_sitl.sdf").read_text()
    start, end = text.index("    <link name='camera_link'>"), text.index("    <link name='rotor_0'>")
    (data / "iris_like.sdf").write_text(text[:start] + text[end:])
    out = import_vehicle(data / "iris_like.sdf", data / "iris_like.urdf")[1][-1]
    _same_vehicle(mavpin.load_vehicle(out), mavpin.load_vehicle("iris"))


def test_gazebo_direction_follows_the_joint_axis(data):
    """A rotor joint about -z turns the other way for the same turningDirection: direction flips,
    the rotor axis (joint axis x direction), the thrust and the allocation stay."""
    text = (data / "quad_sitl.sdf").read_text()
    i = text.index("<joint name='rotor_0_joint'")
    j = text.index("<xyz>0 0 1</xyz>", i)
    (data / "flipped.sdf").write_text(text[:j] + "<xyz>0 0 -1</xyz>" + text[j + len("<xyz>0 0 1</xyz>"):])
    imp = read_source(data / "flipped.sdf")
    assert (imp.sections["rotor"][0]["direction"], imp.sections["rotor"][0]["spin"]) == (-1, 1)
    a = mavpin.load_vehicle(import_vehicle(data / "flipped.sdf", data / "flipped.urdf")[1][-1])
    _same_vehicle(a, mavpin.load_vehicle(EXPECTED / "quad_sitl_mavpin.urdf"))


def _mapped_sources(imp):
    return " ".join(m.source for m in imp.report.mapped)


def _skipped(imp):
    return " ".join(k for k, _, _ in imp.report.not_mapped)


def test_pybullet_units_signs_and_report(data):
    imp = read_source(data / "cf2x.urdf")
    rpm = 2 * math.pi / 60
    rotors = imp.sections["rotor"]
    assert [r["k_thrust"] for r in rotors] == [3.16e-10 / rpm ** 2] * 4      # N/RPM^2 -> N s^2/rad^2
    assert [r["k_drag"] for r in rotors] == [7.94e-12 / rpm ** 2] * 4
    assert rotors[0]["speed_max"] == pytest.approx(math.sqrt(2.25 * 9.8 * 0.027 / (4 * 3.16e-10)) * rpm,
                                                   rel=1e-15)
    assert [r["spin"] for r in rotors] == [1, -1, 1, -1]
    assert [r["link"] for r in rotors] == ["prop0_link", "prop1_link", "prop2_link", "prop3_link"]
    assert imp.sections["vehicle"] == {"gravity": 9.8}
    for key in ("kf", "km", "thrust2weight"):
        assert key in _mapped_sources(imp)
    for key in ("arm", "max_speed_kmh", "gnd_eff_coeff", "prop_radius", "drag_coeff_xy", "drag_coeff_z",
                "dw_coeff_1", "dw_coeff_2", "dw_coeff_3"):
        assert key in _skipped(imp).split(), key
    assert any(k.startswith("motor") for k, _ in imp.report.missing)


def test_pybullet_racer_reverses_the_yaw_moments(data):
    std = read_source(data / "cf2x.urdf")
    racer = read_source(data / "cf2x.urdf", drone_model="racer")
    assert [r["spin"] for r in racer.sections["rotor"]] == [-1, 1, -1, 1]
    a = import_vehicle(data / "cf2x.urdf", data / "a.urdf")[1][0]
    b = import_vehicle(data / "cf2x.urdf", data / "b.urdf", drone_model="racer")[1][0]
    Aa, Ab = allocation_matrix(mavpin.load_vehicle(a)), allocation_matrix(mavpin.load_vehicle(b))
    np.testing.assert_allclose(Aa[2], -Ab[2], atol=1e-20)   # yaw moment row reversed
    np.testing.assert_allclose(Aa[3:], Ab[3:], atol=1e-20)  # thrusts unchanged
    assert std.report.notes == [] and racer.report.notes == []


def test_gazebo_maps_every_plugin_parameter(data):
    imp = read_source(data / "quad_sitl.sdf")
    mapped, skipped = _mapped_sources(imp), _skipped(imp)
    for key in ("motorConstant", "momentConstant", "maxRotVelocity", "turningDirection", "motorNumber",
                "jointName"):
        assert key in mapped, key
    for key in ("rotorDragCoefficient", "rollingMomentCoefficient", "timeConstantUp", "timeConstantDown",
                "rotorVelocitySlowdownSim"):
        assert key in skipped, key
    rotors = imp.sections["rotor"]
    assert [r["name"] for r in rotors] == ["front_right", "back_left", "front_left", "back_right"]
    assert [(r["direction"], r["spin"]) for r in rotors] == [(1, 1), (1, 1), (-1, -1), (-1, -1)]
    assert rotors[0]["k_drag"] == 0.06 * 5.84e-06 and rotors[0]["speed_max"] == 1100.0
    assert "include gps0" in skipped                    # the included GPS model's mass is missing
    assert any("written as fixed" in n for n in imp.report.notes)


def test_eagle_mpc_maps_poses_coefficients_and_limits(data):
    imp = read_source(data / "hexacopter.yaml", urdf=data / "hexacopter.urdf")
    r0 = imp.sections["rotor"][0]
    assert r0["k_thrust"] == 4.138394792004922e-06 and r0["k_drag"] == 6.991478005829954e-08
    assert r0["speed_max"] == math.sqrt(20.6991 / 4.138394792004922e-06)
    assert r0["speed_min"] == math.sqrt(0.1 / 4.138394792004922e-06)
    assert r0["xyz"] == [0.1602147, 0.0925, 0.0] and r0["rpy"][2] == pytest.approx(math.pi / 6, abs=2e-6)
    assert [r["spin"] for r in imp.sections["rotor"]] == [1, -1, 1, -1, 1, -1]
    # eagle_mpc's own allocation column: n = R e_z, moment p x n + spin_direction cm/cf n (per unit thrust)
    v = mavpin.load_vehicle(import_vehicle(data / "hexacopter.yaml", data / "h.toml",
                                           urdf=data / "hexacopter.urdf")[1][-1])
    A = allocation_matrix(v) / 4.138394792004922e-06
    n = np.array([0.0, 0.0, 1.0])
    p = np.array([0.1602147, 0.0925, 0.0])
    np.testing.assert_allclose(A[:, 0], np.r_[np.cross(p, n) - 6.991478005829954e-08 / 4.138394792004922e-06 * n,
                                              n], atol=1e-12)
    for key in ("cf", "cm", "max_thrust", "min_thrust", "translation", "spin_direction"):
        assert key in _mapped_sources(imp), key


def test_sidecar_names_the_source_urdf_and_lists_what_is_missing(data, capsys):
    out = data / "out" / "cf.toml"
    out.parent.mkdir()
    assert main(["import", str(data / "cf2x.urdf"), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    text = out.read_text()
    assert 'urdf = "../cf2x.urdf"' in text
    assert re.search(r"^#   vehicle.air_density: not in the source", text, re.M)
    assert "missing in the source (not invented):" in printed and f"wrote {out}" in printed
    assert "loaded: cf2, 4 rotors" in printed


def test_sdf_toml_output_writes_the_generated_urdf_beside_it(data, capsys):
    assert main(["import", str(data / "quad_sitl.sdf"), "-o", str(data / "sitl.toml")]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {data / 'sitl.urdf'}" in printed and f"wrote {data / 'sitl.toml'}" in printed
    assert 'urdf = "sitl.urdf"' in (data / "sitl.toml").read_text()


def test_import_help_states_units_and_frames(capsys):
    with pytest.raises(SystemExit):
        main(["import", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "rad/s" in text and "N s^2/rad^2" in text and "{b}" in text and "RPM" in text


# --- bad input: one line, naming file, element and value ---------------------------------------
BAD = [
    ("cf2x.urdf", 'kf="3.16e-10"', 'kf="3.16e-1O"', [], ["cf2x.urdf", "<properties>", "3.16e-1O", "not a number"]),
    ("cf2x.urdf", 'kf="3.16e-10" ', "", [], ["cf2x.urdf", "<properties>", "kf is missing"]),
    ("quad_sitl.sdf", "<turningDirection>cw<", "<turningDirection>clockwise<", [],
     ["quad_sitl.sdf", "front_left_motor_model", 'turningDirection "clockwise" must be cw or ccw']),
    ("quad_sitl.sdf", "<jointName>rotor_3_joint<", "<jointName>rotor_9_joint<", [],
     ["quad_sitl.sdf", "back_right_motor_model", "rotor_9_joint", "is not a joint of the model"]),
    ("quad_sitl.sdf", "<sdf version='1.6'>",
     "<!DOCTYPE sdf [<!ENTITY x SYSTEM 'file:///etc/passwd'>]>\n<sdf version='1.6'>", [],
     ["quad_sitl.sdf", "not allowed"]),
    ("quad_sitl.sdf", "<motorConstant>5.84e-06</motorConstant>", "<motorConstant>-5.84e-06</motorConstant>", [],
     ["quad_sitl.sdf", "motorConstant=-5.84e-06 must be > 0"]),
    ("hexacopter.yaml", "  cf: 4.138394792004922e-06\n", "", ["--urdf", "hexacopter.urdf"],
     ["hexacopter.yaml", "platform", "key cf is missing"]),
    ("hexacopter.yaml", "  n_rotors: 6\n", "  n_rotors: &n 6\n  again: *n\n", ["--urdf", "hexacopter.urdf"],
     ["hexacopter.yaml", "anchors"]),
    ("hexacopter.yaml", 'base_link_name: "hexacopter__base_link"', 'base_link_name: "base"',
     ["--urdf", "hexacopter.urdf"], ["hexacopter.yaml", '"base" is not a link of hexacopter.urdf']),
    ("hexacopter.yaml", "spin_direction: [1]\n\n    - translation: [0.0, -0.185",
     "spin_direction: [2]\n\n    - translation: [0.0, -0.185", ["--urdf", "hexacopter.urdf"],
     ["hexacopter.yaml", "$rotors[3]", "spin_direction [2] must be [1] or [-1]"]),
    ("hexacopter.yaml", "", "", [], ["hexacopter.yaml", "--urdf FILE"]),
    ("hexa.xacro", "", "", [], ["hexa.xacro", "$(arg namespace)", "--xacro-arg namespace=VALUE"]),
    ("hexa.xacro", 'value="${sqrt(3) / 2}"', 'value="${__import__(\'os\').system(\'true\')}"',
     ["--xacro-arg", "namespace=h"], ["hexa.xacro", "<xacro:property>", "does not evaluate"]),
    ("hexa.xacro", 'value="${sqrt(3) / 2}"', 'value="${10 ** 10 ** 10}"', ["--xacro-arg", "namespace=h"],
     ["hexa.xacro", "exponents above 64"]),
    ("hexa.xacro", 'value="${sqrt(3) / 2}"', 'value="${\'x\' * 1000000000}"', ["--xacro-arg", "namespace=h"],
     ["hexa.xacro", "only + joins strings"]),
    ("hexa.xacro", '<xacro:property name="sin30" value="0.5"/>',
     '<xacro:macro name="loop" params=""><link name="a"/><xacro:loop/><xacro:loop/></xacro:macro><xacro:loop/>',
     ["--xacro-arg", "namespace=h"], ["hexa.xacro", "too many elements or nests macros too deeply"]),
    ("hexacopter.yaml", "  n_rotors: 6\n", "  n_rotors: " + "9" * 5000 + "\n", ["--urdf", "hexacopter.urdf"],
     ["hexacopter.yaml", "cannot read a value"]),
    ("hexa.xacro", '<xacro:property name="sin30" value="0.5"/>', '<xacro:call macro="x"/>',
     ["--xacro-arg", "namespace=h"], ["hexa.xacro", "<xacro:call>", "not supported"]),
]


@pytest.mark.parametrize("source, old, new, extra, words", BAD, ids=[f"{b[0]}-{i}" for i, b in enumerate(BAD)])
def test_bad_input_is_one_line_naming_file_element_value(source, old, new, extra, words, data, capsys):
    path = data / source
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    extra = [str(data / e) if e.endswith(".urdf") else e for e in extra]
    rc = main(["import", str(path), "-o", str(data / "out.toml"), *extra])
    err = capsys.readouterr().err
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavpin import: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in err and not (data / "out.toml").exists()


def test_xacro_includes_stay_inside_the_folder(data, capsys):
    (data.parent / "outside.xacro").write_text('<robot xmlns:xacro="http://ros.org/wiki/xacro"/>')
    (data / "link.xacro").symlink_to(data.parent / "outside.xacro")
    path = data / "hexa.xacro"
    text = path.read_text().replace("$(find hexa_description)/urdf/multirotor_macros.xacro", "link.xacro")
    path.write_text(text)
    assert main(["import", str(path), "-o", str(data / "o.urdf"), "--xacro-arg", "namespace=h"]) == 2
    assert "must be inside the imported file's folder" in capsys.readouterr().err


def test_bad_input_does_not_echo_file_content(data, capsys):
    secret = "SECRET-CONTENT-" * 20
    (data / "junk.urdf").write_text(f"<robot name='x'><link name='a'/><!-- {secret} --><foo>{secret}</foo></robot>")
    assert main(["import", str(data / "junk.urdf"), "-o", str(data / "o.toml")]) == 2
    err = capsys.readouterr().err
    assert "no format to import found" in err and "SECRET" not in err


def test_oversized_and_missing_files_are_refused(data, capsys):
    big = data / "big.sdf"
    with open(big, "wb") as fh:
        fh.write(b"<sdf>" + b" " * (16 * 2**20) + b"</sdf>")
    assert main(["import", str(big), "-o", str(data / "o.urdf")]) == 2
    assert "larger than 16 MiB" in capsys.readouterr().err
    assert main(["import", str(data / "nope.sdf"), "-o", str(data / "o.urdf")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_output_never_overwrites_the_source(data, capsys):
    src = data / "cf2x.urdf"
    before = src.read_bytes()
    assert main(["import", str(src), "-o", str(src)]) == 2
    assert "overwrite the source" in capsys.readouterr().err and src.read_bytes() == before


def test_options_for_another_format_are_refused(data, capsys):
    assert main(["import", str(data / "quad_sitl.sdf"), "-o", str(data / "o.urdf"),
                 "--urdf", str(data / "hexacopter.urdf")]) == 2
    assert "--urdf is for eagle_mpc platform files" in capsys.readouterr().err
    with pytest.raises(VehicleFormatError, match="--drone-model is for gym-pybullet-drones"):
        read_source(data / "quad_sitl.sdf", drone_model="racer")


# --- every documented command runs -------------------------------------------------------------
def _doc_commands(text):
    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        cmds += [line.split("#")[0].strip() for line in block.splitlines()
                 if line.strip().startswith("mavpin ")]
    return cmds


DOC = (ROOT / "docs" / "importers.md").read_text()
README_IMPORTS = re.findall(r"`(mavpin import [^`]+)`", (ROOT / "README.md").read_text())


def _run_in(folder, cmd, monkeypatch, capsys):
    monkeypatch.chdir(folder)
    assert cmd.startswith("mavpin ")
    rc = main(cmd.split()[1:])
    out = capsys.readouterr()
    assert rc == 0, f"{cmd}: {out.err}"
    assert out.out.strip(), cmd


def test_documented_commands_run(data, monkeypatch, capsys):
    """docs/importers.md's commands, in order, in one folder holding the test fixtures."""
    cmds = _doc_commands(DOC)
    assert len(cmds) >= 5
    for cmd in cmds:
        _run_in(data, cmd, monkeypatch, capsys)


@pytest.mark.parametrize("cmd", README_IMPORTS)
def test_readme_import_commands_run(cmd, data, monkeypatch, capsys):
    _run_in(data, cmd, monkeypatch, capsys)


def test_docs_list_commands_for_every_format():
    cmds = " ".join(_doc_commands(DOC))
    for source, _, _ in CASES.values():
        assert source in cmds, source
    assert README_IMPORTS, "README mentions mavpin import"


def test_console_command_is_registered():
    p = subprocess.run([sys.executable, "-m", "mavpin.cli", "--help"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0 and "import" in p.stdout
