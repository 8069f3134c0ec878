"""The result of :func:`mavpin.simulate`: trajectory, inputs, wrenches, power; CSV/NPZ export.

Every array has one row per output time ``t``. Frames and orderings (``docs/conventions.md``):
``q`` Pinocchio configuration (position of ``{b}`` in ``{s}`` [m], quaternion ``(x, y, z, w)``,
joints), ``v`` body velocity (linear then angular in ``{b}``, then joints); wrenches are in
``{b}``, about its origin, thesis order ``(τ, f)`` [N·m, N].

The state and inputs of a run are also a :class:`mavpin.trajectory.Trajectory`
(:attr:`SimulationResult.trajectory`, the type the optimal-control plans return too); the CSV and
NPZ files are written by it (:meth:`SimulationResult.to_csv`, :meth:`SimulationResult.to_npz`).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from .description.vehicle import Vehicle
from .dynamics.pinocchio_dynamics import motor_voltages
from .spatial import force_from_pin, force_to_pin, motion_from_pin, motions_from_pin
from .state import pose_from_pin
from .trajectory import Trajectory
from .wind import wind_meta
from .wrenches import rotor_poses_in_body, rotor_speeds


@dataclass(frozen=True, slots=True, eq=False)
class SimulationResult:
    """A simulated trajectory (see module docstring for frames and orderings).

    t (N,) [s]; q (N, nq); v (N, nv); input_speeds (N, n_in) [rad/s] of ``vehicle.input_rotors``;
    joint_torques (N, nv − 6) [N·m | N] applied (voltage inputs converted); rotor_speeds
    (N, n_rotors) [rad/s]; rotor_wrenches_b (N, n_rotors, 6) each rotor's thrust/drag wrench
    (eq. 3.1.5) in ``{b}``; aero_wrench_b (N, 6) wings + body drag in ``{b}`` (zeros without);
    actuator_names: the rotors then the non-rotor joints; mechanical_power (N, n_act) [W] motor
    torque × speed (a massless rotor's motor torque balances its drag torque, ``k_d θ̇²``);
    voltages, electrical_power (N, n_act) [V], [W] ``u = (R/k)τ + kθ̇``, ``u·i`` (eq. 3.1.22),
    NaN for actuators without a motor; currents (N, n_act) [A] ``i = τ/k`` (NaN without a motor).
    integration_ok: the final time was reached with a finite state; violations: every limit the
    trajectory breaks (:func:`limit_violations`: rotor speed limits, joint position, velocity and
    effort limits, motor voltage and current limits), plus any a caller adds
    (:meth:`with_violations`); success: ``integration_ok`` and no violation; message: why not.
    steps, rejected, evaluations: integrator statistics. trajectory: the run as a
    :class:`~mavpin.trajectory.Trajectory` (``t``, ``q``, ``v``; inputs ``rotor_speeds`` of the
    input rotors, ``joint_torques`` applied, ``voltages`` when given; hold rule the run's
    ``interpolation``). A run that diverged keeps the rows up to its first non-finite one there
    (and in the files written).
    """

    vehicle: str
    method: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    input_speeds: np.ndarray
    joint_torques: np.ndarray
    rotor_speeds: np.ndarray
    rotor_wrenches_b: np.ndarray
    aero_wrench_b: np.ndarray
    actuator_names: tuple[str, ...]
    mechanical_power: np.ndarray
    voltages: np.ndarray
    electrical_power: np.ndarray
    q_names: tuple[str, ...]
    v_names: tuple[str, ...]
    success: bool
    message: str
    steps: int
    rejected: int
    evaluations: int
    settings: dict = field(default_factory=dict)
    currents: np.ndarray | None = None
    integration_ok: bool = True
    violations: tuple[str, ...] = ()
    trajectory: Trajectory | None = None

    def with_violations(self, extra) -> "SimulationResult":
        """This result with the violations ``extra`` (strings) added: ``success`` becomes False.
        For what only the caller knows, e.g. that the run was meant to hold a hover it cannot."""
        extra = tuple(v for v in extra if v not in self.violations)
        if not extra:
            return self
        allv = self.violations + extra
        return replace(self, violations=allv, success=False,
                       message=_status_message(self.integration_ok, self.message, allv))

    # -- derived quantities ---------------------------------------------------------------
    @property
    def position(self) -> np.ndarray:
        """``p_sb`` (N, 3) [m] in ``{s}``."""
        return self.q[:, 0:3]

    def rotation(self, k: int = -1) -> np.ndarray:
        """``R_sb`` (3, 3) at output ``k``."""
        return pose_from_pin(self.q[k, 0:7])[:3, :3]

    def world_velocity(self) -> np.ndarray:
        """Velocity of the body origin in ``{s}`` (N, 3) [m/s]: ``R_sb v_b``."""
        out = []
        for q, v in zip(self.q, self.v):
            T_sb, V_b = pose_from_pin(q[0:7]), motion_from_pin(v[0:6])
            out.append(T_sb[:3, :3] @ V_b[3:6])
        return np.array(out).reshape(len(self.q), 3)

    def path_error(self, velocity_s=None) -> np.ndarray:
        """Distance (N,) [m] from the straight line ``p(0) + t·velocity_s`` (default: the
        initial velocity in ``{s}``) — the drift of a hover or trim."""
        vel = self.world_velocity()[0] if velocity_s is None else np.asarray(velocity_s, float)
        return np.linalg.norm(self.position - (self.position[0] + np.outer(self.t, vel)), axis=1)

    def attitude_error(self, R_ref=None) -> np.ndarray:
        """Angle (N,) [rad] of ``R_refᵀ R_sb(t)`` (default ``R_ref = R_sb(0)``)."""
        R0 = self.rotation(0) if R_ref is None else np.asarray(R_ref, float)
        return np.array([np.linalg.norm(pin.log3(R0.T @ self.rotation(k)))
                         for k in range(len(self.t))])

    def summary(self) -> dict:
        """Final position, drift, attitude change, maximum speeds, energy, integrator stats."""
        vel = self.world_velocity()
        dt = np.diff(self.t)
        p_el = np.nansum(self.electrical_power, axis=1) if self.electrical_power.size else np.zeros(len(self.t))
        p_mech = self.mechanical_power.sum(axis=1) if self.mechanical_power.size else np.zeros(len(self.t))
        trap = (lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * dt))) if len(self.t) > 1 else (lambda y: 0.0)
        return {
            "vehicle": self.vehicle, "method": self.method, "success": self.success,
            "integration_ok": self.integration_ok, "violations": list(self.violations),
            "message": self.message, "final_time": float(self.t[-1]),
            "final_position": self.position[-1].tolist(),
            "drift": float(self.path_error()[-1]),
            "max_drift": float(self.path_error().max()),
            "attitude_change": float(self.attitude_error()[-1]),
            "max_speed": float(np.linalg.norm(vel, axis=1).max()),
            "max_angular_rate": max(float(np.linalg.norm(motion_from_pin(v[0:6])[0:3])) for v in self.v),
            "mean_mechanical_power": float(p_mech.mean()),
            "electrical_energy": (trap(p_el) if np.isfinite(self.electrical_power).any()
                                  else None),
            "steps": self.steps, "rejected": self.rejected, "evaluations": self.evaluations,
            "engine": self.settings.get("engine", "pinocchio"),
            **({"engine_note": self.settings["engine_note"]} if "engine_note" in self.settings else {}),
        }

    # -- export ----------------------------------------------------------------------------
    def _csv_extra(self) -> list[tuple[str, np.ndarray]]:
        """Columns of the CSV beyond the trajectory's: the speeds of rotors that are bodies (a
        state, not an input), mechanical and electrical power per actuator."""
        K = self._checked_trajectory().K
        inputs = set(self.trajectory.input_names.get("rotor_speeds", ()))
        out = [(f"omega_{r} [rad/s]", self.rotor_speeds[:K, i])
               for i, r in enumerate(self._rotor_names()) if r not in inputs]
        out += [(f"P_mech_{a} [W]", self.mechanical_power[:K, i]) for i, a in enumerate(self.actuator_names)]
        out += [(f"P_el_{a} [W]", self.electrical_power[:K, i]) for i, a in enumerate(self.actuator_names)]
        return out

    def _checked_trajectory(self) -> Trajectory:
        if self.trajectory is None:
            raise ValueError(f"the run of {self.vehicle!r} has no finite output time to write ({self.message})")
        return self.trajectory

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Column names (with units) and the (N, m) table written by :meth:`to_csv`: those of
        :meth:`Trajectory.csv_columns <mavpin.trajectory.Trajectory.csv_columns>`, then
        ``omega_<rotor> [rad/s]`` of rotor bodies, ``P_mech_<actuator> [W]``, ``P_el_<actuator> [W]``."""
        return self.trajectory.csv_columns(self._csv_extra())

    def _rotor_names(self):
        return self.actuator_names[: self.rotor_speeds.shape[1]]

    def to_csv(self, path) -> None:
        """Write :meth:`columns` as CSV (SI units in the headers, one header row)."""
        self.trajectory.to_csv(path, self._csv_extra())

    def to_npz(self, path):
        """Write the trajectory (:meth:`Trajectory.to_npz <mavpin.trajectory.Trajectory.to_npz>`,
        read back by ``Trajectory.from_npz``) and, beside it, every other array field, the names
        and the status (``success``, ``integration_ok``, ``violations``, ``message``). Returns the
        path written (``.npz`` appended when missing)."""
        arrays = {k: getattr(self, k) for k in (
            "input_speeds", "joint_torques", "rotor_speeds", "rotor_wrenches_b", "aero_wrench_b",
            "mechanical_power", "voltages", "electrical_power")}
        if self.currents is not None:
            arrays["currents"] = self.currents
        K = self._checked_trajectory().K
        arrays = {k: x[:K] for k, x in arrays.items()}
        return self.trajectory.to_npz(path, extra={
            **arrays, "actuator_names": np.array(self.actuator_names, dtype=str),
            "q_names": np.array(self.q_names, dtype=str), "v_names": np.array(self.v_names, dtype=str),
            "success": np.array(self.success), "integration_ok": np.array(self.integration_ok),
            "violations": np.array(self.violations, dtype=str), "message": np.array(self.message)})


def state_names(vehicle: Vehicle) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Labels of the entries of ``q`` and ``v`` (``docs/conventions.md``)."""
    qn = ["x", "y", "z", "qx", "qy", "qz", "qw"]
    vn = ["vx_b", "vy_b", "vz_b", "wx_b", "wy_b", "wz_b"]
    for j in vehicle.joints:
        qn += [j.name] if j.nq == 1 else [f"{j.name}.cos", f"{j.name}.sin"]
        vn.append(j.name)
    return tuple(qn), tuple(vn)


def body_wrench(vehicle, q, fext) -> np.ndarray:
    """Total of the per-joint external forces ``fext`` (Pinocchio, each in its joint's frame) as
    one wrench about the origin of ``{b}``, in ``{b}``, thesis order ``(τ, f)`` [N·m, N], at
    configuration ``q``: ``Σ_j Ad*_{T_{j,b}} F_j``."""
    data = vehicle.data()
    pin.forwardKinematics(vehicle.model, data, q)
    bMs = data.oMi[1].inverse()
    F = pin.Force.Zero()
    for j in range(1, vehicle.model.njoints):
        F += (bMs * data.oMi[j]).act(fext[j])
    return force_from_pin(F.vector)


def _aero_wrench_b(vehicle, q, v, wind, t, speeds=None) -> np.ndarray:
    from .aero.pinocchio_path import aero_wrenches

    return body_wrench(vehicle, q, aero_wrenches(vehicle, q, v, wind=wind, t=t, speeds=speeds, rotors=False))


def _record_one(vehicle, k, t, q, v, controls, wind, coeff, others, has_aero, om_all, tau_all,
                speeds_all, wr, aero, p_mech, volts, p_el, amps):
    """Fill row ``k`` of the output arrays."""
    n_rot = vehicle.n_rotors
    tau, om = controls(t[k], v[k], q[k])
    tau_all[k] = tau[6:]
    if om is not None:
        om_all[k] = om
    w = rotor_speeds(vehicle, v[k], om)
    speeds_all[k] = w
    flow = _rotor_flow_row(vehicle, q[k], v[k], w, wind, t[k])
    for i, (C, bMri) in enumerate(zip(coeff, rotor_poses_in_body(vehicle, q[k]))):
        F_ri = C * w[i] ** 2 + (flow[i][0] if i in flow else 0.0)
        wr[k, i] = force_from_pin(bMri.act(pin.Force(force_to_pin(F_ri))).vector)
    if has_aero:
        aero[k] = _aero_wrench_b(vehicle, q[k], v[k], wind, t[k], w)
    u = motor_voltages(vehicle, q[k], v[k], tau, om)
    for i, r in enumerate(vehicle.rotors):
        if r.joint_id is not None:
            torque = r.direction * tau[vehicle.model.joints[r.joint_id].idx_v]
        elif i in flow:
            torque = flow[i][1]
        else:
            torque = float(r.axis @ (r.k_drag * r.axis)) * w[i] ** 2
        p_mech[k, i] = torque * w[i]
        if r.name in u:
            volts[k, i] = u[r.name]
            amps[k, i] = torque / r.motor.torque_constant
            p_el[k, i] = u[r.name] * amps[k, i]
    for i, j in enumerate(others, start=n_rot):
        p_mech[k, i] = tau[j.idx_v] * v[k][j.idx_v]
        if j.name in u:
            volts[k, i] = u[j.name]
            amps[k, i] = tau[j.idx_v] / j.motor.torque_constant
            p_el[k, i] = u[j.name] * amps[k, i]


def _rotor_flow_row(vehicle, q, v, speeds, wind, t) -> dict:
    """``{rotor index: (F, Q)}`` at one state for the airflow-dependent rotors: what the flow adds
    to the rotor's wrench at ``{ri}`` (thesis order) and its torque ``Q`` [N·m], from the rotor
    frame's Pinocchio state (the row-by-row twin of :func:`_rotor_flow`)."""
    flow = vehicle.flow_rotors
    if not flow or not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        return {}
    from .aero.rotor import rotor_loads, rotor_wrench_correction
    from .wind import as_wind

    w = as_wind(wind)
    m = vehicle.model
    data = m.createData()
    pin.forwardKinematics(m, data, q, v)
    out = {}
    index = {r.name: i for i, r in enumerate(vehicle.rotors)}
    for r in flow:
        i = index[r.name]
        oMf = pin.updateFramePlacement(m, data, r.frame_id)
        V_r = motion_from_pin(pin.getFrameVelocity(m, data, r.frame_id, pin.LOCAL).vector)
        wind_r = oMf.rotation.T @ np.asarray(w.at(oMf.translation.copy(), t), float)
        rho = vehicle.air_density
        out[i] = (np.asarray(rotor_wrench_correction(r, float(speeds[i]), V_r, wind_r, air_density=rho), float),
                  rotor_loads(r, float(speeds[i]), V_r, wind_r, air_density=rho)["torque"])
    return out


def _fixed_rotor_geometry(vehicle) -> bool:
    """True when every rotor's wrench in ``{b}`` is the same at every configuration: its frame is
    on the body, or on its own rotor joint hung on the body (the rotor turning about its own
    axis leaves its axial wrench unchanged)."""
    m = vehicle.model
    for r in vehicle.rotors:
        if r.parent_joint_id == 1:
            continue
        if r.joint_id is None or r.parent_joint_id != r.joint_id or m.parents[r.joint_id] != 1:
            return False
    return True


def _hstack_rotations(T: np.ndarray) -> np.ndarray:
    """The rotations of a stack (N, 4, 4) side by side, 3 × 3N (the argument of a mapped function)."""
    return np.ascontiguousarray(T[:, :3, :3].transpose(1, 0, 2).reshape(3, -1))


def _relative(T_a: np.ndarray, T_b: np.ndarray):
    """``(R, p)`` of ``T_a⁻¹ T_b`` for stacks (…, 4, 4) of rigid transforms: ``R = R_aᵀ R_b``,
    ``p = R_aᵀ (p_b − p_a)``."""
    Rt = np.swapaxes(T_a[..., :3, :3], -1, -2)
    return Rt @ T_b[..., :3, :3], np.einsum("...ij,...j->...i", Rt, T_b[..., :3, 3] - T_a[..., :3, 3])


def _kinematics(vehicle, q, v, joints, rotors: bool):
    """One pass of Pinocchio's forward kinematics over all output times (one workspace):
    ``(T_sb (N, 4, 4), T_s,ri (N, n_rotors, 4, 4) or None, {joint: V (N, 6)}, {joint: T_sj (N, 4, 4)})``
    — the body pose, the rotor frames (if ``rotors``), and the twist (thesis order, in the joint's
    frame) and pose of each of ``joints``."""
    m = vehicle.model
    N = len(q)
    data = m.createData()
    joints = list(joints)
    T_sb = np.zeros((N, 4, 4))
    T_r = np.zeros((N, vehicle.n_rotors, 4, 4)) if rotors else None
    Vp = np.zeros((len(joints), N, 6))  # Pinocchio order (v, ω), converted at the end
    T = np.zeros((len(joints), N, 4, 4))
    fids = [r.frame_id for r in vehicle.rotors]
    oMi, dv = data.oMi, data.v
    for k in range(N):
        pin.forwardKinematics(m, data, q[k], v[k])
        T_sb[k] = oMi[1].homogeneous
        if rotors:
            for i, fid in enumerate(fids):
                T_r[k, i] = pin.updateFramePlacement(m, data, fid).homogeneous
        for i, j in enumerate(joints):
            Vp[i, k] = dv[j].vector
            T[i, k] = oMi[j].homogeneous
    V = motions_from_pin(Vp)
    return T_sb, T_r, {j: V[i] for i, j in enumerate(joints)}, {j: T[i] for i, j in enumerate(joints)}


def _aero_in_body(vehicle, t, q, v, wind, kin=None, speeds_all=None) -> np.ndarray | None:
    """Wing and body-drag wrench in ``{b}`` (N, 6), thesis order, at every output time (what the
    airflow adds to the rotors' wrenches is in the rotor wrenches, :func:`_rotor_flow`): the joint
    kinematics from Pinocchio (one workspace), the wrenches from the closed-form hooks mapped over
    all times in one CasADi call. ``None`` when the wind is not CasADi-aware (caller falls back)."""
    import casadi as ca

    from .aero.hooks import aero_wrench_on_joint
    from .wind import as_wind

    w = as_wind(wind)
    joints = sorted({x.parent_joint_id for x in (*vehicle.wings, *vehicle.body_drag)})
    N = len(t)
    T_sb, _, V, T = kin if kin is not None else _kinematics(vehicle, q, v, joints, False)
    out = np.zeros((N, 6))
    for j in joints:
        Vs, Rs, ps, ts = ca.SX.sym("V", 6), ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("t")
        ws = ca.SX.sym("w", vehicle.n_rotors)
        try:
            F = aero_wrench_on_joint(vehicle, j, Vs, Rs, ps, wind=w, t=ts, rotors=False,
                                     speeds=[ws[k] for k in range(vehicle.n_rotors)])
        except (TypeError, ValueError, NotImplementedError, RuntimeError):
            return None
        f = ca.Function("aero", [Vs, Rs, ps, ts, ws], [F]).map(N)
        W = (np.zeros((N, vehicle.n_rotors)) if speeds_all is None else speeds_all).T
        F_k = np.asarray(f(V[j].T, _hstack_rotations(T[j]), T[j][:, :3, 3].T,
                           np.asarray(t, float)[None, :], W)).T
        # F_b = [Ad_{T_kb}]ᵀ F_k with T_kb = T_sk⁻¹ T_sb = (R, p): τ_b = Rᵀ(τ_k − p × f_k), f_b = Rᵀ f_k
        R, pk = _relative(T[j], T_sb)
        out[:, :3] += np.einsum("nji,nj->ni", R, F_k[:, :3] - np.cross(pk, F_k[:, 3:]))
        out[:, 3:] += np.einsum("nji,nj->ni", R, F_k[:, 3:])
    return out


def _rotor_flow(vehicle, t, q, v, speeds_all, wind, wr, kin=None) -> dict:
    """Add what the airflow adds to each airflow-dependent rotor's wrench (:mod:`mavpin.aero.rotor`)
    to ``wr`` (N, n_rotors, 6) in ``{b}``, thesis order, and return ``{rotor index: torque Q (N,)}``
    [N·m] of those rotors (the load a massless rotor's motor balances). Evaluated with one CasADi
    function per rotor mapped over all output times; per row in numpy when the wind is not
    CasADi-aware."""
    import casadi as ca

    from .aero.hooks import frame_motion, rotor_flow_closed_form
    from .aero.rotor import rotor_loads
    from .wind import as_wind

    flow = vehicle.flow_rotors
    if not flow:
        return {}
    w = as_wind(wind)
    index = {r.name: i for i, r in enumerate(vehicle.rotors)}
    joints = sorted({r.parent_joint_id for r in flow})
    T_sb, _, V, T = kin if kin is not None else _kinematics(vehicle, q, v, joints, False)
    N = len(t)
    rho = vehicle.air_density
    out = {}
    for r in flow:
        i, j = index[r.name], r.parent_joint_id
        args = [ca.SX.sym("w"), ca.SX.sym("V", 6), ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("t")]

        def loads(ws, Vs, Rs, ps, ts, o_wind=w):
            F = rotor_flow_closed_form(r, ws, Vs, Rs, ps, air_density=rho, wind=o_wind, t=ts)
            V_r, wind_r = frame_motion(Vs, Rs, ps, r.placement, o_wind, ts)
            return F, rotor_loads(r, ws, V_r, wind_r, air_density=rho)["torque"]

        try:
            f = ca.Function("flow", args, list(loads(*args))).map(N)
            F_k, Q = f(speeds_all[:, i][None, :], V[j].T, _hstack_rotations(T[j]), T[j][:, :3, 3].T,
                       np.asarray(t, float)[None, :])
            F_k, Q = np.asarray(F_k).T, np.asarray(Q).ravel()
        except (TypeError, ValueError, NotImplementedError, RuntimeError):
            F_k, Q = np.zeros((N, 6)), np.zeros(N)
            for k in range(N):
                Fk, Qk = loads(float(speeds_all[k, i]), V[j][k], T[j][k, :3, :3], T[j][k, :3, 3].copy(), float(t[k]))
                F_k[k], Q[k] = np.asarray(Fk, float).ravel(), float(Qk)
        R, pk = _relative(T[j], T_sb)
        wr[:, i, :3] += np.einsum("nji,nj->ni", R, F_k[:, :3] - np.cross(pk, F_k[:, 3:]))
        wr[:, i, 3:] += np.einsum("nji,nj->ni", R, F_k[:, 3:])
        out[i] = Q
    return out


_OUTPUT_FUNCTIONS: dict = {}


def _compiled_outputs(vehicle, t, q, v, speeds_all, wind, has_aero: bool, fixed: bool):
    """The airflow outputs of every output time from one compiled function of the closed form
    (:class:`~mavpin.dynamics.recursive.TreeDynamics` kinematics, the same wing, body-drag and
    rotor-airflow hooks as :func:`_aero_in_body` and :func:`_rotor_flow`), mapped over the times:
    ``(aero (N, 6) or None, {rotor index: (wrench added in {b} (N, 6), torque (N,))},
    T_b,ri (N, n_rotors, 4, 4) or None)``; ``None`` when it cannot be made (a wind the generated
    code cannot express, no C compiler): the callers then take the Pinocchio loop. The library is
    built once per vehicle and wind (cached like the compiled simulation step)."""
    import casadi as ca

    from .compiled_step import CompilerMissing, _build, _flags
    from .wind import as_wind

    w = as_wind(wind)
    has_aero, fixed = bool(has_aero), bool(fixed)
    names = {r.name for r in vehicle.flow_rotors}
    flow = [i for i, r in enumerate(vehicle.rotors) if r.name in names]
    if not (has_aero or flow or not fixed):
        return None
    key = (id(vehicle), id(vehicle.model), None if w.velocity is None else tuple(np.ravel(w.velocity).tolist()),
           id(w.function), has_aero, fixed)
    hit = _OUTPUT_FUNCTIONS.get(key)
    if hit is None or hit[0] is not vehicle or hit[4] is not w.function:
        try:
            fn = _outputs_function(vehicle, w, has_aero, fixed, flow)
            with tempfile.TemporaryDirectory(prefix="mavpin-out-gen-") as tmp:
                gen = ca.CodeGenerator("outputs.c", {"with_header": False, "casadi_real": "double",
                                                     "casadi_int": "long long int"})
                gen.add(fn)
                gen.generate(tmp + "/")
                source = open(tmp + "/outputs.c").read()
            lib = _build(source, _flags(), ("-lm",), "outputs")
            ext = ca.external(fn.name(), str(lib))
        except (TypeError, ValueError, NotImplementedError, RuntimeError, CompilerMissing):
            _OUTPUT_FUNCTIONS[key] = (vehicle, None, flow, None, w.function)  # not again for this vehicle and wind
            return None
        if len(_OUTPUT_FUNCTIONS) > 16:
            _OUTPUT_FUNCTIONS.clear()
        hit = _OUTPUT_FUNCTIONS[key] = (vehicle, ext, flow, None, w.function)
    _, ext, flow, _, _ = hit
    if ext is None:
        return None
    N = len(t)
    mapped = ext.map(N) if hit[3] is None or hit[3][0] != N else hit[3][1]
    _OUTPUT_FUNCTIONS[key] = (*hit[:3], (N, mapped), hit[4])
    # the mapped function reads and writes numpy memory directly (columns = output times)
    ins = [np.ascontiguousarray(a, dtype=float) for a in (q, v, np.asarray(t, float), speeds_all)]
    outs = [np.zeros((N, mapped.size1_out(i))) for i in range(mapped.n_out())]
    buf, evaluate = mapped.buffer()
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a.reshape(-1)))
    for i, a in enumerate(outs):
        buf.set_res(i, memoryview(a.reshape(-1)))
    evaluate()
    aero = outs[0] if has_aero else None
    flows = {i: (outs[1][:, 6 * k:6 * k + 6], outs[2][:, k]) for k, i in enumerate(flow)}
    T_br = None
    if not fixed:
        X = outs[3].reshape(N, vehicle.n_rotors, 12)
        T_br = np.zeros((N, vehicle.n_rotors, 4, 4))
        T_br[..., :3, :3] = X[..., 0:9].reshape(N, vehicle.n_rotors, 3, 3).transpose(0, 1, 3, 2)
        T_br[..., :3, 3] = X[..., 9:12]
        T_br[..., 3, 3] = 1.0
    return aero, flows, T_br


def _outputs_function(vehicle, wind, has_aero: bool, fixed: bool, flow):
    """The CasADi function of :func:`_compiled_outputs`: ``(q, v, t, speeds) -> (aero (6), flow
    wrenches (6 per airflow rotor), flow torques, vec R and p of every rotor frame in {b})``."""
    import casadi as ca

    from . import lie
    from .aero.hooks import aero_wrench_on_joint, frame_motion, rotor_flow_closed_form
    from .aero.rotor import rotor_loads
    from .dynamics.recursive import TreeDynamics

    m = vehicle.model
    tree = TreeDynamics.from_vehicle(vehicle)
    qs, vs, ts, ws = ca.SX.sym("q", m.nq), ca.SX.sym("v", m.nv), ca.SX.sym("t"), ca.SX.sym("w", vehicle.n_rotors)
    st = tree.state_from_pin(qs, vs)
    R_sb, p_sb = st["R_sb"], st["p_sb"]
    T_b, V = tree.kinematics(st["theta"], st["theta_dot"], st["V_b"])
    speeds = [ws[k] for k in range(vehicle.n_rotors)]

    def pose(j):  # world pose of joint j's frame: R_s, p_s
        c = j - 1
        return R_sb @ T_b[c][0:3, 0:3], p_sb + R_sb @ T_b[c][0:3, 3]

    def in_body(j, F):  # a wrench at joint j's frame, in {b}: [Ad_{T_cb}]ᵀ F, T_cb = T_bc⁻¹
        return lie.adjoint(lie.inverse(T_b[j - 1])).T @ F

    aero = ca.SX.zeros(6)
    if has_aero:
        for j in sorted({x.parent_joint_id for x in (*vehicle.wings, *vehicle.body_drag)}):
            R_s, p_s = pose(j)
            aero = aero + in_body(j, aero_wrench_on_joint(vehicle, j, V[j - 1], R_s, p_s, wind=wind, t=ts,
                                                          rotors=False, speeds=speeds))
    fw, fq = [], []
    for i in flow:
        r = vehicle.rotors[i]
        j = r.parent_joint_id
        R_s, p_s = pose(j)
        fw.append(in_body(j, rotor_flow_closed_form(r, speeds[i], V[j - 1], R_s, p_s,
                                                    air_density=vehicle.air_density, wind=wind, t=ts)))
        V_r, wind_r = frame_motion(V[j - 1], R_s, p_s, r.placement, wind, ts)
        fq.append(rotor_loads(r, speeds[i], V_r, wind_r, air_density=vehicle.air_density)["torque"])
    frames = []
    if not fixed:
        for r in vehicle.rotors:
            f = m.frames[r.frame_id]
            T = T_b[f.parentJoint - 1] @ ca.DM(np.asarray(f.placement.homogeneous))
            frames += [ca.vec(T[0:3, 0:3]), T[0:3, 3]]
    return ca.Function("mavpin_outputs", [qs, vs, ts, ws],
                       [aero, ca.vertcat(*fw) if fw else ca.SX.zeros(0), ca.vertcat(*fq) if fq else ca.SX.zeros(0),
                        ca.vertcat(*frames) if frames else ca.SX.zeros(0)])


def _record_all(vehicle, t, q, v, controls, wind, coeff, others, has_aero, om_all, tau_all,
                speeds_all, wr, aero, p_mech, volts, p_el, amps):
    """All rows of the output arrays at once (what :func:`_record_one` does row by row)."""
    from .motor import motor_voltage

    m = vehicle.model
    N = len(t)
    torques, speeds = getattr(controls, "torques", None), getattr(controls, "speeds", None)
    if (getattr(controls, "accelerations", True) is None and getattr(controls, "voltages", True) is None
            and getattr(torques, "constant", None) is not None
            and (speeds is None or getattr(speeds, "constant", None) is not None)):
        tau_all[:] = torques.constant  # held inputs: the same at every output time
        if speeds is not None:
            om_all[:] = speeds.constant
    else:
        for k in range(N):
            tau, om = controls(t[k], v[k], q[k])
            tau_all[k] = tau[6:]
            if om is not None:
                om_all[k] = om
    tau_full = np.concatenate([np.zeros((N, 6)), tau_all], axis=1)
    kin = 0
    for i, r in enumerate(vehicle.rotors):
        if r.joint_id is not None:
            speeds_all[:, i] = r.direction * v[:, m.joints[r.joint_id].idx_v]
        else:
            speeds_all[:, i] = om_all[:, kin]
            kin += 1
    n_rot = vehicle.n_rotors
    fixed = _fixed_rotor_geometry(vehicle)
    compiled = _compiled_outputs(vehicle, t, q, v, speeds_all, wind, has_aero, fixed)
    kin = None
    if compiled is None:
        aero_joints = sorted({x.parent_joint_id for x in (*vehicle.wings, *vehicle.body_drag)}) if has_aero else []
        flow_joints = sorted({r.parent_joint_id for r in vehicle.flow_rotors})
        # one pass of the kinematics for the wings, body drag, airflow rotors and moving rotor frames
        kin = _kinematics(vehicle, q, v, sorted(set(aero_joints) | set(flow_joints)), not fixed) \
            if (has_aero or flow_joints or not fixed) else None
    if fixed:
        T = np.array([P.homogeneous for P in rotor_poses_in_body(vehicle)])[None]  # (1, n_rot, 4, 4)
    elif compiled is not None:
        T = compiled[2]
    else:
        T_s = kin[1]
        R_, p_ = _relative(np.broadcast_to(kin[0][:, None], T_s.shape), T_s)  # T_b,ri = T_sb⁻¹ T_s,ri
        T = np.zeros(T_s.shape)
        T[..., :3, :3], T[..., :3, 3], T[..., 3, 3] = R_, p_, 1.0
    if n_rot:
        C = np.array(coeff)  # (n_rot, 6) in {ri}, thesis order (τ, f)
        R, pos = T[..., :3, :3], T[..., :3, 3]
        f_b = np.einsum("...ij,...j->...i", R, np.broadcast_to(C[:, 3:], R.shape[:-1]))
        tau_b = np.einsum("...ij,...j->...i", R, np.broadcast_to(C[:, :3], R.shape[:-1])) + np.cross(pos, f_b)
        cols = np.concatenate([tau_b, f_b], axis=-1)  # (1 or N, n_rot, 6): [Ad_{T_ri,b}]ᵀ C_i
        wr[:] = cols * (speeds_all ** 2)[:, :, None]
    if compiled is not None:
        if has_aero:
            aero[:] = compiled[0]
        flow_torque = {}
        for i, (F_b, Q) in compiled[1].items():
            wr[:, i] += F_b
            flow_torque[i] = Q
    else:
        if has_aero:
            a = _aero_in_body(vehicle, t, q, v, wind, kin)
            if a is None:
                for k in range(N):
                    aero[k] = _aero_wrench_b(vehicle, q[k], v[k], wind, t[k], w)
            else:
                aero[:] = a
        flow_torque = _rotor_flow(vehicle, t, q, v, speeds_all, wind, wr, kin)
    for i, r in enumerate(vehicle.rotors):
        w = speeds_all[:, i]
        if r.joint_id is not None:
            torque = r.direction * tau_full[:, m.joints[r.joint_id].idx_v]
        elif i in flow_torque:
            torque = flow_torque[i]
        else:
            torque = float(r.axis @ (r.k_drag * r.axis)) * w ** 2
        p_mech[:, i] = torque * w
        if r.motor is not None:
            volts[:, i] = motor_voltage(r.motor, torque, w)
            amps[:, i] = torque / r.motor.torque_constant
            p_el[:, i] = volts[:, i] * amps[:, i]
    for i, j in enumerate(others, start=vehicle.n_rotors):
        torque, rate = tau_full[:, j.idx_v], v[:, j.idx_v]
        p_mech[:, i] = torque * rate
        if j.motor is not None:
            volts[:, i] = motor_voltage(j.motor, torque, rate)
            amps[:, i] = torque / j.motor.torque_constant
            p_el[:, i] = volts[:, i] * amps[:, i]


def run_trajectory(vehicle, t, q, v, input_speeds, joint_torques, voltages=None, motor_names=(),
                   interpolation: str = "linear", joint_accelerations=None, **meta) -> Trajectory:
    """The :class:`~mavpin.trajectory.Trajectory` of a run: ``rotor_speeds`` of the input rotors
    (if any), the applied ``joint_torques`` (if any joint), the ``voltages`` and
    ``joint_accelerations`` inputs (if given), each held between output times by ``interpolation``."""
    inputs, names = {}, {}
    if vehicle.input_rotors:
        inputs["rotor_speeds"] = input_speeds
        names["rotor_speeds"] = tuple(r.name for r in vehicle.input_rotors)
    if vehicle.joints:
        inputs["joint_torques"] = joint_torques
        names["joint_torques"] = tuple(vehicle.joint_names)
    if voltages is not None:
        inputs["voltages"] = voltages
        names["voltages"] = tuple(motor_names)
    if joint_accelerations is not None:
        inputs["joint_accelerations"] = joint_accelerations
        names["joint_accelerations"] = tuple(vehicle.joint_names)
    return Trajectory.from_vehicle(vehicle, t, q, v, inputs, names, {g: interpolation for g in inputs},
                                   source="simulate", **meta)


def record_outputs(vehicle, t, q, v, controls, wind, *, method, success, message, stats, settings):
    """Evaluate inputs, wrenches and power at every output time; build the result."""
    n_rot = vehicle.n_rotors
    others = [j for j in vehicle.joints if j.role != "rotor"]
    actuators = tuple([r.name for r in vehicle.rotors] + [j.name for j in others])
    N = len(t)
    n_in = len(vehicle.input_rotors)
    om_all = np.zeros((N, n_in))
    tau_all = np.zeros((N, vehicle.model.nv - 6))
    speeds_all = np.zeros((N, n_rot))
    wr = np.zeros((N, n_rot, 6))
    aero = np.zeros((N, 6))
    p_mech = np.zeros((N, len(actuators)))
    volts = np.full((N, len(actuators)), np.nan)
    p_el = np.full((N, len(actuators)), np.nan)
    amps = np.full((N, len(actuators)), np.nan)
    has_aero = bool(vehicle.drag and (vehicle.wings or vehicle.body_drag))
    coeff = [r.thrust_wrench_coefficient() for r in vehicle.rotors]
    with np.errstate(over="ignore", invalid="ignore"):  # a diverged run records inf
        if np.all(np.isfinite(q)) and np.all(np.isfinite(v)):
            _record_all(vehicle, t, q, v, controls, wind, coeff, others, has_aero, om_all, tau_all,
                        speeds_all, wr, aero, p_mech, volts, p_el, amps)
        else:
            for k in range(N):
                _record_one(vehicle, k, t, q, v, controls, wind, coeff, others, has_aero, om_all,
                            tau_all, speeds_all, wr, aero, p_mech, volts, p_el, amps)
    qn, vn = state_names(vehicle)
    violations = tuple(limit_violations(vehicle, t, q, v, speeds_all, tau_all, volts, amps))
    u_in = qdd = None
    if controls.voltages is not None:
        u_in = np.array([controls.voltages(tk) for tk in t]).reshape(N, len(controls.motors))
    if controls.accelerations is not None:
        qdd = np.array([controls.accelerations(tk) for tk in t]).reshape(N, vehicle.model.nv - 6)
    rows = [q, v, tau_all, om_all] + [x for x in (u_in, qdd) if x is not None]
    ok = np.all(np.isfinite(np.concatenate([r.reshape(N, -1) for r in rows], axis=1)), axis=1)
    K = N if ok.all() else int(np.argmin(ok))  # a diverged run: its trajectory up to the first non-finite row
    traj = None
    if K:
        traj = run_trajectory(vehicle, t[:K], q[:K], v[:K], om_all[:K], tau_all[:K],
                              None if u_in is None else u_in[:K], [m[0] for m in controls.motors],
                              settings.get("interpolation", "linear"),
                              joint_accelerations=None if qdd is None else qdd[:K], method=method,
                              wind=wind_meta(wind))
    return SimulationResult(
        vehicle.name, method, t, q, v, om_all, tau_all, speeds_all, wr, aero, actuators, p_mech,
        volts, p_el, qn, vn, bool(success) and not violations,
        _status_message(success, message, violations), int(stats["steps"]),
        int(stats["rejected"]), int(stats["evaluations"]), dict(settings), amps, bool(success),
        violations, traj)


def _status_message(integration_ok: bool, message: str, violations) -> str:
    """The integrator's message, then what the trajectory breaks."""
    if not violations:
        return message
    more = f" (and {len(violations) - 1} more, see violations)" if len(violations) > 1 else ""
    return f"{message}, but the run breaks a limit: {violations[0]}{more}"


def limit_violations(vehicle, t, q, v, speeds, joint_torques, voltages, currents,
                     rtol: float = 1e-9) -> list[str]:
    """Every limit a trajectory breaks at its output times, one message per limit and element.

    Checked: rotor speeds against ``[speed_min, speed_max]``; every joint's position range
    (revolute/prismatic), velocity and effort limits of the URDF ``<limit>`` (rotor joints too:
    a rotor's speed is its joint's velocity); motor voltages against ``voltage_max`` and currents
    against ``current_max`` (saturation: the simulation applies the inputs unclipped). Arrays as
    in :class:`SimulationResult`; the actuator columns of ``voltages``/``currents`` are the rotors
    then the non-rotor joints. ``rtol``: relative slack on each limit. Non-finite rows (a run
    that diverged, already reported as such) are skipped.
    """
    out = []

    def check(x, lo, hi, what):
        slack = rtol * max(abs(lo) if np.isfinite(lo) else 0.0, abs(hi) if np.isfinite(hi) else 0.0, 1.0)
        with np.errstate(invalid="ignore"):
            bad = np.isfinite(x) & ((x < lo - slack) | (x > hi + slack))
        if bad.any():
            worst = x[bad][np.argmax(np.abs(x[bad]))]
            out.append(f"{what(worst)} (first at t = {t[int(np.argmax(bad))]:.6g} s)")

    for i, r in enumerate(vehicle.rotors):
        check(speeds[:, i], r.speed_min, r.speed_max,
              lambda w, r=r: f"{r.name}: speed {w:.6g} rad/s outside its limits "
                             f"[{r.speed_min:g}, {r.speed_max:g}] rad/s")
    for k, j in enumerate(vehicle.joints):
        if j.nq == 1 and (np.isfinite(j.lower) or np.isfinite(j.upper)):
            check(q[:, j.idx_q], j.lower, j.upper,
                  lambda x, j=j: f"joint {j.name}: position {x:.6g} outside its <limit> "
                                 f"[{j.lower:g}, {j.upper:g}]")
        if np.isfinite(j.velocity):
            check(v[:, j.idx_v], -j.velocity, j.velocity,
                  lambda x, j=j: f"joint {j.name}: velocity {x:.6g} beyond its "
                                 f"<limit velocity=\"{j.velocity:g}\">")
        if np.isfinite(j.effort):
            check(joint_torques[:, k], -j.effort, j.effort,
                  lambda x, j=j: f"joint {j.name}: torque/force {x:.6g} beyond its "
                                 f"<limit effort=\"{j.effort:g}\">")
    others = [j for j in vehicle.joints if j.role != "rotor"]
    motors = [(r.name, r.motor) for r in vehicle.rotors] + [(j.name, j.motor) for j in others]
    for c, (name, m) in enumerate(motors):
        if m is None:
            continue
        for arr, lim, what, unit in ((voltages, m.voltage_max, "voltage", "V"),
                                     (currents, m.current_max, "current", "A")):
            if lim is not None:
                check(arr[:, c], -lim, lim,
                      lambda x, name=name, what=what, unit=unit, lim=lim:
                      f"{name}: motor {what} {x:.6g} {unit} beyond {what}_max {lim:g} {unit} "
                      "(saturation: the input is applied unclipped)")
    return out


__all__ = ["SimulationResult", "record_outputs", "run_trajectory", "body_wrench", "state_names", "limit_violations"]
