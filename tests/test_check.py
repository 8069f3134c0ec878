"""``mavpin check``: the report, the CLI entry points, and that a wrong closed form fails."""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

import mavpin
from mavpin.check import check_vehicle, perturbed
from mavpin.cli import check as check_command
from mavpin.dynamics.recursive import TreeDynamics
from random_vehicles import write_random_vehicles


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    # vehicle 1 of this seed has rotor bodies, tilt and arm joints, a frame rotor and motors
    paths = write_random_vehicles(tmp_path_factory.mktemp("rv_check"), 2, 10)
    return paths[1]


def _args(*argv):
    parser = argparse.ArgumentParser()
    check_command.add_arguments(parser)
    return parser.parse_args(list(argv))


def run_check(args) -> int:
    return check_command.run(args)


def test_report_covers_every_family_and_passes(path):
    vehicle = mavpin.load_vehicle(path)
    roles = {j.role for j in vehicle.joints}
    assert {"rotor", "tilt", "arm"} <= roles and vehicle.input_rotors
    report = check_vehicle(vehicle, samples=8, seed=1)
    fams = {r.family for r in report.rows}
    assert fams == {"forward: body acceleration", "forward: joint accelerations",
                    "hybrid: body acceleration", "hybrid: rotor motor torques", "hybrid: tilt torques",
                    "hybrid: arm torques", "inverse: body wrench residual",
                    "inverse: rotor motor torques", "inverse: tilt torques", "inverse: arm torques",
                    "voltages"}
    assert report.passed and all(r.samples == 8 for r in report.rows)
    assert max(r.max_rel for r in report.rows) < 1e-10
    d = report.as_dict()
    assert d["passed"] is True and len(d["rows"]) == 2 * len(fams)
    assert "PASSED" in report.table() and "voltages" in report.table()


@pytest.mark.parametrize("rel", [1e-6, 1e-8])
def test_perturbed_closed_form_fails(path, rel):
    report = check_vehicle(mavpin.load_vehicle(path), samples=4, seed=2, perturb=rel)
    failed = {r.family for r in report.rows if not r.passed}
    assert not report.passed and "forward: body acceleration" in failed
    # the body inertia does not enter the inverse-dynamics joint torques: those still agree
    assert "inverse: rotor motor torques" not in failed
    assert "FAILED" in report.table()


def test_perturb_callable_on_one_rotor_fails(path):
    """A wrong rotor thrust coefficient is caught by the torque and voltage families."""
    def wrong_rotor(tree: TreeDynamics) -> TreeDynamics:
        r0 = tree.rotors[0]
        rotors = (type(r0)(r0.name, r0.body, r0.column * (1 + 1e-7), r0.speed, r0.drag_moment,
                           r0.motor),) + tree.rotors[1:]
        return TreeDynamics(tree.bodies, tree.G_b, rotors, tree.gravity_world, tree.joint_motors)

    report = check_vehicle(mavpin.load_vehicle(path), samples=4, seed=3, perturb=wrong_rotor,
                           backends=("numpy",))
    assert not report.passed
    assert {r.backend for r in report.rows} == {"numpy"}


def test_perturbed_helper_scales_only_the_body_inertia(path):
    tree = TreeDynamics.from_vehicle(mavpin.load_vehicle(path))
    p = perturbed(tree, 0.5)
    np.testing.assert_allclose(p.G_b, 1.5 * tree.G_b)
    assert p.bodies == tree.bodies and p.rotors == tree.rotors


def test_run_check_exit_codes_and_json(path, capsys):
    assert run_check(_args(str(path), "--samples", "3", "--seed", "4")) == 0
    out = capsys.readouterr().out
    assert "PASSED" in out and "forward: body acceleration" in out
    assert run_check(_args(str(path), "--samples", "3", "--perturb", "1e-6")) == 1
    assert "FAILED" in capsys.readouterr().out
    assert run_check(_args(str(path), "--samples", "2", "--json", "--backend", "numpy")) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["passed"] and d["samples"] == 2 and {r["backend"] for r in d["rows"]} == {"numpy"}
    assert run_check(_args(str(path), "--samples", "2", "--rotors", "lumped")) == 0
    assert run_check(_args("quad_tilt_wing", "--samples", "2")) == 0
    assert "aerodynamics included (4 wing(s)" in capsys.readouterr().out
    assert run_check(_args("quad_tilt_wing", "--samples", "2", "--no-drag")) == 0
    assert "aerodynamics" not in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:  # argparse refuses it: exit code 2, one line
        _args(str(path), "--samples", "0")
    assert exc.value.code == 2
    assert "argument --samples: 0: must be at least 1" in capsys.readouterr().err
    with pytest.raises(ValueError, match="samples must be at least 1, got 0"):
        check_vehicle(mavpin.load_vehicle("phantom2"), samples=0)


def test_cli_check_subcommand(path, capsys):
    from mavpin.cli import main

    assert main(["check", str(path), "--samples", "2"]) == 0
    assert "PASSED" in capsys.readouterr().out
    assert main(["check", str(path), "--samples", "2", "--perturb", "1e-5"]) == 1
