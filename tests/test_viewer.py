"""The 3-D replay pages without a browser (:mod:`mavpin.viewer`, ``mavpin view``, ``--html``):
every bundled vehicle gives a valid, self-contained page under 5 MB, the scene holds what the
page promises (visuals, rotor arcs, thrust arrows scaled by k_thrust ω², body axes, centre of
mass, paths), long trajectories are resampled, bad input is refused in one line, and every
command of docs/viewer.md runs. The browser tests are in tests/test_viewer_browser.py."""
import base64
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import umsgpack

import mavpin
from mavpin import viewer
from mavpin.cli import main
from mavpin.description import list_vehicles
from mavpin.trajectory import Trajectory
from mavpin.wrenches import hover

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "viewer.md"
MIB = 1024 * 1024


def scene_of(text: str) -> tuple[dict, list[dict]]:
    """The page's configuration and its decoded meshcat commands."""
    cfg = json.loads(re.search(r'<script type="application/json" id="mv-config">(.*?)</script>', text, re.S).group(1))
    blobs = json.loads(re.search(r'<script type="application/json" id="mv-scene">(.*?)</script>', text, re.S).group(1))
    return cfg, [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def assert_self_contained(text: str) -> None:
    """No reference to anything outside the file: no src/href attributes, no url() but data:,
    no http(s) address but the XHTML namespace name; a CSP that forbids every request."""
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert "default-src 'none'" in text and 'http-equiv="Content-Security-Policy"' in text
    assert not re.search(r"<(script|img|link|iframe)[^>]*\s(src|href)\s*=", text, re.I)
    addresses = set(re.findall(r"(?:https?|wss?|ftp)://[A-Za-z0-9._-]+", text))
    assert addresses <= {"http://www.w3.org"}, addresses
    assert not re.search(r"url\((?!\s*['\"]?data:)", text.split("<script>")[0])


def flight(vehicle, K: int, duration: float = 5.0, climb=(7.0, 6.0, 5.0)) -> Trajectory:
    """A ``K``-sample flight of ``vehicle`` from the origin to ``climb`` with a yaw turn of 90°,
    joints swinging, input rotors at 1.0 .. 1.2 × hover (a plan-like trajectory)."""
    t = np.linspace(0.0, duration, K)
    s = t / duration
    q = np.tile(vehicle.neutral(), (K, 1))
    q[:, :3] = np.outer(s, climb)
    yaw = 0.5 * np.pi * s
    q[:, 3:7] = np.c_[np.zeros(K), np.zeros(K), np.sin(yaw / 2), np.cos(yaw / 2)]
    for j in vehicle.joints:
        if j.role != "rotor" and j.nq == 1:
            lo, hi = max(j.lower, -1.0), min(j.upper, 1.0)
            q[:, j.idx_q] = lo + (hi - lo) * s
    v = np.zeros((K, vehicle.model.nv))
    h = hover(vehicle).speeds
    inputs, names = {}, {}
    rotors = vehicle.input_rotors
    index = {r.name: i for i, r in enumerate(vehicle.rotors)}
    if rotors:
        idx = [index[r.name] for r in rotors]
        inputs["rotor_speeds"] = np.outer(1.0 + 0.2 * s, h[idx])
        names["rotor_speeds"] = tuple(r.name for r in rotors)
    for r in vehicle.body_rotors:
        v[:, vehicle.model.joints[r.joint_id].idx_v] = r.direction * h[index[r.name]] * (1.0 + 0.2 * s)
    return Trajectory.from_vehicle(vehicle, t, q, v, inputs, names, {g: "linear" for g in inputs}, source="test")


def commands_at(cmds, prefix: str, kind: str = "set_object") -> list[dict]:
    return [c for c in cmds if c["type"] == kind and c["path"].startswith(prefix)]


# -- every bundled vehicle -----------------------------------------------------------------------
@pytest.mark.parametrize("name", list_vehicles())
def test_view_writes_a_self_contained_page_for_every_bundled_vehicle(name, tmp_path, capsys):
    out = tmp_path / f"{name}.html"
    assert main(["view", name, "--html", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    text = out.read_text(encoding="utf-8")
    assert out.stat().st_size < 5 * MIB
    assert_self_contained(text)
    cfg, cmds = scene_of(text)
    veh = mavpin.load_vehicle(name)
    assert cfg["vehicle"] == veh.name and cfg["duration"] == 0.0 and cfg["flights"] == []
    paths = [c["path"] for c in cmds if c["type"] == "set_object"]
    for r in veh.rotors:  # a spin arc and a thrust arrow per rotor
        assert any(p.endswith(f"/spin_{r.name}") for p in paths), r.name
        assert any(f"/thrust_{r.name}/shaft/" in p for p in paths), r.name
    assert sum(p.endswith(("/axis_x", "/axis_y", "/axis_z")) for p in paths) == 3
    assert sum(p.endswith("/com") for p in paths) == 1
    assert not any(c["type"] == "set_animation" for c in cmds)  # the vehicle alone stands still


def test_view_draws_the_urdf_visuals_and_meshes(tmp_path):
    """phantom2's URDF has a box and four cylinders; iris ships STL/DAE meshes (example-robot-data),
    drawn as triangle meshes placed on their links."""
    text = viewer.page_html(mavpin.load_vehicle("phantom2"))
    _, cmds = scene_of(text)
    kinds = sorted(c["object"]["geometries"][0]["type"] for c in cmds
                   if c["type"] == "set_object" and "/visual_" in c["path"])
    assert kinds == ["BoxGeometry"] + ["CylinderGeometry"] * 4
    _, cmds = scene_of(viewer.page_html(mavpin.load_vehicle("iris")))
    meshes = [c for c in cmds if c["type"] == "set_object" and "/visual_" in c["path"]]
    assert len(meshes) == 5 and all(c["object"]["geometries"][0]["type"] == "BufferGeometry" for c in meshes)


def test_vehicle_without_visuals_gets_generated_arms_discs_and_wings(tmp_path):
    """The README's my_quad has no <visual>: body box, one arm and one disc per rotor are generated."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    urdf = tmp_path / "my_quad.urdf"
    urdf.write_text(re.findall(r"```xml\n(.*?)```", readme, re.S)[0], encoding="utf-8")
    veh = mavpin.load_vehicle(urdf)
    _, cmds = scene_of(viewer.page_html(veh))
    paths = [c["path"] for c in cmds if c["type"] == "set_object"]
    assert sum(p.endswith("/body") for p in paths) == 1
    for r in veh.rotors:
        assert sum(p.endswith(f"/arm_{r.name}") for p in paths) == 1
        assert sum(p.endswith(f"/disc_{r.name}") for p in paths) == 1
    # arms reach the rotors: length = distance of the rotor from the body origin
    arm = next(c for c in cmds if c["type"] == "set_object" and c["path"].endswith("/arm_front_left"))
    assert arm["object"]["geometries"][0]["height"] == pytest.approx(np.hypot(0.16, np.hypot(0.16, 0.02)))


def test_missing_meshes_fall_back_to_generated_shapes(tmp_path):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    text = re.findall(r"```xml\n(.*?)```", readme, re.S)[0].replace(
        "</inertial>", '</inertial>\n    <visual><geometry><mesh filename="package://nowhere/body.stl"/></geometry></visual>', 1)
    (tmp_path / "q.urdf").write_text(text, encoding="utf-8")
    cfg, cmds = scene_of(viewer.page_html(mavpin.load_vehicle(tmp_path / "q.urdf")))
    assert any(n.startswith("URDF visuals not drawn (Mesh package://nowhere/body.stl could not be found")
               for n in cfg["notes"])
    paths = [c["path"] for c in cmds if c["type"] == "set_object"]
    assert sum(p.endswith("/body") for p in paths) == 1 and sum("/arm_" in p for p in paths) == 4


def test_browser_tests_fail_without_chromium_never_skip(tmp_path):
    """Without Chromium the browser tests fail and say how to install it (CI installs it)."""
    env = dict(os.environ, MAVPIN_CHROMIUM=str(tmp_path / "no-chromium"))
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider", "-k", "view_iris",
                        str(ROOT / "tests" / "test_viewer_browser.py")], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 1, p.stdout[-2000:]
    assert "apt-get install -y --no-install-recommends chromium" in p.stdout
    assert "skipped" not in p.stdout and "1 error" in p.stdout


def test_spin_arc_colour_follows_the_sense_of_rotation():
    """phantom2: rotors 2 and 4 turn about +z_b with thrust +z_b (counter-clockwise from above,
    green), rotors 1 and 3 about −z_b (clockwise, orange)."""
    _, cmds = scene_of(viewer.page_html(mavpin.load_vehicle("phantom2")))
    colour = {c["path"].rsplit("_", 1)[1]: c["object"]["materials"][0]["color"]
              for c in cmds if c["type"] == "set_object" and "/spin_" in c["path"]}
    assert colour == {"rotor1": viewer.CW_COLOUR, "rotor2": viewer.CCW_COLOUR,
                      "rotor3": viewer.CW_COLOUR, "rotor4": viewer.CCW_COLOUR}


# -- flights ------------------------------------------------------------------------------------
def _keys(cmds, path_end: str, prop: str):
    """Times (K,) and values (K, n) of the animation track ``prop`` of the node ending ``path_end``."""
    anim = next(c for c in cmds if c["type"] == "set_animation")
    for a in anim["animations"]:
        if a["path"].endswith(path_end):
            for tr in a["clip"]["tracks"]:
                if tr["name"] == "." + prop:
                    assert tr["times"].type == tr["values"].type == 0x17  # Float32Array
                    t = np.frombuffer(tr["times"].data, "<f4").astype(float)
                    return t, np.frombuffer(tr["values"].data, "<f4").astype(float).reshape(t.size, -1)
    raise KeyError(path_end)


def test_flight_page_animates_body_pose_and_thrust_from_rotor_speeds():
    veh = mavpin.load_vehicle("phantom2")
    tr = flight(veh, 51)
    text = viewer.page_html(veh, [viewer.Flight(tr, "plan")], vehicle_scale=1.0)
    cfg, cmds = scene_of(text)
    assert cfg["duration"] == pytest.approx(5.0) and [f["label"] for f in cfg["flights"]] == ["plan"]
    t, p = _keys(cmds, "/flight0/j1", "position")
    np.testing.assert_allclose(t, tr.t, atol=1e-6)
    np.testing.assert_allclose(p, tr.q[:, :3], atol=1e-5)  # float32 in the page
    _, quat = _keys(cmds, "/flight0/j1", "quaternion")  # (x, y, z, w), as three.js
    np.testing.assert_allclose(np.abs(np.sum(quat * tr.q[:, 3:7], axis=1)), 1.0, atol=1e-6)
    # thrust arrow length = k_thrust ω² / (m g / n) · ℓ, ℓ printed in the legend
    r = veh.rotors[0]
    omega = r.direction * tr.v[:, veh.model.joints[r.joint_id].idx_v]
    ell = 0.6 * viewer._size(veh)
    share = veh.mass * 9.81 / 4
    _, scale = _keys(cmds, f"/thrust_{r.name}/shaft", "scale")
    np.testing.assert_allclose(scale[:, 1], np.linalg.norm(r.k_thrust * r.axis) * omega**2 / share * ell, rtol=1e-6)
    assert f"{ell:.3g} m = m g / n = {share:.3g} N" in cfg["thrust"]
    # rotor joints are drawn at angle zero (not animated): only the free flyer moves
    anim = next(c for c in cmds if c["type"] == "set_animation")
    moving = {a["path"].rsplit("/", 1)[1] for a in anim["animations"] if a["path"].endswith(tuple(f"/j{j}" for j in range(9)))}
    assert moving == {"j1"}


def test_moving_joints_are_animated_and_the_centre_of_mass_follows():
    veh = mavpin.load_vehicle("quad_arm")
    cfg, cmds = scene_of(viewer.page_html(veh, [flight(veh, 21)]))
    anim = next(c for c in cmds if c["type"] == "set_animation")
    paths = {a["path"] for a in anim["animations"]}
    for j in veh.joints:
        animated = any(p.endswith(f"/j{j.joint_id}") for p in paths)
        assert animated == (j.role != "rotor"), j.name
    assert any(p.endswith("/flight0/com") for p in paths)  # the arm moves the centre of mass


def test_several_flights_in_one_scene_and_long_flights_resampled():
    veh = mavpin.load_vehicle("phantom2")
    long = flight(veh, 301, duration=12.0)
    cfg, cmds = scene_of(viewer.page_html(veh, viewer.flights_from([flight(veh, 51), long], ["a", "b"]),
                                          max_frames=120))
    assert [f["label"] for f in cfg["flights"]] == ["a", "b"] and cfg["duration"] == pytest.approx(12.0)
    assert len({f["colour"] for f in cfg["flights"]}) == 2
    assert len(cfg["flights"][0]["t"]) == 51 and len(cfg["flights"][1]["t"]) == 120
    assert any("b: 301 samples shown at 120 uniform times" in n for n in cfg["notes"])
    t, p = _keys(cmds, "/flight1/j1", "position")
    assert t.size == 120
    np.testing.assert_allclose(p, long.sample(np.linspace(0.0, 12.0, 120)).q[:, :3], atol=1e-5)
    assert len(commands_at(cmds, "/meshcat/mavpin/flight1/path")) == 1
    assert len(commands_at(cmds, "/meshcat/mavpin/flight1/trail")) == 1


@pytest.mark.parametrize("name", list_vehicles())
def test_five_second_flight_pages_are_under_5_mb(name):
    """A 5 s flight at simulate's default dt = 0.01 s (501 samples) under 5 MB for every bundled
    vehicle, nothing dropped; at the plan's grid (N = 50: 51 samples) for the smallest and the
    largest (meshes, arm) vehicle."""
    veh = mavpin.load_vehicle(name)
    for K in (51, 501) if name in ("phantom2", "hextilt_flying_arm_5") else (501,):
        text = viewer.page_html(veh, [flight(veh, K)])
        size = len(text.encode("utf-8"))
        cfg, _ = scene_of(text)
        assert size < 5 * MIB, (name, K, size)
        assert len(cfg["flights"][0]["t"]) == K and not any("uniform times" in n for n in cfg["notes"])


def test_view_flies_trajectory_files_at_the_scale_asked(tmp_path, capsys):
    veh = mavpin.load_vehicle("phantom2")
    flight(veh, 11).to_npz(tmp_path / "a.npz")
    out = tmp_path / "a.html"
    assert main(["view", "phantom2", "--trajectory", str(tmp_path / "a.npz"), "--vehicle-scale", "3",
                 "--html", str(out)]) == 0
    cfg, cmds = scene_of(out.read_text(encoding="utf-8"))
    assert [f["label"] for f in cfg["flights"]] == ["a"] and cfg["scale"] == 3.0
    assert "vehicle drawn 3 times its size (paths true to scale)" in cfg["notes"]
    scale = [c for c in cmds if c["type"] == "set_property" and c["path"].endswith("/flight0/j1")]
    assert scale and scale[0]["property"] == "scale" and scale[0]["value"] == [3.0, 3.0, 3.0]


def test_simulate_and_plan_write_pages(tmp_path, capsys):
    out = tmp_path / "hover.html"
    assert main(["simulate", "phantom2", "--hover", "--duration", "0.5", "--html", str(out)]) == 0
    assert re.search(rf"wrote html\s+{re.escape(str(out))}", capsys.readouterr().out)
    cfg, _ = scene_of(out.read_text(encoding="utf-8"))
    assert [f["label"] for f in cfg["flights"]] == ["simulation"] and cfg["duration"] == pytest.approx(0.5)


def test_reproduce_thesis_page_has_the_12_paths(tmp_path, monkeypatch):
    """``reproduce thesis --html``'s page (optimal_control.cli.reproduce.thesis_page) on the 12 cases
    of Table 4.2 solved for real, at N = 6 (interpreted, a few seconds) instead of 50."""
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    from optimal_control.cli.reproduce import thesis_page
    from optimal_control.thesis import cases, solve_cases

    results = solve_cases([("shooting", "ipopt")], N=6, replay_substeps=2)["shooting/ipopt"]
    assert all(r.status == "Solve_Succeeded" for r in results)
    page = thesis_page(tmp_path / "thesis.html", results)
    text = page.read_text(encoding="utf-8")
    assert page.stat().st_size < 5 * MIB
    assert_self_contained(text)
    cfg, cmds = scene_of(text)
    assert [f["label"] for f in cfg["flights"]] == [c.label for c in cases()]
    assert len({f["colour"] for f in cfg["flights"]}) == 12
    for k, (r, case) in enumerate(zip(results, cases())):
        _, p = _keys(cmds, f"/flight{k}/j1", "position")
        np.testing.assert_allclose(p[-1], case.position, atol=1e-4)


# -- bad input ------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, words", [
    (["view", "phantom2", "--html", "x.txt"], ["--html x.txt", "unsupported file type '.txt'", ".html"]),
    (["view", "phantom2", "--html", "no/such/folder/x.html"], ["--html no/such/folder/x.html", "does not exist"]),
    (["view", "phantom2", "--trajectory", "missing.npz"], ["--trajectory", "missing.npz"]),
    (["simulate", "phantom2", "--html", "x.png"], ["--html x.png", "unsupported file type"]),
    (["view", "phantom2", "--vehicle-scale", "5000"], ["--vehicle-scale 5000", "at most 1000"]),
    (["reproduce", "thesis", "--html", "x.svg"], ["--html x.svg", "unsupported file type"]),
    (["plan", "phantom2", "--html", "nowhere/x.html"], ["--html nowhere/x.html", "does not exist"]),
])
def test_bad_html_arguments_are_refused_in_one_line(args, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err and err.startswith(f"mavpin {args[0]}: error:")
    for w in words:
        assert w in err, (w, err)
    assert not list(tmp_path.iterdir())


def test_a_trajectory_file_that_is_no_archive_is_refused_without_echo(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_text("SECRET-CONTENT " * 10)
    assert main(["view", "phantom2", "--trajectory", str(bad), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "bad.npz" in err and "SECRET" not in err and err.count("\n") == 1


def test_page_limits():
    veh = mavpin.load_vehicle("phantom2")
    with pytest.raises(viewer.ViewerError, match="at most 64"):
        viewer.page_html(veh, [flight(veh, 2)] * 65)
    with pytest.raises(ValueError, match="vehicle_scale"):
        viewer.page_html(veh, [flight(veh, 2)], vehicle_scale=-1.0)


def test_meshes_beyond_the_triangle_budget_are_drawn_as_boxes(monkeypatch):
    monkeypatch.setattr(viewer, "MAX_MESH_TRIANGLES", 20_000)  # iris: 13596 + 4 propellers of ~4000
    cfg, cmds = scene_of(viewer.page_html(mavpin.load_vehicle("iris")))
    kinds = [c["object"]["geometries"][0]["type"] for c in cmds if c["type"] == "set_object" and "/visual_" in c["path"]]
    assert kinds == ["BufferGeometry", "BufferGeometry", "BoxGeometry", "BoxGeometry", "BoxGeometry"]
    assert sum("drawn as its bounding box" in n for n in cfg["notes"]) == 3


def test_meshes_of_further_flights_beyond_the_budget_are_boxes():
    """Each flight draws its own vehicle: iris's 30,022 mesh triangles fit three times in the
    page's budget, the fourth iris and later ones are drawn with bounding boxes."""
    veh = mavpin.load_vehicle("iris")
    text = viewer.page_html(veh, [flight(veh, 3)] * 5)
    cfg, cmds = scene_of(text)
    for k in range(5):
        kinds = {c["object"]["geometries"][0]["type"] for c in cmds
                 if c["type"] == "set_object" and c["path"].startswith(f"/meshcat/mavpin/flight{k}/")
                 and "/visual_" in c["path"]}
        assert kinds == ({"BufferGeometry"} if k < 3 else {"BoxGeometry"}), k
    assert sum("meshes drawn as their bounding boxes" in n for n in cfg["notes"]) == 2
    assert len(text.encode("utf-8")) < 5 * MIB


def test_a_page_over_the_size_limit_is_refused_not_cut(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(viewer, "MAX_PAGE_BYTES", 100_000)
    out = tmp_path / "big.html"
    assert main(["view", "phantom2", "--html", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--html {out}" in err and "MiB" in err and not out.exists()


def test_viewer_imports_no_optimal_control():
    code = "import sys, mavpin.viewer, mavpin.cli.view; print(any(m.startswith('optimal_control') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# -- docs/viewer.md ------------------------------------------------------------------------------
def _doc_commands():
    blocks = re.findall(r"```bash\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    return [line.split("#")[0].strip() for b in blocks for line in b.splitlines()
            if line.strip().startswith("mavpin ")]


def test_doc_has_commands():
    assert len(_doc_commands()) >= 5


def test_doc_commands_run_in_order(tmp_path, monkeypatch, capsys):
    """Every command of docs/viewer.md, in order, in one folder (later ones read the plan file of
    an earlier one); each exits 0 and names the files it wrote. Plans run interpreted (no compile);
    the commands run in this process (``mavpin.cli.main``, what the console script calls)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    for cmd in _doc_commands():
        args = shlex.split(cmd)[1:]
        assert main(args) == 0, (cmd, capsys.readouterr().err)
        out = capsys.readouterr().out
        html = tmp_path / args[args.index("--html") + 1]
        assert html.stat().st_size < 5 * MIB and str(html.name) in out, cmd
        assert_self_contained(html.read_text(encoding="utf-8"))


def test_doc_python_example_runs(tmp_path, monkeypatch):
    from doc_examples import run_single_example

    monkeypatch.chdir(tmp_path)
    out = run_single_example(DOC)
    assert out.strip() == "hover.html True"
    cfg, _ = scene_of((tmp_path / "hover.html").read_text(encoding="utf-8"))
    assert [f["label"] for f in cfg["flights"]] == ["hover, 1 s"]
