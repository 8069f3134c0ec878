"""Closed-form dynamics of the generic wingless MAV (thesis §3.1), on numpy and CasADi.

The vehicle is one rigid body ``{b}`` carrying ``n`` rotors, each on a one-degree-of-freedom
screw joint directly on the body: ``T_bi = M_i e^{[S_i] θ_i}`` (thesis eq. 3.1.1). Everything
is in the thesis ordering of ``docs/conventions.md``: twists ``V = (ω, v)`` [rad/s, m/s],
wrenches ``F = (τ, f)`` [N·m, N], spatial inertias ``G`` with the angular block first.

The equations are written once against :mod:`mavpin.backend` and :mod:`mavpin.lie`: the
vehicle parameters are numbers (numpy), the state may be numpy or CasADi (SX/MX/DM); the
result has the type of the state.

* :func:`wingless_terms` — ``X_i, Y_i, Z_i, G_T`` and the ``{b}``-frame rotor quantities
  ``S_i^b, C_i^b, G_i^b`` (thesis eqs. 3.1.13–3.1.20);
* :func:`body_acceleration` — the hybrid dynamics (thesis eq. 3.1.12): rotor angles, speeds and
  accelerations given, body acceleration ``V̇_b`` returned; with Table 3.1 simplifications
  selectable down to eq. 3.1.21 (see :data:`ASSUMPTIONS`);
* :func:`wingless_rotor_torques` — motor torques ``τ_i = S_iᵀ B_i`` (thesis eqs. 3.1.4, 3.1.6);
* :func:`wingless_motor_voltages` — DC motor voltages (thesis eq. 3.1.22);
* :func:`wingless_forward_dynamics` — the state-space form of §3.1.5: ``(V̇_b, θ̈)`` from torques or voltages.

Which simplification is exact under which physical condition is established in
``docs/errata.md`` (tests in ``tests/test_errata.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavpin import lie
from mavpin import motor
from mavpin.backend import lift, ops
from mavpin.description.types import frozen_array

IGNORE_DRAG = "ignore_drag"
PARALLEL_AXES = "parallel_axes"
SYMMETRY_XY = "symmetry_xy"
MASSLESS_ROTORS = "massless_rotors"
ASSUMPTIONS = (IGNORE_DRAG, PARALLEL_AXES, SYMMETRY_XY, MASSLESS_ROTORS)
"""Table 3.1 of the thesis, as names accepted by ``assume=``:

* ``"ignore_drag"``: ``D_b = 0``;
* ``"parallel_axes"``: ``Y_i = C_i^b`` (exact iff ``[ad_{S_i}]ᵀ G_i S_i = 0``: rotor centre of
  mass on its axis and the axis a principal axis of its inertia — not "parallel axes");
* ``"symmetry_xy"``: ``Z_i = [ad_{V_b}]ᵀ G_i^b S_i^b`` (exact iff the rotor's spatial inertia is
  invariant under rotation about its own axis — not a property of the body's ``I_xx, I_yy``);
* ``"massless_rotors"``: ``X_i = 0, Y_i = C_i^b, Z_i = 0, G_T = G_b`` (gravity of the body only).
"""
TABLE_3_1 = ASSUMPTIONS


@dataclass(frozen=True, slots=True)
class RotorParams:
    """One rotor of the wingless MAV (thesis §3.1), all in thesis ordering.

    M : 4x4 pose ``M_i = T_bi(θ_i = 0)`` of the rotor frame ``{ri}`` in ``{b}``.
    S : (6,) screw ``S_i = (r_i, −r_i × q_i)`` of the rotor axis in ``{ri}`` (``|r_i| = 1``,
        ``q_i`` a point of the axis in ``{ri}``).
    G : 6x6 spatial inertia of the rotor in ``{ri}`` [kg·m², kg·m, kg] (zero: massless rotor).
    C : (6,) thrust coefficient ``C_i = (−K_d r_i, ε_i K_l r_i)`` in ``{ri}`` (thesis eq. 3.1.5),
        so that the thrust wrench is ``C_i θ̇_i²`` [N·m, N].
    resistance, torque_constant : DC motor ``R`` [Ω], ``k`` [V·s/rad] (``None``: no motor).
    idx_q, nq, idx_v, direction : where the rotor angle lives in a Pinocchio ``q``/``v`` of the
        vehicle it was built from (``None`` for a massless/input rotor), and the sign
        ``θ_i = direction · joint angle``.
    """

    name: str
    M: np.ndarray
    S: np.ndarray
    G: np.ndarray
    C: np.ndarray
    resistance: float | None = None
    torque_constant: float | None = None
    idx_q: int | None = None
    nq: int | None = None
    idx_v: int | None = None
    direction: int = 1


@dataclass(frozen=True, slots=True)
class BodyParams:
    """The body of a closed-form parameter set: spatial inertia ``G_b`` (6×6, thesis order, in
    ``{b}``) [kg·m², kg·m, kg], gravity ``g_s`` (3,) in ``{s}`` [m/s²], and ``joint_nq``, the
    ``nq`` of every joint of the Pinocchio ``q`` that ``idx_q`` fields refer to (``from_vehicle``;
    else ``None``)."""

    G_b: np.ndarray
    gravity_world: np.ndarray
    joint_nq: tuple[int, ...] | None = None

    @staticmethod
    def frozen_body(G_b, gravity_world, joint_nq=None) -> dict:
        """The body fields as keyword arguments: read-only copies of checked shape."""
        return {"G_b": frozen_array(G_b, (6, 6)), "gravity_world": frozen_array(gravity_world, (3,)),
                "joint_nq": None if joint_nq is None else tuple(int(n) for n in joint_nq)}


@dataclass(frozen=True, slots=True)
class WinglessParams(BodyParams):
    """The generic wingless MAV: the body (:class:`BodyParams`) and its rotors."""

    rotors: tuple[RotorParams, ...] = ()

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    @staticmethod
    def make(G_b, rotors, gravity_world=(0.0, 0.0, -9.81), joint_nq=None) -> "WinglessParams":
        """Build from array-likes (copied, read-only) after checking shapes and the screws.
        ``joint_nq``: per-joint ``nq`` of the Pinocchio ``q`` the rotors' ``idx_q`` refer to."""
        out = []
        for k, r in enumerate(rotors):
            S = frozen_array(r.S, (6,))
            if abs(np.linalg.norm(S[:3]) - 1.0) > 1e-9 or abs(S[:3] @ S[3:]) > 1e-9:
                raise ValueError(f"rotor {k} ({r.name!r}): screw S={S.tolist()} is not a pure rotation "
                                 "(need |r| = 1 and r·(−r×q) = 0)")
            out.append(RotorParams(r.name, frozen_array(r.M, (4, 4)), S, frozen_array(r.G, (6, 6)),
                                   frozen_array(r.C, (6,)), r.resistance, r.torque_constant,
                                   r.idx_q, r.nq, r.idx_v, r.direction))
        return WinglessParams(rotors=tuple(out), **BodyParams.frozen_body(G_b, gravity_world, joint_nq))

    @staticmethod
    def from_vehicle(vehicle) -> "WinglessParams":
        """Parameters of a loaded :class:`mavpin.Vehicle` whose rotors all sit on the root body.

        Rotor joints (``rotors="bodies"``) become rotor bodies with their Pinocchio inertia;
        massless, lumped or ignored rotors get ``G_i = 0`` (their speed is an input). Fixed links
        are already merged into the body by Pinocchio. Raises ``ValueError`` for a rotor on a
        moving joint other than the root (tilt rotors: use :mod:`mavpin.dynamics.thesis_forms`),
        and for a moving joint that is no rotor's (a payload arm, a tilt or wing hinge): the
        wingless form has no term for its mass or motion, so it would silently drop them; such
        vehicles need the recursive closed form :class:`mavpin.dynamics.recursive.TreeDynamics`.
        (Read from the Pinocchio model by :mod:`mavpin.description.parameters`.)
        """
        from mavpin.description import parameters

        return parameters.wingless_from_vehicle(vehicle)

    def state_from_pin(self, q, v, omega_inputs=None):
        """Thesis state from Pinocchio ``q, v`` of the vehicle this was built from.

        Returns ``(R_sb (3x3), V_b (6,) = (ω, v) in {b}, θ (n,), θ̇ (n,))``; input rotors take
        their speed from ``omega_inputs`` (in rotor order among input rotors) and angle 0.
        """
        from mavpin.description import parameters

        return parameters.wingless_state_from_pin(self, q, v, omega_inputs)


@dataclass(frozen=True, slots=True)
class WinglessTerms:
    """Coefficients of eq. 3.1.12 at one state, in ``{b}``, thesis order; one list entry per rotor.

    X, Y, Z : 6-vectors of eqs. 3.1.13–3.1.15 (after the chosen simplifications); G_T : 6x6 of
    eq. 3.1.16; S_b, C_b : 6-vectors of eqs. 3.1.17–3.1.18; G_bi : 6x6 inertias of eq. 3.1.19.
    """

    X: list
    Y: list
    Z: list
    G_T: object
    S_b: list
    C_b: list
    G_bi: list


def _check_assume(assume) -> frozenset:
    a = frozenset(assume)
    bad = a - set(ASSUMPTIONS)
    if bad:
        raise ValueError(f"unknown assumption(s) {sorted(bad)}; the Table 3.1 names are {list(ASSUMPTIONS)}")
    return a


def rotor_pose(o, rotor: RotorParams, theta_i):
    """``T_bi = M_i e^{[S_i] θ_i}`` (thesis eq. 3.1.1), 4x4."""
    return lift(o, rotor.M) @ lie.exp6(lift(o, rotor.S) * theta_i)


def rotor_in_body(o, rotor: RotorParams, theta_i):
    """``(S_i^b, C_i^b, G_i^b, T_bi)`` of thesis eqs. 3.1.17–3.1.19 at rotor angle ``θ_i``."""
    T_bi = rotor_pose(o, rotor, theta_i)
    Ad_ib = lie.adjoint(lie.inverse(T_bi))
    S_b = lie.adjoint(T_bi) @ lift(o, rotor.S)
    C_b = Ad_ib.T @ lift(o, rotor.C)
    G_bi = Ad_ib.T @ lift(o, rotor.G) @ Ad_ib
    return S_b, C_b, G_bi, T_bi


def gravity_wrench(G, R_sb, gravity_world):
    """Gravity wrench in ``{b}`` of a body of spatial inertia ``G`` (in ``{b}``): ``G (0, R_sbᵀ g_s)``.

    Exact for any centre of mass: ``G (0, a) = (m c × a, m a)``. With ``G = G_T`` this is the
    ``G_b`` on the left of thesis eq. 3.1.12 — the gravity of the whole vehicle.
    """
    o = ops(G, R_sb)
    return G @ o.vec(o.zeros(3), R_sb.T @ lift(o, gravity_world))


def wingless_terms(params: WinglessParams, theta, V_b, assume=()) -> WinglessTerms:
    """``X_i, Y_i, Z_i`` and ``G_T`` of thesis eqs. 3.1.13–3.1.20 (with Table 3.1 simplifications).

    theta : (n,) rotor angles [rad]; V_b : (6,) body twist ``(ω, v)`` in ``{b}``.
    """
    a = _check_assume(assume)
    o = ops(theta, V_b)
    adV = lie.ad(V_b)
    X, Y, Z, Sb, Cb, Gb = [], [], [], [], [], []
    G_T = lift(o, params.G_b)
    for i, rot in enumerate(params.rotors):
        S_b, C_b, G_bi, _ = rotor_in_body(o, rot, theta[i])
        Sb.append(S_b), Cb.append(C_b), Gb.append(G_bi)
        if MASSLESS_ROTORS in a:
            X.append(o.zeros(6)), Y.append(C_b), Z.append(o.zeros(6))
            continue
        G_T = G_T + G_bi
        adS = lie.ad(S_b)
        X.append(-(G_bi @ S_b))                                                   # (3.1.13)
        Y.append(C_b if PARALLEL_AXES in a else C_b + adS.T @ (G_bi @ S_b))       # (3.1.14)
        gyro = adV.T @ (G_bi @ S_b)
        Z.append(gyro if SYMMETRY_XY in a else                                    # (3.1.15)
                 adS.T @ (G_bi @ V_b) + gyro - G_bi @ (adV @ S_b))
    return WinglessTerms(X, Y, Z, G_T, Sb, Cb, Gb)


def body_acceleration(params: WinglessParams, R_sb, V_b, theta, theta_dot, theta_ddot,
                      D_b=None, assume=()):
    """Hybrid dynamics of the generic wingless MAV (thesis eq. 3.1.12; eq. 3.1.21 with all of Table 3.1).

    ``G_grav + D_b + Σ (X_i θ̈_i + Y_i θ̇_i² + Z_i θ̇_i) = G_T V̇_b − [ad_{V_b}]ᵀ G_T V_b``, solved for
    ``V̇_b``. ``G_grav = G_T (0, R_sbᵀ g_s)`` is the gravity of the whole vehicle in ``{b}``.

    R_sb : 3x3 attitude of ``{b}`` in ``{s}``; V_b : (6,) ``(ω, v)`` in ``{b}``;
    theta, theta_dot, theta_ddot : (n,) rotor angles [rad], speeds [rad/s], accelerations [rad/s²];
    D_b : (6,) drag (or any extra) wrench on the vehicle in ``{b}`` ``(τ, f)``, default 0: the body
        drag plus the rotors' drag wrenches ``Σ [Ad_{T_ib}]ᵀ D_i`` (docs/errata.md E13);
    assume : names from :data:`ASSUMPTIONS`.
    Returns ``V̇_b`` (6,) in ``{b}``: ``(ω̇, v̇)`` (time derivatives of the body-twist components).
    """
    a = _check_assume(assume)
    o = ops(R_sb, V_b, theta, theta_dot, theta_ddot, D_b)
    t = wingless_terms(params, theta, V_b, a)
    rhs = gravity_wrench(t.G_T, R_sb, params.gravity_world) + lie.ad(V_b).T @ (t.G_T @ V_b)
    if D_b is not None and IGNORE_DRAG not in a:
        rhs = rhs + D_b
    for i in range(params.n_rotors):
        rhs = rhs + t.X[i] * theta_ddot[i] + t.Y[i] * theta_dot[i] ** 2 + t.Z[i] * theta_dot[i]
    return o.to_vector(o.solve(t.G_T, rhs))


def wingless_rotor_torques(params: WinglessParams, R_sb, V_b, V_b_dot, theta, theta_dot, theta_ddot, D=None):
    """Motor torques ``τ_i = S_iᵀ B_i`` (thesis eq. 3.1.6) with ``B_i`` from eq. 3.1.4.

    ``B_i = G_i V̇_i − [ad_{V_i}]ᵀ G_i V_i − E_i`` in ``{ri}``, ``E_i = G_i (0, R_siᵀ g_s) + C_i θ̇_i² + D_i``,
    ``V_i = [Ad_{T_ib}] V_b + S_i θ̇_i`` (3.1.10), ``V̇_i = [ad_{V_i}] S_i θ̇_i + [Ad_{T_ib}] V̇_b + S_i θ̈_i``
    (3.1.11). D : optional list of per-rotor drag wrenches ``D_i`` in ``{ri}``. Returns (n,) [N·m];
    a massless rotor gets ``−S_iᵀ C_i θ̇_i²`` (its drag torque).
    """
    o = ops(R_sb, V_b, V_b_dot, theta, theta_dot, theta_ddot)
    out = []
    for i, rot in enumerate(params.rotors):
        T_bi = rotor_pose(o, rot, theta[i])
        Ad_ib = lie.adjoint(lie.inverse(T_bi))
        S, G = lift(o, rot.S), lift(o, rot.G)
        V_i = Ad_ib @ V_b + S * theta_dot[i]
        Vd_i = lie.ad(V_i) @ S * theta_dot[i] + Ad_ib @ V_b_dot + S * theta_ddot[i]
        R_si = R_sb @ T_bi[0:3, 0:3]
        E_i = gravity_wrench(G, R_si, params.gravity_world) + lift(o, rot.C) * theta_dot[i] ** 2
        if D is not None:
            E_i = E_i + D[i]
        B_i = G @ Vd_i - lie.ad(V_i).T @ (G @ V_i) - E_i
        out.append(o.dot(S, B_i))
    return o.vec(*out)


def wingless_motor_voltages(params: WinglessParams, tau, theta_dot):
    """DC motor voltages ``u_i = (R_i/k_i) τ_i + k_i θ̇_i`` [V] (thesis eq. 3.1.22, inductance neglected;
    :func:`mavpin.motor.motor_voltage`).

    tau : (n,) motor torques of :func:`wingless_rotor_torques` [N·m]; theta_dot : (n,) [rad/s].
    """
    o = ops(tau, theta_dot)
    out = []
    for i, rot in enumerate(params.rotors):
        if rot.resistance is None or rot.torque_constant is None:
            raise ValueError(f"rotor {i} ({rot.name!r}) has no motor (resistance, torque_constant)")
        out.append(motor.motor_voltage(rot, tau[i], theta_dot[i]))
    return o.vec(*out)


def wingless_forward_dynamics(params: WinglessParams, R_sb, V_b, theta, theta_dot, tau=None, u=None, D_b=None):
    """The state-space form of thesis §3.1.5: ``(V̇_b, θ̈)`` from motor torques or voltages.

    Eq. 3.1.12 and the rotor equations ``τ_i = S_iᵀ B_i`` (3.1.4, 3.1.6) are linear in ``(V̇_b, θ̈)``:
    ``[[G_T, −X], [−Xᵀ, diag(S_iᵀ G_i S_i)]] (V̇_b, θ̈) = (rhs of 3.1.12, τ − τ(V̇_b = 0, θ̈ = 0))``
    (``X`` = the 6×n columns ``X_i`` of eq. 3.1.13; the matrix is the mass matrix). Give either
    ``tau`` (n,) [N·m] or ``u`` (n,) [V], converted by eq. 3.1.22: ``τ_i = (k_i/R_i)(u_i − k_i θ̇_i)``.
    Every rotor needs an axial inertia ``S_iᵀ G_i S_i > 0`` (massless rotors have no ``θ̈``).
    Returns ``(V̇_b (6,), θ̈ (n,))`` — ``f2`` and ``f1`` of §3.1.5.
    """
    o = ops(R_sb, V_b, theta, theta_dot, tau, u, D_b)
    n = params.n_rotors
    if (tau is None) == (u is None):
        raise ValueError("wingless_forward_dynamics: give exactly one of tau (motor torques) or u (motor voltages)")
    if u is not None:
        for i, rot in enumerate(params.rotors):
            if rot.resistance is None or rot.torque_constant is None:
                raise ValueError(f"rotor {i} ({rot.name!r}) has no motor (resistance, torque_constant) for u")
        tau = o.vec(*[motor.motor_torque(rot, u[i], theta_dot[i]) for i, rot in enumerate(params.rotors)])
    m_ax = [float(r.S @ r.G @ r.S) for r in params.rotors]
    if any(m <= 0 for m in m_ax):
        bad = [r.name for r, m in zip(params.rotors, m_ax) if m <= 0]
        raise ValueError(f"wingless_forward_dynamics: rotors {bad} have no axial inertia S_iᵀ G_i S_i > 0")
    t = wingless_terms(params, theta, V_b)
    rhs = gravity_wrench(t.G_T, R_sb, params.gravity_world) + lie.ad(V_b).T @ (t.G_T @ V_b)
    if D_b is not None:
        rhs = rhs + D_b
    for i in range(n):
        rhs = rhs + t.Y[i] * theta_dot[i] ** 2 + t.Z[i] * theta_dot[i]
    bias = wingless_rotor_torques(params, R_sb, V_b, o.zeros(6), theta, theta_dot, o.zeros(n))
    X = o.hcat(t.X)
    A = o.block([[t.G_T, -X], [-X.T, o.diag(o.vec(*m_ax))]])
    x = o.to_vector(o.solve(A, o.vcat([o.to_vector(rhs), o.to_vector(tau - bias)])))
    return x[0:6], x[6:6 + n]


def wingless_hybrid_dynamics(params: WinglessParams, R_sb, V_b, theta, theta_dot, theta_ddot, D_b=None, assume=()):
    """``(V̇_b, τ)``: :func:`body_acceleration` then :func:`wingless_rotor_torques` at that acceleration."""
    Vd = body_acceleration(params, R_sb, V_b, theta, theta_dot, theta_ddot, D_b, assume)
    return Vd, wingless_rotor_torques(params, R_sb, V_b, Vd, theta, theta_dot, theta_ddot)


__all__ = [
    "ASSUMPTIONS", "TABLE_3_1", "IGNORE_DRAG", "PARALLEL_AXES", "SYMMETRY_XY", "MASSLESS_ROTORS",
    "RotorParams", "BodyParams", "WinglessParams", "WinglessTerms", "rotor_pose", "rotor_in_body", "gravity_wrench",
    "wingless_terms", "body_acceleration", "wingless_rotor_torques", "wingless_motor_voltages", "wingless_hybrid_dynamics",
    "wingless_forward_dynamics",
]
