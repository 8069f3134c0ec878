"""Tabulated wing coefficients: a smooth interpolant that numpy and CasADi evaluate alike.

A :class:`~mavpin.description.types.TableAero` (read from CSV by the description layer, format in
``docs/vehicle-format.md``; example: ``mavpin/aero/data/flat_plate_naca0012.csv``) holds
``C_L, C_D, C_Y, C_l, C_m, C_n`` at angles of attack ``α`` [rad] — optionally on an ``α × β`` grid.
:class:`CoefficientTable` turns it into a function ``(α[, β]) → 6 coefficients``:

* **Interpolant.** Piecewise-cubic Hermite with shape-preserving (PCHIP, Fritsch–Carlson) node
  slopes: it passes through every table value, never overshoots between them (no spurious
  lift peaks at stall), and is C¹. A 2-D table uses the tensor-product (bicubic) Hermite
  patch with PCHIP slopes along ``α``, along ``β`` and the cross slope (C¹ on the grid).
  Evaluation is plain arithmetic on the query — masks ``(x ≥ x_k)(x < x_{k+1})`` select the
  interval — so CasADi differentiates it exactly and the numpy result is the same number.
* **Periodic tables.** If the ``α`` column spans exactly ``[−π, π]`` and the first and last rows
  are equal, the end slopes are computed across the seam: the interpolant is then C¹ across
  ``±180°`` (``α`` from :mod:`mavpin.aero.wing` always lies in ``[−π, π]``).
* **Outside the table** (``TableAero.outside``): ``"clamp"`` holds the end values (zero slope
  outside); ``"extrapolate"`` continues linearly with the end slope (bilinearly for a 2-D table).
  Either way mavpin **says so**: a numeric query outside the table issues one
  :class:`TableRangeWarning` per table; a symbolic (CasADi) evaluation, whose values are not
  known when it is built, issues one warning if the table does not cover all the angles the
  wing can see (``α ∈ [−π, π]``, ``β ∈ [−π/2, π/2]``).

Bad tables (``α`` not strictly increasing, NaN or infinite values, wrong array shapes, too few
rows, an unknown ``outside``) raise :class:`ValueError` naming the file, the column and the value.
"""
from __future__ import annotations

import math
import warnings

import casadi as ca
import numpy as np

from ..backend import NUMPY, is_symbolic, ops
from ..description.types import TableAero


class TableRangeWarning(UserWarning):
    """A coefficient table is queried (or may be queried) outside the angles it covers."""


def _pchip_slopes(x: np.ndarray, y: np.ndarray, periodic: bool = False) -> np.ndarray:
    """Fritsch–Carlson node slopes of ``y`` (n, ...) at strictly increasing ``x`` (n,), axis 0."""
    h = np.diff(x)
    delta = np.diff(y, axis=0) / h.reshape((-1,) + (1,) * (y.ndim - 1))
    n = len(x)
    d = np.zeros_like(y, dtype=float)
    if n == 2:
        d[:] = delta[0]
        return d

    def interior(dl, dr, hl, hr):
        w1, w2 = 2 * hr + hl, hr + 2 * hl
        same = (np.sign(dl) * np.sign(dr)) > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            hm = (w1 + w2) / (w1 / dl + w2 / dr)
        return np.where(same, hm, 0.0)

    hh = h.reshape((-1,) + (1,) * (y.ndim - 1))
    d[1:-1] = interior(delta[:-1], delta[1:], hh[:-1], hh[1:])
    if periodic:  # the interval before α = −π is the last one (ending at α = +π)
        d[0] = interior(delta[-1], delta[0], h[-1], h[0])
        d[-1] = d[0]
        return d
    for end, (d0, d1, h0, h1) in ((0, (delta[0], delta[1], h[0], h[1])),
                                  (-1, (delta[-1], delta[-2], h[-1], h[-2]))):
        de = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        de = np.where(np.sign(de) != np.sign(d0), 0.0, de)
        de = np.where((np.sign(d0) != np.sign(d1)) & (np.abs(de) > 3 * np.abs(d0)), 3 * d0, de)
        d[end] = de
    return d


def hermite_weights(x, nodes: np.ndarray, outside: str = "clamp"):
    """Weights ``(a, b)`` (n,) with ``f(x) = aᵀ y + bᵀ d`` for the cubic Hermite interpolant of
    node values ``y`` and node slopes ``d`` at ``nodes`` (strictly increasing, n ≥ 2).

    Outside ``[nodes[0], nodes[-1]]``: ``"clamp"`` evaluates at the nearest end, ``"extrapolate"``
    adds ``(x − x_end) f'(x_end)`` (linear continuation). Backend-generic (numpy / CasADi).
    """
    o = ops(x)
    xc = o.clip(x, float(nodes[0]), float(nodes[-1]))
    lo = np.concatenate([[-np.inf], nodes[1:-1]])
    hi = np.concatenate([nodes[1:-1], [np.inf]])
    h = np.diff(nodes)
    c = (lambda v: v) if o is NUMPY else (lambda v: ca.DM(v))
    mask = (xc >= c(lo)) * (xc < c(hi))
    t = (xc - c(nodes[:-1])) / c(h)
    t2, t3 = t * t, t * t * t
    hc = c(h)
    a = o.vec(mask * (2 * t3 - 3 * t2 + 1), 0.0) + o.vec(0.0, mask * (3 * t2 - 2 * t3))
    b = o.vec(mask * (t3 - 2 * t2 + t) * hc, 0.0) + o.vec(0.0, mask * (t3 - t2) * hc)
    if outside == "extrapolate":
        dx = x - xc
        da = o.vec(mask * (6 * t2 - 6 * t) / hc, 0.0) + o.vec(0.0, mask * (6 * t - 6 * t2) / hc)
        db = o.vec(mask * (3 * t2 - 4 * t + 1), 0.0) + o.vec(0.0, mask * (3 * t2 - 2 * t))
        a, b = a + dx * da, b + dx * db
    return a, b


def _mv(o, A: np.ndarray, x):
    """``A @ x`` for a numpy constant ``A`` and a backend vector ``x``."""
    return A @ x if o is NUMPY else ca.DM(A) @ x


class CoefficientTable:
    """The interpolant of one :class:`TableAero` (see module docstring). Call ``table(α, β)``."""

    def __init__(self, table: TableAero):
        self.table = table
        self.file = table.file
        alpha, beta, C = _validated(table)
        self.alpha, self.beta, self.outside = alpha, beta, table.outside
        self.periodic = bool(abs(alpha[0] + math.pi) < 1e-9 and abs(alpha[-1] - math.pi) < 1e-9
                             and np.allclose(C[0], C[-1], rtol=0, atol=1e-12))
        self.values = C
        self.d_alpha = _pchip_slopes(alpha, C, self.periodic)
        if beta is not None:
            self.d_beta = np.moveaxis(_pchip_slopes(beta, np.moveaxis(C, 1, 0)), 0, 1)
            self.d_alpha_beta = _pchip_slopes(alpha, self.d_beta, self.periodic)
        self._warned_numeric = False
        self._warned_symbolic = False

    @property
    def alpha_range(self) -> tuple[float, float]:
        return float(self.alpha[0]), float(self.alpha[-1])

    @property
    def beta_range(self) -> tuple[float, float] | None:
        return None if self.beta is None else (float(self.beta[0]), float(self.beta[-1]))

    def __call__(self, alpha, beta=0.0):
        """``(C_L, C_D, C_Y, C_l, C_m, C_n)`` at ``α`` [rad] (and ``β`` [rad] for a 2-D table)."""
        o = ops(alpha, beta)
        self._say_if_outside(alpha, beta)
        a_a, b_a = hermite_weights(alpha, self.alpha, self.outside)
        if self.beta is None:
            C = _mv(o, self.values.T, a_a) + _mv(o, self.d_alpha.T, b_a)
            return tuple(C[i] if o is not NUMPY else float(C[i]) for i in range(6))
        a_b, b_b = hermite_weights(beta, self.beta, self.outside)
        out = []
        for i in range(6):
            f = _mv(o, self.values[:, :, i].T, a_a) + _mv(o, self.d_alpha[:, :, i].T, b_a)
            g = _mv(o, self.d_beta[:, :, i].T, a_a) + _mv(o, self.d_alpha_beta[:, :, i].T, b_a)
            val = o.dot(a_b, f) + o.dot(b_b, g)
            out.append(float(val) if o is NUMPY else val)
        return tuple(out)

    def _say_if_outside(self, alpha, beta) -> None:
        what = "held at the end values" if self.outside == "clamp" else "extrapolated linearly"
        if is_symbolic(alpha) or is_symbolic(beta):
            if self._warned_symbolic:
                return
            gaps = []
            if self.alpha[0] > -math.pi + 1e-9 or self.alpha[-1] < math.pi - 1e-9:
                gaps.append(f"alpha in [{self.alpha[0]:.4g}, {self.alpha[-1]:.4g}] rad (the wing can "
                            "see [-pi, pi])")
            if self.beta is not None and (self.beta[0] > -math.pi / 2 + 1e-9
                                          or self.beta[-1] < math.pi / 2 - 1e-9):
                gaps.append(f"beta in [{self.beta[0]:.4g}, {self.beta[-1]:.4g}] rad (the wing can "
                            "see [-pi/2, pi/2])")
            if gaps:
                self._warned_symbolic = True
                warnings.warn(f"coefficient table {self.file}: covers only {' and '.join(gaps)}; "
                              f"symbolic queries outside it are {what} (outside=\"{self.outside}\")",
                              TableRangeWarning, stacklevel=4)
            return
        if self._warned_numeric:
            return
        bad = []
        if not self.alpha[0] <= float(alpha) <= self.alpha[-1]:
            bad.append(f"alpha = {float(alpha):.6g} rad outside [{self.alpha[0]:.6g}, {self.alpha[-1]:.6g}]")
        if self.beta is not None and not self.beta[0] <= float(beta) <= self.beta[-1]:
            bad.append(f"beta = {float(beta):.6g} rad outside [{self.beta[0]:.6g}, {self.beta[-1]:.6g}]")
        if bad:
            self._warned_numeric = True
            warnings.warn(f"coefficient table {self.file}: queried at {' and '.join(bad)}; the "
                          f"coefficients are {what} (outside=\"{self.outside}\"; warned once per table)",
                          TableRangeWarning, stacklevel=4)


def _validated(table: TableAero):
    """Check a :class:`TableAero` and return float copies ``(alpha, beta, coefficients)``."""
    f = table.file
    if table.outside not in ("clamp", "extrapolate"):
        raise ValueError(f"coefficient table {f}: outside = {table.outside!r}; it must be "
                         "\"clamp\" (hold end values) or \"extrapolate\" (linear)")
    alpha = np.asarray(table.alpha, dtype=float)
    C = np.asarray(table.coefficients, dtype=float)
    beta = None if table.beta is None else np.asarray(table.beta, dtype=float)
    for name, arr in (("alpha", alpha), ("beta", beta)):
        if arr is None:
            continue
        if arr.ndim != 1 or arr.size < 2:
            raise ValueError(f"coefficient table {f}: column {name} must hold at least two values, "
                             f"got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            i = int(np.flatnonzero(~np.isfinite(arr))[0])
            raise ValueError(f"coefficient table {f}: column {name} holds {arr[i]} at index {i}; "
                             "angles must be finite numbers [rad]")
        steps = np.diff(arr)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise ValueError(f"coefficient table {f}: column {name} is not strictly increasing "
                             f"({name}[{i}] = {arr[i]:.6g}, {name}[{i + 1}] = {arr[i + 1]:.6g} rad); "
                             "sort the rows and remove duplicates")
    want = (alpha.size, 6) if beta is None else (alpha.size, beta.size, 6)
    if C.shape != want:
        raise ValueError(f"coefficient table {f}: coefficients have shape {C.shape}, expected {want} "
                         "(CL, CD, CY, Cl, Cm, Cn per alpha" + ("" if beta is None else " and beta") + ")")
    if not np.all(np.isfinite(C)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(C))[0])
        names = ("CL", "CD", "CY", "Cl", "Cm", "Cn")
        raise ValueError(f"coefficient table {f}: {names[idx[-1]]} is {C[idx]} at alpha = "
                         f"{alpha[idx[0]]:.6g} rad" + ("" if beta is None else f", beta = {beta[idx[1]]:.6g} rad")
                         + "; every coefficient must be a finite number")
    return alpha, beta, C


_CACHE: dict[int, tuple[TableAero, CoefficientTable]] = {}


def coefficient_table(table: TableAero) -> CoefficientTable:
    """The (cached, validated) :class:`CoefficientTable` of ``table``."""
    hit = _CACHE.get(id(table))
    if hit is None or hit[0] is not table:
        hit = (table, CoefficientTable(table))
        _CACHE[id(table)] = hit
    return hit[1]





def tabulate(aero, aspect_ratio: float, alpha, file: str = "<tabulated>",
             outside: str = "clamp") -> TableAero:
    """Sample a coefficient model (e.g. :class:`~mavpin.description.types.AnalyticAero`) at the
    angles ``alpha`` [rad] (β = 0, zero rates) into a 1-D :class:`TableAero`."""
    from .coefficients import coefficients

    alpha = np.asarray(alpha, dtype=float)
    rows = [coefficients(aero, aspect_ratio, a, 0.0, 0.0, 0.0, 0.0) for a in alpha]
    C = np.array(rows, dtype=float)
    for a in (alpha, C):
        a.setflags(write=False)
    return TableAero(file, alpha, None, C, outside)


def write_table_csv(path, table: TableAero, comment: str = "") -> None:
    """Write a 1-D :class:`TableAero` in the CSV format of ``docs/vehicle-format.md``."""
    if table.beta is not None:
        raise ValueError("write_table_csv writes 1-D (alpha) tables only")
    lines = [f"# {c}" for c in comment.splitlines()] if comment else []
    lines.append("alpha,CL,CD,CY,Cl,Cm,Cn")
    for a, c in zip(table.alpha, table.coefficients):
        lines.append(",".join(f"{float(x):.17g}" for x in (a, *c)))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
__all__ = ["TableRangeWarning", "CoefficientTable", "coefficient_table", "hermite_weights", "tabulate",
           "write_table_csv"]
