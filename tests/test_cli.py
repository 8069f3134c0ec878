"""The ``mavpin`` command line: list, info (tables and JSON), errors and help texts."""
import json
import subprocess
from pathlib import Path
import sys

import pytest

from mavpin.cli import main

BUNDLED = ["phantom2", "quad_x", "hexarotor", "octorotor", "tiltrotor", "quad_fixed_wing",
           "quad_tilt_wing", "quad_arm", "iris", "hector", "hextilt_flying_arm_5"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "mavpin.cli", *args], capture_output=True, text=True,
                          timeout=300)


def test_console_script_is_installed():
    """The console script next to this interpreter (not whatever ``mavpin`` is on ``PATH``)."""
    script = Path(sys.executable).with_name("mavpin")
    assert script.exists(), f"no console script at {script}: pip install the package"
    p = subprocess.run([str(script), "--help"], capture_output=True, text=True)
    assert p.returncode == 0
    for word in ("list", "info", "check", "plan", "reproduce", "simulate", "trim"):
        assert word in p.stdout


def test_list_names_every_bundled_vehicle(capsys):
    assert main(["list", "--json"]) == 0
    names = json.loads(capsys.readouterr().out)
    for n in BUNDLED:
        assert n in names


@pytest.mark.parametrize("name", ["iris", "hector", "hextilt_flying_arm_5"])
def test_info_shows_third_party_vehicles(name, capsys):
    assert main(["info", name]) == 0
    out = capsys.readouterr().out
    assert "rotor" in out and "hover" in out and "allocation" in out
    assert main(["info", name, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["name"] == name
    assert len(s["rotors"]) in (4, 6)
    assert s["hover"]["feasible"], s["hover"]["message"]
    assert s["mass"] > 0


def test_info_json_of_phantom2_has_the_table_4_1_values(capsys):
    assert main(["info", "phantom2", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert abs(s["mass"] - 1.0) < 1e-12
    assert s["allocation"]["rank"] == 4
    for r in s["rotors"]:
        assert abs(r["hover_speed"] - 800.16) < 0.01
        assert r["k_thrust"] == [3.8305e-6] * 3


def test_unknown_vehicle_is_a_clear_error():
    p = run("info", "no_such_vehicle")
    assert p.returncode == 2
    assert "no_such_vehicle" in p.stderr
    assert "mavpin list" in p.stderr or "phantom2" in p.stderr  # says what would be right
    assert "Traceback" not in p.stderr


def test_help_states_units_and_frames():
    p = run("info", "--help")
    assert p.returncode == 0
    assert "{b}" in p.stdout and "rad/s" in p.stdout


def test_check_passes_on_phantom2_and_fails_on_a_perturbed_closed_form(capsys):
    assert main(["check", "phantom2", "--samples", "5"]) == 0
    assert main(["check", "phantom2", "--samples", "5", "--perturb", "1e-6"]) != 0
    out = capsys.readouterr().out
    assert "FAIL" in out.upper()
