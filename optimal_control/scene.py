"""Scenes: obstacles the vehicle keeps clear of and gates it passes through, in the world ``{s}``.

All positions are in the world frame ``{s}`` (``z`` up) [m]; angles of the TOML form are in
degrees. A :class:`Scene` holds

* obstacles: :class:`Sphere`, vertical :class:`Cylinder` (optionally capped in ``z``),
  :class:`Box` (any pose: centre, edge lengths, rotation ``R_sbox``) and :class:`HalfSpace`
  (floor, walls: the solid side is behind its normal);
* :class:`Gate` s: rectangles the path passes through, in their order;
* a safety ``margin`` [m]: every obstacle is kept at least ``margin`` away from the vehicle's
  bounding sphere (:mod:`optimal_control.vehicle_bounds`), i.e. the body origin at least the
  *clearance* ``δ = vehicle radius + margin`` from every obstacle. The NLP's rows hold
  ``δ + allowance`` (:data:`ALLOWANCE`) at the nodes and the middles of the intervals; the
  replay checks ``δ`` (less 1 mm) along its fine grid.

Two kinds of geometry, on purpose:

* :meth:`Obstacle.distance` (numpy, exact): the Euclidean distance of points from the obstacle
  (negative inside); the replay's closest approach (:func:`scene_report`) uses it;
* :meth:`Obstacle.constraint` (CasADi, smooth): an expression ``c(p)`` whose ``c ≥ 0`` implies
  ``distance(p) ≥ δ``, for the NLP's rows at the stage nodes
  (:mod:`optimal_control.transcriptions.shooting`):

  - sphere: ``‖p − c‖² − (r + δ)²``; infinite cylinder: ``(x − cx)² + (y − cy)² − (r + δ)²``;
  - half-space: ``n·(p − p₀) − δ`` (linear);
  - box (and capped cylinder): the face distances ``d_j`` (six planes of the box in its own
    frame; for a capped cylinder the radial distance ``√(ρ² + ε²) − ε − r`` with
    ``ε = 1 mm`` and the two caps) combined by the smooth maximum
    ``LSE_s(d) = s · ln Σ exp(d_j / s)`` with smoothing length ``s = Scene.smoothing``
    (default 0.02 m): ``c = LSE_s(d) − δ − s ln n``. Since ``max d ≤ LSE_s(d) ≤ max d + s ln n``
    and the distance from a convex body is at least its largest face distance, ``c ≥ 0``
    implies ``distance ≥ δ``. It is conservative by up to ``s ln n`` (3.6 cm for a box at the
    default) beside a face and keeps the inflated box's sharp edges (up to ``(√3 − 1) δ`` more
    at a corner).

Gates: a rectangle of ``width`` (horizontal) × ``height`` (along ``z_s``) centred at ``center``,
its normal ``n = Rot(z, yaw) x_s`` the direction of passage. The NLP holds the body origin in the
gate's plane at one node (the gate's time, given or taken from the scene-aware guess), within the
rectangle shrunk by the clearance ``δ`` (three linear rows). The frame of a gate is not an obstacle
(model it with boxes if it is).

:func:`scene_report` measures, along the fine replay, the closest approach of the vehicle's
bounding sphere to every obstacle and where the path crosses every gate's plane.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

SMOOTHING = 0.02
"""Default smoothing length ``s`` of the box and capped-cylinder constraints [m]."""
ALLOWANCE = 0.02
"""Default allowance [m] the NLP's clearance rows add for the path between their samples (the
nodes and the middles of the intervals): a chord of length ``c`` between two samples outside a
cylinder or sphere of inflated radius ``ρ`` dips into it by at most ``ρ − √(ρ² − c²/4)``
(2.5 cm for ``ρ`` = 0.55 m and ``c`` = 0.33 m, a phantom2 at 2.5 m/s with N = 30 over 8 s)."""
RADIAL_EPS = 1e-3
"""``ε`` of the smooth radial distance ``√(ρ² + ε²) − ε`` of a capped cylinder [m]."""
APPROACH_TOLERANCE = 1e-3
"""The replay may come closer than the margin by this much [m] (issue 15: margin − 1 mm)."""


class SceneError(ValueError):
    """A scene that cannot be used (bad values, a start or target inside an obstacle)."""


def _vec(name, x, n):
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise SceneError(f"{name} must be {n} finite numbers, got {np.asarray(x).tolist()}")
    return a


def _positive(name, x):
    x = float(x)
    if not (np.isfinite(x) and x > 0):
        raise SceneError(f"{name} must be a positive finite number [m], got {x!r}")
    return x


def rotation_zyx(yaw_deg: float = 0.0, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """``Rot(z, ψ) Rot(y, θ) Rot(x, φ)`` from degrees (``docs/conventions.md``)."""
    c, s = np.cos(np.radians([yaw_deg, pitch_deg, roll_deg])), np.sin(np.radians([yaw_deg, pitch_deg, roll_deg]))
    Rz = np.array([[c[0], -s[0], 0], [s[0], c[0], 0], [0, 0, 1]])
    Ry = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
    Rx = np.array([[1, 0, 0], [0, c[2], -s[2]], [0, s[2], c[2]]])
    return Rz @ Ry @ Rx


def _lse_constraint(d, clearance, s):
    """``LSE_s(d) − δ − s ln n`` of CasADi face distances ``d`` (module docstring), shifted by
    their maximum for range (the value and its derivatives do not depend on the shift)."""
    import casadi as ca

    d = ca.vertcat(*d)
    m = ca.mmax(d)
    return m + s * ca.log(ca.sum1(ca.exp((d - m) / s))) - clearance - s * np.log(d.numel())


class Obstacle:
    """Base class: ``distance(points)`` (numpy, exact, (K, 3) → (K,)) and ``constraint(p, δ, s)``
    (CasADi, smooth, ``≥ 0`` ⇒ distance ≥ δ)."""

    kind = "obstacle"
    name = ""

    def label(self) -> str:
        return f"{self.kind} {self.name!r}" if self.name else self.kind

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds ``(lo, hi)`` (±inf where unbounded)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Sphere(Obstacle):
    center: np.ndarray
    radius: float
    name: str = ""
    kind = "sphere"

    def __post_init__(self):
        object.__setattr__(self, "center", _vec("sphere center", self.center, 3))
        object.__setattr__(self, "radius", _positive("sphere radius", self.radius))

    def distance(self, P):
        return np.linalg.norm(np.atleast_2d(P) - self.center, axis=1) - self.radius

    def constraint(self, p, clearance, s=SMOOTHING):
        d = p - self.center
        return d[0] ** 2 + d[1] ** 2 + d[2] ** 2 - (self.radius + clearance) ** 2

    def extent(self):
        return self.center - self.radius, self.center + self.radius

    def as_dict(self):
        return {"kind": self.kind, "name": self.name, "center": self.center.tolist(), "radius": self.radius}


@dataclass(frozen=True)
class Cylinder(Obstacle):
    """Vertical cylinder: axis through ``center`` (x, y) along ``z_s``, between ``z_min`` and
    ``z_max`` (±inf: unbounded)."""

    center: np.ndarray
    radius: float
    z_min: float = -np.inf
    z_max: float = np.inf
    name: str = ""
    kind = "cylinder"

    def __post_init__(self):
        object.__setattr__(self, "center", _vec("cylinder center (x, y)", self.center, 2))
        object.__setattr__(self, "radius", _positive("cylinder radius", self.radius))
        lo, hi = float(self.z_min), float(self.z_max)
        if np.isnan(lo) or np.isnan(hi) or not lo < hi:
            raise SceneError(f"cylinder z range must have z_min < z_max, got [{lo}, {hi}]")
        object.__setattr__(self, "z_min", lo)
        object.__setattr__(self, "z_max", hi)

    @property
    def capped(self) -> bool:
        return bool(np.isfinite(self.z_min) or np.isfinite(self.z_max))

    def distance(self, P):
        P = np.atleast_2d(P)
        dr = np.linalg.norm(P[:, :2] - self.center, axis=1) - self.radius
        dz = np.maximum(self.z_min - P[:, 2], P[:, 2] - self.z_max)
        out = np.hypot(np.maximum(dr, 0), np.maximum(dz, 0)) + np.minimum(np.maximum(dr, dz), 0)
        return out

    def constraint(self, p, clearance, s=SMOOTHING):
        import casadi as ca

        dx, dy = p[0] - self.center[0], p[1] - self.center[1]
        if not self.capped:
            return dx ** 2 + dy ** 2 - (self.radius + clearance) ** 2
        d = [ca.sqrt(dx ** 2 + dy ** 2 + RADIAL_EPS ** 2) - RADIAL_EPS - self.radius]
        if np.isfinite(self.z_max):
            d.append(p[2] - self.z_max)
        if np.isfinite(self.z_min):
            d.append(self.z_min - p[2])
        return _lse_constraint(d, clearance, s)

    def extent(self):
        c, r = self.center, self.radius
        return np.array([c[0] - r, c[1] - r, self.z_min]), np.array([c[0] + r, c[1] + r, self.z_max])

    def as_dict(self):
        return {"kind": self.kind, "name": self.name, "center": self.center.tolist(), "radius": self.radius,
                "z_min": self.z_min, "z_max": self.z_max}


@dataclass(frozen=True)
class Box(Obstacle):
    """Box of edge lengths ``size`` along its own axes, centred at ``center``, rotated by
    ``rotation`` = ``R_s,box`` (its axes in ``{s}``)."""

    center: np.ndarray
    size: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    name: str = ""
    kind = "box"

    def __post_init__(self):
        object.__setattr__(self, "center", _vec("box center", self.center, 3))
        size = _vec("box size", self.size, 3)
        if np.any(size <= 0):
            raise SceneError(f"box size must be three positive edge lengths [m], got {size.tolist()}")
        object.__setattr__(self, "size", size)
        R = np.asarray(self.rotation, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or np.linalg.norm(R.T @ R - np.eye(3)) > 1e-9 \
                or np.linalg.det(R) < 0:
            raise SceneError("box rotation must be a 3×3 rotation matrix")
        object.__setattr__(self, "rotation", R)

    def distance(self, P):
        q = np.abs((np.atleast_2d(P) - self.center) @ self.rotation) - 0.5 * self.size
        return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)

    def constraint(self, p, clearance, s=SMOOTHING):
        import casadi as ca

        q = ca.DM(self.rotation.T) @ (p - ca.DM(self.center))
        h = 0.5 * self.size
        d = [q[i] - h[i] for i in range(3)] + [-q[i] - h[i] for i in range(3)]
        return _lse_constraint(d, clearance, s)

    def extent(self):
        r = np.abs(self.rotation) @ (0.5 * self.size)
        return self.center - r, self.center + r

    def as_dict(self):
        return {"kind": self.kind, "name": self.name, "center": self.center.tolist(), "size": self.size.tolist(),
                "rotation": self.rotation.tolist()}


@dataclass(frozen=True)
class HalfSpace(Obstacle):
    """The solid half-space behind the plane through ``point`` with unit ``normal`` pointing
    into free space (a floor: point (0, 0, 0), normal (0, 0, 1))."""

    point: np.ndarray
    normal: np.ndarray
    name: str = ""
    kind = "halfspace"

    def __post_init__(self):
        object.__setattr__(self, "point", _vec("halfspace point", self.point, 3))
        n = _vec("halfspace normal", self.normal, 3)
        if np.linalg.norm(n) < 1e-9:
            raise SceneError("halfspace normal must be a nonzero vector")
        object.__setattr__(self, "normal", n / np.linalg.norm(n))

    def distance(self, P):
        return (np.atleast_2d(P) - self.point) @ self.normal

    def constraint(self, p, clearance, s=SMOOTHING):
        d = p - self.point
        return self.normal[0] * d[0] + self.normal[1] * d[1] + self.normal[2] * d[2] - clearance

    def extent(self):
        return np.full(3, -np.inf), np.full(3, np.inf)

    def as_dict(self):
        return {"kind": self.kind, "name": self.name, "point": self.point.tolist(), "normal": self.normal.tolist()}


@dataclass(frozen=True)
class Gate:
    """A rectangle the path passes through: centre [m], ``width`` (horizontal, along
    ``Rot(z, yaw) y_s``) and ``height`` (along ``z_s``) [m], passage direction
    ``normal = Rot(z, yaw) x_s``; ``time`` [s] of passage (``None``: from the scene-aware guess)."""

    center: np.ndarray
    width: float
    height: float
    yaw_deg: float = 0.0
    time: float | None = None
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "center", _vec("gate center", self.center, 3))
        object.__setattr__(self, "width", _positive("gate width", self.width))
        object.__setattr__(self, "height", _positive("gate height", self.height))
        if not np.isfinite(self.yaw_deg):
            raise SceneError(f"gate yaw must be finite [deg], got {self.yaw_deg!r}")
        if self.time is not None and not (np.isfinite(self.time) and self.time > 0):
            raise SceneError(f"gate time must be a positive number of seconds, got {self.time!r}")

    @property
    def axes(self) -> np.ndarray:
        """Rows: normal ``n``, width axis ``e_w``, height axis ``e_h = z_s`` (in ``{s}``)."""
        psi = np.radians(self.yaw_deg)
        return np.array([[np.cos(psi), np.sin(psi), 0.0], [-np.sin(psi), np.cos(psi), 0.0], [0.0, 0.0, 1.0]])

    def label(self) -> str:
        return f"gate {self.name!r}" if self.name else "gate"

    def as_dict(self):
        return {"kind": "gate", "name": self.name, "center": self.center.tolist(), "width": self.width,
                "height": self.height, "yaw_deg": self.yaw_deg, "time": self.time}


OBSTACLE_TYPES = (Sphere, Cylinder, Box, HalfSpace)


@dataclass(frozen=True)
class Scene:
    """Obstacles, gates (in order) and the safety ``margin`` [m] (module docstring).

    ``vehicle_radius`` [m] overrides the vehicle's bounding sphere
    (:func:`optimal_control.vehicle_bounds.bounding_sphere`; ``None``: from the URDF);
    ``smoothing`` [m] is the smoothing length of box and capped-cylinder rows; ``region``
    ``(lo, hi)`` (two 3-vectors [m]) bounds the search of the scene-aware guess (``None``: the
    obstacles, gates and end points, grown by 2 m); ``start``, ``target`` [m] and ``duration``
    [s]: the end points and horizon ``mavpin plan --scene`` uses when its options give none;
    ``allowance`` [m] (:data:`ALLOWANCE`) is added to the clearance of the NLP's obstacle rows
    for the path between their samples (the replay checks the margin itself).
    """

    obstacles: tuple = ()
    gates: tuple = ()
    margin: float = 0.1
    name: str = "scene"
    vehicle_radius: float | None = None
    smoothing: float = SMOOTHING
    region: tuple | None = None
    allowance: float = ALLOWANCE
    start: np.ndarray | None = None
    target: np.ndarray | None = None
    duration: float | None = None

    def __post_init__(self):
        for key in ("start", "target"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, _vec(f"scene {key}", getattr(self, key), 3))
        if self.duration is not None:
            object.__setattr__(self, "duration", _positive("scene duration [s]", self.duration))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "gates", tuple(self.gates))
        for o in self.obstacles:
            if not isinstance(o, OBSTACLE_TYPES):
                raise SceneError(f"scene obstacles must be Sphere, Cylinder, Box or HalfSpace, got {type(o).__name__}")
        for g in self.gates:
            if not isinstance(g, Gate):
                raise SceneError(f"scene gates must be Gate objects, got {type(g).__name__}")
        m = float(self.margin)
        if not (np.isfinite(m) and m >= 0):
            raise SceneError(f"margin must be a finite number >= 0 [m], got {self.margin!r}")
        object.__setattr__(self, "margin", m)
        if self.vehicle_radius is not None:
            object.__setattr__(self, "vehicle_radius", _positive("vehicle_radius", self.vehicle_radius))
        object.__setattr__(self, "smoothing", _positive("smoothing", self.smoothing))
        a = float(self.allowance)
        if not (np.isfinite(a) and 0 <= a <= 1):
            raise SceneError(f"allowance must be in [0, 1] m, got {self.allowance!r}")
        object.__setattr__(self, "allowance", a)
        if self.region is not None:
            lo, hi = _vec("region lower corner", self.region[0], 3), _vec("region upper corner", self.region[1], 3)
            if np.any(hi <= lo):
                raise SceneError(f"region needs lower < upper on every axis, got {lo.tolist()} and {hi.tolist()}")
            object.__setattr__(self, "region", (lo, hi))

    @classmethod
    def from_toml(cls, path) -> "Scene":
        """The scene of a TOML file (``docs/scenes.md``); errors are :class:`SceneFormatError`
        naming the file, the element and the value."""
        from .scene_file import read_scene

        return read_scene(path)

    def as_dict(self) -> dict:
        return {"name": self.name, "margin_m": self.margin, "vehicle_radius_m": self.vehicle_radius,
                "smoothing_m": self.smoothing, "allowance_m": self.allowance,
                "region": None if self.region is None else [self.region[0].tolist(), self.region[1].tolist()],
                "start": None if self.start is None else self.start.tolist(),
                "target": None if self.target is None else self.target.tolist(), "duration_s": self.duration,
                "obstacles": [o.as_dict() for o in self.obstacles], "gates": [g.as_dict() for g in self.gates]}

    @property
    def digest(self) -> str:
        """A short hash of the scene's content (planners are built per scene)."""
        return hashlib.sha256(json.dumps(self.as_dict(), sort_keys=True).encode()).hexdigest()[:12]

    def distances(self, P) -> np.ndarray:
        """(K, n_obstacles) exact distances of points ``P`` (K, 3) [m] from every obstacle."""
        P = np.atleast_2d(np.asarray(P, dtype=float))
        if not self.obstacles:
            return np.zeros((len(P), 0))
        return np.stack([o.distance(P) for o in self.obstacles], axis=1)

    def clearance_rows(self, p, clearance):
        """The smooth rows ``c_j(p) ≥ 0`` (CasADi) of every obstacle at the body origin ``p``."""
        return [o.constraint(p, clearance, self.smoothing) for o in self.obstacles]


@dataclass(frozen=True)
class Waypoint:
    """A position of the body origin in ``{s}`` [m] to pass, at ``time`` [s] (``None``: from the
    scene-aware guess's arc length); the plan holds it at the node nearest that time."""

    position: np.ndarray
    time: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "position", _vec("waypoint position", self.position, 3))
        if self.time is not None and not (np.isfinite(self.time) and self.time > 0):
            raise SceneError(f"waypoint time must be a positive number of seconds, got {self.time!r}")


def check_end_points(scene: Scene, clearance: float, points: dict) -> None:
    """Refuse end points (``{"start": p, "target": p}``) closer than ``clearance`` to an obstacle."""
    for label, p in points.items():
        d = scene.distances(np.asarray(p, dtype=float)[None, :])[0]
        for o, di in zip(scene.obstacles, d):
            if di < clearance - 1e-9:
                raise SceneError(f"the {label} position {np.round(p, 4).tolist()} m is {di:.3f} m from "
                                 f"{o.label()}, less than the clearance {clearance:.3f} m (vehicle radius "
                                 f"+ margin): move it or shrink the obstacle")


def gate_crossings(gate: Gate, times, P, after: float = -np.inf):
    """The first crossing of ``gate``'s plane along the polyline ``P`` (K, 3) at ``times`` (K,)
    after ``after`` [s], in the passage direction: ``(t, point)`` or ``None``."""
    n = gate.axes[0]
    s = (P - gate.center) @ n
    for k in range(len(P) - 1):
        if times[k + 1] <= after:
            continue
        if s[k] < 0 <= s[k + 1]:
            a = -s[k] / (s[k + 1] - s[k]) if s[k + 1] != s[k] else 0.0
            return float(times[k] + a * (times[k + 1] - times[k])), P[k] + a * (P[k + 1] - P[k])
    return None


def scene_report(scene: Scene, vehicle_radius: float, times, P, waypoints=(), tol: float = APPROACH_TOLERANCE) -> dict:
    """Closest approach of the vehicle's bounding sphere (radius ``vehicle_radius``, centred at the
    body origin) to every obstacle along the points ``P`` (K, 3) at ``times`` (K,) (the fine
    replay), every gate's passage (in order), the waypoints' misses; ``violations``: readable
    strings of everything closer than ``margin − tol``, a gate missed or passed outside its
    rectangle shrunk by the clearance (``tol`` of slack), a waypoint missed by more than ``tol``.
    Distances [m], times [s]."""
    times, P = np.asarray(times, dtype=float), np.atleast_2d(np.asarray(P, dtype=float))
    D = scene.distances(P)
    obstacles, violations = [], []
    for j, o in enumerate(scene.obstacles):
        k = int(np.argmin(D[:, j]))
        approach = float(D[k, j] - vehicle_radius)
        ok = approach >= scene.margin - tol
        obstacles.append({"obstacle": o.label(), "closest_approach_m": approach, "margin_m": scene.margin,
                          "at_time_s": float(times[k]), "at_position_m": P[k].tolist(), "ok": bool(ok)})
        if not ok:
            violations.append(f"the vehicle's bounding sphere comes within {approach:.4f} m of {o.label()} at "
                              f"t={times[k]:.3f} s (margin {scene.margin:g} m, tolerance {tol:g} m)")
    gates, after = [], -np.inf
    delta = vehicle_radius + scene.margin
    for g in scene.gates:
        hit = gate_crossings(g, times, P, after)
        if hit is None:
            gates.append({"gate": g.label(), "passed": False, "ok": False})
            violations.append(f"the path does not pass {g.label()} (in order, along its normal)")
            continue
        t, x = hit
        after = t
        a, b = (x - g.center) @ g.axes[1], (x - g.center) @ g.axes[2]
        edge = float(min(0.5 * g.width - abs(a), 0.5 * g.height - abs(b)) - vehicle_radius)  # frame clearance
        ok = edge >= scene.margin - tol
        gates.append({"gate": g.label(), "passed": True, "time_s": t, "point_m": x.tolist(),
                      "frame_clearance_m": edge, "margin_m": scene.margin, "ok": bool(ok)})
        if not ok:
            violations.append(f"the path passes {g.label()} at t={t:.3f} s with {edge:.4f} m between the "
                              f"bounding sphere and the gate's edge (margin {scene.margin:g} m)")
    wps = []
    for i, w in enumerate(waypoints):
        t = w.time
        k = int(np.argmin(np.abs(times - t)))
        miss = float(np.linalg.norm(P[k] - w.position))
        ok = miss <= tol
        wps.append({"waypoint": i, "time_s": float(times[k]), "position_m": w.position.tolist(),
                    "miss_m": miss, "ok": bool(ok)})
        if not ok:
            violations.append(f"the replay misses waypoint {i} {w.position.tolist()} m by {miss:.4f} m at "
                              f"t={times[k]:.3f} s (tolerance {tol:g} m)")
    closest = min((o["closest_approach_m"] for o in obstacles), default=float("inf"))
    return {"scene": scene.name, "vehicle_radius_m": vehicle_radius, "margin_m": scene.margin,
            "clearance_m": delta, "closest_approach_m": closest, "obstacles": obstacles, "gates": gates,
            "waypoints": wps, "points": int(len(P)), "violations": violations}
