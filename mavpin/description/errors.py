"""The one error type of the description layer.

Every problem in a vehicle file (URDF, mavpin extension elements, sidecar TOML, coefficient
table) is raised as :class:`VehicleFormatError`, a :class:`ValueError` that carries the file,
the element and the offending value, and whose message says what would be right::

    phantom2.urdf:41: <mavpin:rotor name="rotor3">: attribute k_thrust="-1e-6" must be a
    non-negative number (N·s²/rad²)
"""
from __future__ import annotations

import unicodedata
from pathlib import Path


_UNPRINTABLE = ("Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp")


def printable(text: str) -> str:
    """``text`` with every control or format character (ESC, BEL, NUL, DEL, C1 controls, bidi
    overrides, line breaks ...) written as an escape (``\\x1b``, ``\\u202e``), so that a value
    quoted from a file cannot drive the terminal or hide part of a message."""
    return "".join(repr(c)[1:-1] if unicodedata.category(c) in _UNPRINTABLE else c for c in text)


class VehicleFormatError(ValueError):
    """A vehicle file is malformed or physically invalid.

    Attributes
    ----------
    file : the file the problem is in (``None`` if there is no file, e.g. a missing name).
    element : a short description of the element, e.g. ``<mavpin:rotor name="rotor3">`` or
        ``[[rotor]] #2 name="rotor_1"`` (TOML), or ``None``.
    value : the offending value as written in the file (``None`` if not applicable).
    reason : what is wrong and what would be right.
    line : line number in the file, if known.
    """

    def __init__(self, file, element: str | None, value, reason: str, line: int | None = None):
        self.file = None if file is None else Path(file)
        self.element = element
        self.value = value
        self.reason = reason
        self.line = line
        super().__init__(self._format())

    def __reduce__(self):  # picklable (multiprocessing, pytest-xdist) despite the signature
        return (type(self), (self.file, self.element, self.value, self.reason, self.line))

    def _format(self) -> str:
        parts = []
        if self.file is not None:
            parts.append(self.file.name + (f":{self.line}" if self.line else ""))
        if self.element:
            parts.append(self.element)
        parts.append(self.reason)
        return printable(": ".join(parts))


class VehicleFileNotFoundError(VehicleFormatError, FileNotFoundError):
    """A vehicle file (or bundled name, or file referred to by a sidecar) does not exist.

    Both a :class:`VehicleFormatError` and a :class:`FileNotFoundError`, so either ``except``
    clause catches it.
    """


__all__ = ["VehicleFormatError", "VehicleFileNotFoundError", "printable"]
