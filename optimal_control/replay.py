"""Independent verification of a plan: replay its rotor speeds through Pinocchio's ABA.

The optimal rotor speeds, interpolated exactly as the transcription implies
(:attr:`PlanResult.speed_function`: piecewise linear for multiple shooting, cubic B-spline
for the thesis transcription), drive Pinocchio's forward dynamics (``pin.aba`` with the rotor
thrusts and drag torques as external forces, thesis eq. 3.1.5). The state is integrated on
the Lie group with ``pin.integrate`` by a Runge–Kutta–Munthe-Kaas scheme of order 4
(:func:`mavpin.integrate.erk_step` with the RK4 tableau; stage increments by the ``dexp⁻¹``
series ``v + ½ [Ω, v] + (1/12) [Ω, [Ω, v]]``, :func:`mavpin.lie.dexp_inv_series`),
``substeps`` steps per transcription interval. Nothing of the CasADi
model is reused except the rotor-speed trajectory, so a wrong dynamics, a wrong integrator or a
wrong interpolation shows up as a terminal error.

Joints: a plan with ``actuation="torque"`` applies its piecewise-constant joint torques (forward
dynamics), one with ``"acceleration"`` prescribes its piecewise-constant joint accelerations
(hybrid dynamics, the torques they take checked against the effort limits). A plan with
``"servo"`` (first-order position servos) feeds each servo the plan's command ``θ_c(t)``
(:class:`~optimal_control.result.ServoCommand`) and lets the servo law move the joint: the
prescribed joint acceleration is the servo's response

    ``θ̈ = (θ̇_c − θ̇)/T_s + (θ_c − θ − T_s θ̇)/T_s²``

with the time constants ``T_s`` of the *replay's* plant. It is the time derivative of
``θ̇ = (θ_c − θ)/T_s`` with the invariant ``e = θ_c − θ − T_s θ̇`` fed back: ``ė = −e/T_s``, so
an error of the integration decays instead of accumulating. When ``T_s`` is the plan's, the
replayed joint follows the plan's parabola exactly (``e ≡ 0``); a servo whose ``T_s`` differs
from the plan's flies another motion and the replay shows the miss. The steps are at most
``T_s/2`` long (more substeps when needed: the servo loop is a double pole at ``−1/T_s``).

The dynamics model is the plant's :class:`~mavpin.description.vehicle.Vehicle` (via
:func:`mavpin.dynamics.pinocchio_dynamics.forward_dynamics`: joints, rotor, wing and body-drag
wrenches, wind) when it has one, else (the Table 4.1 constants) a one-body Pinocchio model built
from the plant's mass and inertia with the wrench ``K θ̇²`` applied to the free-flyer joint.
A plant whose rotors keep their spin (``load_plant(..., rotors="bodies")``) is replayed on the
vehicle loaded with its rotors as bodies, each rotor joint driven at the plan's speed
(:class:`_RotorBodies`).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from mavpin.integrate import RK4, StepFailed, erk_step
from mavpin.spatial import force_to_pin, inertia_to_pin, motion_from_pin
from mavpin.state import VehicleState, pose_from_pin

from .plant import HYBRID_ACTUATIONS
from .result import PlanResult, ReplayReport

SPIN_NOTE = "; Pinocchio with the rotors as bodies"
"""Added to the replay's method for a plant whose rotors keep their spin (:class:`_RotorBodies`)."""

REPLAY_DEXP_ORDER = 2
"""Order of the ``dexp⁻¹`` series in the replay's RKMK4 steps (:func:`mavpin.lie.dexp_inv_series`;
order 2 keeps RK4's order 4)."""


class _PlantModel:
    """Pinocchio free-flyer model of a plant, rotors as the body wrench ``K θ̇²``."""

    def __init__(self, plant):
        self.plant = plant
        vehicle = getattr(plant, "vehicle", None)
        self.vehicle = vehicle
        if vehicle is None:
            m = pin.Model()
            j = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
            m.appendBodyToJoint(j, inertia_to_pin(plant.G_b), pin.SE3.Identity())
            m.gravity = pin.Motion(np.concatenate([plant.gravity_world, np.zeros(3)]))
            self.model = m
            self.data = m.createData()

    def acceleration(self, q, v, speeds, tau=None, t: float = 0.0):
        if self.vehicle is not None:
            from mavpin.dynamics.pinocchio_dynamics import forward_dynamics

            tau = np.zeros(self.vehicle.model.nv) if tau is None else tau
            return forward_dynamics(self.vehicle, q, v, tau, omega_inputs=speeds,
                                    wind=getattr(self.plant, "wind", None), t=t)
        fext = pin.StdVec_Force()
        fext.append(pin.Force.Zero())
        fext.append(pin.Force(force_to_pin(self.plant.K @ (speeds * speeds))))
        return pin.aba(self.model, self.data, q, v, np.zeros(6), fext).copy()

    @property
    def pin_model(self):
        return self.vehicle.model if self.vehicle is not None else self.model


class _RotorBodies:
    """Pinocchio model of a plant's vehicle with its rotors as bodies, for a plan whose plant
    keeps the rotors' spin (:meth:`~optimal_control.plant.Plant.with_rotor_spin`).

    The replay's state stays in the layout of the plant's lumped model; at each evaluation it is
    placed into the model loaded with ``rotors="bodies"`` (the vehicle's URDF again): free flyer
    and actuated joints copied by name, each rotor joint at angle zero (its angle does not enter
    the dynamics of a rotor symmetric about its axis; the planner refuses others) turning at the
    plan's speed. The rotor joints' accelerations are prescribed, ``θ̈_i = ẇ_i`` (the plan's
    piecewise-constant rotor-speed rates), and so are the accelerations of joints driven by
    acceleration or servo; the free flyer's (and torque-driven joints') accelerations solve the
    mixed problem ``M_uu a_u = τ_u − h_u`` with ``h = RNEA(q, v, a)`` at ``a_u = 0`` and ``M``
    from CRBA. So the rotors' gyroscopic and spin-up torques come from Pinocchio's multibody
    recursion, not from the closed form's spin term the plan used."""

    def __init__(self, plant):
        import mavpin

        lumped = plant.vehicle
        self.plant = plant
        self.vehicle = vb = mavpin.load_vehicle(str(lumped.source), rotors="bodies", drag=lumped.drag)
        mb, ml = vb.model, lumped.model
        self.data = mb.createData()
        by_name = {r.name: r for r in vb.body_rotors}
        missing = [n for n in plant.rotor_names if n not in by_name]
        if missing or len(vb.body_rotors) != len(plant.rotor_names):
            raise ValueError(f"replay with rotor bodies: {lumped.source} loaded with rotors='bodies' has rotor "
                             f"bodies {sorted(by_name)}, the plan's plant {list(plant.rotor_names)}")
        rotors = [by_name[n] for n in plant.rotor_names]
        self.rotor_v = np.array([mb.joints[r.joint_id].idx_v for r in rotors], dtype=int)
        self.rotor_dir = np.array([float(r.direction) for r in rotors])
        q_map, v_map = list(range(7)), list(range(6))  # lumped index -> index in the model with bodies
        for j in range(2, ml.njoints):
            name = ml.names[j]
            if not mb.existJointName(name):
                raise ValueError(f"replay with rotor bodies: joint {name!r} of {lumped.source} is not in its "
                                 "model with rotor bodies")
            jl, jb = ml.joints[j], mb.joints[mb.getJointId(name)]
            q_map += range(jb.idx_q, jb.idx_q + jb.nq)
            v_map += range(jb.idx_v, jb.idx_v + jb.nv)
        self.q_map, self.v_map = np.array(q_map, dtype=int), np.array(v_map, dtype=int)
        self.q0 = pin.neutral(mb)

    def placed(self, q, v, speeds):
        """``(q_b, v_b)`` of the model with rotor bodies for the lumped ``(q, v)`` and rotor speeds."""
        qb, vb = self.q0.copy(), np.zeros(self.vehicle.model.nv)
        qb[self.q_map], vb[self.v_map] = q, v
        vb[self.rotor_v] = self.rotor_dir * speeds
        return qb, vb

    def mixed(self, q, v, speeds, rates, tau, known=(), known_accelerations=(), t: float = 0.0):
        """``(a, τ)``: ``v̇`` and the generalised forces, both (nv,) in the lumped layout, at the
        lumped ``(q, v)``. ``rates``: the rotor-speed rates [rad/s²]; ``known``: lumped ``v``
        indices of the joints driven by acceleration, ``known_accelerations`` theirs; ``tau``
        (nv,): the forces on the other joints (the free flyer's are zero); ``t`` [s] for the wind."""
        from mavpin.dynamics.pinocchio_dynamics import external_forces

        m, d = self.vehicle.model, self.data
        qb, vb = self.placed(q, v, speeds)
        ab, taub = np.zeros(m.nv), np.zeros(m.nv)
        taub[self.v_map] = tau
        given = np.concatenate([self.rotor_v, self.v_map[np.asarray(known, dtype=int)]])
        ab[given] = np.concatenate([self.rotor_dir * rates, np.asarray(known_accelerations, dtype=float)])
        u = np.setdiff1d(np.arange(m.nv), given)
        fext = external_forces(self.vehicle, qb, vb, wind=self.plant.wind, t=t)
        h = pin.rnea(m, d, qb, vb, ab, fext)
        M = pin.crba(m, d, qb)
        ab[u] = np.linalg.solve(M[np.ix_(u, u)], taub[u] - h[u])
        tb = pin.rnea(m, d, qb, vb, ab, fext)
        return ab[self.v_map], tb[self.v_map]


def _initial_state(model: pin.Model, result: PlanResult, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio ``(q, v)`` at the plan's node ``k`` (default the first): pose, body twist, joint
    positions and rates; joints the plan does not hold are at rest at zero."""
    plant = result.plant
    layout = [model.joints[j].nq for j in range(2, model.njoints)]  # joints after the free flyer
    th, thd = np.zeros(len(layout)), np.zeros(len(layout))
    if getattr(plant, "tree", None) is not None and model is plant.vehicle.model and plant.n_joints:
        th, thd = result.joint_positions[k], result.joint_rates[k]
    T = result.poses[k]
    return VehicleState(T[:3, 3], T[:3, :3], result.twists[k], th, thd, layout).as_pin()


def _hybrid(result: PlanResult) -> bool:
    """Whether the plan's joints are prescribed by accelerations (``"acceleration"``, ``"servo"``)."""
    return result.extra.get("joint_actuation") in HYBRID_ACTUATIONS


def servo_substeps(result: PlanResult, substeps: int) -> int:
    """``substeps`` per interval, raised for a servo plan so that a step is at most ``T_s / 2``
    (the smallest time constant of the replay's plant; explicit RK4 on the servo's double pole
    at ``−1/T_s`` needs ``h < 2.8 T_s``)."""
    if result.servo_command is None:
        return substeps
    T = np.asarray(result.plant.servo_time_constants, dtype=float)
    if not np.all(np.isfinite(T) & (T > 0)):
        missing = [j.name for j, t in zip(result.plant.joints, T) if not (np.isfinite(t) and t > 0)]
        raise ValueError(f"replay of a servo plan: the plant's joints {missing} have no servo time constant")
    return max(int(substeps), int(np.ceil(2.0 * (result.duration / result.N) / float(T.min()))))


def _joint_positions(plant, qi, near) -> np.ndarray:
    """The actuated joints' positions in ``qi`` [rad or m]; a continuous joint's angle (``(cos,
    sin)`` in ``q``) on the turn nearest ``near`` (m,)."""
    out = np.empty(plant.n_joints)
    for k, j in enumerate(plant.joints):
        if j.nq == 1:
            out[k] = qi[j.idx_q]
        else:
            a = np.arctan2(qi[j.idx_q + 1], qi[j.idx_q])
            out[k] = near[k] + (a - near[k] + np.pi) % (2 * np.pi) - np.pi
    return out


def _stepper(result: PlanResult, pm, model, h: float):
    """``make(step) -> (accel, joint input, stage torques)`` for the replay step ``step`` of
    length ``h``: the plan's rotor speeds, and its joint torques (forward dynamics), joint
    accelerations (hybrid dynamics) or servo commands (hybrid dynamics with the accelerations of
    the servo law, module docstring); for the hybrid dynamics the stage torques, rates and
    accelerations are collected for the checks."""
    from mavpin.dynamics.pinocchio_dynamics import hybrid_dynamics

    plant = result.plant
    m = getattr(plant, "n_joints", 0)
    joint_input = result.extra.get("joint_input_function")
    hybrid = _hybrid(result)
    servo = result.servo_command if m else None
    T = np.asarray(plant.servo_time_constants, dtype=float) if servo is not None else None
    idx = [j.idx_v for j in plant.joints] if m else []
    jv = [i - 6 for i in idx]
    H = result.duration / result.N
    bodies = _RotorBodies(plant) if getattr(plant, "spinning_rotors", False) else None
    if bodies is not None and result.speed_interpolation != "linear":
        raise ValueError("replay with rotor bodies needs piecewise-linear rotor speeds (multiple shooting); "
                         f"this plan's are {result.speed_interpolation!r}")

    def make(step):
        t0 = step * h
        tau = np.zeros(model.nv)
        uj = joint_input(t0 + 0.5 * h) if m else None
        k = int(min(max(np.floor((t0 + 0.5 * h) / H), 0), result.N - 1))  # the plan's interval
        if m and not hybrid:
            tau[idx] = uj
        stage_torques = []

        def _servo_or_plan(qi, vi, t):
            """The actuated joints' prescribed accelerations (m,): the plan's, or the servo law's."""
            if servo is None:
                return np.asarray(uj, dtype=float)
            c, cd = servo.local(k, t)
            th, thd = _joint_positions(plant, qi, c), vi[idx]
            return (cd - thd) / T + (c - th - T * thd) / (T * T)

        def accel(t, qi, vi):
            speeds = result.speed_function(t)
            if bodies is not None:  # Pinocchio with rotor bodies: the spin from the multibody model
                qdd = _servo_or_plan(qi, vi, t) if m and hybrid else ()
                rates = (result.speeds[k + 1] - result.speeds[k]) / H
                a, tl = bodies.mixed(qi, vi, speeds, rates, tau, idx if len(qdd) else (), qdd, t=t)
                if m and hybrid:
                    stage_torques.append((tl[idx], vi[idx], qdd))
                return a
            if m and hybrid:
                qdd = np.zeros(model.nv - 6)
                qdd[jv] = _servo_or_plan(qi, vi, t)  # the servo's response: module docstring
                a_b, tau_j = hybrid_dynamics(plant.vehicle, qi, vi, qdd, omega_inputs=speeds,
                                             wind=plant.wind, t=t)
                stage_torques.append((tau_j[jv], vi[idx], qdd[jv]))
                return np.concatenate([a_b, qdd])
            return pm.acceleration(qi, vi, speeds, tau, t)

        return accel, uj, stage_torques

    return make


def _command_violations(result: PlanResult, t: float, tol: float) -> list[str]:
    """Servo commands of the plan at time ``t`` beyond the command range of the replay plant's
    servos by more than ``tol`` [rad or m]."""
    cmd = result.servo_command
    if cmd is None:
        return []
    c = cmd(t)
    out = []
    for k, j in enumerate(result.plant.joints):
        sv = j.servo
        if sv is not None and not (sv.command_lower - tol <= c[k] <= sv.command_upper + tol):
            out.append(f"servo command {c[k]:.6g} of joint {j.name!r} outside [{sv.command_lower:g}, "
                       f"{sv.command_upper:g}] at t={t:.3f} s")
    return out


def rkmk4_step(model, t, q, v, h, accel):
    """One RKMK4 step of ``(q, v)`` from time ``t`` [s] (:func:`mavpin.integrate.erk_step` with
    the RK4 tableau and the ``dexp⁻¹`` series of order 2 on the free flyer); ``accel(t, q, v)``."""
    step = erk_step(model, RK4, accel, t, q, v, h, dexp_order=REPLAY_DEXP_ORDER)
    return step.q, step.v


def _safe_step(model, t, q, v, h, accel):
    """:func:`rkmk4_step`, or ``None`` when the state leaves the finite numbers (a diverging
    replay; Pinocchio refuses a non-finite configuration)."""
    try:
        q2, v2 = rkmk4_step(model, t, q, v, h, accel)
    except (ValueError, StepFailed):
        return None
    if not (np.all(np.isfinite(q2)) and np.all(np.isfinite(v2))) or np.abs(v2).max() > 1e8:
        return None
    return q2, v2


def interval_defects(result: PlanResult, substeps: int = 10) -> tuple[float, float, float]:
    """Largest position [m] and rotation [rad] defect, and the sum of the position defects [m],
    when every interval is replayed alone: from the plan's node ``k`` through Pinocchio to
    ``t_{k+1}``, compared with node ``k + 1``.

    An end-to-end miss far above the summed defects means the open-loop motion is unstable (any
    integrator's errors grow along it): the plan is consistent with the dynamics but cannot be
    flown without feedback. A miss of the order of the summed defects means the plan's own
    integration is too coarse.
    """
    pm = _PlantModel(result.plant)
    model = pm.pin_model
    substeps = servo_substeps(result, substeps)
    h = result.duration / (result.N * substeps)
    make = _stepper(result, pm, model, h)
    dp = dr = total = 0.0
    for k in range(result.N):
        q, v = _initial_state(model, result, k)
        for j in range(substeps):
            nxt = _safe_step(model, (k * substeps + j) * h, q, v, h, make(k * substeps + j)[0])
            if nxt is None:
                return float("inf"), float("inf"), float("inf")
            q, v = nxt
        T = pose_from_pin(q[:7])
        Tn = result.poses[k + 1]
        e = float(np.linalg.norm(T[:3, 3] - Tn[:3, 3]))
        dp, total = max(dp, e), total + e
        dr = max(dr, float(np.linalg.norm(pin.log3(T[:3, :3].T @ Tn[:3, :3]))))
    return dp, dr, total


def open_loop_gain(result: PlanResult, substeps: int = 10, eps: float = 1e-7,
                   start: int = 0) -> tuple[float, float]:
    """How much the open-loop replay amplifies a small error of the state at node ``start``
    (default the first): ``(gain, rate)``, ``gain`` the largest singular value of
    ``∂p_end/∂x_start`` [m per unit of state] and ``rate = ln(gain) / (t_f − t_start)`` [1/s].

    ``x_start`` is Pinocchio's tangent state at the node (free-flyer ``(v, ω)`` displacement [m,
    rad] and joint displacements, then the velocities): each direction is perturbed by ``eps``
    and the plan's inputs replayed through Pinocchio exactly as :func:`replay` does (forward
    differences). With interval defects ``δ`` (:func:`interval_defects`), a replay ends within
    about ``gain · δ`` of the plan when the plan's own integration is accurate, so a plan whose
    ``gain`` exceeds ``1e−3 m / δ`` cannot be verified open loop however the NLP is solved.
    """
    pm = _PlantModel(result.plant)
    model = pm.pin_model
    N, tf = result.N, result.duration
    substeps = servo_substeps(result, substeps)
    h = tf / (N * substeps)
    make = _stepper(result, pm, model, h)

    def end(q, v):
        for step in range(start * substeps, N * substeps):
            nxt = _safe_step(model, step * h, q, v, h, make(step)[0])
            if nxt is None:
                return None
            q, v = nxt
        return q[:3].copy()

    q0, v0 = _initial_state(model, result, start)
    p_ref = end(q0.copy(), v0.copy())
    if p_ref is None:
        return float("inf"), float("inf")
    nv = model.nv
    G = np.zeros((3, 2 * nv))
    for i in range(2 * nv):
        dq = np.zeros(nv)
        q, v = q0.copy(), v0.copy()
        if i < nv:
            dq[i] = eps
            q = pin.integrate(model, q0, dq)
        else:
            v[i - nv] += eps
        p = end(q, v)
        if p is None:
            return float("inf"), float("inf")
        G[:, i] = (p - p_ref) / eps
    gain = float(np.linalg.svd(G, compute_uv=False)[0])
    span = tf * (1.0 - start / N)
    return gain, (float(np.log(gain) / span) if gain > 0 and span > 0 else float("nan"))


def _limit_violations(plant, t, q, v, tol: float = 1e-6, rate_tol: float = 1e-6,
                      rate_limits=None) -> list[str]:
    """Limits of the plant broken at state ``(q, v)`` at time ``t``: joint positions beyond their
    limits by more than ``tol``, rates beyond their velocity limit (the URDF's, or ``rate_limits``
    (m,) of the problem) by more than ``rate_tol`` (the replay passes the plan's final
    tolerances: the NLP bounds the nodes, and between nodes a joint may overshoot a bound by a
    little)."""
    out = []
    for k, j in enumerate(getattr(plant, "joints", ())):
        x, xd = q[j.idx_q], v[j.idx_v]
        vmax = j.velocity if rate_limits is None else rate_limits[k]
        if 0 < vmax < np.inf and abs(xd) > vmax + rate_tol:
            out.append(f"joint {j.name!r} rate {xd:.6g} beyond ±{vmax:g} at t={t:.3f} s")
        if plant.vehicle.model.joints[j.joint_id].nq != 1:
            continue  # continuous joint: no position limit
        if x < j.lower - tol or x > j.upper + tol:
            out.append(f"joint {j.name!r} at {x:.6g} outside [{j.lower:g}, {j.upper:g}] at t={t:.3f} s")
    return out


def _motor_violations(plant, speeds, t: float, q=None, v=None) -> list[str]:
    """Rotor motors beyond their voltage or current limit at rotor speeds ``speeds`` (thesis
    eq. 3.1.22) with their steady drag torque: ``κ θ̇²``, or for airflow-dependent rotors the
    torque at the replayed state ``(q, v)`` (:meth:`Plant.rotor_torques_at`)."""
    from mavpin.motor import motor_current, motor_voltage

    out = []
    if not any(m is not None for m in plant.motors):
        return out
    if q is not None and getattr(plant, "airflow_rotors", False):
        from mavpin.state import VehicleState

        s = VehicleState.from_pin(plant.vehicle, q, v)
        torques = [float(x) for x in plant.rotor_torques_at(s.R_sb, s.p_sb, s.V_b, s.theta, s.theta_dot,
                                                              np.asarray(speeds, float), t)]
    else:
        torques = [kappa * w * w for kappa, w in zip(plant.drag_torque, speeds)]
    for name, mot, torque, w in zip(plant.rotor_names, plant.motors, torques, speeds):
        if mot is None:
            continue
        u, i = motor_voltage(mot, torque, w), motor_current(mot, torque)
        if mot.voltage_max is not None and abs(u) > mot.voltage_max * (1 + 1e-6):
            out.append(f"rotor {name!r} motor needs {u:.4g} V, beyond {mot.voltage_max:g} V at t={t:.3f} s")
        if mot.current_max is not None and abs(i) > mot.current_max * (1 + 1e-6):
            out.append(f"rotor {name!r} motor draws {i:.4g} A, beyond {mot.current_max:g} A at t={t:.3f} s")
    return out


def replay(result: PlanResult, substeps: int = 10) -> ReplayReport:
    """Replay ``result``'s inputs from its initial state; compare the end with the target.

    Inputs: rotor speeds as the transcription interpolates them, and for a plant with actuated
    joints their torques, accelerations or servo commands (module docstring); the dynamics are Pinocchio's ABA of the plant's
    vehicle with rotor, wing and body-drag wrenches and the plant's wind
    (:func:`mavpin.dynamics.pinocchio_dynamics.forward_dynamics`). Returns the terminal position
    error [m], rotation error [rad] (angle of ``R_endᵀ R_target``), twist and joint errors, the
    limits broken along the way (checked at every step), and the objective recomputed along the
    replay (5-point Gauss–Legendre on each of the ``N · substeps`` steps). Also stores it in
    ``result.replay``, so that :attr:`PlanResult.success` accounts for it.
    """
    if "torque_function" in result.extra:
        return _replay_rotor_bodies(result, substeps)
    plant = result.plant
    pm = _PlantModel(plant)
    model = pm.pin_model
    N, tf = result.N, result.duration
    substeps = servo_substeps(result, substeps)
    h = tf / (N * substeps)
    q, v = _initial_state(model, result)
    m = getattr(plant, "n_joints", 0)
    by_acceleration = _hybrid(result)
    idx = [j.idx_v for j in plant.joints] if m else []
    efforts = np.array([j.effort for j in plant.joints], dtype=float) if m else np.zeros(0)
    torques_seen = np.zeros(m)
    objective = result_objective(result)
    eps = result.extra["acceleration_weight"] if m and by_acceleration else 0.0  # the NLP's ε
    gl_x, gl_w = np.polynomial.legendre.leggauss(5)
    gl_x = 0.5 * (gl_x + 1.0)
    gl_w = 0.5 * gl_w
    J = 0.0
    times = [0.0]
    positions = [q[:3].copy()]
    violations: list[str] = []
    min_alt = result.extra.get("min_altitude")
    make = _stepper(result, pm, model, h)
    diverged = None
    max_body_rate_seen = 0.0
    for step in range(N * substeps):
        t0 = step * h
        accel, uj, stage_torques = make(step)
        for xg, wg in zip(gl_x, gl_w):
            J += h * wg * float(objective(result.speed_function(t0 + xg * h), plant))
        if len(violations) < 20:
            violations += _motor_violations(plant, result.speed_function(t0), t0, q, v)
        nxt = _safe_step(model, t0, q, v, h, accel)
        if nxt is None:
            diverged = t0
            violations.append(f"replay diverged (the state grew without bound) at t={t0:.3f} s")
            break
        q, v = nxt
        if m and by_acceleration:  # the joints' cost with the RK4 weights of the stages
            for wgt, (tj, vj, aj) in zip(RK4.b, stage_torques):
                J += h * wgt * float(objective.joint_cost(tj, vj, plant, aj, eps))
                torques_seen = np.maximum(torques_seen, np.abs(tj))
                over = np.flatnonzero(np.abs(tj) > efforts * (1 + 1e-6))
                for i in over[:max(0, 20 - len(violations))]:
                    violations.append(f"joint {plant.joints[i].name!r} needs {tj[i]:.4g} N·m, beyond its "
                                      f"effort limit {efforts[i]:g} at t={t0:.3f} s")
        elif m:
            J += h * float(objective.joint_cost(uj, v[idx], plant))
        times.append(t0 + h)
        positions.append(q[:3].copy())
        if m and len(violations) < 20:
            ft = result.final_tolerance
            violations += _limit_violations(plant, t0 + h, q, v, ft.joint_position, ft.joint_rate,
                                            result.extra.get("joint_rate_limits"))
            violations += _command_violations(result, t0 + h, ft.joint_position)
        max_rate = result.extra.get("max_body_rate")  # a node bound: checked at the nodes
        if max_rate is not None and (step + 1) % substeps == 0 and len(violations) < 20:
            w = motion_from_pin(v[:6])[0:3]
            if np.any(np.abs(w) > max_rate + result.final_tolerance.angular_velocity):
                violations.append(f"body rate {np.round(w, 4).tolist()} rad/s beyond ±{max_rate:g} rad/s "
                                  f"(max_body_rate) at node t={t0 + h:.3f} s")
        if max_rate is not None:
            max_body_rate_seen = max(max_body_rate_seen, float(np.abs(motion_from_pin(v[:6])[0:3]).max()))
        if result.extra.get("hold_level") and len(violations) < 20:
            Rz = pose_from_pin(q[:7])[2, 2]
            tilt = float(np.arccos(np.clip(Rz, -1.0, 1.0)))
            if tilt > 1e-3:
                violations.append(f"body tilted by {tilt:.3g} rad from level (hold_level, tolerance "
                                  f"1e-3 rad) at t={t0 + h:.3f} s")
        if min_alt is not None and q[2] < min_alt - 1e-6 and len(violations) < 20:
            violations.append(f"altitude {q[2]:.6g} m below the minimum {min_alt:g} m at t={t0 + h:.3f} s")
    method = f"RKMK4 on pin.integrate, h={h:g} s" + (SPIN_NOTE if getattr(plant, "spinning_rotors", False) else "")
    if diverged is not None:
        inf = float("inf")
        rep = ReplayReport(inf, inf, inf, float("nan"), len(times) - 1, method,
                           np.array(times), np.array(positions), inf, inf, inf if m else 0.0,
                           inf if m else 0.0, violations)
        result.replay = rep
        return rep
    th = plant.tree.state_from_pin(q, v) if m else None
    fe = final_errors(result, pose_from_pin(q[:7]), motion_from_pin(v[:6]),
                      th["theta"] if m else np.zeros(0), th["theta_dot"] if m else np.zeros(0))
    pos_err, rot_err, dV, jp, jr = fe["position"], fe["rotation"], fe["twist"], fe["joint_position"], fe["joint_rate"]
    rep = ReplayReport(pos_err, rot_err, float(np.linalg.norm(dV)), J, N * substeps,
                       method, np.array(times), np.array(positions),
                       angular_velocity_error=float(np.linalg.norm(dV[:3])),
                       linear_velocity_error=float(np.linalg.norm(dV[3:])),
                       joint_position_error=jp, joint_rate_error=jr, limit_violations=violations,
                       final_conditions=fe["conditions"])
    if m:
        rep.max_joint_torques = torques_seen if by_acceleration else np.abs(result.joint_torques).max(axis=0)
    if result.extra.get("max_body_rate") is not None:
        rep.max_body_rate = max_body_rate_seen
    if rep.misses(result.final_tolerance):  # explain a miss: interval by interval, or unstable?
        rep.interval_defects = interval_defects(result, substeps)
    scene_check(result, rep)
    result.replay = rep
    return rep


def scene_check(result: PlanResult, rep: ReplayReport) -> None:
    """A plan with a scene or waypoints (``result.extra["scene"]``, ``["waypoints"]``): the
    closest approach of the vehicle's bounding sphere to every obstacle, the gates' passages and
    the waypoints' misses along the replay's steps
    (:func:`optimal_control.scene.scene_report`) into ``rep.scene``, and every violation into
    ``rep.limit_violations`` (so the plan fails)."""
    scene, wps = result.extra.get("scene"), result.extra.get("waypoints") or ()
    if scene is None and not wps:
        return
    from .scene import Scene, scene_report

    rep.scene = scene_report(scene or Scene(name="waypoints"), float(result.extra.get("vehicle_radius", 0.0)),
                             rep.times, rep.positions, wps)
    rep.limit_violations = list(rep.limit_violations) + rep.scene["violations"]


def final_errors(result: PlanResult, T_end, V_end, theta, theta_dot) -> dict:
    """How far the replay's final state misses the final condition, component by component
    (:meth:`optimal_control.problem.OCProblem.boundary_bounds`, kept as
    ``result.extra["final_bounds"]``; older results: ``final_free``):

    * a fixed component: its difference to the target (:class:`BoundaryState` value);
    * a bounded one ``[lo, hi]``: its distance outside the bounds (0 inside);
    * a free one: its difference to the plan's own last node (it is no target, but the replay
      must still end where the plan ends).

    ``T_end`` 4×4, ``V_end = (ω, v)`` in {b}, joint positions and rates (m,). Returns
    ``position`` [m] (norm over x, y, z in {s}), ``rotation`` [rad] (angle of ``R_endᵀ R_ref``,
    ``R_ref`` the target's or, attitude free, the plan's), ``twist`` (6,) the per-component
    errors (rad/s, m/s), ``joint_position`` and ``joint_rate`` (largest), ``conditions``: the
    bounded and free components in words (``""`` when everything is fixed)."""
    bounds = dict(result.extra.get("final_bounds") or {})
    if "final_bounds" not in result.extra:
        for name in result.extra.get("final_free", ()):
            for part in (("x", "y", "z") if name == "position" else (name,)):
                bounds[part] = (-np.inf, np.inf)

    def err(name, value, target, plan_end):
        if name not in bounds:
            return value - target
        lo, hi = bounds[name]
        if lo == -np.inf and hi == np.inf:
            return value - plan_end
        return max(0.0, lo - value, value - hi)

    p_end, p_goal, p_plan = T_end[:3, 3], result.target_pose[:3, 3], result.poses[-1][:3, 3]
    dp = np.array([err(a, p_end[i], p_goal[i], p_plan[i]) for i, a in enumerate("xyz")])
    R_ref = (result.poses[-1] if "attitude" in bounds else result.target_pose)[:3, :3]
    rot = float(np.linalg.norm(pin.log3(T_end[:3, :3].T @ R_ref)))
    names = ("wx", "wy", "wz", "vx", "vy", "vz")
    dV = np.array([err(a, V_end[i], result.target_twist[i], result.twists[-1][i]) for i, a in enumerate(names)])
    jp = jr = 0.0
    if len(theta):
        jn = list(result.joint_names)
        jp = max(abs(err(n, theta[k], result.target_joint_positions[k], result.joint_positions[-1][k]))
                 for k, n in enumerate(jn))
        jr = max(abs(err(f"{n}.rate", theta_dot[k], result.target_joint_rates[k], result.joint_rates[-1][k]))
                 for k, n in enumerate(jn))
    free = [k for k, (lo, hi) in bounds.items() if lo == -np.inf and hi == np.inf]
    bounded = [f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in bounds.items() if k not in free]
    words = []
    if bounded:
        words.append("bounded (measured outside the bounds): " + ", ".join(bounded))
    if free:
        words.append("free (measured against the plan's last node): " + ", ".join(free))
    return {"position": float(np.linalg.norm(dp)), "rotation": rot, "twist": dV,
            "joint_position": float(jp), "joint_rate": float(jr), "conditions": "; ".join(words)}


def result_objective(result: PlanResult):
    """The problem's :class:`Objective` of a result (kept by the planner in ``extra``)."""
    return result.extra["objective"]


def _replay_rotor_bodies(result: PlanResult, substeps: int) -> ReplayReport:
    """Replay of a rotor-body plan: its motor torques (piecewise constant) drive Pinocchio's ABA
    of the multibody vehicle (rotor joints included); the rotor speeds are integrated states.
    The objective recomputed is ``∫ Σ τ² dt``."""
    from mavpin.dynamics.pinocchio_dynamics import forward_dynamics

    vehicle = result.extra["vehicle_bodies"]
    torque = result.extra["torque_function"]
    model = vehicle.model
    d = np.array([r.direction for r in vehicle.body_rotors], dtype=float)
    idx = [model.joints[r.joint_id].idx_v for r in vehicle.body_rotors]
    N, tf = result.N, result.duration
    h = tf / (N * substeps)
    q, v = _initial_state(model, result)
    v[idx] = d * result.speeds[0]
    J = 0.0
    times, positions = [0.0], [q[:3].copy()]
    for step in range(N * substeps):
        t0 = step * h
        tau = np.zeros(model.nv)
        tau[idx] = d * torque(t0 + 0.5 * h)
        J += h * float(np.sum(torque(t0 + 0.5 * h) ** 2))

        def accel(t, qi, vi, _tau=tau):
            return forward_dynamics(vehicle, qi, vi, _tau)

        q, v = rkmk4_step(model, t0, q, v, h, accel)
        times.append(t0 + h)
        positions.append(q[:3].copy())
    T_end = pose_from_pin(q[:7])
    T_goal = result.target_pose
    rot_err = float(np.linalg.norm(pin.log3(T_end[:3, :3].T @ T_goal[:3, :3])))
    pos_err = float(np.linalg.norm(T_end[:3, 3] - T_goal[:3, 3]))
    tw_err = float(np.linalg.norm(motion_from_pin(v[:6]) - result.target_twist))
    rep = ReplayReport(pos_err, rot_err, tw_err, J, N * substeps,
                       f"RKMK4 on pin.integrate with rotor joints, h={h:g} s", np.array(times), np.array(positions))
    result.replay = rep
    return rep
