"""Parameter addressing: one number of a vehicle's *text* named by a path, and variants written
from a base vehicle by setting such numbers.

A path names an element of the URDF, of the mavpin extension (``<mavpin:...>`` elements in the
URDF) or of the sidecar TOML, and one of its attributes, optionally one component ``[i]`` of a
vector attribute:

==========================================  =============================================================
``link.NAME.inertial.mass``                 ``<link name="NAME"><inertial><mass value=...>`` (a last
                                            segment that is a child element reads its ``value``)
``link.NAME.inertial.inertia.ixx``          an attribute of a nested element
``link.NAME.inertial.origin.xyz[2]``        one component of a vector attribute
``joint.NAME.origin.xyz[0]``, ``.rpy[1]``   a joint's placement (a missing ``<origin>`` is created, ``0 0 0``)
``joint.NAME.limit.upper``, ``.axis.xyz``    any other attribute of a joint's children
``rotor.NAME.k_thrust``                     an attribute of the rotor ``NAME`` (XML element or
                                            ``[[rotor]]`` table of a sidecar)
``rotor.NAME.xyz[0]``, ``rotor.NAME.rpy``   a rotor's position: its ``xyz``/``rpy`` (a ``link=`` rotor) or
                                            the ``<origin>`` of its joint (a ``joint=`` rotor)
``motor.ROTOR_OR_JOINT.resistance``         the motor of a rotor (by rotor name) or of a joint
``servo.JOINT.time_constant``               the servo of a joint
``wing.NAME.area``, ``wing.NAME.analytic.CL0``  a wing and its coefficient model
``body_drag.LINK.linear[2]``                body drag of a link
``vehicle.air_density``                     the ``<mavpin:vehicle>`` element (``[vehicle]`` table)
==========================================  =============================================================

A variant is the base's text with the numbers set, written to a file and loaded through the
normal loader (:func:`mavpin.load_vehicle`): whatever makes it invalid is found by the real
validation. Only the *existence* of what a path names is checked here (on the base vehicle, when
the spec is read), with a message that lists what exists.
"""
from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from pathlib import Path

SEGMENT = r"[A-Za-z_][A-Za-z0-9_\-]*"
PATH_RE = re.compile(rf"^(?P<kind>{SEGMENT})((\.[^.\[\]\s]+)+)(\[(?P<index>\d{{1,3}})\])?$")
URDF_KINDS = ("link", "joint")
EXTENSION_KEYS = {"rotor": ("name",), "wing": ("name",), "servo": ("joint",), "body_drag": ("link",),
                  "motor": ("rotor", "joint"), "vehicle": ()}
KINDS = URDF_KINDS + tuple(EXTENSION_KEYS)
MAVPIN_NS = "https://mavpin.readthedocs.io/urdf/1"
EXAMPLES = "e.g. link.base_link.inertial.mass, joint.rotor1_joint.origin.xyz[0], rotor.rotor1.k_thrust"


class AddressError(ValueError):
    """A path that is malformed or names nothing in the base vehicle (one line, says what exists)."""


@dataclass(frozen=True)
class Address:
    """A parsed path: ``kind`` (``link``, ``joint``, ``rotor``, ...), the element's ``name`` (empty
    for ``vehicle``), the ``attributes`` path below it (child elements, then the attribute) and the
    vector ``index`` (or ``None``)."""

    text: str
    kind: str
    name: str
    attributes: tuple
    index: int | None


def parse_path(text: str) -> Address:
    """Parse ``text``; raises :class:`AddressError` naming the rule it breaks."""
    if not isinstance(text, str) or not PATH_RE.match(text):
        raise AddressError(f"a path is KIND.NAME.ATTRIBUTE[.ATTRIBUTE...][INDEX] with KIND one of "
                           f"{', '.join(KINDS)} ({EXAMPLES})")
    m = PATH_RE.match(text)
    kind = m.group("kind")
    segs = tuple(s for s in text[:m.start(4) if m.group(4) else len(text)].split(".")[1:])
    if kind not in KINDS:
        raise AddressError(f"unknown kind {kind!r}; a path starts with one of {', '.join(KINDS)} ({EXAMPLES})")
    index = int(m.group("index")) if m.group("index") else None
    if kind == "vehicle":
        return Address(text, kind, "", segs, index)
    if len(segs) < 2:
        raise AddressError(f"a {kind} path names the {kind} and an attribute, e.g. {kind}.NAME.ATTRIBUTE")
    return Address(text, kind, segs[0], segs[1:], index)


def _number(x: float) -> str:
    """A number as the vehicle format's grammar reads it (``repr`` of a finite float)."""
    return repr(float(x))


@dataclass
class BaseVehicle:
    """The text of a vehicle to vary: its URDF (parsed securely) and its sidecar (a dict), if any.

    ``urdf_file`` and ``sidecar_file`` are where they came from; ``name`` the vehicle's name.
    """

    name: str
    urdf_file: Path
    urdf_root: object  # lxml element of <robot>
    sidecar_file: Path | None = None
    sidecar: dict | None = None

    @classmethod
    def load(cls, name_or_path) -> "BaseVehicle":
        """Read the base vehicle's files (the vehicle is loaded and validated first: a base that
        does not load raises the loader's error)."""
        import mavpin
        from mavpin.description.limits import MAX_SIDECAR_BYTES, MAX_URDF_BYTES, read_bounded
        from mavpin.description.xml_extension import decode_xml, parse_xml

        try:
            import tomllib
        except ModuleNotFoundError:  # Python < 3.11
            import tomli as tomllib  # type: ignore[no-redef]

        v = mavpin.load_vehicle(name_or_path)
        root = parse_xml(decode_xml(read_bounded(v.urdf_path, MAX_URDF_BYTES, "URDF file"), v.urdf_path),
                         v.urdf_path)
        sidecar_file = sidecar = None
        if Path(v.source).suffix == ".toml":
            sidecar_file = Path(v.source)
            sidecar = tomllib.loads(read_bounded(sidecar_file, MAX_SIDECAR_BYTES, "sidecar").decode("utf-8"))
        return cls(v.name, Path(v.urdf_path), root, sidecar_file, sidecar)

    # --- resolving a path -------------------------------------------------------------------
    def check(self, address: Address) -> None:
        """Raise :class:`AddressError` unless ``address`` names a number of this vehicle."""
        self.variant([(address, 0.0)], dry=True)

    def variant(self, assignments, dry: bool = False) -> tuple[str, str | None]:
        """``(urdf_text, sidecar_text or None)`` of this vehicle with each ``(address, value)``
        of ``assignments`` set. With a sidecar the URDF text is the base URDF's (with any
        ``link``/``joint`` values set) and the sidecar's ``urdf`` key is left for the caller to
        point at it (:meth:`write`)."""
        root = copy.deepcopy(self.urdf_root)
        side = copy.deepcopy(self.sidecar) if self.sidecar is not None else None
        for address, value in assignments:
            holder, key = self._target(root, side, address)
            _set(holder, key, address, value)
        if dry:
            return "", None
        from lxml import etree

        urdf = '<?xml version="1.0"?>\n' + etree.tostring(root, encoding="unicode") + "\n"
        return urdf, (toml_text(side) if side is not None else None)

    def write(self, folder: Path, stem: str, assignments) -> Path:
        """Write the variant into ``folder`` as ``STEM.urdf`` (and ``STEM.toml`` naming it, for a
        sidecar vehicle); returns the file to load."""
        urdf, side = self.variant(assignments)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{stem}.urdf").write_text(urdf, encoding="utf-8")
        if side is None:
            return folder / f"{stem}.urdf"
        (folder / f"{stem}.toml").write_text(side.replace("@URDF@", f"{stem}.urdf"), encoding="utf-8")
        return folder / f"{stem}.toml"

    def texts(self, stem: str, assignments) -> dict:
        """``{file name: text}`` of the variant (as :meth:`write` would write them)."""
        urdf, side = self.variant(assignments)
        out = {f"{stem}.urdf": urdf}
        if side is not None:
            out[f"{stem}.toml"] = side.replace("@URDF@", f"{stem}.urdf")
        return out

    def _target(self, root, side, a: Address):
        where = self.sidecar_file.name if self.sidecar_file is not None else self.urdf_file.name
        if a.kind in URDF_KINDS:
            el = _urdf_element(root, a.kind, a.name, self.urdf_file.name)
            return _descend_xml(el, a.attributes, a, self.urdf_file.name)
        if a.kind == "rotor" and a.attributes[0] in ("xyz", "rpy") and len(a.attributes) == 1:
            joint = self._rotor_joint(root, side, a.name)
            if joint is not None:  # a rotor body: its position is its joint's origin
                el = _urdf_element(root, "joint", joint, self.urdf_file.name)
                return _descend_xml(el, ("origin", a.attributes[0]), a, self.urdf_file.name)
        if side is not None:
            if a.kind == "vehicle":
                table = side.setdefault("vehicle", {})
            else:
                table = _sidecar_table(side, a.kind, a.name, where)
            return _descend_toml(table, a.attributes, a, where)
        if a.kind == "vehicle":
            found = [e for e in root if e.tag == f"{{{MAVPIN_NS}}}vehicle"]
            if not found:
                from lxml import etree

                found = [etree.SubElement(root, f"{{{MAVPIN_NS}}}vehicle")]
            return _descend_xml(found[0], a.attributes, a, where, create=True)
        el = _extension_element(root, a.kind, a.name, where)
        return _descend_xml(el, a.attributes, a, where, create=True)

    def _rotor_joint(self, root, side, name):
        if side is not None:
            for t in side.get("rotor", []):
                if t.get("name") == name:
                    return t.get("joint")
            return None
        for e in root:
            if e.tag == f"{{{MAVPIN_NS}}}rotor" and e.get("name") == name:
                return e.get("joint")
        return None


def _names(items, limit: int = 12) -> str:
    items = list(items)
    text = ", ".join(repr(s) for s in items[:limit])
    return (text + f" (+{len(items) - limit} more)" if len(items) > limit else text) or "none"


def _urdf_element(root, kind, name, where):
    for e in root:
        if e.tag == kind and e.get("name") == name:
            return e
    raise AddressError(f"{where} has no <{kind} name={name!r}>; its {kind}s: "
                       f"{_names(e.get('name') for e in root if e.tag == kind)}")


def _extension_element(root, kind, name, where):
    tag = f"{{{MAVPIN_NS}}}{kind}"
    keys = EXTENSION_KEYS[kind]
    els = [e for e in root if e.tag == tag]
    for e in els:
        if any(e.get(k) == name for k in keys):
            return e
    have = [e.get(k) for e in els for k in keys if e.get(k) is not None]
    raise AddressError(f"{where} has no <mavpin:{kind}> with {' or '.join(keys)}={name!r}; its {kind}s: {_names(have)}")


def _sidecar_table(side, kind, name, where):
    keys = EXTENSION_KEYS[kind]
    tables = side.get(kind, [])
    for t in tables if isinstance(tables, list) else []:
        if any(t.get(k) == name for k in keys):
            return t
    have = [t.get(k) for t in (tables if isinstance(tables, list) else []) for k in keys if t.get(k) is not None]
    raise AddressError(f"{where} has no [[{kind}]] with {' or '.join(keys)} = {name!r}; its {kind}s: {_names(have)}")


def _descend_xml(el, attrs, a: Address, where, create: bool = False):
    from lxml import etree

    path = list(attrs)
    for seg in path[:-1]:
        child = _child(el, seg)
        if child is None and seg == "origin":
            child = etree.SubElement(el, "origin", xyz="0 0 0", rpy="0 0 0")
        if child is None:
            raise AddressError(f"{a.text}: <{_tag(el)}> in {where} has no child <{seg}>; its children: "
                               f"{_names(_tag(c) for c in el)}")
        el = child
    last = path[-1]
    if last in el.attrib:
        return el, last
    child = _child(el, last)
    if child is not None and "value" in child.attrib:
        return child, "value"
    if _tag(el) == "origin" and last in ("xyz", "rpy"):
        el.set(last, "0 0 0")
        return el, last
    if create and a.index is None and not len(path) > 1:
        return el, last  # an optional attribute of a mavpin element; the loader checks its name
    raise AddressError(f"{a.text}: <{_tag(el)}> in {where} has no attribute {last!r}; its attributes: "
                       f"{_names(el.attrib)}{'; children: ' + _names(_tag(c) for c in el) if len(el) else ''}")


def _descend_toml(table, attrs, a: Address, where):
    path = list(attrs)
    for seg in path[:-1]:
        child = table.get(seg)
        if not isinstance(child, dict):
            raise AddressError(f"{a.text}: the table in {where} has no table {seg!r}; its keys: {_names(table)}")
        table = child
    last = path[-1]
    if last not in table and (a.index is not None or len(path) > 1):
        raise AddressError(f"{a.text}: the table in {where} has no key {last!r}; its keys: {_names(table)}")
    return table, last


def _tag(el) -> str:
    from lxml import etree

    q = etree.QName(el)
    return f"mavpin:{q.localname}" if q.namespace == MAVPIN_NS else q.localname


def _child(el, name):
    for c in el:
        if _tag(c) in (name, f"mavpin:{name}"):
            return c
    return None


def _set(holder, key, a: Address, value: float) -> None:
    """Set ``holder[key]`` (an lxml element's attribute, or a TOML table's key) to ``value``, or
    its component ``a.index``."""
    is_xml = hasattr(holder, "attrib")
    old = holder.get(key) if is_xml else holder.get(key)
    if a.index is None:
        if is_xml:
            holder.set(key, _number(value))
        else:
            holder[key] = float(value)
        return
    parts = old.split() if isinstance(old, str) else list(old) if isinstance(old, list) else None
    if parts is None or a.index >= len(parts):
        n = len(parts) if parts else 1
        raise AddressError(f"{a.text}: index [{a.index}] is out of range; {'.'.join(a.attributes)} has "
                           f"{n} component{'s' if n != 1 else ''} (indices 0-{n - 1})")
    parts[a.index] = _number(value) if (is_xml or isinstance(old, str)) else float(value)
    if is_xml:
        holder.set(key, " ".join(parts))
    else:
        holder[key] = " ".join(parts) if isinstance(old, str) else parts


# --- a small TOML writer for sidecars -------------------------------------------------------------
def _toml_value(v) -> str:
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if isinstance(v, int) else repr(float(v))
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _toml_key(k: str) -> str:
    import json

    return k if re.fullmatch(r"[A-Za-z0-9_\-]+", k) else json.dumps(k)


def toml_text(doc: dict) -> str:
    """A sidecar dict as TOML text; its ``urdf`` key becomes the placeholder ``@URDF@`` that
    :meth:`BaseVehicle.write` replaces with the variant's URDF file name."""
    lines = ['urdf = "@URDF@"']
    for k, v in doc.items():
        if k != "urdf" and not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict)):
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += ["", f"[{_toml_key(k)}]"] + [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in v.items()]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for t in v:
                lines += ["", f"[[{_toml_key(k)}]]"] + [f"{_toml_key(a)} = {_toml_value(b)}" for a, b in t.items()]
    return "\n".join(lines) + "\n"
