"""Boundary states that are solved for before planning: static hovers at an attitude, trimmed
level flight, and task-space (frame) targets.

Each function returns a :class:`~optimal_control.problem.BoundaryState` (pose ``T_sb``, body twist
``V_b = (ω, v)`` in ``{b}``, rotor speeds [rad/s], joint positions and rates), found on the plant's
own closed-form dynamics (thesis eq. 3.1.12 through :meth:`Plant.hybrid`) with CasADi/IPOPT, and
checked: a solution whose residual body acceleration exceeds ``1e−9`` (rad/s², m/s²), or that
leaves the limits, raises :class:`~optimal_control.problem.ProblemError` naming the reason.

* :func:`static_hover` — at rest with attitude ``Rot(z, ψ) Rot(y, θ)``: joint positions and rotor
  speeds of least rotor torque (a tilt-rotor holding a pitch);
* :func:`trimmed_flight` — level flight at airspeed ``V`` along ``x_s`` (:func:`mavpin.trim`);
* :func:`frame_target` — a link point (an end effector) at a world position with the body level
  and at rest: body position, yaw and joint positions by least-squares inverse kinematics, then
  the rotor speeds of the static hover there.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mavpin import lie

from .plant import Plant, PlantError
from .problem import BoundaryState, ProblemError, yaw_pitch_rotation, yaw_pose

RESIDUAL_TOL = 1e-9


def _pitch_rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    return yaw_pitch_rotation(np.radians(yaw_deg), np.radians(pitch_deg))


def _ipopt(x, f, g, x0, lbx, ubx, lbg, ubg):
    solver = ca.nlpsol("target", "ipopt", {"x": x, "f": f, "g": g},
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-12,
                                                       "constr_viol_tol": 1e-12, "max_iter": 500}})
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    return np.asarray(sol["x"]).ravel(), solver.stats()["return_status"]


def static_hover(plant: Plant, position=(0.0, 0.0, 0.0), yaw_deg: float = 0.0, pitch_deg: float = 0.0,
                 theta=None) -> BoundaryState:
    """Rest at ``position`` [m] with attitude ``Rot(z, yaw) Rot(y, pitch)``: the joint positions
    (within their limits; fixed to ``theta`` when given) and rotor speeds (within their bounds)
    of least ``Σ (κ θ̇²)²`` for which the hybrid dynamics give ``V̇_b = 0`` with every joint at
    rest. Raises :class:`ProblemError` when no such state exists (e.g. a fixed-rotor vehicle
    asked to hold a pitch)."""
    m, n = plant.n_joints, plant.n_rotors
    R = _pitch_rotation(yaw_deg, pitch_deg)
    sc = float(np.max(plant.speed_max))
    th = ca.SX.sym("theta", m)
    w = ca.SX.sym("w", n)
    speeds = sc * w
    if plant.rigid:
        Vd = plant.body_acceleration(R, ca.DM.zeros(6), speeds * speeds)
    else:
        Vd, _ = plant.hybrid(ca.DM(R), ca.DM.zeros(6), th, ca.DM.zeros(m), speeds, ca.DM.zeros(m),
                             p_sb=ca.DM(np.asarray(position, float)))
    kap = ca.DM(plant.drag_torque / max(plant.drag_torque.max(), 1e-300))
    f = ca.sumsqr(kap * w * w)
    x = ca.vertcat(th, w)
    lo_t = np.array([max(j.lower, -np.pi) for j in plant.joints])
    hi_t = np.array([min(j.upper, np.pi) for j in plant.joints])
    if theta is not None:
        lo_t = hi_t = np.asarray(theta, dtype=float)
    lbx = np.concatenate([lo_t, plant.speed_min / sc])
    ubx = np.concatenate([hi_t, plant.speed_max / sc])
    best = None
    n_free = int(np.sum(ubx > lbx))
    for w0 in (0.7, 0.9):
        x0 = np.clip(np.concatenate([np.zeros(m) if theta is None else lo_t, np.full(n, w0)]), lbx, ubx)
        if n_free >= 6:
            z, status = _ipopt(x, f, Vd, x0, lbx, ubx, np.zeros(6), np.zeros(6))
        else:  # fewer unknowns than equations: least squares, then the residual decides
            z, status = _ipopt(x, ca.sumsqr(Vd), ca.SX(0, 1), x0, lbx, ubx, np.zeros(0), np.zeros(0))
        res = float(np.max(np.abs(np.asarray(ca.Function("r", [x], [Vd])(z)).ravel())))
        if res <= RESIDUAL_TOL and (best is None or status == "Solve_Succeeded"):
            best = z
            break
    if best is None:
        raise ProblemError(f"infeasible: vehicle {plant.name!r} cannot rest at yaw {yaw_deg:g}°, pitch "
                           f"{pitch_deg:g}° (joints within their limits, rotors within their speeds): "
                           f"the body acceleration stays {res:.3g} (IPOPT: {status})")
    T = yaw_pose(position, 0.0)
    T[:3, :3] = R
    return BoundaryState(T, np.zeros(6), sc * best[m:], best[:m].copy(), np.zeros(m))


def trimmed_flight(plant: Plant, speed: float, position=(0.0, 0.0, 0.0)) -> BoundaryState:
    """Level flight at airspeed ``speed`` [m/s] along ``x_s`` in still air, at ``position`` [m]:
    the trim of :func:`mavpin.trim` on the plant's vehicle (attitude, joint angles, rotor speeds),
    refused when it is not feasible within the limits."""
    import mavpin

    if plant.vehicle is None:
        raise ProblemError("trimmed_flight needs a plant with a vehicle")
    tr = mavpin.trim(plant.vehicle, speed=float(speed))
    if not (tr.success and tr.feasible):
        raise ProblemError(f"infeasible: no trim of {plant.name!r} at {speed:g} m/s within the limits "
                           f"({tr.message}; {', '.join(tr.violations) if tr.violations else 'no trim'})")
    from mavpin.state import VehicleState

    st = VehicleState.from_pin(plant.vehicle, tr.q, tr.v)
    T = lie.se3(st.R_sb, np.asarray(position, dtype=float))
    return BoundaryState(T, np.asarray(st.V_b, float), np.asarray(tr.omega_inputs, float),
                         np.asarray(st.theta, float), np.asarray(st.theta_dot, float))


def link_point(plant: Plant, link: str):
    """``(body index, joint id)`` of ``link`` in the plant's tree (the link frame is its joint's)."""
    model = plant.vehicle.model
    if not model.existFrame(link):
        raise PlantError(f"vehicle {plant.name!r} has no link {link!r}")
    jid = model.frames[model.getFrameId(link)].parentJoint
    return jid - 1, jid, np.asarray(model.frames[model.getFrameId(link)].placement.homogeneous)


def frame_target(plant: Plant, link: str, position, offset=(0.0, 0.0, 0.0), yaw_deg: float = 0.0,
                 body_position_hint=None) -> BoundaryState:
    """Rest with the point ``offset`` [m] of ``link`` (its frame) at world ``position`` [m], the
    body level with yaw ``yaw_deg``: body position and joint positions of least
    ``‖p_b − hint‖² + ‖θ‖²`` (hint: ``position`` raised by the link's distance at the neutral
    configuration) with the point on target, then the rotor speeds of :func:`static_hover`."""
    c, _, T_jl = link_point(plant, link)
    m = plant.n_joints
    R = _pitch_rotation(yaw_deg, 0.0)
    th, pb = ca.SX.sym("theta", m), ca.SX.sym("p_b", 3)
    T_b, _ = plant.tree.kinematics(th, ca.DM.zeros(m), ca.DM.zeros(6))
    pt = (T_b[c] @ ca.DM(T_jl) @ ca.DM(np.r_[np.asarray(offset, float), 1.0]))[0:3]
    world = ca.DM(np.asarray(position, float))
    g = pb + ca.DM(R) @ pt - world
    if body_position_hint is None:
        p0 = np.asarray(ca.Function("p", [th], [pt])(np.zeros(m))).ravel()
        body_position_hint = np.asarray(position, float) - R @ p0
    hint = ca.DM(np.asarray(body_position_hint, float))
    f = ca.sumsqr(pb - hint) + ca.sumsqr(th)
    x = ca.vertcat(pb, th)
    lo = np.concatenate([np.full(3, -np.inf), [j.lower for j in plant.joints]])
    hi = np.concatenate([np.full(3, np.inf), [j.upper for j in plant.joints]])
    z, status = _ipopt(x, f, g, np.concatenate([np.asarray(body_position_hint, float), np.zeros(m)]),
                       lo, hi, np.zeros(3), np.zeros(3))
    miss = float(np.linalg.norm(np.asarray(ca.Function("g", [x], [g])(z)).ravel()))
    if miss > 1e-9:
        raise ProblemError(f"infeasible: the point of link {link!r} cannot reach {list(position)} "
                           f"(misses by {miss:.3g} m; IPOPT: {status})")
    return static_hover(plant, z[:3], yaw_deg, 0.0, theta=z[3:])


__all__ = ["static_hover", "trimmed_flight", "frame_target", "link_point"]
