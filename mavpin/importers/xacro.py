"""A small xacro expander, enough for RotorS-style multirotor files (``multirotor_base.xacro``,
``firefly.xacro``) without ROS.

Supported: ``xacro:property`` (values and blocks), ``xacro:arg`` (defaults; ``$(arg NAME)``,
values given with ``args``), ``xacro:include`` (a file in the including file's folder or below;
``$(find PKG)/.../FILE`` is looked up by its path below the package, then by file name, in that
folder), ``xacro:macro`` with parameters, defaults (``p:=1``, ``p:=^|1``) and block parameters
(``*block``, ``**blocks``), ``xacro:insert_block``, ``xacro:if`` / ``xacro:unless``, and ``${...}``
expressions: numbers, properties, ``+ - * / // % **``, comparisons, ``and or not``, ``pi`` and
``sin cos tan asin acos atan atan2 sqrt radians degrees abs min max``.

Not supported (refused with a message naming the element): ``$(find)`` outside includes,
``$(env)``, ``$(optenv)``, ``$(eval)``, ``xacro:element``, ``xacro:attribute``, ``xacro:call``,
``xacro:load_yaml``, ``xacro:eval-comments``, Python beyond the operators above.
Bounds: 20 included files, macro nesting 50 deep, 100 000 expanded elements.
"""
from __future__ import annotations

import ast
import copy
import math
import operator
import re
from pathlib import Path

from lxml import etree

from ..description.errors import VehicleFormatError
from .report import parse_xml_any, shown

XACRO_NS = ("http://ros.org/wiki/xacro", "http://www.ros.org/wiki/xacro")
MAX_INCLUDES, MAX_DEPTH, MAX_ELEMENTS = 20, 50, 100_000
_FUNCS = {name: getattr(math, name) for name in ("sin", "cos", "tan", "asin", "acos", "atan", "atan2",
                                                  "sqrt", "radians", "degrees")}
_FUNCS.update(abs=abs, min=min, max=max)
_BIN = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}
_CMP = {ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt, ast.LtE: operator.le,
        ast.Gt: operator.gt, ast.GtE: operator.ge}


def _is_xacro(el, name=None) -> bool:
    if not isinstance(el.tag, str):
        return False
    q = etree.QName(el)
    return q.namespace in XACRO_NS and (name is None or q.localname == name)


class _Expander:
    def __init__(self, path: Path, args: dict):
        self.path, self.args = path, dict(args)
        self.folder = path.parent.resolve()
        self.props: dict = {"pi": math.pi, "True": True, "False": False}
        self.blocks: dict = {}
        self.macros: dict = {}
        self.count = 0
        self.includes = 0
        self.notes: list[str] = []

    def err(self, el, value, reason):
        return VehicleFormatError(self.path, None if el is None else f"<xacro:{etree.QName(el).localname}>"
                                  if _is_xacro(el) else f"<{el.tag}>", value, reason,
                                  None if el is None else el.sourceline)

    # --- values ---------------------------------------------------------------------------
    def _eval(self, node, scope, el, text):
        if isinstance(node, ast.Expression):
            return self._eval(node.body, scope, el, text)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str, bool)):
            return node.value
        if isinstance(node, ast.Name):
            if node.id in scope:
                return _value(scope[node.id])
            if node.id in self.props:
                return _value(self.props[node.id])
            raise self.err(el, node.id, f"${{{shown(text)}}}: unknown property {node.id!r}; define it with "
                                        f'<xacro:property name="{node.id}" value="..."/>')
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd, ast.Not)):
            v = self._eval(node.operand, scope, el, text)
            return -v if isinstance(node.op, ast.USub) else +v if isinstance(node.op, ast.UAdd) else not v
        if isinstance(node, ast.BinOp) and type(node.op) in _BIN:
            a, b = self._eval(node.left, scope, el, text), self._eval(node.right, scope, el, text)
            if (isinstance(a, str) or isinstance(b, str)) and not (
                    isinstance(node.op, ast.Add) and isinstance(a, str) and isinstance(b, str)):
                raise self.err(el, text, f"${{{shown(text)}}}: only + joins strings; other operators take "
                                         "numbers")
            if isinstance(node.op, ast.Pow) and (not isinstance(b, (int, float)) or abs(b) > 64):
                raise self.err(el, text, f"${{{shown(text)}}}: exponents above 64 are not evaluated")
            try:
                return _BIN[type(node.op)](float(a) if isinstance(a, int) and isinstance(node.op, ast.Pow) else a, b)
            except (TypeError, ZeroDivisionError, OverflowError, ValueError) as e:
                raise self.err(el, text, f"${{{shown(text)}}} cannot be evaluated: {e}") from None
        if isinstance(node, ast.BoolOp):
            vals = [self._eval(v, scope, el, text) for v in node.values]
            return all(vals) if isinstance(node.op, ast.And) else any(vals)
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMP:
            return _CMP[type(node.ops[0])](self._eval(node.left, scope, el, text),
                                            self._eval(node.comparators[0], scope, el, text))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS \
                and not node.keywords:
            try:
                return _FUNCS[node.func.id](*[self._eval(a, scope, el, text) for a in node.args])
            except (TypeError, ValueError) as e:
                raise self.err(el, text, f"${{{shown(text)}}} cannot be evaluated: {e}") from None
        raise self.err(el, text, f"${{{shown(text)}}} uses Python the importer does not evaluate (numbers, "
                                 "properties, arithmetic, comparisons and math functions only)")

    def subst(self, text: str, scope: dict, el):
        """``text`` with ``$(arg ...)`` and ``${...}`` replaced; a lone ``${...}`` keeps its type."""
        if text is None:
            return None

        def arg(m):
            kind, rest = m.group(1), m.group(2).strip()
            if kind != "arg":
                raise self.err(el, m.group(0), f"$({kind} ...) is not supported by the importer (no ROS); "
                                               "write the value or use $(arg NAME) with --xacro-arg")
            if rest not in self.args:
                raise self.err(el, rest, f"$(arg {rest}) has no value: give it with --xacro-arg {rest}=VALUE "
                                         f'or declare <xacro:arg name="{rest}" default="..."/>')
            return str(self.args[rest])

        text = re.sub(r"\$\((\w+)\s+([^)]*)\)", arg, text)
        whole = re.fullmatch(r"\$\{([^{}]*)\}", text.strip())
        if whole:
            return self._expr(whole.group(1), scope, el)
        return re.sub(r"\$\{([^{}]*)\}", lambda m: _text(self._expr(m.group(1), scope, el)), text)

    def _expr(self, text, scope, el):
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            raise self.err(el, text, f"${{{shown(text)}}} is not an expression the importer reads") from None
        return self._eval(tree, scope, el, text)

    # --- expansion --------------------------------------------------------------------------
    def expand_children(self, parent, out, scope, depth):
        for child in list(parent):
            self.expand(child, out, scope, depth)

    def expand(self, el, out, scope, depth):
        if not isinstance(el.tag, str):
            return
        self.count += 1
        if self.count > MAX_ELEMENTS or depth > MAX_DEPTH:
            raise self.err(el, None, "the xacro expands to too many elements or nests macros too deeply "
                                     f"(at most {MAX_ELEMENTS} elements, {MAX_DEPTH} levels)")
        if not _is_xacro(el):
            new = etree.SubElement(out, el.tag, {k: _text(self.subst(v, scope, el)) for k, v in el.attrib.items()})
            new.sourceline = el.sourceline
            if el.text and el.text.strip():
                new.text = _text(self.subst(el.text.strip(), scope, el))
            self.expand_children(el, new, scope, depth)
            return
        tag = etree.QName(el).localname
        if tag == "property":
            name = el.get("name")
            if el.get("value") is not None:
                value = self.subst(el.get("value"), scope, el)
                (scope if scope.get("__macro__") else self.props)[name] = value
            else:
                self.blocks[name] = [c for c in el if isinstance(c.tag, str)]
        elif tag == "arg":
            self.args.setdefault(el.get("name"), el.get("default", ""))
        elif tag == "include":
            self.include(el, out, scope, depth)
        elif tag == "macro":
            self.macros[el.get("name")] = el
        elif tag == "insert_block":
            name = el.get("name")
            blocks = scope.get(f"*{name}", self.blocks.get(name))
            if blocks is None:
                raise self.err(el, name, f'no block "{name}" (a *{name} macro parameter or a block property)')
            for b in blocks:
                self.expand(b, out, scope, depth + 1)
        elif tag in ("if", "unless"):
            v = self.subst(el.get("value", ""), scope, el)
            truth = v if isinstance(v, bool) else (str(v).strip().lower() in ("true", "1") if isinstance(v, str)
                                                   else bool(v))
            if truth == (tag == "if"):
                self.expand_children(el, out, scope, depth)
        elif tag in self.macros:
            self.call(el, out, scope, depth)
        else:
            raise self.err(el, tag, f"<xacro:{tag}> is not supported by the importer (supported: property, "
                                    "arg, include, macro and its calls, insert_block, if, unless)")

    def include(self, el, out, scope, depth):
        name = el.get("filename", "")
        m = re.fullmatch(r"\$\(find\s+([^)\s]+)\)/(.+)", name)
        rel = m.group(2) if m else self.subst(name, scope, el)
        candidates = [self.folder / rel, self.folder / Path(rel).name]
        target = next((c for c in candidates if c.is_file()), None)
        if target is None:
            raise self.err(el, name, f"included file {Path(rel).name} is not in {self.folder.name}/; put the "
                                     "included xacro files beside the imported file")
        target = target.resolve()
        if not target.is_relative_to(self.folder):
            raise self.err(el, name, "an included file must be inside the imported file's folder")
        self.includes += 1
        if self.includes > MAX_INCLUDES:
            raise self.err(el, name, f"more than {MAX_INCLUDES} included files")
        if m:
            self.notes.append(f"xacro:include {name} read from {target.name} beside the imported file")
        root = parse_xml_any(target, ("robot",), "xacro file")
        self.expand_children(root, out, scope, depth + 1)

    def call(self, el, out, scope, depth):
        macro = self.macros[etree.QName(el).localname]
        params = macro.get("params", "").split()
        local = {"__macro__": True}
        blocks = [c for c in el if isinstance(c.tag, str)]
        for p in params:
            if p.startswith("**"):
                local[f"*{p[2:]}"] = blocks
                blocks = []
            elif p.startswith("*"):
                if not blocks:
                    raise self.err(el, p, f"macro {macro.get('name')} needs a block for {p}")
                local[f"*{p[1:]}"] = [blocks.pop(0)]
            else:
                key, _, default = p.partition(":=")
                if key in el.attrib:
                    local[key] = self.subst(el.get(key), scope, el)
                elif default:
                    local[key] = self.subst(default.removeprefix("^|").removeprefix("^"), scope, el)
                else:
                    raise self.err(el, key, f"macro {macro.get('name')} needs the parameter {key}")
        self.expand_children(macro, out, local, depth + 1)


def _value(v):
    if isinstance(v, str):
        try:
            return int(v) if re.fullmatch(r"[+-]?\d+", v.strip()) else float(v) if re.fullmatch(
                r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", v.strip()) else v
        except ValueError:
            return v
    return v


def _text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def expand(path: Path, args: dict | None = None):
    """The URDF ``<robot>`` tree of a xacro file, expanded, and the notes of the expansion."""
    path = Path(path)
    root = parse_xml_any(path, ("robot",), "xacro file")
    x = _Expander(path, args or {})
    out = etree.Element("robot", {k: v for k, v in root.attrib.items()})
    x.expand_children(root, out, {}, 0)
    return copy.deepcopy(out), x.notes


__all__ = ["expand", "XACRO_NS"]
