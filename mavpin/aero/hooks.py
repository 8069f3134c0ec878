"""Aerodynamic and drag wrenches for the closed-form dynamics (thesis Algorithm 1's ``A_α`` terms).

The recursive closed form (``mavpin.dynamics.recursive``) works body by body: body ``k`` is the
child of Pinocchio joint ``jid`` and its frame ``{k}`` is that joint's frame. Every wing and every
body-drag link of the vehicle is carried by one such joint (``Wing.parent_joint_id``,
``BodyDrag.parent_joint_id``) at a constant placement ``T_{k,f}`` (``{f}`` = ``{wα'}`` or the link
frame); so is every rotor whose wrench depends on the air (``Rotor.parent_joint_id``,
``{f}`` = ``{ri}``; what the flow adds to ``C_i θ̇²``, :mod:`mavpin.aero.rotor`). For body ``k`` with twist ``V_k`` (in ``{k}``, thesis order), orientation ``R_sk`` and
position ``p_sk`` in ``{s}``:

* frame twist ``V_f = [Ad_{T_fk}] V_k`` (eq. 2.2.10), pose ``R_sf = R_sk R_kf``,
  ``p_sf = p_sk + R_sk p_kf``;
* wind in ``{f}`` axes ``R_sfᵀ w_s(p_sf, t)`` (:mod:`mavpin.wind`);
* wrench at ``{f}`` from :func:`~mavpin.aero.wing.wing_wrench` or
  :func:`~mavpin.aero.drag.body_drag_wrench`, carried to ``{k}`` by ``F_k = [Ad_{T_fk}]ᵀ F_f``
  (eq. 2.2.11) — the thesis's ``A_α = [Ad_{T_α'α}]ᵀ A_α'``.

All of it is written once for numpy and CasADi. :func:`aero_hooks` packages it as the
``hooks`` mapping ``{joint_id: hook(BodyMotion) -> F}`` that ``TreeDynamics`` accepts; the
Pinocchio path (:mod:`mavpin.aero.pinocchio_path`) computes the same wrenches from Pinocchio's
kinematics. When ``vehicle.drag`` is ``False`` no wrench is applied (empty hooks).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import lie
from ..backend import lift, ops
from ..description.types import STATIC_FLOW, BodyDrag, Wing
from ..wind import as_wind
from .drag import body_drag_wrench, validate_body_drag
from .rotor import flow_rotors, rotor_loads, rotor_wrench_correction, slipstream_velocity
from .wing import AIRSPEED_EPS, validate_wing, wing_wrench_in_slipstream


def frame_motion(V_k, R_sk, p_sk, T_kf, wind=None, t=0.0):
    """Twist ``V_f`` (6,) of frame ``{f}`` in ``{f}`` and the wind (3,) at its origin in ``{f}`` axes.

    V_k : twist of ``{k}`` in ``{k}`` (thesis order); R_sk (3×3), p_sk (3,) [m] or ``None`` (then
    the wind must be constant); T_kf : 4×4 pose of ``{f}`` in ``{k}`` (numpy constant); wind :
    anything :func:`mavpin.wind.as_wind` accepts.
    """
    o = ops(V_k, R_sk, p_sk, t)
    V_k, R_sk = lift(o, V_k), lift(o, R_sk)
    T_kf = np.asarray(T_kf, dtype=float)
    T_fk = np.linalg.inv(T_kf)
    V_f = lift(o, lie.adjoint(T_fk)) @ V_k
    R_sf = R_sk @ lift(o, T_kf[:3, :3])
    p_sf = None if p_sk is None else lift(o, p_sk) + R_sk @ lift(o, T_kf[:3, 3])
    w_s = lift(o, as_wind(wind).at(p_sf, t))
    return V_f, R_sf.T @ w_s


def wrench_to_body(F_f, T_kf):
    """``F_k = [Ad_{T_fk}]ᵀ F_f``: a wrench at ``{f}`` (thesis order) expressed at ``{k}``."""
    o = ops(F_f)
    T_fk = np.linalg.inv(np.asarray(T_kf, dtype=float))
    return lift(o, lie.adjoint(T_fk).T) @ F_f


def wing_wrench_closed_form(wing: Wing, V_k, R_sk, p_sk=None, *, air_density: float, wind=None,
                            t=0.0, eps: float = AIRSPEED_EPS, slipstream=None):
    """Aerodynamic wrench of ``wing`` on its carrying body ``{k}`` (joint ``wing.parent_joint_id``),
    in ``{k}``, thesis order ``(τ, f)`` [N·m, N] (thesis §3.2.1, Algorithm 1's ``A_α``).
    ``slipstream``: ``(rotor, speed)`` of the wing's slipstream rotor (``wing.slipstream_rotor``),
    whose hub moves with ``{k}`` at ``wing.slipstream_placement``."""
    V_f, wind_f = frame_motion(V_k, R_sk, p_sk, wing.placement, wind, t)
    u_f = None
    if slipstream is not None and wing.slipstream_rotor is not None:
        rotor, speed = slipstream
        V_r, wind_r = frame_motion(V_k, R_sk, p_sk, wing.slipstream_placement, wind, t)
        u_r = slipstream_velocity(rotor, speed, V_r, wind_r, air_density=air_density)
        R_fr = wing.placement[:3, :3].T @ np.asarray(wing.slipstream_placement, float)[:3, :3]
        u_f = lift(ops(u_r), R_fr) @ u_r
    return wrench_to_body(wing_wrench_in_slipstream(wing, V_f, wind_f, u_f, air_density=air_density, eps=eps),
                          wing.placement)


def body_drag_closed_form(drag: BodyDrag, V_k, R_sk, p_sk=None, *, wind=None, t=0.0):
    """Body-drag wrench (eq. 3.1.7's ``D_b``) of one link on its carrying body ``{k}``, in ``{k}``,
    thesis order ``(τ, f)``."""
    V_f, wind_f = frame_motion(V_k, R_sk, p_sk, drag.placement, wind, t)
    return wrench_to_body(body_drag_wrench(drag, V_f, wind_f), drag.placement)


def rotor_flow_closed_form(rotor, speed, V_k, R_sk, p_sk=None, *, air_density: float, wind=None,
                           t=0.0):
    """What the airflow adds to the wrench ``C_i θ̇²`` of ``rotor`` (carried by body ``{k}``, joint
    ``rotor.parent_joint_id``), in ``{k}``, thesis order (:func:`mavpin.aero.rotor.rotor_wrench_correction`)."""
    V_r, wind_r = frame_motion(V_k, R_sk, p_sk, rotor.placement, wind, t)
    return wrench_to_body(rotor_wrench_correction(rotor, speed, V_r, wind_r, air_density=air_density),
                          rotor.placement)


def rotor_loads_on_tree(vehicle, tree, R_sb, V_b, theta, theta_dot, omega_inputs=None, p_sb=None, *,
                       wind=None, t=0.0) -> list[dict]:
    """:func:`mavpin.aero.rotor.rotor_loads` of every rotor (``vehicle.rotors`` order) at a state of
    the closed form ``tree`` (:class:`~mavpin.dynamics.recursive.TreeDynamics`): thrust, torque,
    shaft power and its split, from the hub's motion (eq. 3.1.10 and the rotor placement) in the
    wind. A rotor that is not airflow-dependent on this vehicle (``static``, or ``vehicle.drag``
    off) gets the static loads ``k_T θ̇²``, ``k_Q θ̇²``."""
    o = ops(R_sb, V_b, theta, theta_dot, p_sb, t)
    T_b, V = tree.kinematics(theta, theta_dot, V_b)
    speeds = tree.rotor_speeds(theta_dot, omega_inputs)
    flow = {r.name for r in flow_rotors(vehicle)}
    R_sb = lift(o, R_sb)
    out = []
    for r, w in zip(vehicle.rotors, speeds):
        c = r.parent_joint_id - 1
        R_s = R_sb @ T_b[c][0:3, 0:3]
        p_s = None if p_sb is None else lift(o, p_sb) + R_sb @ T_b[c][0:3, 3]
        V_r, wind_r = frame_motion(V[c], R_s, p_s, r.placement, wind, t)
        rotor = r if r.name in flow else replace(r, flow=STATIC_FLOW)
        out.append(rotor_loads(rotor, w, V_r, wind_r, air_density=vehicle.air_density))
    return out


def aero_wrench_on_joint(vehicle, joint_id: int, V_k, R_sk, p_sk=None, *, wind=None, t=0.0,
                         eps: float = AIRSPEED_EPS, speeds=None, rotors: bool = True):
    """Sum of the wing, body-drag and rotor-airflow wrenches carried by Pinocchio joint
    ``joint_id``, in its frame, thesis order (zero if ``vehicle.drag`` is ``False``). ``speeds``:
    all rotor speeds [rad/s] (``vehicle.rotors`` order), needed when the joint carries an
    airflow-dependent rotor (:func:`mavpin.aero.rotor.flow_rotors`); ``rotors=False`` leaves the
    rotors out (wings and body drag only)."""
    o = ops(V_k, R_sk, p_sk, t)
    F = o.zeros(6)
    if not vehicle.drag:
        return F
    for i, rotor in enumerate(vehicle.rotors if rotors else ()):
        if rotor.parent_joint_id == joint_id and rotor.flow.depends_on_air:
            if speeds is None:
                raise ValueError(f"rotor {rotor.name!r} depends on the airflow (model "
                                 f"{rotor.flow.model!r}): pass the rotor speeds")
            F = F + rotor_flow_closed_form(rotor, speeds[i], V_k, R_sk, p_sk,
                                           air_density=vehicle.air_density, wind=wind, t=t)
    for wing in vehicle.wings:
        if wing.parent_joint_id == joint_id:
            slip = None
            if wing.slipstream_rotor is not None:
                if speeds is None:
                    raise ValueError(f"wing {wing.name!r} sits in the slipstream of rotor "
                                     f"{wing.slipstream_rotor!r}: pass the rotor speeds")
                i = next(k for k, r in enumerate(vehicle.rotors) if r.name == wing.slipstream_rotor)
                slip = (vehicle.rotors[i], speeds[i])
            F = F + wing_wrench_closed_form(wing, V_k, R_sk, p_sk, air_density=vehicle.air_density,
                                            wind=wind, t=t, eps=eps, slipstream=slip)
    for drag in vehicle.body_drag:
        if drag.parent_joint_id == joint_id:
            F = F + body_drag_closed_form(drag, V_k, R_sk, p_sk, wind=wind, t=t)
    return F


def aero_hooks(vehicle, wind=None, t=0.0, eps: float = AIRSPEED_EPS) -> dict:
    """``{joint_id: hook}`` for ``TreeDynamics`` (``hook(BodyMotion) -> F`` in ``{k}``, thesis order).

    One hook per joint that carries a wing, a drag link or an airflow-dependent rotor (the hook
    reads the rotor speeds from ``BodyMotion.speeds``); empty when ``vehicle.drag`` is
    ``False``. ``wind`` as in :func:`mavpin.wind.as_wind`; ``t`` [s] may be symbolic.
    """
    if not vehicle.drag:
        return {}
    w = as_wind(wind)
    for wing in vehicle.wings:
        validate_wing(wing)
    for drag in vehicle.body_drag:
        validate_body_drag(drag)
    joints = sorted({x.parent_joint_id for x in (*vehicle.wings, *vehicle.body_drag, *flow_rotors(vehicle))})

    def make(jid):
        def hook(m):
            return aero_wrench_on_joint(vehicle, jid, m.V, m.R_s, m.p_s, wind=w, t=t, eps=eps,
                                        speeds=m.speeds)
        return hook

    return {jid: make(jid) for jid in joints}


__all__ = ["frame_motion", "wrench_to_body", "wing_wrench_closed_form", "body_drag_closed_form",
           "rotor_flow_closed_form", "rotor_loads_on_tree", "aero_wrench_on_joint", "aero_hooks"]
