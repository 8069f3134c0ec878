"""Aerodynamic coefficient models of a wing: ``(α, β, p̂, q̂, r̂) → (C_L, C_D, C_Y, C_l, C_m, C_n)``.

Angles, rates and signs are those of Beard & McLain, *Small Unmanned Aircraft* (2012), ch. 4
(B&M body axes ``x`` forward, ``y`` right, ``z`` down); :mod:`mavpin.aero.wing` converts from the
wing frame ``{wα'}`` (``x`` forward, ``y`` left, ``z`` up) and defines ``α``, ``β``, the wind axes
and the reference lengths. Rates are non-dimensional: ``p̂ = b p/(2 V_a)``, ``q̂ = c̄ q/(2 V_a)``,
``r̂ = b r/(2 V_a)`` with B&M body rates ``p, q, r``. All coefficients refer to the dynamic
pressure ``½ ρ V_a²`` of the full airspeed.

Analytic model (B&M eqs. 4.9–4.15, made smooth and global)
-----------------------------------------------------------
With ``M`` = ``blend_rate``, ``α₀`` = ``alpha_stall``, the logistic ``s(x) = (1 + tanh(x/2))/2``
and the pre-stall weight

    ``w(α) = s(M(α₀ − α)) · s(M(α₀ + α)) = 1 − σ(α)``

(B&M's sigmoid ``σ`` of eq. 4.10, rewritten so that it cannot overflow), and the chordwise
fraction of the dynamic pressure ``κ = cos²β``:

* ``C_L = κ [ w (C_L0 + C_Lα α) + (1 − w) · 2 sin α |sin α| cos α + C_Lq q̂ ]``
* ``C_D = C_D0 + κ [ w (C_L0 + C_Lα α)² / (π e AR) + (1 − w) C_D,plate sin²α + C_Dq q̂ ]``
* ``C_m = κ [ w (C_m0 + C_mα α) + C_mq q̂ ]``
* ``C_Y = C_Yβ β + C_Yp p̂ + C_Yr r̂``, ``C_l = C_lβ β + C_lp p̂ + C_lr r̂``, ``C_n = C_nβ β + C_np p̂ + C_nr r̂``.

Below stall this is B&M's linear lift and moment with induced drag from the aspect ratio ``AR``
and the Oswald factor ``e``; past stall it blends into flat-plate lift (B&M eq. 4.9's
``2 sign(α) sin²α cos α``, written without ``sign``) and flat-plate drag ``C_D,plate sin²α``
(so a plate at ``α = 90°`` has pure drag ``C_D0 + C_D,plate``). Differences from B&M, all chosen
so that the wrench is finite and differentiable for *every* airspeed and documented here:

1. the drag polar and the pitching moment are blended like the lift (B&M keep them unbounded
   quadratic/linear in ``α``); the flat-plate pitching moment about ``{wα'}`` is taken as zero
   (centre of pressure at the reference point);
2. the ``α``-dependent parts are weighted by ``κ = cos²β``: only the flow in the wing's ``x–z``
   plane makes lift (independence principle of swept-wing theory). At ``β = 0`` this is B&M's
   model exactly; it differs at ``O(β²)``, the order B&M's linear-in-``β`` model neglects. It
   makes the wrench continuous when the flow turns spanwise (``β → ±90°``), where ``α`` is
   undefined.

Smoothness: every term is C^∞ in ``α`` except the flat-plate lift, which is C¹ (its second
derivative jumps at ``α = 0`` and ``±π``, where its value and slope are zero). The model is
``2π``-periodic in ``α`` up to ``w(±π) ≲ e^{−M(π − α₀)}`` (< 1e−60 for the defaults;
:func:`validate_analytic` warns when it exceeds 2e−16, i.e. ``M(π − α₀) < 36``).

Tabulated model: :class:`mavpin.aero.table.CoefficientTable` (used here for
:class:`~mavpin.description.types.TableAero`).

Both models run on numpy and CasADi from one source (``mavpin.backend``).
"""
from __future__ import annotations

import math
import warnings

from ..backend import ops
from ..description.types import AnalyticAero, TableAero
from .table import coefficient_table

ANALYTIC_DEFAULTS = {
    "CL0": 0.0, "CL_q": 0.0, "CD0": 0.02, "oswald": 0.85, "CD_q": 0.0,
    "alpha_stall": 0.35, "blend_rate": 50.0, "CD_plate": 1.98,
    "Cm0": 0.0, "Cm_alpha": 0.0, "Cm_q": 0.0,
    "CY_beta": 0.0, "CY_p": 0.0, "CY_r": 0.0,
    "Cl_beta": 0.0, "Cl_p": 0.0, "Cl_r": 0.0,
    "Cn_beta": 0.0, "Cn_p": 0.0, "Cn_r": 0.0,
}
"""Defaults of ``docs/vehicle-format.md`` (``CL_alpha`` defaults to :func:`default_lift_slope`)."""

COEFFICIENT_NAMES = ("CL", "CD", "CY", "Cl", "Cm", "Cn")


def default_lift_slope(aspect_ratio: float) -> float:
    """``C_Lα = 2π AR / (2 + √(AR² + 4))`` [1/rad] (Helmbold/B&M eq. 4.13's finite-wing slope)."""
    return 2 * math.pi * aspect_ratio / (2 + math.sqrt(aspect_ratio**2 + 4))


def analytic_aero(aspect_ratio: float | None = None, **params: float) -> AnalyticAero:
    """An :class:`AnalyticAero` with every parameter present (defaults filled in, validated).

    ``CL_alpha`` defaults to :func:`default_lift_slope` of ``aspect_ratio`` (needed then).
    """
    unknown = sorted(set(params) - set(ANALYTIC_DEFAULTS) - {"CL_alpha"})
    if unknown:
        raise ValueError(f"analytic aero model: unknown parameter(s) {unknown}; known: "
                         f"{sorted([*ANALYTIC_DEFAULTS, 'CL_alpha'])}")
    full = dict(ANALYTIC_DEFAULTS)
    full.update(params)
    if "CL_alpha" not in full:
        if aspect_ratio is None:
            raise ValueError("analytic aero model: give CL_alpha or the aspect ratio to compute it")
        full["CL_alpha"] = default_lift_slope(aspect_ratio)
    aero = AnalyticAero(tuple((k, float(v)) for k, v in full.items()))
    validate_analytic(aero)
    return aero


def validate_analytic(aero: AnalyticAero, where: str = "analytic aero model") -> None:
    """Raise :class:`ValueError` for a missing, non-finite or out-of-range parameter."""
    p = dict(aero.params)
    missing = sorted((set(ANALYTIC_DEFAULTS) | {"CL_alpha"}) - set(p))
    if missing:
        raise ValueError(f"{where}: parameters {missing} are missing (use analytic_aero() to fill "
                         "in the defaults of docs/vehicle-format.md)")
    for k, v in p.items():
        if not math.isfinite(v):
            raise ValueError(f"{where}: {k} = {v!r} must be finite")
    rules = (("alpha_stall", 0.0 < p["alpha_stall"] < math.pi / 2, "in (0, π/2) rad"),
             ("blend_rate", p["blend_rate"] > 0, "> 0 per rad"),
             ("oswald", 0.0 < p["oswald"] <= 1.0, "in (0, 1]"),
             ("CD0", p["CD0"] >= 0, ">= 0"), ("CD_plate", p["CD_plate"] >= 0, ">= 0"))
    for k, ok, what in rules:
        if not ok:
            raise ValueError(f"{where}: {k} = {p[k]!r}; it must be {what}")
    seam = p["blend_rate"] * (math.pi - p["alpha_stall"])
    if seam < 36.0:
        warnings.warn(f"{where}: blend_rate·(π − alpha_stall) = {seam:.3g} < 36, so the pre-stall "
                      f"weight at α = ±180° is {math.exp(-seam):.1e}, not 0: the coefficients jump by "
                      "about that much across ±180° (raise blend_rate for a periodic model)",
                      UserWarning, stacklevel=3)


def logistic(x):
    """``s(x) = 1/(1 + e^{−x}) = (1 + tanh(x/2))/2`` (overflow-free on both backends)."""
    return 0.5 * (1.0 + ops(x).tanh(0.5 * x))


def prestall_weight(alpha, alpha_stall: float, blend_rate: float):
    """``w(α) = 1 − σ(α)`` of B&M eq. 4.10: ≈1 for ``|α| < α₀``, ≈0 past stall."""
    M = blend_rate
    return logistic(M * (alpha_stall - alpha)) * logistic(M * (alpha_stall + alpha))


def analytic_coefficients(aero: AnalyticAero, aspect_ratio: float, alpha, beta, p_hat, q_hat,
                          r_hat, cos2_beta=1.0):
    """``(C_L, C_D, C_Y, C_l, C_m, C_n)`` of the analytic model (see module docstring).

    alpha, beta [rad] (B&M definitions, see :mod:`mavpin.aero.wing`); p_hat, q_hat, r_hat the
    non-dimensional B&M body rates; cos2_beta the chordwise fraction ``κ`` of the dynamic
    pressure (``cos²β``; pass it from the airspeed components to keep it smooth). Returns a
    tuple of six backend scalars.
    """
    p = dict(aero.params)
    o = ops(alpha, beta, p_hat, q_hat, r_hat, cos2_beta)
    w = prestall_weight(alpha, p["alpha_stall"], p["blend_rate"])
    sa, ca_ = o.sin(alpha), o.cos(alpha)
    cl_lin = p["CL0"] + p["CL_alpha"] * alpha
    plate_lift = 2.0 * sa * o.fabs(sa) * ca_
    induced = cl_lin * cl_lin / (math.pi * p["oswald"] * aspect_ratio)
    CL = cos2_beta * (w * cl_lin + (1.0 - w) * plate_lift + p["CL_q"] * q_hat)
    CD = p["CD0"] + cos2_beta * (w * induced + (1.0 - w) * p["CD_plate"] * sa * sa + p["CD_q"] * q_hat)
    Cm = cos2_beta * (w * (p["Cm0"] + p["Cm_alpha"] * alpha) + p["Cm_q"] * q_hat)
    CY = p["CY_beta"] * beta + p["CY_p"] * p_hat + p["CY_r"] * r_hat
    Cl = p["Cl_beta"] * beta + p["Cl_p"] * p_hat + p["Cl_r"] * r_hat
    Cn = p["Cn_beta"] * beta + p["Cn_p"] * p_hat + p["Cn_r"] * r_hat
    return CL, CD, CY, Cl, Cm, Cn


def coefficients(aero: AnalyticAero | TableAero, aspect_ratio: float, alpha, beta, p_hat, q_hat,
                 r_hat, cos2_beta=1.0):
    """Coefficients of either model, ``(C_L, C_D, C_Y, C_l, C_m, C_n)``.

    A table gives its values at ``(α)`` or ``(α, β)`` as they are (no rate terms, no ``κ``
    weighting: the data say what they say); see :mod:`mavpin.aero.table` for the interpolant
    and what happens outside the table.
    """
    if isinstance(aero, AnalyticAero):
        return analytic_coefficients(aero, aspect_ratio, alpha, beta, p_hat, q_hat, r_hat, cos2_beta)
    if isinstance(aero, TableAero):
        return coefficient_table(aero)(alpha, beta)
    raise TypeError(f"unknown coefficient model {type(aero).__name__}; expected AnalyticAero or TableAero")


__all__ = [
    "ANALYTIC_DEFAULTS", "COEFFICIENT_NAMES", "default_lift_slope", "analytic_aero",
    "validate_analytic", "logistic", "prestall_weight", "analytic_coefficients", "coefficients",
]
