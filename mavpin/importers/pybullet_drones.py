"""gym-pybullet-drones URDF files: the ``<properties>`` element of ``cf2x.urdf``, ``cf2p.urdf``,
``racer.urdf`` (utiasDSL/gym-pybullet-drones, ``gym_pybullet_drones/assets``).

The conventions are those of its ``BaseAviary`` (``_parseURDFParameters`` and ``_physics``):

* rotor speeds are in **RPM** (revolutions per minute): thrust ``F_i = kf · rpm_i²`` [N] and
  yaw torque ``km · rpm_i²`` [N·m], so with ``θ̇ = rpm · 2π/60`` [rad/s]
  ``k_thrust = kf · (60/2π)²`` and ``k_drag = km · (60/2π)²`` [N·s²/rad², N·m·s²/rad²];
* rotor ``i`` pushes along ``+z`` of the URDF's link ``i`` (link indices follow the joints;
  PyBullet's link frame is the link's inertial frame), applied at that link's centre of mass;
* yaw torque ``−τ₀ + τ₁ − τ₂ + τ₃`` about ``z`` (negated for ``racer``): rotors 0 and 2 turn
  about ``+z`` (``axis = 0 0 1``, ``spin = 1``), rotors 1 and 3 about ``−z`` (``axis = 0 0 −1``,
  ``spin = −1``, thrust along ``−axis`` = up); the reverse for ``racer``;
* ``MAX_RPM = √(thrust2weight · G · M / (4 kf))`` with ``G = 9.8`` m/s² (``BaseAviary.G``) and
  ``M`` the mass of the first link: ``speed_max = MAX_RPM · 2π/60``; the gravity of the
  imported vehicle is 9.8 m/s², so that hover and limits are gym-pybullet-drones' own.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..description.errors import VehicleFormatError
from .report import ImportReport, Imported, clean, label, number, parse_xml_any, vector

FORMAT = "gym-pybullet-drones URDF <properties>"
RPM = 2 * math.pi / 60
"""rad/s per RPM."""
G = 9.8
"""gym-pybullet-drones' gravity [m/s²] (``BaseAviary.G``)."""
MODELS = ("cf2x", "cf2p", "racer")
"""gym-pybullet-drones' ``DroneModel`` values; ``racer`` has the reversed spin directions."""

NOT_MAPPED = {
    "max_speed_kmh": "a speed limit of gym-pybullet-drones' velocity-control action; mavpin has no "
                     "vehicle speed limit",
    "gnd_eff_coeff": "ground-effect model (Physics.PYB_GND); mavpin models no ground effect",
    "prop_radius": "used by the ground-effect and downwash models only; mavpin models neither",
    "drag_coeff_xy": "drag proportional to the sum of rotor speeds times the velocity (Physics.PYB_DRAG); "
                     "mavpin body drag has constant coefficients",
    "drag_coeff_z": "as drag_coeff_xy, along z",
    "drag_coeff": "older files' drag coefficient, as drag_coeff_xy",
    "dw_coeff_1": "downwash between vehicles (Physics.PYB_DW); mavpin simulates one vehicle",
    "dw_coeff_2": "downwash between vehicles (Physics.PYB_DW)",
    "dw_coeff_3": "downwash between vehicles (Physics.PYB_DW)",
}


def looks_like(root) -> bool:
    return root.tag == "robot" and root.find("properties") is not None


def import_file(path: Path, *, drone_model: str | None = None) -> Imported:
    """Import a gym-pybullet-drones URDF (see the module docstring for the conventions).

    drone_model : ``cf2x``, ``cf2p`` or ``racer`` (spin directions); default: the file name's
        stem if it is one of them, else ``cf2x``'s directions (reported).
    """
    path = Path(path)
    root = parse_xml_any(path, ("robot",), "gym-pybullet-drones URDF")
    props = root.find("properties")
    if props is None:
        raise VehicleFormatError(path, "<robot>", None, "no <properties> element: this is not a "
                                 "gym-pybullet-drones URDF (it has <properties arm= kf= km= ...>)")
    rep = ImportReport(path, FORMAT)
    where, line = label(props), props.sourceline

    def need(key, unit, low=0.0, low_open=True):
        if key not in props.attrib:
            raise VehicleFormatError(path, where, None, f"attribute {key} is missing; gym-pybullet-drones "
                                     f"needs it and so does the import ({unit})", line)
        return number(path, where, key, props.get(key), line, low=low, low_open=low_open, unit=unit)

    kf = need("kf", "N/RPM^2")
    km = need("km", "N m/RPM^2", low_open=False)
    t2w = need("thrust2weight", "thrust-to-weight ratio")

    model = drone_model or (path.stem if path.stem in MODELS else None)
    if model is not None and model not in MODELS:
        raise VehicleFormatError(None, "--drone-model", model,
                                 f"unknown drone model {model!r}; one of {', '.join(MODELS)}")
    if model is None:
        model = "cf2x"
        rep.note(f"the file name {path.name} is not one of gym-pybullet-drones' models "
                 f"({', '.join(MODELS)}); rotor spins as cf2x/cf2p (yaw torque -t0 + t1 - t2 + t3); "
                 "give --drone-model racer for the reversed directions")
    reversed_ = model == "racer"

    links = root.findall("link")
    joints = root.findall("joint")
    if not links or links[0].find("inertial/mass") is None:
        raise VehicleFormatError(path, "<robot>", None, "the first <link> must be the body with "
                                 "<inertial><mass value=.../>: gym-pybullet-drones reads M there")
    mass_el = links[0].find("inertial/mass")
    mass = number(path, label(links[0]), "mass value", mass_el.get("value"), mass_el.sourceline,
                  low=0.0, low_open=True, unit="kg")
    if len(joints) < 4:
        raise VehicleFormatError(path, "<robot>", len(joints),
                                 f"has {len(joints)} joints; gym-pybullet-drones applies the four rotor "
                                 "forces to the child links of the first four joints (prop0_link ...)")
    by_name = {lk.get("name"): lk for lk in links}
    max_rpm = math.sqrt(t2w * G * mass / (4 * kf))
    k_thrust, k_drag, speed_max = kf / RPM ** 2, km / RPM ** 2, max_rpm * RPM
    rotors = []
    for i, joint in enumerate(joints[:4]):
        child = joint.find("child")
        name = child.get("link") if child is not None else None
        link = by_name.get(name)
        if link is None:
            raise VehicleFormatError(path, label(joint), name, "the child link of this joint (rotor "
                                     f"{i} of gym-pybullet-drones) is not a <link> of the file", joint.sourceline)
        origin = link.find("inertial/origin")
        xyz = vector(path, label(link), "inertial origin xyz", origin.get("xyz", "0 0 0"), 3,
                     origin.sourceline) if origin is not None else [0.0, 0.0, 0.0]
        rpy = vector(path, label(link), "inertial origin rpy", origin.get("rpy", "0 0 0"), 3,
                     origin.sourceline) if origin is not None else [0.0, 0.0, 0.0]
        up = (i % 2 == 0) != reversed_       # turns about +z (reaction torque along -z)
        rotors.append({"name": name.removesuffix("_link"), "link": name, "xyz": clean(xyz),
                       "rpy": clean(rpy), "axis": [0.0, 0.0, 1.0 if up else -1.0],
                       "spin": 1 if up else -1, "k_thrust": k_thrust, "k_drag": k_drag,
                       "speed_min": 0.0, "speed_max": speed_max})
    rep.map("kf [N/RPM^2]", "rotor.k_thrust [N s^2/rad^2]", k_thrust, "kf * (60/(2 pi))^2")
    rep.map("km [N m/RPM^2]", "rotor.k_drag [N m s^2/rad^2]", k_drag, "km * (60/(2 pi))^2")
    rep.map("thrust2weight", "rotor.speed_max [rad/s]", speed_max,
            f"sqrt(thrust2weight * 9.8 * M / (4 kf)) RPM * 2 pi/60, M = {mass!r} kg (first link)")
    rep.map("(BaseAviary.G)", "vehicle.gravity [m/s^2]", G, "gym-pybullet-drones' gravity")
    rep.map("links of joints 0-3: inertial origin", "rotor.link, rotor.xyz, rotor.rpy",
            ", ".join(r["link"] for r in rotors), "force at the link's centre of mass, along its z")
    signs = "+ - + -" if not reversed_ else "- + - +"
    rep.map(f"drone model {model} (yaw torque {'-t0 + t1 - t2 + t3' if not reversed_ else 't0 - t1 + t2 - t3'})",
            "rotor.axis, rotor.spin", signs,
            "reaction torque -k_drag axis: axis +z turns about +z, axis -z with spin -1 pushes up")
    rep.map("(RPM range from 0)", "rotor.speed_min [rad/s]", 0.0, "actions map to 0 .. MAX_RPM")
    if "arm" in props.attrib:
        arm = number(path, where, "arm", props.get("arm"), line, low=0.0, unit="m")
        dist = [math.hypot(r["xyz"][0], r["xyz"][1]) for r in rotors]
        rep.skip("arm", arm, "used by gym-pybullet-drones' explicit dynamics (Physics.DYN) only; the rotor "
                 "positions come from the prop links (distances from the z axis "
                 + ", ".join(f"{d:.4g}" for d in dist) + " m)")
    for key, value in props.attrib.items():
        if key in ("kf", "km", "thrust2weight", "arm"):
            continue
        rep.skip(key, value, NOT_MAPPED.get(key, "not read by gym-pybullet-drones' BaseAviary"))
    rep.lack("vehicle.air_density", "not in the source; mavpin's default 1.225 kg/m^3 (used by wings only)")
    rep.lack("motor (resistance, torque_constant)", "no electrical motor data; no [[motor]] written")
    rep.lack("body_drag", "no drag with constant coefficients; none written (see drag_coeff_*)")
    return Imported(name=root.get("name") or path.stem, report=rep,
                    sections={"vehicle": {"gravity": G}, "rotor": rotors},
                    urdf_path=path, urdf_root=root, urdf_base=path.parent)


__all__ = ["import_file", "looks_like", "FORMAT", "RPM", "G", "MODELS"]
