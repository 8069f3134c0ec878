"""One number grammar for every vehicle file: URDF, the mavpin extension, the sidecar, tables.

A number is written as urdfdom (and so Pinocchio) reads it, with the C locale's
``std::istream >> double``: ASCII digits ``0-9``, an optional sign, an optional decimal point
and an optional exponent (``0.5``, ``-2``, ``+3.``, ``.25``, ``1e-3``, ``2E+05``). Python's
``float()`` accepts more — digit separators (``1_0``), digits of other scripts (``١``, full-width
``１``), ``nan``/``inf`` and surrounding Unicode white space — and urdfdom reads several of those
as 0 without complaint, so a file that passed a ``float()`` check could load with a mass or an
inertia of 0. Every number mavpin reads goes through :func:`parse_number`, and anything else is
refused, with :data:`NUMBER_RULE` in the message.

Magnitudes: a number may be finite and still physically absurd (a rotor 1e300 m away, a
1e308 rad/s speed limit whose square overflows). :data:`MAX_LENGTH`, :data:`MAX_SPEED`,
:data:`MASS_RANGE`, :data:`MAX_INERTIA` and :data:`MAX_MAGNITUDE` bound them; the messages state
the bound.
"""
from __future__ import annotations

import math
import re

_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")

NUMBER_RULE = ("numbers are written in ASCII as URDF tools read them (C locale), e.g. 0.5, -2, "
               "1e-3: digits 0-9, optional sign, decimal point and exponent; no digit separators "
               "'_', no other scripts' digits, no nan or inf")
"""What a number may look like, for error messages."""

MAX_LENGTH = 1e3
"""Largest coordinate of a position (URDF ``<origin xyz>``, rotor ``xyz``, wing chord and span) [m]."""
MAX_SPEED = 1e5
"""Largest rotor speed limit [rad/s] (about 1 million rpm; real rotors stay below 1e4)."""
MASS_RANGE = (1e-9, 1e6)
"""Smallest and largest positive link mass [kg] (1 µg to 1000 t); a mass of exactly 0 is a pure frame."""
MAX_INERTIA = 1e6
"""Largest inertia-tensor entry [kg·m²]."""
MAX_MAGNITUDE = 1e9
"""Largest magnitude of any other number (angles, axes, coefficients, motor constants)."""


def parse_number(token: str) -> float | None:
    """``token`` as a float if it is a finite number in the grammar above, else ``None``."""
    if not isinstance(token, str) or _NUMBER.fullmatch(token) is None:
        return None
    x = float(token)
    return x if math.isfinite(x) else None  # overflow, e.g. 1e400


def parse_numbers(text: str, separators: str = " ") -> list[float] | None:
    """The numbers of a list written with the given separator characters (runs of them, and
    leading or trailing ones, are allowed, as urdfdom allows spaces), or ``None`` if any token
    is not a finite number in the grammar."""
    if not isinstance(text, str):
        return None
    tokens = re.split("[" + re.escape(separators) + "]+", text)
    vals = [parse_number(t) for t in tokens if t != ""]
    return None if any(v is None for v in vals) else vals


def magnitude_error(vals, bound: float, unit: str) -> str | None:
    """``None`` if every ``|v| ≤ bound``, else the reason to give."""
    if all(abs(v) <= bound for v in vals):
        return None
    return f"is out of range: every value must be within ±{bound:g}{(' ' + unit) if unit else ''}"


__all__ = ["NUMBER_RULE", "MAX_LENGTH", "MAX_SPEED", "MASS_RANGE", "MAX_INERTIA", "MAX_MAGNITUDE",
           "parse_number", "parse_numbers", "magnitude_error"]
