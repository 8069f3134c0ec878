"""The one boundary between the thesis ordering and Pinocchio's ordering of spatial quantities.

=================  ==============================  ==================================
quantity           thesis / :mod:`mavpin.lie`      Pinocchio
=================  ==============================  ==================================
twist              ``V = (ω, v)`` angular first    ``pin.Motion``: ``(v, ω)``
wrench             ``F = (τ, f)`` moment first     ``pin.Force``: ``(f, τ)``
spatial inertia    angular block first (6×6)       ``pin.Inertia``, linear block first
pose               4×4 ``T_ab`` (numpy)            ``pin.SE3`` ``aMb``
=================  ==============================  ==================================

Units are SI throughout ([rad/s, m/s], [N·m, N], [kg, m, kg·m²]). The frame of a quantity is
never changed here, only the order of its components, so the power ``Fᵀ V`` is invariant.
Vector conversions are backend-generic (numpy in → numpy out, CasADi in → CasADi out); the
``pin.*`` objects are numpy only. See ``docs/conventions.md``.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from mavpin.backend import ops

__all__ = [
    "motion_to_pin", "motion_from_pin", "motions_from_pin", "force_to_pin", "force_from_pin",
    "inertia_to_pin", "inertia_from_pin", "se3_to_matrix", "se3_from_matrix",
    "operator_to_pin", "operator_from_pin",
]

_TOL = 1e-9  # structural tolerance for inertia and rotation checks (relative)


def _swap_halves(x, what: str):
    """``(a, b) → (b, a)`` for a 6-vector (numpy 1-D, or CasADi column)."""
    o = ops(x)
    if o.name == "numpy":
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (6,):
            raise ValueError(f"{what}: expected a 6-vector, got shape {x.shape}")
    elif x.numel() != 6:
        raise ValueError(f"{what}: expected a 6-vector, got shape {x.shape}")
    return o.vec(x[3:6], x[0:3])


def _half_swap(name: str, argument: str, pin_type, doc: str):
    """One of the four vector conversions below: :func:`_swap_halves`, and for ``pin_type``
    objects (``pin.Motion``, ``pin.Force``; numpy) their ``(angular, linear)`` parts."""
    def convert(x):
        if pin_type is not None and isinstance(x, pin_type):
            return np.concatenate([x.angular, x.linear])
        return _swap_halves(x, f"{name}({argument})")

    convert.__name__ = convert.__qualname__ = name
    convert.__doc__ = doc
    return convert


motion_to_pin = _half_swap("motion_to_pin", "V", None, """Twist ``V = (ω, v)`` (thesis) → 6-vector
    ``(v, ω)`` in Pinocchio order (same frame).""")
motion_from_pin = _half_swap("motion_from_pin", "v6", pin.Motion, """Pinocchio ``(v, ω)`` 6-vector or
    ``pin.Motion`` → twist ``V = (ω, v)`` (thesis order).""")
force_to_pin = _half_swap("force_to_pin", "F", None, """Wrench ``F = (τ, f)`` (thesis) → 6-vector
    ``(f, τ)`` in Pinocchio order (same frame).""")
force_from_pin = _half_swap("force_from_pin", "f6", pin.Force, """Pinocchio ``(f, τ)`` 6-vector or
    ``pin.Force`` → wrench ``F = (τ, f)`` (thesis order).""")


def motions_from_pin(X):
    """:func:`motion_from_pin` of a stack: numpy array (…, 6) of Pinocchio ``(v, ω)`` → (…, 6)
    twists ``(ω, v)`` (thesis order)."""
    X = np.asarray(X, dtype=float)
    if X.shape[-1:] != (6,):
        raise ValueError(f"motions_from_pin(X): expected a last axis of 6, got shape {X.shape}")
    return np.concatenate([X[..., 3:6], X[..., 0:3]], axis=-1)


def operator_to_pin(A):
    """A 6×6 operator on twists or wrenches (``Ad_T``, ``ad_V``, ``G``, a Jacobian) in thesis
    order → the same operator in Pinocchio order: both row and column halves swapped.
    """
    o = ops(A)
    if o.name == "numpy":
        A = np.asarray(A, dtype=float)
    if A.shape != (6, 6):
        raise ValueError(f"operator_to_pin(A): expected a 6x6 matrix, got shape {A.shape}")
    return o.block([[A[3:6, 3:6], A[3:6, 0:3]], [A[0:3, 3:6], A[0:3, 0:3]]])


def operator_from_pin(A):
    """Inverse of :func:`operator_to_pin` (the half swap is its own inverse)."""
    return operator_to_pin(A)


def inertia_from_pin(inertia: pin.Inertia) -> np.ndarray:
    """``pin.Inertia`` → spatial inertia ``G`` (6×6, thesis order, about the frame origin)."""
    if not isinstance(inertia, pin.Inertia):
        raise TypeError(f"inertia_from_pin: expected pin.Inertia, got {type(inertia).__name__}")
    return operator_from_pin(np.asarray(inertia.matrix(), dtype=float))


def inertia_to_pin(G) -> pin.Inertia:
    """Spatial inertia ``G`` (6×6, thesis order ``[[I_o, m[c]], [−m[c], m·1]]``) → ``pin.Inertia``.

    Raises ``ValueError`` if ``G`` is not symmetric, its linear block is not ``m·1`` with
    ``m > 0``, or its coupling block is not ``m[c]`` for a skew-symmetric ``[c]``.
    """
    G = np.asarray(G, dtype=float)
    if G.shape != (6, 6):
        raise ValueError(f"inertia_to_pin(G): expected a 6x6 matrix, got shape {G.shape}")
    scale = max(1.0, float(np.abs(G).max()))
    m = float(G[3, 3])
    if not m > 0:
        raise ValueError(f"inertia_to_pin(G): mass G[3,3] = {m} must be > 0")
    if np.abs(G - G.T).max() > _TOL * scale:
        raise ValueError("inertia_to_pin(G): G is not symmetric")
    if np.abs(G[3:6, 3:6] - m * np.eye(3)).max() > _TOL * scale:
        raise ValueError(f"inertia_to_pin(G): linear block G[3:6,3:6] must be m*1 with m = {m}, "
                         f"got {G[3:6, 3:6].tolist()}")
    mC = G[0:3, 3:6]
    if np.abs(mC + mC.T).max() > _TOL * scale:
        raise ValueError(f"inertia_to_pin(G): coupling block G[0:3,3:6] must be m[c] "
                         f"(skew-symmetric), got {mC.tolist()}")
    C = 0.5 * (mC - mC.T) / m
    com = np.array([C[2, 1], C[0, 2], C[1, 0]])
    I_com = G[0:3, 0:3] + m * (C @ C)
    return pin.Inertia(m, com, 0.5 * (I_com + I_com.T))


def se3_to_matrix(M: pin.SE3) -> np.ndarray:
    """``pin.SE3`` ``aMb`` → 4×4 homogeneous matrix ``T_ab`` (numpy)."""
    if not isinstance(M, pin.SE3):
        raise TypeError(f"se3_to_matrix: expected pin.SE3, got {type(M).__name__}")
    return np.array(M.homogeneous, dtype=float)


def se3_from_matrix(T) -> pin.SE3:
    """4×4 homogeneous matrix ``T_ab`` → ``pin.SE3`` ``aMb``.

    Raises ``ValueError`` unless the last row is ``(0, 0, 0, 1)`` and the rotation block is
    orthonormal with determinant +1 (to 1e−9).
    """
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"se3_from_matrix(T): expected a 4x4 matrix, got shape {T.shape}")
    if np.abs(T[3] - [0.0, 0.0, 0.0, 1.0]).max() > _TOL:
        raise ValueError(f"se3_from_matrix(T): last row must be (0, 0, 0, 1), got {T[3].tolist()}")
    R = T[0:3, 0:3]
    if np.abs(R.T @ R - np.eye(3)).max() > _TOL or np.linalg.det(R) < 0:
        raise ValueError(f"se3_from_matrix(T): T[0:3,0:3] is not a rotation matrix: {R.tolist()}")
    return pin.SE3(R.copy(), T[0:3, 3].copy())
