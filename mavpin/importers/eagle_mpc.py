"""eagle_mpc platform files (PepMS/eagle-mpc ``yaml/<vehicle>/platform/<vehicle>.yaml``).

Schema (``MultiCopterBaseParams::autoSetup``): under ``platform:`` the thrust coefficient ``cf``
[N·s²/rad²], the moment coefficient ``cm`` [N·m·s²/rad²], ``max_thrust``/``min_thrust`` per rotor
[N], ``base_link_name``, ``n_rotors`` and ``$rotors`` (or ``rotors``): per rotor ``translation``
[m] and ``orientation`` (quaternion x, y, z, w) in the base link frame and ``spin_direction``
(``[-1]`` or ``[1]``; −1 is counter-clockwise). eagle_mpc's allocation column of rotor ``i`` is
force ``n_i = R_i e_z`` and moment ``p_i × n_i + spin_i · (cm/cf) · n_i`` per unit thrust.

mavpin (``C_i = (−K_d r_i, ε_i K_l r_i)``): a massless rotor on ``base_link_name`` at
``translation``/``orientation`` with ``k_thrust = cf``, ``k_drag = cm``, axis
``r_i = −spin_i · e_z`` and ``spin = −spin_i`` (thrust ``ε_i r_i = e_z``, moment
``−cm · r_i = spin_i · cm · e_z``: eagle_mpc's), ``speed_max = √(max_thrust/cf)``,
``speed_min = √(min_thrust/cf)`` (eagle_mpc's ``max_prop_speed_``/``min_prop_speed_``).

The platform file has no mass or inertia: the URDF of the vehicle is given separately
(``--urdf``), and the output is a sidecar TOML naming it.
"""
from __future__ import annotations

import math
from pathlib import Path

from ..description.errors import VehicleFormatError
from ..description.grammar import MAX_MAGNITUDE
from ..description.registry import ERD_PREFIX, resolve_reference
from .report import (ImportReport, Imported, clean, matrix_rpy, parse_xml_any, quaternion_matrix,
                     read_source, shown)

FORMAT = "eagle_mpc platform YAML"
KNOWN = ("cf", "cm", "max_thrust", "min_thrust", "base_link_name", "n_rotors", "$rotors", "rotors")
MAX_DEPTH = 10


def _yaml_load(path: Path):
    """``yaml.safe_load`` that refuses anchors and aliases (no 'billion laughs') and deep nesting."""
    import yaml

    class Loader(yaml.SafeLoader):
        depth = 0

        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise VehicleFormatError(path, None, None, "YAML aliases (*name) are not allowed in an "
                                         "imported file; write the values out", event.start_mark.line + 1)
            event = self.peek_event()
            if getattr(event, "anchor", None):
                raise VehicleFormatError(path, None, None, "YAML anchors (&name) are not allowed in an "
                                         "imported file; write the values out", event.start_mark.line + 1)
            self.depth += 1
            if self.depth > MAX_DEPTH:
                raise VehicleFormatError(path, None, None, f"the YAML nests more than {MAX_DEPTH} levels; "
                                         "a platform file nests 4", event.start_mark.line + 1)
            try:
                return super().compose_node(parent, index)
            finally:
                self.depth -= 1

    data = read_source(path, "eagle_mpc platform file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise VehicleFormatError(path, None, None, f"the file is not UTF-8 text (byte 0x{e.object[e.start]:02x} "
                                 f"at offset {e.start})") from None
    try:
        return yaml.load(text, Loader=Loader)  # noqa: S506 - a SafeLoader subclass
    except (ValueError, RecursionError) as e:  # e.g. an integer with more digits than Python converts
        if isinstance(e, VehicleFormatError):
            raise
        raise VehicleFormatError(path, None, None, f"cannot read a value: {shown(e)}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or "not valid YAML"
        raise VehicleFormatError(path, None, None, f"malformed YAML: {problem}",
                                 mark.line + 1 if mark is not None else None) from None


def _num(path, where, key, value, *, low=None, low_open=False, unit=""):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or abs(value) > MAX_MAGNITUDE:
        shown = value if isinstance(value, (int, float, str)) and len(str(value)) <= 40 else type(value).__name__
        raise VehicleFormatError(path, where, shown, f"{key} must be a finite number"
                                 f"{(' [' + unit + ']') if unit else ''}")
    if low is not None and (value <= low if low_open else value < low):
        raise VehicleFormatError(path, where, value, f"{key} = {value} must be {'>' if low_open else '>='} "
                                 f"{low:g}{(' ' + unit) if unit else ''}")
    return float(value)


def _vec(path, where, key, value, n):
    if not isinstance(value, list) or len(value) != n:
        raise VehicleFormatError(path, where, None, f"{key} must be a list of {n} numbers, e.g. "
                                 f"[{', '.join(['0'] * n)}]")
    return [_num(path, where, f"{key}[{i}]", v) for i, v in enumerate(value)]


def looks_like(path: Path) -> bool:
    return path.suffix.lower() in (".yaml", ".yml")


def import_file(path: Path, *, urdf: str | Path | None = None) -> Imported:
    """Import an eagle_mpc platform file; ``urdf``: the vehicle's URDF (mass, inertia, the base
    link; a path or ``erd:<path>`` inside example-robot-data), required."""
    path = Path(path)
    doc = _yaml_load(path)
    if not isinstance(doc, dict) or not isinstance(doc.get("platform"), dict):
        raise VehicleFormatError(path, None, None, "the file must have a top-level 'platform:' mapping "
                                 "(an eagle_mpc platform file: cf, cm, max_thrust, min_thrust, "
                                 "base_link_name, n_rotors, $rotors)")
    p = doc["platform"]
    where = "platform"
    rep = ImportReport(path, FORMAT)
    for key in ("cf", "cm", "max_thrust", "base_link_name", "n_rotors"):
        if key not in p:
            raise VehicleFormatError(path, where, None, f"key {key} is missing; eagle_mpc needs it and so "
                                     "does the import")
    cf = _num(path, where, "cf", p["cf"], low=0.0, low_open=True, unit="N s^2/rad^2")
    cm = _num(path, where, "cm", p["cm"], low=0.0, unit="N m s^2/rad^2")
    max_thrust = _num(path, where, "max_thrust", p["max_thrust"], low=0.0, low_open=True, unit="N")
    min_thrust = _num(path, where, "min_thrust", p.get("min_thrust", 0.0), low=0.0, unit="N")
    if min_thrust >= max_thrust:
        raise VehicleFormatError(path, where, min_thrust, f"min_thrust = {min_thrust} must be below "
                                 f"max_thrust = {max_thrust} N")
    base = p["base_link_name"]
    if not isinstance(base, str) or not base:
        raise VehicleFormatError(path, where, None, "base_link_name must be a non-empty string (a link of "
                                 "the URDF)")
    n = p["n_rotors"]
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1000:
        raise VehicleFormatError(path, where, n if isinstance(n, (int, float)) else None,
                                 f"n_rotors {shown(n)} must be a whole number between 1 and 1000")
    rotors_in = p.get("$rotors", p.get("rotors"))
    if not isinstance(rotors_in, list) or len(rotors_in) != n:
        count = len(rotors_in) if isinstance(rotors_in, list) else 0
        raise VehicleFormatError(path, where, count, f"$rotors must be a list of n_rotors = {n} rotors "
                                 f"(translation, orientation, spin_direction); found {count}")
    if urdf is None:
        raise VehicleFormatError(path, None, None, "an eagle_mpc platform file has no mass or inertia: give "
                                 "the vehicle's URDF with --urdf FILE (its base link must be "
                                 f'"{base}")')
    ref = str(urdf) if str(urdf).startswith(ERD_PREFIX) else None
    urdf = resolve_reference(str(urdf), None, None, "--urdf") if ref else Path(urdf)
    root = parse_xml_any(urdf, ("robot",), "URDF")
    link_names = [lk.get("name") for lk in root.findall("link")]
    if base not in link_names:
        raise VehicleFormatError(path, where, base, f'base_link_name "{shown(base)}" is not a link of '
                                 f"{Path(urdf).name}; give the URDF of this platform")
    k_max, k_min = math.sqrt(max_thrust / cf), math.sqrt(min_thrust / cf)
    rotors = []
    for i, r in enumerate(rotors_in):
        w = f"$rotors[{i}]"
        if not isinstance(r, dict):
            raise VehicleFormatError(path, w, None, "each rotor must be a mapping with translation, "
                                     "orientation and spin_direction")
        for key in ("translation", "orientation", "spin_direction"):
            if key not in r:
                raise VehicleFormatError(path, w, None, f"key {key} is missing")
        xyz = _vec(path, w, "translation", r["translation"], 3)
        q = _vec(path, w, "orientation", r["orientation"], 4)
        if math.sqrt(sum(x * x for x in q)) < 1e-9:
            raise VehicleFormatError(path, w, None, "orientation is a zero quaternion; give x, y, z, w of "
                                     "unit length")
        spin_list = r["spin_direction"]
        s = spin_list[0] if isinstance(spin_list, list) and len(spin_list) == 1 else spin_list
        if isinstance(s, bool) or s not in (1, -1):
            raise VehicleFormatError(path, w, s if isinstance(s, (int, float)) else None,
                                     f"spin_direction {shown(spin_list)} must be [1] or [-1] (-1: counter-clockwise)")
        rpy = matrix_rpy(quaternion_matrix(q))
        rotors.append({"name": f"rotor_{i}", "link": base, "xyz": clean(xyz), "rpy": clean(rpy),
                       "axis": [0.0, 0.0, float(-s)], "spin": int(-s), "k_thrust": cf, "k_drag": cm,
                       "speed_min": k_min, "speed_max": k_max})
        rep.map(f"{w}.translation, orientation (x y z w)", f"rotor rotor_{i}: link, xyz, rpy",
                f"{base}; {' '.join(map(repr, clean(xyz)))}; {' '.join(map(repr, clean(rpy)))}",
                "quaternion normalised, as roll-pitch-yaw (R = Rz Ry Rx)")
        rep.map(f"{w}.spin_direction", f"rotor rotor_{i}: axis, spin", f"0 0 {-s}; {-s}",
                "axis = -spin_direction * z, spin = -spin_direction (moment spin_direction * cm * z)")
    rep.map("cf [N s^2/rad^2]", "rotor.k_thrust", cf, "as is")
    rep.map("cm [N m s^2/rad^2]", "rotor.k_drag", cm, "as is (eagle_mpc's yaw moment per squared speed)")
    rep.map("max_thrust [N]", "rotor.speed_max [rad/s]", k_max, "sqrt(max_thrust / cf)")
    rep.map("min_thrust [N]", "rotor.speed_min [rad/s]", k_min,
            "sqrt(min_thrust / cf)" if "min_thrust" in p else "not given: 0 (eagle_mpc's default)")
    if "min_thrust" not in p:
        rep.lack("min_thrust", "not in the source; speed_min = 0")
    for key, value in p.items():
        if key not in KNOWN:
            rep.skip(f"platform.{key}", value if isinstance(value, (int, float, str)) else type(value).__name__,
                     "not read by eagle_mpc's MultiCopterBaseParams")
    for key in doc:
        if key != "platform":
            rep.skip(key, "...", "only the platform section is imported")
    rep.lack("vehicle.gravity", "not in the source; mavpin's default 9.81 m/s^2")
    rep.lack("vehicle.air_density", "not in the source; mavpin's default 1.225 kg/m^3")
    rep.lack("motor (resistance, torque_constant)", "no electrical motor data; no [[motor]] written")
    rep.lack("body_drag", "no drag in a platform file; none written")
    rep.note(f"mass, inertia and joints come from {Path(urdf).name}; the platform's rotors are massless "
             f"rotors on {base}")
    moving = [j.get("name") for j in root.findall("joint") if j.get("type") not in ("fixed", None)]
    if moving:
        rep.note(f"{len(moving)} moving joints of {Path(urdf).name} stay joints of the model (role arm: "
                 f"no rotor is on them): {', '.join(shown(m, 40) for m in moving[:12])}"
                 f"{' ...' if len(moving) > 12 else ''}; if they are the rotors' joints, import the "
                 "vehicle's SDF or xacro instead, or write the rotors with joint= by hand")
    return Imported(name=path.stem, report=rep, sections={"rotor": rotors}, urdf_path=Path(urdf),
                    urdf_root=root, urdf_base=Path(urdf).parent, urdf_ref=ref)


__all__ = ["import_file", "looks_like", "FORMAT"]
