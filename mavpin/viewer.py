"""3-D replay of vehicles and trajectories in one self-contained HTML page (``mavpin view``,
``--html`` of ``simulate``, ``plan`` and ``reproduce thesis``).

What a page shows, in the world frame ``{s}`` (z up; the grid is 20 m × 20 m in 0.5 m cells, the
small red/green/blue axes at the origin are ``{s}``'s x, y, z, 0.5 m long):

* the vehicle from its URDF ``<visual>`` elements, read by Pinocchio
  (``pinocchio.buildGeomFromUrdf``, meshes of example-robot-data included), placed by
  Pinocchio's forward kinematics of the vehicle's own model at every frame; where the URDF has
  no visual (a link without one, or a vehicle whose meshes cannot be found), generated
  primitives: a body box, arms as cylinders from the body origin to each rotor, rotor discs,
  wings as plates ``chord × span`` of the ``mavpin:wing``;
* on every rotor an arc arrow in the rotor plane that turns the way the rotor turns at positive
  speed (right-hand rule about its axis): green counter-clockwise, orange clockwise, seen from
  the side the thrust points to;
* thrust arrows (red) along each rotor's thrust direction ``ε_i r_i``, of length
  ``thrust / (m g / n) · ℓ`` with ``thrust = ‖K_l r_i‖ θ̇_i²`` from the trajectory's rotor speeds
  (``ℓ`` [m] is printed in the page's legend: an arrow of length ``ℓ`` is the hover share
  ``m g / n`` of one rotor);
* the body frame ``{b}`` axes (x red, y green, z blue) and the centre of mass of the whole vehicle
  (a magenta sphere drawn on top of the geometry);
* per trajectory: its path (a faint line) and the trail flown so far (a bright line), each
  trajectory in its own colour, all in one scene; play/pause, a time slider [s] and the replay
  speed.

Rotor angles are drawn at zero: a rotor at 800 rad/s would alias at any frame rate, the arc
arrows show the sense of rotation instead.

Frames: a trajectory with at most ``max_frames`` samples (default :data:`MAX_FRAMES`) is shown
at its own samples; a longer one is resampled on ``max_frames`` uniform times by
:meth:`mavpin.trajectory.Trajectory.sample` (the page says so). A 5 s plan at N = 50 has 51
samples, ``mavpin simulate --duration 5`` at its default ``dt = 0.01 s`` 501: both are shown
whole.

Why meshcat (``meshcat`` on PyPI, the viewer of ``pinocchio.visualize.MeshcatVisualizer``, which
Pinocchio users know): its three.js viewer is one minified script inside the Python package
(``meshcat/viewer/dist/main.min.js``, 0.85 MB, no network address in it), it takes the whole scene
as msgpack commands (objects, transforms, properties, keyframe animations that three.js
interpolates, position linearly and attitude by slerp), and so a page is one file that works
offline. Its own ``Visualizer.static_html()`` needs its ZeroMQ/tornado server process running
(it asks the server for the scene) and loads every command with ``fetch("data:…")``; this module
uses the same pieces without a server: meshcat's geometry and command classes lower the scene, it
is packed with meshcat's msgpack dependency and decoded in the page with ``atob``. viser, the
newer option, writes a scene recording next to a separately built client (several files, loaded
over HTTP), not one offline file. The page adds a small control bar of its own (play/pause, time
slider, speed, legend) that drives meshcat's animation mixer, and a Content-Security-Policy that
forbids every network request.

The page exposes ``window.mavpin`` (``duration``, ``time()``, ``seek(t)``, ``play()``,
``pause()``, ``playing()``, ``setSpeed(x)``, ``bodyPositions()``) for scripting and the browser
tests.
"""
from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .description.vehicle import Vehicle
from .state import quaternion_to_rotation, rotation_to_quaternion

__all__ = ["Flight", "Shape", "page_html", "write_html", "flights_from", "MAX_FRAMES", "MAX_PAGE_BYTES",
           "MAX_MESH_TRIANGLES", "ViewerError"]

MAX_FRAMES = 1500
"""Largest number of frames of one trajectory in a page (more samples: uniform resampling)."""
MAX_PAGE_BYTES = 5 * 1024 * 1024
"""Largest page [bytes] :func:`write_html` writes (a bigger scene is refused, not cut)."""
MAX_MESH_TRIANGLES = 100_000
"""Largest number of mesh triangles drawn as meshes in one page, over all its flights (each flight
draws its own vehicle); the meshes beyond it are drawn as their bounding boxes (the legend says
so), so that meshes take at most about 2.5 MB of a page."""
MAX_FLIGHTS = 64
"""Largest number of trajectories in one page."""
MAX_SHAPES = 2000
"""Largest number of static shapes (obstacles, gates) in one page."""

COLOURS = (0x1f77b4, 0xd62728, 0x2ca02c, 0x9467bd, 0xff7f0e, 0x17becf, 0x8c564b, 0xe377c2,
           0x7f7f7f, 0xbcbd22, 0x393b79, 0x637939)
"""Path colours of the trajectories, in order (repeated beyond 12)."""
CCW_COLOUR, CW_COLOUR, THRUST_COLOUR, COM_COLOUR = 0x2ca02c, 0xff7f0e, 0xe41a1c, 0xff00ff


class ViewerError(ValueError):
    """A scene that cannot be written (too many flights, a page over :data:`MAX_PAGE_BYTES`)."""


@dataclass
class Flight:
    """One trajectory in a page: ``trajectory`` (:class:`mavpin.trajectory.Trajectory`) and its
    ``label`` in the legend."""

    trajectory: object
    label: str = ""


@dataclass
class Shape:
    """A static shape of the world (an obstacle, a gate's bar): ``kind`` ``"box"`` (``size`` =
    edge lengths (3,) [m] along its axes), ``"sphere"`` (``size`` = (radius,)) or ``"cylinder"``
    (``size`` = (radius, height), axis along its ``z``); ``pose`` 4×4 in ``{s}``; ``colour``
    0xRRGGBB; ``opacity`` in (0, 1]."""

    kind: str
    size: tuple
    pose: np.ndarray
    colour: int = 0x777780
    opacity: float = 0.35


@dataclass
class _Frames:
    """A flight on the vehicle's model: times (K,) [s], q (K, nq) in ``vehicle.model``'s layout
    (rotor angles zero), rotor speeds (K, n_rotors) [rad/s] (NaN: unknown)."""

    t: np.ndarray
    q: np.ndarray
    speeds: np.ndarray
    label: str
    note: str = ""


@dataclass
class _Part:
    """A drawn piece attached to joint ``joint_id`` at ``placement`` (4x4, joint frame)."""

    name: str
    joint_id: int
    placement: np.ndarray
    geometry: object
    material: object


@dataclass
class _Scene:
    commands: list = field(default_factory=list)
    tracks: dict = field(default_factory=dict)  # path -> {property: (jstype, times, values)}
    flights_js: list = field(default_factory=list)
    notes: list = field(default_factory=list)


# -- the meshcat pieces ---------------------------------------------------------------------
def _meshcat():
    """meshcat's geometry and command modules (imported without its server and IPython parts)."""
    import warnings

    try:
        with warnings.catch_warnings():  # meshcat/__init__ imports its server: pyzmq's deprecation
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat.commands as commands
            import meshcat.geometry as geometry
        import umsgpack
    except ImportError as exc:  # pragma: no cover - the message is the test
        raise ViewerError("the 3-D viewer needs meshcat, which is not installed "
                          "(pip install 'mavpin[view]')") from exc
    return geometry, commands, umsgpack


def _viewer_script() -> str:
    """meshcat's three.js viewer (``main.min.js`` of the installed package)."""
    import meshcat

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")


def _rot_y_to(d: np.ndarray) -> np.ndarray:
    """A rotation taking +y (three.js cylinders' axis) to the unit vector ``d``."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    y = np.array([0.0, 1.0, 0.0])
    c = float(y @ d)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(y, d)
    s = np.linalg.norm(k)
    return pin.exp3(k / s * math.atan2(s, c))


def _T(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _hex(rgba) -> int:
    r, g, b = (int(round(255 * min(max(float(x), 0.0), 1.0))) for x in rgba[:3])
    return (r << 16) | (g << 8) | b


# -- vehicle geometry -----------------------------------------------------------------------
def _package_dirs(vehicle: Vehicle) -> list[str]:
    from .description.registry import example_robot_data_dir

    dirs = [str(Path(vehicle.urdf_path).parent)]
    erd = example_robot_data_dir()
    if erd is not None:
        dirs.append(str(Path(erd).parent.parent))
    return dirs


def _size(vehicle: Vehicle) -> float:
    """The vehicle's reference length ``L`` [m]: largest rotor distance from the body origin
    at the neutral configuration (0.3 m without rotors)."""
    from .wrenches import rotor_poses_in_body

    if not vehicle.rotors:
        return 0.3
    return max(0.05, max(float(np.linalg.norm(T.translation)) for T in rotor_poses_in_body(vehicle)))


def _rotor_radius(vehicle: Vehicle, L: float) -> float:
    from .wrenches import rotor_poses_in_body

    p = np.array([T.translation for T in rotor_poses_in_body(vehicle)])
    if len(p) < 2:
        return 0.3 * L
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
    d[d < 1e-9] = np.inf
    return float(min(0.45 * d.min(), 0.6 * L)) if np.isfinite(d.min()) else 0.3 * L


_TRIANGLES: dict = {}


def _triangles(geo, mesh_path: str) -> np.ndarray:
    """The (n, 3) vertex indices of a mesh's triangles (kept per file, size and time: reading them
    from coal is one call per triangle)."""
    try:
        st = Path(mesh_path).stat()
        key = (mesh_path, st.st_size, st.st_mtime_ns, int(geo.num_tris))
    except OSError:
        key = None
    if key is not None and key in _TRIANGLES:
        return _TRIANGLES[key]
    tris = (geo.tri_indices(i) for i in range(geo.num_tris))
    F = np.array([[t[0], t[1], t[2]] for t in tris], dtype=np.uint32).reshape(-1, 3)
    if key is not None and len(_TRIANGLES) < 64:
        _TRIANGLES[key] = F
    return F


def _urdf_parts(vehicle: Vehicle, g, notes: list) -> tuple[list, set]:
    """The URDF visuals as parts, and the names of the links that have any."""
    try:
        gm = pin.buildGeomFromUrdf(vehicle.model, str(vehicle.urdf_path), pin.GeometryType.VISUAL,
                                   package_dirs=_package_dirs(vehicle))
    except (ValueError, RuntimeError) as exc:
        notes.append(f"URDF visuals not drawn ({str(exc).splitlines()[0][:200]}); generated shapes instead")
        return [], set()
    parts, links = [], set()
    triangles = 0
    for o in gm.geometryObjects:
        geo = o.geometry
        colour = _hex(o.meshColor)
        opacity = float(o.meshColor[3]) if o.meshColor[3] < 1 else 1.0
        mat = g.MeshPhongMaterial(color=colour, opacity=opacity)
        M = np.array(o.placement.homogeneous)
        link = vehicle.model.frames[o.parentFrame].name
        kind = type(geo).__name__
        if kind == "Box":
            shape = g.Box((2 * np.asarray(geo.halfSide)).tolist())
        elif kind == "Cylinder":
            shape = g.Cylinder(2 * float(geo.halfLength), float(geo.radius))
            M = M @ _T(_rot_y_to([0.0, 0.0, 1.0]))  # URDF cylinders along z, three.js along y
        elif kind == "Sphere":
            shape = g.Sphere(float(geo.radius))
        elif kind.startswith("BVHModel"):
            triangles += int(geo.num_tris)
            V = np.asarray(geo.vertices(), float) * np.asarray(o.meshScale, float)
            if triangles > MAX_MESH_TRIANGLES:
                lo, hi = V.min(axis=0), V.max(axis=0)
                shape = g.Box((hi - lo).tolist())
                M = M @ _T(p=0.5 * (lo + hi))
                notes.append(f"mesh of link {link} drawn as its bounding box (more than "
                             f"{MAX_MESH_TRIANGLES} triangles in the vehicle)")
            else:
                shape = g.TriangularMeshGeometry(V, _triangles(geo, o.meshPath))
        else:
            notes.append(f"visual of link {link} ({kind}) not drawn")
            continue
        parts.append(_Part(f"visual_{len(parts)}", int(o.parentJoint), M, shape, mat))
        links.add(link)
    return parts, links


def _is_mesh(g, part: _Part) -> bool:
    return part.name.startswith("visual_") and isinstance(part.geometry, g.TriangularMeshGeometry)


def _boxed(g, part: _Part) -> _Part:
    """A mesh part as its bounding box (same material, same link)."""
    V = part.geometry.vertices.astype(float)
    lo, hi = V.min(axis=0), V.max(axis=0)
    return _Part(part.name, part.joint_id, part.placement @ _T(p=0.5 * (lo + hi)),
                 g.Box((hi - lo).tolist()), part.material)


def _thickness(vehicle: Vehicle, rotor, links: set) -> float:
    """How far [m] the spin arc is lifted off the rotor plane to clear the rotor's own URDF visual:
    1 cm when the rotor is a link with a visual (a propeller disc or mesh), else 0."""
    return 0.01 if rotor.link_name in links and rotor.kind == "joint" else 0.0


def _arc_arrow(g, radius: float, width: float, colour: int):
    """A flat ribbon arc of 270° in the x-y plane from angle 0 to 3π/2 with its head at the end
    (a turn about +z)."""
    n = 40
    a = np.linspace(0.0, 1.5 * np.pi, n)
    r0, r1 = radius - width / 2, radius + width / 2
    V = np.vstack([np.c_[r0 * np.cos(a), r0 * np.sin(a), np.zeros(n)],
                   np.c_[r1 * np.cos(a), r1 * np.sin(a), np.zeros(n)]])
    F = [[i, i + 1, n + i] for i in range(n - 1)] + [[i + 1, n + i + 1, n + i] for i in range(n - 1)]
    end, tangent = np.array([math.cos(a[-1]), math.sin(a[-1]), 0.0]), np.array([-math.sin(a[-1]), math.cos(a[-1]), 0.0])
    head = [radius * end - 1.4 * width * end, radius * end + 1.4 * width * end, radius * end + 3 * width * tangent]
    V = np.vstack([V, head])
    F.append([2 * n, 2 * n + 1, 2 * n + 2])
    return g.TriangularMeshGeometry(V, np.array(F, dtype=np.uint32)), g.MeshBasicMaterial(color=colour)


def _vehicle_parts(vehicle: Vehicle, g, notes: list) -> tuple[list, dict]:
    """Every static piece of the vehicle (visuals or generated shapes, rotor arcs, body axes) and
    the sizes used (``L``, rotor radius)."""
    from .wrenches import rotor_poses_in_body

    L = _size(vehicle)
    rr = _rotor_radius(vehicle, L)
    parts, links = _urdf_parts(vehicle, g, notes)
    meshes = any(isinstance(p.geometry, g.TriangularMeshGeometry) for p in parts)
    m = vehicle.model
    body_link = next((f.name for f in m.frames if f.parentJoint == 1 and f.type == pin.BODY), None)
    grey = g.MeshPhongMaterial(color=0x9a9a9a)
    if body_link not in links:
        parts.append(_Part("body", 1, np.eye(4), g.Box([0.5 * L, 0.5 * L, 0.15 * L]), grey))
    if not meshes:  # arms from the body origin to each rotor (or to the joint carrying it)
        data = m.createData()
        pin.forwardKinematics(m, data, vehicle.neutral())
        for r, T in zip(vehicle.rotors, rotor_poses_in_body(vehicle)):
            jid = r.parent_joint_id
            while jid > 1 and vehicle.model.parents[jid] > 1:
                jid = vehicle.model.parents[jid]
            end = T.translation if jid <= 1 or r.joint_id == jid else (data.oMi[1].inverse() * data.oMi[jid]).translation
            n = float(np.linalg.norm(end))
            if n > 1e-6:
                parts.append(_Part(f"arm_{r.name}", 1, _T(_rot_y_to(end), 0.5 * end),
                                   g.Cylinder(n, 0.03 * L), g.MeshPhongMaterial(color=0x555555)))
    for w in vehicle.wings:
        if w.link_name not in links:
            parts.append(_Part(f"wing_{w.name}", w.parent_joint_id, np.array(w.placement),
                               g.Box([w.chord, w.span, max(0.02 * w.chord, 0.002)]),
                               g.MeshPhongMaterial(color=0xc8c8ff, opacity=0.9)))
    for r in vehicle.rotors:
        axis = np.asarray(r.axis, float)
        R = _rot_y_to(axis) @ pin.exp3(np.array([-math.pi / 2, 0.0, 0.0]))  # z -> axis
        P = np.array(r.placement) @ _T(R)
        if r.link_name not in links or r.kind == "frame":
            parts.append(_Part(f"disc_{r.name}", r.parent_joint_id, P @ _T(pin.exp3(np.array([math.pi / 2, 0, 0]))),
                               g.Cylinder(0.01 * rr, rr), g.MeshPhongMaterial(color=0x333333, opacity=0.35)))
        shape, mat = _arc_arrow(g, 0.8 * rr, 0.12 * rr, CCW_COLOUR if r.spin > 0 else CW_COLOUR)
        lift = 0.05 * rr + _thickness(vehicle, r, links)
        parts.append(_Part(f"spin_{r.name}", r.parent_joint_id, P @ _T(p=[0.0, 0.0, lift * r.spin]), shape, mat))
    for k, c in enumerate((0xff0000, 0x00aa00, 0x0000ff)):
        e = np.eye(3)[k]
        parts.append(_Part(f"axis_{'xyz'[k]}", 1, _T(_rot_y_to(e), 0.35 * L * e),
                           g.Cylinder(0.7 * L, 0.012 * L), g.MeshBasicMaterial(color=c)))
    return parts, {"L": L, "rotor_radius": rr}


# -- frames of a trajectory on the vehicle --------------------------------------------------
def _frames(vehicle: Vehicle, traj, label: str, max_frames: int) -> _Frames:
    """The trajectory on ``vehicle``'s model: joints matched by name, rotor angles zero, rotor
    speeds from ``rotor_speeds`` inputs (by rotor name) or rotor joint rates."""
    note = ""
    t = np.asarray(traj.t, float)
    if t.size > max_frames:
        times = np.linspace(t[0], t[-1], max_frames)
        s = traj.sample(times)
        t, Q, Vv, inputs = times, s.q, s.v, s.inputs
        note = f"{label}: {traj.K} samples shown at {max_frames} uniform times"
    else:
        Q, Vv, inputs = traj.q, traj.v, traj.inputs
    q = np.tile(vehicle.neutral(), (t.size, 1))
    q[:, :7] = Q[:, :7]
    q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    iq, iv, where = 7, 6, {}
    for name, nq in zip(traj.joint_names, traj.joint_nq):
        where[name] = (iq, nq, iv)
        iq, iv = iq + nq, iv + 1
    rotor_joints = {r.joint_name for r in vehicle.rotors if r.joint_name}
    for j in vehicle.joints:
        if j.name in where and j.name not in rotor_joints and where[j.name][1] == j.nq:
            a, n, _ = where[j.name]
            q[:, j.idx_q:j.idx_q + n] = Q[:, a:a + n]
    speeds = np.full((t.size, vehicle.n_rotors), np.nan)
    names = list(traj.input_names.get("rotor_speeds", ()))
    for i, r in enumerate(vehicle.rotors):
        if r.name in names and "rotor_speeds" in inputs:
            speeds[:, i] = inputs["rotor_speeds"][:, names.index(r.name)]
        elif r.joint_name in where:
            speeds[:, i] = r.direction * Vv[:, where[r.joint_name][2]]
    return _Frames(t, q, speeds, label, note)


def _static_frames(vehicle: Vehicle) -> _Frames:
    """The vehicle at its neutral configuration with its hover speeds (when it can hover)."""
    from .wrenches import hover

    try:
        h = hover(vehicle)
        sp = np.asarray(h.speeds, float) if h.feasible else np.full(vehicle.n_rotors, np.nan)
    except ValueError:
        sp = np.full(vehicle.n_rotors, np.nan)
    return _Frames(np.zeros(1), vehicle.neutral()[None, :], sp[None, :], "")


# -- scene ----------------------------------------------------------------------------------
def _set_object(scene: _Scene, g, c, path: str, geometry, material=None, T=None):
    """``geometry`` with ``material`` (or a meshcat ``Object``) at ``path``, posed by ``T``."""
    scene.commands.append(c.SetObject(geometry, material, _mp(path)).lower())
    if T is not None:
        scene.commands.append(c.SetTransform(np.asarray(T, float), _mp(path)).lower())


def _set_transform(scene: _Scene, c, path: str, T):
    scene.commands.append(c.SetTransform(np.asarray(T, float), _mp(path)).lower())


def _track(scene: _Scene, path: str, prop: str, jstype: str, times, values):
    scene.tracks.setdefault(path, {})[prop] = (jstype, np.asarray(times, float), np.asarray(values, float))


def _joint_paths(model) -> dict[int, str]:
    """Scene path of each Pinocchio joint, nested along the kinematic tree (``j1/j3/...``)."""
    paths = {0: ""}
    for j in range(1, model.njoints):
        paths[j] = f"{paths[model.parents[j]]}/j{j}"
    return paths


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    return rotation_to_quaternion(R)  # (x, y, z, w): Pinocchio's order is three.js's


def _add_flight(scene: _Scene, g, c, vehicle: Vehicle, parts: list, sizes: dict, fr: _Frames,
                k: int, colour: int, animated: bool, scale: float = 1.0):
    m = vehicle.model
    data = m.createData()
    base = f"/meshcat/mavpin/flight{k}"
    jp = {j: base + p for j, p in _joint_paths(m).items()}
    K = fr.t.size
    rotor_joint_ids = {r.joint_id for r in vehicle.rotors if r.joint_id is not None}
    local = np.empty((K, m.njoints, 4, 4))
    com_b = np.empty((K, 3))
    for i in range(K):
        pin.forwardKinematics(m, data, fr.q[i])
        com = pin.centerOfMass(m, data, fr.q[i], False)
        oMb = data.oMi[1]
        com_b[i] = oMb.actInv(com)
        for j in range(1, m.njoints):
            local[i, j] = data.liMi[j].homogeneous if j > 1 else oMb.homogeneous
    for j in range(1, m.njoints):
        moving = animated and (j == 1 or (j not in rotor_joint_ids and np.ptp(local[:, j], axis=0).max() > 1e-12))
        if moving:
            _track(scene, jp[j], "position", "vector3", fr.t, local[:, j, :3, 3])
            _track(scene, jp[j], "quaternion", "quaternion", fr.t,
                   np.array([_quat_xyzw(T[:3, :3]) for T in local[:, j]]))
        else:
            _set_transform(scene, c, jp[j], local[0, j])
    if scale != 1.0:
        scene.commands.append(c.SetProperty("scale", [scale] * 3, _mp(jp[1])).lower())
    for p in parts:
        _set_object(scene, g, c, f"{jp[p.joint_id]}/{p.name}", p.geometry, p.material, p.placement)
    L = sizes["L"]
    # centre of mass: in {b} when it does not move there, else animated in {s}
    sphere = g.Sphere(0.06 * L)
    com_mat = g.MeshBasicMaterial(color=COM_COLOUR, opacity=0.95, transparent=True, depthTest=False)
    if animated and np.ptp(com_b, axis=0).max() > 1e-9:
        _set_object(scene, g, c, f"{base}/com/ball", sphere, com_mat)
        world = np.empty((K, 3))
        for i in range(K):
            pin.forwardKinematics(m, data, fr.q[i])
            world[i] = data.oMi[1].act(scale * com_b[i])
        _track(scene, f"{base}/com", "position", "vector3", fr.t, world)
    else:
        _set_object(scene, g, c, f"{jp[1]}/com", sphere, com_mat, _T(p=com_b[0]))
    # thrust arrows: a shaft of unit length scaled along y, a head moved to its tip
    n = max(vehicle.n_rotors, 1)
    share = vehicle.mass * float(np.linalg.norm(vehicle.gravity_world)) / n
    ell = 0.6 * L
    arrow_mat = g.MeshPhongMaterial(color=THRUST_COLOUR)
    for i, r in enumerate(vehicle.rotors):
        kvec = np.asarray(r.k_thrust, float) * np.asarray(r.axis, float)
        thrust = float(np.linalg.norm(kvec)) * np.nan_to_num(fr.speeds[:, i], nan=0.0) ** 2
        length = np.maximum(thrust / share * ell, 1e-4)
        direction = r.spin * np.asarray(r.axis, float)
        a = f"{jp[r.parent_joint_id]}/thrust_{r.name}"
        _set_transform(scene, c, a, np.array(r.placement) @ _T(_rot_y_to(direction)))
        _set_object(scene, g, c, f"{a}/shaft/cyl", g.Cylinder(1.0, 0.025 * L), arrow_mat, _T(p=[0, 0.5, 0]))
        _set_object(scene, g, c, f"{a}/head/cone", g.Cylinder(0.12 * L, radiusTop=0.0, radiusBottom=0.06 * L),
                    arrow_mat, _T(p=[0, 0.06 * L, 0]))
        stretch = np.c_[np.ones(K), length, np.ones(K)]
        tip = np.c_[np.zeros(K), length, np.zeros(K)]
        if animated and np.ptp(length) > 0:
            _track(scene, f"{a}/shaft", "scale", "vector3", fr.t, stretch)
            _track(scene, f"{a}/head", "position", "vector3", fr.t, tip)
        else:
            scene.commands.append(c.SetProperty("scale", stretch[0].tolist(), _mp(f"{a}/shaft")).lower())
            _set_transform(scene, c, f"{a}/head", _T(p=tip[0]))
    if animated:
        pts = fr.q[:, :3].astype(np.float32)
        _set_object(scene, g, c, f"{base}/path", g.Line(g.PointsGeometry(pts.T),
                    g.LineBasicMaterial(color=colour, opacity=0.35, transparent=True)))
        _set_object(scene, g, c, f"{base}/trail", g.Line(g.PointsGeometry(pts.T),
                    g.LineBasicMaterial(color=colour, linewidth=2)))
        scene.flights_js.append({"label": fr.label, "colour": f"#{colour:06x}", "t": fr.t.tolist(),
                                 "trail": ["meshcat", "mavpin", f"flight{k}", "trail", "<object>"],
                                 "body": [p for p in jp[1].split("/") if p]})
    return {"thrust_length_m": ell, "thrust_share_N": share}


def _mp(path: str):
    from meshcat.path import Path as MPath

    return MPath(tuple(p for p in path.split("/") if p))


def _camera(frames: list[_Frames], L: float) -> dict:
    """A camera (world coordinates, z up) that sees every path and the vehicle: looking at the
    centre of their bounding box from the front right, above."""
    pts = np.vstack([f.q[:, :3] for f in frames])
    lo, hi = pts.min(axis=0) - 1.5 * L, pts.max(axis=0) + 1.5 * L
    centre = 0.5 * (lo + hi)
    d = 1.05 * float(np.linalg.norm(hi - lo))
    direction = np.array([0.55, -0.75, 0.5])
    eye = centre + d * direction / np.linalg.norm(direction)
    return {"position": eye.tolist(), "target": centre.tolist(), "near": max(d / 1000, 1e-3),
            "far": 20 * d + 100, "fov": 50}


def _auto_scale(frames: list[_Frames], L: float, animated: bool) -> float:
    """The drawing scale of the vehicle: 1 for the vehicle alone; for flights, large enough that
    the vehicle's span is 2.5 % of the scene's diagonal (never below 1)."""
    if not animated:
        return 1.0
    pts = np.vstack([f.q[:, :3] for f in frames])
    diag = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    return float(max(1.0, round(0.025 * diag / L, 1)))


def _animation_command(scene: _Scene, umsgpack) -> dict | None:
    """meshcat's ``set_animation`` of every track, times and values as float32 typed arrays
    (msgpack extension 0x17, which the viewer decodes to ``Float32Array``; three.js's
    ``AnimationClip.parse`` takes ``times``/``values`` arrays as they are; ``fps = 1``: times in s)."""
    if not scene.tracks:
        return None

    def f32(x):
        return umsgpack.Ext(0x17, np.ascontiguousarray(x, dtype="<f4").tobytes())

    anims = []
    for path, props in scene.tracks.items():
        tracks = [{"name": "." + prop, "type": jstype, "times": f32(t), "values": f32(np.ravel(vals))}
                  for prop, (jstype, t, vals) in props.items()]
        anims.append({"path": path, "clip": {"fps": 1, "name": "default", "tracks": tracks}})
    return {"type": "set_animation", "animations": anims, "path": "",
            "options": {"play": False, "repetitions": 1, "clampWhenFinished": True, "loopMode": 2200}}


def flights_from(trajectories, labels=None) -> list[Flight]:
    """``Flight`` objects for trajectories (labels default to ``flight 1``, ``flight 2``, ...)."""
    trajectories = list(trajectories)
    labels = list(labels) if labels is not None else [f"flight {i + 1}" for i in range(len(trajectories))]
    if len(labels) != len(trajectories):
        raise ValueError(f"{len(labels)} labels for {len(trajectories)} trajectories")
    return [Flight(t, str(lab)) for t, lab in zip(trajectories, labels)]


def _add_shapes(scene: _Scene, g, c, shapes) -> None:
    """The static :class:`Shape` s under ``world/shapes``."""
    if len(shapes) > MAX_SHAPES:
        raise ViewerError(f"{len(shapes)} shapes in one page; at most {MAX_SHAPES}")
    for i, sh in enumerate(shapes):
        size = [float(x) for x in sh.size]
        T = np.asarray(sh.pose, dtype=float)
        if sh.kind == "box":
            geometry = g.Box(size)
        elif sh.kind == "sphere":
            geometry = g.Sphere(size[0])
        elif sh.kind == "cylinder":
            geometry = g.Cylinder(size[1], size[0])
            T = T @ _T(_rot_y_to([0.0, 0.0, 1.0]))  # three.js cylinders along y
        else:
            raise ViewerError(f"shape {i}: unknown kind {sh.kind!r}; choose box, sphere or cylinder")
        material = g.MeshLambertMaterial(color=int(sh.colour), opacity=float(sh.opacity), transparent=sh.opacity < 1)
        _set_object(scene, g, c, f"world/shapes/{i}", geometry, material, T)


def page_html(vehicle: Vehicle, flights=(), title: str | None = None, max_frames: int = MAX_FRAMES,
              vehicle_scale: float | None = None, shapes=()) -> str:
    """The HTML text of a page with ``vehicle`` alone (no flights: at its neutral configuration
    with its hover thrust) or flying every :class:`Flight` of ``flights`` (or trajectories).

    ``vehicle_scale``: the vehicle is drawn that many times its size about its body origin
    (paths stay true to scale); ``None``: 1 for the vehicle alone, else the smallest scale ≥ 1
    that makes its span 2.5 % of the scene's diagonal (the page's legend states the scale).
    ``shapes``: static :class:`Shape` s of the world drawn with it (a plan's obstacles and gates)."""
    g, c, umsgpack = _meshcat()
    flights = [f if isinstance(f, Flight) else Flight(f, f"flight {i + 1}") for i, f in enumerate(flights)]
    if len(flights) > MAX_FLIGHTS:
        raise ViewerError(f"{len(flights)} trajectories in one page; at most {MAX_FLIGHTS}")
    if not (isinstance(max_frames, int) and max_frames >= 2):
        raise ValueError(f"max_frames={max_frames!r} must be an integer >= 2")
    scene = _Scene()
    _add_shapes(scene, g, c, list(shapes))
    parts, sizes = _vehicle_parts(vehicle, g, scene.notes)
    animated = bool(flights)
    frames = [_frames(vehicle, f.trajectory, f.label or f"flight {i + 1}", max_frames)
              for i, f in enumerate(flights)] or [_static_frames(vehicle)]
    if vehicle_scale is None:
        scale = _auto_scale(frames, sizes["L"], animated)
    elif isinstance(vehicle_scale, (int, float)) and math.isfinite(vehicle_scale) and 0 < vehicle_scale <= 1000:
        scale = float(vehicle_scale)
    else:
        raise ValueError(f"vehicle_scale={vehicle_scale!r} must be a number in (0, 1000] (or None: automatic)")
    if scale != 1.0:
        scene.notes.append(f"vehicle drawn {scale:g} times its size (paths true to scale)")
    info = {}
    mesh_triangles = sum(p.geometry.faces.shape[0] for p in parts if _is_mesh(g, p))
    boxed = [_boxed(g, p) if _is_mesh(g, p) else p for p in parts]
    shown = 0
    for k, fr in enumerate(frames):
        use = parts if shown + mesh_triangles <= MAX_MESH_TRIANGLES or k == 0 else boxed
        shown += mesh_triangles if use is parts else 0
        if use is boxed and boxed is not parts:
            scene.notes.append(f"{fr.label}: meshes drawn as their bounding boxes (more than "
                               f"{MAX_MESH_TRIANGLES} triangles in the page)")
        info = _add_flight(scene, g, c, vehicle, use, sizes, fr, k, COLOURS[k % len(COLOURS)], animated,
                           scale)
        if fr.note:
            scene.notes.append(fr.note)
        if np.isnan(fr.speeds).any():
            scene.notes.append(f"{fr.label or vehicle.name}: rotor speeds unknown for "
                               f"{int(np.isnan(fr.speeds).any(axis=0).sum())} rotor(s): no thrust arrow")
    camera = _camera(frames, sizes["L"] * scale)
    anim = _animation_command(scene, umsgpack)
    blobs = [umsgpack.packb(cmd) for cmd in scene.commands]
    if anim is not None:
        blobs.append(umsgpack.packb(anim))
    duration = float(max(f.t[-1] for f in frames)) if animated else 0.0
    t0 = float(min(f.t[0] for f in frames)) if animated else 0.0
    config = {"title": title or vehicle.name, "vehicle": vehicle.name, "duration": duration, "t0": t0,
              "camera": camera, "scale": scale,
              "flights": scene.flights_js, "notes": scene.notes,
              "thrust": (f"thrust arrows: {info['thrust_length_m']:.3g} m = m g / n = "
                         f"{info['thrust_share_N']:.3g} N per rotor")}
    return _page(config, [base64.b64encode(b).decode("ascii") for b in blobs])


def write_html(path, vehicle: Vehicle, flights=(), title: str | None = None,
               max_frames: int = MAX_FRAMES, vehicle_scale: float | None = None, shapes=()) -> Path:
    """Write :func:`page_html` to ``path`` (UTF-8) and return the path; refuses (``ViewerError``)
    a page larger than :data:`MAX_PAGE_BYTES`."""
    text = page_html(vehicle, flights, title, max_frames, vehicle_scale, shapes).encode("utf-8")
    if len(text) > MAX_PAGE_BYTES:
        raise ViewerError(f"the page would be {len(text) / 2**20:.3g} MiB, more than "
                          f"{MAX_PAGE_BYTES / 2**20:.3g} MiB; show fewer trajectories or frames (max_frames)")
    p = Path(path)
    p.write_bytes(text)
    return p


# -- the page -------------------------------------------------------------------------------
_CSP = ("default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
        "img-src data: blob:; connect-src data: blob:; worker-src blob:")

_STYLE = """
body { margin: 0; font: 13px/1.35 system-ui, sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#mv-bar { position: fixed; left: 0; right: 0; bottom: 0; padding: 6px 10px; display: flex;
  gap: 10px; align-items: center; background: rgba(255,255,255,0.88); color: #111; }
#mv-bar button { font: inherit; min-width: 64px; }
#mv-slider { flex: 1; }
#mv-legend { position: fixed; left: 8px; top: 8px; max-width: 46vw; padding: 6px 9px;
  background: rgba(255,255,255,0.85); color: #111; border-radius: 4px; }
#mv-legend .sw { display: inline-block; width: 18px; height: 4px; margin-right: 6px; vertical-align: middle; }
#mv-legend .note { color: #555; font-size: 12px; }
"""

_SCRIPT = r"""
(function () {
  const cfg = JSON.parse(document.getElementById("mv-config").textContent);
  const blobs = JSON.parse(document.getElementById("mv-scene").textContent);
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  for (const b of blobs) {
    const bin = atob(b), bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }
  // the camera without a parent, in three.js's own world (y up); meshcat's scene root turns
  // {s} (z up) into it by Rx(-90 deg): (x, y, z) -> (x, z, -y)
  const cam = cfg.camera, camera = viewer.camera, w = (p) => [p[0], p[2], -p[1]];
  viewer.controls.dispose();
  if (camera.parent) camera.parent.remove(camera);
  camera.up.set(0, 1, 0);
  camera.position.fromArray(w(cam.position));
  camera.near = cam.near; camera.far = cam.far; camera.fov = cam.fov;
  viewer.set_camera(camera);
  viewer.controls.target.fromArray(w(cam.target));
  viewer.controls.update();
  viewer.set_3d_pane_size();
  const an = viewer.animator;
  try { an.folder.domElement.style.display = "none"; } catch (e) {}
  for (const a of an.actions) { a.play(); }
  const legend = document.getElementById("mv-legend");
  const add = (html) => { const d = document.createElement("div"); d.innerHTML = html; legend.appendChild(d); return d; };
  const esc = (s) => String(s).replace(/[&<>"]/g, (ch) => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;"}[ch]));
  add("<b>" + esc(cfg.title) + "</b>");
  for (const f of cfg.flights) add('<span class="sw" style="background:' + f.colour + '"></span>' + esc(f.label));
  add('<span class="note">' + esc(cfg.thrust) + "; green/orange arc: rotor turns counter-clockwise/clockwise " +
      "seen from its thrust side; magenta: centre of mass; body axes x red, y green, z blue; grid 0.5 m</span>");
  for (const n of cfg.notes) add('<span class="note">' + esc(n) + "</span>");
  const trails = cfg.flights.map((f) => viewer.scene_tree.find(f.trail).object);
  const bodies = cfg.flights.map((f) => viewer.scene_tree.find(f.body).object);
  const slider = document.getElementById("mv-slider"), label = document.getElementById("mv-time");
  const button = document.getElementById("mv-play"), speed = document.getElementById("mv-speed");
  const T0 = cfg.t0, T1 = cfg.duration;
  let t = T0, playing = false, last = null;
  function count(times, tq) { let lo = 0, hi = times.length; while (lo < hi) { const m = (lo + hi) >> 1; if (times[m] <= tq) lo = m + 1; else hi = m; } return lo; }
  function show() {
    an.seek(t);
    cfg.flights.forEach((f, i) => { const tr = trails[i]; if (tr && tr.geometry) tr.geometry.setDrawRange(0, Math.max(1, count(f.t, t))); });
    slider.value = String(t);
    label.textContent = "t = " + t.toFixed(2) + " s / " + T1.toFixed(2) + " s";
    button.textContent = playing ? "pause" : "play";
    viewer.set_dirty();
  }
  function tick(now) {
    if (playing) {
      if (last !== null) t += (now - last) / 1000 * parseFloat(speed.value);
      if (t >= T1) { t = T1; playing = false; }
      show();
    }
    last = now;
    requestAnimationFrame(tick);
  }
  if (cfg.flights.length === 0) {
    document.getElementById("mv-bar").style.display = "none";
  } else {
    slider.min = String(T0); slider.max = String(T1); slider.step = String(Math.max((T1 - T0) / 2000, 1e-4));
    slider.addEventListener("input", () => { playing = false; t = parseFloat(slider.value); show(); });
    button.addEventListener("click", () => { if (!playing && t >= T1) t = T0; playing = !playing; last = null; show(); });
    show();
    playing = true;
    requestAnimationFrame(tick);
  }
  window.mavpin = {
    duration: T1, t0: T0,
    time: () => t, playing: () => playing,
    play: () => { if (t >= T1) t = T0; playing = true; last = null; show(); },
    pause: () => { playing = false; show(); },
    seek: (x) => { playing = false; t = Math.min(Math.max(x, T0), T1); show(); },
    setSpeed: (x) => {  // any replay speed factor > 0 (the menu offers 0.1 to 4)
      let o = Array.from(speed.options).find((e) => parseFloat(e.value) === x);
      if (!o) { o = document.createElement("option"); o.value = String(x); o.textContent = x + "×"; speed.appendChild(o); }
      speed.value = o.value;
    },
    bodyPositions: () => bodies.map((b) => { b.updateMatrixWorld(true); const e = b.matrixWorld.elements; return [e[12], -e[14], e[13]]; }),  // back to {s}
  };
  document.body.setAttribute("data-mavpin-ready", "1");
})();
"""


def _page(config: dict, blobs: list[str]) -> str:
    esc_json = lambda obj: json.dumps(obj).replace("</", "<\\/")  # noqa: E731
    title = html.escape(f"mavpin: {config['title']}")
    return f"""<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="{_CSP}">
<title>{title}</title>
<style>{_STYLE}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="mv-legend"></div>
<div id="mv-bar"><button id="mv-play" type="button">play</button>
<input id="mv-slider" type="range" min="0" max="1" step="0.001" value="0" aria-label="time [s]">
<span id="mv-time">t = 0 s</span>
<label>speed <select id="mv-speed"><option value="0.1">0.1×</option><option value="0.25">0.25×</option><option value="0.5">0.5×</option>
<option value="1" selected>1×</option><option value="2">2×</option><option value="4">4×</option></select></label></div>
<script type="application/json" id="mv-config">{esc_json(config)}</script>
<script type="application/json" id="mv-scene">{esc_json(blobs)}</script>
<script>{_viewer_script()}</script>
<script>{_SCRIPT}</script>
</body>
</html>
"""
