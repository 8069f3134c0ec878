"""The thin seam between numpy and CasADi.

The closed-form mathematics of mavpin (Lie operators, dynamics, aerodynamics) is written
once, against the small set of operations below, and runs unchanged on numpy arrays and on
CasADi ``SX``/``MX`` symbols (and ``DM`` numbers). ``ops(*args)`` returns the namespace that
fits its arguments: :data:`NUMPY` when every argument is a plain number or numpy array,
:data:`CASADI` as soon as one of them is a CasADi type.

Conventions of the seam
-----------------------
* Vectors are 1-D ``(n,)`` numpy arrays or ``(n, 1)`` CasADi columns. Use :meth:`vec` to build
  a vector from scalars or sub-vectors, never ``np.array([...])`` on possibly symbolic entries.
* Matrices are built from rows of blocks with :meth:`block`, from scalars with :meth:`mat`.
* ``A @ x`` works on both backends; so do ``+ - *`` (elementwise with scalars) and ``.T``.
* Element ``i`` of a vector is ``x[i]`` on both backends; a slice ``x[a:b]`` is a vector.
* Branches on a *value* use :meth:`if_else` (symbolic-safe), never a Python ``if``.
"""
from __future__ import annotations

from typing import Any, Sequence

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_symbolic(x: Any) -> bool:
    """True if ``x`` is a CasADi SX/MX/DM object."""
    return isinstance(x, _CASADI_TYPES)


class _Numpy:
    """numpy implementation of the seam (float64, 1-D vectors)."""

    name = "numpy"
    pi = np.pi

    # construction -----------------------------------------------------------------
    @staticmethod
    def vec(*parts) -> np.ndarray:
        """Concatenate scalars and vectors into one 1-D vector."""
        return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)).ravel() for p in parts])

    @staticmethod
    def mat(rows: Sequence[Sequence[Any]]) -> np.ndarray:
        """Matrix from a list of rows of scalars."""
        return np.array(rows, dtype=float)

    @staticmethod
    def block(rows: Sequence[Sequence[Any]]) -> np.ndarray:
        """Matrix from a list of rows of matrix blocks (np.block)."""
        return np.concatenate([np.concatenate([np.asarray(b, dtype=float) for b in r], axis=1)
                               for r in rows], axis=0)

    @staticmethod
    def zeros(n: int, m: int | None = None) -> np.ndarray:
        return np.zeros(n) if m is None else np.zeros((n, m))

    @staticmethod
    def eye(n: int) -> np.ndarray:
        return np.eye(n)

    @staticmethod
    def hcat(cols: Sequence[Any]) -> np.ndarray:
        """Matrix whose columns are the given vectors (or horizontally stacked matrices)."""
        return np.column_stack([np.asarray(c, dtype=float) for c in cols])

    @staticmethod
    def vcat(parts: Sequence[Any]) -> np.ndarray:
        """Vertical concatenation of matrices (2-D) or of vectors (1-D result)."""
        parts = [np.asarray(p, dtype=float) for p in parts]
        if all(p.ndim <= 1 for p in parts):
            return np.concatenate([np.atleast_1d(p) for p in parts])
        return np.vstack(parts)

    @staticmethod
    def outer(a, b) -> np.ndarray:
        return np.outer(a, b)

    @staticmethod
    def clip(x, lo, hi):
        return np.clip(x, lo, hi)

    # linear algebra -----------------------------------------------------------------
    @staticmethod
    def dot(a, b):
        return float(np.dot(a, b)) if np.ndim(a) == 1 else np.dot(a, b)

    @staticmethod
    def cross(a, b) -> np.ndarray:
        return np.cross(a, b)

    @staticmethod
    def norm(a):
        return float(np.linalg.norm(a))

    @staticmethod
    def sumsqr(a):
        return float(np.dot(np.ravel(a), np.ravel(a)))

    @staticmethod
    def solve(A, b):
        return np.linalg.solve(A, b)

    @staticmethod
    def solve_spd(A, b):
        """``A⁻¹ b`` for a symmetric positive-definite ``A`` (a spatial or articulated inertia)."""
        return np.linalg.solve(A, b)

    @staticmethod
    def trace(A):
        return float(np.trace(A))

    @staticmethod
    def diag(v) -> np.ndarray:
        return np.diag(np.asarray(v, dtype=float))

    # control flow -------------------------------------------------------------------
    @staticmethod
    def if_else(cond, a, b):
        """Elementwise select; both branches are evaluated (keep them finite)."""
        return np.where(cond, a, b) if np.ndim(a) or np.ndim(b) else (a if cond else b)

    @staticmethod
    def to_vector(x) -> np.ndarray:
        return np.asarray(x, dtype=float).ravel()


def _on_matrices(fn):
    """The CasADi operation ``fn`` with every argument passed through :func:`lift` first."""
    return staticmethod(lambda *args: fn(*[lift(CASADI, a) for a in args]))


class _Casadi:
    """CasADi implementation of the seam (SX, MX or DM; vectors are columns)."""

    name = "casadi"
    pi = np.pi

    @staticmethod
    def vec(*parts):
        return ca.vertcat(*[ca.vec(p) if hasattr(p, "shape") and len(getattr(p, "shape", ())) else p
                            for p in parts])

    @staticmethod
    def mat(rows):
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])

    @staticmethod
    def block(rows):
        return ca.vertcat(*[ca.horzcat(*[lift(CASADI, b) for b in r]) for r in rows])

    @staticmethod
    def zeros(n, m=None):
        return ca.DM.zeros(n, 1 if m is None else m)

    @staticmethod
    def eye(n):
        return ca.DM.eye(n)

    @staticmethod
    def hcat(cols):
        return ca.horzcat(*[lift(CASADI, c) for c in cols])

    @staticmethod
    def vcat(parts):
        return ca.vertcat(*[lift(CASADI, p) for p in parts])

    @staticmethod
    def clip(x, lo, hi):
        return ca.fmin(ca.fmax(x, lo), hi)

    # linear algebra on matrices (numpy constants lifted, 1-D vectors as columns)
    dot = _on_matrices(ca.dot)
    cross = _on_matrices(ca.cross)
    norm = _on_matrices(ca.norm_2)
    sumsqr = _on_matrices(ca.sumsqr)
    solve = _on_matrices(ca.solve)
    trace = _on_matrices(ca.trace)
    diag = _on_matrices(ca.diag)
    outer = staticmethod(lambda a, b: lift(CASADI, a) @ lift(CASADI, b).T)
    to_vector = _on_matrices(ca.vec)

    @staticmethod
    def if_else(cond, a, b):
        return ca.if_else(cond, a, b)

    @staticmethod
    def solve_spd(A, b):
        """``A⁻¹ b`` for a symmetric positive-definite ``A`` (a spatial or articulated inertia).

        On ``SX`` the LDLᵀ factorisation is written out (no pivoting: valid for SPD ``A``; it
        reads the lower triangle only): about 0.4× the instructions of ``ca.solve``'s symbolic
        QR for a 6×6 and 0.75× in its Hessians, which dominate the optimal-control stage code
        of vehicles with joints. ``MX`` and numbers go to ``ca.solve``.
        """
        A, b = lift(CASADI, A), lift(CASADI, b)
        if not (isinstance(A, ca.SX) or isinstance(b, ca.SX)) or isinstance(A, ca.MX) or isinstance(b, ca.MX):
            return ca.solve(A, b)
        A, b = ca.SX(A), ca.SX(b)
        n = A.shape[0]
        L = [[None] * n for _ in range(n)]
        D = [None] * n
        for j in range(n):
            d = A[j, j]
            for k in range(j):
                d = d - L[j][k] * L[j][k] * D[k]
            D[j] = d
            for i in range(j + 1, n):
                s = A[i, j]
                for k in range(j):
                    s = s - L[i][k] * L[j][k] * D[k]
                L[i][j] = s / d
        cols = []
        for c in range(b.shape[1]):
            y = [None] * n
            for i in range(n):  # L y = b
                s = b[i, c]
                for k in range(i):
                    s = s - L[i][k] * y[k]
                y[i] = s
            x = [None] * n
            for i in reversed(range(n)):  # D Lᵀ x = y
                s = y[i] / D[i]
                for k in range(i + 1, n):
                    s = s - L[k][i] * x[k]
                x[i] = s
            cols.append(ca.vertcat(*x))
        return ca.horzcat(*cols)



_ELEMENTWISE = {  # name on the seam: (numpy, CasADi)
    "sin": (np.sin, ca.sin), "cos": (np.cos, ca.cos), "tan": (np.tan, ca.tan),
    "exp": (np.exp, ca.exp), "log": (np.log, ca.log), "sqrt": (np.sqrt, ca.sqrt),
    "fabs": (np.abs, ca.fabs), "tanh": (np.tanh, ca.tanh), "arctan2": (np.arctan2, ca.atan2),
    "arcsin": (np.arcsin, ca.asin), "arccos": (np.arccos, ca.acos), "sign": (np.sign, ca.sign),
    "fmin": (np.minimum, ca.fmin), "fmax": (np.maximum, ca.fmax),
}
"""The elementwise maths of the seam, one row per operation: the two backends side by side."""
for _name, (_np_fn, _ca_fn) in _ELEMENTWISE.items():
    setattr(_Numpy, _name, staticmethod(_np_fn))
    setattr(_Casadi, _name, staticmethod(_ca_fn))

NUMPY = _Numpy()
CASADI = _Casadi()


def lift(o, x: Any):
    """A constant (number, list or numpy array) as a value of backend ``o``.

    :data:`NUMPY`: a float numpy array (no copy if ``x`` already is one). :data:`CASADI`: CasADi
    values pass through unchanged; anything else becomes a ``DM``, 1-D vectors as columns and
    2-D arrays as matrices. The one place where the closed form turns its numeric parameters
    into backend values (``lie``, the dynamics and the aerodynamic hooks call it).
    """
    if o is NUMPY:
        return np.asarray(x, dtype=float)
    if is_symbolic(x):
        return x
    a = np.asarray(x, dtype=float)
    return ca.DM(a.reshape(-1, 1) if a.ndim <= 1 else a)


def ops(*args: Any):
    """The backend namespace for ``args``: :data:`CASADI` if any is a CasADi type, else :data:`NUMPY`.

    Nested lists and tuples are searched one level deep.
    """
    for a in args:
        if is_symbolic(a):
            return CASADI
        if isinstance(a, (list, tuple)) and any(is_symbolic(b) for b in a):
            return CASADI
    return NUMPY


def as_numpy(x: Any) -> np.ndarray:
    """Evaluate a CasADi DM (or pass a numpy value) as a float numpy array, columns flattened."""
    if isinstance(x, ca.DM):
        a = np.array(x.full(), dtype=float)
        return a.ravel() if 1 in a.shape else a
    return np.asarray(x, dtype=float)
