"""The URDF part of a vehicle file as a small, checked tree of links and joints.

Reads ``<link>``/``<joint>`` elements from the (securely parsed) ``<robot>`` element, turns
every number into a finite float (the grammar of :mod:`.grammar`, as urdfdom reads numbers, with
the magnitude bounds stated there) and every ``<origin>`` into a 4x4 pose (URDF semantics:
``xyz`` in metres, ``rpy`` = fixed-axis roll-pitch-yaw in radians, ``R = Rz(y) Ry(p) Rx(r)``),
and checks the structure: unique names, known joint types, parent/child links that exist, one
root, no cycles. Physical checks (mass, inertia, axes) are in :mod:`.validate`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import VehicleFormatError
from .grammar import (MASS_RANGE, MAX_INERTIA, MAX_LENGTH, MAX_MAGNITUDE, NUMBER_RULE, magnitude_error,
                      parse_numbers)
from .limits import MAX_LINKS

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class LinkSpec:
    """A URDF link. ``mass`` [kg] is ``None`` when the link has no ``<inertial>``;
    ``T_com`` (4x4) is the inertial origin in the link frame, ``inertia`` (3x3) [kg·m²] is
    about the COM in the axes of ``T_com``."""

    name: str
    line: int | None
    mass: float | None = None
    T_com: np.ndarray | None = None
    inertia: np.ndarray | None = None


@dataclass(frozen=True)
class JointSpec:
    """A URDF joint: ``T_origin`` (4x4) is the joint frame in the parent link frame at zero
    joint position; ``axis`` (3,) in the joint frame as written (not normalised)."""

    name: str
    type: str
    parent: str
    child: str
    T_origin: np.ndarray
    axis: np.ndarray
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None
    line: int | None


@dataclass(frozen=True)
class UrdfTree:
    """Links and joints of the URDF, in document order, plus the root link name."""

    name: str
    file: Path | None
    links: dict
    joints: dict
    root: str

    def __post_init__(self):
        children: dict[str, list[str]] = {}
        for j in self.joints.values():
            children.setdefault(j.parent, []).append(j.child)
        object.__setattr__(self, "_children", children)

    def child_links(self, link: str) -> list[str]:
        """Links whose parent joint has ``link`` as parent (document order)."""
        return self._children.get(link, [])

    def subtree_links(self, joint: str) -> list[str]:
        """The child link of ``joint`` and every link below it."""
        out, stack, seen = [], [self.joints[joint].child], set()
        while stack:
            link = stack.pop()
            if link in seen:  # only in a cyclic file, which read_urdf_tree refuses
                continue
            seen.add(link)
            out.append(link)
            stack.extend(self.child_links(link))
        return out

    def subtree_joints(self, joint: str) -> list[str]:
        """Every joint strictly below ``joint``."""
        links = set(self.subtree_links(joint))
        return [j.name for j in self.joints.values() if j.parent in links]


def _err(file, el, what, value, reason):
    return VehicleFormatError(file, what, value, reason, getattr(el, "sourceline", None))


def _floats(file, el, attr, n, what, unit, default=None, bound=MAX_MAGNITUDE):
    """``n`` numbers of attribute ``attr``, as urdfdom reads them (:mod:`.grammar`: ASCII, C
    locale; a vector is separated by spaces, a single number has no surrounding space), each
    within ``±bound``."""
    text = el.get(attr)
    if text is None:
        if default is None:
            raise _err(file, el, what, None, f"missing attribute {attr} ({n} numbers, {unit})")
        return np.array(default, dtype=float)
    vals = parse_numbers(text, " ")
    if n == 1 and text != text.strip(" "):  # urdfdom reads single numbers strictly
        vals = None
    if vals is None or len(vals) != n:
        count = f"{n} finite numbers" if n > 1 else "a finite number"
        raise _err(file, el, what, text,
                   f'attribute {attr}="{text}" must be {count} ({unit}); {NUMBER_RULE}')
    why = magnitude_error(vals, bound, unit)
    if why is not None:
        raise _err(file, el, what, text, f'attribute {attr}="{text}" {why}')
    return np.array(vals, dtype=float)


def origin_matrix(xyz, rpy) -> np.ndarray:
    """4x4 pose from URDF ``xyz`` [m] and fixed-axis ``rpy`` [rad] (``R = Rz(y) Ry(p) Rx(r)``)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    R = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                  [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                  [-sp, cp * sr, cp * cr]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = xyz
    return T


def _origin(file, parent_el, what):
    o = parent_el.find("origin")
    if o is None:
        return np.eye(4)
    return origin_matrix(_floats(file, o, "xyz", 3, what + " <origin>", "m", (0, 0, 0), MAX_LENGTH),
                         _floats(file, o, "rpy", 3, what + " <origin>", "rad", (0, 0, 0)))


def _link(file, el) -> LinkSpec:
    name = el.get("name")
    what = f'<link name="{name}">'
    inertial = el.find("inertial")
    if inertial is None:
        return LinkSpec(name, el.sourceline)
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise _err(file, inertial, what, None, "<inertial> needs a <mass value=...> (kg)")
    mass = float(_floats(file, mass_el, "value", 1, what + " <mass>", "kg", bound=MASS_RANGE[1])[0])
    if 0.0 < mass < MASS_RANGE[0]:
        raise _err(file, mass_el, what + " <mass>", mass_el.get("value"),
                   f'mass value="{mass_el.get("value")}" is below the smallest mass mavpin accepts, '
                   f"{MASS_RANGE[0]:g} kg (a link this light makes the mass matrix singular); give its "
                   "physical mass, or mass 0 with a zero inertia for a pure frame")
    I_el = inertial.find("inertia")
    if I_el is None:
        if mass != 0.0:
            raise _err(file, inertial, what, None,
                       "<inertial> with a non-zero mass needs an <inertia ixx=... /> (kg·m²)")
        I = np.zeros((3, 3))
    else:
        c = {k: float(_floats(file, I_el, k, 1, what + " <inertia>", "kg·m²", bound=MAX_INERTIA)[0])
             for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        I = np.array([[c["ixx"], c["ixy"], c["ixz"]],
                      [c["ixy"], c["iyy"], c["iyz"]],
                      [c["ixz"], c["iyz"], c["izz"]]])
    return LinkSpec(name, el.sourceline, mass, _origin(file, inertial, what), I)


def _joint(file, el, links) -> JointSpec:
    name = el.get("name")
    what = f'<joint name="{name}">'
    jtype = el.get("type")
    if jtype not in JOINT_TYPES:
        raise _err(file, el, what, jtype,
                   f'attribute type="{jtype}" must be one of {", ".join(JOINT_TYPES)}')
    ends = {}
    for tag in ("parent", "child"):
        e = el.find(tag)
        link = None if e is None else e.get("link")
        if link is None:
            raise _err(file, el, what, None, f'needs <{tag} link="..."/>')
        if link not in links:
            raise _err(file, e, what, link,
                       f'<{tag} link="{link}"> refers to an unknown link; links: {", ".join(links)}')
        ends[tag] = link
    if el.find("mimic") is not None:
        raise _err(file, el.find("mimic"), what, el.find("mimic").get("joint"),
                   "<mimic> joints are not supported (Pinocchio would treat the joint as independent); "
                   "remove the <mimic> element or the joint")
    axis_el = el.find("axis")
    axis = (np.array([1.0, 0.0, 0.0]) if axis_el is None
            else _floats(file, axis_el, "xyz", 3, what + " <axis>", "unit vector", (1, 0, 0)))
    lim = el.find("limit")
    if lim is not None and (lim.get("effort") is None or lim.get("velocity") is None):
        raise _err(file, lim, what + " <limit>", None,
                   '<limit> needs effort="..." and velocity="..." (URDF requires both; mavpin reads '
                   '0 as "no limit")')
    vals = {}
    for k in ("lower", "upper", "effort", "velocity"):
        vals[k] = (None if lim is None or lim.get(k) is None
                   else float(_floats(file, lim, k, 1, what + " <limit>", "rad, m, N·m, N or per s",
                                     bound=math.inf)[0]))
    if jtype in ("revolute", "prismatic") and (lim is None or vals["lower"] is None or vals["upper"] is None):
        raise _err(file, el, what, jtype,
                   f'a {jtype} joint needs <limit lower="..." upper="..."/> (URDF would default both '
                   "to 0, a joint that cannot move; use type=\"continuous\" for an unbounded revolute "
                   "joint)")
    return JointSpec(name, jtype, ends["parent"], ends["child"], _origin(file, el, what), axis,
                     vals["lower"], vals["upper"], vals["effort"], vals["velocity"], el.sourceline)


# Numeric attributes urdfdom reads that mavpin does not otherwise use (visual and collision
# geometry, colours, joint dynamics, safety controller, calibration): checked against the number
# grammar so that urdfdom never fails on them with a bare "not a valid URDF model".
_OTHER_NUMBERS = {
    "origin": (("xyz", 3, "m"), ("rpy", 3, "rad")), "box": (("size", 3, "m"),),
    "cylinder": (("radius", 1, "m"), ("length", 1, "m")), "sphere": (("radius", 1, "m"),),
    "capsule": (("radius", 1, "m"), ("length", 1, "m")), "mesh": (("scale", 3, ""),),
    "color": (("rgba", 4, ""),), "dynamics": (("damping", 1, ""), ("friction", 1, "")),
    "safety_controller": (("soft_lower_limit", 1, ""), ("soft_upper_limit", 1, ""),
                          ("k_position", 1, ""), ("k_velocity", 1, "")),
    "calibration": (("rising", 1, ""), ("falling", 1, ""), ("reference_position", 1, "")),
}


def _check_other_numbers(file, root) -> None:
    for top in root:
        if top.tag not in ("link", "joint"):
            continue
        what = f'<{top.tag} name="{top.get("name")}">'
        for el in top.iter(*_OTHER_NUMBERS):
            for attr, n, unit in _OTHER_NUMBERS[el.tag]:
                if el.get(attr) is not None:
                    _floats(file, el, attr, n, f"{what} <{el.tag}>", unit or "dimensionless",
                            bound=math.inf)


def _too_many(file, root, tag: str, count: int) -> VehicleFormatError:
    return VehicleFormatError(file, "<robot>", count,
                              f"the URDF has {count} <{tag}> elements; mavpin reads at most {MAX_LINKS} "
                              "(a vehicle has tens)", root.sourceline)


def _by_unique_name(file, tag: str, elements, build) -> dict:
    """``{name: build(element)}`` of the ``<tag>`` elements, refusing a missing or repeated name."""
    out = {}
    for el in elements:
        name = el.get("name")
        if not name:
            raise _err(file, el, f"<{tag}>", None, f'every <{tag}> needs a non-empty name="..."')
        if name in out:
            raise _err(file, el, f'<{tag} name="{name}">', name, f"{tag} name used twice; names must be unique")
        out[name] = build(el)
    return out


def read_urdf_tree(root, file: Path | None) -> UrdfTree:
    """Parse and structurally check the links and joints under ``<robot>`` (``root``)."""
    link_els, joint_els = root.findall("link"), root.findall("joint")
    for tag, els in (("link", link_els), ("joint", joint_els)):
        if len(els) > MAX_LINKS:
            raise _too_many(file, root, tag, len(els))
    _check_other_numbers(file, root)
    links: dict[str, LinkSpec] = _by_unique_name(file, "link", link_els, lambda el: _link(file, el))
    if not links:
        raise VehicleFormatError(file, "<robot>", None, "the URDF has no <link>; a vehicle needs at least its body link")
    joints: dict[str, JointSpec] = _by_unique_name(file, "joint", joint_els, lambda el: _joint(file, el, links))
    parents: dict[str, str] = {}
    for j in joints.values():
        if j.child in parents:
            raise VehicleFormatError(file, f'<joint name="{j.name}">', j.child,
                                     f'link "{j.child}" is already the child of joint "{parents[j.child]}"; '
                                     "a URDF must be a tree (one parent per link)", j.line)
        parents[j.child] = j.name
    roots = [name for name in links if name not in parents]
    if len(roots) != 1:
        if not roots:
            reason = "the joints form a cycle: every link has a parent; exactly one root link is needed"
        else:
            reason = (f"the URDF has {len(roots)} root links ({', '.join(roots)}); exactly one root link "
                      "(the vehicle body) is needed: connect the others to it with joints")
        raise VehicleFormatError(file, "<robot>", ", ".join(roots), reason, root.sourceline)
    if not (root.get("name") or "").strip():
        raise VehicleFormatError(file, "<robot>", root.get("name"),
                                 '<robot> needs a non-empty name="..." attribute (URDF requires it)',
                                 root.sourceline)
    tree = UrdfTree(root.get("name"), file, links, joints, roots[0])
    reached: set[str] = set()
    stack = [roots[0]]
    while stack:  # linear: every link is pushed once (one parent per link, checked above)
        link = stack.pop()
        reached.add(link)
        stack.extend(c for c in tree.child_links(link) if c not in reached)
    if len(reached) != len(links):
        lost = [n for n in links if n not in reached]
        raise VehicleFormatError(file, "<robot>", ", ".join(lost),
                                 f"links {', '.join(lost)} form a cycle unreachable from the root "
                                 f'"{roots[0]}"; a URDF must be a tree', root.sourceline)
    return tree


__all__ = ["JOINT_TYPES", "MOVING_TYPES", "LinkSpec", "JointSpec", "UrdfTree", "origin_matrix",
           "read_urdf_tree"]
