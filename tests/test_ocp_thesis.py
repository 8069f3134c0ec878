"""Thesis reproduction pieces and the command line, on small sizes (interpreted stage functions)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optimal_control.problem import yaw_pose
from optimal_control.thesis import POSITIONS, cases, initial_guess_study


@pytest.fixture(autouse=True)
def _interpreted(monkeypatch):
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")


def test_twelve_cases_and_rotation_convention():
    cs = cases()
    assert len(cs) == 12
    assert {c.yaw_deg for c in cs} == {90.0, 45.0, 0.0}
    assert [c.position for c in cs[:4]] == list(POSITIONS)
    assert cs[0].thesis == (0.0368, 45.1) and cs[9].thesis == (0.124, 135.0)
    # standard Rot(z, +90°): the body x axis points along world +y
    T = yaw_pose((0, 0, 0), np.pi / 2)
    assert np.allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0])
    p = cs[0].problem()
    assert np.allclose(p.final.pose[:3, 3], (7, 6, 5)) and np.allclose(p.final.twist, 0)
    assert np.allclose(p.initial.speeds, p.plant.hover_speeds())


def test_initial_guess_study_groups_optima():
    study = initial_guess_study(count=3, N=25, max_iter=150)  # N = 25: replays within 1e-3 m
    assert study["guesses"] == 3
    assert sum(o["count"] for o in study["optima"]) == study["converged"]
    assert study["converged"] >= 2  # the reference guess and the bent one without extra turn
    assert study["optima"][0]["objective_over_hover"] > 1.0
    assert study["spread_percent"] >= 0.0


def test_cli_plan_writes_outputs(tmp_path, capsys):
    from mavpin.cli import main

    csv = tmp_path / "plan.csv"
    rc = main(["plan", "--to", "1", "2", "1", "--yaw", "30", "--intervals", "20",
               "--json", "--csv", str(csv)])
    cap = capsys.readouterr()
    assert rc == 0 and "SUCCESS" in cap.err and f"wrote {csv}" in cap.err
    d = json.loads(cap.out)  # --json prints to stdout, as in every command
    assert d["success"] and d["verified_by_replay"] and d["failures"] == []
    assert d["status"] == "Solve_Succeeded" and d["N"] == 20
    assert d["replay"]["position_error_m"] <= 1e-3
    assert np.allclose(d["positions_m"][-1], [1, 2, 1], atol=1e-8)
    rows = np.loadtxt(csv, delimiter=",", skiprows=2)  # the trajectory CSV: '# {header}', names, then t, q (7), v (6), speeds (4)
    assert rows.shape == (21, 1 + 7 + 6 + 4)
    with open(csv, encoding="utf-8") as fh:
        fh.readline()  # '# {"schema": "mavpin.trajectory", ...}'
        head = fh.readline().strip().split(",")
    assert head[:4] == ["t [s]", "x [m]", "y [m]", "z [m]"] and head[-1] == "omega_rotor4 [rad/s]"
    assert np.allclose(rows[-1, 1:4], [1, 2, 1], atol=1e-8)


def test_cli_plan_checks_output_paths_before_solving(tmp_path, capsys):
    from mavpin.cli import main

    rc = main(["plan", "--csv", str(tmp_path / "missing" / "plan.csv")])
    err = capsys.readouterr().err
    assert rc == 2 and "does not exist" in err and "building" not in err


@pytest.mark.parametrize("argv, code", [
    (["plan", "--to", "1", "nan", "1"], 2),
    (["plan", "no_such_vehicle"], 2),
    (["plan", "--speed-max", "700", "--intervals", "10"], 1),
])
def test_cli_plan_refuses_or_reports(argv, code, capsys):
    from mavpin.cli import main

    assert main(argv) == code
    captured = capsys.readouterr()
    text = captured.out + captured.err
    assert ("error" in text) if code == 2 else ("NOT SOLVED" in text and "infeasible" in text)


def test_cli_plan_integrator_choice(tmp_path, capsys, monkeypatch):
    """`--integrator` selects the shooting scheme; both reach the target and nearly the same cost."""
    from mavpin.cli import main

    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")  # no compile for the SE(3) variant here
    costs = {}
    for integ in ("so3xr3-cayley-rk5", "se3-exp-rk4"):
        rc = main(["plan", "--to", "1", "2", "1", "--yaw", "30", "--intervals", "10",
                   "--integrator", integ, "--json", "--no-replay"])
        cap = capsys.readouterr()
        assert rc == 1 and "SOLVED (not replayed)" in cap.err  # not verified: no success exit
        d = json.loads(cap.out)
        assert d["success"] and not d["verified_by_replay"]
        assert np.allclose(d["positions_m"][-1], [1, 2, 1], atol=1e-8)
        costs[integ] = d["objective"]
    a, b = costs.values()
    assert abs(a - b) < 1e-4 * abs(a)  # two integrators of the same dynamics, h = 0.5 s (5e−6 seen)
    with pytest.raises(SystemExit):
        main(["plan", "--integrator", "euler"])
