"""The ``mavpin`` command line: the command registry, list, info (tables and JSON), errors and
help texts. Subprocesses run ``sys.executable -m mavpin.cli`` or the console script next to
``sys.executable``, with a ``PATH`` that does not hold the virtual environment (hermetic)."""
import json
import os
import subprocess
from importlib.metadata import EntryPoint
from pathlib import Path
import sys

import pytest

from mavpin.cli import ORDER, CommandLoadError, load_commands, main

BUNDLED = ["phantom2", "quad_x", "hexarotor", "octorotor", "tiltrotor", "quad_fixed_wing",
           "quad_tilt_wing", "quad_arm", "iris", "hector", "hextilt_flying_arm_5"]


COMMANDS = ["list", "info", "check", "simulate", "trim", "fly", "view", "import", "plan", "reproduce", "sweep"]
SCRIPT = Path(sys.executable).with_name("mavpin")  # not whatever ``mavpin`` is on PATH


def _env(**extra):
    """The environment of the subprocesses: no virtual environment on ``PATH``."""
    return dict(os.environ, PATH=os.defpath, **extra)


def run(*args):
    return subprocess.run([sys.executable, "-m", "mavpin.cli", *args], capture_output=True, text=True,
                          timeout=300, env=_env())


def console(*args, **env):
    assert SCRIPT.exists(), f"no console script at {SCRIPT}: pip install the package"
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True, timeout=300,
                          env=_env(**env))


def test_console_script_lists_every_command_in_the_documented_order():
    p = console("--help")
    assert p.returncode == 0, p.stderr
    listed = [line.split()[0] for line in p.stdout.split("COMMAND\n", 1)[1].splitlines()
              if line.startswith("    ") and not line.startswith("     ")]
    assert listed == COMMANDS == list(ORDER)


def test_every_registered_command_is_one_module_with_the_interface():
    modules = load_commands()
    assert [m.NAME for m in modules] == COMMANDS  # none vanished, none added unnoticed
    for m in modules:
        assert isinstance(m.HELP, str) and m.HELP and callable(m.add_arguments) and callable(m.run)
    # the optimal-control commands are registered the same way, from their own package
    assert [m.__name__ for m in modules][-3:] == ["optimal_control.cli.plan", "optimal_control.cli.reproduce",
                                                  "optimal_control.cli.sweep"]
    assert not any(m.__name__.startswith("optimal_control") for m in modules[:-3])


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_answers_help_through_the_console_script(command):
    p = console(command, "--help")
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"usage: mavpin {command}") and "{s}" in p.stdout and "{b}" in p.stdout


def _entry(name, value):
    return EntryPoint(name=name, value=value, group="mavpin.commands")


def test_a_broken_command_module_is_a_one_line_error_not_a_stub():
    good = _entry("list", "mavpin.cli.list_cmd")
    with pytest.raises(CommandLoadError, match=r"command 'plan' \(no_such_package\.plan\) cannot be "
                                               r"loaded: ModuleNotFoundError: No module named 'no_such_package'"):
        load_commands([good, _entry("plan", "no_such_package.plan")])
    with pytest.raises(CommandLoadError, match="lacks NAME, HELP, add_arguments, run of the command interface"):
        load_commands([good, _entry("json", "json")])
    with pytest.raises(CommandLoadError, match="its NAME is 'info', not 'list'"):
        load_commands([_entry("list", "mavpin.cli.info")])
    with pytest.raises(CommandLoadError, match="registered twice"):
        load_commands([good, good])
    with pytest.raises(CommandLoadError, match="no commands are registered"):
        load_commands([])


def test_a_broken_installed_command_stops_the_console_script_with_one_line(tmp_path):
    """A distribution registering a command whose module is missing: every invocation says so in
    one line (exit 2); the command neither vanishes nor answers as 'unavailable'."""
    dist = tmp_path / "broken_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[mavpin.commands]\nfly = broken_plugin.fly\n")
    for argv in (["list"], ["fly", "--help"], ["--help"]):
        p = console(*argv, PYTHONPATH=str(tmp_path))
        assert p.returncode == 2, (argv, p.stdout, p.stderr)
        assert p.stdout == "" and "Traceback" not in p.stderr
        assert p.stderr == ("mavpin: error: command 'fly' (broken_plugin.fly) cannot be loaded: "
                            "ModuleNotFoundError: No module named 'broken_plugin'\n")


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


# -- the library functions behind the commands ------------------------------------------------

def test_info_prints_the_library_summary(capsys):
    from mavpin import load_vehicle
    from mavpin.summary import vehicle_summary

    s = vehicle_summary(load_vehicle("quad_tilt_wing", rotors="lumped"))
    assert main(["info", "quad_tilt_wing", "--rotors", "lumped", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(s))
    assert s["rotor_mode"] == "lumped" and len(s["wings"]) == 4 and s["hover"]["feasible"]


def test_held_inputs_of_simulate_refuse_what_cannot_be_held():
    import numpy as np

    from mavpin import load_vehicle
    from mavpin.held_inputs import held_inputs

    veh = load_vehicle("phantom2", rotors="lumped")
    with pytest.raises(ValueError, match="not both"):
        held_inputs(veh, speeds=[800.0] * 4, trim_speed=1.0)
    with pytest.raises(ValueError, match=r"a climb angle \(0.1 rad\) needs a trim speed"):
        held_inputs(veh, climb=0.1)
    with pytest.raises(ValueError, match="speeds has 3 entries"):
        held_inputs(veh, speeds=[800.0] * 3)
    h = held_inputs(veh)  # the hover: every rotor is an input in lumped mode
    assert h.violations == () and h.warnings == ()
    np.testing.assert_allclose(h.speeds, 800.16, atol=0.01)
    np.testing.assert_array_equal(h.v0, np.zeros(veh.model.nv))
    w = held_inputs(veh, speeds=[700.0, 800.0, 900.0, 1000.0])
    np.testing.assert_array_equal(w.speeds, [700.0, 800.0, 900.0, 1000.0])


def test_refusals_and_warnings_are_one_printable_bounded_line(capsys):
    from mavpin.cli.common import MESSAGE_LIMIT, refuse, warn

    assert refuse("x", "first\nsecond \x1b[31m\n\n") == 2
    warn("x", "w" * (3 * MESSAGE_LIMIT))
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "mavpin x: error: first; second \\x1b[31m"
    assert err[1].endswith("...") and len(err[1]) == len("mavpin x: warning: ") + MESSAGE_LIMIT
    assert len(err) == 2
