"""Explicit Runge–Kutta steps on the configuration Lie group (Runge–Kutta–Munthe-Kaas).

The state of a vehicle is ``(q, v)``: ``q`` lives on the configuration Lie group of the Pinocchio
model (SE(3) of the free flyer × SO(2) of continuous joints × ℝ of revolute/prismatic joints)
and ``v ∈ ℝ^nv`` is its body velocity (``docs/conventions.md``), so that ``q̇ = q ⊕ v`` in the
sense of ``pin.integrate`` (for the free flyer ``Ṫ_sb = T_sb [V_b]``, thesis f3). The velocity
part lives in a vector space.

One step from ``(q₀, v₀)`` is an ordinary explicit Runge–Kutta step of the *local* ODE in
tangent coordinates ``(u, w)`` around ``q₀``,

    ``q(t) = integrate(q₀, u(t))``,  ``v(t) = v₀ + w(t)``,
    ``u̇ = J(u)⁻¹ v``,  ``ẇ = a(q, v, t)``,  ``u(0) = w(0) = 0``,

where ``J(u) = ∂ integrate(q₀, u)/∂u`` (``pin.dIntegrate`` w.r.t. its second argument: for the
free flyer the right Jacobian ``dexp`` of SE(3), so ``J⁻¹ = dexp⁻¹`` — thesis §2.4, errata
E-lie-3). This is the RKMK construction (Munthe-Kaas 1999) with the exact ``dexp⁻¹``: because the
local ODE is smooth, the step keeps the classical order of the tableau (4 for RK4, 5(4) for
Dormand–Prince), and the quaternion stays on the unit sphere to rounding — no renormalisation
needed. At stage 1 ``u = 0`` and ``J = 1``.

Stages at ``c = 1`` are evaluated at the left limit of ``t + h`` (one ulp below): an input that
jumps exactly at the end of a step (a zero-order hold whose samples lie on the step grid) is
then constant over the step, and the step keeps its order. The FSAL acceleration is therefore a
left limit too; a caller with discontinuous inputs must not reuse it.

Error estimates of embedded pairs are tangent-space differences ``pin.difference(q_low, q)`` and
``v − v_low``, i.e. vectors in ``ℝ^nv × ℝ^nv`` (Pinocchio's LOCAL order, linear part first).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from .lie import dexp_inv_series
from .spatial import motion_from_pin, motion_to_pin

Acceleration = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
"""``accel(t, q, v) -> a = v̇`` (nv,): forward dynamics with the inputs at time ``t``."""


class StepFailed(ArithmeticError):
    """A step could not be taken (singular ``dexp``: a stage rotation of 2π)."""


@dataclass(frozen=True, slots=True)
class ButcherTableau:
    """An explicit Runge–Kutta method: nodes ``c``, matrix ``A`` (strictly lower), weights ``b``;
    ``b_low`` are the weights of the embedded lower-order solution (``None`` if not a pair).
    ``fsal``: the last stage is evaluated at the new state (first-same-as-last)."""

    name: str
    order: int
    c: tuple[float, ...]
    A: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    b_low: tuple[float, ...] | None = None
    fsal: bool = False

    @property
    def stages(self) -> int:
        return len(self.c)


RK4 = ButcherTableau(
    "rk4", 4, (0.0, 0.5, 0.5, 1.0),
    ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
    (1 / 6, 1 / 3, 1 / 3, 1 / 6))
"""Classical fourth-order Runge–Kutta."""

BUTCHER_RK5 = ButcherTableau(
    "butcher5", 5, (0.0, 1 / 4, 1 / 4, 1 / 2, 3 / 4, 1.0),
    ((), (1 / 4,), (1 / 8, 1 / 8), (0.0, -1 / 2, 1.0), (3 / 16, 0.0, 0.0, 9 / 16),
     (-3 / 7, 2 / 7, 12 / 7, -12 / 7, 8 / 7)),
    (7 / 90, 0.0, 32 / 90, 12 / 90, 32 / 90, 7 / 90))
"""Butcher's six-stage explicit Runge–Kutta method of order 5 (J. C. Butcher, *Numerical Methods
for Ordinary Differential Equations*, 2nd ed., Wiley 2008, §32)."""

DOPRI5 = ButcherTableau(
    "dopri5", 5, (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0),
    ((),
     (1 / 5,),
     (3 / 40, 9 / 40),
     (44 / 45, -56 / 15, 32 / 9),
     (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
     (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
     (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84)),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0),
    (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40),
    fsal=True)
"""Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner I, Table 5.2)."""


@dataclass(frozen=True, slots=True)
class Step:
    """Result of one step: new state, the acceleration there when the tableau is FSAL (else
    ``None``), the tangent-space error estimate ``(δq, δv)`` (2·nv,) of an embedded pair (else
    ``None``) and the number of acceleration evaluations made."""

    q: np.ndarray
    v: np.ndarray
    a_end: np.ndarray | None
    error: np.ndarray | None
    evaluations: int


def erk_step(model: pin.Model, tableau: ButcherTableau, accel: Acceleration, t: float,
             q0: np.ndarray, v0: np.ndarray, h: float, a0: np.ndarray | None = None,
             dexp_order: int | None = None) -> Step:
    """One RKMK step of size ``h`` [s] from ``(q₀, v₀)`` at time ``t`` (see module docstring).

    ``a0`` is the acceleration at ``(t, q₀, v₀)`` if already known (FSAL), saving one evaluation.
    ``dexp_order``: ``None`` (default) solves with the exact ``J(u) = pin.dIntegrate``; an integer
    applies :func:`mavpin.lie.dexp_inv_series` of that order to the free-flyer block instead (the
    other joints' ``J`` is 1), which keeps the tableau's order ``p`` when ``dexp_order ≥ p − 2``
    (needs a free-flyer root and one-degree-of-freedom joints).
    """
    nv = model.nv
    if dexp_order is not None:
        _check_series_model(model)
    ku: list[np.ndarray] = []
    kw: list[np.ndarray] = []
    evals = 0
    a = None
    for i in range(tableau.stages):
        row = tableau.A[i]
        if i == 0:
            if a0 is None:
                a0 = accel(t, q0, v0)
                evals += 1
            ku.append(v0)
            kw.append(a0)
            continue
        u = np.zeros(nv)
        w = np.zeros(nv)
        for aij, du, dw in zip(row, ku, kw):
            if aij != 0.0:
                u += (h * aij) * du
                w += (h * aij) * dw
        q = pin.integrate(model, q0, u)
        v = v0 + w
        a = accel(_stage_time(t, tableau.c[i], h), q, v)
        evals += 1
        if dexp_order is not None:
            ku.append(_dexp_inv_series(u, v, dexp_order))
            kw.append(a)
            continue
        J = pin.dIntegrate(model, q0, u, pin.ArgumentPosition.ARG1)
        try:
            ku.append(np.linalg.solve(J, v))
        except np.linalg.LinAlgError:
            raise StepFailed(f"dexp is singular at stage {i + 1} of the step at t = {t:.6g} s "
                             f"(the stage's rotation reached 2π: the state diverged or the step "
                             f"h = {h:.3g} s is far too large)") from None
        kw.append(a)
    q_new, v_new = _combine(model, q0, v0, h, tableau.b, ku, kw)
    error = None
    if tableau.b_low is not None:
        q_low, v_low = _combine(model, q0, v0, h, tableau.b_low, ku, kw)
        error = np.concatenate([pin.difference(model, q_low, q_new), v_new - v_low])
    a_end = a if tableau.fsal else None
    return Step(q_new, v_new, a_end, error, evals)


def _check_series_model(model: pin.Model) -> None:
    """Refuse a model for which the free-flyer ``dexp⁻¹`` series is not the whole ``J(u)⁻¹``."""
    kinds = [model.joints[j].shortname() for j in range(1, model.njoints)]
    if not kinds or kinds[0] != "JointModelFreeFlyer" or any(
            model.joints[j].nv != 1 for j in range(2, model.njoints)):
        raise ValueError(f"erk_step(dexp_order=...): the series needs a free-flyer root joint and "
                         f"one-degree-of-freedom joints after it; the model has {kinds}")


def _dexp_inv_series(u: np.ndarray, v: np.ndarray, order: int) -> np.ndarray:
    """``J(u)⁻¹ v`` with the free-flyer block by :func:`mavpin.lie.dexp_inv_series` (Pinocchio
    order converted to the thesis order and back); the joints' entries pass unchanged."""
    out = np.array(v, dtype=float)
    out[:6] = motion_to_pin(dexp_inv_series(motion_from_pin(u[:6]), motion_from_pin(v[:6]), order))
    return out


def _stage_time(t: float, c: float, h: float) -> float:
    """``t + c h``; for ``c = 1`` the left limit (one ulp below ``t + h``), so that the step covers
    ``[t, t + h)`` and an input that jumps at ``t + h`` (zero-order hold) is constant over it."""
    return float(np.nextafter(t + h, t)) if c == 1.0 else t + c * h


def _combine(model, q0, v0, h, weights, ku, kw):
    u = np.zeros(model.nv)
    w = np.zeros(model.nv)
    for bj, du, dw in zip(weights, ku, kw):
        if bj != 0.0:
            u += (h * bj) * du
            w += (h * bj) * dw
    return pin.integrate(model, q0, u), v0 + w


def error_norm(error: np.ndarray, scale: np.ndarray) -> float:
    """RMS of ``error / scale`` (Hairer, Nørsett & Wanner I, eq. 4.11)."""
    return float(np.sqrt(np.mean((error / scale) ** 2)))


__all__ = ["StepFailed", "Acceleration", "ButcherTableau", "RK4", "BUTCHER_RK5", "DOPRI5", "Step", "erk_step", "error_norm"]
