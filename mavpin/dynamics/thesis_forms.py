"""The thesis's printed example forms (§3.3), on numpy and CasADi.

* standard quadrotor: the explicit 6x4 matrices and eq. 3.3.29, the massless form 3.3.30 and
  the motor voltages 3.3.31;
* quadrotor with tilting rotors: eqs. 3.3.33, 3.3.34, 3.3.35 (body → tilt assembly α → rotor i);
* quadrotor with fixed wings: eq. 3.3.37 and its simplified form (aerodynamic wrenches given).

These are the thesis's *printed* forms, each exact only under a physical condition that
``docs/errata.md`` states and ``tests/test_errata.py`` proves; the general exact tree dynamics
is :mod:`mavpin.dynamics.recursive`. Thesis ordering throughout: twists ``(ω, v)``, wrenches
``(τ, f)``, spatial inertias angular block first; ``R_sb`` is the body attitude, ``{b}`` the
body frame; units SI (rad, rad/s, rad/s², N·m, N).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavpin import lie
from mavpin.backend import lift, ops
from mavpin.description.types import Motor, frozen_array
from mavpin.dynamics.closed_form import (MASSLESS_ROTORS, BodyParams, RotorParams, WinglessParams,
                                         body_acceleration, gravity_wrench, rotor_in_body)
from mavpin.motor import motor_voltage

def quad_positions(d):
    """Rotor positions ``p_bi`` [m] of the standard quadrotor, i = 1..4 (thesis §3.3.1, Fig. 3.6)."""
    return ((-d, 0.0, 0.0), (0.0, -d, 0.0), (d, 0.0, 0.0), (0.0, d, 0.0))


# -- standard quadrotor (§3.3.1) ---------------------------------------------------------------

def standard_quadrotor(d, k_l, k_d, body_mass, body_inertia, rotor_mass=0.0, rotor_inertia=(0.0, 0.0, 0.0),
                       gravity_world=(0.0, 0.0, -9.81), resistance=None, torque_constant=None) -> WinglessParams:
    """The standard quadrotor of thesis §3.3.1 as :class:`WinglessParams`.

    Body frame at the body COM, ``body_inertia`` = (I_x, I_y, I_z) [kg·m²]; rotor ``i`` at
    :func:`quad_positions`, frames aligned with ``{b}`` at the rotor COM, ``S_i = (0,0,(−1)^i,0,0,0)``
    (eq. 3.3.28), ``ε_i = (−1)^i``, ``K_l = diag(0,0,k_l)``, ``K_d = diag(0,0,k_d)``; rotor inertia
    ``diag(I_rx, I_ry, I_rz)``, mass ``rotor_mass`` (0: massless rotors).
    """
    G_b = lie.spatial_inertia(body_mass, np.zeros(3), np.diag(body_inertia))
    G_r = lie.spatial_inertia(rotor_mass, np.zeros(3), np.diag(rotor_inertia)) if rotor_mass > 0 else np.zeros((6, 6))
    rotors = []
    for i, p in enumerate(quad_positions(d), start=1):
        s = (-1) ** i
        r = np.array([0.0, 0.0, s])
        C = np.concatenate([-np.array([0, 0, k_d]) * r, s * np.array([0, 0, k_l]) * r])  # eq. 3.1.5
        rotors.append(RotorParams(f"rotor{i}", lie.se3(np.eye(3), p), np.concatenate([r, np.zeros(3)]), G_r, C,
                                  resistance, torque_constant))
    return WinglessParams.make(G_b, rotors, gravity_world)


def quadrotor_matrices(d, k_l, k_d, I_rz):
    """The printed 6x4 matrices of §3.3.1: ``(K, X)`` with ``Σ C_i^b θ̇_i² = K θ̇²`` and
    ``Σ −G_i^b S_i^b θ̈_i = X θ̈`` (thesis, after eq. 3.3.29; ``K`` is also the matrix of the dynamics constraint of §4.1)."""
    K = np.array([[0, -d * k_l, 0, d * k_l],
                  [d * k_l, 0, -d * k_l, 0],
                  [k_d, -k_d, k_d, -k_d],
                  [0, 0, 0, 0], [0, 0, 0, 0],
                  [k_l, k_l, k_l, k_l]], dtype=float)
    X = np.zeros((6, 4))
    X[2] = [I_rz, -I_rz, I_rz, -I_rz]
    return K, X


def quadrotor_gyro_matrix(V_b, I_rz):
    """Printed 6x4 matrix of the gyroscopic term ``Σ [ad_{V_b}]ᵀ G_i^b S_i^b θ̇_i`` (after eq. 3.3.29):
    rows ``(ω_y I_rz, −ω_y I_rz, …)``, ``(−ω_x I_rz, ω_x I_rz, …)``, zeros."""
    o = ops(V_b)
    wx, wy = V_b[0] * I_rz, V_b[1] * I_rz
    z = 0 * V_b[0]
    return o.mat([[wy, -wy, wy, -wy], [-wx, wx, -wx, wx]] + [[z, z, z, z]] * 4)


def quadrotor_3329(params: WinglessParams, R_sb, V_b, theta_dot, theta_ddot, d, k_l, k_d, I_rz,
                   printed_gyro=False):
    """Eq. 3.3.29 with the explicit matrices: ``G_grav + X θ̈ + K θ̇² + Γ(ω) θ̇ = G_T V̇_b − [ad_{V_b}]ᵀ G_T V_b``.

    ``G_T`` is taken from ``params`` at rotor angles 0 (constant for axisymmetric rotors). With
    ``printed_gyro=True`` the gyroscopic term is the printed ``Σ [ad_{V_b}] G_i^b S_i^b θ̇_i`` (no
    transpose) instead of the printed matrix ``Γ`` — see docs/errata.md. Returns ``V̇_b``.
    """
    o = ops(R_sb, V_b, theta_dot, theta_ddot)
    K, X = quadrotor_matrices(d, k_l, k_d, I_rz)
    G_T = lift(o, params.G_b)
    for rot in params.rotors:
        G_T = G_T + rotor_in_body(o, rot, 0.0)[2]
    sq = o.vec(*[theta_dot[i] ** 2 for i in range(4)])
    rhs = gravity_wrench(G_T, R_sb, params.gravity_world) + lie.ad(V_b).T @ (G_T @ V_b)
    rhs = rhs + lift(o, K) @ sq + lift(o, X) @ o.vec(*[theta_ddot[i] for i in range(4)])
    thd = o.vec(*[theta_dot[i] for i in range(4)])
    if printed_gyro:
        h = o.vec(0.0, 0.0, I_rz, 0.0, 0.0, 0.0)
        for i in range(4):
            rhs = rhs + lie.ad(V_b) @ (h * (-1) ** (i + 1)) * theta_dot[i]
    else:
        rhs = rhs + quadrotor_gyro_matrix(V_b, I_rz) @ thd
    return o.to_vector(o.solve(G_T, rhs))


def quadrotor_3330(params: WinglessParams, R_sb, V_b, theta_dot, d, k_l, k_d):
    """Eq. 3.3.30 (all rotor masses ignored): ``G_grav,b + K θ̇² = G_b V̇_b − [ad_{V_b}]ᵀ G_b V_b``."""
    o = ops(R_sb, V_b, theta_dot)
    K, _ = quadrotor_matrices(d, k_l, k_d, 0.0)
    G_b = lift(o, params.G_b)
    rhs = gravity_wrench(G_b, R_sb, params.gravity_world) + lie.ad(V_b).T @ (G_b @ V_b)
    rhs = rhs + lift(o, K) @ o.vec(*[theta_dot[i] ** 2 for i in range(4)])
    return o.to_vector(o.solve(G_b, rhs))


def quadrotor_motor_voltages_3331(resistance, torque_constant, k_d, I_rz, V_b_dot, theta_dot, theta_ddot=None):
    """Eq. 3.3.31, ``u_i = (r/k){k_d θ̇_i² + I_rz (−1)^i ω̇_z − S_iᵀ G_i} + k θ̇_i`` (``S_iᵀG_i = 0``:
    rotor frames at the rotor COM). Printed when ``theta_ddot`` is None; otherwise with the missing
    spin-up term ``I_rz θ̈_i`` added (the exact value for axisymmetric rotors, docs/errata.md)."""
    o = ops(V_b_dot, theta_dot, theta_ddot)
    m = Motor(resistance, torque_constant)
    out = []
    for i in range(4):
        tau = k_d * theta_dot[i] ** 2 + I_rz * (-1) ** (i + 1) * V_b_dot[2]
        if theta_ddot is not None:
            tau = tau + I_rz * theta_ddot[i]
        out.append(motor_voltage(m, tau, theta_dot[i]))
    return o.vec(*out)


# -- quadrotor with tilting rotors (§3.3.2) ----------------------------------------------------

@dataclass(frozen=True, slots=True)
class TiltAssembly:
    """Tilt assembly α carrying rotor i: ``T_bα = M_α e^{[S_α] φ_α}``, ``T_αi = rotor.M e^{[S_i] θ_i}``.

    M_alpha : 4x4 ``T_bα(0)``; S_alpha : (6,) tilt screw in ``{wα}``; G_alpha : 6x6 inertia in
    ``{wα}``; rotor : :class:`RotorParams` whose ``M`` is relative to ``{wα}``.
    """

    M_alpha: np.ndarray
    S_alpha: np.ndarray
    G_alpha: np.ndarray
    rotor: RotorParams
    tilt_idx_q: int | None = None  # the tilt joint in a Pinocchio q / v (from_vehicle only)
    tilt_idx_v: int | None = None


@dataclass(frozen=True, slots=True)
class TiltRotorParams(BodyParams):
    """The tilt-rotor quadrotor: the body (:class:`~mavpin.dynamics.closed_form.BodyParams`) and
    its tilt assemblies."""

    assemblies: tuple[TiltAssembly, ...] = ()

    @staticmethod
    def make(G_b, assemblies, gravity_world=(0.0, 0.0, -9.81), joint_nq=None) -> "TiltRotorParams":
        """Frozen copy: ``G_b`` (6×6, thesis order, in ``{b}``), each assembly's ``M_α`` (4×4),
        ``S_α`` (6,), ``G_α`` (6×6), and ``g_s`` (3,) [m/s²] in ``{s}``; ``joint_nq``: per-joint
        ``nq`` of the Pinocchio ``q`` the ``idx_q`` refer to."""
        a = tuple(TiltAssembly(frozen_array(x.M_alpha, (4, 4)), frozen_array(x.S_alpha, (6,)),
                               frozen_array(x.G_alpha, (6, 6)), x.rotor, x.tilt_idx_q, x.tilt_idx_v)
                  for x in assemblies)
        return TiltRotorParams(assemblies=a, **BodyParams.frozen_body(G_b, gravity_world, joint_nq))

    @staticmethod
    def from_vehicle(vehicle) -> "TiltRotorParams":
        """Parameters of a loaded vehicle whose every rotor body sits on a 1-dof tilt joint of the body
        (e.g. the bundled ``tiltrotor``, ``rotors="bodies"``). The tilt screw ``S_α`` is the joint's
        motion subspace in its own frame ``{wα}``; ``φ_α`` is the joint angle (read from the
        Pinocchio model by :mod:`mavpin.description.parameters`)."""
        from mavpin.description import parameters

        return parameters.tiltrotor_from_vehicle(vehicle)

    def state_from_pin(self, q, v):
        """``(R_sb, V_b, φ, φ̇, θ, θ̇)`` from Pinocchio ``q, v`` of the vehicle this was built from."""
        from mavpin.description import parameters

        return parameters.tiltrotor_state_from_pin(self, q, v)


TILT_FORMS = ("3.3.33", "3.3.34", "3.3.35")


def tiltrotor_acceleration(params: TiltRotorParams, R_sb, V_b, phi, phi_dot, phi_ddot, theta, theta_dot,
                           theta_ddot, A=None, D_b=None, form="3.3.33"):
    """Body acceleration ``V̇_b`` of the tilt-rotor quadrotor by the printed eq. 3.3.33, 3.3.34 or 3.3.35.

    (3.3.33) ``G_grav + D_b + Σ_α [A_α^b + C_i^b θ̇_i² − (G_α^b+G_i^b) S_α^b φ̈_α + [ad_{V_b}]ᵀ(G_α^b+G_i^b) S_α^b φ̇_α
    − G_i^b S_i^b θ̈_i + [ad_{V_b}]ᵀ G_i^b S_i^b θ̇_i + [ad_{S_α^b}]ᵀ G_i^b S_i^b θ̇_i φ̇_α] = G_T V̇_b − [ad_{V_b}]ᵀ G_T V_b``;
    (3.3.34) drops the ``φ̇, φ̈`` terms; (3.3.35) also the rotor and assembly inertias (``G_T → G_b``).
    phi*, theta* : (4,) tilt and rotor angles/rates/accelerations; A : optional list of
    aerodynamic wrenches ``A_α`` in ``{wα}``; D_b : drag wrench in ``{b}``.
    """
    if form not in TILT_FORMS:
        raise ValueError(f"form={form!r}: the printed tilt-rotor forms are {TILT_FORMS}")
    o = ops(R_sb, V_b, phi, phi_dot, phi_ddot, theta, theta_dot, theta_ddot)
    adV = lie.ad(V_b)
    G_T = lift(o, params.G_b)
    lhs = o.zeros(6)
    for k, asm in enumerate(params.assemblies):
        T_ba = lift(o, asm.M_alpha) @ lie.exp6(lift(o, asm.S_alpha) * phi[k])
        T_bi = T_ba @ lift(o, asm.rotor.M) @ lie.exp6(lift(o, asm.rotor.S) * theta[k])
        Ad_ab, Ad_ib = lie.adjoint(lie.inverse(T_ba)), lie.adjoint(lie.inverse(T_bi))
        S_a = lie.adjoint(T_ba) @ lift(o, asm.S_alpha)
        S_i = lie.adjoint(T_bi) @ lift(o, asm.rotor.S)
        G_a = Ad_ab.T @ lift(o, asm.G_alpha) @ Ad_ab
        G_i = Ad_ib.T @ lift(o, asm.rotor.G) @ Ad_ib
        lhs = lhs + (Ad_ib.T @ lift(o, asm.rotor.C)) * theta_dot[k] ** 2
        if A is not None:
            lhs = lhs + Ad_ab.T @ A[k]
        if form == "3.3.35":
            continue
        G_T = G_T + G_a + G_i
        lhs = lhs - (G_i @ S_i) * theta_ddot[k] + adV.T @ (G_i @ S_i) * theta_dot[k]
        if form == "3.3.33":
            G_ai = G_a + G_i
            lhs = (lhs - (G_ai @ S_a) * phi_ddot[k] + adV.T @ (G_ai @ S_a) * phi_dot[k]
                   + lie.ad(S_a).T @ (G_i @ S_i) * (theta_dot[k] * phi_dot[k]))
    rhs = gravity_wrench(G_T, R_sb, params.gravity_world) + lhs + adV.T @ (G_T @ V_b)
    if D_b is not None:
        rhs = rhs + D_b
    return o.to_vector(o.solve(G_T, rhs))


# -- quadrotor with fixed wings (§3.3.3) -------------------------------------------------------

def fixed_wing_acceleration(params: WinglessParams, wings, A, R_sb, V_b, theta, theta_dot, theta_ddot,
                            D_b=None, simplified=False):
    """Eq. 3.3.37: ``G_grav + D_b + Σ_α [Ad_{T_αb}]ᵀ A_α + Σ_i (X_i θ̈_i + Y_i θ̇_i² + Z_i θ̇_i) = G_T V̇_b − [ad]ᵀ G_T V_b``
    with ``G_T = G_b + Σ G_i^b + Σ G_α^b``.

    params : body (without wings) and rotors, rotor ``M_i`` in ``{b}``; wings : sequence of
    ``(T_bα, G_α)`` (pose in ``{b}``, 6x6 inertia in ``{wα}``); A : aerodynamic wrenches ``A_α``
    in ``{wα}``. ``simplified=True``: the printed simplified form (rotor masses and ``D_b`` ignored,
    ``G_b + Σ G_α^b`` on the right).
    """
    o = ops(R_sb, V_b, theta, theta_dot, theta_ddot, A)
    G_bw = np.asarray(params.G_b, float).copy()
    for T_ba, G_a in wings:
        G_bw = G_bw + lie.transform_inertia(np.asarray(G_a, float), lie.inverse(np.asarray(T_ba, float)))
    extra = o.zeros(6) if (D_b is None or simplified) else D_b
    for (T_ba, _), A_a in zip(wings, A):
        extra = extra + lift(o, lie.adjoint(lie.inverse(np.asarray(T_ba, float))).T) @ A_a
    p = WinglessParams.make(G_bw, params.rotors, params.gravity_world)
    return body_acceleration(p, R_sb, V_b, theta, theta_dot, theta_ddot, D_b=extra,
                             assume=(MASSLESS_ROTORS,) if simplified else ())


__all__ = [
    "quad_positions", "standard_quadrotor", "quadrotor_matrices", "quadrotor_gyro_matrix", "quadrotor_3329",
    "quadrotor_3330", "quadrotor_motor_voltages_3331", "TiltAssembly", "TiltRotorParams", "TILT_FORMS",
    "tiltrotor_acceleration", "fixed_wing_acceleration",
]
