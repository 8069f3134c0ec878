"""Wing and body-drag wrenches as Pinocchio external forces (numpy path).

``aero_wrenches(vehicle, q, v, wind, t)`` runs Pinocchio's forward kinematics, reads each wing
frame ``{wα'}`` (``Wing.frame_id``) and each drag link's frame (``BodyDrag.frame_id``) — its twist
with ``getFrameVelocity(..., LOCAL)`` and its pose ``oMf`` — evaluates the wrench at that frame
(:func:`mavpin.aero.wing.wing_wrench`, :func:`mavpin.aero.drag.body_drag_wrench`, with the wind
``R_sfᵀ w_s(p_sf, t)``), and returns it as one ``pin.Force`` per joint, in the joint's LOCAL frame
(``jMf.act``), Pinocchio order ``(f, τ)`` — what ``pin.aba``/``pin.rnea`` take as ``fext``. The
conversion between orderings is :mod:`mavpin.spatial`'s. The closed-form twin of this module,
fed by the recursive kinematics instead of Pinocchio's, is :mod:`mavpin.aero.hooks`.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..spatial import force_to_pin, motion_from_pin
from ..wind import as_wind
from .drag import body_drag_wrench, validate_body_drag
from .rotor import flow_rotors, rotor_wrench_correction, slipstream_velocity
from .wing import AIRSPEED_EPS, validate_wing, wing_wrench_in_slipstream


def _frame_state(model, data, fid, w, t):
    """Twist (thesis order) of frame ``fid`` in itself and the wind in its axes."""
    V_f = motion_from_pin(pin.getFrameVelocity(model, data, fid, pin.LOCAL))
    oMf = data.oMf[fid]
    w_s = w.at(oMf.translation.copy(), t)
    return V_f, oMf.rotation.T @ w_s


def _add(fext, model, fid, F_f):
    """Add the wrench ``F_f`` (thesis order, at frame ``fid``) to its parent joint's LOCAL force."""
    frame = model.frames[fid]
    fext[frame.parentJoint] = fext[frame.parentJoint] + frame.placement.act(pin.Force(force_to_pin(F_f)))


def _slipstream(vehicle, model, data, wing, w, t, speeds):
    """The slipstream air velocity at ``{wα'}`` in its axes of ``wing``'s rotor (``None`` if none),
    from the rotor frame's own Pinocchio state (its spin about the axis changes nothing)."""
    if wing.slipstream_rotor is None:
        return None
    if speeds is None:
        raise ValueError(f"wing {wing.name!r} sits in the slipstream of rotor {wing.slipstream_rotor!r}: "
                         "pass speeds= (rad/s, all rotors)")
    i = next(k for k, r in enumerate(vehicle.rotors) if r.name == wing.slipstream_rotor)
    rotor = vehicle.rotors[i]
    V_r, wind_r = _frame_state(model, data, rotor.frame_id, w, t)
    u_r = slipstream_velocity(rotor, float(speeds[i]), V_r, wind_r, air_density=vehicle.air_density)
    return data.oMf[wing.frame_id].rotation.T @ data.oMf[rotor.frame_id].rotation @ u_r


def aero_wrenches(vehicle, q, v, wind=None, t: float = 0.0, eps: float = AIRSPEED_EPS,
                  speeds=None, rotors: bool = True) -> pin.StdVec_Force:
    """Aerodynamic (thesis §3.2.1), body-drag (eq. 3.1.7) and rotor-airflow forces, one
    ``pin.Force`` per joint.

    q, v : Pinocchio configuration and velocity (``docs/conventions.md``); wind : ``None``, a
    constant (3,) [m/s] in ``{s}``, a callable ``(p_world, t) -> (3,)`` or a
    :class:`mavpin.wind.Wind`; t [s]; speeds : the speeds [rad/s] of all rotors
    (``vehicle.rotors`` order, :func:`mavpin.wrenches.rotor_speeds`), needed when a rotor's wrench
    depends on the air (read from ``v`` when every rotor is a rotor body) — its force here is what
    the flow adds to ``C_i θ̇²``
    (:func:`mavpin.aero.rotor.rotor_wrench_correction`; the thesis part is
    :func:`mavpin.wrenches.rotor_external_forces`). Each force is in the LOCAL frame of its
    joint, Pinocchio order (linear first). All zero when ``vehicle.drag`` is ``False``;
    ``rotors=False``: wings and body drag only.
    """
    model = vehicle.model
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    flow = flow_rotors(vehicle) if rotors else ()
    if not vehicle.drag or not (vehicle.wings or vehicle.body_drag or flow):
        return fext
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    if q.shape != (model.nq,) or v.shape != (model.nv,):
        raise ValueError(f"aero_wrenches: q has shape {q.shape} and v {v.shape}; vehicle "
                         f"{vehicle.name!r} needs ({model.nq},) and ({model.nv},)")
    w = as_wind(wind)
    data = model.createData()
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    if speeds is None and not vehicle.input_rotors and (flow or any(x.slipstream_rotor for x in vehicle.wings)):
        from ..wrenches import rotor_speeds

        speeds = rotor_speeds(vehicle, v)  # every rotor is a body: its speed is in v
    for wing in vehicle.wings:
        validate_wing(wing)
        V_f, wind_f = _frame_state(model, data, wing.frame_id, w, t)
        _add(fext, model, wing.frame_id, wing_wrench_in_slipstream(
            wing, V_f, wind_f, _slipstream(vehicle, model, data, wing, w, t, speeds),
            air_density=vehicle.air_density, eps=eps))
    for drag in vehicle.body_drag:
        validate_body_drag(drag)
        V_f, wind_f = _frame_state(model, data, drag.frame_id, w, t)
        _add(fext, model, drag.frame_id, body_drag_wrench(drag, V_f, wind_f))
    if flow:
        if speeds is None:
            raise ValueError(f"vehicle {vehicle.name!r}: rotors {[r.name for r in flow]} depend on the "
                             f"airflow and rotors {[r.name for r in vehicle.input_rotors]} take their "
                             "speed as an input: pass speeds= (rad/s, all rotors, vehicle.rotors order; "
                             "mavpin.wrenches.rotor_speeds(vehicle, v, omega_inputs))")
        index = {r.name: i for i, r in enumerate(vehicle.rotors)}
        for r in flow:
            V_r, wind_r = _frame_state(model, data, r.frame_id, w, t)
            _add(fext, model, r.frame_id, rotor_wrench_correction(
                r, float(speeds[index[r.name]]), V_r, wind_r, air_density=vehicle.air_density))
    return fext


def frame_wrenches(vehicle, q, v, wind=None, t: float = 0.0, eps: float = AIRSPEED_EPS,
                   speeds=None) -> dict:
    """The wing and drag wrenches before they are moved to the joints: ``{name: F_f}`` (thesis
    order, at and in the wing frame ``{wα'}`` — key ``"wing:<name>"`` — or the drag link frame —
    ``"drag:<link>"``); ``speeds`` as in :func:`aero_wrenches` (for wings in a slipstream)."""
    model = vehicle.model
    w = as_wind(wind)
    data = model.createData()
    q, v = np.asarray(q, float), np.asarray(v, float)
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    if speeds is None and not vehicle.input_rotors:
        from ..wrenches import rotor_speeds

        speeds = rotor_speeds(vehicle, v)
    out = {}
    for wing in vehicle.wings:
        V_f, wind_f = _frame_state(model, data, wing.frame_id, w, t)
        out[f"wing:{wing.name}"] = wing_wrench_in_slipstream(
            wing, V_f, wind_f, _slipstream(vehicle, model, data, wing, w, t, speeds),
            air_density=vehicle.air_density, eps=eps)
    for drag in vehicle.body_drag:
        V_f, wind_f = _frame_state(model, data, drag.frame_id, w, t)
        out[f"drag:{drag.link_name}"] = body_drag_wrench(drag, V_f, wind_f)
    return out


__all__ = ["aero_wrenches", "frame_wrenches"]
