"""The trajectory files of the command line: ``mavpin plan --npz/--csv`` writes the plan's
:class:`mavpin.trajectory.Trajectory`, ``mavpin simulate --plan FILE.npz`` replays it. Subprocesses
run ``python -m mavpin.cli`` with ``MAVPIN_OCP_INTERPRETED=1`` (no compile) in a temporary folder."""
import csv
import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from mavpin.trajectory import Trajectory

N, DURATION = 10, 2.0
REPLAY_STEP = DURATION / (N * 10)  # the plan replay's step (10 substeps per interval)


def cli(*args, cwd):
    env = dict(os.environ, PATH=os.defpath, MAVPIN_OCP_INTERPRETED="1")
    return subprocess.run([sys.executable, "-m", "mavpin.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=300, env=env, cwd=cwd)


@pytest.fixture(scope="module")
def plan_files(tmp_path_factory):
    """A small phantom2 plan written as npz (without the suffix: it is appended) and csv."""
    d = tmp_path_factory.mktemp("plan")
    p = cli("plan", "phantom2", "--to", 1, 0, 0.5, "--yaw", 0, "--duration", DURATION, "--intervals", N,
            "--npz", d / "plan", "--csv", d / "plan.csv", "--json", cwd=d)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)  # --json: the document alone on stdout
    assert doc["files"] == {"csv": str(d / "plan.csv"), "npz": str(d / "plan.npz")}
    assert f"wrote {d / 'plan.npz'}" in p.stderr and f"wrote {d / 'plan.csv'}" in p.stderr
    return d, doc


def test_plan_npz_replayed_by_simulate_ends_at_the_plan_replay(plan_files):
    d, doc = plan_files
    traj = Trajectory.from_npz(d / "plan.npz")
    assert traj.K == N + 1 and traj.meta["source"] == "plan" and traj.meta["vehicle"] == "phantom2"
    np.testing.assert_allclose(traj.q[:, :3], doc["positions_m"], atol=0)
    p = cli("simulate", "--plan", d / "plan.npz", "--dt", REPLAY_STEP, "--json", cwd=d)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["vehicle"] == "phantom2" and s["final_time"] == pytest.approx(DURATION, abs=1e-12)
    # same inputs, same steps, same initial state: the plan's own replay, to 1e-6 m
    assert np.linalg.norm(np.subtract(s["final_position"], doc["replay"]["final_position_m"])) <= 1e-6
    diff = s["plan"]["final_difference"]
    assert s["plan"]["file"] == str(d / "plan.npz")
    assert diff["position_m"] == pytest.approx(doc["replay"]["position_error_m"], abs=1e-6)
    assert diff["rotation_rad"] <= 1e-3 and diff["joint_positions"] is None
    # the table names the differences and their units
    p = cli("simulate", "phantom2", "--plan", d / "plan.npz", "--dt", REPLAY_STEP, cwd=d)
    assert p.returncode == 0, p.stderr
    assert "plan end |dp|" in p.stdout and "m, replay end - last sample, in {s}" in p.stdout


def test_plan_csv_is_the_simulation_format_with_units(plan_files, tmp_path):
    d, _ = plan_files
    with open(d / "plan.csv", encoding="utf-8") as fh:
        assert fh.readline().startswith("# {")  # the schema header line
        rows = list(csv.reader(fh))
    head = rows[0]
    assert head[:8] == ["t [s]", "x [m]", "y [m]", "z [m]", "qx", "qy", "qz", "qw"]
    assert head[8:14] == ["vx_b [m/s]", "vy_b [m/s]", "vz_b [m/s]", "wx_b [rad/s]", "wy_b [rad/s]",
                          "wz_b [rad/s]"]
    assert head[14:] == [f"omega_rotor{i} [rad/s]" for i in range(1, 5)]
    assert np.array(rows[1:], dtype=float).shape == (N + 1, 18)
    # a simulation's CSV starts with the same headers
    p = cli("simulate", "phantom2", "--rotors", "lumped", "--duration", 0.05, "--csv", tmp_path / "s.csv",
            cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    with open(tmp_path / "s.csv", encoding="utf-8") as fh:
        fh.readline()
        assert next(csv.reader(fh))[:18] == head


@pytest.mark.parametrize("content", [b"secret words, not an archive\n", b"PK\x03\x04broken zip"])
def test_a_bad_plan_file_is_one_line_and_exit_2(tmp_path, content):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(content)
    p = cli("simulate", "--plan", bad, cwd=tmp_path)
    assert p.returncode == 2 and p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mavpin simulate: error: --plan: ")
    assert str(bad) in lines[0] and "Traceback" not in p.stderr and "secret" not in p.stderr


def test_a_missing_plan_file_is_one_line(tmp_path):
    p = cli("simulate", "--plan", tmp_path / "none.npz", cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip() == f"mavpin simulate: error: --plan: {tmp_path / 'none.npz'}: no such file"


@pytest.mark.parametrize("extra, other", [(["--speeds", "1", "2", "3", "4"], "--speeds"),
                                          (["--trim", "5"], "--trim"), (["--hover"], "--hover"),
                                          (["--duration", "3"], "--duration"),
                                          (["--climb", "0.1"], "--climb")])
def test_plan_conflicts_with_the_held_inputs_and_the_duration(plan_files, extra, other):
    d, _ = plan_files
    p = cli("simulate", "phantom2", "--plan", d / "plan.npz", *extra, cwd=d)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("mavpin simulate: error: argument ")
    assert other in last and "--plan" in last


def test_simulate_still_needs_a_vehicle_without_plan(tmp_path):
    p = cli("simulate", cwd=tmp_path)
    assert p.returncode == 2 and "required: vehicle" in p.stderr


def test_plan_checks_the_npz_path_before_solving(tmp_path):
    p = cli("plan", "--npz", tmp_path / "missing" / "plan.npz", cwd=tmp_path)
    assert p.returncode == 2 and "--npz" in p.stderr and "does not exist" in p.stderr
    assert "building" not in p.stderr


def test_trajectory_is_exported_lazily():
    code = ("import sys, mavpin; assert 'mavpin.trajectory' not in sys.modules; "
            "from mavpin import Trajectory; import mavpin.trajectory as t; "
            "assert Trajectory is t.Trajectory and 'Trajectory' in dir(mavpin)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr


@pytest.mark.parametrize("doc, lang", [("optimal-control.md", "sh"), ("simulation.md", "shell")])
def test_the_documented_plan_then_replay_commands_run(doc, lang, tmp_path):
    """The ``--plan`` examples of the docs, each block's commands in order in one folder."""
    import re
    import shlex
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / doc).read_text(encoding="utf-8")
    blocks = [b for b in re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S) if "--plan" in b]
    assert blocks
    for block in blocks:
        cmds = [line for line in block.splitlines() if line.startswith("mavpin ")]
        assert len(cmds) >= 2 and "--npz" in cmds[0] and "--plan" in cmds[-1]
        for cmd in cmds:
            p = cli(*shlex.split(cmd)[1:], cwd=tmp_path)
            assert p.returncode == 0, f"{cmd}\n{p.stderr}"
            assert p.stdout.strip()


def test_simulate_plan_replays_in_the_recorded_wind(tmp_path):
    """A run in a constant wind records it (meta 'wind'); --plan replays in that wind (without
    it the winged vehicle ends elsewhere); a wind field or a malformed entry is refused, one line."""
    import mavpin
    from mavpin.wind import WIND_FIELD

    veh = mavpin.load_vehicle("quad_fixed_wing", rotors="lumped")
    from mavpin.wrenches import hover

    h = hover(veh)
    run = mavpin.simulate(veh, 0.5, speeds=h.speeds, wind=(4.0, 0.0, 0.0), dt=0.01)
    assert run.trajectory.meta["wind"] == [4.0, 0.0, 0.0]
    path = run.trajectory.to_npz(tmp_path / "windy.npz")
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "--plan", str(path), "--json",
                          "--dt", "0.01"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)["plan"]["final_difference"]
    assert d["position_m"] < 1e-9, d
    calm = mavpin.simulate(veh, 0.5, speeds=h.speeds, dt=0.01)
    assert np.linalg.norm(calm.q[-1, :3] - run.q[-1, :3]) > 1e-3  # the wind matters here
    for value, needle in ((WIND_FIELD, "wind field"), (["SECRET", 1, 2], "three finite numbers")):
        t = run.trajectory
        bad = dataclasses.replace(t, meta={**t.meta, "wind": value})
        p = bad.to_npz(tmp_path / "bad.npz")
        out = subprocess.run([sys.executable, "-m", "mavpin.cli", "simulate", "--plan", str(p)],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 2 and needle in out.stderr and "SECRET" not in out.stderr, out.stderr
        assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr
