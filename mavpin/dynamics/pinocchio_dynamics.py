"""Vehicle dynamics with Pinocchio: ABA, RNEA and the thesis's hybrid form.

State and orderings: ``docs/conventions.md`` (``q`` with quaternion ``(x, y, z, w)``, ``v`` with
the body twist in LOCAL, linear part first). ``tau`` is the full ``(nv,)`` generalised force;
its first six entries (the free-flyer) must be zero for a flying vehicle — external effects
enter as forces. External forces are the rotor wrenches (thesis eq. 3.1.5), plus, when the
vehicle was loaded with ``drag=True``, wing and body-drag wrenches (:mod:`mavpin.aero`), plus
any ``fext_extra`` the caller gives (one ``pin.Force`` per joint, LOCAL frames).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..description.vehicle import Vehicle
from ..motor import motor_voltage, rotor_drag_load
from ..spatial import force_to_pin
from ..wrenches import add_forces, rotor_external_forces, rotor_speeds

Q_UNIT_TOL = 1e-8  # |norm − 1| allowed for the quaternion and (cos, sin) pairs of q


def external_forces(vehicle: Vehicle, q, v, omega_inputs=None, fext_extra=None, wind=None,
                    t: float = 0.0) -> pin.StdVec_Force:
    """All external forces on the vehicle at state ``(q, v)``: rotors, aerodynamics, extras.

    ``wind`` is a constant world-frame wind vector [m/s] or a callable ``(p_world, t) -> (3,)``
    (see :mod:`mavpin.wind`); it only matters for vehicles with wings, body drag or rotors whose
    model depends on the airflow (:mod:`mavpin.aero.rotor`).
    """
    speeds = rotor_speeds(vehicle, v, omega_inputs)
    fext = rotor_external_forces(vehicle, speeds)
    if vehicle.has_aero:
        from ..aero.pinocchio_path import aero_wrenches  # wings, body drag, rotors in moving air

        fext = add_forces(fext, aero_wrenches(vehicle, q, v, wind=wind, t=t, speeds=speeds))
    return add_forces(fext, fext_extra)


def _check_state(vehicle: Vehicle, q, v, name: str, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    m = vehicle.model
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    x = np.asarray(x, dtype=float)
    for label, arr, n in (("q", q, m.nq), ("v", v, m.nv), (name, x, m.nv)):
        if arr.shape != (n,):
            raise ValueError(f"{label} has shape {arr.shape}; vehicle {vehicle.name!r} needs ({n},)")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{label} holds non-finite values: {arr}")
    check_configuration(vehicle, q)
    return q, v, x


def check_configuration(vehicle: Vehicle, q: np.ndarray) -> None:
    """Raise ``ValueError`` unless the finite (nq,) ``q`` is a configuration of ``vehicle``: unit
    free-flyer quaternion and unit ``(cos, sin)`` of every continuous joint (to ``Q_UNIT_TOL``),
    naming each joint that is not."""
    m = vehicle.model
    if not pin.isNormalized(m, q, Q_UNIT_TOL):
        bad = []
        for jid in range(1, m.njoints):
            if m.nqs[jid] == m.nvs[jid]:
                continue  # no unit-norm part (revolute with limits, prismatic)
            k = m.idx_qs[jid] + (3 if m.nqs[jid] == 7 else 0)  # free flyer: quaternion after xyz
            k_end = m.idx_qs[jid] + m.nqs[jid]
            norm = np.linalg.norm(q[k:k_end])
            if abs(norm - 1.0) > Q_UNIT_TOL:
                bad.append(f"{m.names[jid]} q[{k}:{k_end}] has norm {norm:.12g}")
        raise ValueError(f"q is not a valid configuration of vehicle {vehicle.name!r}: "
                         f"{'; '.join(bad) or 'not normalised'}; the free-flyer quaternion (x, y, z, w) "
                         "and each continuous joint's (cos, sin) must have unit norm "
                         "(docs/conventions.md; pin.normalize(model, q) fixes rounding drift)")


def forward_dynamics(vehicle: Vehicle, q, v, tau, omega_inputs=None, fext_extra=None,
                     wind=None, t: float = 0.0) -> np.ndarray:
    """Accelerations ``a = v̇`` (nv,) from joint torques by ABA with the external forces.

    ``a[0:6]`` is the body acceleration ``V̇_b`` in Pinocchio order (linear first, LOCAL).
    """
    q, v, tau = _check_state(vehicle, q, v, "tau", tau)
    fext = external_forces(vehicle, q, v, omega_inputs, fext_extra, wind, t)
    return pin.aba(vehicle.model, vehicle.data(), q, v, tau, fext).copy()


class ForwardDynamics:
    """:func:`forward_dynamics` of one vehicle for many calls (a simulation's inner loop).

    Same result as :func:`forward_dynamics` (to rounding), cheaper per call: one ``pin.Data`` and
    one external-force vector are kept and overwritten; the rotor actions are precomputed — the
    unit wrench ``Ad*(T_{j,ri}) C_i`` of every rotor in its parent joint's LOCAL frame (Pinocchio
    order ``(f, τ)``) is a column of one matrix, so all rotor forces are one product with the
    squared speeds ``θ̇²`` (thesis eq. 3.1.5); rotor-body speeds are read from ``v`` by index.
    The wing and body-drag wrenches (vehicles loaded with ``drag=True``) are added as in
    :func:`forward_dynamics`. No shape or unit-norm checks: the caller passes valid ``(q, v)``
    (``q`` from ``pin.integrate``). ``wind``: as in :func:`external_forces`. Not thread-safe
    (one workspace): make one per thread.
    """

    def __init__(self, vehicle: Vehicle, wind=None):
        m = vehicle.model
        self.vehicle, self.model, self.wind = vehicle, m, wind
        self.data = m.createData()
        self.fext = pin.StdVec_Force()
        for _ in range(m.njoints):
            self.fext.append(pin.Force.Zero())
        self._joints = sorted({r.parent_joint_id for r in vehicle.rotors})
        B = np.zeros((6 * len(self._joints), vehicle.n_rotors))
        for i, r in enumerate(vehicle.rotors):
            k = self._joints.index(r.parent_joint_id)
            F_ri = pin.Force(force_to_pin(r.thrust_wrench_coefficient()))
            B[6 * k:6 * k + 6, i] = pin.SE3(r.placement).act(F_ri).vector
        self.rotor_matrix = B
        """(6 · joints carrying rotors, n_rotors): the rotor wrench per squared speed, by joint."""
        self._body = np.array([i for i, r in enumerate(vehicle.rotors) if r.joint_id is not None], dtype=int)
        self._body_v = np.array([m.joints[vehicle.rotors[i].joint_id].idx_v for i in self._body], dtype=int)
        self._body_dir = np.array([float(vehicle.rotors[i].direction) for i in self._body])
        self._input = np.array([i for i, r in enumerate(vehicle.rotors) if r.joint_id is None], dtype=int)
        self._aero = vehicle.has_aero

    def speeds(self, v, omega_inputs=None) -> np.ndarray:
        """Speeds of all rotors [rad/s] (``vehicle.rotors`` order): rotor bodies from ``v``, the
        others from ``omega_inputs``."""
        w = np.empty(self.vehicle.n_rotors)
        w[self._body] = self._body_dir * v[self._body_v]
        if self._input.size:
            w[self._input] = omega_inputs
        return w

    def external_forces(self, q, v, omega_inputs=None, t: float = 0.0) -> pin.StdVec_Force:
        """Rotor (and aerodynamic) forces at ``(q, v)``, one ``pin.Force`` per joint (LOCAL)."""
        w = self.speeds(v, omega_inputs)
        W = self.rotor_matrix @ (w * w)
        fext = self.fext
        for k, j in enumerate(self._joints):
            fext[j].vector = W[6 * k:6 * k + 6]
        if self._aero:
            from ..aero.pinocchio_path import aero_wrenches

            fa = aero_wrenches(self.vehicle, q, v, wind=self.wind, t=t, speeds=w)
            rotor_joints = set(self._joints)
            for j in range(1, self.model.njoints):
                fext[j].vector = (fa[j].vector + fext[j].vector) if j in rotor_joints else fa[j].vector
        return fext

    def __call__(self, q, v, tau, omega_inputs=None, t: float = 0.0) -> np.ndarray:
        """``a = v̇`` (nv,) at ``(q, v)`` with the generalised force ``tau`` (nv,) (ABA)."""
        fext = self.external_forces(q, v, omega_inputs, t)
        return pin.aba(self.model, self.data, q, v, tau, fext).copy()


def inverse_dynamics(vehicle: Vehicle, q, v, a, omega_inputs=None, fext_extra=None,
                     wind=None, t: float = 0.0) -> np.ndarray:
    """Generalised forces ``tau`` (nv,) that produce ``a`` (RNEA with the external forces).

    ``tau[0:6]`` is the wrench the free-flyer would need (zero for a consistent ``a``);
    ``tau[6:]`` are the joint torques: rotor motor torques, tilt and arm torques.
    """
    q, v, a = _check_state(vehicle, q, v, "a", a)
    fext = external_forces(vehicle, q, v, omega_inputs, fext_extra, wind, t)
    return pin.rnea(vehicle.model, vehicle.data(), q, v, a, fext).copy()


def hybrid_dynamics(vehicle: Vehicle, q, v, joint_accelerations, omega_inputs=None,
                    fext_extra=None, wind=None, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The thesis's hybrid form (eq. 3.1.12): joint accelerations given, body acceleration unknown.

    Returns ``(a_body, tau_joints)``: ``a_body`` (6,) is ``V̇_b`` in Pinocchio order and
    ``tau_joints`` (nv − 6,) the torques every joint needs (rotor motor torques, eq. 3.1.6,
    times ``direction``; tilt and arm torques).

    Method: with ``h = RNEA(q, v, [0; θ̈])``, the free-flyer rows give ``M_bb V̇_b = −h_b``; the
    joint torques are then ``RNEA(q, v, [V̇_b; θ̈])``.
    """
    m = vehicle.model
    qdd = np.asarray(joint_accelerations, dtype=float).ravel()
    if qdd.shape != (m.nv - 6,):
        raise ValueError(f"joint_accelerations has shape {qdd.shape}; vehicle {vehicle.name!r} "
                         f"has {m.nv - 6} joint velocities ({list(vehicle.joint_names)})")
    a = np.concatenate([np.zeros(6), qdd])
    q, v, a = _check_state(vehicle, q, v, "a", a)
    fext = external_forces(vehicle, q, v, omega_inputs, fext_extra, wind, t)
    data = vehicle.data()
    h = pin.rnea(m, data, q, v, a, fext)[:6].copy()
    M_bb = pin.crba(m, data, q)[:6, :6]
    a[:6] = np.linalg.solve(M_bb, -h)
    tau = pin.rnea(m, data, q, v, a, fext)
    return a[:6].copy(), tau[6:].copy()


def rotor_torques(vehicle: Vehicle, tau: np.ndarray) -> np.ndarray:
    """Motor torque about each rotor-body axis (thesis eq. 3.1.6) from the joint torques.

    ``tau`` is the full (nv,) vector; entries are ordered as ``vehicle.body_rotors``.
    """
    tau = np.asarray(tau, dtype=float)
    return np.array([r.direction * tau[vehicle.model.joints[r.joint_id].idx_v]
                     for r in vehicle.body_rotors])


def motor_voltages(vehicle: Vehicle, q, v, tau, omega_inputs=None) -> dict[str, float]:
    """Motor voltages [V] (thesis eq. 3.1.22, 3.3.36): ``u = (R/k) τ + k θ̇``, by rotor or joint name.

    * rotor bodies: ``τ`` and ``θ̇`` about the rotor axis from ``tau`` and ``v``;
    * massless rotors: the motor torque balances the drag torque, ``τ = r_iᵀ K_d r_i θ̇²``
      (eq. 3.1.6 with a massless rotor, ``B_i = −T_i``), speed from ``omega_inputs``;
    * tilt/arm joints with a motor: ``τ`` and the joint speed from ``tau`` and ``v``.
    Rotors and joints without a motor are left out.
    """
    tau = np.asarray(tau, dtype=float)
    v = np.asarray(v, dtype=float)
    speeds = rotor_speeds(vehicle, v, omega_inputs)
    out: dict[str, float] = {}
    for r, w in zip(vehicle.rotors, speeds):
        if r.motor is None:
            continue
        if r.joint_id is not None:
            torque = r.direction * tau[vehicle.model.joints[r.joint_id].idx_v]
        else:
            torque = rotor_drag_load(r, w)
        out[r.name] = motor_voltage(r.motor, torque, w)
    for j in vehicle.joints:
        if j.motor is not None and j.role != "rotor":
            out[j.name] = motor_voltage(j.motor, tau[j.idx_v], v[j.idx_v])
    return out
