"""Independent verification of a plan: replay its rotor speeds through Pinocchio's ABA.

The optimal rotor speeds, interpolated exactly as the transcription implies
(:attr:`PlanResult.speed_function`: piecewise linear for multiple shooting, cubic B-spline
for the thesis transcription), drive Pinocchio's forward dynamics (``pin.aba`` with the rotor
thrusts and drag torques as external forces, thesis eq. 3.1.5). The state is integrated on
the Lie group with ``pin.integrate`` by a Runge–Kutta–Munthe-Kaas scheme of order 4 (stage
configurations ``q ⊕ Ω_i``, increments ``v + ½ [Ω, v] + (1/12) [Ω, [Ω, v]]`` computed with
``pin.Motion.cross``), ``substeps`` steps per transcription interval. Nothing of the CasADi
model is reused except the rotor-speed trajectory, so a wrong dynamics, a wrong integrator or a
wrong interpolation shows up as a terminal error.

The dynamics model is the plant's :class:`~mavpin.description.vehicle.Vehicle` (via
:func:`mavpin.dynamics.pinocchio_dynamics.forward_dynamics`) when it has one, else a
one-body Pinocchio model built from the plant's mass and inertia with the wrench ``K θ̇²``
applied to the free-flyer joint.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from mavpin.spatial import (force_to_pin, inertia_to_pin, motion_from_pin, motion_to_pin, se3_from_matrix,
                            se3_to_matrix)

from .result import PlanResult, ReplayReport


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

    def acceleration(self, q, v, speeds):
        if self.vehicle is not None:
            from mavpin.dynamics.pinocchio_dynamics import forward_dynamics

            tau = np.zeros(self.vehicle.model.nv)
            return forward_dynamics(self.vehicle, q, v, tau, omega_inputs=speeds)
        fext = pin.StdVec_Force()
        fext.append(pin.Force.Zero())
        fext.append(pin.Force(force_to_pin(self.plant.K @ (speeds * speeds))))
        return pin.aba(self.model, self.data, q, v, np.zeros(6), fext).copy()

    @property
    def pin_model(self):
        return self.vehicle.model if self.vehicle is not None else self.model


def _dexpinv(Om: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v + ½[Ω, v] + (1/12)[Ω, [Ω, v]]`` on the free-flyer part (Pinocchio order, linear
    first); joint velocities (entries 6:) are additive."""
    O = pin.Motion(Om[:6])
    c1 = O.cross(pin.Motion(v[:6]))
    c2 = O.cross(c1)
    out = np.array(v, dtype=float)
    out[:6] += 0.5 * c1.vector + c2.vector / 12.0
    return out


def rkmk4_step(model, q, v, h, accel):
    """One RKMK4 step of ``(q, v)`` on the free-flyer Lie group; ``accel(q, v, s)`` with ``s ∈ [0, 1]``."""
    cs = (0.0, 0.5, 0.5, 1.0)
    Ks, As = [], []
    for i, c in enumerate(cs):
        if i == 0:
            Om, vi, qi = np.zeros(len(v)), v, q
        else:
            Om = c * h * Ks[-1]
            vi = v + c * h * As[-1]
            qi = pin.integrate(model, q, Om)
        As.append(accel(qi, vi, c))
        Ks.append(vi if i == 0 else _dexpinv(Om, vi))
    Om = h / 6 * (Ks[0] + 2 * Ks[1] + 2 * Ks[2] + Ks[3])
    return pin.integrate(model, q, Om), v + h / 6 * (As[0] + 2 * As[1] + 2 * As[2] + As[3])


def _initial_state(model: pin.Model, result: PlanResult) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio ``(q, v)`` at the plan's first node (pose and body twist; joints at rest)."""
    q = pin.neutral(model)
    q[:7] = pin.SE3ToXYZQUAT(se3_from_matrix(result.poses[0]))
    v = np.zeros(model.nv)
    v[:6] = motion_to_pin(result.twists[0])
    return q, v


def replay(result: PlanResult, substeps: int = 10) -> ReplayReport:
    """Replay ``result``'s rotor speeds from its initial state; compare the end with the target.

    Returns the terminal position error [m], rotation error [rad] (angle of
    ``R_endᵀ R_target``), twist error, and the objective recomputed along the replay (5-point
    Gauss–Legendre on each of the ``N · substeps`` steps). Also stores it in ``result.replay``.
    """
    if "torque_function" in result.extra:
        return _replay_rotor_bodies(result, substeps)
    plant = result.plant
    pm = _PlantModel(plant)
    model = pm.pin_model
    N, tf = result.N, result.duration
    h = tf / (N * substeps)
    q, v = _initial_state(model, result)
    gl_x, gl_w = np.polynomial.legendre.leggauss(5)
    gl_x = 0.5 * (gl_x + 1.0)
    gl_w = 0.5 * gl_w
    J = 0.0
    times = [0.0]
    positions = [q[:3].copy()]
    for step in range(N * substeps):
        t0 = step * h

        def accel(qi, vi, c, _t0=t0):
            return pm.acceleration(qi, vi, result.speed_function(_t0 + c * h))

        for xg, wg in zip(gl_x, gl_w):
            J += h * wg * float(result_objective(result)(result.speed_function(t0 + xg * h), plant))
        q, v = rkmk4_step(model, q, v, h, accel)
        times.append(t0 + h)
        positions.append(q[:3].copy())
    T_end = se3_to_matrix(pin.XYZQUATToSE3(q[:7]))
    T_goal = result.target_pose
    dR = T_end[:3, :3].T @ T_goal[:3, :3]
    rot_err = float(np.linalg.norm(pin.log3(dR)))
    pos_err = float(np.linalg.norm(T_end[:3, 3] - T_goal[:3, 3]))
    V_end = motion_from_pin(v[:6])
    tw_err = float(np.linalg.norm(V_end - result.target_twist))
    rep = ReplayReport(pos_err, rot_err, tw_err, J, N * substeps, f"RKMK4 on pin.integrate, h={h:g} s",
                       np.array(times), np.array(positions))
    result.replay = rep
    return rep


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

        def accel(qi, vi, c, _tau=tau):
            return forward_dynamics(vehicle, qi, vi, _tau)

        q, v = rkmk4_step(model, q, v, h, accel)
        times.append(t0 + h)
        positions.append(q[:3].copy())
    T_end = se3_to_matrix(pin.XYZQUATToSE3(q[:7]))
    T_goal = result.target_pose
    rot_err = float(np.linalg.norm(pin.log3(T_end[:3, :3].T @ T_goal[:3, :3])))
    pos_err = float(np.linalg.norm(T_end[:3, 3] - T_goal[:3, 3]))
    tw_err = float(np.linalg.norm(motion_from_pin(v[:6]) - result.target_twist))
    rep = ReplayReport(pos_err, rot_err, tw_err, J, N * substeps,
                       f"RKMK4 on pin.integrate with rotor joints, h={h:g} s", np.array(times), np.array(positions))
    result.replay = rep
    return rep
