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
  thesis eq. 3.1.22); added to ``torques``;
* ``joint_accelerations`` (nv − 6,) [rad/s² or m/s²]: instead of torques and voltages, every
  joint follows a prescribed acceleration (an ideal servo); the body then moves by the hybrid
  dynamics (thesis eq. 3.1.12, :func:`mavpin.dynamics.pinocchio_dynamics.hybrid_dynamics`) and
  the joint torques it takes are recorded (and checked against the effort limits).

Replaying a trajectory: ``simulate(vehicle, traj)`` (or ``trajectory=traj``) with a
:class:`mavpin.trajectory.Trajectory` — a plan's ``PlanResult.trajectory`` or an earlier run's
``SimulationResult.trajectory`` — starts from its first state and applies its inputs open loop
by their own hold rules (:func:`trajectory_inputs`), over its duration, or over ``duration``
with ``simulate(vehicle, duration, trajectory=traj)`` (inputs held after its end). A plan replayed this way with ``dt`` equal to the plan replay's step ends where
:func:`optimal_control.replay.replay` ends (the same inputs, the same fourth-order Lie-group
scheme).

The :class:`SimulationResult` holds the trajectory (also as a
:class:`~mavpin.trajectory.Trajectory`, :attr:`SimulationResult.trajectory`) and, at every output time, the inputs, rotor
speeds, rotor wrenches and the aerodynamic wrench in ``{b}`` (thesis order (τ, f)), and the
mechanical and electrical power. A non-finite state stops the run with ``integration_ok=False``;
every limit the trajectory breaks (rotor speed limits, joint position/velocity/effort limits,
motor voltage/current limits: the inputs are applied unclipped) is listed in ``violations``, and
``success`` needs both: the final time reached and no violation. A run records at most
:data:`MAX_OUTPUT_SAMPLES` output times (``duration / dt``); more is refused before any work.

The command line (``mavpin simulate``) is in :mod:`mavpin.cli.simulate`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from .description.vehicle import Vehicle
from .dynamics.pinocchio_dynamics import ForwardDynamics, hybrid_dynamics, inverse_dynamics
from .integrate import DOPRI5, RK4, StepFailed, erk_step, error_norm
from .motor import motor_torque
from .signals import as_signal
from .simulate_outputs import SimulationResult, record_outputs
from .trajectory import Trajectory

METHODS = ("rk4", "adaptive")
ENGINES = ("pinocchio", "compiled", "auto")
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
    accelerations: object = None
    wind: object = None

    @property
    def continuous(self) -> bool:
        """False if an input is a zero-order hold (it jumps at its samples)."""
        return not any(getattr(s, "hold", False)
                       for s in (self.speeds, self.torques, self.voltages, self.accelerations))

    def __call__(self, t, v, q=None):
        """``(tau, omega_inputs)`` at ``t``; with prescribed joint accelerations the joint torques
        come from the hybrid dynamics at ``(q, v)`` (then ``q`` is needed)."""
        tau = np.zeros(self.vehicle.model.nv)
        if self.accelerations is not None:
            om = self.speeds(t) if self.speeds is not None else None
            tau[6:] = hybrid_dynamics(self.vehicle, q, v, self.accelerations(t), om, wind=self.wind, t=t)[1]
            return tau, om
        tau[6:] = self.torques(t)
        if self.voltages is not None:
            u = self.voltages(t)
            for (name, iv, sign, m), ui in zip(self.motors, u):
                tau[iv] += sign * motor_torque(m, ui, sign * v[iv])
        om = self.speeds(t) if self.speeds is not None else None
        return tau, om


def simulate(vehicle: Vehicle, duration: "float | Trajectory | None" = None, *, q0=None, v0=None,
             speeds=None, torques=None, voltages=None, joint_accelerations=None, t_grid=None,
             interpolation: str = "linear", method: str = "rk4", dt: float = 0.01,
             rtol: float = 1e-8, atol: float = 1e-10, wind=None, max_steps: int = 10_000_000,
             progress: Callable[[float, float], None] | None = None,
             trajectory: Trajectory | None = None, engine: str = "pinocchio", controller=None,
             control_rate: float = 200.0, disturbances=None,
             motor_time_constant: float = 0.02) -> SimulationResult:
    """Integrate the forward dynamics of ``vehicle`` over ``[0, duration]`` [s].

    q0, v0 : initial state (``docs/conventions.md``; default neutral and at rest).
    speeds, torques, voltages, joint_accelerations : inputs (module docstring); ``t_grid`` [s] is
        the time grid of every input given as samples, ``interpolation`` ``"linear"`` or ``"hold"``.
    trajectory : a :class:`~mavpin.trajectory.Trajectory` to replay open loop (may also be passed
        in place of ``duration``): its first state and its inputs (:func:`trajectory_inputs`);
        then ``q0``, ``v0``, the inputs and ``t_grid`` must not be given, and ``duration``
        defaults to the trajectory's.
    method : ``"rk4"`` (fixed step ``dt``) or ``"adaptive"`` (Dormand–Prince 5(4), tolerances
        ``rtol``/``atol`` on the tangent-space error, see :func:`_scale`; output every ``dt``).
    wind : constant world wind [m/s] or ``f(p_s, t)`` (:mod:`mavpin.wind`), for wings/body drag.
    progress : optional ``progress(t, duration)`` called after every output time.
    engine : ``"pinocchio"`` (default: ABA with the rotor and aerodynamic wrenches,
        :class:`~mavpin.dynamics.pinocchio_dynamics.ForwardDynamics`) or ``"compiled"`` (the same RK4
        step of the closed form compiled to C, :mod:`mavpin.compiled_step`; ``method="rk4"``,
        inputs held over each step — constants, or samples with ``interpolation="hold"`` on the
        step grid — no voltages or joint accelerations, and a constant wind or one written with
        CasADi-aware operations; the result agrees with the Pinocchio engine to rounding), or
        ``"auto"``: the compiled engine where it applies, else the Pinocchio engine, the reason in
        the result's ``settings["engine_note"]``.
    controller : a feedback controller ``controller(t, q, v)`` (:mod:`mavpin.control`): the run is
        closed loop (:func:`mavpin.control.closed_loop.run_closed_loop`, with ``control_rate`` [Hz],
        ``disturbances`` and ``motor_time_constant`` [s]) and returns a
        :class:`~mavpin.control.closed_loop.ClosedLoopResult` (its ``run`` is the SimulationResult);
        open-loop inputs and a trajectory to replay cannot be given with it.
    Raises ``ValueError`` for a bad argument, and when ``duration / dt`` exceeds
    :data:`MAX_OUTPUT_SAMPLES` (before allocating anything).
    """
    if controller is not None:
        given = [k for k, x in (("speeds", speeds), ("torques", torques), ("voltages", voltages),
                                ("joint_accelerations", joint_accelerations), ("t_grid", t_grid),
                                ("trajectory", trajectory if trajectory is not None else
                                 (duration if isinstance(duration, Trajectory) else None))) if x is not None]
        if given or method != "rk4" or engine not in ("pinocchio", "auto"):
            raise ValueError(f"simulate: a controller drives the rotors; {', '.join(given) or 'method/engine'} "
                             "cannot be given with it (closed loop: RK4 on the Pinocchio model)")
        from .control.closed_loop import run_closed_loop

        return run_closed_loop(vehicle, duration, controller, q0=q0, v0=v0, control_rate=control_rate,
                               dt=dt, wind=wind, disturbances=disturbances,
                               motor_time_constant=motor_time_constant, progress=progress)
    if engine not in ENGINES:
        raise ValueError(f"engine={engine!r}: use one of {ENGINES}")
    if isinstance(duration, Trajectory):
        if trajectory is not None:
            raise ValueError("simulate: a trajectory was passed twice (as duration and as trajectory=)")
        trajectory, duration = duration, None
    if trajectory is not None:
        given = [k for k, x in (("q0", q0), ("v0", v0), ("speeds", speeds), ("torques", torques),
                                ("voltages", voltages), ("joint_accelerations", joint_accelerations),
                                ("t_grid", t_grid)) if x is not None]
        if given:
            raise ValueError(f"simulate: {', '.join(given)} cannot be given with a trajectory to replay "
                             "(its first state and its inputs are used)")
        rep = trajectory_inputs(vehicle, trajectory)
        q0, v0 = rep["q0"], rep["v0"]
        speeds, torques, joint_accelerations = rep["speeds"], rep["torques"], rep["joint_accelerations"]
        duration = trajectory.duration if duration is None else duration
    if duration is None:
        raise ValueError("simulate: give a duration [s] (or a trajectory to replay)")
    if method not in METHODS:
        raise ValueError(f"method={method!r}: use one of {METHODS}")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r} s; it must be a finite number > 0")
    if not (np.isfinite(dt) and 0 < dt):
        raise ValueError(f"dt = {dt!r} s; it must be a finite number > 0")
    output_count(duration, dt)
    t_out = None if trajectory is None else replay_times(trajectory.t - trajectory.t[0], duration, dt)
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
    if joint_accelerations is not None and (torques is not None or voltages is not None):
        raise ValueError("simulate: joint_accelerations prescribe the joints; torques and voltages "
                         "cannot be given with them")
    controls = _Controls(
        vehicle,
        as_signal(speeds, n_in, "speeds", t_grid, interpolation) if n_in else None,
        as_signal(torques, model.nv - 6, "torques", t_grid, interpolation),
        None if voltages is None else as_signal(voltages, len(motors), "voltages", t_grid, interpolation),
        motors,
        None if joint_accelerations is None else as_signal(joint_accelerations, model.nv - 6,
                                                            "joint_accelerations", t_grid, interpolation),
        wind)

    forward = ForwardDynamics(vehicle, wind)  # one workspace, rotor actions precomputed

    def accel(t, qq, vv):
        if not (np.all(np.isfinite(qq)) and np.all(np.isfinite(vv))):
            raise NonFiniteState(f"the state became non-finite at t = {t:.6g} s")
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported just below
            if controls.accelerations is not None:
                qdd = controls.accelerations(t)
                om = controls.speeds(t) if controls.speeds is not None else None
                a = np.concatenate([hybrid_dynamics(vehicle, qq, vv, qdd, om, wind=wind, t=t)[0], qdd])
            else:
                tau, om = controls(t, vv)
                a = forward(qq, vv, tau, om, t)
        if not np.all(np.isfinite(a)):
            raise NonFiniteState(f"the acceleration became non-finite at t = {t:.6g} s")
        return a

    if t_out is None:
        n_out = int(np.floor(duration / dt + 1e-9))  # output_count() checked the total above
        t_out = np.arange(n_out + 1) * dt
        if t_out[-1] < duration - 1e-12 * duration:
            t_out = np.append(t_out, duration)
    ts, qs, vs = [0.0], [q.copy()], [v.copy()]
    stats = {"steps": 0, "rejected": 0, "evaluations": 0}
    success, message = True, "integration reached the final time"
    engine_note = None
    if engine == "auto":  # the compiled step where it applies, else Pinocchio (and why)
        engine_note = _compiled_refusal(controls, method)
        if engine_note is None:
            try:
                compiled_stepper(vehicle, wind)
            except ValueError as exc:  # e.g. a wind field the generated code cannot express
                engine_note = str(exc)
        engine = "pinocchio" if engine_note else "compiled"
    try:
        if engine == "compiled":
            _run_compiled(vehicle, controls, wind, q, v, t_out, ts, qs, vs, stats, method, progress, duration)
        elif method == "rk4":
            _run_fixed(model, accel, q, v, t_out, ts, qs, vs, stats, max_steps, progress, duration)
        else:
            _run_adaptive(model, accel, q, v, t_out, ts, qs, vs, stats, rtol, atol, max_steps,
                          progress, duration, dt, fsal=controls.continuous)
    except NonFiniteState as exc:
        success, message = False, f"stopped: {exc}"
    except (_StepFailure, StepFailed) as exc:
        success, message = False, f"stopped: {exc}"
    settings = {"dt": dt, "rtol": rtol, "atol": atol, "duration": duration, "interpolation": interpolation}
    if trajectory is not None:
        settings["replayed"] = {k: trajectory.meta.get(k) for k in ("source", "vehicle", "vehicle_file")}
    if engine == "compiled":
        settings["engine"] = "compiled"
    if engine_note:
        settings["engine_note"] = f"the Pinocchio engine ran (the compiled one does not apply: {engine_note})"
    return record_outputs(vehicle, np.array(ts), np.array(qs), np.array(vs), controls, wind,
                          method=method, success=success, message=message, stats=stats,
                          settings=settings)


_STEPPERS: dict = {}


def compiled_stepper(vehicle: Vehicle, wind=None):
    """The :class:`~mavpin.compiled_step.CompiledStepper` of ``vehicle`` in ``wind``, made once per
    process (the compiled library itself is cached on disk)."""
    from .compiled_step import CompiledStepper
    from .wind import as_wind

    w = as_wind(wind)
    key = (id(vehicle), id(vehicle.model), None if w.velocity is None else tuple(w.velocity), w.function)
    hit = _STEPPERS.get(key)
    if hit is None or hit[0] is not vehicle:
        if len(_STEPPERS) > 16:
            _STEPPERS.clear()
        hit = _STEPPERS[key] = (vehicle, CompiledStepper(vehicle, wind))
    return hit[1]


def _held(signal) -> bool:
    """True when the signal is constant over every step of a grid it is sampled on."""
    return signal is None or signal.constant is not None or signal.hold


def _compiled_refusal(controls, method) -> str | None:
    """Why the compiled engine cannot take this run (``None``: it can)."""
    if method != "rk4":
        return "engine='compiled' integrates with RK4 (method='rk4')"
    if controls.voltages is not None or controls.accelerations is not None:
        return ("engine='compiled' takes rotor speeds and joint torques (no voltages or "
                "joint_accelerations); use engine='pinocchio'")
    if not (_held(controls.speeds) and _held(controls.torques)):
        return ("engine='compiled' holds the inputs over each step: give constants, or samples "
                "with interpolation='hold' (a callable or linear samples vary within a step; "
                "use engine='pinocchio')")
    return None


def _run_compiled(vehicle, controls, wind, q, v, t_out, ts, qs, vs, stats, method, progress, duration):
    """RK4 steps between the output times by the compiled step, the inputs taken at each step's
    start (held over it); chunks of up to 1000 steps per call."""
    refusal = _compiled_refusal(controls, method)
    if refusal:
        raise ValueError(refusal)
    stepper = compiled_stepper(vehicle, wind)
    t_out = np.asarray(t_out, dtype=float)
    h = np.diff(t_out)
    k = 0
    while k < len(h):
        # a chunk of equal steps (the last step of a run may be shorter)
        j = k + 1
        while j < len(h) and j - k < 1000 and abs(h[j] - h[k]) <= 1e-9 * h[k]:  # equal up to the rounding of t_out
            j += 1
        times = t_out[k:j]
        tau = np.array([controls.torques(tk) for tk in times]).reshape(j - k, vehicle.model.nv - 6)
        om = None if controls.speeds is None else np.array([controls.speeds(tk) for tk in times])
        qk, vk, done = stepper.run(q, v, j - k, tau, om, float(t_out[k]), float(h[k]))
        stats["steps"] += done
        stats["evaluations"] += 4 * done
        ts.extend(float(x) for x in t_out[k + 1:k + 1 + done])
        qs.extend(qk[1:done + 1]), vs.extend(vk[1:done + 1])
        if done < j - k:
            raise NonFiniteState(f"the state became non-finite at t = {t_out[k + done]:.6g} s")
        q, v = qk[-1], vk[-1]
        k = j
        if progress is not None:
            progress(float(t_out[k]), duration)


def replay_times(nodes, duration: float, dt: float) -> np.ndarray:
    """Output times of a replay: every sample time of the trajectory (``nodes``, from 0) up to
    ``duration``, each interval cut into the fewest equal steps of at most ``dt`` [s], then
    ``duration``. The steps then start and end exactly on the samples, where a held input
    (``"hold"``) jumps, so each step sees one value of it (the fixed-step scheme keeps its order)."""
    nodes = np.asarray(nodes, dtype=float)
    nodes = nodes[nodes < duration - 1e-12 * duration]
    edges = np.append(nodes, duration) if nodes.size else np.array([0.0, duration])
    out = [edges[:1]]
    for a, b in zip(edges[:-1], edges[1:]):
        n = max(1, int(np.ceil((b - a) / dt - 1e-9)))
        out.append(a + (b - a) * np.arange(1, n) / n)
        out.append(np.array([b]))
    t = np.concatenate(out)
    if t.size > MAX_OUTPUT_SAMPLES:
        output_count(duration, duration / t.size)  # raises with the usual message
    return t


def trajectory_inputs(vehicle: Vehicle, trajectory: Trajectory) -> dict:
    """What :func:`simulate` replays of ``trajectory`` on ``vehicle``: ``{"q0", "v0", "speeds",
    "torques", "joint_accelerations"}``, the inputs as :class:`~mavpin.signals.Signal` objects
    (or ``None``) that apply each group by its own hold rule, at time ``trajectory.t[0] + t``.

    ``rotor_speeds`` are matched to ``vehicle.input_rotors`` by name, ``joint_torques`` /
    ``joint_accelerations`` to ``vehicle.joints`` by name (joints without a torque get none; with
    accelerations every joint needs one). ``joint_accelerations`` take precedence over
    ``joint_torques`` (a run driven by accelerations records the torques they took). A
    ``voltages`` group is not replayed: the torques it produced are in ``joint_torques``.
    Raises ``ValueError`` when the trajectory does not fit the vehicle (a different model, rotor
    mode or joints), naming what differs.
    """
    model = vehicle.model
    who = f"trajectory of {trajectory.meta.get('vehicle', '?')!r} ({trajectory.meta.get('source', '?')})"
    if (trajectory.q.shape[1], trajectory.v.shape[1]) != (model.nq, model.nv) \
            or tuple(trajectory.joint_names) != tuple(vehicle.joint_names):
        mode = trajectory.meta.get("rotor_model")
        raise ValueError(f"{who} has nq = {trajectory.q.shape[1]}, nv = {trajectory.v.shape[1]} and joints "
                         f"{list(trajectory.joint_names)}; vehicle {vehicle.name!r} (rotors "
                         f"{vehicle.rotor_mode!r}) has nq = {model.nq}, nv = {model.nv} and joints "
                         f"{list(vehicle.joint_names)}" + (f": load it with rotors={mode!r}" if mode else ""))
    t0 = float(trajectory.t[0])
    times = trajectory.t - t0

    def signal(group, order, n, name, fill_missing: bool):
        rule = trajectory.input_rules[group]
        have = trajectory.input_names[group]
        unknown = [x for x in have if x not in order]
        missing = [x for x in order if x not in have]
        if unknown or (missing and not fill_missing):
            raise ValueError(f"{who}: input {group!r} has {list(have)}; vehicle {vehicle.name!r} needs "
                             f"{list(order)}" + (f" (unknown: {unknown})" if unknown else f" (missing: {missing})"))
        cols = [have.index(x) if x in have else None for x in order]

        def pick(row):
            return np.array([0.0 if c is None else row[c] for c in cols])

        if rule == "hermite":
            f = trajectory.input_function(group, t0)
            return as_signal(lambda t: pick(f(t)), n, name)
        values = np.array([pick(row) for row in trajectory.inputs[group]]).reshape(trajectory.K, n)
        if trajectory.K == 1:
            return as_signal(values[0], n, name)
        return as_signal(values, n, name, times, rule)

    out = {"q0": trajectory.q[0].copy(), "v0": trajectory.v[0].copy(), "speeds": None, "torques": None,
           "joint_accelerations": None}
    rotors = [r.name for r in vehicle.input_rotors]
    if rotors:
        if "rotor_speeds" not in trajectory.inputs:
            raise ValueError(f"{who} has no rotor_speeds; vehicle {vehicle.name!r} needs the speeds of {rotors}")
        out["speeds"] = signal("rotor_speeds", rotors, len(rotors), "speeds", False)
    joints = list(vehicle.joint_names)
    if joints and "joint_accelerations" in trajectory.inputs:
        out["joint_accelerations"] = signal("joint_accelerations", joints, len(joints), "joint_accelerations", False)
    elif joints and "joint_torques" in trajectory.inputs:
        out["torques"] = signal("joint_torques", joints, len(joints), "torques", True)
    return out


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






__all__ = ["simulate", "compiled_stepper", "ENGINES", "trajectory_inputs", "replay_times", "Trajectory", "SimulationResult", "METHODS", "MAX_OUTPUT_SAMPLES", "output_count", "NonFiniteState", "motor_joints",
           "state_with_rotor_speeds", "holding_torques", "hover_initial_condition"]
