"""Safe XML parsing of a vehicle URDF and extraction of the mavpin-namespaced elements.

Security: vehicle files may come from anywhere, so the parser never loads a DTD, never
resolves entities, never touches the network and refuses huge trees; on top of that any
``<!DOCTYPE>`` (the only place where entities can be declared) is rejected outright, so
neither a "billion laughs" expansion nor an external entity (``SYSTEM "file:///..."``)
can reach any later parser (Pinocchio, yourdfpy) either.

The mavpin elements are returned as :class:`RawElement` values (tag, string attributes,
children, location), the same representation the sidecar TOML reader produces, so that one
validator (:mod:`mavpin.description.extension`) serves both.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from .errors import VehicleFormatError

MAVPIN_NS = "https://mavpin.readthedocs.io/urdf/1"
"""The namespace URI of the mavpin extension elements (``docs/vehicle-format.md``)."""

TOP_LEVEL_TAGS = ("vehicle", "rotor", "motor", "wing", "body_drag")
WING_CHILD_TAGS = ("analytic", "table")


@dataclass(frozen=True)
class RawElement:
    """One extension element, not yet validated.

    tag : local name (``rotor``, ``wing``, ``analytic`` ...).
    attrs : attribute name → value as written (strings; TOML values converted to strings).
    children : nested elements (only ``<mavpin:wing>`` has any).
    file, line : where it was written (``line`` is ``None`` for TOML).
    syntax : ``"xml"`` or ``"toml"``, for the wording of messages.
    label : how the element is named in messages, e.g. ``<mavpin:rotor name="rotor3">``.
    """

    tag: str
    attrs: dict
    children: tuple = ()
    file: Path | None = None
    line: int | None = None
    syntax: str = "xml"
    label: str = ""

    def error(self, reason: str, value=None) -> VehicleFormatError:
        """A :class:`VehicleFormatError` located at this element."""
        return VehicleFormatError(self.file, self.label, value, reason, self.line)

    def describe(self, key: str) -> str:
        """``attribute k="v"`` (XML) or ``key k = v`` (TOML) for messages."""
        v = self.attrs.get(key)
        if self.syntax == "toml":
            return f"key {key} = {v}"
        return f'attribute {key}="{v}"'


def xml_label(tag: str, attrs: dict) -> str:
    """``<mavpin:rotor name="rotor3">``: tag plus its identifying attribute, if any."""
    for key in ("name", "rotor", "joint", "link", "file"):
        if key in attrs:
            return f'<mavpin:{tag} {key}="{attrs[key]}">'
    return f"<mavpin:{tag}>"


# --- parsing ------------------------------------------------------------------------------
def _line_of(text: str, pattern: str) -> int | None:
    m = re.search(pattern, text)
    return None if m is None else text.count("\n", 0, m.start()) + 1


def _secure_parser() -> etree.XMLParser:
    """lxml parser that loads no DTD, resolves no entity, uses no network, refuses huge trees."""
    return etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False,
                           load_dtd=False, dtd_validation=False, remove_comments=True)


def parse_xml(text: str | bytes, file: Path | None) -> etree._Element:
    """Parse ``text`` securely and return the ``<robot>`` root element.

    Raises :class:`VehicleFormatError` for malformed XML, for any ``<!DOCTYPE>``/``<!ENTITY>``
    and when the root element is not ``<robot>``.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise VehicleFormatError(file, None, None, f"file is not UTF-8 text ({e})") from None
    # Reject DTDs before parsing at all: nothing downstream may see an entity declaration.
    for pat, what in ((r"<!ENTITY", "<!ENTITY>"), (r"<!DOCTYPE", "<!DOCTYPE>")):
        line = _line_of(text, pat)
        if line is not None:
            raise VehicleFormatError(
                file, what, None,
                f"{what} declarations are not allowed in vehicle files (entity expansion and "
                "external entities are a security risk); remove the DOCTYPE/ENTITY declarations",
                line)
    parser = _secure_parser()
    try:
        root = etree.fromstring(text.encode("utf-8"), parser)
    except etree.XMLSyntaxError as e:
        line = e.lineno if e.lineno else None
        hint = "the file must be well-formed XML with a <robot> root element"
        if "prefix mavpin" in str(e.msg):
            hint = f'declare the namespace on <robot>: xmlns:mavpin="{MAVPIN_NS}"'
        raise VehicleFormatError(file, None, None, f"malformed XML: {e.msg}; {hint}", line) from None
    if root.getroottree().docinfo.internalDTD is not None:  # defence in depth
        raise VehicleFormatError(file, "<!DOCTYPE>", None,
                                 "DTDs are not allowed in vehicle files", None)
    if root.tag != "robot":
        raise VehicleFormatError(file, f"<{root.tag}>", root.tag,
                                 "the root element must be <robot> (a URDF file)", root.sourceline)
    return root


def _local(el) -> tuple[str | None, str]:
    q = etree.QName(el)
    return q.namespace, q.localname


def _check_prefix(el, file: Path | None) -> None:
    """An element written ``mavpin:x`` but bound to another URI is a typo, not a foreign namespace."""
    ns, local = _local(el)
    if el.prefix == "mavpin" and ns != MAVPIN_NS:
        raise VehicleFormatError(
            file, f"<mavpin:{local}>", ns,
            f'prefix mavpin is bound to "{ns}"; it must be bound to "{MAVPIN_NS}" '
            f'(xmlns:mavpin="{MAVPIN_NS}" on <robot>)', el.sourceline)


def _raw(el, file: Path | None, allowed: tuple[str, ...], where: str) -> RawElement:
    ns, local = _local(el)
    attrs = {}
    for k, v in el.attrib.items():
        kq = etree.QName(k)
        attrs[k if kq.namespace is None else f"mavpin:{kq.localname}" if kq.namespace == MAVPIN_NS
              else k] = v
    label = xml_label(local, attrs)
    if local not in allowed:
        raise VehicleFormatError(file, label, local,
                                 f"unknown mavpin element {where}; allowed here: "
                                 + ", ".join(f"<mavpin:{t}>" for t in allowed), el.sourceline)
    children = []
    for child in el:
        if not isinstance(child.tag, str):
            continue
        _check_prefix(child, file)
        cns, clocal = _local(child)
        if local != "wing":
            raise VehicleFormatError(file, label, clocal,
                                     f"<mavpin:{local}> takes no child elements; remove <{child.tag}>",
                                     child.sourceline)
        if cns != MAVPIN_NS:
            raise VehicleFormatError(file, label, clocal,
                                     "a wing's children must be <mavpin:analytic> or <mavpin:table>",
                                     child.sourceline)
        children.append(_raw(child, file, WING_CHILD_TAGS, "inside <mavpin:wing>"))
    if (el.text or "").strip():
        raise VehicleFormatError(file, label, el.text.strip(),
                                 "mavpin elements carry attributes only, no text", el.sourceline)
    return RawElement(local, attrs, tuple(children), file, el.sourceline, "xml", label)


def extract_extension(root, file: Path | None) -> list[RawElement]:
    """The mavpin elements under ``<robot>`` (document order), as :class:`RawElement`.

    mavpin elements must be direct children of ``<robot>`` (wing coefficient models inside
    their wing); a mavpin element anywhere else is an error, as is an unknown mavpin tag.
    """
    out = []
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue
        _check_prefix(el, file)
        ns, local = _local(el)
        if ns != MAVPIN_NS:
            for key in el.attrib:
                if etree.QName(key).namespace == MAVPIN_NS:
                    raise VehicleFormatError(
                        file, f"<{local}>", el.attrib[key],
                        f"attribute mavpin:{etree.QName(key).localname} on a URDF element is not part "
                        "of the mavpin format; use the <mavpin:...> elements under <robot>",
                        el.sourceline)
    for el in root:
        if not isinstance(el.tag, str):
            continue
        ns, local = _local(el)
        if ns == MAVPIN_NS:
            out.append(_raw(el, file, TOP_LEVEL_TAGS, "under <robot>"))
    for el in root.iter():
        if not isinstance(el.tag, str) or el is root or el.getparent() is root:
            continue
        ns, local = _local(el)
        parent_ns, parent_local = _local(el.getparent())
        if ns == MAVPIN_NS and not (parent_ns == MAVPIN_NS and parent_local == "wing"):
            raise VehicleFormatError(
                file, f"<mavpin:{local}>", local,
                f"mavpin elements must be direct children of <robot>, not of <{parent_local}>",
                el.sourceline)
    return out


__all__ = ["MAVPIN_NS", "RawElement", "parse_xml", "extract_extension", "xml_label"]
