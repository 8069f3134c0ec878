"""The aerodynamic wrench of one wing at its frame ``{wα'}`` (thesis §3.2.1).

Thesis: ``A_α' = ½ ρ a_α v_eα² C_α'`` with ``C_α' = (c_l c̄, c_m c̄, c_n c̄, c_D, c_Y, c_L)``,
expressed in the wing's centre-of-mass frame ``{wα'}``; the thesis leaves the angles, the
wind-axes-to-wing-axes rotation and the coefficients open. mavpin fixes them as follows.

Frames and airspeed
-------------------
``{wα'}`` (``docs/conventions.md``): origin at the wing link's centre of mass, ``x`` forward along
the chord, ``y`` along the span to the **left**, ``z`` **up**. Beard & McLain (B&M) body axes are
``x`` forward, ``y`` right, ``z`` down, i.e. ``{wα'}`` turned by π about ``x``:
``(u, v, w)_B&M = (u, −v, −w)`` and ``(p, q, r)_B&M = (p, −q, −r)``.

The airspeed of ``{wα'}`` is its velocity relative to the air, ``v_a = v − w_wind = (u, v, w)`` in
``{wα'}`` (``V = (ω, v)`` the twist of ``{wα'}`` in ``{wα'}``, thesis order; ``w_wind`` the wind
velocity at the origin of ``{wα'}`` in ``{wα'}`` axes), ``V_a = ‖v_a‖`` (the thesis's ``v_e``).

* angle of attack ``α = atan2(−w, u) ∈ [−π, π]`` (B&M ``atan2(w, u)``): positive when the air comes
  from below the wing;
* sideslip ``β = asin(−v / V_a)`` (B&M ``asin(v/V_a)``): positive when the air comes from the right;
* non-dimensional rates ``p̂ = b p/(2V_a)``, ``q̂ = −c̄ q/(2V_a)``, ``r̂ = −b r/(2V_a)`` (B&M signs).

Wind axes and the rotation to wing axes
---------------------------------------
Drag acts along ``−x_W`` with ``x_W = v_a/V_a`` (against the airspeed); lift along
``e_L = (sin α, 0, cos α)`` — perpendicular to the airspeed in the wing's ``x–z`` plane, up for
``α = 0``; the side force along ``y_W = x_W × e_L`` (completing the triad, to the right for
``α = β = 0``). In ``{wα'}`` coordinates the wind axes ``(x_W, y_W, z_W = −e_L)`` are the columns of

    ``R_{wα',W} = [[cα cβ, −cα sβ, −sα], [−sβ, −cβ, 0], [−sα cβ, sα sβ, −cα]]``

(B&M's ``R_b^w`` transposed, rows 2 and 3 negated for ``{wα'}``), computed from the airspeed
components without trigonometry. The wrench at ``{wα'}``, thesis order ``(τ, f)``, is

    ``f = ½ρ a V_a² (−C_D x_W + C_L e_L + C_Y cos β · y_W)``,
    ``τ = ½ρ a V_a² (b C_l, −c̄ C_m, −b C_n)``

(roll, pitch, yaw moments about the B&M body axes, sign-flipped into ``{wα'}``). The side force
carries the weight ``cos β = s/V_a`` (``s`` the chordwise speed ``√(u² + w²)``), which makes it the
polynomial ``½ρa C_Y (u v, −s², v w)``: at ``β = 0`` it is B&M's ``½ρV_a²a C_Y``, and as the flow
turns spanwise it fades instead of flipping direction with ``y_W`` (which is undefined there).
Reference lengths are B&M's — span ``b`` for roll and yaw, chord ``c̄`` for pitch — so that coefficient values of the
literature apply unchanged; the thesis writes ``c̄`` for all three. Coefficients:
:mod:`mavpin.aero.coefficients`.

Zero airspeed and other degenerate flows
----------------------------------------
Divisions use the regularised speeds ``V_r = √(V_a² + ε²)`` and ``s_r = √(u² + w² + ε²)``
(``ε`` = :data:`AIRSPEED_EPS`; relative change of the wrench ``≲ ε²/V_a²``: 1e−8 at 1 cm/s, 1e−14
at 10 m/s; both paths of the conformance tests use the same formula). The
dynamic pressure uses the exact ``V_a²``, so the wrench goes to zero like ``V_a²`` (values and
first derivatives finite and continuous at ``V_a = 0``). ``α`` is evaluated as ``atan2(−w, 1)``
when the chordwise speed is below ``ε`` (where the analytic model's ``α``-terms carry the weight
``cos²β ≈ 0``), so CasADi's derivatives stay finite. Only a *table* model sees ``α`` jump when the
flow is exactly spanwise (``u = w = 0``, ``β = ±90°``), a flow in which ``α`` has no meaning.
"""
from __future__ import annotations

import math

from ..backend import NUMPY, ops
from ..description.types import AnalyticAero, TableAero, Wing
from .coefficients import coefficients, validate_analytic
from .table import coefficient_table

AIRSPEED_EPS = 1e-6
"""Regularisation speed ``ε`` [m/s] of the airspeed divisions (see module docstring)."""


def validate_wing(wing: Wing) -> Wing:
    """Raise :class:`ValueError` for a non-positive or non-finite area, chord or span, or a bad model."""
    for key, unit in (("area", "m²"), ("chord", "m"), ("span", "m")):
        val = getattr(wing, key)
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ValueError(f"wing {wing.name!r} (link {wing.link_name!r}): {key} = {val!r} {unit}; "
                             "it must be a finite number > 0")
    if isinstance(wing.aero, AnalyticAero):
        validate_analytic(wing.aero, f"wing {wing.name!r} analytic model")
    elif isinstance(wing.aero, TableAero):
        coefficient_table(wing.aero)  # validates
    else:
        raise ValueError(f"wing {wing.name!r}: unknown coefficient model {type(wing.aero).__name__}")
    return wing


def _split(o, V, wind):
    V = V if o is not NUMPY else o.to_vector(V)
    if o is NUMPY and V.shape != (6,):
        raise ValueError(f"wing twist V must be a 6-vector (ω, v) [rad/s, m/s], got shape {V.shape}")
    omega, vel = V[0:3], V[3:6]
    if wind is not None:
        vel = vel - (o.to_vector(wind) if o is NUMPY else wind)
    return omega, vel


def air_data(V, wind=None, eps: float = AIRSPEED_EPS) -> dict:
    """Airspeed, angles and wind axes of a frame with twist ``V = (ω, v)`` in it (thesis order).

    wind: air velocity (3,) [m/s] at the frame's origin in its axes (``None``: calm). Returns a
    dict: ``v_a`` (3,) [m/s], ``airspeed2`` ``V_a²`` [m²/s²], ``alpha``, ``beta`` [rad],
    ``cos2_beta``, ``x_W``, ``y_W``, ``e_L`` (3,) unit vectors of the wind axes (module docstring),
    and ``rates`` the B&M body rates ``(p, q, r)`` [rad/s].
    """
    o = ops(V, wind)
    omega, va = _split(o, V, wind)
    u, v, w = va[0], va[1], va[2]
    s2 = u * u + w * w
    V2 = s2 + v * v
    e2 = eps * eps
    Vr = o.sqrt(V2 + e2)
    sr = o.sqrt(s2 + e2)
    alpha = o.arctan2(-w, o.if_else(s2 > e2, u, 1.0))
    beta = o.arcsin(-v / Vr)
    return {
        "v_a": va, "airspeed2": V2, "alpha": alpha, "beta": beta, "cos2_beta": s2 / (Vr * Vr),
        "x_W": va / Vr, "e_L": o.vec(-w, 0.0, u) / sr,
        "y_W": o.vec(u * v, -s2, v * w) / (Vr * sr), "side": o.vec(u * v, -s2, v * w),
        "rates": (omega[0], -omega[1], -omega[2]), "Vr": Vr,
    }


def wind_to_wing_rotation(V, wind=None, eps: float = AIRSPEED_EPS):
    """``R_{wα',W}`` (3×3): columns ``x_W, y_W, z_W`` of the wind axes in ``{wα'}`` (module docstring)."""
    d = air_data(V, wind, eps)
    o = ops(V, wind)
    return o.hcat([d["x_W"], d["y_W"], -d["e_L"]])


def _coefficients(wing: Wing, d: dict):
    p, q, r = d["rates"]
    k = 0.5 / d["Vr"]
    return coefficients(wing.aero, wing.aspect_ratio, d["alpha"], d["beta"], wing.span * p * k,
                        wing.chord * q * k, wing.span * r * k, d["cos2_beta"])


def wing_coefficients(wing: Wing, V, wind=None, eps: float = AIRSPEED_EPS):
    """``(C_L, C_D, C_Y, C_l, C_m, C_n)`` of ``wing`` for twist ``V`` of ``{wα'}`` and ``wind``."""
    return _coefficients(wing, air_data(V, wind, eps))


def wing_wrench(wing: Wing, V, wind=None, *, air_density: float, eps: float = AIRSPEED_EPS):
    """Aerodynamic wrench ``A_α'`` of ``wing`` at ``{wα'}``, in ``{wα'}``, thesis order ``(τ, f)``
    [N·m, N] (thesis §3.2.1, module docstring).

    V : twist ``(ω, v)`` of ``{wα'}`` in ``{wα'}`` [rad/s, m/s]; wind : air velocity (3,) at the
    origin of ``{wα'}`` in ``{wα'}`` axes [m/s] or ``None``; air_density ``ρ`` [kg/m³].
    numpy (6,) in → numpy (6,) out; CasADi in → CasADi (6, 1).
    """
    o = ops(V, wind)
    d = air_data(V, wind, eps)
    CL, CD, CY, Cl, Cm, Cn = _coefficients(wing, d)
    qa = 0.5 * air_density * wing.area * d["airspeed2"]
    force = qa * (CL * d["e_L"] - CD * d["x_W"]) + (0.5 * air_density * wing.area * CY) * d["side"]
    moment = qa * o.vec(wing.span * Cl, -wing.chord * Cm, -wing.span * Cn)
    return o.vec(moment, force)


def wing_wrench_in_slipstream(wing: Wing, V, wind=None, slipstream=None, *, air_density: float,
                              eps: float = AIRSPEED_EPS):
    """:func:`wing_wrench` of a wing whose span fraction ``f = wing.slipstream_fraction`` lies in a
    rotor's slipstream: ``(1 − f) A(V, w) + f A(V, w + u_s)``, with ``u_s`` (3,) [m/s] the
    slipstream's air velocity at ``{wα'}`` in its axes (``None``: no slipstream, the plain wrench).
    The slipstream part is evaluated at the wing frame like the rest (strip theory with one strip
    per part); ``u_s`` comes from :func:`mavpin.aero.rotor.slipstream_velocity`."""
    if slipstream is None or not wing.slipstream_fraction:
        return wing_wrench(wing, V, wind, air_density=air_density, eps=eps)
    f = wing.slipstream_fraction
    washed = slipstream if wind is None else wind + slipstream
    return ((1.0 - f) * wing_wrench(wing, V, wind, air_density=air_density, eps=eps)
            + f * wing_wrench(wing, V, washed, air_density=air_density, eps=eps))


__all__ = ["AIRSPEED_EPS", "validate_wing", "air_data", "wind_to_wing_rotation", "wing_coefficients",
           "wing_wrench", "wing_wrench_in_slipstream"]
