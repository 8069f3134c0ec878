"""Boundary values fixed, bounded or free (issue 10, Build item 3): ``OCProblem(initial_bounds=,
final_bounds=, final_free=)``, their rows in the shooting NLP, the replay's checks, the refusals
of the transcriptions and solvers that cannot honour them, and ``mavpin plan --free/--bound``."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from optimal_control import OCProblem, Planner, load_plant
from optimal_control.problem import ProblemError, boundary_components
from optimal_control.replay import replay

INF = np.inf


@pytest.fixture(scope="module")
def plant():
    return load_plant("phantom2")


@pytest.fixture(scope="module")
def planner(plant):
    return Planner(plant, 20, "shooting", "ipopt", compiled=False)


@pytest.fixture(scope="module")
def bounded_end(plant, planner):
    """To (3, 0, 5) with the final height in [4.5, 5.5] and the final forward speed free."""
    problem = OCProblem.point_to_point(plant, (3.0, 0.0, 5.0), 0.0, duration=4.0,
                                       final_bounds={"z": (4.5, 5.5), "vx": (-INF, INF)})
    return problem, planner.solve(problem)


def test_a_bounded_height_and_free_speed_plan_verifies(bounded_end):
    problem, r = bounded_end
    assert r.success and r.solver_success and r.verified, r.summary()
    assert r.max_constraint_violation <= 1e-8
    z, vx = r.positions[-1, 2], r.twists[-1, 3]
    assert 4.5 - 1e-8 <= z <= 5.5 + 1e-8
    assert abs(z - 5.0) > 1e-3 and abs(vx) > 0.1  # the freedom was used: not the fixed target
    np.testing.assert_allclose(r.positions[-1, :2], [3.0, 0.0], atol=1e-8)  # x, y stay fixed
    np.testing.assert_allclose(r.twists[-1, [0, 1, 2, 4, 5]], 0.0, atol=1e-8)
    # the replay: the bounded height within its bounds, the free speed where the plan ends
    zr = r.replay.positions[-1, 2]
    assert 4.5 - r.final_tolerance.position <= zr <= 5.5 + r.final_tolerance.position
    assert r.replay.position_error <= 1e-3 and r.replay.linear_velocity_error <= 1e-3
    assert "z in [4.5, 5.5]" in r.replay.final_conditions and "vx" in r.replay.final_conditions


def test_the_replay_checks_bounds_and_free_components_and_can_fail(bounded_end):
    """The same plan judged against other final conditions: a bound it does not meet and a
    component taken as fixed at its target both show up as misses."""
    problem, r = bounded_end
    z = r.positions[-1, 2]
    keep = dict(r.extra["final_bounds"])
    try:
        r.extra["final_bounds"] = {"z": (z + 0.2, 5.5), "vx": (-INF, INF)}
        rep = replay(r)
        assert rep.position_error == pytest.approx(0.2, abs=1e-4) and not r.success
        assert any("final position by 0.2" in f for f in r.failures)
        r.extra["final_bounds"] = {"z": (4.5, 5.5)}  # vx fixed at the target's 0
        rep = replay(r)
        assert rep.linear_velocity_error == pytest.approx(abs(r.twists[-1, 3]), rel=1e-3)
        assert not r.success and rep.position_error <= 1e-3
    finally:
        r.extra["final_bounds"] = keep
        replay(r)
    assert r.success


def test_a_start_yaw_rate_bound_starts_the_plan_and_the_replay_there(plant, planner):
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 1.0), 90.0, duration=3.0,
                                       initial_bounds={"wz": (0.3, 0.5)})
    r = planner.solve(problem)
    assert r.success, r.summary()
    wz0 = r.twists[0, 2]
    assert 0.3 - 1e-8 <= wz0 <= 0.5 + 1e-8
    np.testing.assert_allclose(r.twists[0, [0, 1, 3, 4, 5]], 0.0, atol=0)  # the others fixed
    np.testing.assert_allclose(r.poses[0], problem.initial.pose, atol=0)
    # the replay started from the plan's node 0 (from the fixed wz = 0 it would miss the target)
    assert r.replay.angular_velocity_error <= 1e-3 and r.replay.rotation_error <= 1e-3
    assert r.trajectory.v[0, 5] == wz0  # Pinocchio order: v = (v, ω)


def test_final_free_is_the_shorthand_of_free_final_bounds(plant):
    a = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, final_free=("position", "vx"))
    b = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, final_bounds={"position": (-INF, INF),
                                                                      "vx": (-INF, INF)})
    assert a.boundary_bounds("final") == b.boundary_bounds("final") == {
        "x": (-INF, INF), "y": (-INF, INF), "z": (-INF, INF), "vx": (-INF, INF)}
    assert a.boundary_bounds("initial") == {}


@pytest.mark.parametrize("kwargs, words", [
    ({"final_bounds": {"height": (0, 1)}}, "final_bounds: unknown component 'height'; choose from ['position', 'x'"),
    ({"initial_bounds": {"z": (2.0, 1.0)}}, "initial_bounds['z'] = (2, 1) [m]: lo must not exceed hi"),
    ({"final_bounds": {"vx": (np.nan, 1.0)}}, "not NaN"),
    ({"final_bounds": {"vx": 1.0}}, "must be a pair (lo, hi) of numbers [m/s]"),
    ({"final_bounds": {"wz": (INF, INF)}}, "an empty range"),
    ({"final_bounds": {"attitude": (-0.1, 0.1)}}, "attitude can only be left free"),
    ({"final_bounds": {"position": (0.0, 1.0)}}, "bound the axes 'x', 'y', 'z' one by one"),
    ({"final_bounds": {"rotor1": (1100.0, 1200.0)}}, "does not meet the rotor-speed bounds [0, 1047.2]"),
    ({"final_bounds": {"x": (0.0, 2.0)}, "final_free": ("position",)}, "component 'x' is given twice"),
    ({"final_free": ("q",)}, "final_free: unknown parts ['q']"),
    ({"final_free": "x"}, "write ('x',)"),
])
def test_bad_bounds_are_refused_by_name(plant, kwargs, words):
    with pytest.raises(ProblemError) as exc:
        OCProblem.point_to_point(plant, (1, 0, 1), 0.0, **kwargs)
    assert words in str(exc.value)


def test_joint_components_are_named_and_clipped_to_the_urdf_limits():
    plant = load_plant("tiltrotor")
    j = plant.joints[0]
    names = boundary_components(plant)
    assert names[:10] == ("x", "y", "z", "attitude", "wx", "wy", "wz", "vx", "vy", "vz")
    assert j.name in names and f"{j.name}.rate" in names and set(plant.rotor_names) <= set(names)
    p = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, final_bounds={j.name: (-10.0, 0.0),
                                                                      f"{j.name}.rate": (-INF, INF)})
    fb = p.boundary_bounds("final")
    assert fb[j.name] == (j.lower, 0.0)  # clipped to the position limit
    v = j.velocity if j.velocity > 0 else INF
    assert fb[f"{j.name}.rate"] == (-v, v)
    with pytest.raises(ProblemError, match=rf"\['{j.name}'\] = \[{j.upper + 1:g}, {j.upper + 2:g}\] rad or m "
                                           r"does not meet the position limits"):
        OCProblem.point_to_point(plant, (1, 0, 1), 0.0, final_bounds={j.name: (j.upper + 1, j.upper + 2)})


@pytest.mark.parametrize("transcription, solver, options, words", [
    ("shooting", "fatrop", {}, "need solver 'ipopt'; with 'fatrop' both boundary states are fixed"),
    ("splines", "ipopt", {}, "the splines transcription fixes both boundary states"),
    ("shooting", "ipopt", {"integrator": "se3-exp-rk4"}, "need an SO(3) × R³ integrator"),
])
def test_transcriptions_that_cannot_honour_bounds_refuse_them(plant, transcription, solver, options, words):
    planner = Planner(plant, 4, transcription, solver, compiled=False, **options)
    problem = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, final_bounds={"z": (0.5, 1.5)})
    with pytest.raises(ValueError, match="final z") as exc:
        planner.solve(problem)
    assert words in str(exc.value)
    fixed = OCProblem.point_to_point(plant, (1, 0, 1), 0.0)
    planner.transcription.check(fixed)  # a problem with fixed ends is accepted


def test_the_rotor_body_transcription_refuses_bounds(plant):
    planner = Planner(plant, 4, "rotor-bodies", "ipopt", compiled=False, steps=1)
    problem = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, initial_bounds={"wz": (-0.1, 0.1)})
    with pytest.raises(ValueError, match=r"shooting-rotor-bodies transcription fixes both boundary "
                                         r"states; the bounded or free components \(initial wz\)"):
        planner.transcription.check(problem)


# -- command line -----------------------------------------------------------------------------
def cli(*args, cwd):
    env = dict(os.environ, PATH=os.defpath, MAVPIN_OCP_INTERPRETED="1")
    return subprocess.run([sys.executable, "-m", "mavpin.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=300, env=env, cwd=cwd)


def test_cli_bound_and_free(tmp_path):
    p = cli("plan", "--to", 3, 0, 5, "--yaw", 0, "--duration", 4, "--intervals", 20,
            "--bound", "end", "z", 4.5, "none", "--free", "vx", "--bound", "start", "wz", -0.1, 0.1,
            "--json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["success"] and d["positions_m"][-1][2] >= 4.5 - 1e-8 and abs(d["twists"][-1][3]) > 0.1
    assert "z in [4.5, inf]" in d["replay"]["final_conditions"]
    assert d["boundary_bounds"] == {"initial": {"wz": [-0.1, 0.1]}, "final": {"z": [4.5, "inf"],
                                                                             "vx": ["-inf", "inf"]}}
    assert -0.1 - 1e-8 <= d["twists"][0][2] <= 0.1 + 1e-8


@pytest.mark.parametrize("argv, words", [
    (["--free", "q"], "final_free: unknown parts ['q']"),
    (["--bound", "end", "z", "5", "4"], "final_bounds['z'] = (5, 4) [m]: lo must not exceed hi"),
    (["--bound", "mid", "z", "1", "2"], "--bound mid z 1 2: END must be 'start' or 'end'"),
    (["--bound", "end", "z", "a", "2"], "LO and HI must be numbers, or 'none'"),
    (["--bound", "end", "z", "1", "2", "--bound", "end", "z", "1", "3"], "'z' is bounded twice at the end"),
    (["--free", "attitude", "--solver", "fatrop"], "need solver 'ipopt'"),
    (["--bound", "end", "z", "4", "6", "--transcription", "splines"], "splines transcription fixes both"),
])
def test_cli_refuses_bad_bounds_in_one_line(argv, words, tmp_path):
    p = cli("plan", "--intervals", 4, *argv, cwd=tmp_path)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("mavpin plan: error: ") and words in p.stderr


def test_cli_help_states_units_and_frames_of_the_components(tmp_path):
    p = cli("plan", "--help", cwd=tmp_path)
    text = " ".join(p.stdout.split())
    for words in ("--free NAME [NAME ...]", "--bound END NAME LO HI", "x y z (position of {b} in {s})",
                  "wx wy wz (angular velocity of {b} in {b})", "m/s (vx vy vz, in {b})",
                  "rad/s (rotor speed)", "'none' for no bound on a side"):
        assert words in text


def test_the_documented_boundary_commands_run(tmp_path):
    """The ``--bound``/``--free`` examples of docs/optimal-control.md succeed (exit 0)."""
    import re
    import shlex
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "optimal-control.md").read_text(encoding="utf-8")
    cmds = [line for b in re.findall(r"```sh\n(.*?)```", text, flags=re.S) for line in b.splitlines()
            if line.startswith("mavpin plan") and ("--bound" in line or "--free" in line)]
    assert len(cmds) >= 2
    for cmd in cmds:
        p = cli(*shlex.split(cmd)[1:], cwd=tmp_path)
        assert p.returncode == 0, f"{cmd}\n{p.stderr}"
        assert "SUCCESS" in p.stdout


def test_bounded_final_rotor_speeds(plant, planner):
    problem = OCProblem.point_to_point(plant, (2.0, 0.0, 1.0), 0.0, duration=3.0,
                                       final_bounds={r: (500.0, 900.0) for r in plant.rotor_names})
    r = planner.solve(problem)
    assert r.success, r.summary()
    w = r.speeds[-1]
    assert np.all(w >= 500.0 - 1e-6) and np.all(w <= 900.0 + 1e-6)
    assert np.ptp(w) > 1.0  # no longer the (equal) hover speeds of the fixed end
    assert np.all(r.trajectory.inputs["rotor_speeds"][-1] == w)


def test_a_bounded_final_joint_angle_with_a_free_rate_on_the_tiltrotor():
    plant = load_plant("tiltrotor")
    j = plant.joint_names[0]
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.5), 0.0, duration=2.0,
                                       final_bounds={j: (-0.2, -0.1), f"{j}.rate": (-INF, INF)})
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False).solve(problem)
    assert r.success, r.summary()
    assert -0.2 - 1e-8 <= r.joint_positions[-1, 0] <= -0.1 + 1e-8
    np.testing.assert_allclose(r.joint_positions[-1, 1:], 0.0, atol=1e-8)  # the other joints fixed
    np.testing.assert_allclose(r.joint_rates[-1, 1:], 0.0, atol=1e-8)
    assert abs(r.joint_rates[-1, 0]) > 1e-3  # the free rate was used
    assert r.replay.joint_position_error <= 1e-3 and r.replay.joint_rate_error <= 1e-3
