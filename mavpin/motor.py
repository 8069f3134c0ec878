"""DC motors of rotors and joint actuators (thesis eq. 3.1.22 and 3.3.36).

The armature circuit of a DC motor is ``u − k_e θ̇ = l di/dt + R i`` and its torque is
``τ = k_t i`` (thesis §3.1, Fig. 3.3). With the inductance ``l`` neglected and ``k_t = k_e = k``
(the format's ``torque_constant``), the voltage follows from the torque the motor delivers and
its speed (thesis eq. 3.1.22 for rotors, 3.3.36 for tilt actuators, where ``τ = S_αᵀ B_α``):

    ``u = (R / k) τ + k θ̇``,     ``i = τ / k``,

and the electrical power splits exactly into mechanical power and copper loss:

    ``u i = τ θ̇ + R i²``.

Symbols and units: ``u`` voltage [V], ``i`` current [A], ``τ`` motor torque on the rotor about
its axis [N·m] (conventions.md: for a rotor joint, ``direction ·`` the Pinocchio joint torque),
``θ̇`` speed about the same axis [rad/s], ``R`` resistance [Ω], ``k`` [N·m/A = V·s/rad].

*Motor as a state* (voltage in): ``τ = (k / R)(u − k θ̇)``, and for a rotor whose inertia about its
axis is ``J`` [kg·m²] and which feels the load torque ``τ_load`` (e.g. the aerodynamic drag
torque ``r_iᵀ K_d r_i θ̇²`` of eq. 3.1.5), ``θ̈ = (τ − τ_load) / J``. In the multibody model the
same torque ``τ`` is the joint torque handed to ABA.

*Limits* ``|u| ≤ voltage_max``, ``|i| ≤ current_max`` (either may be absent):
:func:`limit_constraints` gives them as smooth inequalities ``g ≤ 0`` (for optimal control),
:func:`voltage_bounds` as the admissible voltage interval at a speed, :func:`check_limits` raises.

Every function is written once for numpy and CasADi (``mavpin.backend``), and is the only place
these formulas are typed: the closed forms, the Pinocchio path, trim and the optimal-control
objectives and limits call them. ``motor`` is a :class:`~mavpin.description.types.Motor` or
anything with its ``resistance`` and ``torque_constant`` (e.g. a closed-form
:class:`~mavpin.dynamics.closed_form.RotorParams`).
"""
from __future__ import annotations

import math

import numpy as np

from .backend import NUMPY, ops
from .description.types import Motor


def validate_motor(motor: Motor, name: str = "motor") -> Motor:
    """Raise :class:`ValueError` if ``motor`` has a non-positive or non-finite parameter."""
    for key, unit in (("resistance", "Ω"), ("torque_constant", "N·m/A")):
        val = getattr(motor, key)
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ValueError(f"{name}: {key} = {val!r} {unit}; it must be a finite number > 0")
    for key, unit in (("voltage_max", "V"), ("current_max", "A")):
        val = getattr(motor, key)
        if val is not None and not (math.isfinite(val) and val > 0):
            raise ValueError(f"{name}: {key} = {val!r} {unit}; it must be a finite number > 0 or None")
    return motor


# -- torque / speed → electrical quantities (thesis eq. 3.1.22) ---------------------------------
def motor_current(motor: Motor, torque):
    """Armature current ``i = τ / k`` [A] for the motor torque ``τ`` [N·m]."""
    return torque / motor.torque_constant


def motor_voltage(motor: Motor, torque, speed):
    """Terminal voltage ``u = (R/k) τ + k θ̇`` [V] (thesis eq. 3.1.22, 3.3.36).

    torque ``τ`` [N·m] the motor applies about its axis; speed ``θ̇`` [rad/s] about that axis.
    """
    R, k = motor.resistance, motor.torque_constant
    return (R / k) * torque + k * speed


def electrical_power(motor: Motor, torque, speed):
    """Electrical input power ``u i`` [W] (= ``τ θ̇ + R i²``)."""
    return motor_voltage(motor, torque, speed) * motor_current(motor, torque)


def mechanical_power(torque, speed):
    """Mechanical output power ``τ θ̇`` [W]."""
    return torque * speed


def copper_loss(motor: Motor, torque):
    """Resistive loss ``R i²`` [W]."""
    i = motor_current(motor, torque)
    return motor.resistance * i * i


# -- voltage in (motor as a state) -------------------------------------------------------------
def motor_torque(motor: Motor, voltage, speed):
    """Motor torque ``τ = (k/R)(u − k θ̇)`` [N·m] for terminal voltage ``u`` [V] at speed ``θ̇``."""
    R, k = motor.resistance, motor.torque_constant
    return (k / R) * (voltage - k * speed)


def current_from_voltage(motor: Motor, voltage, speed):
    """Armature current ``i = (u − k θ̇) / R`` [A]."""
    return (voltage - motor.torque_constant * speed) / motor.resistance


def rotor_acceleration(motor: Motor, voltage, speed, load_torque, inertia: float):
    """``θ̈ = ((k/R)(u − k θ̇) − τ_load) / J`` [rad/s²]: the motor as a state (voltage in).

    load_torque ``τ_load`` [N·m] opposes the motor (e.g. ``r_iᵀ K_d r_i θ̇²``, eq. 3.1.5);
    inertia ``J > 0`` [kg·m²] about the rotor axis (the rotor's, plus the motor's armature).
    """
    if not (math.isfinite(inertia) and inertia > 0):
        raise ValueError(f"rotor_acceleration: inertia = {inertia!r} kg·m²; it must be > 0")
    return (motor_torque(motor, voltage, speed) - load_torque) / inertia


def rotor_drag_load(rotor, speed):
    """Aerodynamic drag torque ``r_iᵀ K_d r_i θ̇²`` [N·m] of a :class:`~mavpin.description.types.Rotor`
    about its axis (thesis eq. 3.1.5), the load of a massless rotor's motor."""
    r = np.asarray(rotor.axis, dtype=float)
    return float(r @ (np.asarray(rotor.k_drag, dtype=float) * r)) * speed * speed


# -- limits --------------------------------------------------------------------------------------
def limit_constraints(motor: Motor, voltage, current):
    """Inequalities ``g ≤ 0`` of the motor's limits, as one vector (possibly empty).

    Order: ``u − u_max, −u − u_max`` (if ``voltage_max``), ``i − i_max, −i − i_max`` (if
    ``current_max``). Smooth (no ``|·|``), for optimal control; numpy (k,) or CasADi (k, 1).
    """
    o = ops(voltage, current)
    g = []
    if motor.voltage_max is not None:
        g += [voltage - motor.voltage_max, -voltage - motor.voltage_max]
    if motor.current_max is not None:
        g += [current - motor.current_max, -current - motor.current_max]
    if not g:
        return o.zeros(0)
    return o.vec(*g)


def voltage_bounds(motor: Motor, speed):
    """Admissible voltage interval ``(u_lo, u_hi)`` [V] at speed ``θ̇``: the voltage limit
    intersected with the current limit ``|u − k θ̇| ≤ R i_max``. Unlimited sides are ``±inf``
    (numpy) — for CasADi, use :func:`limit_constraints`.
    """
    o = ops(speed)
    lo, hi = -np.inf, np.inf
    if motor.voltage_max is not None:
        lo, hi = -motor.voltage_max, motor.voltage_max
    if motor.current_max is not None:
        emf = motor.torque_constant * speed
        span = motor.resistance * motor.current_max
        lo = emf - span if lo == -np.inf else o.fmax(lo, emf - span)
        hi = emf + span if hi == np.inf else o.fmin(hi, emf + span)
    return lo, hi


def clip_voltage(motor: Motor, voltage, speed):
    """``voltage`` saturated into :func:`voltage_bounds` (numpy or CasADi; empty interval → ``u_lo``)."""
    o = ops(voltage, speed)
    lo, hi = voltage_bounds(motor, speed)
    u = voltage
    if not (o is NUMPY and np.isinf(hi)):
        u = o.fmin(u, hi)
    if not (o is NUMPY and np.isinf(lo)):
        u = o.fmax(u, lo)
    return u


def check_limits(motor: Motor, voltage, current, name: str = "motor", tol: float = 1e-9) -> None:
    """Raise :class:`ValueError` if a numeric ``voltage`` [V] or ``current`` [A] breaks a limit
    by more than ``tol`` (relative to the limit). Arrays are checked elementwise."""
    for label, val, lim, unit in (("voltage", voltage, motor.voltage_max, "V"),
                                  ("current", current, motor.current_max, "A")):
        if lim is None:
            continue
        arr = np.abs(np.asarray(val, dtype=float))
        if np.any(arr > lim * (1 + tol)):
            worst = float(arr.max())
            raise ValueError(f"{name}: |{label}| reaches {worst:.6g} {unit}, above the limit "
                             f"{label}_max = {lim:.6g} {unit}")


# -- whole vehicle: voltages in, generalised forces out -------------------------------------------
def torques_from_voltages(vehicle, v, voltages):
    """Generalised forces ``tau`` (nv,) of a vehicle whose motors get the ``voltages`` [V]
    (numpy, or a CasADi column if ``v`` or a voltage is symbolic).

    ``voltages`` maps rotor names (rotor bodies) and joint names (motorised tilt/arm joints) to
    terminal voltages; each motor's torque ``τ = (k/R)(u − k θ̇)`` at the speed in ``v`` becomes its
    joint's entry of ``tau`` (``direction · τ`` for a rotor joint, ``docs/conventions.md``); every
    other entry is zero. With ``tau`` the forward dynamics (ABA or the closed form) gives the rotor
    and joint accelerations through the inertias of the multibody model — the motors as states,
    the inverse of ``pinocchio_dynamics.motor_voltages``. Massless rotors have no inertia in the
    model: use :func:`rotor_acceleration` with an assumed rotor inertia.
    """
    o = ops(v, *voltages.values())
    if o is NUMPY:
        v = np.asarray(v, dtype=float)
    entries = [0.0] * vehicle.model.nv
    known = {}
    for r in vehicle.body_rotors:
        if r.motor is not None:
            known[r.name] = ("rotor", r)
    for j in vehicle.joints:
        if j.motor is not None and j.role != "rotor":
            known[j.name] = ("joint", j)
    for name, u in voltages.items():
        if name not in known:
            raise ValueError(f"vehicle {vehicle.name!r}: no motor-driven rotor body or joint named "
                             f"{name!r}; motors: {sorted(known)}")
        kind, x = known[name]
        if kind == "rotor":
            iv = vehicle.model.joints[x.joint_id].idx_v
            entries[iv] = entries[iv] + x.direction * motor_torque(x.motor, u, x.direction * v[iv])
        else:
            entries[x.idx_v] = entries[x.idx_v] + motor_torque(x.motor, u, v[x.idx_v])
    return o.vec(*entries)

__all__ = [
    "validate_motor", "motor_current", "motor_voltage", "electrical_power", "mechanical_power",
    "copper_loss", "motor_torque", "current_from_voltage", "rotor_acceleration", "rotor_drag_load",
    "limit_constraints", "voltage_bounds", "clip_voltage", "check_limits", "torques_from_voltages",
]
