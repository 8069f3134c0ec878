"""Typed reading of extension-element attributes, with messages that say what would be right.

Each helper takes a :class:`~mavpin.description.xml_extension.RawElement`, an attribute name
and its unit, and returns a float / numpy vector / sign, or raises
:class:`~mavpin.description.errors.VehicleFormatError` naming the element and the value,
e.g. ``<mavpin:rotor name="rotor3">: attribute k_thrust="-1e-6" must be a non-negative
number (N·s²/rad²)``.
"""
from __future__ import annotations

import numpy as np

from .grammar import MAX_MAGNITUDE, NUMBER_RULE, magnitude_error, parse_numbers
from .xml_extension import RawElement

REQUIRED = object()
"""Sentinel default: the attribute must be present."""


def check_keys(el: RawElement, allowed, *, children_allowed: bool = False) -> None:
    """Every attribute of ``el`` is one of ``allowed`` (nothing is silently ignored)."""
    for key in el.attrs:
        if key not in allowed:
            what = "key" if el.syntax == "toml" else "attribute"
            raise el.error(f"unknown {what} {key}; allowed: {', '.join(sorted(allowed))}",
                           el.attrs[key])
    if el.children and not children_allowed:
        raise el.error(f"<mavpin:{el.tag}> takes no child elements", el.children[0].tag)


def _requirement(positive: bool, nonnegative: bool) -> str:
    return "a positive" if positive else "a non-negative" if nonnegative else "a finite"


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""


SEPARATORS = " ,\t\n\r"
"""Numbers of a vector attribute are separated by spaces or commas (TOML: an array)."""


def _numbers(el: RawElement, key: str, what: str) -> list[float] | None:
    """The numbers of attribute ``key``; a TOML value must be a TOML number (or array), not a string."""
    if el.syntax == "toml" and el.kinds.get(key) == "string":
        raise el.error(f"{el.describe(key)} is a string; it must be {what} (write it without "
                       "quotes)", el.attrs[key])
    return parse_numbers(el.attrs[key], SEPARATORS)


def _check_magnitude(el: RawElement, key: str, vals, bound: float, unit: str) -> None:
    why = magnitude_error(vals, bound, unit)
    if why is not None:
        raise el.error(f"{el.describe(key)} {why}", el.attrs[key])


def number(el: RawElement, key: str, unit: str = "", *, default=REQUIRED,
           positive: bool = False, nonnegative: bool = False, bound: float = MAX_MAGNITUDE):
    """A finite float attribute; ``positive``: ``> 0``; ``nonnegative``: ``≥ 0``; ``|x| ≤ bound``."""
    if key not in el.attrs:
        if default is REQUIRED:
            raise el.error(f"missing required attribute {key}: {_requirement(positive, nonnegative)} "
                           f"number{_unit(unit)}")
        return default
    vals = _numbers(el, key, "a number")
    if vals is None or len(vals) != 1:
        raise el.error(f"{el.describe(key)} must be {_requirement(positive, nonnegative)} "
                       f"number{_unit(unit)}; {NUMBER_RULE}", el.attrs[key])
    if (positive and vals[0] <= 0) or (nonnegative and vals[0] < 0):
        raise el.error(f"{el.describe(key)} must be {_requirement(positive, nonnegative)} "
                       f"number{_unit(unit)}", el.attrs[key])
    _check_magnitude(el, key, vals, bound, unit)
    return float(vals[0])


def vector(el: RawElement, key: str, unit: str = "", *, n: int = 3, default=REQUIRED,
           nonnegative: bool = False, allow_scalar: bool = False,
           bound: float = MAX_MAGNITUDE) -> np.ndarray:
    """``n`` finite floats (``allow_scalar``: one number means the same on every axis), ``|x| ≤ bound``."""
    if key not in el.attrs:
        if default is REQUIRED:
            raise el.error(f"missing required attribute {key}: {n} numbers{_unit(unit)}")
        return np.array(default, dtype=float)
    count = f"one number or {n} numbers" if allow_scalar else f"{n} numbers"
    vals = _numbers(el, key, count)
    counts = (1, n) if allow_scalar else (n,)
    qual = "finite non-negative" if nonnegative else "finite"
    if vals is None:
        raise el.error(f"{el.describe(key)} must be {count}, {qual}{_unit(unit)}; {NUMBER_RULE}",
                       el.attrs[key])
    if len(vals) not in counts or (nonnegative and any(v < 0 for v in vals)):
        raise el.error(f"{el.describe(key)} must be {count}, {qual}{_unit(unit)}", el.attrs[key])
    _check_magnitude(el, key, vals, bound, unit)
    return np.full(n, vals[0]) if len(vals) == 1 else np.array(vals, dtype=float)


def sign(el: RawElement, key: str, *, default=REQUIRED) -> int:
    """``+1`` or ``−1`` (written ``1``, ``+1`` or ``-1``)."""
    if key not in el.attrs:
        if default is REQUIRED:
            raise el.error(f"missing required attribute {key}: 1 or -1")
        return default
    vals = _numbers(el, key, "1 or -1")
    if vals is None or len(vals) != 1 or vals[0] not in (1.0, -1.0):
        raise el.error(f"{el.describe(key)} must be 1 or -1", el.attrs[key])
    return int(vals[0])


def string(el: RawElement, key: str, *, default=REQUIRED, choices=None) -> str | None:
    """A non-empty string attribute (optionally one of ``choices``)."""
    if key not in el.attrs:
        if default is REQUIRED:
            extra = f" (one of {', '.join(choices)})" if choices else ""
            raise el.error(f"missing required attribute {key}{extra}")
        return default
    if el.syntax == "toml" and el.kinds.get(key) not in (None, "string"):
        raise el.error(f"{el.describe(key)} must be a string (in quotes)", el.attrs[key])
    v = str(el.attrs[key]).strip()
    if not v:
        raise el.error(f"{el.describe(key)} must not be empty", el.attrs[key])
    if choices is not None and v not in choices:
        raise el.error(f"{el.describe(key)} must be one of {', '.join(choices)}", v)
    return v


__all__ = ["REQUIRED", "check_keys", "number", "vector", "sign", "string"]
