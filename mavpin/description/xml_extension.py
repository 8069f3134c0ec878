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

import codecs
import re
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

from .errors import VehicleFormatError

MAVPIN_NS = "https://mavpin.readthedocs.io/urdf/1"
"""The namespace URI of the mavpin extension elements (``docs/vehicle-format.md``)."""

TOP_LEVEL_TAGS = ("vehicle", "rotor", "motor", "servo", "wing", "body_drag")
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
    kinds : TOML only: key → ``"string"``, ``"number"`` or ``"array"`` (the TOML type as written,
        so that ``speed_max = "1000"`` is refused rather than read as a number).
    """

    tag: str
    attrs: dict
    children: tuple = ()
    file: Path | None = None
    line: int | None = None
    syntax: str = "xml"
    label: str = ""
    kinds: dict = field(default_factory=dict)

    def error(self, reason: str, value=None) -> VehicleFormatError:
        """A :class:`VehicleFormatError` located at this element."""
        return VehicleFormatError(self.file, self.label, value, reason, self.line)

    def describe(self, key: str) -> str:
        """``attribute k="v"`` (XML) or ``key k = v`` (TOML) for messages."""
        v = self.attrs.get(key)
        if self.syntax == "toml":
            return f'key {key} = "{v}"' if self.kinds.get(key) == "string" else f"key {key} = {v}"
        return f'attribute {key}="{v}"'


def xml_label(tag: str, attrs: dict) -> str:
    """``<mavpin:rotor name="rotor3">``: tag plus its identifying attribute, if any."""
    for key in ("name", "rotor", "joint", "link", "file"):
        if key in attrs:
            return f'<mavpin:{tag} {key}="{attrs[key]}">'
    return f"<mavpin:{tag}>"


# --- parsing ------------------------------------------------------------------------------
_BOMS = ((codecs.BOM_UTF32_LE, "utf-32-le"), (codecs.BOM_UTF32_BE, "utf-32-be"),
         (codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"), (codecs.BOM_UTF16_BE, "utf-16-be"))
_DECLARATION = re.compile(r"<\?xml\s[^<>]*?\?>")
_ENCODING = re.compile(r"""\s+encoding\s*=\s*(["'])([^"']*)\1""")
_HIDDEN = re.compile(r"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>", re.S)
ENCODING_RULE = ("a vehicle file is UTF-8 unless it starts with a byte-order mark or declares its "
                 'encoding (<?xml version="1.0" encoding="ISO-8859-1"?>)')


def _family(name: str) -> str:
    """``utf-16`` for ``UTF-16``, ``utf_16_le``, ``utf-16-be`` ...; Python's name otherwise."""
    return codecs.lookup(name).name.removesuffix("-le").removesuffix("-be")


def decode_xml(data: bytes, file: Path | None) -> str:
    """The text of an XML file, decoded as XML says (byte-order mark, else the ``encoding`` of
    the XML declaration, else UTF-8), with the declaration's ``encoding`` removed (the text is
    handed on as UTF-8). Raises :class:`VehicleFormatError` naming the encoding found."""
    bom = next((enc for mark, enc in _BOMS if data.startswith(mark)), None)
    if bom is not None:
        data = data[len(next(m for m, e in _BOMS if e == bom)):]
    guess = bom or ("utf-16-le" if data[:4] == b"<\0?\0" else "utf-16-be" if data[:4] == b"\0<\0?"
                    else None)
    head = data[:400].decode(guess or "latin-1", errors="replace")
    m = _DECLARATION.match(head)
    enc = _ENCODING.search(m.group()) if m else None
    declared = enc.group(2) if enc else None
    if declared is not None:
        try:  # LookupError for unknown names and for non-text codecs (rot13)
            b"<<<<".decode(declared)
        except UnicodeError:  # a known text encoding in which these bytes are not valid
            pass
        except LookupError:
            raise VehicleFormatError(file, "<?xml?>", declared,
                                     f'the XML declaration names the unknown encoding "{declared}"; '
                                     + ENCODING_RULE, 1) from None
        if guess is not None and _family(declared) != _family(guess):
            raise VehicleFormatError(file, "<?xml?>", declared,
                                     f'the file starts as {guess.upper()} (byte-order mark or first '
                                     f'bytes) but its XML declaration says encoding="{declared}"; make '
                                     "them agree (" + ENCODING_RULE + ")", 1)
        if guess is None and _family(declared) in ("utf-16", "utf-32"):
            raise VehicleFormatError(file, "<?xml?>", declared,
                                     f'the XML declaration says encoding="{declared}" but the file is '
                                     "written in a one-byte encoding (its first bytes are ASCII); save it "
                                     f"as {declared} or correct the declaration ({ENCODING_RULE})", 1)
    encoding = guess or declared or "utf-8"
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as e:
        how = ("as declared in the XML declaration" if declared and not guess else
               "as its byte-order mark says" if bom else "(no encoding declared)")
        line = data[:e.start].decode(encoding, errors="replace").count("\n") + 1
        raise VehicleFormatError(file, None, None,
                                 f"the file is not valid {encoding.upper()} text {how}: byte "
                                 f"0x{e.object[e.start]:02x} at offset {e.start} cannot be decoded; "
                                 + ENCODING_RULE, line) from None
    return _without_encoding(text)


def _without_encoding(text: str) -> str:
    m = _DECLARATION.match(text)
    return text if m is None else _ENCODING.sub("", m.group(), count=1) + text[m.end():]


def _line_of(text: str, pattern: str) -> int | None:
    m = re.search(pattern, text)
    return None if m is None else text.count("\n", 0, m.start()) + 1


def _secure_parser() -> etree.XMLParser:
    """lxml parser that loads no DTD, resolves no entity, uses no network, refuses huge trees."""
    return etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False,
                           load_dtd=False, dtd_validation=False, remove_comments=True)


def parse_xml(text: str | bytes, file: Path | None) -> etree._Element:
    """Parse ``text`` securely and return the ``<robot>`` root element.

    ``bytes`` are decoded with :func:`decode_xml` first. Raises :class:`VehicleFormatError` for
    malformed XML, for any ``<!DOCTYPE>``/``<!ENTITY>`` and when the root element is not ``<robot>``.
    """
    text = decode_xml(text, file) if isinstance(text, bytes) else _without_encoding(text)
    # Reject DTDs before parsing at all: nothing downstream may see an entity declaration.
    # Comments, CDATA sections and processing instructions are blanked first (keeping their
    # line breaks): "<!ENTITY" written inside a comment declares nothing. Anywhere else, a
    # "<!" is markup (a literal "<" is not allowed in attribute values or text).
    markup = _HIDDEN.sub(lambda m: "\n" * m.group().count("\n"), text)
    for pat, what in ((r"<!ENTITY", "<!ENTITY>"), (r"<!DOCTYPE", "<!DOCTYPE>")):
        line = _line_of(markup, pat)
        if line is not None:
            raise VehicleFormatError(
                file, what, None,
                f"{what} declarations are not allowed in vehicle files (entity expansion and "
                "external entities are a security risk); remove the DOCTYPE/ENTITY declarations",
                line)
    parser = _secure_parser()
    try:
        root = etree.fromstring(text, parser)
    except etree.XMLSyntaxError as e:
        line = e.lineno if e.lineno else None
        hint = "the file must be well-formed XML with a <robot> root element"
        msg = str(e.msg)
        if "prefix mavpin" in msg:
            hint = f'declare the namespace on <robot>: xmlns:mavpin="{MAVPIN_NS}"'
        if "Excessive depth" in msg:
            msg, hint = "elements nest 256 or more levels deep", "a URDF nests a few levels; at most 255 are read"
        raise VehicleFormatError(file, None, None, f"malformed XML: {msg}; {hint}", line) from None
    except ValueError as e:  # e.g. a str with an encoding declaration that decode_xml did not see
        raise VehicleFormatError(file, None, None, f"cannot parse the file: {e}; {ENCODING_RULE}") from None
    if root.getroottree().docinfo.internalDTD is not None or root.getroottree().docinfo.doctype:
        raise VehicleFormatError(file, "<!DOCTYPE>", None,  # defence in depth
                                 "DTDs are not allowed in vehicle files", None)
    if root.tag != "robot":
        raise VehicleFormatError(file, f"<{root.tag}>", root.tag,
                                 "the root element must be <robot> (a URDF file)", root.sourceline)
    return root


def _local(el) -> tuple[str | None, str]:
    q = etree.QName(el)
    return q.namespace, q.localname


def _check_prefix(el, file: Path | None) -> None:
    """A near miss of the mavpin namespace is a typo, not a foreign namespace: an element written
    ``mavpin:x`` but bound to another URI, an element under a URI that mentions mavpin but is not
    :data:`MAVPIN_NS` (``http:``, a trailing slash, another case), and a mavpin element name
    (``<rotor>``) written without a namespace directly under ``<robot>``. Ignoring any of them
    would silently drop rotors."""
    ns, local = _local(el)
    if ns == MAVPIN_NS:
        return
    declare = f'xmlns:mavpin="{MAVPIN_NS}" on <robot>'
    written = xml_label(local, dict(el.attrib)).replace("<mavpin:", f"<{el.prefix}:" if el.prefix else "<", 1)
    if el.prefix == "mavpin":
        raise VehicleFormatError(
            file, written, ns,
            f'prefix mavpin is bound to "{ns}"; it must be bound to "{MAVPIN_NS}" ({declare})',
            el.sourceline)
    if ns is not None and "mavpin" in ns.lower():
        raise VehicleFormatError(
            file, written, ns,
            f'<{el.prefix + ":" if el.prefix else ""}{local}> is in the namespace "{ns}", a near miss '
            f'of the mavpin namespace; mavpin elements must be in "{MAVPIN_NS}" exactly ({declare})',
            el.sourceline)
    parent = el.getparent()
    if ns is None and local in TOP_LEVEL_TAGS and parent is not None and parent.getparent() is None:
        raise VehicleFormatError(
            file, written, local,
            f"<{local}> has no namespace, so it is not a mavpin element and would be ignored; "
            f"write <mavpin:{local} ...> with {declare}", el.sourceline)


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
