"""Plant variants for closed-loop runs: a model mismatch, and body drag for a gust to act on.

* :func:`scaled_vehicle`: the same vehicle with every body's mass times ``1 + mass_error`` and
  rotational inertia (about its centre of mass) times ``1 + inertia_error`` — the plant of a run
  whose controller keeps the nominal model (``mavpin fly --mass-error 0.1``: the plant is 10 %
  heavier than the controller believes). Rotor data and joint ids are unchanged.
* :func:`with_body_drag`: the vehicle with a ``<mavpin:body_drag>`` on its root link (``{b}``),
  per axis ``f_j = −(k1 v_a,j + k2 |v_a,j| v_a,j)`` with the airspeed ``v_a`` (thesis eq. 3.1.7,
  :mod:`mavpin.aero.drag`): wind acts only on wings and body drag, so a vehicle with neither (the
  bundled phantom2) needs one for a gust to push it. Refused when the root link already has one.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from ..description.types import BodyDrag


def scaled_vehicle(vehicle, mass_error: float = 0.0, inertia_error: float = 0.0):
    """``vehicle`` with masses × ``(1 + mass_error)`` and inertias × ``(1 + inertia_error)``."""
    for name, e in (("mass_error", mass_error), ("inertia_error", inertia_error)):
        if not (np.isfinite(e) and e > -1.0):
            raise ValueError(f"{name} = {e!r}; it must be a finite number > -1 (a relative error: 0.1 is +10 %)")
    if mass_error == 0.0 and inertia_error == 0.0:
        return vehicle
    model = pin.Model(vehicle.model)
    for j in range(1, model.njoints):
        Y = model.inertias[j]
        model.inertias[j] = pin.Inertia(Y.mass * (1 + mass_error), Y.lever.copy(),
                                        Y.inertia.copy() * (1 + inertia_error))
    return replace(vehicle, model=model)


def root_link_frame(vehicle) -> int:
    """Pinocchio frame id of the root link (the body frame ``{b}``)."""
    m = vehicle.model
    for fid, f in enumerate(m.frames):
        if f.parentJoint == 1 and f.type == pin.FrameType.BODY:
            return fid
    raise ValueError(f"vehicle {vehicle.name!r}: no body frame on the root joint")


def with_body_drag(vehicle, linear: float, quadratic: float):
    """``vehicle`` with the same linear [N·s/m] and quadratic [N·s²/m²] drag on every axis of
    its root link (no angular drag); unchanged when both are 0."""
    for name, k in (("linear", linear), ("quadratic", quadratic)):
        if not (np.isfinite(k) and k >= 0):
            raise ValueError(f"body drag {name} = {k!r}; it must be a finite number >= 0")
    if linear == 0 and quadratic == 0:
        return vehicle
    fid = root_link_frame(vehicle)
    link = vehicle.model.frames[fid].name
    if any(d.link_name == link for d in vehicle.body_drag):
        raise ValueError(f"vehicle {vehicle.name!r} already has body drag on its root link {link!r}")
    placement = np.array(vehicle.model.frames[fid].placement.homogeneous)
    drag = BodyDrag(link, 1, placement, np.full(3, float(linear)), np.full(3, float(quadratic)),
                    np.zeros(3), np.zeros(3), fid)
    return replace(vehicle, body_drag=tuple(vehicle.body_drag) + (drag,), drag=True)


__all__ = ["scaled_vehicle", "with_body_drag", "root_link_frame"]
