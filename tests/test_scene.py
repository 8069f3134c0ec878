"""Scenes without a solve: the file format and its hardening, the geometry (exact distances and
the NLP's smooth rows), the vehicle's bounding sphere, the replay's scene report, the refusals of
`mavpin plan --scene`."""
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from mavpin.cli import main
from optimal_control.scene import (Box, Cylinder, Gate, HalfSpace, Scene, SceneError, Sphere, Waypoint,
                                   check_end_points, rotation_zyx, scene_report)
from optimal_control.scene_file import (MAX_ELEMENTS, MAX_SCENE_BYTES, SceneFormatError, bundled_scenes,
                                        load_scene, read_scene)

ROOT = Path(__file__).resolve().parents[1]


def test_bundled_scenes_load_with_their_obstacles_and_gates():
    assert bundled_scenes() == ["gates", "room", "slalom", "window"]
    counts = {n: (len(load_scene(n).obstacles), len(load_scene(n).gates)) for n in bundled_scenes()}
    assert counts == {"gates": (1, 3), "room": (8, 0), "slalom": (7, 0), "window": (5, 0)}
    slalom = load_scene("slalom")
    assert sum(isinstance(o, Cylinder) for o in slalom.obstacles) == 6
    w = load_scene("window")
    assert w.start.tolist() == [0.0, 0.0, 1.0] and w.duration == 6.0


def test_the_window_is_off_the_straight_path_and_the_poles_block_it():
    """The straight segment from start to target hits an obstacle in window, slalom and room."""
    for name in ("window", "slalom", "room"):
        sc = load_scene(name)
        s = np.linspace(0, 1, 2001)[:, None]
        P = sc.start + s * (sc.target - sc.start)
        assert sc.distances(P).min() < 0.3945 + sc.margin, name  # phantom2's clearance is not kept


def test_the_docs_scene_file_example_reads(tmp_path):
    text = (ROOT / "docs" / "scenes.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    (tmp_path / "pillars.toml").write_text(block)
    sc = read_scene(tmp_path / "pillars.toml")
    assert [o.kind for o in sc.obstacles] == ["sphere", "cylinder", "box", "halfspace"]
    assert len(sc.gates) == 1 and sc.target.tolist() == [6.0, 0.0, 1.5]
    box = sc.obstacles[2]
    np.testing.assert_allclose(box.rotation, rotation_zyx(30.0), atol=1e-15)


BAD = [
    ('[[sphere]]\ncenter = [1, 2, 3]\nradius = -1\n', '[[sphere]] #1', "radius = -1.0 must be positive"),
    ('[[box]]\nname = "left"\ncenter = [0, 0]\nsize = [1, 1, 1]\n', '[[box]] #1 name="left"', "center"),
    ('[[box]]\ncenter = [0, 0, 0]\nsize = [1, 0, 1]\n', '[[box]] #1', "three positive edge lengths"),
    ('[[cylinder]]\ncenter = [0, 0]\nradius = 1\nheight = 3\n', '[[cylinder]] #1', "unknown key"),
    ('[[cylinder]]\ncenter = [0, 0]\nradius = 1\nz = [3, 1]\n', '[[cylinder]] #1', "z_min < z_max"),
    ('[[halfspace]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n', '[[halfspace]] #1', "nonzero"),
    ('[[gate]]\ncenter = [0, 0, 1]\nwidth = 1\n', '[[gate]] #1', "needs height"),
    ('[[gate]]\ncenter = [0, 0, 1]\nwidth = 1\nheight = 1\ntime = -2\n', '[[gate]] #1', "positive"),
    ('[[sphere]]\ncenter = [1e9, 0, 0]\nradius = 1\n', '[[sphere]] #1', "at most 10000"),
    ('[[sphere]]\ncenter = ["a", 0, 0]\nradius = 1\n', '[[sphere]] #1', "array of 3 numbers"),
    ('[[sphere]]\ncenter = [0, 0, 0]\nradius = true\n', '[[sphere]] #1', "must be a number"),
    ('margin = -0.1\n', None, "margin = -0.1 must be >= 0"),
    ('colour = "red"\n', None, "unknown top-level key"),
    ('sphere = 3\n', "sphere", "array of tables"),
    ('region = [[0, 0, 0], [1, 1]]\n', None, "region"),
    ('[[sphere]\n', None, "malformed TOML"),
]


@pytest.mark.parametrize("text, element, reason", BAD)
def test_a_bad_scene_file_gets_one_line_naming_file_element_and_value(tmp_path, text, element, reason):
    secret = "# do-not-echo-this-comment\n"
    path = tmp_path / "bad_scene.toml"
    path.write_text(secret + text)
    with pytest.raises(SceneFormatError) as e:
        read_scene(path)
    msg = str(e.value)
    assert msg.startswith("bad_scene.toml: ") and "\n" not in msg, msg
    assert reason in msg, msg
    if element:
        assert element in msg, msg
    assert "do-not-echo" not in msg


def test_scene_files_are_bounded_in_size_count_depth_and_encoding(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (MAX_SCENE_BYTES + 1))
    with pytest.raises(SceneFormatError, match="larger than 1 MiB"):
        read_scene(big)
    many = tmp_path / "many.toml"
    many.write_text("".join("[[sphere]]\ncenter = [0, 0, %d]\nradius = 0.1\n" % i for i in range(MAX_ELEMENTS + 1)))
    with pytest.raises(SceneFormatError, match=f"at most {MAX_ELEMENTS}"):
        read_scene(many)
    deep = tmp_path / "deep.toml"
    deep.write_text("region = " + "[" * 8 + "]" * 8 + "\n")
    with pytest.raises(SceneFormatError, match="nested more than"):
        read_scene(deep)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(SceneFormatError, match="not UTF-8"):
        read_scene(latin)
    with pytest.raises(SceneFormatError, match="no such scene file"):
        read_scene(tmp_path / "missing.toml")
    with pytest.raises(SceneFormatError, match="no bundled scene"):
        load_scene("nowhere")


def test_a_control_character_in_a_name_is_escaped(tmp_path):
    path = tmp_path / "esc.toml"
    path.write_text('[[sphere]]\nname = "evil\\u001b[2J"\ncenter = [0, 0, 0]\nradius = 0\n')
    with pytest.raises(SceneFormatError) as e:
        read_scene(path)
    assert "\x1b" not in str(e.value) and "\\x1b" in str(e.value)


def _row(obstacle, clearance, smoothing=0.02):
    p = ca.SX.sym("p", 3)
    return ca.Function("c", [p], [obstacle.constraint(p, clearance, smoothing)])


OBSTACLES = [
    Sphere([1.0, -0.5, 2.0], 0.7),
    Cylinder([0.5, 0.2], 0.4),
    Cylinder([0.5, 0.2], 0.4, z_min=0.0, z_max=1.5),
    Box([0.0, 1.0, 1.0], [1.0, 0.4, 2.0], rotation_zyx(30.0, 10.0, -20.0)),
    HalfSpace([0.0, 0.0, 0.3], [0.2, 0.0, 1.0]),
]


@pytest.mark.parametrize("obstacle", OBSTACLES, ids=lambda o: o.kind + ("-capped" if getattr(o, "capped", False) else ""))
def test_the_smooth_rows_imply_the_exact_clearance(obstacle):
    """Wherever the NLP's row holds (c ≥ 0) the exact distance is at least δ; far enough away the
    row holds (it is conservative by at most s ln 6 + the corner rounding)."""
    rng = np.random.default_rng(7)
    delta = 0.35
    P = obstacle.distance(np.zeros((1, 3))) * 0 + rng.uniform(-3.0, 4.0, size=(4000, 3))
    c = np.array(_row(obstacle, delta).map(len(P))(P.T)).ravel()
    d = obstacle.distance(P)
    assert np.all(d[c >= 0] >= delta - 1e-12)
    far = d >= 1.8 * delta + 0.02 * np.log(6) + 0.01  # beyond the corners' sharp inflation
    assert far.sum() > 500 and np.all(c[far] > 0)
    assert (c >= 0).sum() > 0.3 * len(P)


def test_exact_distances_of_the_shapes():
    b = Box([0, 0, 0], [2, 4, 6])
    np.testing.assert_allclose(b.distance(np.array([[3, 0, 0], [0, 0, 0], [2, 3, 4]])), [2, -1, np.sqrt(3)])
    c = Cylinder([0, 0], 1, z_min=0, z_max=2)
    np.testing.assert_allclose(c.distance(np.array([[3, 0, 1], [0, 0, 3], [2, 0, 3], [0, 0, 1.5]])),
                               [2, 1, np.sqrt(2), -0.5])
    h = HalfSpace([0, 0, 1], [0, 0, 2])
    np.testing.assert_allclose(h.distance(np.array([[5, 5, 3]])), [2])


def test_phantom2_bounding_sphere_is_its_rotor_discs():
    """Independently of Pinocchio: the farthest rotor link origin of the URDF plus its visual
    cylinder's half-diagonal."""
    import mavpin
    from optimal_control.vehicle_bounds import bounding_sphere

    tree = ET.parse(ROOT / "urdf" / "phantom2.urdf")
    arms = [np.linalg.norm([float(v) for v in j.find("origin").get("xyz").split()])
            for j in tree.getroot().iter("joint") if j.get("name", "").startswith("rotor")]
    cyl = [c for c in tree.getroot().iter("cylinder")][0]
    expect = max(arms) + np.hypot(float(cyl.get("radius")), 0.5 * float(cyl.get("length")))
    b = bounding_sphere(mavpin.load_vehicle("phantom2"))
    assert b.radius == pytest.approx(expect, abs=1e-12)
    assert 0.29 < b.radius < 0.30


def test_scene_report_flags_a_close_approach_a_missed_gate_and_a_missed_waypoint():
    sc = Scene(obstacles=(Sphere([2.0, 0.5, 0.0], 0.2, "ball"),), gates=(Gate([4.0, 0, 0], 1.0, 1.0, name="g"),
                                                                          Gate([1.0, 0, 0], 1.0, 1.0, name="back")),
               margin=0.1)
    t = np.linspace(0.0, 5.0, 501)
    P = np.stack([t, np.zeros_like(t), np.zeros_like(t)], axis=1)  # along x at 1 m/s
    rep = scene_report(sc, 0.15, t, P, (Waypoint([2.0, 0.0, 0.0], 2.0), Waypoint([3.0, 0.1, 0.0], 3.0)))
    ball = rep["obstacles"][0]
    assert ball["closest_approach_m"] == pytest.approx(0.5 - 0.2 - 0.15)
    assert ball["ok"] and ball["at_time_s"] == pytest.approx(2.0)
    g1, g2 = rep["gates"]
    assert g1["passed"] and g1["time_s"] == pytest.approx(4.0) and g1["frame_clearance_m"] == pytest.approx(0.35)
    assert not g2["passed"]  # 'back' lies before 'g' on the path: not passed in order
    assert [w["ok"] for w in rep["waypoints"]] == [True, False]
    assert len(rep["violations"]) == 2
    tight = Scene(obstacles=sc.obstacles, margin=0.2)
    rep2 = scene_report(tight, 0.15, t, P)
    assert rep2["violations"] and "within 0.1500 m of sphere 'ball'" in rep2["violations"][0]


def test_start_inside_the_clearance_is_refused():
    sc = Scene(obstacles=(HalfSpace([0, 0, 0], [0, 0, 1], "floor"),))
    with pytest.raises(SceneError, match="start position .* from halfspace 'floor'"):
        check_end_points(sc, 0.4, {"start": [0, 0, 0.2], "target": [1, 0, 1]})


def test_plan_refuses_a_bad_scene_file_and_fatrop_in_one_line(tmp_path, capsys):
    bad = tmp_path / "s.toml"
    bad.write_text("[[box]]\ncenter = [0, 0, 0]\nsize = [1, 1]\n")
    assert main(["plan", "phantom2", "--scene", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and 's.toml: [[box]] #1: size = [1, 1] must be an array of 3 numbers' in err
    assert "Traceback" not in err
    assert main(["plan", "phantom2", "--scene", "gates", "--solver", "fatrop", "--intervals", "10"]) == 2
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("mavpin plan: error:")]
    assert len(errors) == 1 and "a scene needs path constraints: solver 'ipopt'" in errors[0]
    assert main(["plan", "phantom2", "--scene", "gates", "--from", "0", "0", "0.1", "--intervals", "10"]) == 2
    assert "start position" in capsys.readouterr().err


def test_plan_help_states_frames_and_units_of_scenes(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--scene NAME|FILE" in out and "world frame {s}, z up, metres" in out
    assert "--via X Y Z" in out and "waypoint of {b} in {s} [m]" in out


def test_the_scene_is_drawn_in_the_3d_page_as_static_shapes():
    import mavpin
    from mavpin.viewer import page_html
    from optimal_control.scene_plot import viewer_shapes

    sc = load_scene("gates")
    shapes = viewer_shapes(sc, np.array([sc.start, sc.target]))
    assert [s.kind for s in shapes] == ["box"] * 13  # the floor plate, four bars per gate
    floor = shapes[0]
    assert floor.pose[2, 3] == pytest.approx(-0.005) and floor.size[2] == 0.01  # its top face on z = 0
    bars = shapes[1:5]
    np.testing.assert_allclose(sorted(b.pose[2, 3] for b in bars), [0.9, 1.5, 1.5, 2.1])
    v = mavpin.load_vehicle("phantom2")
    assert len(page_html(v, shapes=shapes)) > len(page_html(v)) + 1000
