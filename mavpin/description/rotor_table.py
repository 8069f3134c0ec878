"""Reading a propeller coefficient table (``<mavpin:rotor model="table" table="...">``).

Format (``docs/vehicle-format.md``): a CSV file with a header row naming the columns ``J``
(advance ratio ``V/(nD)``, strictly increasing), ``CT`` (``T/(ρ n² D⁴)``) and ``CP``
(``P/(ρ n³ D⁵)``), any order, other columns refused; lines starting with ``#`` are comments —
the layout in which propeller data is usually published. Messages never quote the file's
contents (only column names, row and cell numbers): the file might not be a table at all.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .aero_table import read_csv_rows
from .errors import VehicleFormatError
from .grammar import NUMBER_RULE, parse_number
from .types import RotorTable, frozen_array

COLUMNS = ("J", "CT", "CP")


def read_rotor_table(path: Path, outside: str, element: str, line: int | None,
                     vehicle_file: Path | None) -> RotorTable:
    """Load ``path`` (UTF-8, at most :data:`~.limits.MAX_TABLE_BYTES`) into a :class:`RotorTable`."""
    rows = read_csv_rows(path, "rotor table", "J,CT,CP", element, line, vehicle_file)
    header = [h.strip() for h in rows[0]]
    if sorted(header) != sorted(COLUMNS):
        raise VehicleFormatError(path, "header", None,
                                 "header must name the columns J, CT and CP once each (and no other); "
                                 f"found {len(header)} column(s)", 1)
    col = {h: k for k, h in enumerate(header)}
    vals = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != 3:
            raise VehicleFormatError(path, f"row {i}", None,
                                     f"the row has {len(r)} cells; each row must hold 3 finite numbers "
                                     "(J, CT, CP in the header's order)", i)
        nums = [parse_number(x.strip(" \t")) for x in r]
        if None in nums:
            k = nums.index(None)
            raise VehicleFormatError(path, f"row {i}", header[k],
                                     f"column {header[k]} (cell {k + 1}) is not a finite number; "
                                     f"{NUMBER_RULE}", i)
        vals.append(nums)
    if len(vals) < 2:
        raise VehicleFormatError(path, None, len(vals), "a rotor table needs at least two rows")
    arr = np.array(vals)
    J, CT, CP = (arr[:, col[c]] for c in COLUMNS)
    if np.any(np.diff(J) <= 0):
        raise VehicleFormatError(path, "column J", None, "J values must be strictly increasing "
                                 "(sort the rows, remove duplicates)")
    if not J[0] <= 0.0 <= J[-1]:
        raise VehicleFormatError(path, "column J", None,
                                 f"the table must cover J = 0 (still air: it is normalised there); "
                                 f"it spans [{J[0]:.4g}, {J[-1]:.4g}]")
    return RotorTable(str(path), frozen_array(J), frozen_array(CT), frozen_array(CP), outside)


def write_rotor_table_csv(path, J, CT, CP, comment: str = "") -> None:
    """Write ``J, CT, CP`` in the format above (``comment`` lines first, as ``#`` lines)."""
    lines = [f"# {c}" for c in comment.splitlines()] if comment else []
    lines.append("J,CT,CP")
    for row in zip(J, CT, CP):
        lines.append(",".join(repr(float(x)) for x in row))  # shortest text that reads back exactly
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


__all__ = ["COLUMNS", "read_rotor_table", "write_rotor_table_csv"]
