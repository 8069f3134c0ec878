"""Rotors in moving air: thrust, torque and power that depend on the flow at the hub.

The thesis's rotor (eq. 3.1.5) makes the wrench ``C_i θ̇²`` whatever the air does: in forward
flight or climb it hands out thrust at no cost in power. Each rotor of a vehicle file chooses one
of three models (``RotorFlow.model``, ``docs/aerodynamics.md``):

``static``
    the thesis's ``T = k_T θ̇²``, ``Q = k_Q θ̇²`` (default for user files).
``momentum``
    momentum theory of the rotor disc with Glauert's relation for oblique flow, closed by a linear
    blade element, calibrated to ``k_T``, ``k_Q`` in still air (below).
``table``
    a propeller's ``C_T(J)``, ``C_P(J)`` against the advance ratio ``J = V_c/(n D)`` (CSV, as
    propeller data is published), PCHIP-interpolated like the wing tables, normalised by its
    values at ``J = 0`` so that in still air it is the static rotor exactly.

Any model may add the in-plane *rotor drag* ``f = −c θ̇ v_∥`` at the hub (``RotorFlow.rotor_drag``).
A wing may sit in a ``momentum`` rotor's slipstream (:func:`slipstream_velocity`, the far-wake
``−2 v_i n``, over a fraction of its span: :func:`mavpin.aero.wing.wing_wrench_in_slipstream`).

Frames and symbols
------------------
``{ri}`` is the rotor frame (``docs/conventions.md``); ``V_r = (ω, v)`` its twist in itself (thesis
order); ``w_r`` the wind at its origin in its axes. The hub's velocity relative to the air is
``v_rel = v − w_r``. With ``k_T = ‖K_l r‖`` and the unit thrust direction ``n = ε K_l r / k_T``
(thesis symbols of eq. 3.1.5), the **axial speed** ``V_c = n · v_rel`` (positive in climb: the disc
moves along its thrust, the air comes in through the front) and the **in-plane airspeed**
``v_∥ = v_rel − V_c n``, ``V_p = ‖v_∥‖``. ``Ω = θ̇ ≥ 0`` is the rotor speed [rad/s], ``A = π R²``
the disc area, ``ρ`` the air density. The wrench at ``{ri}`` is

    ``τ = −K_d r · Q / k_Q``,   ``f = n T − c Ω v_∥``      (``k_Q = ‖K_d r‖``)

which is ``C_i θ̇²`` itself when ``T = k_T Ω²``, ``Q = k_Q Ω²`` and ``c = 0``.

Momentum model
--------------
Blade element (linear lift, uniform inflow): ``T = a₁ Ω² − a₂ Ω (V_c + v_i)``; momentum
(Glauert): ``T = 2 ρ A v_i U``, ``U = √((V_c + v_i)² + V_p² + g + ε²)``. The constants come from
the file: the zero-thrust advance per radian is ``a₁/a₂ = pitch / 2π`` and in hover
(``V_c = V_p = 0``) the induced velocity is ``v_h = β Ω``, ``β = √(k_T / (2ρA))``, so
``a₂ = k_T / (pitch/2π − β)``, ``a₁ = k_T + a₂ β`` — then ``T = k_T Ω²`` in still air exactly. The
shaft power is ``P = Q Ω = T (V_c + v_i) + P₀`` — axial ``T V_c``, induced ``T v_i`` and profile
``P₀ = c₀ Ω (Ω² + K V_p²/R²)`` (``K`` = ``profile_factor``, the classical ``1 + K μ²`` growth with
the in-plane advance ratio ``μ = V_p / (ΩR)``; its torque ``c₀ K V_p²/R²`` does not vanish for a
stopped rotor in edgewise flow, a small artefact — 4·10⁻⁵ N·m at 10 m/s for the bundled rotors —
kept because fading it out near ``Ω = 0`` makes the minimum-power trims that stop rotors stiff),
with ``c₀ = k_Q − k_T β`` so that ``Q = k_Q Ω²`` in
still air. ``c₀ ≥ 0`` (figure of merit ``k_T β / k_Q ≤ 1``) and ``pitch/2π > β`` are checked when
the file is loaded.

*Descent.* In the vortex-ring state (``−2 v_h < V_c < 0``) momentum theory has no valid solution
and Glauert's relation several. mavpin adds ``g = κ V_c² s`` to ``U²`` with ``κ = 1/4`` and the smooth
switch ``s = ½ (1 − tanh(V_c T₀ / z))`` (``T₀ = a₁Ω² − a₂ΩV_c``, the thrust without inflow; ``z`` a
scale ``k_T β Ω³``): ``s → 0`` in climb and edgewise flight (pure Glauert; ``g = 0`` exactly when
``V_c = 0``), ``s ≥ ½`` whenever the axial flow opposes the induced flow (descent with positive
thrust, or climb with negative thrust). There ``κ s ≥ 1/8``, which makes the momentum equation
strictly increasing in ``v_i`` (``(V_c+v)(V_c+2v) ≥ −V_c²/8``): one root, found from a guess by
:data:`NEWTON_STEPS` Newton steps (converged to rounding on every tested state, symbolically
the same expression). In steep descent (windmill brake state) the induced velocity is then
``≈ 10 %`` below pure momentum theory, and with linear blade lift and no stall the thrust keeps
growing with the descent rate: a documented approximation, smooth, with no NaN or division by
zero (``ε`` = :data:`INFLOW_EPS` regularises ``U``).

Table model
-----------
``J = π V_c Ω / (R (Ω² + Ω_ε²))`` (= ``V_c/(nD)`` with ``n = Ω/2π``, ``D = 2R``, regularised at
``Ω → 0`` by :data:`SPEED_EPS`), ``T = k_T Ω² C_T(J)/C_T(0)``, ``Q = k_Q Ω² C_P(J)/C_P(0)``
(``Q = P/Ω`` and ``P ∝ C_P n³``). The table is axial data: in-plane flow changes nothing but the
rotor drag.

Everything is written once for numpy and CasADi (``mavpin.backend``).
"""
from __future__ import annotations

import math

import numpy as np

from ..backend import NUMPY, lift, ops
from ..description.types import RotorTable
from .table import _mv, _pchip_slopes, hermite_weights

NEWTON_STEPS = 6
"""Newton steps on the momentum equation (they reach rounding on ``2·10⁵`` random states; 4 leave 3e-12)."""
INFLOW_EPS = 1e-9
"""Regularisation ``ε`` [m/s] of the inflow speed ``U`` (relative effect ``≲ ε²/v_h²``)."""
SPEED_EPS = 1e-3
"""Regularisation ``Ω_ε`` [rad/s] of the advance ratio of a table rotor at ``Ω → 0``."""
VRS_KAPPA = 0.25
"""``κ`` of the descent term ``g = κ V_c² s`` (module docstring)."""
MODELS = ("static", "momentum", "table")


def thrust_and_torque_axes(rotor):
    """``(n, k_T, d_Q, k_Q)``: unit thrust direction ``n = ε K_l r / k_T`` and ``k_T = ‖K_l r‖``,
    unit drag-torque direction ``d_Q = −K_d r / k_Q`` and ``k_Q = ‖K_d r‖`` (numpy, in ``{ri}``)."""
    r = np.asarray(rotor.axis, float)
    f = rotor.spin * np.asarray(rotor.k_thrust, float) * r
    m = -np.asarray(rotor.k_drag, float) * r
    kT, kQ = float(np.linalg.norm(f)), float(np.linalg.norm(m))
    return (f / kT if kT > 0 else f), kT, (m / kQ if kQ > 0 else m), kQ


def momentum_constants(k_thrust: float, k_torque: float, radius: float, pitch: float,
                       air_density: float) -> dict:
    """Constants of the momentum model (module docstring): ``a1`` [N·s²/rad²], ``a2`` [N·s/(rad·m)],
    ``beta`` [m/rad] (``v_h = β Ω``), ``c0`` [N·m·s²/rad²], ``area`` [m²] and the hover figure of
    merit ``k_T β / k_Q``. Raises :class:`ValueError` (plain words) when they are not physical."""
    area = math.pi * radius * radius
    beta = math.sqrt(k_thrust / (2.0 * air_density * area))
    advance = pitch / (2.0 * math.pi)
    fm = k_thrust * beta / k_torque if k_torque > 0 else math.inf
    if not k_thrust > 0:
        raise ValueError("a momentum rotor needs k_thrust > 0 along its axis")
    if fm > 1.0 + 1e-12:
        raise ValueError(f"k_thrust, k_drag and radius = {radius:g} m give a hover figure of merit "
                         f"k_thrust·β/k_drag = {fm:.4g} > 1: the rotor would hover on less power than "
                         "momentum theory's ideal induced power; check the radius (m) or k_drag")
    if not advance > beta:
        raise ValueError(f"pitch = {pitch:g} m is too small for this rotor: its zero-thrust advance "
                         f"pitch/2π = {advance:.4g} m/rad must exceed the hover inflow per radian "
                         f"β = sqrt(k_thrust/(2 ρ π R²)) = {beta:.4g} m/rad (a larger pitch or radius)")
    a2 = k_thrust / (advance - beta)
    return {"a1": k_thrust + a2 * beta, "a2": a2, "beta": beta, "c0": max(k_torque - k_thrust * beta, 0.0),
            "area": area, "figure_of_merit": fm}


class RotorCoefficientTable:
    """``(C_T, C_P)`` of a :class:`RotorTable` at an advance ratio ``J`` (PCHIP, like wing tables)."""

    def __init__(self, table: RotorTable):
        J = np.asarray(table.J, float)
        Y = np.column_stack([np.asarray(table.CT, float), np.asarray(table.CP, float)])
        if J.ndim != 1 or J.size < 2 or np.any(np.diff(J) <= 0) or not np.all(np.isfinite(Y)):
            raise ValueError(f"rotor table {table.file}: J must be strictly increasing with at least "
                             "two rows and finite CT, CP")
        self.table, self.J, self.values = table, J, Y
        self.slopes = _pchip_slopes(J, Y)
        at0 = self.numeric(0.0)
        if not (at0[0] > 0 and at0[1] > 0):
            raise ValueError(f"rotor table {table.file}: CT and CP at J = 0 are {at0[0]:.4g}, "
                             f"{at0[1]:.4g}; both must be > 0 (a propeller that thrusts and takes "
                             "power at rest)")
        self.CT0, self.CP0 = at0

    def __call__(self, J):
        o = ops(J)
        a, b = hermite_weights(J, self.J, self.table.outside)
        y = _mv(o, self.values.T, a) + _mv(o, self.slopes.T, b)
        return y[0], y[1]

    def numeric(self, J: float) -> tuple[float, float]:
        ct, cp = self(float(J))
        return float(ct), float(cp)


_TABLES: dict[int, tuple[RotorTable, RotorCoefficientTable]] = {}


def rotor_table(table: RotorTable) -> RotorCoefficientTable:
    """The cached, validated interpolant of ``table``."""
    hit = _TABLES.get(id(table))
    if hit is None or hit[0] is not table:
        hit = (table, RotorCoefficientTable(table))
        _TABLES[id(table)] = hit
    return hit[1]


def disc_flow(rotor, V_r, wind_r=None):
    """``(V_c, v_par, V_p²)``: axial speed [m/s] along the thrust direction, in-plane airspeed
    (3,) [m/s] and its square, of the hub of ``rotor`` with twist ``V_r`` of ``{ri}`` in ``{ri}``
    (thesis order) in the wind ``wind_r`` (3,) [m/s] at the hub in ``{ri}`` axes (``None``: calm)."""
    o = ops(V_r, wind_r)
    V_r = lift(o, V_r) if o is NUMPY else V_r
    v = V_r[3:6]
    if wind_r is not None:
        v = v - lift(o, wind_r)
    n = lift(o, thrust_and_torque_axes(rotor)[0])
    Vc = o.dot(n, v)
    v_par = v - Vc * n
    return Vc, v_par, o.dot(v_par, v_par)


def _momentum(o, rotor, omega, Vc, Vp2, air_density):
    """Thrust, torque, induced velocity and the power split of a momentum rotor."""
    _, kT, _, kQ = thrust_and_torque_axes(rotor)
    f = rotor.flow
    c = momentum_constants(kT, kQ, f.radius, f.pitch, air_density)
    a1, a2, beta, c0, area = c["a1"], c["a2"], c["beta"], c["c0"], c["area"]
    two_rho_A = 2.0 * air_density * area
    T0 = a1 * omega * omega - a2 * omega * Vc
    z = kT * beta * (omega * omega + SPEED_EPS ** 2) ** 1.5
    s = 0.5 * (1.0 - o.tanh(Vc * T0 / z))
    base = Vp2 + VRS_KAPPA * Vc * Vc * s + INFLOW_EPS ** 2
    absT0 = o.sqrt(T0 * T0 + (1e-9 * kT) ** 2)
    v = (T0 / two_rho_A) / o.sqrt(absT0 / two_rho_A + 0.25 * Vc * Vc + Vp2)
    for _ in range(NEWTON_STEPS):
        w = Vc + v
        U = o.sqrt(w * w + base)
        F = two_rho_A * v * U - (a1 * omega * omega - a2 * omega * w)
        dF = two_rho_A * (U + v * w / U) + a2 * omega
        v = v - F / dF
    w = Vc + v
    T_over_omega = a1 * omega - a2 * w
    profile_torque = c0 * (omega * omega + f.profile_factor * Vp2 / (f.radius * f.radius))
    T = T_over_omega * omega
    Q = T_over_omega * w + profile_torque
    return {"thrust": T, "torque": Q, "induced_velocity": v, "power_induced": T * v,
            "power_axial": T * Vc, "power_profile": profile_torque * omega}


def _table(o, rotor, omega, Vc):
    _, kT, _, kQ = thrust_and_torque_axes(rotor)
    f = rotor.flow
    tab = rotor_table(f.table)
    J = math.pi * Vc * omega / (f.radius * (omega * omega + SPEED_EPS ** 2))
    CT, CP = tab(J)
    T = kT * omega * omega * CT / tab.CT0
    Q = kQ * omega * omega * CP / tab.CP0
    return {"thrust": T, "torque": Q, "advance_ratio": J, "power_axial": T * Vc}


def rotor_loads(rotor, speed, V_r, wind_r=None, *, air_density: float) -> dict:
    """Thrust ``T`` [N] along ``n``, drag torque ``Q`` [N·m], shaft power and its split of one rotor.

    speed ``Ω = θ̇`` [rad/s]; V_r, wind_r as in :func:`disc_flow`. Keys: ``thrust``, ``torque``,
    ``shaft_power`` (``Q Ω`` [W]), ``axial_speed``, ``inplane_speed2``, and by model
    ``induced_velocity``, ``power_induced``, ``power_axial``, ``power_profile`` (momentum),
    ``advance_ratio``, ``power_axial`` (table). numpy floats or CasADi scalars.
    """
    o = ops(speed, V_r, wind_r)
    Vc, _, Vp2 = disc_flow(rotor, V_r, wind_r)
    model = rotor.flow.model
    if model == "momentum":
        out = _momentum(o, rotor, speed, Vc, Vp2, air_density)
    elif model == "table":
        out = _table(o, rotor, speed, Vc)
    else:
        _, kT, _, kQ = thrust_and_torque_axes(rotor)
        out = {"thrust": kT * speed * speed, "torque": kQ * speed * speed}
    out["shaft_power"] = out["torque"] * speed
    out["axial_speed"], out["inplane_speed2"] = Vc, Vp2
    if o is NUMPY:
        out = {k: float(v) for k, v in out.items()}
    return out


def rotor_wrench(rotor, speed, V_r, wind_r=None, *, air_density: float):
    """Wrench of ``rotor`` at ``{ri}``, in ``{ri}``, thesis order ``(τ, f)`` [N·m, N]:
    ``(d_Q Q, n T − c Ω v_∥)`` (module docstring); equals ``C_i θ̇²`` for a static rotor without
    rotor drag. numpy (6,) or CasADi (6, 1)."""
    o = ops(speed, V_r, wind_r)
    n, _, dQ, _ = thrust_and_torque_axes(rotor)
    loads = rotor_loads(rotor, speed, V_r, wind_r, air_density=air_density)
    force = lift(o, n) * loads["thrust"]
    if rotor.flow.rotor_drag > 0:
        _, v_par, _ = disc_flow(rotor, V_r, wind_r)
        force = force - (rotor.flow.rotor_drag * speed) * v_par
    return o.vec(lift(o, dQ) * loads["torque"], force)


def rotor_wrench_correction(rotor, speed, V_r, wind_r=None, *, air_density: float):
    """``rotor_wrench − C_i θ̇²``: what the airflow adds to the thesis's rotor wrench (zero for a
    static rotor without rotor drag), at ``{ri}``, in ``{ri}``, thesis order."""
    o = ops(speed, V_r, wind_r)
    C = lift(o, np.asarray(rotor.thrust_wrench_coefficient(), float))
    return rotor_wrench(rotor, speed, V_r, wind_r, air_density=air_density) - C * (speed * speed)


def slipstream_velocity(rotor, speed, V_r, wind_r=None, *, air_density: float):
    """Air velocity (3,) [m/s] of a ``momentum`` rotor's developed slipstream relative to the air
    around it, in ``{ri}`` axes: ``−2 v_i n`` (momentum theory's far wake, against the thrust);
    zero when the rotor is off (``v_i = 0`` at ``Ω = 0``)."""
    o = ops(speed, V_r, wind_r)
    v_i = rotor_loads(rotor, speed, V_r, wind_r, air_density=air_density)["induced_velocity"]
    return lift(o, -2.0 * thrust_and_torque_axes(rotor)[0]) * v_i


def flow_rotors(vehicle) -> tuple:
    """The rotors of ``vehicle`` whose wrench depends on the air, when its aerodynamics are on
    (``vehicle.drag``); empty otherwise."""
    own = getattr(vehicle, "flow_rotors", None)  # a Vehicle; else any object with drag and rotors
    if own is not None:
        return own
    if not getattr(vehicle, "drag", False):
        return ()
    return tuple(r for r in getattr(vehicle, "rotors", ()) if r.flow.depends_on_air)


__all__ = ["NEWTON_STEPS", "INFLOW_EPS", "SPEED_EPS", "VRS_KAPPA", "MODELS", "thrust_and_torque_axes",
           "momentum_constants", "RotorCoefficientTable", "rotor_table", "disc_flow", "rotor_loads",
           "rotor_wrench", "rotor_wrench_correction", "slipstream_velocity", "flow_rotors"]
