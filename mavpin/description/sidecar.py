"""Sidecar TOML files: the mavpin extension for a URDF that cannot be edited.

A sidecar names its URDF (``urdf = "erd:iris_description/robots/iris.urdf"`` or a path
relative to the TOML file) and holds the same content as the namespaced XML elements, as
``[vehicle]``, ``[[rotor]]``, ``[[motor]]``, ``[[servo]]``, ``[[wing]]`` (with ``analytic = {...}`` or
``table = {...}``) and ``[[body_drag]]`` tables (``docs/vehicle-format.md``). Values are
converted to the attribute strings of the XML form, so one validator serves both.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

from .errors import VehicleFormatError
from .limits import MAX_SIDECAR_BYTES, MAX_TOML_DEPTH, read_bounded
from .registry import resolve_reference
from .xml_extension import RawElement

TOP_KEYS = ("urdf", "name", "vehicle", "rotor", "motor", "servo", "wing", "body_drag")
ARRAY_TABLES = ("rotor", "motor", "servo", "wing", "body_drag")


@dataclass(frozen=True)
class Sidecar:
    """A parsed sidecar: the URDF it extends, the vehicle name, the extension elements."""

    file: Path
    urdf: Path | None
    name: str
    elements: list


def _kind(value) -> str:
    return "string" if isinstance(value, str) else "array" if isinstance(value, list) else "number"


def _value_text(file: Path, label: str, key: str, value) -> str:
    if isinstance(value, bool):
        raise VehicleFormatError(file, label, value, f"key {key} = {str(value).lower()} must be a "
                                 "number, a string or an array of numbers, not a boolean")
    if isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                       for v in value):
        return " ".join(str(v) for v in value)
    raise VehicleFormatError(file, label, value,
                             f"key {key} must be a number, a string or an array of numbers")


def _label(section: str, index: int | None, table: dict) -> str:
    where = f"[[{section}]] #{index + 1}" if index is not None else f"[{section}]"
    for key in ("name", "rotor", "joint", "link", "file"):
        if isinstance(table.get(key), str):
            return f'{where} {key}="{table[key]}"'
    return where


def _header_lines(text: str) -> dict:
    """``section → [line of each [[section]] / [section] header]`` (1-based), for messages."""
    lines: dict[str, list[int]] = {}
    for no, line in enumerate(text.splitlines(), start=1):
        m = re.match(r"\s*\[\[?\s*([A-Za-z_]+)\s*\]\]?\s*(#.*)?$", line)
        if m:
            lines.setdefault(m.group(1), []).append(no)
    return lines


def _element(file: Path, tag: str, table, label: str, line: int | None = None) -> RawElement:
    if not isinstance(table, dict):
        raise VehicleFormatError(file, label, table, f"[{tag}] must be a table of keys")
    attrs, children, kinds = {}, [], {}
    for key, value in table.items():
        if tag == "wing" and key in ("analytic", "table"):
            children.append(_element(file, key, value, f"{label} {key}", line))
        else:
            attrs[key] = _value_text(file, label, key, value)
            kinds[key] = _kind(value)
    return RawElement(tag, attrs, tuple(children), file, line, "toml", label, kinds)


def _check_depth(path: Path, doc: dict) -> None:
    """Tables and arrays nest at most :data:`MAX_TOML_DEPTH` deep (walked without recursion)."""
    stack = [(doc, 1)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_TOML_DEPTH:
            raise VehicleFormatError(path, None, None,
                                     f"tables and arrays are nested more than {MAX_TOML_DEPTH} levels "
                                     "deep; a sidecar needs at most 4 ([[wing]] → table → key)")
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
        stack.extend((v, depth + 1) for v in children if isinstance(v, (dict, list)))


def read_sidecar(path: Path) -> Sidecar:
    """Parse a sidecar TOML file (the ``urdf`` key is resolved, not loaded)."""
    data = read_bounded(path, MAX_SIDECAR_BYTES, "sidecar file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise VehicleFormatError(path, None, None,
                                 f"the file is not UTF-8 text (byte 0x{e.object[e.start]:02x} at offset "
                                 f"{e.start}); TOML files are UTF-8", data[:e.start].count(b"\n") + 1) from None
    try:
        doc = tomllib.loads(text)
    except RecursionError:
        raise VehicleFormatError(path, None, None,
                                 "tables or arrays are nested too deeply to read; a sidecar needs at "
                                 "most 4 levels ([[wing]] → table → key)") from None
    except ValueError as e:  # TOMLDecodeError (its message gives line and column), or an integer too long
        raise VehicleFormatError(path, None, None, f"malformed TOML: {e}") from None
    _check_depth(path, doc)
    headers = _header_lines(text)
    for key in doc:
        if key not in TOP_KEYS:
            raise VehicleFormatError(path, f"key {key}", doc[key],
                                     f"unknown top-level key {key}; allowed: {', '.join(TOP_KEYS)}")
    urdf = None
    if "urdf" in doc:
        if not isinstance(doc["urdf"], str):
            raise VehicleFormatError(path, "key urdf", doc["urdf"],
                                     'urdf must be a string: "erd:<path>" or a path relative to this file')
        urdf = resolve_reference(doc["urdf"], path.parent, path, "key urdf")
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise VehicleFormatError(path, "key name", name, "name must be a non-empty string")
    elements = []
    if "vehicle" in doc:
        elements.append(_element(path, "vehicle", doc["vehicle"], "[vehicle]",
                                 (headers.get("vehicle") or [None])[0]))
    for section in ARRAY_TABLES:
        tables = doc.get(section, [])
        if not isinstance(tables, list):
            raise VehicleFormatError(path, f"[{section}]", None,
                                     f"{section} must be an array of tables: write [[{section}]]")
        lines = headers.get(section, [])
        for i, t in enumerate(tables):
            line = lines[i] if len(lines) == len(tables) else None
            elements.append(_element(path, section, t, _label(section, i, t if isinstance(t, dict) else {}),
                                     line))
    return Sidecar(path, urdf, name, elements)


__all__ = ["Sidecar", "read_sidecar"]
