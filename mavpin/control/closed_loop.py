"""Closed-loop flight on the Pinocchio multibody model: a controller sampled at a control rate.

``run_closed_loop(vehicle, duration, controller, ...)`` (also ``mavpin.simulate(vehicle, duration,
controller=...)``) flies ``vehicle`` — the *plant*: rotor bodies, tilt/arm joints, wings and body
drag in ``wind`` — under ``controller(t, q, v) -> Command`` (:class:`mavpin.control.se3.Command`,
or an array of rotor speeds [rad/s] in ``vehicle.rotors`` order). The controller sees the state
``(q, v)`` (Pinocchio order, ``docs/conventions.md``) at the control instants ``t_k = k / rate``
and its command is held until the next one (zero-order hold); between them the forward dynamics
are integrated by RK4 on the Lie group (:func:`mavpin.integrate.erk_step`) in equal steps of at
most ``dt`` that land on the control instants (:class:`~mavpin.dynamics.pinocchio_dynamics.ForwardDynamics`).
The outputs are at every step.

How a rotor-speed command reaches the plant:

* rotors whose speed is an input (massless rotors, ``"lumped"``/``"ignored"`` models): the
  commanded speed is applied directly;
* rotor bodies (``"bodies"``): their motor is a speed loop, motor torque ``τ_i = k_d,i ω_c² +
  (I_i / T_m)(ω_c − θ̇_i)`` — the drag torque at the commanded speed plus a proportional term with
  the rotor's axial inertia ``I_i`` and the time constant ``T_m`` = ``motor_time_constant`` [s] —
  so the speed follows the command like a first-order lag (joint torque ``direction · τ_i``),
  limited to what the motor's ``voltage_max`` allows, ``(k/R)(±u_max − k θ̇_i)`` (eq. 3.1.22), and
  at or above the rotor's top speed to no more than the drag torque (a governor: the speed does
  not overshoot its limit);
* tilt/arm joints: the command's ``joint_torques`` (held), or the torques that hold them at the
  start (RNEA) if the controller gives none.

Disturbances (:class:`Disturbances`): rotor-speed noise (Gaussian, standard deviation
``rotor_noise`` [rad/s], a new draw per rotor at every control instant, seeded, the result kept
within the rotor speed limits), a command delay
``rotor_delay`` [s] (rounded to whole control periods; before the first delayed command the
first one is applied), wind and gusts through ``wind`` (:class:`mavpin.wind.OneMinusCosineGust`;
it acts on wings and body drag, see :func:`mavpin.control.models.with_body_drag`), and a model
mismatch by giving the controller another vehicle than the plant
(:func:`mavpin.control.models.scaled_vehicle`).

The :class:`ClosedLoopResult` holds the plant's :class:`~mavpin.simulation.SimulationResult`
(``run``; inputs, wrenches, power and limit checks as for open-loop runs), the commands and
applied speeds at the control instants, the saturation flags, and the tracking errors against
the controller's reference (``|p − p_ref|`` [m] at the output times: final, RMS, max), and
what the controller reports of itself when it has a ``statistics()`` method (a model-predictive
controller: its solve times).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..dynamics.pinocchio_dynamics import ForwardDynamics
from ..integrate import RK4, StepFailed, erk_step
from ..wrenches import rotor_speed_bounds


@dataclass(frozen=True, slots=True)
class Disturbances:
    """Rotor-speed noise [rad/s] (standard deviation, per rotor and control instant), command
    delay [s] (whole control periods) and the seed of the noise."""

    rotor_noise: float = 0.0
    rotor_delay: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if not (np.isfinite(self.rotor_noise) and self.rotor_noise >= 0):
            raise ValueError(f"rotor_noise = {self.rotor_noise!r} rad/s; it must be a finite number >= 0")
        if not (np.isfinite(self.rotor_delay) and self.rotor_delay >= 0):
            raise ValueError(f"rotor_delay = {self.rotor_delay!r} s; it must be a finite number >= 0")


class _HeldCommands:
    """The plant's inputs from the applied commands (module docstring): ``(tau, omega_inputs)``
    at ``(t, v)``; also what :func:`mavpin.simulate_outputs.record_outputs` reads."""

    voltages = None
    accelerations = None

    def __init__(self, vehicle, time_constant: float, hold_torques: np.ndarray):
        from ..simulation import motor_joints

        m = vehicle.model
        self.vehicle, self.motors = vehicle, motor_joints(vehicle)
        self.times: list[float] = []
        self.speeds: list[np.ndarray] = []
        self.torques: list[np.ndarray] = []
        rotors = vehicle.rotors
        self._body = np.array([i for i, r in enumerate(rotors) if r.joint_id is not None], dtype=int)
        self._body_v = np.array([m.joints[rotors[i].joint_id].idx_v for i in self._body], dtype=int)
        self._dir = np.array([float(rotors[i].direction) for i in self._body])
        self._kd = np.array([float(rotors[i].axis @ (rotors[i].k_drag * rotors[i].axis)) for i in self._body])
        inertia = []
        for i in self._body:
            r = rotors[i]
            a = np.asarray(r.placement)[:3, :3] @ r.axis
            inertia.append(float(a @ m.inertias[r.joint_id].inertia @ a))
        self._gain = np.array(inertia) / time_constant
        # motors with a voltage limit give at most (k/R)(±u_max − k θ̇) (thesis eq. 3.1.22)
        mot = [rotors[i].motor for i in self._body]
        lim = [m_ is not None and m_.voltage_max is not None and np.isfinite(m_.voltage_max) for m_ in mot]
        self._limited = np.array(lim, dtype=bool)
        self._k = np.array([m_.torque_constant if ok else 1.0 for m_, ok in zip(mot, lim)])
        self._R = np.array([m_.resistance if ok else 1.0 for m_, ok in zip(mot, lim)])
        self._umax = np.array([m_.voltage_max if ok else np.inf for m_, ok in zip(mot, lim)])
        from ..wrenches import rotor_speed_bounds

        self._wmax = rotor_speed_bounds(vehicle)[1][self._body]
        self._input = np.array([i for i, r in enumerate(rotors) if r.joint_id is None], dtype=int)
        others = [j for j in vehicle.joints if j.role != "rotor"]
        self._other_v = np.array([j.idx_v for j in others], dtype=int)
        self._hold = np.asarray(hold_torques, dtype=float)[[j.idx_v - 6 for j in others]] if others else np.zeros(0)

    def speed_loop(self):
        """The same motors for the compiled step (:class:`mavpin.compiled_step.SpeedLoop`)."""
        from ..compiled_step import SpeedLoop

        return SpeedLoop(tuple(self._kd), tuple(self._gain), tuple(self._k), tuple(self._R), tuple(self._umax),
                         tuple(self._wmax))

    def inputs(self, k: int):
        """``(tau (nv − 6,) of the non-rotor joints, omega_in, omega_cmd)`` of command ``k``."""
        w_c = self.speeds[k]
        tau = np.zeros(self.vehicle.model.nv - 6)
        if self._other_v.size:
            tau[self._other_v - 6] = self.torques[k]
        return tau, (w_c[self._input] if self._input.size else None), w_c[self._body]

    def apply(self, t: float, speeds: np.ndarray, joint_torques) -> None:
        self.times.append(float(t))
        self.speeds.append(np.asarray(speeds, dtype=float))
        self.torques.append(self._hold if joint_torques is None else np.asarray(joint_torques, dtype=float))

    def __call__(self, t, v, q=None):
        k = max(int(np.searchsorted(self.times, t, side="right")) - 1, 0)
        w_c = self.speeds[k]
        tau = np.zeros(self.vehicle.model.nv)
        if self._body.size:
            wc = w_c[self._body]
            w = self._dir * v[self._body_v]
            tm = self._kd * wc * wc + self._gain * (wc - w)
            if self._limited.any():
                back = self._k * w
                tm = np.clip(tm, (self._k / self._R) * (-self._umax - back), (self._k / self._R) * (self._umax - back))
            tm = np.where(w >= self._wmax, np.minimum(tm, self._kd * w * w), tm)  # governor at the speed limit
            tau[self._body_v] = self._dir * tm
        if self._other_v.size:
            tau[self._other_v] = self.torques[k]
        om = w_c[self._input] if self._input.size else None
        return tau, om


@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """A closed-loop run (module docstring). ``run``: the plant's SimulationResult;
    ``command_times`` (K,) [s]; ``commanded``, ``applied`` (K, n_rotors) [rad/s]; ``saturated``
    (K,) bool; ``reference_position`` (N, 3) [m] in ``{s}`` at ``run.t``; ``position_error`` (N,) [m]."""

    run: object
    controller: str
    control_rate: float
    command_times: np.ndarray
    commanded: np.ndarray
    applied: np.ndarray
    saturated: np.ndarray
    reference_position: np.ndarray
    position_error: np.ndarray
    settings: dict
    controller_statistics: dict | None = None

    @property
    def success(self) -> bool:
        return bool(self.run.success)

    @property
    def trajectory(self):
        return self.run.trajectory

    def tracking(self) -> dict:
        """Position tracking errors [m]: final, RMS (over the output times), max; and the
        saturation fraction (share of control instants whose command saturated)."""
        e = self.position_error
        return {"final_position_error_m": float(e[-1]), "rms_position_error_m": float(np.sqrt(np.mean(e * e))),
                "max_position_error_m": float(e.max()),
                "saturation_fraction": float(np.mean(self.saturated)) if self.saturated.size else 0.0}

    def summary(self) -> dict:
        """The plant run's summary plus the controller, the rate and :meth:`tracking`."""
        s = dict(self.run.summary())
        for key in ("drift", "max_drift"):  # open-loop figures (distance from the initial straight line)
            s.pop(key, None)
        s.update({"controller": self.controller, "control_rate_hz": self.control_rate, **self.tracking(),
                  "settings": self.settings})
        if self.controller_statistics is not None:
            s["controller_statistics"] = self.controller_statistics
        return s


_STEPPERS: dict = {}


def _stepper(vehicle, wind, loop):
    """A :class:`~mavpin.compiled_step.CompiledStepper` with ``loop``, made once per process."""
    from ..compiled_step import CompiledStepper
    from ..wind import as_wind

    w = as_wind(wind)
    key = (id(vehicle), id(vehicle.model), None if w.velocity is None else tuple(w.velocity), w.function, loop)
    hit = _STEPPERS.get(key)
    if hit is None or hit[0] is not vehicle:
        if len(_STEPPERS) > 16:
            _STEPPERS.clear()
        hit = _STEPPERS[key] = (vehicle, CompiledStepper(vehicle, wind, speed_loop=loop))
    return hit[1]


def run_closed_loop(vehicle, duration: float, controller, *, q0=None, v0=None, control_rate: float = 200.0,
                    dt: float = 1e-3, wind=None, disturbances: Disturbances | None = None,
                    motor_time_constant: float = 0.02, progress=None,
                    engine: str = "pinocchio") -> ClosedLoopResult:
    """Fly ``vehicle`` for ``duration`` [s] under ``controller`` (module docstring). ``q0``, ``v0``:
    the start (default neutral, at rest); rotor bodies start at the speeds in ``v0``. ``engine``:
    ``"pinocchio"`` (ABA, :class:`~mavpin.dynamics.pinocchio_dynamics.ForwardDynamics`) or
    ``"compiled"`` (the same RK4 step of the closed form with the speed loops inside, compiled to C,
    :mod:`mavpin.compiled_step`; the same trajectory to rounding, much faster)."""
    from ..simulate_outputs import record_outputs
    from ..simulation import NonFiniteState, holding_torques, output_count

    for label, x in (("duration", duration), ("control_rate", control_rate), ("dt", dt),
                     ("motor_time_constant", motor_time_constant)):
        if not (np.isfinite(x) and x > 0):
            raise ValueError(f"{label} = {x!r}; it must be a finite number > 0 "
                             f"[{'Hz' if label == 'control_rate' else 's'}]")
    dist = disturbances or Disturbances()
    model = vehicle.model
    q = vehicle.neutral() if q0 is None else pin.normalize(model, np.array(q0, dtype=float))
    v = np.zeros(model.nv) if v0 is None else np.array(v0, dtype=float)
    if q.shape != (model.nq,) or v.shape != (model.nv,):
        raise ValueError(f"q0 has shape {q.shape}, v0 {v.shape}; vehicle {vehicle.name!r} needs "
                         f"({model.nq},) and ({model.nv},)")
    Tc = 1.0 / control_rate
    n_sub = max(1, int(np.ceil(Tc / dt - 1e-9)))
    h = Tc / n_sub
    output_count(duration, h)
    n_ctrl = int(np.ceil(duration / Tc - 1e-9))
    delay = int(round(dist.rotor_delay * control_rate))
    rng = np.random.default_rng(dist.seed)
    om0 = np.zeros(len(vehicle.input_rotors)) if vehicle.input_rotors else None
    held = _HeldCommands(vehicle, motor_time_constant, holding_torques(vehicle, q, v, om0, wind=wind))
    forward = ForwardDynamics(vehicle, wind)
    w_lo, w_hi = rotor_speed_bounds(vehicle)
    if engine not in ("pinocchio", "compiled"):
        raise ValueError(f"engine={engine!r}: use 'pinocchio' or 'compiled'")
    stepper = _stepper(vehicle, wind, held.speed_loop()) if engine == "compiled" else None

    def accel(t, qq, vv):
        if not (np.all(np.isfinite(qq)) and np.all(np.isfinite(vv))):
            raise NonFiniteState(f"the state became non-finite at t = {t:.6g} s")
        tau, om = held(t, vv)
        with np.errstate(over="ignore", invalid="ignore"):
            a = forward(qq, vv, tau, om, t)
        if not np.all(np.isfinite(a)):
            raise NonFiniteState(f"the acceleration became non-finite at t = {t:.6g} s")
        return a

    name = getattr(controller, "name", type(controller).__name__)
    ts, qs, vs = [0.0], [q.copy()], [v.copy()]
    cmd_t, commanded, applied, saturated = [], [], [], []
    stats = {"steps": 0, "rejected": 0, "evaluations": 0}
    success, message = True, "integration reached the final time"
    t = 0.0
    try:
        for k in range(n_ctrl):
            t = k * Tc
            c = controller(t, q, v)
            speeds = np.asarray(getattr(c, "rotor_speeds", c), dtype=float).ravel()
            if speeds.shape != (vehicle.n_rotors,) or not np.all(np.isfinite(speeds)):
                raise ValueError(f"controller {name!r} returned rotor speeds of shape {speeds.shape} "
                                 f"at t = {t:.6g} s; vehicle {vehicle.name!r} needs {vehicle.n_rotors} "
                                 "finite speeds [rad/s]")
            cmd_t.append(t), commanded.append(speeds), saturated.append(bool(getattr(c, "saturated", False)))
            w = commanded[k - delay] if k >= delay else commanded[0]
            if dist.rotor_noise > 0:  # noisy speeds stay within the rotors' limits (the ESC's)
                w = np.clip(w + rng.normal(0.0, dist.rotor_noise, w.size), w_lo, w_hi)
            applied.append(w)
            held.apply(t, w, getattr(c, "joint_torques", None))
            t_end = min((k + 1) * Tc, duration)
            n = max(1, int(np.ceil((t_end - t) / h - 1e-9)))
            hk = (t_end - t) / n
            if stepper is not None:
                tau_k, om_k, oc_k = held.inputs(k)
                qk, vk, done = stepper.run(q, v, n, tau_k, om_k, t, hk, oc_k)
                stats["steps"] += done
                stats["evaluations"] += 4 * done
                ts.extend([t + (i + 1) * hk if i < n - 1 else t_end for i in range(done)])
                qs.extend(qk[1:done + 1]), vs.extend(vk[1:done + 1])
                if done < n:
                    raise NonFiniteState(f"the state became non-finite at t = {t + done * hk:.6g} s")
                q, v = qk[-1].copy(), vk[-1].copy()
                if progress is not None:
                    progress(t_end, duration)
                continue
            for i in range(n):
                st = erk_step(model, RK4, accel, t + i * hk, q, v, hk)
                q, v = st.q, st.v
                stats["steps"] += 1
                stats["evaluations"] += st.evaluations
                if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                    raise NonFiniteState(f"the state became non-finite at t = {t + (i + 1) * hk:.6g} s")
                ts.append(t + (i + 1) * hk if i < n - 1 else t_end), qs.append(q), vs.append(v)
            if progress is not None:
                progress(t_end, duration)
    except (NonFiniteState, StepFailed) as exc:
        success, message = False, f"stopped: {exc}"
    settings = {"dt": h, "duration": duration, "interpolation": "hold", "control_rate": control_rate, "engine": engine,
                "motor_time_constant": motor_time_constant, "rotor_noise": dist.rotor_noise,
                "rotor_delay": delay * Tc, "seed": dist.seed, "rotor_speed_max": [float(x) for x in w_hi]}
    ts_a = np.array(ts)
    res = record_outputs(vehicle, ts_a, np.array(qs), np.array(vs), held, wind, method="rk4",
                         success=success, message=message, stats=stats, settings=settings)
    ref = getattr(controller, "reference", None)
    if ref is not None and hasattr(ref, "positions"):
        p_ref = ref.positions(ts_a)
    elif ref is not None:
        p_ref = np.array([ref(tk).position for tk in ts_a]).reshape(-1, 3)
    else:
        p_ref = np.repeat(res.q[:1, 0:3], len(ts_a), axis=0)
    err = np.linalg.norm(res.q[:, 0:3] - p_ref, axis=1)
    n_rot = vehicle.n_rotors
    stats_fn = getattr(controller, "statistics", None)
    return ClosedLoopResult(res, name, float(control_rate), np.array(cmd_t),
                            np.array(commanded).reshape(-1, n_rot), np.array(applied).reshape(-1, n_rot),
                            np.array(saturated, dtype=bool), p_ref, err, settings,
                            stats_fn() if callable(stats_fn) else None)


__all__ = ["run_closed_loop", "ClosedLoopResult", "Disturbances"]
