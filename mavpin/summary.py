"""A vehicle in numbers: mass, centre of mass, inertia, joints, rotors, wings, allocation, hover.

:func:`vehicle_summary` is what ``mavpin info`` prints (as tables, or as this dict with
``--json``). Frames and units: positions and axes in the body frame {b} (the URDF root link) [m];
the inertia about the whole vehicle's centre of mass, axes of {b} [kg m²]; the allocation matrix
maps squared rotor speeds to the body wrench in {b}, thesis order (moment, force)
(:func:`mavpin.wrenches.allocation_matrix`); speeds in rad/s.
"""
from __future__ import annotations

import numpy as np

from .description.vehicle import Vehicle


def _flow_row(r, vehicle) -> dict:
    """The rotor's airflow model (``RotorFlow``) as a JSON-ready dict; ``applied`` is false when the
    vehicle was loaded with ``drag=False`` (every rotor is then the static one)."""
    f = r.flow
    row = {"name": f.model, "applied": bool(vehicle.drag) or not f.depends_on_air,
           "rotor_drag": f.rotor_drag}
    if f.model == "momentum":
        from .aero.rotor import momentum_constants, thrust_and_torque_axes

        _, kT, _, kQ = thrust_and_torque_axes(r)
        c = momentum_constants(kT, kQ, f.radius, f.pitch, vehicle.air_density)
        row.update(radius=f.radius, pitch=f.pitch, profile_factor=f.profile_factor,
                   figure_of_merit=c["figure_of_merit"])
    elif f.model == "table":
        row.update(radius=f.radius, table=f.table.file, table_outside=f.table.outside)
    return row


def _rotor_rows(vehicle: Vehicle, hover_speeds) -> list[dict]:
    from .wrenches import rotor_poses_in_body

    rows = []
    for r, bMri, w in zip(vehicle.rotors, rotor_poses_in_body(vehicle), hover_speeds):
        rows.append({
            "name": r.name, "kind": r.kind, "link": r.link_name, "joint": r.joint_name,
            "position_b": bMri.translation.round(6).tolist(),
            "axis_b": (bMri.rotation @ r.axis).round(6).tolist(),
            "spin": r.spin, "k_thrust": r.k_thrust.tolist(), "k_drag": r.k_drag.tolist(),
            "speed_min": r.speed_min, "speed_max": r.speed_max,
            "hover_speed": float(w), "motor": None if r.motor is None else {
                "resistance": r.motor.resistance, "torque_constant": r.motor.torque_constant},
            "model": _flow_row(r, vehicle),
        })
    return rows


def vehicle_summary(vehicle: Vehicle) -> dict:
    """Mass [kg], centre of mass ``com_b`` in {b} [m], inertia ``inertia_com`` about it (axes of
    {b}) [kg m²], ``nq``/``nv``, joints (name, role, limits), rotors (pose and axis in {b}, spin,
    coefficients, speed limits, hover speed [rad/s], motor), wings, the allocation matrix with its
    rank and condition number, and the hover solution (:func:`mavpin.wrenches.hover`), at the
    neutral configuration. Every value is a JSON type (lists, floats, strings, ``None``)."""
    import pinocchio as pin

    from .wrenches import allocation_matrix, hover

    model = vehicle.model
    data = model.createData()
    q0 = vehicle.neutral()
    pin.ccrba(model, data, q0, np.zeros(model.nv))
    com = pin.centerOfMass(model, data, q0)
    hv = hover(vehicle)
    return {
        "name": vehicle.name, "source": str(vehicle.source), "urdf": str(vehicle.urdf_path),
        "rotor_mode": vehicle.rotor_mode, "mass": vehicle.mass,
        "com_b": np.asarray(com).round(9).tolist(),
        "inertia_com": np.asarray(data.Ig.inertia).round(9).tolist(),
        "nq": model.nq, "nv": model.nv,
        "joints": [{"name": j.name, "role": j.role, "lower": j.lower, "upper": j.upper}
                   for j in vehicle.joints],
        "rotors": _rotor_rows(vehicle, hv.speeds),
        "wings": [{"name": w.name, "link": w.link_name, "area": w.area, "chord": w.chord,
                   "span": w.span} for w in vehicle.wings],
        "allocation": {"rank": hv.rank, "condition_number": hv.condition_number,
                       "matrix_b": allocation_matrix(vehicle).tolist()},
        "hover": {"feasible": hv.feasible, "message": hv.message, "speeds": hv.speeds.tolist(),
                  "residual": hv.residual},
    }


__all__ = ["vehicle_summary"]
