"""Plans among obstacles and through gates (real IPOPT solves, small N, interpreted): the
examples of docs/scenes.md run and verify, and a plan whose replay comes closer than the margin
is never reported a success."""
import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from mavpin.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "scenes.md").read_text(encoding="utf-8")


def _doc_commands(kind="scene"):
    """The ``mavpin`` lines of the bash blocks: the scene and waypoint ones, or (``kind="min-time"``)
    the minimum-time one (tests/test_scene_min_time.py)."""
    lines = [line.split() for block in re.findall(r"```bash\n(.*?)```", DOC, flags=re.S)
             for line in block.splitlines() if line.startswith("mavpin ")]
    return [a for a in lines if ("--min-time" in a) == (kind == "min-time")]


@pytest.fixture(scope="module")
def doc_python():
    (code,) = re.findall(r"```python\n(.*?)```", DOC, flags=re.S)
    ns, out = {}, io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "docs/scenes.md", "exec"), ns)
    return ns, out.getvalue()


def test_the_python_example_plans_past_the_pole_and_through_the_gate(doc_python):
    ns, out = doc_python
    r = ns["result"]
    assert out.startswith("SUCCESS") and r.success and r.verified
    rep = r.replay.scene
    assert rep["vehicle_radius_m"] == pytest.approx(0.29452614776692165)
    assert all(o["closest_approach_m"] >= 0.1 - 1e-3 for o in rep["obstacles"])
    assert rep["gates"][0]["passed"] and rep["gates"][0]["frame_clearance_m"] >= 0.1 - 1e-3
    d = r.as_dict(trajectories=False)
    assert d["scene"]["replay"]["obstacles"][1]["obstacle"] == "cylinder 'pole'"
    assert d["scene"]["gate_times_s"][0] == pytest.approx(rep["gates"][0]["time_s"], abs=1e-3)


def test_a_replay_closer_than_the_margin_fails(doc_python):
    """The same plan checked against a larger margin: the replay's closest approach is below it,
    so the plan is not a success and the failure names the obstacle."""
    import dataclasses

    from optimal_control.replay import replay

    r = ns_result = doc_python[0]["result"]
    pole = ns_result.replay.scene["obstacles"][1]["closest_approach_m"]
    r.extra["scene"] = dataclasses.replace(r.extra["scene"], margin=pole + 0.05)
    replay(r)
    assert not r.success
    assert any("comes within" in f and "cylinder 'pole'" in f for f in r.failures), r.failures
    assert not r.as_dict(trajectories=False)["scene"]["replay"]["obstacles"][1]["ok"]


def test_a_planner_solves_the_problems_of_its_own_scene_only(doc_python):
    from optimal_control.problem import OCProblem
    from optimal_control.solve import Planner

    ns = doc_python[0]
    plant = ns["plant"]
    other = OCProblem.point_to_point(plant, (6.0, 0.0, 1.5), 0.0, start_position=(0.0, 0.0, 1.5), duration=5.0)
    planner = Planner(plant, 4, scene=ns["scene"], compiled=False)
    with pytest.raises(ValueError, match="not the one this NLP was built with"):
        planner.solve(other)


@pytest.mark.parametrize("argv", _doc_commands(), ids=lambda a: " ".join(a[2:5]))
def test_the_documented_commands_plan_and_verify(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv[1:]) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["success"] and d["failures"] == []
    rep = d["scene"]["replay"]
    if "--scene" in argv:
        assert [g["passed"] for g in rep["gates"]] == [True, True, True]
        times = [g["time_s"] for g in rep["gates"]]
        assert times == sorted(times)
        assert all(g["frame_clearance_m"] >= 0.1 - 1e-3 for g in rep["gates"])
        assert (tmp_path / "gates.png").stat().st_size > 10_000 and "wrote gates.png" in cap.err
    else:
        (w,) = rep["waypoints"]
        assert w["position_m"] == [2.0, 1.5, 1.5] and w["miss_m"] <= 1e-3
        node = np.asarray(d["positions_m"])[round(w["time_s"] / (4.0 / 20))]
        np.testing.assert_allclose(node, [2.0, 1.5, 1.5], atol=1e-9)


def test_the_readme_points_to_a_tested_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "docs/scenes.md" in readme
    quoted = re.findall(r"`(mavpin plan [^`]*--scene[^`]*)`", readme)
    assert quoted and all(q.split() in _doc_commands() for q in quoted)
    assert len(_doc_commands()) == 2 and len(_doc_commands("min-time")) == 1


BALL = """name = "ball"
margin = 0.1
start = [0.0, 0.0, 1.5]
target = [4.0, 0.0, 1.5]
duration = 5.0
[[halfspace]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
[[sphere]]
name = "ball"
center = [2.0, 0.0, 1.5]
radius = 0.3
"""


@pytest.mark.parametrize("vehicle,N", [("tiltrotor", 20), ("quad_arm", 30)])
def test_jointed_vehicles_plan_around_an_obstacle(vehicle, N, tmp_path, monkeypatch, capsys):
    """Scenes are not phantom2's alone: a tilt-rotor (rotors on tilt joints) and a quadrotor with
    an arm plan around a ball on their straight path, with their own bounding spheres (the arm's
    reach included), and the replay keeps the margin. (benchmarks/bench_scenes.py flies the same
    scene with every bundled vehicle.)"""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ball.toml").write_text(BALL, encoding="utf-8")
    code = main(["plan", vehicle, "--scene", "ball.toml", "--yaw", "0", "--intervals", str(N), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["success"] and d["failures"] == [], d["failures"]
    radius = d["scene"]["vehicle_radius_m"]
    assert radius > 0.2
    ball, floor = sorted(d["scene"]["replay"]["obstacles"], key=lambda o: "floor" in o["obstacle"])
    assert "ball" in ball["obstacle"] and ball["ok"]
    assert 0.1 - 1e-3 <= ball["closest_approach_m"] < 0.5  # it passes close: the ball is in the way
    P = np.asarray(d["positions_m"])
    dist = np.linalg.norm(P - [2.0, 0.0, 1.5], axis=1)
    assert dist.min() >= 0.3 + radius + 0.1 - 1e-3 and np.abs(P[:, 1:] - [0.0, 1.5]).max() > 0.3
