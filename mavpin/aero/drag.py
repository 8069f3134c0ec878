"""Body drag ``D_b`` of a link (thesis eq. 3.1.7's drag term), linear and quadratic per axis.

The thesis leaves ``D_b`` as "a nonlinear function of the body velocity, obtained from
experiments"; the vehicle format (``<mavpin:body_drag>``) makes it, in the **link frame** at the
link origin, per axis ``j``:

    ``f_j = −(k1_j v_a,j + k2_j |v_a,j| v_a,j)``,     ``τ_j = −(c1_j ω_j + c2_j |ω_j| ω_j)``,

with ``v_a = v − w_wind`` the link's airspeed (its velocity relative to the air, both in link
axes) and ``ω`` its angular velocity (the air does not rotate). ``k1 = linear`` [N·s/m],
``k2 = quadratic`` [N·s²/m²], ``c1 = angular_linear`` [N·m·s/rad], ``c2 = angular_quadratic``
[N·m·s²/rad²], all ``≥ 0``, so the drag never does positive work: ``Fᵀ V_a ≤ 0``.
``|x| x`` is C¹ (derivative ``2|x|``), which CasADi differentiates exactly.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..backend import NUMPY, ops
from ..description.types import BodyDrag


def validate_body_drag(drag: BodyDrag) -> BodyDrag:
    """Raise :class:`ValueError` unless every coefficient is a finite, non-negative 3-vector."""
    for key in ("linear", "quadratic", "angular_linear", "angular_quadratic"):
        c = np.asarray(getattr(drag, key), dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0):
            raise ValueError(f"body drag of link {drag.link_name!r}: {key} = {c.tolist()}; it must be "
                             "three finite numbers >= 0 (per link axis)")
    return drag


def _c(o, x):
    x = np.asarray(x, dtype=float)
    return x if o is NUMPY else ca.DM(x)


def body_drag_wrench(drag: BodyDrag, V, wind=None):
    """Drag wrench on the link at its origin, in its frame, thesis order ``(τ, f)`` [N·m, N].

    V : twist ``(ω, v)`` of the link frame in the link frame [rad/s, m/s] (thesis order);
    wind : air velocity (3,) [m/s] at the link origin in link axes, or ``None``.
    """
    o = ops(V, wind)
    if o is NUMPY:
        V = np.asarray(V, dtype=float).ravel()
        if V.shape != (6,):
            raise ValueError(f"body drag of {drag.link_name!r}: twist must be a 6-vector, got {V.shape}")
    omega, va = V[0:3], V[3:6]
    if wind is not None:
        va = va - (np.asarray(wind, dtype=float).ravel() if o is NUMPY else wind)
    f = -(_c(o, drag.linear) * va + _c(o, drag.quadratic) * o.fabs(va) * va)
    tau = -(_c(o, drag.angular_linear) * omega + _c(o, drag.angular_quadratic) * o.fabs(omega) * omega)
    return o.vec(tau, f)


def is_active(drag: BodyDrag) -> bool:
    """False when every coefficient is zero (the link feels no drag)."""
    return any(math.fsum(np.abs(getattr(drag, k))) > 0
               for k in ("linear", "quadratic", "angular_linear", "angular_quadratic"))


__all__ = ["validate_body_drag", "body_drag_wrench", "is_active"]
