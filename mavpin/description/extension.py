"""Validation of the mavpin extension elements against the URDF tree.

Turns the :class:`~.xml_extension.RawElement` list (from the URDF's namespaced elements or a
sidecar TOML) into *specs*: rotors, motors, joint servos, wings and body drag bound to URDF
names but not yet to a Pinocchio model (that is :mod:`.resolve`). Every attribute of
``docs/vehicle-format.md`` is read here with its unit, default and range; anything unknown,
missing, out of range or referring to an unknown joint/link is an error.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path, PureWindowsPath

import numpy as np

from .aero_table import read_table
from .rotor_table import read_rotor_table
from .attributes import check_keys, number, sign, string, vector
from .grammar import MAX_LENGTH, MAX_SPEED
from .types import STATIC_FLOW, AnalyticAero, Motor, RotorCoefficients, RotorFlow, Servo, TableAero
from .urdf_tree import UrdfTree, origin_matrix
from .xml_extension import RawElement

DEFAULT_AIR_DENSITY = 1.225  # kg/m³
DEFAULT_GRAVITY = 9.81  # m/s²
ROTOR_JOINT_TYPES = ("continuous", "revolute")

# name → (default, constraint); default None = computed (CL_alpha from the aspect ratio)
ANALYTIC_PARAMS = {
    "CL0": (0.0, None), "CL_alpha": (None, None), "CL_q": (0.0, None),
    "CD0": (0.02, "nonnegative"), "oswald": (0.85, "efficiency"), "CD_q": (0.0, None),
    "alpha_stall": (0.35, "stall"), "blend_rate": (50.0, "positive"), "CD_plate": (1.98, "nonnegative"),
    "Cm0": (0.0, None), "Cm_alpha": (0.0, None), "Cm_q": (0.0, None),
    "CY_beta": (0.0, None), "CY_p": (0.0, None), "CY_r": (0.0, None),
    "Cl_beta": (0.0, None), "Cl_p": (0.0, None), "Cl_r": (0.0, None),
    "Cn_beta": (0.0, None), "Cn_p": (0.0, None), "Cn_r": (0.0, None),
}


@dataclass(frozen=True)
class RotorSpec(RotorCoefficients):
    """A validated rotor. ``T_link_r``: pose of ``{ri}`` in the frame of ``link`` (joint
    rotors: identity, ``{ri}`` is the rotor joint frame = rotor link frame); ``axis``: unit,
    in ``{ri}``, already times ``direction``."""

    name: str
    joint: str | None
    link: str
    T_link_r: np.ndarray
    element: RawElement
    flow: RotorFlow = STATIC_FLOW


@dataclass(frozen=True)
class WingSpec:
    name: str
    link: str
    R_link_w: np.ndarray  # 3x3 orientation of {wα'} in the link frame
    area: float
    chord: float
    span: float
    aero: AnalyticAero | TableAero
    element: RawElement
    slipstream_rotor: str | None = None
    slipstream_fraction: float = 0.0


@dataclass(frozen=True)
class DragSpec:
    link: str
    linear: np.ndarray
    quadratic: np.ndarray
    angular_linear: np.ndarray
    angular_quadratic: np.ndarray
    element: RawElement


@dataclass(frozen=True)
class ExtensionSpec:
    """Everything the extension elements say, validated."""

    air_density: float
    gravity: float
    rotors: tuple
    rotor_motors: dict  # rotor name → Motor
    joint_motors: dict  # joint name → Motor
    wings: tuple
    body_drag: tuple
    servos: dict = field(default_factory=dict)  # joint name → Servo (defaults from the URDF <limit>)


def _vehicle(el: RawElement):
    check_keys(el, ("air_density", "gravity"))
    return (number(el, "air_density", "kg/m³", default=DEFAULT_AIR_DENSITY, positive=True),
            number(el, "gravity", "m/s²", default=DEFAULT_GRAVITY, nonnegative=True))


ROTOR_FLOW_KEYS = ("model", "radius", "pitch", "profile_factor", "rotor_drag", "table", "table_outside")
ROTOR_FLOW_APPLIES = {"radius": ("momentum", "table"), "pitch": ("momentum",),
                      "profile_factor": ("momentum",), "table": ("table",), "table_outside": ("table",)}


def _rotor(el: RawElement, tree: UrdfTree, air_density: float = DEFAULT_AIR_DENSITY) -> RotorSpec:
    check_keys(el, ("name", "joint", "link", "xyz", "rpy", "axis", "direction", "spin",
                    "k_thrust", "k_drag", "speed_min", "speed_max", *ROTOR_FLOW_KEYS))
    name = string(el, "name")
    if ("joint" in el.attrs) == ("link" in el.attrs):
        raise el.error('give exactly one of joint="..." (rotor body on a joint) or link="..." '
                       "(massless rotor on a link)")
    if "joint" in el.attrs:
        jname = string(el, "joint")
        if jname not in tree.joints:
            raise el.error(f'{el.describe("joint")} refers to an unknown joint; joints: '
                           f'{", ".join(tree.joints) or "none"}', jname)
        j = tree.joints[jname]
        if j.type not in ROTOR_JOINT_TYPES:
            raise el.error(f'rotor joint "{jname}" has type="{j.type}"; a rotor joint must be '
                           "continuous or revolute (a massless rotor uses link=... instead)", j.type)
        for key in ("xyz", "rpy", "axis"):
            if key in el.attrs:
                raise el.error(f"{el.describe(key)} is not allowed on a joint rotor: its frame and "
                               "axis are those of the joint", el.attrs[key])
        direction = sign(el, "direction", default=1)
        axis = direction * j.axis / np.linalg.norm(j.axis) + 0.0  # no -0.0
        link, T = j.child, np.eye(4)
    else:
        link = string(el, "link")
        if link not in tree.links:
            raise el.error(f'{el.describe("link")} refers to an unknown link; links: '
                           f'{", ".join(tree.links)}', link)
        if "direction" in el.attrs:
            raise el.error(f"{el.describe('direction')} applies to joint rotors only; a massless "
                           "rotor's sense of rotation is its axis", el.attrs["direction"])
        jname, direction = None, 1
        T = origin_matrix(vector(el, "xyz", "m", default=(0, 0, 0), bound=MAX_LENGTH),
                          vector(el, "rpy", "rad", default=(0, 0, 0)))
        a = vector(el, "axis", "unit vector", default=(0, 0, 1))
        if not np.linalg.norm(a) > 1e-12:
            raise el.error(f"{el.describe('axis')} must be a non-zero vector (the rotor axis in "
                           "the rotor frame)", el.attrs["axis"])
        axis = a / np.linalg.norm(a)
    spin = sign(el, "spin")
    k_thrust = vector(el, "k_thrust", "N·s²/rad²", nonnegative=True, allow_scalar=True)
    k_drag = vector(el, "k_drag", "N·m·s²/rad²", nonnegative=True, allow_scalar=True)
    speed_min = number(el, "speed_min", "rad/s", default=0.0, nonnegative=True, bound=MAX_SPEED)
    speed_max = number(el, "speed_max", "rad/s", positive=True, bound=MAX_SPEED)
    if not speed_max > speed_min:
        raise el.error(f"{el.describe('speed_max')} must be greater than speed_min = {speed_min:g} "
                       "(rad/s)", el.attrs["speed_max"])
    spec = RotorSpec(axis=axis, direction=direction, spin=spin, k_thrust=k_thrust, k_drag=k_drag,
                     speed_min=speed_min, speed_max=speed_max, name=name, joint=jname, link=link,
                     T_link_r=T, element=el)
    flow = _rotor_flow(el, spec, air_density)
    return spec if flow is STATIC_FLOW else replace(spec, flow=flow)


def _rotor_flow(el: RawElement, spec: RotorSpec, air_density: float) -> RotorFlow:
    """The airflow model of a rotor (``model``, ``radius``, ``pitch``, ``profile_factor``,
    ``rotor_drag``, ``table``, ``table_outside``; ``docs/vehicle-format.md``)."""
    from ..aero.rotor import momentum_constants, rotor_table, thrust_and_torque_axes

    model = string(el, "model", default="static", choices=("static", "momentum", "table"))
    rotor_drag = number(el, "rotor_drag", "N·s²/(m·rad)", default=0.0, nonnegative=True)
    for key, models in ROTOR_FLOW_APPLIES.items():
        if key in el.attrs and model not in models:
            of = " or ".join(f'model="{m}"' for m in models)
            raise el.error(f'{el.describe(key)} does not apply to model="{model}"; it belongs to {of}',
                           el.attrs[key])
    for key in {"momentum": ("radius",), "table": ("radius", "table")}.get(model, ()):
        if key not in el.attrs:
            what = "the rotor radius in m" if key == "radius" else "a CSV file of J, CT, CP"
            raise el.error(f'model="{model}" needs the attribute {key} ({what})')
    if model == "static":
        return STATIC_FLOW if rotor_drag == 0.0 else RotorFlow(rotor_drag=rotor_drag)
    radius = number(el, "radius", "m", positive=True, bound=MAX_LENGTH)
    _, kT, _, kQ = thrust_and_torque_axes(spec)
    if not (kT > 0 and kQ > 0):
        raise el.error(f'model="{model}" needs k_thrust and k_drag > 0 along the rotor axis (its '
                       "still-air thrust and torque)", el.attrs.get("k_thrust"))
    if model == "momentum":
        pitch = number(el, "pitch", "m", default=radius, positive=True, bound=MAX_LENGTH)
        K = number(el, "profile_factor", "", default=4.65, nonnegative=True, bound=100.0)
        try:
            momentum_constants(kT, kQ, radius, pitch, air_density)
        except ValueError as e:
            key = "pitch" if "pitch" in str(e).split(":")[0] else "radius"
            raise el.error(str(e), el.attrs.get(key, radius)) from None
        return RotorFlow("momentum", radius, pitch, K, rotor_drag)
    fname = string(el, "table")
    outside = string(el, "table_outside", default="clamp", choices=("clamp", "extrapolate"))
    table = read_rotor_table(_table_path(el, fname, "table"), outside, el.label, el.line, el.file)
    try:
        rotor_table(table)
    except ValueError as e:
        raise el.error(str(e), fname) from None
    return RotorFlow("table", radius, None, 4.65, rotor_drag, table)


def _motor(el: RawElement, tree: UrdfTree, rotors: dict) -> tuple[str, str, Motor]:
    check_keys(el, ("rotor", "joint", "resistance", "torque_constant", "voltage_max", "current_max"))
    if ("rotor" in el.attrs) == ("joint" in el.attrs):
        raise el.error('give exactly one of rotor="..." (a rotor name) or joint="..." (a tilt/arm joint)')
    if "rotor" in el.attrs:
        target, kind = string(el, "rotor"), "rotor"
        if target not in rotors:
            raise el.error(f"{el.describe('rotor')} refers to an unknown rotor; rotors: "
                           f"{', '.join(rotors) or 'none'}", target)
    else:
        target, kind = string(el, "joint"), "joint"
        if target not in tree.joints:
            raise el.error(f"{el.describe('joint')} refers to an unknown joint; joints: "
                           f"{', '.join(tree.joints) or 'none'}", target)
        jt = tree.joints[target].type
        if jt == "fixed":
            raise el.error(f'joint "{target}" is fixed; a motor drives a revolute, continuous or '
                           "prismatic joint", jt)
        for r in rotors.values():
            if r.joint == target:
                raise el.error(f'joint "{target}" is the joint of rotor "{r.name}"; write '
                               f'rotor="{r.name}" instead', target)
    motor = Motor(number(el, "resistance", "Ω", positive=True),
                  number(el, "torque_constant", "N·m/A", positive=True),
                  number(el, "voltage_max", "V", default=None, positive=True),
                  number(el, "current_max", "A", default=None, positive=True))
    return kind, target, motor


def _servo(el: RawElement, tree: UrdfTree, rotors: dict) -> tuple[str, Servo]:
    """``<mavpin:servo joint="J" time_constant=".." rate_max=".." command_lower=".." command_upper="..">``:
    the joint's position servo, its defaults taken from the URDF ``<limit>`` of ``J`` (``rate_max``
    its ``velocity``, the command range its ``lower``/``upper``; 0 or none: unbounded)."""
    check_keys(el, ("joint", "time_constant", "rate_max", "command_lower", "command_upper"))
    name = string(el, "joint")
    if name not in tree.joints:
        raise el.error(f"{el.describe('joint')} refers to an unknown joint; joints: "
                       f"{', '.join(tree.joints) or 'none'}", name)
    j = tree.joints[name]
    if j.type not in ("revolute", "continuous", "prismatic"):
        raise el.error(f'joint "{name}" has type="{j.type}"; a servo drives a revolute, continuous or '
                       "prismatic joint", j.type)
    for r in rotors.values():
        if r.joint == name:
            raise el.error(f'joint "{name}" is the joint of rotor "{r.name}"; a rotor is driven by its '
                           "speed, not by a servo (a servo drives a tilt, wing or arm joint)", name)
    unit = "m" if j.type == "prismatic" else "rad"
    time_constant = number(el, "time_constant", "s", positive=True)
    bounded = j.type in ("revolute", "prismatic")
    velocity = j.velocity if j.velocity else math.inf
    lower = j.lower if bounded and j.lower is not None else -math.inf
    upper = j.upper if bounded and j.upper is not None else math.inf
    rate_max = number(el, "rate_max", f"{unit}/s", default=velocity, positive=True)
    lo = number(el, "command_lower", unit, default=lower)
    hi = number(el, "command_upper", unit, default=upper)
    if not lo < hi:
        key = "command_upper" if "command_upper" in el.attrs else "command_lower"
        raise el.error(f"command range [{lo:g}, {hi:g}] {unit} is empty: command_lower must be below "
                       f"command_upper (defaults: the joint's URDF <limit lower upper>)", el.attrs.get(key))
    return name, Servo(time_constant, float(rate_max), float(lo), float(hi))


def _analytic(el: RawElement, aspect_ratio: float) -> AnalyticAero:
    check_keys(el, tuple(ANALYTIC_PARAMS))
    params = []
    for key, (default, rule) in ANALYTIC_PARAMS.items():
        if default is None:
            default = 2 * math.pi * aspect_ratio / (2 + math.hypot(aspect_ratio, 2.0))
        val = number(el, key, "", default=default, positive=rule == "positive",
                     nonnegative=rule == "nonnegative")
        if rule == "efficiency" and not 0.0 < val <= 1.0:
            raise el.error(f"{el.describe(key)} must be in (0, 1] (Oswald efficiency)", el.attrs[key])
        if rule == "stall" and not 0.0 < val < math.pi / 2:
            raise el.error(f"{el.describe(key)} must be in (0, π/2) (rad)", el.attrs[key])
        params.append((key, float(val)))
    return AnalyticAero(tuple(params))


def _wing(el: RawElement, tree: UrdfTree) -> WingSpec:
    check_keys(el, ("name", "link", "rpy", "area", "chord", "span", "slipstream_rotor",
                    "slipstream_fraction"), children_allowed=True)
    name = string(el, "name")
    link = string(el, "link")
    if link not in tree.links:
        raise el.error(f"{el.describe('link')} refers to an unknown link; links: "
                       f"{', '.join(tree.links)}", link)
    R = origin_matrix((0, 0, 0), vector(el, "rpy", "rad", default=(0, 0, 0)))[:3, :3]
    area = number(el, "area", "m²", positive=True, bound=MAX_LENGTH**2)
    chord = number(el, "chord", "m", positive=True, bound=MAX_LENGTH)
    span = number(el, "span", "m", default=math.sqrt(6.0 * area), positive=True, bound=MAX_LENGTH)
    aspect_ratio = span * span / area
    if not 0.0 < aspect_ratio < math.inf:
        raise el.error(f"span = {span:g} m and area = {area:g} m² give the aspect ratio {aspect_ratio:g}; "
                       "it must be a positive finite number (check the units)", el.attrs.get("span"))
    if len(el.children) != 1:
        raise el.error("a wing needs exactly one coefficient model child: <mavpin:analytic .../> "
                       f"or <mavpin:table file=.../> (found {len(el.children)})")
    child = el.children[0]
    if child.tag == "analytic":
        aero = _analytic(child, aspect_ratio)
    else:
        check_keys(child, ("file", "outside"))
        fname = string(child, "file")
        outside = string(child, "outside", default="clamp", choices=("clamp", "extrapolate"))
        aero = read_table(_table_path(child, fname), outside, child.label, child.line, child.file)
    slip = string(el, "slipstream_rotor", default=None)
    fraction = number(el, "slipstream_fraction", "", default=1.0 if slip else 0.0, positive=slip is not None)
    if slip is None and "slipstream_fraction" in el.attrs:
        raise el.error(f"{el.describe('slipstream_fraction')} needs slipstream_rotor (the rotor whose "
                       "slipstream washes the wing)", el.attrs["slipstream_fraction"])
    if slip is not None and not 0.0 < fraction <= 1.0:
        raise el.error(f"{el.describe('slipstream_fraction')} must be in (0, 1]: the part of the span in "
                       "the slipstream", el.attrs["slipstream_fraction"])
    return WingSpec(name, link, R, area, chord, span, aero, el, slip, float(fraction))


def _table_path(el: RawElement, fname: str, key: str = "file") -> Path:
    """The table file ``fname`` of ``el``: relative to the vehicle file, and inside its folder
    (no absolute path, no ``..``, no symbolic link out of it), so that a vehicle file cannot
    make mavpin read, and quote in a message, an arbitrary file."""
    base = el.file.parent if el.file is not None else Path.cwd()
    rule = ("a table file is named relative to the vehicle file and must stay inside its folder "
            "(docs/vehicle-format.md)")
    win = PureWindowsPath(fname)
    if "\0" in fname or Path(fname).is_absolute() or fname.startswith("~") or win.drive or win.root:
        raise el.error(f"{el.describe(key)} is an absolute path; {rule}", fname)
    if ".." in Path(fname).parts or ".." in win.parts:
        raise el.error(f"{el.describe(key)} leaves the folder of the vehicle file; {rule}", fname)
    path = base / fname
    try:
        inside = path.resolve().is_relative_to(base.resolve())
    except (OSError, RuntimeError):  # a symbolic-link loop
        inside = False
    if not inside:
        raise el.error(f"{el.describe(key)} resolves (through a symbolic link) outside the folder "
                       f"of the vehicle file; {rule}", fname)
    return path


def _drag(el: RawElement, tree: UrdfTree) -> DragSpec:
    keys = ("linear", "quadratic", "angular_linear", "angular_quadratic")
    check_keys(el, ("link", *keys))
    link = string(el, "link")
    if link not in tree.links:
        raise el.error(f"{el.describe('link')} refers to an unknown link; links: "
                       f"{', '.join(tree.links)}", link)
    units = ("N·s/m", "N·s²/m²", "N·m·s/rad", "N·m·s²/rad²")
    vals = [vector(el, k, u, default=(0, 0, 0), nonnegative=True, allow_scalar=True)
            for k, u in zip(keys, units)]
    return DragSpec(link, *vals, el)


def _same_body(tree: UrdfTree, a: str, b: str) -> bool:
    """Whether links ``a`` and ``b`` are joined by fixed joints only (one rigid body)."""
    def root(link):
        while True:
            j = next((j for j in tree.joints.values() if j.child == link), None)
            if j is None or j.type != "fixed":
                return link
            link = j.parent
    return root(a) == root(b)


def _one_per_key(elements, build, key, repeated: str) -> dict:
    """``{key(x): x}`` for ``x = build(element)``; a repeated key is refused with the message
    ``repeated.format(key)``, blamed on the element that repeats it."""
    out = {}
    for el in elements:
        x = build(el)
        k = key(x)
        if k in out:
            raise el.error(repeated.format(k), k)
        out[k] = x
    return out


def read_extension(elements: list[RawElement], tree: UrdfTree) -> ExtensionSpec:
    """Validate every extension element against ``tree`` (see module docstring)."""
    by_tag: dict[str, list[RawElement]] = {}
    for el in elements:
        by_tag.setdefault(el.tag, []).append(el)
    vehicles = by_tag.get("vehicle", [])
    if len(vehicles) > 1:
        raise vehicles[1].error("at most one <mavpin:vehicle> element is allowed")
    rho, g = _vehicle(vehicles[0]) if vehicles else (DEFAULT_AIR_DENSITY, DEFAULT_GRAVITY)

    rotors: dict[str, RotorSpec] = {}
    rotor_joints: dict[str, str] = {}
    for el in by_tag.get("rotor", []):
        r = _rotor(el, tree, rho)
        if r.name in rotors:
            raise el.error(f'rotor name "{r.name}" is declared twice; rotor names must be unique', r.name)
        if r.joint is not None and r.joint in rotor_joints:
            raise el.error(f'joint "{r.joint}" already carries rotor "{rotor_joints[r.joint]}"; '
                           "each rotor joint carries one rotor", r.joint)
        rotors[r.name] = r
        if r.joint is not None:
            rotor_joints[r.joint] = r.name
    wings: dict[str, WingSpec] = _one_per_key(
        by_tag.get("wing", []), lambda el: _wing(el, tree), lambda w: w.name,
        'wing name "{}" is declared twice; wing names must be unique')
    # Nothing may ride on a spinning rotor body except its own rotor.
    for jname, rname in rotor_joints.items():
        below = set(tree.subtree_links(jname))
        for other in tree.subtree_joints(jname):
            if tree.joints[other].type != "fixed":
                raise rotors[rname].element.error(
                    f'rotor joint "{jname}" carries the moving joint "{other}"; a rotor body must '
                    "end its branch (only fixed joints below it)", other)
        for r in rotors.values():
            if r.name != rname and r.link in below:
                raise r.element.error(f'rotor "{r.name}" sits on link "{r.link}", which spins with '
                                      f'rotor "{rname}"; attach it to a non-rotating link', r.link)
        for w in wings.values():
            if w.link in below:
                raise w.element.error(f'wing "{w.name}" sits on link "{w.link}", which spins with '
                                      f'rotor "{rname}"; attach it to a non-rotating link', w.link)
    for w in wings.values():
        if w.slipstream_rotor is None:
            continue
        r = rotors.get(w.slipstream_rotor)
        el = w.element
        if r is None:
            raise el.error(f"{el.describe('slipstream_rotor')} refers to an unknown rotor; rotors: "
                           f"{', '.join(rotors) or 'none'}", w.slipstream_rotor)
        if r.flow.model != "momentum":
            raise el.error(f'rotor "{r.name}" has model="{r.flow.model}"; a slipstream needs the induced '
                           'velocity of a model="momentum" rotor', w.slipstream_rotor)
        carrier = tree.joints[r.joint].parent if r.joint is not None else r.link
        if not _same_body(tree, carrier, w.link):
            raise el.error(f'rotor "{r.name}" is not carried by the wing\'s link "{w.link}" (or a link fixed '
                           "to it): a slipstream rotor must move with its wing (on it, or as a rotor body "
                           "on a joint of it)", w.slipstream_rotor)
    rotor_motors: dict[str, Motor] = {}
    joint_motors: dict[str, Motor] = {}
    for el in by_tag.get("motor", []):
        kind, target, motor = _motor(el, tree, rotors)
        table = rotor_motors if kind == "rotor" else joint_motors
        if target in table:
            raise el.error(f'{kind} "{target}" already has a motor; at most one motor per {kind}', target)
        table[target] = motor
    servos: dict[str, Servo] = {}
    for el in by_tag.get("servo", []):
        jname, servo = _servo(el, tree, rotors)
        if jname in servos:
            raise el.error(f'joint "{jname}" already has a servo; at most one servo per joint', jname)
        servos[jname] = servo
    drags: dict[str, DragSpec] = _one_per_key(
        by_tag.get("body_drag", []), lambda el: _drag(el, tree), lambda d: d.link,
        'link "{}" already has a <mavpin:body_drag>; at most one per link')
    return ExtensionSpec(rho, g, tuple(rotors.values()), rotor_motors, joint_motors,
                         tuple(wings.values()), tuple(drags.values()), servos)


__all__ = ["RotorSpec", "WingSpec", "DragSpec", "ExtensionSpec", "read_extension",
           "ANALYTIC_PARAMS", "DEFAULT_AIR_DENSITY", "DEFAULT_GRAVITY"]
