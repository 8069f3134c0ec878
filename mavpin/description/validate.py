"""Physical checks of the URDF part of a vehicle (``docs/vehicle-format.md``, "Rules").

* every ``<inertial>`` has a mass ``> 0`` — or mass ``0`` with zero inertia (a pure frame);
* its inertia is symmetric positive definite and its principal moments satisfy the triangle
  inequality ``I₁ + I₂ ≥ I₃`` (a real mass distribution; tolerance ``1e−9·trace``);
* every moving joint has a non-zero, finite axis and ``lower ≤ upper``;
* ``floating`` and ``planar`` joints below the root are not supported (the free-flyer root is
  the only floating joint of a vehicle).

Finite numbers, unique names, known references and the single root are checked while
reading, in :mod:`.urdf_tree`.
"""
from __future__ import annotations

import numpy as np

from .errors import VehicleFormatError
from .urdf_tree import MOVING_TYPES, UrdfTree

TRIANGLE_RTOL = 1e-9


def _fmt(x) -> str:
    return np.array2string(np.asarray(x), precision=6, separator=" ", suppress_small=False)


def _named(I) -> str:
    keys = (("ixx", 0, 0), ("iyy", 1, 1), ("izz", 2, 2), ("ixy", 0, 1), ("ixz", 0, 2), ("iyz", 1, 2))
    return " ".join(f'{k}="{I[a, b]:g}"' for k, a, b in keys)


def check_link_inertias(tree: UrdfTree) -> None:
    """Masses and inertias of every link (see module docstring)."""
    for link in tree.links.values():
        if link.mass is None:
            continue
        what = f'<link name="{link.name}">'
        I = link.inertia
        if link.mass == 0.0 and not I.any():
            continue
        if link.mass <= 0.0:
            raise VehicleFormatError(
                tree.file, what + " <mass>", link.mass,
                f'mass value="{link.mass:g}" must be positive (kg); a massless link needs mass 0 '
                "and a zero inertia, or no <inertial> at all", link.line)
        eig = np.linalg.eigvalsh(I)
        if eig[0] <= 0.0:
            raise VehicleFormatError(
                tree.file, what + " <inertia>", _fmt(I),
                f"inertia {_named(I)} (kg·m²) is not positive definite: principal moments "
                f"{_fmt(eig)}; all must be > 0"
                + (" (a point mass is not accepted: give the body its physical inertia, e.g. "
                   "2/5·m·r² of a solid sphere of radius r)" if not np.abs(eig).max() > 0 else ""),
                link.line)
        tol = TRIANGLE_RTOL * eig.sum()
        if eig[0] + eig[1] < eig[2] - tol:
            raise VehicleFormatError(
                tree.file, what + " <inertia>", _fmt(I),
                f"inertia {_named(I)} violates the triangle inequality: principal moments {_fmt(eig)} kg·m² "
                f"have I1 + I2 = {eig[0] + eig[1]:.6g} < I3 = {eig[2]:.6g}; no mass distribution "
                "has this inertia (each principal moment must be ≤ the sum of the other two)",
                link.line)


def check_joints(tree: UrdfTree) -> None:
    """Axes, limits and supported types of every joint."""
    for j in tree.joints.values():
        what = f'<joint name="{j.name}">'
        if j.type in ("floating", "planar"):
            raise VehicleFormatError(
                tree.file, what, j.type,
                f'type="{j.type}" is not supported below the root (the vehicle body is the only '
                "free body); use revolute, continuous, prismatic or fixed joints", j.line)
        if j.type in MOVING_TYPES and not np.linalg.norm(j.axis) > 1e-12:
            raise VehicleFormatError(
                tree.file, what + " <axis>", _fmt(j.axis),
                f'axis xyz="{" ".join(f"{a:g}" for a in j.axis)}" must be a non-zero vector '
                "(the joint axis in the joint frame)", j.line)
        if j.lower is not None and j.upper is not None and j.type != "fixed" and j.lower > j.upper:
            raise VehicleFormatError(
                tree.file, what + " <limit>", (j.lower, j.upper),
                f'limit lower="{j.lower:g}" upper="{j.upper:g}" must have lower ≤ upper', j.line)
        for key in ("effort", "velocity"):
            val = getattr(j, key)
            if val is not None and val < 0 and j.type != "fixed":
                raise VehicleFormatError(
                    tree.file, what + " <limit>", val,
                    f'limit {key}="{val:g}" must be non-negative', j.line)


def validate_urdf(tree: UrdfTree) -> None:
    """All physical checks of the URDF part; raises :class:`VehicleFormatError`."""
    check_joints(tree)
    check_link_inertias(tree)


__all__ = ["validate_urdf", "check_link_inertias", "check_joints"]
