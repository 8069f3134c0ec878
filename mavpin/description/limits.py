"""Size bounds of vehicle files, so that a hostile or broken file cannot exhaust time or memory.

A vehicle has tens of links, a sidecar a few dozen keys, a coefficient table a few thousand rows;
the bounds below are orders of magnitude above that and keep every load well under a second.
"""
from __future__ import annotations

from pathlib import Path

from .errors import VehicleFormatError

MAX_URDF_BYTES = 16 * 2**20
"""Largest URDF file [bytes] (16 MiB)."""
MAX_SIDECAR_BYTES = 2**20
"""Largest sidecar TOML file [bytes] (1 MiB)."""
MAX_TABLE_BYTES = 4 * 2**20
"""Largest coefficient-table CSV file [bytes] (4 MiB)."""
MAX_LINKS = 1000
"""Most ``<link>`` (and most ``<joint>``) elements in a URDF."""
MAX_TOML_DEPTH = 6
"""Deepest nesting of tables and arrays in a sidecar (it needs 4: ``[[wing]]`` → ``table`` → key)."""


def _size(n: int) -> str:
    return f"{n / 2**20:g} MiB" if n >= 2**20 else f"{n} bytes"


def read_bounded(path: Path, limit: int, what: str, referrer: Path | None = None,
                 element: str | None = None, line: int | None = None) -> bytes:
    """The bytes of ``path``, refusing a file larger than ``limit`` (read at most ``limit + 1``
    bytes, so that ``/dev/zero`` or a growing pipe cannot hang the load).

    Errors name ``referrer`` (the vehicle file) and ``element`` when given, else ``path``.
    """
    where = (referrer, element, line) if referrer is not None else (path, element, line)
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as e:
        raise VehicleFormatError(where[0], where[1], str(path),
                                 f"cannot read the {what} {path.name}: {e.strerror or e}", where[2]) from None
    if len(data) > limit:
        raise VehicleFormatError(where[0], where[1], str(path),
                                 f"the {what} {path.name} is larger than {_size(limit)}, the most "
                                 "mavpin reads; vehicle files are far smaller", where[2])
    return data


__all__ = ["MAX_URDF_BYTES", "MAX_SIDECAR_BYTES", "MAX_TABLE_BYTES", "MAX_LINKS", "MAX_TOML_DEPTH",
           "read_bounded"]
