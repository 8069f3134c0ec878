"""Reading a tabulated wing-coefficient file (``<mavpin:table file="..."/>``).

Format (``docs/vehicle-format.md``): a CSV file with a header row; columns ``alpha`` [rad],
optionally ``beta`` [rad], then ``CL, CD, CY, Cl, Cm, Cn`` (dimensionless, any column order,
names case-sensitive: ``CL`` lift, ``Cl`` roll moment). Lines starting with ``#`` are
comments. Without ``beta`` the ``alpha`` values must be strictly increasing; with ``beta``
the rows must form a complete grid (every ``alpha`` × every ``beta`` exactly once, any order).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from .errors import VehicleFormatError
from .types import TableAero, frozen_array

COEFFICIENTS = ("CL", "CD", "CY", "Cl", "Cm", "Cn")


def read_table(path: Path, outside: str, element: str, line: int | None, vehicle_file: Path | None) -> TableAero:
    """Load ``path`` into a :class:`~mavpin.description.types.TableAero` (arrays read-only)."""
    if not path.is_file():
        raise VehicleFormatError(vehicle_file, element, str(path),
                                 f'coefficient table file "{path}" does not exist (the path is '
                                 "relative to the vehicle file)", line)
    with open(path, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise VehicleFormatError(path, None, None, "empty coefficient table; a header row "
                                 "alpha,[beta,]CL,CD,CY,Cl,Cm,Cn and data rows are needed")
    header = [h.strip() for h in rows[0]]
    needed = ["alpha", *COEFFICIENTS]
    missing = [c for c in needed if c not in header]
    unknown = [c for c in header if c not in needed + ["beta"]]
    if missing or unknown or len(set(header)) != len(header):
        raise VehicleFormatError(path, "header", ",".join(header),
                                 f"header must name the columns alpha, optional beta, and "
                                 f"{', '.join(COEFFICIENTS)} once each (missing: {missing or 'none'}, "
                                 f"unknown: {unknown or 'none'})", 1)
    data = []
    for i, r in enumerate(rows[1:], start=2):
        try:
            vals = [float(x) for x in r]
        except ValueError:
            vals = None
        if vals is None or len(vals) != len(header) or not all(math.isfinite(v) for v in vals):
            raise VehicleFormatError(path, f"row {i}", ",".join(r),
                                     f"each row must hold {len(header)} finite numbers", i)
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


__all__ = ["COEFFICIENTS", "read_table"]
