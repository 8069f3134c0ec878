"""The one state seam: the thesis state of a vehicle ↔ Pinocchio's ``(q, v)``.

=============  ==========================================  =====================================
quantity       thesis (:class:`VehicleState`)              Pinocchio ``(q, v)``
=============  ==========================================  =====================================
position       ``p_sb`` (3,) [m], ``{b}`` in ``{s}``       ``q[0:3]``
attitude       ``R_sb`` 3×3                                ``q[3:7]`` quaternion ``(x, y, z, w)``
body twist     ``V_b = (ω, v)`` (6,) in ``{b}``            ``v[0:6] = (v, ω)`` (linear first)
               [rad/s, m/s]
joint angle    ``θ_k`` scalar [rad] or [m]                 ``q`` entry, or ``(cos θ, sin θ)`` of
                                                           a continuous joint (``nq = 2``)
joint rate     ``θ̇_k`` [rad/s] or [m/s]                    ``v[6 + k]``
=============  ==========================================  =====================================

Joints are in Pinocchio order (``Vehicle.joints``), each a one-degree-of-freedom joint with
``nq`` 1 (revolute, prismatic) or 2 (continuous). The twist reordering itself is
:func:`mavpin.spatial.motion_from_pin` / :func:`~mavpin.spatial.motion_to_pin`; this module is
the only other place where the thesis ordering meets Pinocchio's (``docs/conventions.md``), and
the closed-form dynamics reach it only through :mod:`mavpin.description.parameters`.

:meth:`VehicleState.from_pin` also takes CasADi ``q``/``v`` (``SX``/``MX``/``DM`` columns): the
state then holds CasADi expressions (``R_sb`` from the normalised quaternion, a continuous
joint's angle ``atan2(sin, cos)``), for the closed form on CasADi
(:func:`mavpin.dynamics.dynamics` with ``backend="casadi"``).
"""
from __future__ import annotations

from dataclasses import dataclass
import numpy as np
import pinocchio as pin

from .backend import is_symbolic
from .description.types import frozen_array
from .spatial import motion_from_pin, motion_to_pin

__all__ = ["VehicleState", "joint_layout", "quaternion_to_rotation", "rotation_to_quaternion",
           "pose_from_pin", "pose_to_pin"]


def joint_layout(layout) -> tuple[int, ...]:
    """Per-joint ``nq`` (1 or 2) of ``layout``: a :class:`~mavpin.description.vehicle.Vehicle`
    (its ``joints``, Pinocchio order) or a sequence of ints."""
    joints = getattr(layout, "joints", None)
    nq = tuple(int(j.nq) for j in joints) if joints is not None else tuple(int(n) for n in layout)
    bad = [n for n in nq if n not in (1, 2)]
    if bad:
        raise ValueError(f"joint layout {list(nq)}: every joint must have nq 1 (revolute, prismatic) "
                         "or 2 (continuous, (cos θ, sin θ)); the thesis state has one scalar per joint")
    return nq


def quaternion_to_rotation(quat, *, scalar_first: bool = False) -> np.ndarray:
    """``R`` (3×3) of a quaternion, normalised first: ``(x, y, z, w)`` as in Pinocchio's
    ``q[3:7]``, or ``(w, x, y, z)`` with ``scalar_first=True`` (as scipy's ``from_quat``)."""
    x = np.asarray(quat, dtype=float).ravel()
    if x.shape != (4,) or not np.linalg.norm(x) > 0:
        raise ValueError(f"quaternion {x.tolist()}: expected 4 numbers, not all zero")
    xyzw = np.roll(x, -1) if scalar_first else x
    return np.array(pin.Quaternion(xyzw).normalized().matrix())


def rotation_to_quaternion(R) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` (Pinocchio's ``q[3:7]``) of a rotation matrix ``R``."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"rotation_to_quaternion: expected a 3x3 matrix, got shape {R.shape}")
    return np.array(pin.Quaternion(R).normalized().coeffs())


def pose_from_pin(q7) -> np.ndarray:
    """``T_sb`` (4×4) of Pinocchio's free-flyer configuration ``q[0:7] = (p, x, y, z, w)``."""
    q7 = np.asarray(q7, dtype=float).ravel()
    if q7.shape != (7,):
        raise ValueError(f"pose_from_pin: expected q[0:7] (7 numbers), got shape {q7.shape}")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quaternion_to_rotation(q7[3:7]), q7[0:3]
    return T


def pose_to_pin(T) -> np.ndarray:
    """Pinocchio's free-flyer configuration ``(p, x, y, z, w)`` (7,) of a pose ``T_sb`` (4×4)."""
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"pose_to_pin: expected a 4x4 matrix, got shape {T.shape}")
    return np.concatenate([T[:3, 3], rotation_to_quaternion(T[:3, :3])])


@dataclass(frozen=True, slots=True)
class VehicleState:
    """A vehicle state in thesis notation (read-only numpy arrays, SI units).

    p_sb : (3,) [m] position of ``{b}`` in ``{s}``; R_sb : 3×3 attitude of ``{b}`` in ``{s}``;
    V_b : (6,) body twist ``T_sb⁻¹ Ṫ_sb = (ω, v)`` in ``{b}`` [rad/s, m/s] (thesis order);
    theta, theta_dot : (m,) joint positions and rates, Pinocchio joint order (a scalar angle
    also for continuous joints); joint_nq : per-joint ``nq`` of the Pinocchio ``q`` this state
    maps to (default: 1 for every joint).
    """

    p_sb: np.ndarray
    R_sb: np.ndarray
    V_b: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    joint_nq: tuple[int, ...] | None = None

    def __post_init__(self):
        if self.symbolic:
            self._check_symbolic()
            return
        theta = np.asarray(self.theta, dtype=float).ravel()
        m = theta.size
        nq = (1,) * m if self.joint_nq is None else joint_layout(self.joint_nq)
        if len(nq) != m:
            raise ValueError(f"VehicleState: {m} joint positions for a layout of {len(nq)} joints")
        set_ = object.__setattr__
        set_(self, "p_sb", frozen_array(self.p_sb, (3,)))
        set_(self, "R_sb", frozen_array(self.R_sb, (3, 3)))
        set_(self, "V_b", frozen_array(self.V_b, (6,)))
        set_(self, "theta", frozen_array(theta, (m,)))
        set_(self, "theta_dot", frozen_array(self.theta_dot, (m,)))
        set_(self, "joint_nq", nq)

    @classmethod
    def from_pin(cls, layout, q, v) -> "VehicleState":
        """The thesis state of Pinocchio's ``(q, v)``; ``layout`` as in :func:`joint_layout`.

        The quaternion is normalised; a continuous joint's angle is ``atan2(sin, cos)``.
        """
        nq = joint_layout(layout)
        if is_symbolic(q) or is_symbolic(v):
            return cls._from_pin_symbolic(nq, q, v)
        q, v = np.asarray(q, dtype=float).ravel(), np.asarray(v, dtype=float).ravel()
        if q.shape != (7 + sum(nq),) or v.shape != (6 + len(nq),):
            raise ValueError(f"VehicleState.from_pin: q has {q.size} and v {v.size} entries; the "
                             f"layout (free flyer + joints with nq {list(nq)}) needs {7 + sum(nq)} "
                             f"and {6 + len(nq)}")
        theta, i = [], 7
        for n in nq:
            theta.append(q[i] if n == 1 else np.arctan2(q[i + 1], q[i]))
            i += n
        return cls(q[0:3], quaternion_to_rotation(q[3:7]), motion_from_pin(v[0:6]),
                   np.array(theta, dtype=float), v[6:], nq)

    @classmethod
    def _from_pin_symbolic(cls, nq, q, v) -> "VehicleState":
        """:meth:`from_pin` for CasADi ``q``/``v`` (columns; numbers become ``DM``)."""
        import casadi as ca

        from .dynamics.casadi_functions import quaternion_to_rotation as rotation_of

        def column(x, name, n):
            x = x if is_symbolic(x) else ca.DM(np.asarray(x, dtype=float).reshape(-1, 1))
            if x.shape != (n, 1) and not (n == 0 and x.numel() == 0):
                raise ValueError(f"VehicleState.from_pin: {name} has shape {x.shape}; the layout "
                                 f"(free flyer + joints with nq {list(nq)}) needs a ({n}, 1) column")
            return x

        q, v = column(q, "q", 7 + sum(nq)), column(v, "v", 6 + len(nq))
        theta, i = [], 7
        for n in nq:
            theta.append(q[i] if n == 1 else ca.atan2(q[i + 1], q[i]))
            i += n
        return cls(q[0:3], rotation_of(q[3:7]), motion_from_pin(v[0:6]),
                   ca.vertcat(*theta) if theta else type(q)(0, 1), v[6:], nq)

    @property
    def symbolic(self) -> bool:
        """True if the state holds CasADi expressions (built from CasADi ``q``/``v``)."""
        return any(is_symbolic(getattr(self, k)) for k in ("p_sb", "R_sb", "V_b", "theta", "theta_dot"))

    def _check_symbolic(self):
        """Shapes of a CasADi state (columns ``(n, 1)``, ``R_sb`` 3×3); values are kept as given."""
        import casadi as ca

        m = int(self.theta.numel()) if is_symbolic(self.theta) else int(np.size(self.theta))
        nq = (1,) * m if self.joint_nq is None else joint_layout(self.joint_nq)
        if len(nq) != m:
            raise ValueError(f"VehicleState: {m} joint positions for a layout of {len(nq)} joints")
        set_ = object.__setattr__
        for k, shape in (("p_sb", (3, 1)), ("R_sb", (3, 3)), ("V_b", (6, 1)), ("theta", (m, 1)),
                         ("theta_dot", (m, 1))):
            x = getattr(self, k)
            x = x if is_symbolic(x) else ca.DM(np.asarray(x, dtype=float).reshape(shape))
            if x.shape != shape and not (m == 0 and x.numel() == 0):
                raise ValueError(f"VehicleState: {k} has shape {x.shape}, expected {shape}")
            set_(self, k, x)
        set_(self, "joint_nq", nq)

    def as_pin(self) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's ``(q, v)``: quaternion ``(x, y, z, w)``, ``v`` linear first (numeric
        states only: the rotation → quaternion map has branches)."""
        if self.symbolic:
            raise ValueError("VehicleState.as_pin: this state holds CasADi expressions; the rotation → "
                             "quaternion map has branches, so only numeric states convert back")
        joints = [np.array([t]) if n == 1 else np.array([np.cos(t), np.sin(t)])
                  for n, t in zip(self.joint_nq, self.theta)]
        q = np.concatenate([self.p_sb, rotation_to_quaternion(self.R_sb), *joints])
        return q, np.concatenate([motion_to_pin(self.V_b), self.theta_dot])

    @property
    def T_sb(self) -> np.ndarray:
        """Pose of ``{b}`` in ``{s}`` (4×4; a CasADi matrix for a CasADi state)."""
        if self.symbolic:
            import casadi as ca

            return ca.vertcat(ca.horzcat(self.R_sb, self.p_sb), ca.DM([[0.0, 0.0, 0.0, 1.0]]))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.R_sb, self.p_sb
        return T

    def as_dict(self) -> dict[str, np.ndarray]:
        """Writable copies ``{"p_sb", "R_sb", "V_b", "theta", "theta_dot"}`` (CasADi states: the
        expressions themselves)."""
        if self.symbolic:
            return {k: getattr(self, k) for k in ("p_sb", "R_sb", "V_b", "theta", "theta_dot")}
        return {k: np.array(getattr(self, k)) for k in ("p_sb", "R_sb", "V_b", "theta", "theta_dot")}

