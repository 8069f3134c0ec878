"""Trim: hover, and steady level or climbing flight, with a check that the trim really is one.

``trim(vehicle, speed=V, climb=γ)`` finds a state in which the vehicle flies a straight line at
constant velocity ``v_s = V (cos γ, 0, sin γ)`` in ``{s}`` (along world ``x``, ``z`` up, calm air),
with zero angular velocity and every joint at rest except the spinning rotors:

* ``V = 0`` (hover) — :func:`mavpin.wrenches.hover`: level attitude, neutral joints, the rotor
  speeds of least total squared thrust;
* ``V > 0`` — an NLP solved with CasADi/IPOPT. Unknowns: roll ``φ`` and pitch ``θ`` of ``{b}``
  (``R_sb = Rot(y, θ) Rot(x, φ)``, yaw 0; with ``z`` up a positive ``θ`` lowers the nose), the
  speeds ``θ̇_i`` of all rotors and the angles of the tilt/wing/arm joints. Constraint: the body
  acceleration of the closed-form hybrid dynamics (thesis eq. 3.1.12 / Algorithm 1,
  :class:`mavpin.dynamics.recursive.TreeDynamics`, with the aerodynamic hooks of
  :func:`mavpin.aero.hooks.aero_hooks`) is zero, ``V̇_b = 0``, with all joint accelerations zero
  and ``V_b = (0, R_sbᵀ v_s)``. Bounds: rotor speed limits (and the URDF velocity limit of a
  rotor's joint, :func:`mavpin.wrenches.rotor_speed_bounds`), joint limits, motor voltage and
  current limits (eq. 3.1.22), joint efforts (rotor joints too). Objective: the rotors' shaft
  power ``Σ Q_i θ̇_i`` [W] — the drag torque times the speed, ``Σ (r_iᵀ K_d r_i) θ̇_i³`` for the
  thesis's static rotors (eq. 3.1.5), the airflow-dependent torque of a ``momentum`` or ``table``
  rotor (:mod:`mavpin.aero.rotor`: at least thrust × axial speed plus the induced power).

A result never claims more than it got: ``success`` needs IPOPT's ``Solve_Succeeded`` (hover:
the hover solution's own feasibility) **and** the residual acceleration ``‖a‖∞`` of the
*Pinocchio* path (ABA with the closed-form joint torques, :mod:`mavpin.dynamics.pinocchio_dynamics`)
at most ``1e−8``; ``feasible`` additionally needs every limit to hold (a rotor on a revolute
joint whose range is less than one turn cannot spin: always a violation). Without a trim the
dictionary form (:meth:`TrimResult.as_dict`) has no figures of the trim (``None``). After IPOPT the equality
constraints are polished by Gauss–Newton steps on the variables that are not at a bound.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .backend import ops
from .description.vehicle import Vehicle
from .dynamics.pinocchio_dynamics import forward_dynamics
from .motor import current_from_voltage, limit_constraints
from .state import VehicleState, joint_layout

RESIDUAL_TOL = 1e-8
"""Largest Pinocchio acceleration |a_i| [m/s², rad/s²] a trim may leave."""


@dataclass(frozen=True, slots=True, eq=False)
class TrimResult:
    """A trim (see module docstring). Angles [rad], speeds [rad/s], power [W].

    q, v : the trim state (``docs/conventions.md``; rotor angles zero); omega_inputs : speeds of
    ``vehicle.input_rotors`` (``None`` if none); joint_torques (nv − 6,) that hold it (rotor
    bodies: ``direction ·`` motor torque); rotor_speeds in ``vehicle.rotors`` order; joint_angles
    of the non-rotor joints by name; angle_of_attack of ``{b}``: ``atan2(−v_z, v_x)`` of the body
    velocity (air from below is positive); power: the rotors' shaft power ``Σ Q_i θ̇_i`` [W]
    (:func:`shaft_power`) and hover_power the same at hover (``power_saved = 1 − power/hover_power``;
    in still air every rotor model is the static one, so hover_power is ``Σ k_d θ̇³``);
    power_breakdown: that power split into ``axial`` (thrust × axial speed), ``induced`` and
    ``profile`` (momentum rotors) and ``static`` (rotors whose model does not split it: static and
    table rotors, or any rotor with ``drag=False``) [W]; electrical_power ``Σ u i`` [W] of the rotor
    motors (``None`` unless every rotor has a motor); residual: Pinocchio ``‖a‖∞``; voltages of the
    motors by name (eq. 3.1.22); violations: the limits broken (empty if none).
    """

    vehicle: str
    speed: float
    climb: float
    success: bool
    feasible: bool
    message: str
    roll: float
    pitch: float
    angle_of_attack: float
    rotor_speeds: np.ndarray
    joint_angles: dict
    joint_torques: np.ndarray
    q: np.ndarray
    v: np.ndarray
    omega_inputs: np.ndarray | None
    power: float
    hover_power: float
    residual: float
    voltages: dict
    violations: tuple[str, ...]
    solver_status: str
    iterations: int
    power_breakdown: dict | None = None
    electrical_power: float | None = None

    @property
    def power_saved(self) -> float:
        """Fraction of the hover rotor power saved, ``1 − power / hover_power``."""
        return 1.0 - self.power / self.hover_power if self.hover_power > 0 else float("nan")

    def initial_condition(self) -> dict:
        """``q0, v0, speeds, torques`` for :func:`mavpin.simulate` (constant inputs)."""
        return {"q0": self.q.copy(), "v0": self.v.copy(), "speeds": self.omega_inputs,
                "torques": self.joint_torques.copy()}

    def velocity_world(self) -> np.ndarray:
        """``v_s = V (cos γ, 0, sin γ)`` [m/s] in ``{s}``."""
        return self.speed * np.array([np.cos(self.climb), 0.0, np.sin(self.climb)])

    def as_dict(self) -> dict:
        """JSON-ready dict of the trim (``mavpin trim --json``): SI units, angles in rad.

        Without a trim (``success`` false) every figure of the trim is ``None`` (JSON null):
        they would describe the solver's last iterate, which is no trim.
        """
        ok = self.success
        return {"vehicle": self.vehicle, "speed": self.speed, "climb": self.climb,
                "success": self.success, "feasible": self.feasible, "message": self.message,
                "roll": self.roll if ok else None, "pitch": self.pitch if ok else None,
                "angle_of_attack": self.angle_of_attack if ok else None,
                "rotor_speeds": self.rotor_speeds.tolist() if ok else None,
                "joint_angles": self.joint_angles if ok else None,
                "joint_torques": self.joint_torques.tolist() if ok else None,
                "power": self.power if ok else None, "hover_power": self.hover_power,
                "power_saved": self.power_saved if ok else None,
                "power_breakdown": self.power_breakdown if ok else None,
                "electrical_power": self.electrical_power if ok else None,
                "residual": self.residual if ok else None, "voltages": self.voltages if ok else None,
                "violations": list(self.violations), "solver_status": self.solver_status,
                "iterations": self.iterations}


def shaft_power_terms(vehicle: Vehicle, tree, R_sb, V_b, theta, theta_dot, omega_inputs=None) -> dict:
    """The rotors' shaft power ``Σ Q_i θ̇_i`` [W] at a closed-form state in calm air, and its split:
    ``{"total", "axial", "induced", "profile", "static"}`` (module docstring; numpy or CasADi)."""
    from .aero.hooks import rotor_loads_on_tree

    loads = rotor_loads_on_tree(vehicle, tree, R_sb, V_b, theta, theta_dot, omega_inputs)
    out = {"total": 0.0, "axial": 0.0, "induced": 0.0, "profile": 0.0, "static": 0.0}
    for L in loads:
        out["total"] = out["total"] + L["shaft_power"]
        if "power_induced" in L:
            out["axial"] = out["axial"] + L["power_axial"]
            out["induced"] = out["induced"] + L["power_induced"]
            out["profile"] = out["profile"] + L["power_profile"]
        else:
            out["static"] = out["static"] + L["shaft_power"]
    return out


def rotor_power(vehicle: Vehicle, speeds):
    """``Σ (r_iᵀ K_d r_i) θ̇_i³`` [W]: the static rotors' drag torque times speed (numpy or CasADi);
    the shaft power of any rotor in still air (hover)."""
    out = 0
    for r, w in zip(vehicle.rotors, [speeds[i] for i in range(vehicle.n_rotors)]):
        out = out + float(r.axis @ (r.k_drag * r.axis)) * w * w * w
    return out


def attitude(roll, pitch):
    """``R_sb = Rot(y, pitch) Rot(x, roll)`` (numpy or CasADi)."""
    o = ops(roll, pitch)
    cr, sr, cp, sp = o.cos(roll), o.sin(roll), o.cos(pitch), o.sin(pitch)
    return o.mat([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


class _Layout:
    """Decision variables ``z = (φ, θ, θ̇_rotors, joint angles)`` and how they map to the state."""

    def __init__(self, vehicle: Vehicle):
        self.vehicle = vehicle
        self.rotor_of_joint = {r.joint_id: (i, r) for i, r in enumerate(vehicle.rotors)
                               if r.joint_id is not None}
        self.others = [j for j in vehicle.joints if j.joint_id not in self.rotor_of_joint]
        self.n = 2 + vehicle.n_rotors + len(self.others)

    def split(self, z):
        nr = self.vehicle.n_rotors
        return z[0], z[1], z[2:2 + nr], z[2 + nr:]

    def joint_vectors(self, speeds, angles):
        """Tree ``θ`` and ``θ̇`` (``vehicle.joints`` order) and ``omega_inputs``."""
        theta, theta_dot, k = [], [], 0
        for j in self.vehicle.joints:
            if j.joint_id in self.rotor_of_joint:
                i, r = self.rotor_of_joint[j.joint_id]
                theta.append(0.0)
                theta_dot.append(r.direction * speeds[i])
            else:
                theta.append(angles[k])
                theta_dot.append(0.0)
                k += 1
        om = [speeds[i] for i, r in enumerate(self.vehicle.rotors) if r.joint_id is None]
        return theta, theta_dot, om

    def bounds(self):
        """Bounds of ``z``: attitude within ±π/2, rotor speeds within their limits and their
        joints' velocity limits (:func:`mavpin.wrenches.rotor_speed_bounds`), joint ranges."""
        from .wrenches import rotor_speed_bounds

        veh = self.vehicle
        w_lo, w_hi = rotor_speed_bounds(veh)
        lo = [-np.pi / 2, -np.pi / 2] + list(w_lo)
        hi = [np.pi / 2, np.pi / 2] + list(w_hi)
        for j in self.others:
            lo.append(max(j.lower, -np.pi) if np.isfinite(j.lower) else -np.pi)
            hi.append(min(j.upper, np.pi) if np.isfinite(j.upper) else np.pi)
        return np.array(lo), np.array(hi)

    def pin_state(self, z, v_s):
        """Pinocchio ``(q, v, omega_inputs)`` of the decision vector ``z`` (numpy)."""
        roll, pitch, speeds, angles = self.split(np.asarray(z, float))
        R = attitude(roll, pitch)
        theta, theta_dot, om = self.joint_vectors(speeds, angles)
        V_b = np.concatenate([np.zeros(3), R.T @ v_s])  # (ω, v) in {b}
        q, v = VehicleState(np.zeros(3), R, V_b, theta, theta_dot,
                            joint_layout(self.vehicle)).as_pin()
        return q, v, (np.array(om, float) if om else None)


def _nlp(vehicle: Vehicle, layout: _Layout, v_s: np.ndarray, hover_power: float):
    """The CasADi functions of the trim NLP: accelerations, torques, limits and objective."""
    from .aero.hooks import aero_hooks
    from .dynamics.recursive import TreeDynamics

    tree = TreeDynamics.from_vehicle(vehicle)
    z = ca.SX.sym("z", layout.n)
    roll, pitch, speeds, angles = layout.split(z)
    R = attitude(roll, pitch)
    V_b = ca.vertcat(ca.DM.zeros(3), R.T @ ca.DM(v_s))
    theta, theta_dot, om = layout.joint_vectors(speeds, angles)
    theta, theta_dot = ca.vertcat(*theta, ca.SX(0, 1)), ca.vertcat(*theta_dot, ca.SX(0, 1))
    om = ca.vertcat(*om) if om else None
    power = shaft_power_terms(vehicle, tree, R, V_b, theta, theta_dot, om)["total"]
    Vd, tau = tree.hybrid(R, V_b, theta, theta_dot, ca.DM.zeros(tree.n), om,
                          aero_hooks(vehicle), None, ca.DM.zeros(3))
    limits, labels = [], []
    names_u, u = tree.motor_voltages(theta_dot, tau, om)
    motors = {r.name: r.motor for r in vehicle.rotors if r.motor is not None}
    motors.update({j.name: j.motor for j in vehicle.joints if j.motor is not None and j.role != "rotor"})
    for name, ui in zip(names_u, u):
        m = motors[name]
        current = current_from_voltage(m, ui, _speed_of(vehicle, layout, name, speeds))
        g = limit_constraints(m, ui, current)
        for k in range(g.shape[0]):
            limits.append(g[k])
            labels.append(f"{name}: motor {'voltage' if k < 2 and m.voltage_max is not None else 'current'} limit")
    for k, j in enumerate(vehicle.joints):
        if np.isfinite(j.effort):  # rotor joints too: their torque is the motor's
            limits += [tau[k] - j.effort, -tau[k] - j.effort]
            labels += [f"{j.name}: effort limit"] * 2
    g_lim = ca.vertcat(*limits) if limits else ca.SX(0, 1)
    J = power / hover_power
    return z, Vd, tau, g_lim, labels, J


def _speed_of(vehicle, layout, name, speeds):
    for i, r in enumerate(vehicle.rotors):
        if r.name == name:
            return speeds[i]
    return 0.0  # tilt/arm joints are at rest in a trim


def trim(vehicle: Vehicle, speed: float = 0.0, climb: float = 0.0, *, limits: bool = True,
         relax: bool = True, initial_pitch=(0.0, 0.1, -0.1), max_iter: int = 300) -> TrimResult:
    """Trim at airspeed ``speed`` [m/s] along a path of climb angle ``climb`` [rad] (module doc).

    ``limits=False`` drops the motor/effort inequalities from the NLP (bounds on speeds and
    joints stay); the result still reports every limit it breaks. ``initial_pitch`` [rad] are
    the starting pitches tried in turn until IPOPT succeeds. When no trim exists within the
    limits and ``relax`` is True, the problem is solved again with rotor speeds up to three times
    their maximum and without motor/effort limits: a trim found there is returned with
    ``success=True``, ``feasible=False`` and the limits it breaks in ``violations``.
    """
    from .wrenches import hover

    if not (np.isfinite(speed) and speed >= 0):
        raise ValueError(f"speed = {speed!r} m/s; it must be a finite number >= 0")
    if not (np.isfinite(climb) and abs(climb) < np.pi / 2):
        raise ValueError(f"climb = {climb!r} rad; it must be in (-π/2, π/2)")
    layout = _Layout(vehicle)
    h = hover(vehicle)
    hover_power = float(rotor_power(vehicle, h.speeds))
    v_s = speed * np.array([np.cos(climb), 0.0, np.sin(climb)])
    if speed == 0.0:
        z = np.concatenate([[0.0, 0.0], h.speeds, np.zeros(len(layout.others))])
        return _finish(vehicle, layout, z, v_s, speed, climb, h.feasible, h.message, "hover", 0,
                       hover_power, None)
    z_sym, Vd, tau, g_lim, labels, J = _nlp(vehicle, layout, v_s, max(hover_power, 1e-12))
    g = ca.vertcat(Vd, g_lim)
    n_lim = g_lim.shape[0] if limits else 0
    if not limits:
        g = Vd
    lo, hi = layout.bounds()
    nr = vehicle.n_rotors
    guesses = [np.concatenate([[0.0, p0], np.clip(h.speeds, lo[2:2 + nr], hi[2:2 + nr]),
                               np.clip(np.zeros(len(layout.others)), lo[2 + nr:], hi[2 + nr:])])
               for p0 in initial_pitch]
    lbg = np.concatenate([np.zeros(6), np.full(n_lim, -np.inf)])
    z, status, iters, ok = _solve({"x": z_sym, "f": J, "g": g}, guesses, lo, hi, lbg,
                                  np.zeros(6 + n_lim), max_iter)
    msg = "IPOPT: " + status
    if not ok and relax:
        # is there a trim outside the limits? (rotor speeds up to 3x their maximum, no motor or
        # effort limits) -- reported as success without feasibility, with what it breaks
        hi = hi.copy()
        hi[2:2 + nr] = 3.0 * np.array([r.speed_max for r in vehicle.rotors])
        zr, status_r, iters_r, ok_r = _solve({"x": z_sym, "f": J, "g": Vd}, [z] + guesses, lo, hi,
                                             np.zeros(6), np.zeros(6), max_iter)
        if ok_r:
            z, status, iters, ok = zr, status_r, iters_r, True
            msg = f"IPOPT: no trim within the limits ({msg[7:]}); relaxed problem: {status}"
    z = _polish(ca.Function("Vd", [z_sym], [Vd]), z, lo, hi)
    return _finish(vehicle, layout, z, v_s, speed, climb, ok, msg, status, iters, hover_power,
                   ca.Function("lim", [z_sym], [g_lim, tau]), labels)


def _solve(nlp, guesses, lbx, ubx, lbg, ubg, max_iter):
    """IPOPT from each guess in turn until one succeeds: ``(z, status, iterations, success)``."""
    solver = ca.nlpsol("trim", "ipopt", nlp, {
        "print_time": False,
        "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12, "constr_viol_tol": 1e-12,
                  "max_iter": max_iter}})
    first = None
    for z0 in guesses:
        sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        st = solver.stats()
        out = (np.asarray(sol["x"]).ravel(), st["return_status"], int(st.get("iter_count", -1)),
               bool(st["success"]))
        if out[3]:
            return out
        first = first or out
    return first


def _polish(f_acc: ca.Function, z, lo, hi, iters: int = 8):
    """Gauss–Newton (minimum-norm) steps on ``V̇_b(z) = 0`` over the variables off their bounds."""
    jac = f_acc.jacobian()
    for _ in range(iters):
        r = np.asarray(f_acc(z)).ravel()
        if np.abs(r).max() < 1e-14:
            break
        Jz = np.asarray(jac(z, f_acc(z))).reshape(6, -1)
        free = (z > lo + 1e-9) & (z < hi - 1e-9)
        if not np.any(free):
            break
        step = np.zeros_like(z)
        step[free] = np.linalg.lstsq(Jz[:, free], -r, rcond=None)[0]
        z_new = np.clip(z + step, lo, hi)
        if np.abs(np.asarray(f_acc(z_new)).ravel()).max() >= np.abs(r).max():
            break
        z = z_new
    return z


def _finish(vehicle, layout, z, v_s, speed, climb, solver_ok, msg, status, iters, hover_power,
            f_lim=None, labels=()):
    """Pinocchio check, limits, result."""
    from .dynamics.pinocchio_dynamics import inverse_dynamics, motor_voltages

    q, v, om = layout.pin_state(z, v_s)
    if f_lim is not None:
        g_lim, tau_cf = (np.asarray(x).ravel() for x in f_lim(z))
        tau = np.concatenate([np.zeros(6), tau_cf])
    else:
        g_lim = np.zeros(0)
        tau = inverse_dynamics(vehicle, q, v, np.zeros(vehicle.model.nv), om)
        tau[:6] = 0.0
    a = forward_dynamics(vehicle, q, v, tau, om)
    residual = float(np.abs(a).max())
    roll, pitch, speeds, angles = layout.split(z)
    voltages = motor_voltages(vehicle, q, v, tau, om)
    violations = [lab for lab, gi in zip(labels, g_lim) if gi > 1e-9]
    violations += _limit_violations(vehicle, layout, speeds, angles, tau, voltages, v)
    violations = tuple(dict.fromkeys(violations))
    success = bool(solver_ok) and residual <= RESIDUAL_TOL
    if not solver_ok:
        msg = f"no trim found ({msg})"
    elif residual > RESIDUAL_TOL:
        msg = f"{msg}, but the Pinocchio residual acceleration {residual:.3g} exceeds {RESIDUAL_TOL:g}"
    else:
        msg = f"{msg}; Pinocchio residual {residual:.2e}"
    feasible = success and not violations
    if success and violations:
        msg += "; breaks " + "; ".join(violations)
    state = VehicleState.from_pin(vehicle, q, v)
    vb = state.V_b[3:6]  # linear velocity in {b}
    from .dynamics.recursive import TreeDynamics

    tree = TreeDynamics.from_vehicle(vehicle)
    terms = {k: float(x) for k, x in shaft_power_terms(vehicle, tree, state.R_sb, state.V_b, state.theta,
                                                        state.theta_dot, om).items()}
    motors = [r.motor for r in vehicle.rotors if r.motor is not None]
    electrical = None
    if vehicle.rotors and len(motors) == vehicle.n_rotors:
        from .motor import current_from_voltage as _current

        electrical = float(sum(voltages[r.name] * _current(r.motor, voltages[r.name], w)
                               for r, w in zip(vehicle.rotors, speeds)))
    return TrimResult(
        vehicle.name, float(speed), float(climb), success, feasible, msg, float(roll), float(pitch),
        float(np.arctan2(-vb[2], vb[0])) if speed > 0 else 0.0, np.asarray(speeds, float).copy(),
        {j.name: float(a_) for j, a_ in zip(layout.others, angles)}, tau[6:].copy(), q, v, om,
        terms["total"], hover_power, residual, voltages, violations, status,
        int(iters), {k: x for k, x in terms.items() if k != "total"}, electrical)


def _limit_violations(vehicle, layout, speeds, angles, tau, voltages, v, tol=1e-9) -> list[str]:
    """Every limit the trim breaks, checked on the Pinocchio-side numbers: rotor speeds (their
    limits, and the velocity limit, range and effort of a rotor's joint), joint ranges, motor
    voltages ``u`` and currents ``i = (u − k θ̇)/R`` (eq. 3.1.22), joint efforts."""
    out = []
    joint = {j.joint_id: j for j in vehicle.joints}
    for r, w in zip(vehicle.rotors, speeds):
        if w < r.speed_min - tol or w > r.speed_max + tol:
            out.append(f"{r.name}: speed {w:.6g} rad/s outside [{r.speed_min}, {r.speed_max}]")
        j = joint.get(r.joint_id)
        if j is None:
            continue
        if abs(w) > j.velocity * (1 + tol):
            out.append(f"{r.name}: speed {w:.6g} rad/s above the <limit velocity=\"{j.velocity:g}\"> "
                       f"of its joint {j.name}")
        if j.nq == 1 and j.upper - j.lower < 2 * np.pi and abs(w) > tol:
            out.append(f"{r.name}: its joint {j.name} only turns within [{j.lower:g}, {j.upper:g}] rad "
                       f"(less than one turn), so the rotor cannot spin at {w:.6g} rad/s; a rotor "
                       "joint must be continuous (or revolute with a range of many turns)")
        if abs(tau[j.idx_v]) > j.effort * (1 + tol):
            out.append(f"{r.name}: motor torque {tau[j.idx_v]:.6g} N·m above the effort {j.effort} "
                       f"of its joint {j.name}")
    for j, a in zip(layout.others, angles):
        if a < j.lower - tol or a > j.upper + tol:
            out.append(f"{j.name}: angle {a:.6g} rad outside [{j.lower}, {j.upper}]")
        if abs(tau[j.idx_v]) > j.effort * (1 + tol):
            out.append(f"{j.name}: torque {tau[j.idx_v]:.6g} N·m above the effort {j.effort}")
    motors = {r.name: (r.motor, w) for r, w in zip(vehicle.rotors, speeds) if r.motor is not None}
    motors.update({j.name: (j.motor, v[j.idx_v]) for j in layout.others if j.motor is not None})
    for name, u in voltages.items():
        m, w = motors[name]
        i = current_from_voltage(m, u, w)
        if m.voltage_max is not None and abs(u) > m.voltage_max * (1 + tol):
            out.append(f"{name}: motor voltage {u:.6g} V above voltage_max {m.voltage_max} V")
        if m.current_max is not None and abs(i) > m.current_max * (1 + tol):
            out.append(f"{name}: motor current {i:.6g} A above current_max {m.current_max} A")
    return out






__all__ = ["trim", "TrimResult", "rotor_power", "shaft_power_terms", "attitude", "RESIDUAL_TOL"]
