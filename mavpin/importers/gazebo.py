"""Gazebo motor-model plugins: PX4 SITL SDF models (``libgazebo_motor_model.so``, e.g.
PX4/PX4-SITL_gazebo-classic ``models/iris/iris.sdf``) and RotorS URDFs
(``librotors_gazebo_motor_model.so`` inside ``<gazebo>``, ethz-asl/rotors_simulator; the xacro
form goes through :mod:`.xacro` first).

Conventions of the plugin (``gazebo_motor_model.cpp``), mapped to mavpin (``docs/importers.md``):

* thrust ``motorConstant · ω²`` [N] along ``+z`` of ``linkName`` → ``k_thrust = motorConstant``
  [N·s²/rad²];
* drag torque ``−turningDirection · momentConstant · thrust`` about the link's ``z``
  (``ccw`` = +1, ``cw`` = −1) → ``k_drag = momentConstant · motorConstant`` [N·m·s²/rad²];
  ``ccw``: rotor axis ``r = +z`` and ``spin = 1``; ``cw``: ``r = −z`` and ``spin = −1``. The rotor
  is the child link of ``jointName`` (mavpin ``joint=`` rotor), whose axis must be ``±z`` of the
  link; ``direction = turningDirection · (axis · z)`` (Gazebo turns the joint at
  ``turningDirection · ω / rotorVelocitySlowdownSim``);
* ``maxRotVelocity`` [rad/s] → ``speed_max``; rotors are ordered by ``motorNumber``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from lxml import etree

from ..description.errors import VehicleFormatError
from .report import (ImportReport, Imported, clean, fmt, label, matrix_rpy, number, parse_xml_any,
                     pose_matrix, shown, vector)

PLUGIN_KEYS = ("jointName", "linkName", "turningDirection", "motorConstant", "momentConstant",
               "maxRotVelocity", "motorNumber", "rotorDragCoefficient", "rollingMomentCoefficient",
               "timeConstantUp", "timeConstantDown", "rotorVelocitySlowdownSim")
NOT_MAPPED = {
    "rotorDragCoefficient": "rotor drag force -|w| c v_perp (N s/m per rad/s); mavpin rotors have no "
                            "in-plane drag",
    "rollingMomentCoefficient": "rolling moment -|w| c v_perp; mavpin rotors have none",
    "timeConstantUp": "first-order motor lag when speeding up [s]; mavpin's motor model is the DC "
                      "motor (docs/vehicle-format.md <mavpin:motor>), rotor speeds are inputs",
    "timeConstantDown": "first-order motor lag when slowing down [s]",
    "rotorVelocitySlowdownSim": "Gazebo turns the rotor joints this many times slower than the rotor "
                                "(display only); RotorS models scale the rotor inertia up by the same "
                                "factor: with rotors='bodies' mavpin spins them at the true speed, so "
                                "divide such an inertia by this factor (not done here)",
}


def is_motor_plugin(el) -> bool:
    return etree.QName(el).localname == "plugin" and "motor_model" in (el.get("filename") or "")


def _text(path, plugin, key, required=True):
    el = plugin.find(key)
    if el is None or not (el.text or "").strip():
        if required:
            raise VehicleFormatError(path, label(plugin), None,
                                     f"<{key}> is missing; the motor-model plugin needs it", plugin.sourceline)
        return None
    return el.text.strip(), el.sourceline


def rotors_from_plugins(path: Path, plugins, joint_axes: dict, rep: ImportReport) -> list[dict]:
    """mavpin rotor tables from motor-model plugins. ``joint_axes``: joint name → ``(child link,
    type, axis in the child link frame)``."""
    rows = []
    for plugin in plugins:
        where = label(plugin)
        joint, jline = _text(path, plugin, "jointName")
        link, _ = _text(path, plugin, "linkName")
        turning, tline = _text(path, plugin, "turningDirection")
        if turning not in ("cw", "ccw"):
            raise VehicleFormatError(path, where, turning, f'turningDirection "{shown(turning)}" must be cw or ccw '
                                     "(ccw: counter-clockwise seen from above the rotor's z)", tline)
        vals = {}
        for key, unit, low, low_open in (("motorConstant", "N s^2/rad^2", 0.0, True),
                                         ("momentConstant", "m", 0.0, False),
                                         ("maxRotVelocity", "rad/s", 0.0, True)):
            text, ln = _text(path, plugin, key)
            vals[key] = number(path, where, key, text, ln, low=low, low_open=low_open, unit=unit)
        num = _text(path, plugin, "motorNumber", required=False)
        if num is None:
            motor_number = len(rows)
        else:
            x = number(path, where, "motorNumber", num[0], num[1], low=0.0)
            if x != int(x):
                raise VehicleFormatError(path, where, num[0], f"motorNumber {shown(num[0])} must be a whole number >= 0",
                                         num[1])
            motor_number = int(x)
        if joint not in joint_axes:
            raise VehicleFormatError(path, where, joint, f'jointName "{shown(joint)}" is not a joint of the '
                                     "model; it must name the rotor's joint", jline)
        child, jtype, axis = joint_axes[joint]
        if child != link:
            raise VehicleFormatError(path, where, link, f'linkName "{shown(link)}" is not the child link of '
                                     f'joint "{joint}" (that is "{child}"); the rotor is that link', jline)
        if jtype not in ("revolute", "continuous"):
            raise VehicleFormatError(path, where, joint, f'joint "{joint}" is {jtype}; a rotor joint is '
                                     "revolute or continuous", jline)
        a = np.asarray(axis, dtype=float)
        a = a / np.linalg.norm(a)
        if abs(abs(a[2]) - 1.0) > 1e-9:
            raise VehicleFormatError(path, where, joint, f'the axis of joint "{joint}" in the rotor link '
                                     f"frame is ({', '.join(f'{x:.6g}' for x in a)}); the motor plugin "
                                     "pushes along the link's z, so the joint axis must be +z or -z "
                                     "(other layouts are not supported)", jline)
        t = 1 if turning == "ccw" else -1
        name = (plugin.get("name") or "").removesuffix("_motor_model") or f"rotor_{motor_number}"
        rows.append((motor_number, {
            "name": name, "joint": joint, "direction": int(t * np.sign(a[2])), "spin": t,
            "k_thrust": vals["motorConstant"], "k_drag": vals["momentConstant"] * vals["motorConstant"],
            "speed_min": 0.0, "speed_max": vals["maxRotVelocity"]}, plugin))
    rows.sort(key=lambda r: r[0])
    numbers = [r[0] for r in rows]
    if len(set(numbers)) != len(numbers):
        raise VehicleFormatError(path, "<plugin>", numbers, "two motor plugins have the same motorNumber")
    names = [r[1]["name"] for r in rows]
    if len(set(names)) != len(names):
        for n, row, _ in rows:
            row["name"] = f"rotor_{n}"
    everyone = f"all {len(rows)} rotors"

    def group(values):
        """``[(who, value)]``: one entry if every rotor has the same value."""
        if len({fmt(v) for v in values}) == 1:
            return [(everyone, values[0])]
        return [(f"rotor {row['name']}", v) for (_, row, _), v in zip(rows, values)]

    rep.map("plugin name, motorNumber, jointName", "rotor name, joint",
            ", ".join(f"{n}: {row['name']} on {row['joint']}" for n, row, _ in rows),
            "rotors ordered by motorNumber; name = plugin name without _motor_model")
    for who, v in group([f"{row['spin']} {row['direction']}" for _, row, _ in rows]):
        rep.map("turningDirection", f"{who}: spin, direction", v,
                "ccw: axis +z, spin 1; cw: axis -z, spin -1; direction = turning * (joint axis . z)")
    if len({fmt(r['spin']) for _, r, _ in rows}) > 1:
        rep.map("turningDirection", "spin, direction (per rotor)",
                ", ".join(f"{row['name']} {row['spin']:+d} {row['direction']:+d}" for _, row, _ in rows),
                "ccw: axis +z, spin 1; cw: axis -z, spin -1; direction = turning * (joint axis . z)")
        rep.mapped = [m for m in rep.mapped if not (m.source == "turningDirection" and m.target.startswith("rotor "))]
    for key, target, unit, rule in (("motorConstant", "k_thrust", "N s^2/rad^2", "as is"),
                                    ("momentConstant [m]", "k_drag", "N m s^2/rad^2", "momentConstant * motorConstant"),
                                    ("maxRotVelocity [rad/s]", "speed_max", "rad/s", "as is")):
        for who, v in group([row[target] for _, row, _ in rows]):
            rep.map(key, f"{who}: {target} [{unit}]", v, rule)
    for key in NOT_MAPPED:
        found = [_text(path, plugin, key, required=False) for _, _, plugin in rows]
        values = [f[0] for f in found if f is not None]
        if values:
            for who, v in group(values) if len(values) == len(rows) else [("some rotors", ", ".join(values))]:
                rep.skip(f"{key} ({who})", v, NOT_MAPPED[key])
    extra = sorted({etree.QName(c).localname for _, _, plugin in rows for c in plugin
                    if isinstance(c.tag, str)} - set(PLUGIN_KEYS) - {"robotNamespace", "commandSubTopic",
                                                                      "motorSpeedPubTopic"})
    for key in extra:
        rep.skip(f"plugin element {key}", "", "not a parameter mavpin maps")
    rep.map("(no motor speed floor in the plugin)", "rotor.speed_min [rad/s]", 0.0, "the plugin allows 0")
    return [r[1] for r in rows]


def _common_missing(rep: ImportReport) -> None:
    rep.lack("vehicle.gravity", "not in a model file (the world sets it; Gazebo's default is 9.8); "
             "mavpin's default 9.81 m/s^2")
    rep.lack("vehicle.air_density", "not in the source; mavpin's default 1.225 kg/m^3")
    rep.lack("motor (resistance, torque_constant)", "no electrical motor data; no [[motor]] written")
    rep.lack("body_drag", "no body drag in the motor plugins; none written")


# --- URDF with <gazebo><plugin> (RotorS, expanded xacro) -----------------------------------
def looks_like_urdf(root) -> bool:
    return root.tag == "robot" and any(is_motor_plugin(el) for el in root.iter() if isinstance(el.tag, str))


def import_urdf_root(path: Path, root, fmt_name: str, base: Path, urdf_path: Path | None) -> Imported:
    rep = ImportReport(path, fmt_name)
    axes = {}
    for j in root.findall("joint"):
        child = j.find("child")
        ax = j.find("axis")
        axis = vector(path, label(j), "axis xyz", ax.get("xyz", "1 0 0"), 3, ax.sourceline) \
            if ax is not None else np.array([1.0, 0.0, 0.0])
        axes[j.get("name")] = (child.get("link") if child is not None else None, j.get("type"), axis)
    plugins = [el for el in root.iter() if isinstance(el.tag, str) and is_motor_plugin(el)]
    if not plugins:
        raise VehicleFormatError(path, "<robot>", None, "no Gazebo motor-model plugin "
                                 '(<plugin filename="...motor_model.so">) found: nothing to import')
    rotors = rotors_from_plugins(path, plugins, axes, rep)
    _common_missing(rep)
    rep.note("the URDF part (links, joints, masses, inertias) is used as written")
    return Imported(name=root.get("name") or path.stem, report=rep, sections={"rotor": rotors},
                    urdf_path=urdf_path, urdf_root=root, urdf_base=base)


def import_urdf(path: Path) -> Imported:
    path = Path(path)
    root = parse_xml_any(path, ("robot",), "URDF")
    return import_urdf_root(path, root, "URDF with Gazebo motor-model plugins", path.parent, path)


# --- SDF ------------------------------------------------------------------------------------
def _pose(path, el) -> np.ndarray:
    """The 4x4 pose of an SDF ``<pose>`` child of ``el`` (identity if none)."""
    p = el.find("pose")
    if p is None:
        return np.eye(4)
    for attr in ("relative_to", "frame"):
        if p.get(attr):
            raise VehicleFormatError(path, label(el), p.get(attr),
                                     f"<pose {attr}=...> is not supported; give poses in the model frame "
                                     "(SDF 1.6 default)", p.sourceline)
    v = vector(path, label(el), "pose", " ".join((p.text or "").split()), 6, p.sourceline)
    return pose_matrix(v[:3], v[3:])


def _child_text(el, key, default=None):
    c = el.find(key)
    return (c.text or "").strip() if c is not None else default


def _origin(parent, T, tag="origin"):
    xyz, rpy = clean(T[:3, 3]), clean(matrix_rpy(T[:3, :3]))
    etree.SubElement(parent, tag, xyz=fmt(xyz), rpy=fmt(rpy))


def _inertial(path, link, out) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    where = label(link)
    mass_text = _child_text(inertial, "mass")
    if mass_text is None:
        raise VehicleFormatError(path, where, None, "<inertial> has no <mass>", inertial.sourceline)
    mass = number(path, where, "mass", mass_text, inertial.sourceline, low=0.0, unit="kg")
    el = etree.SubElement(out, "inertial")
    _origin(el, _pose(path, inertial))
    etree.SubElement(el, "mass", value=fmt(mass))
    inertia = inertial.find("inertia")
    vals = {}
    for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        text = _child_text(inertia, key, "0") if inertia is not None else "0"
        vals[key] = fmt(number(path, where, f"inertia {key}", text, inertial.sourceline, unit="kg m^2"))
    etree.SubElement(el, "inertia", vals)


def _visuals(path, link, out, rep) -> None:
    for vis in link.findall("visual"):
        geom = vis.find("geometry")
        shape = next((g for g in geom if isinstance(g.tag, str)), None) if geom is not None else None
        kind = etree.QName(shape).localname if shape is not None else None
        attrs = None
        if kind == "box":
            attrs = {"size": fmt(vector(path, label(link), "box size", " ".join(
                (_child_text(shape, "size", "") or "").split()), 3, shape.sourceline))}
        elif kind == "cylinder":
            attrs = {k: fmt(number(path, label(link), f"cylinder {k}", _child_text(shape, k, ""),
                                   shape.sourceline, low=0.0, unit="m")) for k in ("radius", "length")}
        elif kind == "sphere":
            attrs = {"radius": fmt(number(path, label(link), "sphere radius", _child_text(shape, "radius", ""),
                                          shape.sourceline, low=0.0, unit="m"))}
        if attrs is None:
            rep.skip(f"link {link.get('name')}: visual {vis.get('name')}", kind or "(none)",
                     "only box, cylinder and sphere visuals are converted (meshes are model:// URIs)")
            continue
        v = etree.SubElement(out, "visual")
        _origin(v, _pose(path, vis))
        g = etree.SubElement(v, "geometry")
        etree.SubElement(g, kind, attrs)


def looks_like_sdf(root) -> bool:
    return root.tag == "sdf"


def import_sdf(path: Path) -> Imported:
    """Import an SDF model with motor-model plugins as a generated URDF (links, joints, masses,
    inertias, primitive visuals) plus mavpin rotors."""
    path = Path(path)
    sdf = parse_xml_any(path, ("sdf",), "SDF file")
    models = sdf.findall("model")
    if len(models) != 1:
        raise VehicleFormatError(path, "<sdf>", len(models),
                                 f"has {len(models)} top-level <model> elements; exactly one is imported")
    model = models[0]
    rep = ImportReport(path, f"SDF {sdf.get('version', '?')} with Gazebo motor-model plugins")
    poses, links = {}, {}
    for link in model.findall("link"):
        poses[link.get("name")] = _pose(path, link)
        links[link.get("name")] = link
    if not links:
        raise VehicleFormatError(path, label(model), None, "the model has no <link>")
    robot = etree.Element("robot", name=model.get("name") or path.stem)
    for name, link in links.items():
        out = etree.SubElement(robot, "link", name=name)
        _inertial(path, link, out)
        _visuals(path, link, out, rep)
        if link.find("collision") is not None:
            rep.skip(f"link {name}: collision", "", "collision geometry is not used by mavpin")
    axes, children = {}, set()
    for joint in model.findall("joint"):
        where = label(joint)
        jtype = joint.get("type")
        parent, child = _child_text(joint, "parent"), _child_text(joint, "child")
        if child not in links or parent not in links:
            bad = child if child not in links else parent
            rep.skip(f"joint {joint.get('name')}", f"{parent} -> {child}",
                     f'link "{bad}" is not a link of this model (an <include>d model?); joint left out')
            continue
        if not np.allclose(_pose(path, joint), np.eye(4)):
            raise VehicleFormatError(path, where, None, "a joint <pose> other than 0 0 0 0 0 0 is not "
                                     "supported (URDF puts the joint frame at the child link frame)",
                                     joint.sourceline)
        children.add(child)
        T = np.linalg.inv(poses[parent]) @ poses[child]
        ax = joint.find("axis")
        axis = np.array([0.0, 0.0, 1.0]) if ax is None else vector(
            path, where, "axis xyz", " ".join((_child_text(ax, "xyz", "0 0 1") or "").split()), 3, ax.sourceline)
        if ax is not None and ax.find("xyz") is not None and ax.find("xyz").get("expressed_in"):
            raise VehicleFormatError(path, where, ax.find("xyz").get("expressed_in"),
                                     "<xyz expressed_in=...> is not supported", ax.sourceline)
        in_model = ax is not None and _child_text(ax, "use_parent_model_frame", "0") in ("1", "true")
        if in_model:
            axis = poses[child][:3, :3].T @ axis
        limit = ax.find("limit") if ax is not None else None
        lower = number(path, where, "limit lower", _child_text(limit, "lower", "-1e16"), limit.sourceline) \
            if limit is not None else -1e16
        upper = number(path, where, "limit upper", _child_text(limit, "upper", "1e16"), limit.sourceline) \
            if limit is not None else 1e16
        if jtype == "revolute" and lower == upper:
            rep.note(f"joint {joint.get('name')}: revolute with lower = upper = {lower:g} written as fixed")
            jtype = "fixed"
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise VehicleFormatError(path, where, jtype, f"joint type {jtype} has no URDF equivalent mavpin "
                                     "loads; use revolute, continuous, prismatic or fixed", joint.sourceline)
        j = etree.SubElement(robot, "joint", name=joint.get("name"), type=jtype)
        etree.SubElement(j, "parent", link=parent)
        etree.SubElement(j, "child", link=child)
        _origin(j, T)
        if jtype != "fixed":
            etree.SubElement(j, "axis", xyz=fmt(clean(axis / np.linalg.norm(axis))))
        if jtype in ("revolute", "prismatic"):
            eff = _child_text(limit, "effort", "0") if limit is not None else "0"
            vel = _child_text(limit, "velocity", "0") if limit is not None else "0"
            etree.SubElement(j, "limit", lower=fmt(lower), upper=fmt(upper),
                             effort=fmt(max(number(path, where, "limit effort", eff, None), 0.0)),
                             velocity=fmt(max(number(path, where, "limit velocity", vel, None), 0.0)))
        axes[joint.get("name")] = (child, jtype, axis)
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise VehicleFormatError(path, label(model), ", ".join(roots),
                                 f"the joints leave {len(roots)} links without a parent ({', '.join(roots)}); "
                                 "mavpin needs one tree with one root link (the body)")
    for inc in model.findall("include"):
        rep.skip(f"include {_child_text(inc, 'name', '')}", _child_text(inc, "uri", ""),
                 "included models are not imported: their links, mass and inertia are missing")
    plugins = [el for el in model if isinstance(el.tag, str) and is_motor_plugin(el)]
    if not plugins:
        raise VehicleFormatError(path, label(model), None, "no Gazebo motor-model plugin "
                                 '(<plugin filename="...motor_model.so">) in the model: nothing to import')
    rotors = rotors_from_plugins(path, plugins, axes, rep)
    rep.map("links (pose in the model frame), joints", "URDF links and joints",
            f"{len(links)} links, {len(axes)} joints",
            "joint origin = parent pose^-1 * child pose; axis in the child frame")
    rep.map("inertial (pose, mass, inertia)", "URDF <inertial>", "", "as is (kg, kg m^2, pose in the link)")
    _common_missing(rep)
    for plugin in model.findall("plugin"):
        if not is_motor_plugin(plugin):
            rep.skip(f"plugin {plugin.get('name')}", plugin.get("filename"), "not a motor model")
    return Imported(name=robot.get("name"), report=rep, sections={"rotor": rotors},
                    urdf_path=None, urdf_root=robot, urdf_base=None)


__all__ = ["import_sdf", "import_urdf", "import_urdf_root", "rotors_from_plugins", "looks_like_sdf",
           "looks_like_urdf", "is_motor_plugin"]
