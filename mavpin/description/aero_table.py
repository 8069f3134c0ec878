"""Reading a tabulated wing-coefficient file (``<mavpin:table file="..."/>``).

Format (``docs/vehicle-format.md``): a CSV file with a header row; columns ``alpha`` [rad],
optionally ``beta`` [rad], then ``CL, CD, CY, Cl, Cm, Cn`` (dimensionless, any column order,
names case-sensitive: ``CL`` lift, ``Cl`` roll moment). Lines starting with ``#`` are
comments. Without ``beta`` the ``alpha`` values must be strictly increasing; with ``beta``
the rows must form a complete grid (every ``alpha`` × every ``beta`` exactly once, any order).
"""
from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from .errors import VehicleFormatError
from .grammar import NUMBER_RULE, parse_number
from .limits import MAX_TABLE_BYTES, read_bounded
from .types import TableAero, frozen_array

COEFFICIENTS = ("CL", "CD", "CY", "Cl", "Cm", "Cn")


def _cells(positions) -> str:
    return ("cell " if len(positions) == 1 else "cells ") + ", ".join(str(k + 1) for k in positions)


def read_csv_rows(path: Path, what: str, layout: str, element: str, line: int | None,
                  vehicle_file: Path | None) -> list[list[str]]:
    """The non-comment rows (header first) of the CSV table ``path`` that a vehicle file names:
    it must exist, be at most :data:`~.limits.MAX_TABLE_BYTES` of UTF-8 (a byte-order mark
    allowed) and parse as CSV with at least one row; ``what`` (e.g. "rotor table") and ``layout``
    (its header) word the errors, which never quote the file's contents."""
    if not path.is_file():
        raise VehicleFormatError(vehicle_file, element, str(path),
                                 f'{what} file "{path}" does not exist (the path is relative to the '
                                 "vehicle file)", line)
    data = read_bounded(path, MAX_TABLE_BYTES, what, vehicle_file, element, line)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise VehicleFormatError(path, None, None,
                                 f"the {what} is not UTF-8 text (byte 0x{e.object[e.start]:02x} "
                                 f"at offset {e.start}); save it as UTF-8 CSV") from None
    try:
        rows = [r for r in csv.reader(io.StringIO(text, newline=""))
                if r and not r[0].lstrip().startswith("#")]
    except csv.Error as e:
        raise VehicleFormatError(path, None, None, f"not a readable CSV file ({e}); write a header "
                                 f"row {layout} and rows of numbers") from None
    if not rows:
        raise VehicleFormatError(path, None, None, f"empty {what}; a header row {layout} and data "
                                 "rows are needed")
    return rows


def read_table(path: Path, outside: str, element: str, line: int | None, vehicle_file: Path | None) -> TableAero:
    """Load ``path`` into a :class:`~mavpin.description.types.TableAero` (arrays read-only).

    UTF-8 (a byte-order mark is allowed), at most :data:`~.limits.MAX_TABLE_BYTES`. Messages
    never quote the file's contents (only column names mavpin defines, row and cell numbers):
    the file might not be a table at all.
    """
    rows = read_csv_rows(path, "coefficient table", "alpha,[beta,]CL,CD,CY,Cl,Cm,Cn", element, line,
                         vehicle_file)
    header = [h.strip() for h in rows[0]]
    needed = ["alpha", *COEFFICIENTS]
    missing = [c for c in needed if c not in header]
    unknown = [k for k, c in enumerate(header) if c not in needed + ["beta"]]
    twice = [c for c in needed + ["beta"] if header.count(c) > 1]
    if missing or unknown or twice:
        found = []
        if twice:
            found += [f"column {c} appears {header.count(c)} times "
                      f"({_cells([k for k, h in enumerate(header) if h == c])})" for c in twice]
        if missing:
            found.append(f"missing: {', '.join(missing)}")
        if unknown:
            found.append(f"{_cells(unknown)} of the header are not column names")
        raise VehicleFormatError(path, "header", None,
                                 f"header must name the columns alpha, optional beta, and "
                                 f"{', '.join(COEFFICIENTS)} once each ({'; '.join(found)})", 1)
    data = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise VehicleFormatError(path, f"row {i}", None,
                                     f"the row has {len(r)} cells; each row must hold {len(header)} "
                                     "finite numbers, one per header column", i)
        vals = [parse_number(x.strip(" \t")) for x in r]
        if None in vals:
            k = vals.index(None)
            raise VehicleFormatError(path, f"row {i}", header[k],
                                     f"column {header[k]} (cell {k + 1}) is not a finite number; "
                                     f"each row must hold {len(header)} finite numbers; {NUMBER_RULE}", i)
        data.append(vals)
    if len(data) < 2:
        raise VehicleFormatError(path, None, len(data), "a coefficient table needs at least two rows")
    arr = np.array(data)
    col = {h: k for k, h in enumerate(header)}
    coeffs = arr[:, [col[c] for c in COEFFICIENTS]]
    alpha = arr[:, col["alpha"]]
    if "beta" not in col:
        if np.any(np.diff(alpha) <= 0):
            raise VehicleFormatError(path, "column alpha", None,
                                     "alpha values must be strictly increasing (rad)")
        return TableAero(str(path), frozen_array(alpha), None, frozen_array(coeffs), outside)
    beta = arr[:, col["beta"]]
    ua, ub = np.unique(alpha), np.unique(beta)
    if len(ua) < 2 or len(ub) < 2 or len(data) != len(ua) * len(ub):
        raise VehicleFormatError(path, "columns alpha, beta", None,
                                 f"with a beta column the rows must form a complete grid: "
                                 f"{len(ua)} alphas × {len(ub)} betas = {len(ua) * len(ub)} rows "
                                 f"(at least 2 × 2), found {len(data)}")
    grid = np.full((len(ua), len(ub), 6), np.nan)
    for a, b, c in zip(alpha, beta, coeffs):
        grid[np.searchsorted(ua, a), np.searchsorted(ub, b)] = c
    if np.isnan(grid).any():
        raise VehicleFormatError(path, "columns alpha, beta", None,
                                 "every (alpha, beta) pair must appear exactly once")
    return TableAero(str(path), frozen_array(ua), frozen_array(ub), frozen_array(grid), outside)


__all__ = ["COEFFICIENTS", "read_csv_rows", "read_table"]
