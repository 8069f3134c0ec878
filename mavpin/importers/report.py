"""What every importer shares: the mapping report, reading source values, poses, and writing
the result as a sidecar TOML or as a URDF with mavpin elements (``docs/importers.md``).

An importer turns a source file into an :class:`Imported`: the mavpin sections (``vehicle``,
``rotor``, ``motor``, ``body_drag``, keys as in ``docs/vehicle-format.md``), the URDF they
extend (an existing file usable as it is, or a generated URDF tree) and an
:class:`ImportReport` that lists, for the person who reads the output:

* ``mapped``: source key → mavpin key, the value written and the conversion rule;
* ``missing``: what mavpin can use but the source does not give (never invented: the mavpin
  default applies, or the element is left out);
* ``not_mapped``: source keys with no mavpin equivalent (kept in the report with their value).

The report is printed by ``mavpin import`` and written into the output file as comments.
"""
from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from ..description.errors import VehicleFormatError, printable
from ..description.grammar import NUMBER_RULE, parse_number, parse_numbers
from ..description.limits import MAX_URDF_BYTES, read_bounded
from ..description.xml_extension import MAVPIN_NS

MAX_SOURCE_BYTES = MAX_URDF_BYTES
"""Largest source file [bytes] an importer reads (16 MiB, as a URDF)."""


# --- the report ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Mapping:
    """One mapped value: ``source`` key (as written in the source format) → ``target`` mavpin
    key, the ``value`` written (text) and the conversion ``rule``."""

    source: str
    target: str
    value: str
    rule: str


@dataclass
class ImportReport:
    """What was mapped, what the source lacks, what has no mavpin equivalent, and notes."""

    source: Path
    format: str
    mapped: list = field(default_factory=list)
    missing: list = field(default_factory=list)       # (mavpin key, what happens instead)
    not_mapped: list = field(default_factory=list)    # (source key, value, why)
    notes: list = field(default_factory=list)

    def map(self, source: str, target: str, value, rule: str) -> None:
        self.mapped.append(Mapping(source, target, fmt(value), rule))

    def lack(self, target: str, consequence: str) -> None:
        self.missing.append((target, consequence))

    def skip(self, source: str, value, why: str) -> None:
        self.not_mapped.append((source, fmt(value), why))

    def note(self, text: str) -> None:
        self.notes.append(text)

    def lines(self) -> list[str]:
        """The report as plain lines (printed, and written as comments)."""
        out = [f"imported by 'mavpin import' from {self.source.name} ({self.format})"]
        if self.mapped:
            out.append("mapped (source -> mavpin: value, rule):")
            out += [f"  {m.source} -> {m.target}: {m.value}  ({m.rule})" for m in self.mapped]
        out.append("missing in the source (not invented):" if self.missing
                   else "missing in the source: nothing mavpin uses")
        out += [f"  {k}: {why}" for k, why in self.missing]
        if self.not_mapped:
            out.append("not mapped (no mavpin equivalent):")
            out += [f"  {k} = {v}: {why}" for k, v, why in self.not_mapped]
        if self.notes:
            out.append("notes:")
            out += [f"  {n}" for n in self.notes]
        return [printable(line) for line in out]


@dataclass
class Imported:
    """The result of an importer.

    name : vehicle name; sections : ``{"vehicle": {...}, "rotor": [...], "motor": [...],
    "body_drag": [...]}`` with sidecar keys and Python values; urdf_path : an existing URDF
    the sections apply to as it is (``None`` if the URDF is generated); urdf_root : the URDF
    to write (``<robot>`` tree without mavpin elements), generated or a copy of the source's;
    urdf_base : the folder relative mesh paths of ``urdf_root`` are relative to; urdf_ref : how
    a sidecar names ``urdf_path`` when it is not a plain path (``erd:...``).
    """

    name: str
    report: ImportReport
    sections: dict
    urdf_path: Path | None = None
    urdf_root: object = None
    urdf_base: Path | None = None
    urdf_ref: str | None = None


# --- reading sources ----------------------------------------------------------------------
def read_source(path: Path, what: str) -> bytes:
    """The bytes of a source file (at most :data:`MAX_SOURCE_BYTES`)."""
    path = Path(path)
    if not path.is_file():
        from ..description.errors import VehicleFileNotFoundError
        raise VehicleFileNotFoundError(path, None, str(path),
                                       f"{what} {path} does not exist; give the path of the file to import")
    return read_bounded(path, MAX_SOURCE_BYTES, what)


def parse_xml_any(path: Path, roots: tuple[str, ...], what: str):
    """Parse an XML source as the vehicle loader parses a URDF (no DTD, no entity expansion,
    no network, bounded size and depth) and check that the root element is one of ``roots``."""
    from ..description import xml_extension as xe

    text = xe.decode_xml(read_source(path, what), path)
    markup = xe._HIDDEN.sub(lambda m: "\n" * m.group().count("\n"), text)
    for pat, tag in (("<!ENTITY", "<!ENTITY>"), ("<!DOCTYPE", "<!DOCTYPE>")):
        if pat in markup:
            line = markup[:markup.index(pat)].count("\n") + 1
            raise VehicleFormatError(path, tag, None,
                                     f"{tag} declarations are not allowed (entity expansion and external "
                                     "entities are a security risk); remove them", line)
    try:
        root = etree.fromstring(text, xe._secure_parser())
    except etree.XMLSyntaxError as e:
        raise VehicleFormatError(path, None, None, f"malformed XML: {e.msg}; the {what} must be "
                                 "well-formed XML", e.lineno or None) from None
    except ValueError as e:
        raise VehicleFormatError(path, None, None, f"cannot parse the file: {e}") from None
    if etree.QName(root).localname not in roots or etree.QName(root).namespace is not None:
        raise VehicleFormatError(path, f"<{root.tag}>", root.tag,
                                 f"the root element must be {' or '.join(f'<{r}>' for r in roots)} "
                                 f"(a {what})", root.sourceline)
    return root


def label(el) -> str:
    """``<tag name="...">`` of a source XML element, for messages."""
    tag = etree.QName(el).localname if isinstance(el.tag, str) else "?"
    for key in ("name", "filename", "link"):
        if key in el.attrib:
            return f'<{tag} {key}="{el.attrib[key]}">'
    return f"<{tag}>"


def shown(value, limit: int = 60) -> str:
    """A source value for a message: its text, cut to ``limit`` characters (never a whole file)."""
    text = str(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def number(file: Path, where: str, key: str, text, line=None, *, low=None, low_open=False,
           unit: str = "") -> float:
    """``text`` (from ``where``/``key``) as a finite number of the mavpin grammar, optionally
    ``≥ low`` (``> low`` with ``low_open``); else a one-line error naming file, element, value."""
    x = parse_number(text.strip()) if isinstance(text, str) else None
    if x is None:
        raise VehicleFormatError(file, where, text, f"{key}={json.dumps(shown(text))} is not a number; "
                                 f"{NUMBER_RULE}", line)
    if low is not None and (x <= low if low_open else x < low):
        raise VehicleFormatError(file, where, text, f"{key}={text.strip()} must be "
                                 f"{'>' if low_open else '>='} {low:g}{(' ' + unit) if unit else ''}", line)
    return x


def vector(file: Path, where: str, key: str, text, n: int, line=None) -> np.ndarray:
    """``n`` space-separated numbers."""
    vals = parse_numbers(text) if isinstance(text, str) else None
    if vals is None or len(vals) != n:
        raise VehicleFormatError(file, where, text, f"{key}={json.dumps(shown(text))} must be {n} numbers "
                                 f"separated by spaces; {NUMBER_RULE}", line)
    return np.array(vals)


def fmt(value) -> str:
    """A value as written in the report and in output files (floats exactly, by ``repr``)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (float, np.floating)):
        return repr(float(value) + 0.0)
    if isinstance(value, (list, tuple, np.ndarray)):
        return " ".join(fmt(v) for v in value)
    return str(value)


# --- poses --------------------------------------------------------------------------------
def rpy_matrix(rpy) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF and SDF convention)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def matrix_rpy(R) -> np.ndarray:
    """Roll, pitch, yaw of a rotation matrix (inverse of :func:`rpy_matrix`)."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:  # gimbal lock: put everything in yaw
        return np.array([0.0, pitch, math.atan2(-R[0, 1], R[1, 1])])
    return np.array([math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])])


def pose_matrix(xyz, rpy) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(rpy)
    T[:3, 3] = xyz
    return T


def quaternion_matrix(xyzw) -> np.ndarray:
    """Rotation of a quaternion given as ``(x, y, z, w)``, normalised first."""
    x, y, z, w = np.asarray(xyzw, dtype=float) / np.linalg.norm(xyzw)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def clean(vals) -> list[float]:
    """Floats with values within 1e-15 of 0 written as 0 (no ``-0.0`` or ``1e-17`` in files)."""
    return [0.0 if abs(v) < 1e-15 else float(v) for v in vals]


# --- writing ------------------------------------------------------------------------------
SECTION_ORDER = ("rotor", "motor", "body_drag")


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v) + 0.0)
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


def sidecar_text(imp: Imported, urdf_ref: str) -> str:
    """The sidecar TOML of ``imp`` naming ``urdf_ref``, the report as leading comments."""
    lines = [f"# {line}" for line in imp.report.lines()]
    lines += ["", f"urdf = {_toml_value(urdf_ref)}", f"name = {_toml_value(imp.name)}"]
    if imp.sections.get("vehicle"):
        lines += ["", "[vehicle]"] + [f"{k} = {_toml_value(v)}" for k, v in imp.sections["vehicle"].items()]
    for section in SECTION_ORDER:
        for table in imp.sections.get(section, []):
            lines += ["", f"[[{section}]]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _xml_attr(v) -> str:
    if isinstance(v, (list, tuple, np.ndarray)):
        return " ".join(_xml_attr(x) for x in v)
    return fmt(v)


def _comment_text(lines: list[str]) -> str:
    body = "\n".join("  " + line.replace("--", "- -") for line in lines)
    return "\n" + body + "\n"


def urdf_text(imp: Imported, out: Path, *, extension: bool = True) -> str:
    """``imp.urdf_root`` with the mavpin namespace, the mavpin elements and the report (as a
    comment); relative mesh file names rewritten to stay valid from ``out``'s folder. With
    ``extension=False`` the plain URDF (for a sidecar beside it), with a comment naming the sidecar."""
    src = imp.urdf_root
    root = etree.Element("robot", nsmap={"mavpin": MAVPIN_NS} if extension else None)
    for k, v in src.attrib.items():
        root.set(k, v)
    lines = imp.report.lines() if extension else [
        f"generated by 'mavpin import' from {imp.report.source.name} ({imp.report.format});",
        f"the mavpin part (rotors, limits, report) is in {out.with_suffix('.toml').name}"]
    root.append(etree.Comment(_comment_text([printable(x) for x in lines])))
    for child in src:
        if isinstance(child.tag, str) and etree.QName(child).namespace == MAVPIN_NS:
            continue
        root.append(copy.deepcopy(child))
    if imp.urdf_base is not None:
        _rebase_meshes(root, imp.urdf_base, out.parent)
    vehicle = imp.sections.get("vehicle") if extension else None
    if vehicle:
        etree.SubElement(root, f"{{{MAVPIN_NS}}}vehicle", {k: _xml_attr(v) for k, v in vehicle.items()})
    for section in SECTION_ORDER if extension else ():
        for table in imp.sections.get(section, []):
            etree.SubElement(root, f"{{{MAVPIN_NS}}}{section}", {k: _xml_attr(v) for k, v in table.items()})
    etree.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + etree.tostring(root, encoding="unicode") + "\n"


def _rebase_meshes(root, base: Path, out_dir: Path) -> None:
    for mesh in root.iter("mesh"):
        name = mesh.get("filename")
        if not name or "://" in name or os.path.isabs(name):
            continue
        target = (base / name).resolve()
        mesh.set("filename", os.path.relpath(target, out_dir.resolve()))


__all__ = ["Mapping", "ImportReport", "Imported", "read_source", "parse_xml_any", "label", "number",
           "vector", "fmt", "shown", "rpy_matrix", "matrix_rpy", "pose_matrix", "quaternion_matrix", "clean",
           "sidecar_text", "urdf_text", "MAX_SOURCE_BYTES"]
