"""Independent forward-kinematics check of a loaded vehicle against yourdfpy.

yourdfpy parses the URDF on its own (its own origin/axis handling and scene graph); the poses
it gives for every link relative to the root link must equal Pinocchio's BODY-frame
placements of the loaded model with the free flyer at the identity. This catches any
disagreement between the two URDF readings (rpy convention, unnormalised axes, fixed-joint
merging) and any mistake in the rotor-mode reductions; :func:`inertia_mismatch` does the same
for the total spatial inertia (mass, COM and inertia of every link, with their ``<inertial>``
origins). Used by the tests (``tests/test_description.py``, ``tests/test_description_modes.py``);
not part of loading or of ``mavpin check``.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .vehicle import Vehicle


def _load_yourdfpy(path):
    import yourdfpy

    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False,
                              build_collision_scene_graph=False, load_collision_meshes=False)


def pin_configuration(vehicle: Vehicle, angles: dict[str, float]) -> np.ndarray:
    """``q`` with the root at the identity and the given joint positions [rad or m] (others 0)."""
    q = pin.neutral(vehicle.model)
    for j in vehicle.joints:
        a = float(angles.get(j.name, 0.0))
        if j.nq == 2:  # continuous: (cos θ, sin θ)
            q[j.idx_q:j.idx_q + 2] = (np.cos(a), np.sin(a))
        else:
            q[j.idx_q] = a
    return q


def kinematics_mismatch(vehicle: Vehicle, angles: dict[str, float] | None = None) -> float:
    """Largest entry of ``|T_yourdfpy − T_pinocchio|`` over all links (4x4 root-to-link poses).

    ``angles`` maps joint names to positions; joints locked in the model (rotor joints in
    ``"lumped"``/``"ignored"`` mode) must be absent or zero.
    """
    angles = dict(angles or {})
    names = set(vehicle.joint_names)
    for k, a in angles.items():
        if k not in names and a != 0.0:
            raise ValueError(f"joint {k!r} is not a joint of the model (rotor mode "
                             f"{vehicle.rotor_mode!r}); it can only be at 0")
    urdf = _load_yourdfpy(vehicle.urdf_path)
    urdf.update_cfg(np.array([float(angles.get(n, 0.0)) for n in urdf.actuated_joint_names]))
    model = vehicle.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin_configuration(vehicle, angles))
    worst = 0.0
    for link in urdf.link_map:
        T_y = urdf.get_transform(link, urdf.base_link)
        T_p = data.oMf[model.getFrameId(link, pin.BODY)].homogeneous
        worst = max(worst, float(np.max(np.abs(T_y - T_p))))
    return worst


def inertia_mismatch(vehicle: Vehicle) -> float:
    """Largest entry of the difference of the whole vehicle's 6x6 spatial inertia about the
    root frame at the neutral configuration, yourdfpy's link inertials (summed) vs Pinocchio's
    (model inertias, after fixed-joint merging and rotor-mode reduction), relative to its largest
    entry. In ``"ignored"`` mode the rotor bodies are left out of the yourdfpy sum.
    """
    urdf = _load_yourdfpy(vehicle.urdf_path)
    urdf.update_cfg(np.zeros(len(urdf.actuated_joint_names)))
    skip: set[str] = set()
    if vehicle.rotor_mode == "ignored":
        for r in vehicle.rotors:
            if r.joint_name is not None:
                skip |= _subtree(urdf, r.joint_name)
    total_y = pin.Inertia.Zero()
    for name, link in urdf.link_map.items():
        if link.inertial is None or name in skip:
            continue
        origin = np.eye(4) if link.inertial.origin is None else link.inertial.origin
        T = urdf.get_transform(name, urdf.base_link) @ origin
        R = T[:3, :3]
        I = link.inertial.inertia if link.inertial.inertia is not None else np.zeros((3, 3))
        total_y += pin.Inertia(float(link.inertial.mass or 0.0), T[:3, 3], R @ I @ R.T)
    model = vehicle.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin_configuration(vehicle, {}))
    total_p = pin.Inertia.Zero()
    for j in range(1, model.njoints):
        total_p += data.oMi[j].act(model.inertias[j])
    A, B = total_y.matrix(), total_p.matrix()
    return float(np.max(np.abs(A - B)) / max(np.max(np.abs(A)), 1e-300))


def _subtree(urdf, joint_name: str) -> set[str]:
    out, stack = set(), [urdf.joint_map[joint_name].child]
    while stack:
        link = stack.pop()
        out.add(link)
        stack.extend(j.child for j in urdf.joint_map.values() if j.parent == link)
    return out


__all__ = ["kinematics_mismatch", "inertia_mismatch", "pin_configuration"]
