"""Simulation: the vehicle's forward dynamics integrated on its configuration Lie group.

``simulate(vehicle, duration, ...)`` integrates ``q̇ = q ⊕ v`` (``pin.integrate``; for the body
``Ṫ_sb = T_sb [V_b]``, thesis f3) and ``v̇ = a`` with ``a`` from Pinocchio's ABA with the rotor
wrenches (thesis eq. 3.1.5) and, for vehicles loaded with ``drag=True``, wing and body-drag
wrenches (:func:`mavpin.dynamics.pinocchio_dynamics.forward_dynamics`). Methods (see
:mod:`mavpin.integrate`): ``"rk4"``, fixed step ``dt``; ``"adaptive"``, Dormand–Prince 5(4) with
error control on the tangent-space difference, output every ``dt``.

Inputs (each a constant, a callable ``t → array`` or samples on a time grid ``t_grid``, see
:mod:`mavpin.signals`):

* ``speeds`` (n_in,) [rad/s]: speeds of the rotors whose speed is an input
  (``vehicle.input_rotors``: massless rotors, and every rotor in ``"lumped"``/``"ignored"``
  mode), in that order;
* ``torques`` (nv − 6,) [N·m or N]: Pinocchio joint torques in ``vehicle.joints`` order (a rotor
  body's entry is ``direction ·`` its motor torque, thesis eq. 3.1.6);
* ``voltages`` (len(:func:`motor_joints`),) [V]: terminal voltages of the motors of rotor bodies
  and tilt/arm joints, giving the torque ``τ = (k/R)(u − k θ̇)`` (:func:`mavpin.motor.motor_torque`,
  thesis eq. 3.1.22); added to ``torques``.

The :class:`SimulationResult` holds the trajectory and, at every output time, the inputs, rotor
speeds, rotor wrenches and the aerodynamic wrench in ``{b}`` (thesis order (τ, f)), and the
mechanical and electrical power. A non-finite state stops the run with ``integration_ok=False``;
every limit the trajectory breaks (rotor speed limits, joint position/velocity/effort limits,
motor voltage/current limits: the inputs are applied unclipped) is listed in ``violations``, and
``success`` needs both: the final time reached and no violation. A run records at most
:data:`MAX_OUTPUT_SAMPLES` output times (``duration / dt``); more is refused before any work.

The command line (``mavpin simulate``) is in :mod:`mavpin.simulate_cli`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from .description.vehicle import Vehicle
from .dynamics.pinocchio_dynamics import forward_dynamics, inverse_dynamics
from .integrate import DOPRI5, RK4, StepFailed, erk_step, error_norm
from .motor import motor_torque
from .signals import as_signal
from .simulate_outputs import SimulationResult, record_outputs

METHODS = ("rk4", "adaptive")
MAX_OUTPUT_SAMPLES = 1_000_000
"""Most output times (``duration / dt + 1``) one run may record. Every output time stores the
state, inputs, rotor wrenches and powers (about 1 kB for an octorotor), so this bounds a run's
memory near 1 GB; longer runs need a larger ``dt`` or several shorter runs."""


def output_count(duration: float, dt: float) -> int:
    """Number of output times of a run of ``duration`` [s] sampled every ``dt`` [s]
    (``0, dt, 2 dt, …`` and ``duration``); raises ``ValueError`` when it exceeds
    :data:`MAX_OUTPUT_SAMPLES`."""
    n = int(np.floor(duration / dt + 1e-9)) + 1
    if n * dt < duration - 1e-12 * duration:
        n += 1
    if n > MAX_OUTPUT_SAMPLES:
        raise ValueError(f"a duration of {duration:g} s sampled every dt = {dt:g} s gives {float(n):.3g} "
                         f"output times; at most {MAX_OUTPUT_SAMPLES:,} are allowed (each stores the state, "
                         f"inputs, wrenches and powers): shorten the duration or raise dt to at least "
                         f"{duration / (MAX_OUTPUT_SAMPLES - 1):.3g} s")
    return n


class NonFiniteState(ArithmeticError):
    """The state or the acceleration became non-finite (``inf``/``nan``)."""


def motor_joints(vehicle: Vehicle) -> tuple[tuple[str, int, int, object], ...]:
    """Joints driven by a motor, in ``vehicle.joints`` order: ``(name, idx_v, sign, motor)``.

    Rotor bodies with a motor appear with their rotor's ``direction`` as ``sign`` (the motor
    torque about the rotor axis is ``sign ·`` the joint torque), tilt/arm joints with ``+1``.
    ``voltages`` passed to :func:`simulate` are ordered like this tuple.
    """
    by_joint = {r.joint_id: r for r in vehicle.body_rotors}
    out = []
    for j in vehicle.joints:
        r = by_joint.get(j.joint_id)
        if r is not None:
            if r.motor is not None:
                out.append((r.name, j.idx_v, int(r.direction), r.motor))
        elif j.motor is not None:
            out.append((j.name, j.idx_v, 1, j.motor))
    return tuple(out)


def state_with_rotor_speeds(vehicle: Vehicle, speeds, q0=None, v0=None):
    """``(q0, v0, omega_inputs)`` with all rotors at ``speeds`` (``vehicle.rotors`` order, rad/s):
    rotor bodies get their joint velocity ``direction · θ̇_i`` in ``v0``, the others go to
    ``omega_inputs`` (``vehicle.input_rotors`` order; ``None`` if there are none)."""
    speeds = np.asarray(speeds, dtype=float).ravel()
    if speeds.shape != (vehicle.n_rotors,):
        raise ValueError(f"speeds has {speeds.size} entries; vehicle {vehicle.name!r} has "
                         f"{vehicle.n_rotors} rotors {[r.name for r in vehicle.rotors]}")
    q0 = vehicle.neutral() if q0 is None else np.array(q0, dtype=float)
    v0 = np.zeros(vehicle.model.nv) if v0 is None else np.array(v0, dtype=float)
    om = []
    for r, w in zip(vehicle.rotors, speeds):
        if r.joint_id is not None:
            v0[vehicle.model.joints[r.joint_id].idx_v] = r.direction * w
        else:
            om.append(w)
    return q0, v0, (np.array(om) if om else None)


def holding_torques(vehicle: Vehicle, q0, v0, omega_inputs=None, wind=None) -> np.ndarray:
    """Joint torques (nv − 6,) that give zero joint accelerations at ``(q0, v0)`` with the body
    acceleration set to zero (RNEA): rotor motors balance their drag torque, tilt/arm joints
    hold their angle. At a hover or trim state these keep the state steady."""
    a = np.zeros(vehicle.model.nv)
    return inverse_dynamics(vehicle, q0, v0, a, omega_inputs, wind=wind)[6:]


def hover_initial_condition(vehicle: Vehicle) -> dict:
    """Initial state and constant inputs of the hover solution (:func:`mavpin.wrenches.hover`).

    Returns ``{"q0", "v0", "speeds", "torques", "rotor_speeds", "feasible", "message"}``:
    ``speeds`` for the input rotors (``None`` if none), ``torques`` from :func:`holding_torques`.
    """
    from .wrenches import hover

    h = hover(vehicle)
    q0, v0, om = state_with_rotor_speeds(vehicle, h.speeds)
    tau = holding_torques(vehicle, q0, v0, om)
    return {"q0": q0, "v0": v0, "speeds": om, "torques": tau, "rotor_speeds": h.speeds,
            "feasible": h.feasible, "message": h.message}


@dataclass(frozen=True, slots=True)
class _Controls:
    """Evaluates the inputs at ``(t, q, v)``: full generalised force (nv,) and ``omega_inputs``."""

    vehicle: Vehicle
    speeds: object
    torques: object
    voltages: object
    motors: tuple

    @property
    def continuous(self) -> bool:
        """False if an input is a zero-order hold (it jumps at its samples)."""
        return not any(getattr(s, "hold", False) for s in (self.speeds, self.torques, self.voltages))

    def __call__(self, t, v):
        tau = np.zeros(self.vehicle.model.nv)
        tau[6:] = self.torques(t)
        if self.voltages is not None:
            u = self.voltages(t)
            for (name, iv, sign, m), ui in zip(self.motors, u):
                tau[iv] += sign * motor_torque(m, ui, sign * v[iv])
        om = self.speeds(t) if self.speeds is not None else None
        return tau, om


def simulate(vehicle: Vehicle, duration: float, *, q0=None, v0=None, speeds=None, torques=None,
             voltages=None, t_grid=None, interpolation: str = "linear", method: str = "rk4",
             dt: float = 0.01, rtol: float = 1e-8, atol: float = 1e-10, wind=None,
             max_steps: int = 10_000_000,
             progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """Integrate the forward dynamics of ``vehicle`` over ``[0, duration]`` [s].

    q0, v0 : initial state (``docs/conventions.md``; default neutral and at rest).
    speeds, torques, voltages : inputs (module docstring); ``t_grid`` [s] is the time grid of
        every input given as samples, ``interpolation`` ``"linear"`` or ``"hold"``.
    method : ``"rk4"`` (fixed step ``dt``) or ``"adaptive"`` (Dormand–Prince 5(4), tolerances
        ``rtol``/``atol`` on the tangent-space error, see :func:`_scale`; output every ``dt``).
    wind : constant world wind [m/s] or ``f(p_s, t)`` (:mod:`mavpin.wind`), for wings/body drag.
    progress : optional ``progress(t, duration)`` called after every output time.
    Raises ``ValueError`` for a bad argument, and when ``duration / dt`` exceeds
    :data:`MAX_OUTPUT_SAMPLES` (before allocating anything).
    """
    if method not in METHODS:
        raise ValueError(f"method={method!r}: use one of {METHODS}")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} s; it must be a finite number > 0")
    if not (np.isfinite(dt) and 0 < dt):
        raise ValueError(f"dt = {dt!r} s; it must be a finite number > 0")
    output_count(duration, dt)
    model = vehicle.model
    q = vehicle.neutral() if q0 is None else np.array(q0, dtype=float)
    v = np.zeros(model.nv) if v0 is None else np.array(v0, dtype=float)
    if q.shape != (model.nq,) or v.shape != (model.nv,):
        raise ValueError(f"q0 has shape {q.shape}, v0 {v.shape}; vehicle {vehicle.name!r} needs "
                         f"({model.nq},) and ({model.nv},)")
    q = pin.normalize(model, q)
    n_in = len(vehicle.input_rotors)
    motors = motor_joints(vehicle)
    if n_in == 0 and speeds is not None:
        raise ValueError(f"vehicle {vehicle.name!r} has no input rotors (all rotors are bodies); "
                         "drive them with torques or voltages")
    if voltages is not None and not motors:
        raise ValueError(f"vehicle {vehicle.name!r} has no joint with a motor; voltages cannot be used")
    controls = _Controls(
        vehicle,
        as_signal(speeds, n_in, "speeds", t_grid, interpolation) if n_in else None,
        as_signal(torques, model.nv - 6, "torques", t_grid, interpolation),
        None if voltages is None else as_signal(voltages, len(motors), "voltages", t_grid, interpolation),
        motors)

    def accel(t, qq, vv):
        if not (np.all(np.isfinite(qq)) and np.all(np.isfinite(vv))):
            raise NonFiniteState(f"the state became non-finite at t = {t:.6g} s")
        tau, om = controls(t, vv)
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below
            a = forward_dynamics(vehicle, qq, vv, tau, om, wind=wind, t=t)
        if not np.all(np.isfinite(a)):
            raise NonFiniteState(f"the acceleration became non-finite at t = {t:.6g} s")
        return a

    n_out = int(np.floor(duration / dt + 1e-9))  # output_count() checked the total above
    t_out = np.arange(n_out + 1) * dt
    if t_out[-1] < duration - 1e-12 * duration:
        t_out = np.append(t_out, duration)
    ts, qs, vs = [0.0], [q.copy()], [v.copy()]
    stats = {"steps": 0, "rejected": 0, "evaluations": 0}
    success, message = True, "integration reached the final time"
    try:
        if method == "rk4":
            _run_fixed(model, accel, q, v, t_out, ts, qs, vs, stats, max_steps, progress, duration)
        else:
            _run_adaptive(model, accel, q, v, t_out, ts, qs, vs, stats, rtol, atol, max_steps,
                          progress, duration, dt, fsal=controls.continuous)
    except NonFiniteState as exc:
        success, message = False, f"stopped: {exc}"
    except (_StepFailure, StepFailed) as exc:
        success, message = False, f"stopped: {exc}"
    return record_outputs(vehicle, np.array(ts), np.array(qs), np.array(vs), controls, wind,
                          method=method, success=success, message=message, stats=stats,
                          settings={"dt": dt, "rtol": rtol, "atol": atol, "duration": duration,
                                    "interpolation": interpolation})


class _StepFailure(RuntimeError):
    """Step size underflow or too many steps."""


def _run_fixed(model, accel, q, v, t_out, ts, qs, vs, stats, max_steps, progress, duration):
    """RK4 with the steps between consecutive output times (all ``dt`` but maybe the last)."""
    for k in range(1, len(t_out)):
        if stats["steps"] >= max_steps:
            raise _StepFailure(f"max_steps = {max_steps} reached at t = {ts[-1]:.6g} s")
        h = t_out[k] - t_out[k - 1]
        st = erk_step(model, RK4, accel, t_out[k - 1], q, v, h)
        q, v = st.q, st.v
        stats["steps"] += 1
        stats["evaluations"] += st.evaluations
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise NonFiniteState(f"the state became non-finite at t = {t_out[k]:.6g} s")
        ts.append(float(t_out[k])), qs.append(q), vs.append(v)
        if progress is not None:
            progress(float(t_out[k]), duration)


def _scale(model, q0, v0, q1, v1, rtol, atol):
    """Error scale ``atol + rtol·|y|`` per tangent component: ``y`` is the configuration's
    tangent coordinates relative to the neutral configuration (``pin.difference``) and the
    velocity, the larger of the values at the start and end of the step."""
    neutral = pin.neutral(model)
    y0 = np.concatenate([pin.difference(model, neutral, q0), v0])
    y1 = np.concatenate([pin.difference(model, neutral, q1), v1])
    return atol + rtol * np.maximum(np.abs(y0), np.abs(y1))


def _run_adaptive(model, accel, q, v, t_out, ts, qs, vs, stats, rtol, atol, max_steps, progress,
                  duration, dt, fsal=True):
    """Dormand–Prince 5(4) with the standard step controller (HNW I, §II.4); every step is
    shortened to land on the next output time. ``fsal``: reuse the last stage's acceleration
    (only for continuous inputs, see :mod:`mavpin.integrate`)."""
    if not (rtol > 0 and atol > 0):
        raise ValueError(f"rtol = {rtol!r}, atol = {atol!r}; both must be > 0")
    t, h, a = 0.0, min(dt, 1e-3 * duration, 1e-2), None
    k = 1
    while k < len(t_out):
        if stats["steps"] + stats["rejected"] >= max_steps:
            raise _StepFailure(f"max_steps = {max_steps} reached at t = {t:.6g} s")
        h_try = min(h, t_out[k] - t)
        lands = h_try >= t_out[k] - t - 1e-14 * max(1.0, t_out[k])
        st = erk_step(model, DOPRI5, accel, t, q, v, h_try, a)
        stats["evaluations"] += st.evaluations
        err = error_norm(st.error, _scale(model, q, v, st.q, st.v, rtol, atol))
        if not np.isfinite(err):
            raise NonFiniteState(f"the error estimate became non-finite at t = {t:.6g} s")
        factor = min(5.0, max(0.2, 0.9 * err ** -0.2)) if err > 0 else 5.0
        if err <= 1.0:
            t = float(t_out[k]) if lands else t + h_try
            q, v, a = st.q, st.v, (st.a_end if fsal else None)
            stats["steps"] += 1
            h = max(h, h_try * factor) if lands and h_try < h else h_try * factor
            if lands:
                ts.append(t), qs.append(q), vs.append(v)
                k += 1
                if progress is not None:
                    progress(t, duration)
        else:
            stats["rejected"] += 1
            h = h_try * max(0.2, factor)
        if h < 1e-12 * max(1.0, abs(t)):
            raise _StepFailure(f"step size {h:.3g} s too small at t = {t:.6g} s (stiff or singular)")






__all__ = ["simulate", "SimulationResult", "METHODS", "MAX_OUTPUT_SAMPLES", "output_count", "NonFiniteState", "motor_joints",
           "state_with_rotor_speeds", "holding_torques", "hover_initial_condition"]
