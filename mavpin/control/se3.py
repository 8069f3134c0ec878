"""Geometric tracking control on SE(3) (Lee, Leok & McClamroch, CDC 2010) with the vehicle's allocation.

Frames: ``{s}`` world (z up, gravity ``g_s = (0, 0, −g)``), ``{b}`` body; ``R = R_sb``, ``Ω`` the
angular velocity of ``{b}`` in ``{b}``; the thrust acts along ``z_b``. With the errors
``e_x = p − p_d``, ``e_v = ṗ − v_d`` (in ``{s}``) the controller asks for the force

    ``F = −k_x e_x − k_v e_v − k_i ∫e_x − m g_s + m a_d``      (in ``{s}``, [N]),

the thrust ``f = F · R e_3`` and the desired attitude ``R_d = [b_2 × b_3, b_2, b_3]`` with
``b_3 = F/‖F‖``, ``b_2 = b_3 × b_1d / ‖b_3 × b_1d‖``, ``b_1d = (cos ψ_d, sin ψ_d, 0)``; the attitude
errors ``e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨`` and ``e_Ω = Ω − Rᵀ R_d Ω_d`` give the moment about the
centre of mass (the integral term, clamped, is an addition to the 2010 law that removes the steady
position error of a wrong mass model; with it the controller is stateful: one per run)

    ``M = −k_R e_R − k_Ω e_Ω + Ω × J Ω``                (in ``{b}``, [N·m])

(the feed-forward ``Ω_d`` is the reference's body angular velocity; its derivative is left out).
``m`` [kg] and ``J`` [kg·m²] (about the centre of mass ``c`` in ``{b}``) are the *controller's*
model (:func:`mavpin.wrenches.composite_inertia` of the vehicle it was built with, neutral joints),
which may differ from the plant (``mavpin.control.models.scaled_vehicle``).

Allocation (:func:`mavpin.wrenches.allocation_matrix`, body wrench per squared speed in ``{b}``,
thesis order ``(τ, f)``, at the current joint angles): the rows ``(τ_x, τ_y, τ_z, f_z)`` — ``A₄``,
moments about the origin of ``{b}`` — must have rank 4 (**full thrust-and-torque authority**);
otherwise :class:`SE3Controller` refuses the vehicle naming the rank
(:func:`mavpin.wrenches.allocation_rank`). The wanted wrench is ``(M + c × f e_3, f)`` and the
squared speeds ``u = θ̇²`` the minimum-norm solution ``A₄⁺ (·)``.

**Saturation** (speeds within :func:`mavpin.wrenches.rotor_speed_bounds`, the top speed less
:data:`SPEED_HEADROOM`): *thrust priority,
then roll and pitch, then yaw*. The solution is split as ``u = u_f + s_1 u_rp + s_2 u_yaw`` into
the thrust part ``u_f`` (``f`` and its moment ``c × f e_3``), the roll/pitch part and the yaw
part of ``M``; ``s_1`` is the largest in ``[0, 1]`` that keeps every rotor within its bounds, then
``s_2`` given ``s_1`` (a moment that does not fit is scaled down, the thrust kept; yaw, the weak
axis of a multirotor, gives way first), and what is still outside (a thrust beyond the rotors'
range) is clipped. The command is ``saturated`` when a scale is below 1 or a rotor was clipped.
With rotor bodies this matters: a pitch command speeds up one rotor and slows its opposite, which
on a quadrotor spins the same way, so their reaction torques add up to a yaw transient larger than
the rotors' drag can answer.

Non-rotor joints (tilt, arm): held at the reference's joint positions (neutral without) by a PD
law on the joint inertia ``M_jj`` of the mass matrix at neutral, ``τ = M_jj (ω_j² e + 2 ω_j ė)``,
plus the torque that holds the joints at the current state (RNEA at zero acceleration).

Gains (:class:`SE3Gains`) are natural frequencies [rad/s] and damping ratios, turned into
``k_x = m ω_x²``, ``k_v = 2 ζ_x m ω_x``, ``k_i = m ω_x² ω_i``, ``k_R = diag(J) ω_R²``,
``k_Ω = 2 ζ_R diag(J) ω_R`` (yaw with its own, lower ``ω_ψ``: with rotor bodies the reaction torque
of a rotor's speed change is many times its drag torque, which a stiff yaw loop turns into a limit
cycle).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..lie import skew, unskew
from ..state import quaternion_to_rotation
from ..wrenches import allocation_matrix, allocation_rank, composite_inertia, rotor_speed_bounds
from .reference import FixedTarget, Reference

SPEED_HEADROOM = 0.005
"""The allocation keeps the rotor speeds this fraction below their top speed: room for the speed
loops, whose rotors the body's motion can push a little past their command."""

AUTHORITY_ROWS = (0, 1, 2, 5)
"""Rows of the allocation matrix the controller uses: moments ``τ_x, τ_y, τ_z`` and thrust ``f_z``."""


class AllocationError(ValueError):
    """The vehicle's allocation lacks full thrust-and-torque authority (message: the rank)."""


@dataclass(frozen=True, slots=True)
class SE3Gains:
    """Natural frequencies [rad/s] and damping ratios of the position, attitude and yaw loops,
    the integral action on the position (``k_i = m ω_x² ω_i``, the integral of ``e_x`` clamped to
    ``integral_limit`` [m·s] per axis; ``ω_i = 0`` switches it off) and the PD hold of tilt/arm
    joints."""

    position_frequency: float = 2.0
    position_damping: float = 1.0
    integral_frequency: float = 0.5
    integral_limit: float = 1.0
    attitude_frequency: float = 8.0
    attitude_damping: float = 1.0
    yaw_frequency: float = 1.0
    yaw_damping: float = 1.0
    joint_frequency: float = 20.0


@dataclass(frozen=True, slots=True)
class Command:
    """A controller's output: rotor speeds [rad/s] (``vehicle.rotors`` order), joint torques of
    the non-rotor joints [N·m or N] (``None``: none), whether the allocation saturated, and the
    thrust [N] and moment [N·m] in ``{b}`` it was asked for."""

    rotor_speeds: np.ndarray
    joint_torques: np.ndarray | None = None
    saturated: bool = False
    thrust: float = 0.0
    moment: np.ndarray | None = None


def authority(vehicle, q=None) -> tuple[int, np.ndarray]:
    """``(rank, A₄)``: rank of the thrust-and-torque rows of the allocation at ``q`` (neutral)."""
    A4 = allocation_matrix(vehicle, q)[list(AUTHORITY_ROWS), :]
    return allocation_rank(A4)[0], A4


def _largest_scale(u, du, lo, hi) -> float:
    """Largest ``s ∈ [0, 1]`` with ``lo ≤ u + s du ≤ hi`` for every entry that is within now."""
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(du > 0, (hi - u) / du, np.inf)
        dn = np.where(du < 0, (u - lo) / -du, np.inf)
    return float(np.clip(min(1.0, up.min(initial=np.inf), dn.min(initial=np.inf)), 0.0, 1.0))


def saturate(A4_pinv: np.ndarray, parts, lo, hi):
    """Squared speeds ``u`` from the wrench ``parts`` in priority order (module docstring):
    ``u = u_0 + s_1 u_1 + s_2 u_2 …`` with ``u_k = A₄⁺ part_k``, each ``s_k`` the largest in
    ``[0, 1]`` that keeps the rotors within ``[lo, hi]`` given the earlier ones; then clipped.
    Returns ``(u, scales, clipped)``."""
    u = A4_pinv @ parts[0]
    scales = []
    for part in parts[1:]:
        du = A4_pinv @ part
        s = _largest_scale(u, du, lo, hi)
        u = u + s * du
        scales.append(s)
    clipped = bool(np.any(u < lo - 1e-9 * hi) or np.any(u > hi * (1 + 1e-12)))
    return np.clip(u, lo, hi), scales, clipped


class SE3Controller:
    """``controller(t, q, v) -> Command`` tracking ``reference`` (a callable ``t -> Reference``,
    e.g. :class:`~mavpin.control.reference.TrajectoryReference`, or a position (3,) for a
    :class:`~mavpin.control.reference.FixedTarget` at yaw 0) on ``vehicle`` (the controller's model).

    Raises :class:`AllocationError` when the allocation's thrust-and-torque rows have rank < 4.
    """

    name = "se3"

    def __init__(self, vehicle, reference, gains: SE3Gains | None = None):
        self.vehicle = vehicle
        self.reference = reference if callable(reference) else FixedTarget(reference)
        self.gains = gains or SE3Gains()
        rank, A4 = authority(vehicle)
        if rank < 4:
            full = allocation_rank(allocation_matrix(vehicle))[0]
            raise AllocationError(
                f"vehicle {vehicle.name!r}: the SE(3) controller needs full thrust-and-torque authority "
                f"(rank 4 of the allocation rows tau_x, tau_y, tau_z, f_z); its allocation has "
                f"allocation_rank {rank} of those rows ({full} of all six)")
        G = composite_inertia(vehicle)
        self.mass = float(G[3, 3])
        self.com = unskew(G[0:3, 3:6] / self.mass)
        C = skew(self.com)
        self.inertia = G[0:3, 0:3] + self.mass * (C @ C)
        self.gravity = np.asarray(vehicle.gravity_world, dtype=float)
        g = self.gains
        self.k_x = self.mass * g.position_frequency ** 2
        self.k_v = 2 * g.position_damping * self.mass * g.position_frequency
        self.k_i = self.mass * g.position_frequency ** 2 * g.integral_frequency
        self._integral = np.zeros(3)
        self._t_last = None
        J = np.diag(self.inertia)
        w = np.array([g.attitude_frequency, g.attitude_frequency, g.yaw_frequency])
        z = np.array([g.attitude_damping, g.attitude_damping, g.yaw_damping])
        self.k_R = J * w ** 2
        self.k_W = 2 * z * J * w
        lo, hi = rotor_speed_bounds(vehicle)
        self.u_lo, self.u_hi = lo ** 2, (hi * (1.0 - SPEED_HEADROOM)) ** 2
        model = vehicle.model
        self._joints = [j for j in vehicle.joints if j.role != "rotor"]
        self.joint_names = tuple(j.name for j in self._joints)
        self._joint_v = np.array([j.idx_v for j in self._joints], dtype=int)
        self._A4_pinv = None if self._joints else np.linalg.pinv(A4)
        if self._joints:
            M = pin.crba(model, model.createData(), vehicle.neutral())
            self._M_jj = np.array([M[i, i] for i in self._joint_v])
            self._data = model.createData()

    # -- the pieces -------------------------------------------------------------------------
    def desired(self, ref: Reference, R: np.ndarray, p: np.ndarray, v_s: np.ndarray):
        """``(F [N] in {s}, f [N], R_d)`` of the position loop."""
        F = -self.k_x * (p - ref.position) - self.k_v * (v_s - ref.velocity) - self.k_i * self._integral \
            - self.mass * self.gravity + self.mass * ref.acceleration
        f = float(F @ R[:, 2])
        nF = np.linalg.norm(F)
        b3 = F / nF if nF > 1e-9 else np.array([0.0, 0.0, 1.0])
        b1d = np.array([np.cos(ref.yaw), np.sin(ref.yaw), 0.0])
        b2 = np.cross(b3, b1d)
        n2 = np.linalg.norm(b2)
        b2 = b2 / n2 if n2 > 1e-9 else np.cross(b3, np.array([1.0, 0.0, 0.0]))
        R_d = np.column_stack([np.cross(b2, b3), b2, b3])
        return F, f, R_d

    def moment(self, R, R_d, omega, omega_d) -> np.ndarray:
        """``M`` [N·m] about the centre of mass in ``{b}`` of the attitude loop."""
        e_R = 0.5 * unskew(R_d.T @ R - R.T @ R_d)
        e_W = omega - R.T @ R_d @ omega_d
        return -self.k_R * e_R - self.k_W * e_W + np.cross(omega, self.inertia @ omega)

    def joint_torques(self, q, v, ref: Reference) -> np.ndarray | None:
        """Torques of the non-rotor joints holding them at the reference (module docstring)."""
        if not self._joints:
            return None
        model = self.vehicle.model
        theta = np.array([q[j.idx_q] if j.nq == 1 else np.arctan2(q[j.idx_q + 1], q[j.idx_q])
                          for j in self._joints])
        target = np.zeros(len(self._joints)) if ref.joint_positions is None else ref.joint_positions
        w = self.gains.joint_frequency
        pd = self._M_jj * (w * w * (target - theta) - 2 * w * v[self._joint_v])
        hold = pin.rnea(model, self._data, q, v, np.zeros(model.nv))  # gravity, Coriolis at zero acceleration
        return pd + hold[self._joint_v]

    def __call__(self, t: float, q, v) -> Command:
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        ref = self.reference(t)
        if self._t_last is not None and t > self._t_last:  # integral of e_x (rectangle rule), clamped
            lim = self.gains.integral_limit
            self._integral = np.clip(self._integral + (t - self._t_last) * (q[0:3] - ref.position), -lim, lim)
        self._t_last = float(t)
        R = quaternion_to_rotation(q[3:7])
        omega = v[3:6]
        v_s = R @ v[0:3]
        F, f, R_d = self.desired(ref, R, q[0:3], v_s)
        M = self.moment(R, R_d, omega, ref.angular_velocity_b)
        if self._A4_pinv is None:
            A4_pinv = np.linalg.pinv(authority(self.vehicle, q)[1])
        else:
            A4_pinv = self._A4_pinv
        f_b = np.array([0.0, 0.0, f])
        parts = (np.concatenate([np.cross(self.com, f_b), [f]]),  # thrust (and its moment about {b})
                 np.array([M[0], M[1], 0.0, 0.0]),                  # roll and pitch
                 np.array([0.0, 0.0, M[2], 0.0]))                   # yaw
        u, scales, clipped = saturate(A4_pinv, parts, self.u_lo, self.u_hi)
        return Command(np.sqrt(u), self.joint_torques(q, v, ref), bool(min(scales) < 1.0 or clipped), f, M)


__all__ = ["SE3Controller", "SE3Gains", "Command", "AllocationError", "authority", "saturate",
           "AUTHORITY_ROWS", "SPEED_HEADROOM"]
