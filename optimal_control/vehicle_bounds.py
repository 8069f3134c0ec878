"""The vehicle's bounding sphere: what a scene's safety margin is measured from.

:func:`bounding_sphere` is a sphere centred at the origin of the body frame ``{b}`` (the point
the planner moves; its position is ``p_sb``) that contains, in every configuration of the
actuated joints and at every attitude,

* every ``<collision>`` and ``<visual>`` geometry of the URDF (Pinocchio's geometry models:
  boxes by their half-diagonal, cylinders by ``√(r² + (l/2)²)``, spheres, capsules, meshes by
  the corners of their bounding boxes when the mesh can be loaded), and
* every rotor disc: the rotor frame's origin plus the rotor radius (``radius`` of the rotor's
  airflow model, when the file gives one; otherwise its link's geometry above stands for it).

A point of a link below joints is bounded by the sum of the lengths of the joint placements on
its chain (revolute joints turn a subtree about their origin, keeping those distances) plus, for
prismatic joints, the largest travel: exact for a rigid vehicle, an upper bound for tilting arms.
Radius in metres.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BoundingSphere:
    """``radius`` [m] about the origin of ``{b}``; ``parts``: ``(what, reach [m])`` of everything
    it contains, largest first; ``notes``: what could not be measured (a mesh that did not load)."""

    radius: float
    parts: tuple
    notes: tuple = ()

    def as_dict(self) -> dict:
        return {"radius_m": self.radius, "centre": "origin of {b}",
                "parts": [{"what": w, "reach_m": r} for w, r in self.parts], "notes": list(self.notes)}


def _shape_radius(geom) -> float | None:
    """Radius of the smallest origin-centred sphere around a coal/hpp-fcl shape in its own frame."""
    kind = type(geom).__name__
    try:
        if kind == "Box":
            return float(np.linalg.norm(geom.halfSide))
        if kind == "Cylinder" or kind == "Cone":
            return float(np.hypot(geom.radius, geom.halfLength))
        if kind == "Sphere":
            return float(geom.radius)
        if kind == "Capsule":
            return float(geom.radius + geom.halfLength)
        geom.computeLocalAABB()
        lo, hi = np.asarray(geom.aabb_local.min_), np.asarray(geom.aabb_local.max_)
        corners = np.array([[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])])
        r = float(np.linalg.norm(corners, axis=1).max())
        return r if np.isfinite(r) else None
    except Exception:  # noqa: BLE001 - a shape coal cannot bound: reported as a note
        return None


def _chain_reach(model, joint: int) -> float:
    """Sum of the joint placements' lengths from ``joint`` up to the free flyer (excluded), plus
    the travel of prismatic joints on the way [m]."""
    reach = 0.0
    j = joint
    while j > 1:
        reach += float(np.linalg.norm(model.jointPlacements[j].translation))
        sh = model.joints[j].shortname()
        if "Prismatic" in sh:
            iq = model.joints[j].idx_q
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            reach += float(max(abs(lo), abs(hi))) if np.isfinite(lo) and np.isfinite(hi) else 0.0
        j = model.parents[j]
    return reach


def bounding_sphere(vehicle) -> BoundingSphere:
    """The bounding sphere of a loaded :class:`mavpin.description.vehicle.Vehicle` (module docstring)."""
    import pinocchio as pin

    model = vehicle.model
    parts, notes = [], []
    for gt, kind in ((pin.GeometryType.COLLISION, "collision"), (pin.GeometryType.VISUAL, "visual")):
        try:
            gm = pin.buildGeomFromUrdf(model, str(vehicle.urdf_path), gt)
        except Exception as exc:  # noqa: BLE001 - e.g. a mesh file that cannot be read
            notes.append(f"{kind} geometry not read ({type(exc).__name__}): link extents from the rotors only")
            continue
        for o in gm.geometryObjects:
            r = _shape_radius(o.geometry)
            if r is None:
                notes.append(f"{kind} geometry {o.name!r}: no extent (not counted)")
                continue
            reach = _chain_reach(model, o.parentJoint) + float(np.linalg.norm(o.placement.translation)) + r
            parts.append((f"{kind} {o.name}", reach))
    for rotor in vehicle.rotors:
        radius = rotor.flow.radius
        reach = _chain_reach(model, rotor.parent_joint_id) + float(np.linalg.norm(rotor.placement[:3, 3]))
        if radius is None:
            parts.append((f"rotor {rotor.name} origin (no radius in the file)", reach))
        else:
            parts.append((f"rotor {rotor.name} disc (radius {radius:g} m)", reach + float(radius)))
    if not parts:
        raise ValueError(f"vehicle {vehicle.name!r} has no geometry and no rotors to bound; give the scene a "
                         "vehicle_radius")
    parts.sort(key=lambda p: -p[1])
    return BoundingSphere(float(parts[0][1]), tuple(parts), tuple(notes))


def vehicle_radius(plant, scene) -> float:
    """The radius [m] the scene's margin is measured from: ``scene.vehicle_radius`` if given, else
    the bounding sphere of the plant's vehicle."""
    if scene.vehicle_radius is not None:
        return float(scene.vehicle_radius)
    vehicle = getattr(plant, "vehicle", None)
    if vehicle is None:
        raise ValueError(f"plant {plant.name!r} has no vehicle file to bound: give the scene a vehicle_radius [m]")
    return bounding_sphere(vehicle).radius
