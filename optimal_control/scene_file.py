"""The scene file (TOML, ``docs/scenes.md``) and its hardened reader.

A scene file is read as the vehicle files are: at most :data:`MAX_SCENE_BYTES`, UTF-8, TOML,
nesting at most :data:`MAX_DEPTH` deep, at most :data:`MAX_ELEMENTS` obstacles and gates; every
key is known, every number finite and in range. A bad file raises :class:`SceneFormatError`,
one line naming the file, the element (``[[box]] #2 name="left"``), the value (short, with
control characters escaped, never a line of the file) and what would be right.

Positions in the world frame ``{s}`` (``z`` up) [m], angles [deg], times [s]::

    name = "window"
    margin = 0.1                 # safety margin beyond the vehicle's bounding sphere [m]
    # vehicle_radius = 0.35      # instead of the URDF's bounding sphere [m]
    # smoothing = 0.02           # smoothing length of box rows [m]
    # allowance = 0.02           # added to the NLP's clearance for the path between samples [m]
    # region = [[-2, -4, 0], [10, 4, 5]]   # search region of the scene-aware guess [m]
    # start = [0, 0, 1]; target = [7, 6, 1.5]; duration = 6   # defaults of mavpin plan --scene [m, s]

    [[sphere]]     # center [x, y, z], radius
    [[cylinder]]   # center [x, y], radius, optional z = [z_min, z_max]
    [[box]]        # center [x, y, z], size [lx, ly, lz] (edge lengths), optional yaw, pitch, roll
    [[halfspace]]  # point [x, y, z], normal [nx, ny, nz] (into free space)
    [[gate]]       # center [x, y, z], width, height, optional yaw (passage direction), time
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mavpin.description.errors import printable

from .scene import Box, Cylinder, Gate, HalfSpace, Scene, SceneError, Sphere, rotation_zyx

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

MAX_SCENE_BYTES = 2**20
"""Largest scene file [bytes] (1 MiB)."""
MAX_ELEMENTS = 500
"""Most obstacles plus gates in a scene (each is a constraint row at every node)."""
MAX_DEPTH = 4
"""Deepest nesting of tables and arrays (``region`` needs 3: document → array → array)."""
MAX_COORDINATE = 1e4
"""Largest coordinate, length or radius [m] (10 km)."""
MAX_NAME = 64
"""Longest element or scene name [characters]."""

TOP_KEYS = ("name", "margin", "vehicle_radius", "smoothing", "allowance", "region", "start", "target", "duration",
            "sphere", "cylinder", "box", "halfspace", "gate")
ELEMENT_KEYS = {
    "sphere": {"name": "a name", "center": "[x, y, z] in m", "radius": "a radius in m"},
    "cylinder": {"name": "a name", "center": "[x, y] in m", "radius": "a radius in m",
                 "z": "[z_min, z_max] in m"},
    "box": {"name": "a name", "center": "[x, y, z] in m", "size": "[lx, ly, lz] edge lengths in m",
            "yaw": "deg", "pitch": "deg", "roll": "deg"},
    "halfspace": {"name": "a name", "point": "[x, y, z] in m", "normal": "[nx, ny, nz] into free space"},
    "gate": {"name": "a name", "center": "[x, y, z] in m", "width": "m", "height": "m",
             "yaw": "deg (direction of passage Rot(z, yaw) x_s)", "time": "s"},
}
REQUIRED = {"sphere": ("center", "radius"), "cylinder": ("center", "radius"), "box": ("center", "size"),
            "halfspace": ("point", "normal"), "gate": ("center", "width", "height")}


class SceneFormatError(SceneError):
    """A malformed scene file: ``file``, ``element``, ``value`` and ``reason`` (see module docstring)."""

    def __init__(self, file, element: str | None, value, reason: str):
        self.file = None if file is None else Path(file)
        self.element = element
        self.value = value
        self.reason = reason
        parts = [self.file.name] if self.file is not None else []
        if element:
            parts.append(element)
        parts.append(reason)
        super().__init__(printable(": ".join(parts)))

    def __reduce__(self):
        return (type(self), (self.file, self.element, self.value, self.reason))


def _short(value) -> str:
    """A value as quoted in a message: at most 40 characters, control characters escaped."""
    text = repr(value) if not isinstance(value, str) else f'"{value}"'
    text = text if len(text) <= 40 else text[:37] + "..."
    return printable(text)


def _read_text(path: Path) -> str:
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_SCENE_BYTES + 1)
    except FileNotFoundError:
        raise SceneFormatError(path, None, None, "no such scene file") from None
    except IsADirectoryError:
        raise SceneFormatError(path, None, None, "is a folder, not a scene file") from None
    except OSError as e:
        raise SceneFormatError(path, None, None, f"cannot read the scene file: {e.strerror or e}") from None
    if len(data) > MAX_SCENE_BYTES:
        raise SceneFormatError(path, None, None, f"the scene file is larger than {MAX_SCENE_BYTES // 2**20} MiB, "
                                                 "the most mavpin reads; scene files are far smaller")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise SceneFormatError(path, None, None, f"the file is not UTF-8 text (byte 0x{e.object[e.start]:02x} "
                                                 f"at offset {e.start}); TOML files are UTF-8") from None


def _check_depth(path: Path, doc) -> None:
    stack = [(doc, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise SceneFormatError(path, None, None, f"tables and arrays are nested more than {MAX_DEPTH} levels "
                                                     "deep; a scene needs at most 3")
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        stack.extend((c, depth + 1) for c in children if isinstance(c, (dict, list)))


class _Element:
    def __init__(self, path: Path, label: str, table: dict):
        self.path, self.label, self.table = path, label, table

    def fail(self, key, value, reason):
        raise SceneFormatError(self.path, self.label, value,
                               f"{key} = {_short(value)} {reason}" if key else reason)

    def number(self, key, *, default=None, positive=False, nonnegative=False, bound=MAX_COORDINATE, unit="m"):
        if key not in self.table:
            if default is None:
                self.fail(None, None, f"needs {key} ({unit})")
            return default
        v = self.table[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, v, f"must be a number ({unit})")
        v = float(v)
        if not np.isfinite(v) or abs(v) > bound:
            self.fail(key, v, f"must be a finite number of at most {bound:g} in magnitude ({unit})")
        if positive and not v > 0:
            self.fail(key, v, f"must be positive ({unit})")
        if nonnegative and v < 0:
            self.fail(key, v, f"must be >= 0 ({unit})")
        return v

    def vector(self, key, n, *, unit="m", bound=MAX_COORDINATE, required=True):
        if key not in self.table:
            if required:
                self.fail(None, None, f"needs {key} ({n} numbers, {unit})")
            return None
        v = self.table[key]
        if not isinstance(v, list) or len(v) != n or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                                        for x in v):
            self.fail(key, v, f"must be an array of {n} numbers ({unit})")
        a = np.array(v, dtype=float)
        if not np.all(np.isfinite(a)) or np.any(np.abs(a) > bound):
            self.fail(key, v, f"must hold finite numbers of at most {bound:g} in magnitude ({unit})")
        return a

    def name(self):
        v = self.table.get("name", "")
        if not isinstance(v, str) or len(v) > MAX_NAME:
            self.fail("name", v, f"must be a string of at most {MAX_NAME} characters")
        return v


def _element_label(section: str, index: int, table) -> str:
    where = f"[[{section}]] #{index + 1}"
    if isinstance(table, dict) and isinstance(table.get("name"), str) and len(table["name"]) <= MAX_NAME:
        where += f' name="{table["name"]}"'
    return where


def _build(section: str, e: _Element):
    allowed = ELEMENT_KEYS[section]
    for key in e.table:
        if key not in allowed:
            e.fail(None, None, f"unknown key {_short(key)}; allowed: " + ", ".join(
                f"{k} ({u})" for k, u in allowed.items()))
    for key in REQUIRED[section]:
        if key not in e.table:
            e.fail(None, None, f"needs {key} ({allowed[key]})")
    name = e.name()
    if section == "sphere":
        return Sphere(e.vector("center", 3), e.number("radius", positive=True), name)
    if section == "cylinder":
        z = e.vector("z", 2, required=False)
        if z is not None and not z[0] < z[1]:
            e.fail("z", z.tolist(), "must be [z_min, z_max] with z_min < z_max (m)")
        lo, hi = (-np.inf, np.inf) if z is None else (z[0], z[1])
        return Cylinder(e.vector("center", 2), e.number("radius", positive=True), lo, hi, name)
    if section == "box":
        size = e.vector("size", 3)
        if np.any(size <= 0):
            e.fail("size", size.tolist(), "must be three positive edge lengths (m)")
        R = rotation_zyx(e.number("yaw", default=0.0, bound=3600, unit="deg"),
                         e.number("pitch", default=0.0, bound=3600, unit="deg"),
                         e.number("roll", default=0.0, bound=3600, unit="deg"))
        return Box(e.vector("center", 3), size, R, name)
    if section == "halfspace":
        n = e.vector("normal", 3, unit="a direction")
        if np.linalg.norm(n) < 1e-9:
            e.fail("normal", n.tolist(), "must be a nonzero direction (into free space)")
        return HalfSpace(e.vector("point", 3), n, name)
    t = e.number("time", default=-1.0, positive=False, bound=3600, unit="s")
    if "time" in e.table and not t > 0:
        e.fail("time", t, "must be a positive number of seconds (s)")
    return Gate(e.vector("center", 3), e.number("width", positive=True), e.number("height", positive=True),
                e.number("yaw", default=0.0, bound=3600, unit="deg"), None if "time" not in e.table else t, name)


def read_scene(path) -> Scene:
    """The :class:`~optimal_control.scene.Scene` of the TOML file ``path`` (module docstring)."""
    path = Path(path)
    text = _read_text(path)
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise SceneFormatError(path, None, None, "tables or arrays are nested too deeply to read") from None
    except ValueError as e:  # TOMLDecodeError: its message gives line and column, not the content
        raise SceneFormatError(path, None, None, f"malformed TOML: {printable(str(e))[:120]}") from None
    _check_depth(path, doc)
    top = _Element(path, None, doc)
    for key in doc:
        if key not in TOP_KEYS:
            raise SceneFormatError(path, None, key, f"unknown top-level key {_short(key)}; allowed: "
                                                    + ", ".join(TOP_KEYS))
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name or len(name) > MAX_NAME:
        top.fail("name", name, f"must be a non-empty string of at most {MAX_NAME} characters")
    count = sum(len(doc[s]) for s in ELEMENT_KEYS if isinstance(doc.get(s), list))
    if count > MAX_ELEMENTS:
        raise SceneFormatError(path, None, count, f"{count} obstacles and gates; a scene holds at most {MAX_ELEMENTS}")
    built = {s: [] for s in ELEMENT_KEYS}
    for section in ELEMENT_KEYS:
        tables = doc.get(section, [])
        if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
            raise SceneFormatError(path, f"{section}", None, f"{section} must be an array of tables: write "
                                                             f"[[{section}]] headers")
        for i, table in enumerate(tables):
            e = _Element(path, _element_label(section, i, table), table)
            try:
                built[section].append(_build(section, e))
            except SceneFormatError:
                raise
            except SceneError as exc:
                raise SceneFormatError(path, e.label, None, str(exc)) from None
    region = None
    if "region" in doc:
        r = doc["region"]
        ok = (isinstance(r, list) and len(r) == 2 and all(isinstance(c, list) and len(c) == 3 for c in r)
              and all(isinstance(x, (int, float)) and not isinstance(x, bool) for c in r for x in c))
        if not ok:
            top.fail("region", r, "must be [[x_lo, y_lo, z_lo], [x_hi, y_hi, z_hi]] (m)")
        lo, hi = np.array(r[0], dtype=float), np.array(r[1], dtype=float)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)
                and np.all(np.abs([lo, hi]) <= MAX_COORDINATE)):
            top.fail("region", r, "needs finite corners with lower < upper on every axis (m)")
        region = (lo, hi)
    obstacles = built["sphere"] + built["cylinder"] + built["box"] + built["halfspace"]
    vr = doc.get("vehicle_radius")
    return Scene(obstacles=tuple(obstacles), gates=tuple(built["gate"]),
                 margin=top.number("margin", default=0.1, nonnegative=True, bound=100.0),
                 name=name, vehicle_radius=None if vr is None else top.number("vehicle_radius", positive=True,
                                                                               bound=100.0),
                 smoothing=top.number("smoothing", default=0.02, positive=True, bound=1.0), region=region,
                 allowance=top.number("allowance", default=0.02, nonnegative=True, bound=1.0),
                 start=top.vector("start", 3, required=False), target=top.vector("target", 3, required=False),
                 duration=None if "duration" not in doc else top.number("duration", positive=True, bound=3600,
                                                                          unit="s"))


SCENES_DIR = Path(__file__).resolve().parent / "scenes"
"""The bundled example scenes (``optimal_control/scenes/*.toml``, packaged with the wheel)."""


def bundled_scenes() -> list[str]:
    """Names of the bundled scenes (``window``, ``slalom``, ``room``, ``gates``)."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def load_scene(name_or_path) -> Scene:
    """A bundled scene by name, or the scene of a TOML file."""
    text = str(name_or_path)
    if text in bundled_scenes():
        return read_scene(SCENES_DIR / f"{text}.toml")
    path = Path(text)
    if not path.exists() and path.suffix == "":
        raise SceneFormatError(None, None, text, f"no bundled scene {_short(text)} and no such file; bundled "
                                                 f"scenes: {', '.join(bundled_scenes())}")
    return read_scene(path)
