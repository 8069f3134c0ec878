"""Recursive closed-form dynamics of a whole vehicle tree (the thesis's Algorithm 1, generalised).

The thesis derives the body equation (3.1.12) for rotors on the body and, in Algorithm 1, folds
rotors into wings and wings into the body. :class:`TreeDynamics` does the same for *any* tree
the vehicle file describes (rotors on the body, tilt and arm links; chains of revolute, continuous
and prismatic joints) in the thesis's notation, once for numpy and CasADi (lie + backend).

Notation and orderings (``docs/conventions.md``)
------------------------------------------------
* Body ``0`` is ``{b}`` (the free-flyer root, Pinocchio joint 1); body ``k ≥ 1`` is the child
  link of Pinocchio joint ``k + 1``, its frame ``{k}`` is that joint's frame. ``θ_k`` is the
  joint angle [rad] or displacement [m] of body ``k`` (a scalar also for continuous joints,
  whose Pinocchio ``q`` is ``(cos θ, sin θ)``); ``θ``, ``θ̇``, ``θ̈``, ``τ`` are ordered as the
  Pinocchio joints (``Vehicle.joints``).
* Twists ``V = (ω, v)``, wrenches ``F = (τ, f)``, spatial inertias ``G`` in thesis order, every
  one in its own body frame; ``V_b`` is the body twist ``T_sb⁻¹ Ṫ_sb``, ``V̇_b`` its derivative.
* ``T_pc(θ_c) = M_c e^{[S_c] θ_c}`` with ``M_c`` the joint placement and ``S_c`` the screw of the
  joint in ``{c}`` (thesis ``T_bi = M_i e^{[S_i] θ_i}``; an axis offset ``q_i`` of the thesis is a
  shifted placement ``M_c``).

Recursions (thesis §3.1–3.2)
----------------------------
Outward: ``V_c = [Ad_{T_cp}] V_p + S_c θ̇_c`` (eq. 3.1.10) and
``V̇_c = [Ad_{T_cp}] V̇_p + [ad_{V_c}] S_c θ̇_c + S_c θ̈_c`` (eq. 3.1.11). Gravity enters as the
pseudo-acceleration ``(0, −g_b)`` of the body, which the outward pass carries to every frame
(``[Ad_{T_cp}](0, −g_p) = (0, −g_c)``); this equals adding the gravity wrench ``G_c (0, g_c)``
to every ``E_c`` of eq. 3.1.4.
Inward: ``B_c = G_c V̇_c − [ad_{V_c}]ᵀ G_c V_c − E_c − Σ_k R_k`` (eqs. 3.1.4, 3.2.25–26) with
the reaction of child ``k`` ``R_k = −[Ad_{T_kc}]ᵀ B_k`` (Algorithm 1 lines 4, 7, 11, eq. 3.1.8),
and the joint torque ``τ_c = S_cᵀ B_c`` (eq. 3.1.6, Algorithm 1 lines 3, 6, 10).
External wrenches ``E_c``: rotor thrust and drag ``C_i θ̇_i²`` (eq. 3.1.5) of every rotor carried
by body ``c``, wrenches from hooks (aerodynamics of wings and body drag, and what the airflow adds
to a rotor's wrench, :mod:`mavpin.aero.rotor`), and constant extra wrenches.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from .. import lie
from ..backend import NUMPY, is_symbolic, lift, ops
from ..description.types import Motor
from ..motor import motor_voltage


@dataclass(frozen=True, slots=True)
class TreeBody:
    """Constant description of body ``k ≥ 1``: its joint, placement, screw and inertia.

    parent: body index of the parent (0 = ``{b}``); placement: ``M_k = T_pk`` at ``θ_k = 0``
    (4×4); screw: ``S_k`` (6,) in ``{k}``, thesis order, unit axis; kind: ``"revolute"`` or
    ``"prismatic"``; inertia: ``G_k`` (6×6) about the origin of ``{k}``.
    """

    name: str
    joint_id: int
    parent: int
    placement: np.ndarray
    screw: np.ndarray
    kind: str
    inertia: np.ndarray
    nq: int = 1  # Pinocchio q entries: 1, or 2 (cos θ, sin θ) for continuous joints


@dataclass(frozen=True, slots=True)
class RotorLoad:
    """A rotor seen by the recursion: the column ``[Ad_{T_ri,c}]ᵀ C_i`` (6,) in the carrier's frame.

    speed: ``("joint", k, direction)`` for a rotor body (``θ̇_i = direction · θ̇_k``) or
    ``("input", j)`` for a massless/locked rotor (``θ̇_i = omega_inputs[j]``).
    spin: for an input rotor whose spin is kept (:func:`mavpin.description.parameters.tree_from_vehicle`
    with ``rotor_spin_inertias``), ``h_i = J_i s_i`` (3,) [kg·m²] in the carrier's frame: the
    rotor's angular momentum relative to its carrier per rad/s (``J_i`` its moment about the spin
    axis, ``s_i`` the unit spin direction); ``None``: the rotor's inertia is lumped into its carrier
    without spin (the thesis's massless rotor).
    """

    name: str
    body: int
    column: np.ndarray
    speed: tuple
    drag_moment: float  # r_iᵀ K_d r_i: motor torque per θ̇² of a massless rotor
    motor: Motor | None
    spin: Any = None


@dataclass(frozen=True, slots=True)
class BodyMotion:
    """What a wrench hook sees of body ``k``: twist ``V`` in ``{k}``, orientation ``R_s`` of ``{k}``
    in ``{s}``, pose ``T_b`` in ``{b}``, position ``p_s`` in ``{s}`` [m] (``None`` if not given), and
    the speeds [rad/s] of all rotors (``vehicle.rotors`` order; for airflow-dependent rotors)."""

    body: int
    joint_id: int
    V: Any
    R_s: Any
    T_b: Any
    p_s: Any = None
    speeds: Any = None


def spin_torque(o, omega_c, h, speed, acceleration=None):
    """The torque (3,) on a carrier turning at ``omega_c`` (its own frame) from a rotor spinning at
    ``speed`` [rad/s] with relative momentum ``h`` per rad/s (:attr:`RotorLoad.spin`, same frame):
    ``−(h θ̈ + θ̇ ω_c × h)``, ``θ̈ = acceleration`` [rad/s²] (``None``: a steady speed)."""
    M = speed * o.cross(omega_c, h)
    if acceleration is not None:
        M = M + h * acceleration
    return -M


WrenchHook = Callable[[BodyMotion], Any]
"""``hook(motion) -> F`` (6,): an extra wrench on that body, in its frame, thesis order (τ, f)."""


class TreeDynamics:
    """Closed-form forward, hybrid and inverse dynamics of a vehicle tree (see module doc).

    Build with :meth:`from_vehicle` (the parameters are read from the Pinocchio model by
    :mod:`mavpin.description.parameters`; this module imports no Pinocchio). Every method takes
    the body attitude ``R_sb`` (3×3), the body twist ``V_b`` (6,), joint values ``θ``, ``θ̇``
    (n,) and returns numpy arrays for numpy inputs or CasADi expressions as soon as one input
    is symbolic.
    """

    def __init__(self, bodies, G_b, rotors, gravity_world, joint_motors=(), name="tree"):
        self.name = name
        self.bodies: tuple[TreeBody, ...] = tuple(bodies)
        self.G_b = np.asarray(G_b, dtype=float)
        self.rotors: tuple[RotorLoad, ...] = tuple(rotors)
        self.gravity_world = np.asarray(gravity_world, dtype=float)
        self.joint_motors: tuple[tuple[str, int, Motor], ...] = tuple(joint_motors)
        self.n = len(self.bodies)
        self.n_inputs = sum(1 for r in self.rotors if r.speed[0] == "input")
        self.spinning = any(r.spin is not None for r in self.rotors)
        self.joint_ids = tuple(b.joint_id for b in self.bodies)
        self._Minv = tuple(lie.inverse(b.placement) for b in self.bodies)
        self._skew = tuple(lie.skew(b.screw[0:3]) for b in self.bodies)  # [a] of revolute axes

    # -- construction (parameters read from Pinocchio in the description layer) ------------
    @classmethod
    def from_vehicle(cls, vehicle, rotor_spin_inertias=None) -> "TreeDynamics":
        """The tree of ``vehicle.model`` with the vehicle's rotors and tilt/arm motors
        (:func:`mavpin.description.parameters.tree_from_vehicle`; ``rotor_spin_inertias``
        ``{rotor: J_i}`` keeps the spin of those lumped rotors, see :class:`RotorLoad`)."""
        from ..description import parameters

        return parameters.tree_from_vehicle(vehicle, rotor_spin_inertias)

    @classmethod
    def from_model(cls, model, gravity_world=(0.0, 0.0, -9.81), rotors=(),
                   name: str = "tree") -> "TreeDynamics":
        """The tree of a Pinocchio model whose joint 1 is a free flyer (``{b}``)
        (:func:`mavpin.description.parameters.tree_from_model`)."""
        from ..description import parameters

        return parameters.tree_from_model(model, gravity_world, rotors, name)

    # -- Pinocchio state <-> thesis state (the seam, mavpin.state.VehicleState) -------------
    def state_from_pin(self, q, v) -> dict[str, np.ndarray]:
        """``p_sb`` [m], ``R_sb``, ``V_b = (ω, v)``, ``θ``, ``θ̇`` from Pinocchio's ``(q, v)``."""
        from ..description import parameters

        return parameters.tree_state_from_pin(self, q, v)

    def state_to_pin(self, p_sb, R_sb, V_b, theta, theta_dot) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio's ``(q, v)`` (quaternion ``(x, y, z, w)``, ``v`` linear first) of a thesis state."""
        from ..description import parameters

        return parameters.tree_state_to_pin(self, p_sb, R_sb, V_b, theta, theta_dot)

    # -- kinematics ---------------------------------------------------------------------
    def joint_transform(self, k: int, theta_k):
        """``T_{c p}`` (4×4) of body ``c = k + 1``: inverse of ``M_c e^{[S_c] θ_c}``.

        Revolute: ``e^{[S]θ}`` rotates by ``θ`` about the unit axis through the joint origin
        (Rodrigues, exact for all ``θ``, no series branch needed); prismatic: translates ``θ·a``.
        """
        body = self.bodies[k]
        o = ops(theta_k)
        a = lift(o, body.screw)
        if body.kind == "revolute":
            A = lift(o, self._skew[k])
            R = o.eye(3) + o.sin(theta_k) * A + (1.0 - o.cos(theta_k)) * (A @ A)
            T_cc0 = lie.se3(R.T, o.zeros(3))
        else:
            T_cc0 = lie.se3(o.eye(3), -theta_k * a[3:6])
        return T_cc0 @ lift(o, self._Minv[k])

    def _outward(self, o, theta, theta_dot, V_b, a_b, theta_ddot):
        """Outward pass (eqs. 3.1.10–11): frames ``T_cp``, ``[Ad_{T_cp}]``, twists, ``[ad_{V_c}]``,
        accelerations and the velocity-product accelerations ``[ad_{V_c}] S_c θ̇_c`` of all bodies."""
        T_cp, Ad, V, adV, A, bias = [None], [None], [V_b], [lie.ad(V_b)], [a_b], [None]
        for k, body in enumerate(self.bodies):
            c, p = k + 1, body.parent
            S = lift(o, body.screw)
            T = self.joint_transform(k, theta[k])
            X = lie.adjoint(T)
            V_c = X @ V[p] + S * theta_dot[k]
            adV.append(lie.ad(V_c))
            b_c = adV[c] @ S * theta_dot[k]  # velocity-product term of eq. 3.1.11
            T_cp.append(T), Ad.append(X), V.append(V_c), bias.append(b_c)
            if a_b is not None:
                acc = X @ A[p] + b_c
                A.append(acc + S * theta_ddot[k] if theta_ddot is not None else acc)
        return T_cp, Ad, V, adV, A, bias

    def _gravity_acc(self, o, R_sb):
        g_b = lift(o, R_sb).T @ lift(o, self.gravity_world)
        return o.vec(o.zeros(3), g_b)

    # -- external wrenches ----------------------------------------------------------------
    def rotor_speeds(self, theta_dot, omega_inputs=None):
        """Speeds ``θ̇_i`` [rad/s] of all rotors (``vehicle.rotors`` order), as a list."""
        return [r.speed[2] * theta_dot[r.speed[1]] if r.speed[0] == "joint"
                else omega_inputs[r.speed[1]] for r in self.rotors]

    def body_poses(self, o, T_cp):
        """Poses ``T_bc`` (4×4) of every body in ``{b}`` (index 0 = ``{b}``) from the joint
        transforms ``T_cp`` of the outward pass."""
        T_b = [o.eye(4)]
        for k, body in enumerate(self.bodies):
            T_b.append(T_b[body.parent] @ lie.inverse(T_cp[k + 1]))
        return T_b

    def kinematics(self, theta, theta_dot, V_b):
        """``(T_b, V)``: poses ``T_bc`` of every body in ``{b}`` and twists ``V_c`` in ``{c}``
        (index 0 = ``{b}``, thesis order) at joint positions ``theta``, rates ``theta_dot`` and
        body twist ``V_b`` (eq. 3.1.10; numpy or CasADi)."""
        o = ops(theta, theta_dot, V_b)
        T_cp, _, V, _, _, _ = self._outward(o, theta, theta_dot, lift(o, V_b), None, None)
        return self.body_poses(o, T_cp), V

    def external_wrenches(self, o, theta_dot, omega_inputs, V, T_cp, R_sb, p_sb, hooks, fext,
                          rotor_accelerations=None):
        """``E_c`` of every body (index 0 = ``{b}``), gravity excluded: rotor wrenches ``C_i θ̇_i²``
        (eq. 3.1.5) plus ``hooks[joint_id](BodyMotion)`` plus constant ``fext[joint_id]``, plus,
        for an input rotor with spin ``h_i`` (:class:`RotorLoad`), the torque its spin exerts on the
        carrier ``c``: ``−(h_i θ̈_i + θ̇_i ω_c × h_i)`` (the rate of the relative angular momentum
        ``h_i θ̇_i`` in the rotating frame; exact for a rotor symmetric about its axis with its
        centre of mass on it, whose mass and inertia are lumped into the carrier), with
        ``θ̈_i = rotor_accelerations[j]`` [rad/s²] (input-rotor order; ``None``: steady speeds)."""
        E = [o.zeros(6) for _ in range(self.n + 1)]
        speeds = self.rotor_speeds(theta_dot, omega_inputs)
        for r, w in zip(self.rotors, speeds):
            E[r.body] = E[r.body] + lift(o, r.column) * (w * w)
            if r.spin is not None:
                wd = None if rotor_accelerations is None else rotor_accelerations[r.speed[1]]
                E[r.body] = E[r.body] + o.vec(spin_torque(o, V[r.body][0:3], lift(o, r.spin), w, wd), o.zeros(3))
        for jid, F in (fext or {}).items():
            E[jid - 1] = E[jid - 1] + lift(o, F)
        if hooks:
            T_b = self.body_poses(o, T_cp)
            R_sb = lift(o, R_sb)
            for jid, hook in hooks.items():
                c = jid - 1
                R_s = R_sb @ T_b[c][0:3, 0:3]
                p_s = None if p_sb is None else p_sb + R_sb @ T_b[c][0:3, 3]
                F = hook(BodyMotion(c, jid, V[c], R_s, T_b[c], p_s, speeds))
                E[c] = E[c] + F
        return E

    # -- the three dynamics ------------------------------------------------------------
    def _checked(self, **args):
        """The backend of ``args`` after checking their shapes (a clear error otherwise)."""
        sizes = {"R_sb": (3, 3), "V_b": (6,), "V_b_dot": (6,), "omega_inputs": (self.n_inputs,),
                 "rotor_accelerations": (self.n_inputs,)}
        if args.get("rotor_accelerations", 0) is None:
            args.pop("rotor_accelerations")
        for name, x in args.items():
            want = sizes.get(name, (self.n,))
            shape = None if x is None else tuple(x.shape) if hasattr(x, "shape") else np.shape(x)
            column = is_symbolic(x) and len(want) == 1 and shape == (want[0], 1)
            if shape != want and not column and not (x is None and want == (0,)):
                raise ValueError(
                    f"{self.name!r}: {name} has shape {shape}, expected {want} (thesis order; "
                    f"joints {[b.name for b in self.bodies]}; omega_inputs: speeds [rad/s] of the "
                    f"{self.n_inputs} input rotors, ordered as vehicle.input_rotors)")
        return ops(*args.values())

    def inverse(self, R_sb, V_b, theta, theta_dot, V_b_dot, theta_ddot, omega_inputs=None,
                hooks: Mapping[int, WrenchHook] | None = None, fext=None, p_sb=None,
                rotor_accelerations=None):
        """INVERSE dynamics: ``(F_b, τ)`` from ``V̇_b`` and ``θ̈`` (Algorithm 1, all bodies).

        ``F_b`` (6,) is the residual of the body equation (3.2.27) — the wrench on ``{b}``, in
        ``{b}``, thesis order, that an outside agent would have to add for the given accelerations
        (zero for a consistent state) —, ``τ`` (n,) the joint torques ``S_cᵀ B_c`` (eq. 3.1.6).
        """
        o = self._checked(R_sb=R_sb, V_b=V_b, theta=theta, theta_dot=theta_dot, V_b_dot=V_b_dot,
                          theta_ddot=theta_ddot, omega_inputs=omega_inputs,
                          rotor_accelerations=rotor_accelerations)
        a_b = lift(o, V_b_dot) - self._gravity_acc(o, R_sb)
        return self._inverse(o, R_sb, V_b, theta, theta_dot, a_b, theta_ddot, omega_inputs,
                             hooks, fext, p_sb, rotor_accelerations)[:2]

    def _inverse(self, o, R_sb, V_b, theta, theta_dot, a_b, theta_ddot, omega_inputs, hooks,
                 fext, p_sb, rotor_accelerations=None):
        V_b = lift(o, V_b)
        T_cp, Ad, V, adV, A, _ = self._outward(o, theta, theta_dot, V_b, a_b, theta_ddot)
        E = self.external_wrenches(o, theta_dot, omega_inputs, V, T_cp, R_sb, p_sb, hooks, fext,
                                   rotor_accelerations)
        G = [self.G_b] + [b.inertia for b in self.bodies]
        B = [lift(o, G[c]) @ A[c] - adV[c].T @ (lift(o, G[c]) @ V[c]) - E[c]
             for c in range(self.n + 1)]
        tau = [None] * self.n
        for k in range(self.n - 1, -1, -1):  # children before parents (depth-first order)
            c, body = k + 1, self.bodies[k]
            tau[k] = o.dot(lift(o, body.screw), B[c])  # eq. 3.1.6
            B[body.parent] = B[body.parent] + Ad[c].T @ B[c]  # minus R_c, eq. 3.1.8
        return B[0], (o.vcat(tau) if self.n else o.zeros(0)), Ad

    def composite_inertias(self, Ad):
        """Inertias of every subtree about its root frame: ``G^c_c = G_c + Σ_k [Ad_{T_kc}]ᵀ G^c_k
        [Ad_{T_kc}]`` (eq. 2.2.12); entry 0 is the thesis's ``G_T`` of eq. 3.1.12."""
        o = ops(*Ad[1:]) if self.n else NUMPY
        Ic = [lift(o, self.G_b)] + [lift(o, b.inertia) for b in self.bodies]
        for k in range(self.n - 1, -1, -1):
            c, p = k + 1, self.bodies[k].parent
            Ic[p] = Ic[p] + Ad[c].T @ Ic[c] @ Ad[c]
        return Ic

    def hybrid(self, R_sb, V_b, theta, theta_dot, theta_ddot, omega_inputs=None, hooks=None,
               fext=None, p_sb=None, rotor_accelerations=None):
        """HYBRID dynamics (thesis eq. 3.1.12 generalised): ``(V̇_b, τ)`` from all ``θ̈``.

        With ``V̇_b = 0`` the inverse pass gives the body residual ``F⁰`` and torques ``τ⁰``; the
        body equation is ``G_T V̇_b + F⁰ = 0`` (``G_T`` the composite inertia in ``{b}``; the
        ``X_i θ̈_i + Y_i θ̇_i² + Z_i θ̇_i`` terms of eq. 3.1.12 are inside ``F⁰``), and each joint
        adds the reaction of its subtree, ``τ_c = τ⁰_c + S_cᵀ G^c_c [Ad_{T_cb}] V̇_b``.
        """
        o = self._checked(R_sb=R_sb, V_b=V_b, theta=theta, theta_dot=theta_dot,
                          theta_ddot=theta_ddot, omega_inputs=omega_inputs,
                          rotor_accelerations=rotor_accelerations)
        g = self._gravity_acc(o, R_sb)
        F0, tau0, Ad = self._inverse(o, R_sb, V_b, theta, theta_dot, -g, theta_ddot,
                                     omega_inputs, hooks, fext, p_sb, rotor_accelerations)
        Ic = self.composite_inertias(Ad)
        V_b_dot = o.to_vector(o.solve_spd(Ic[0], -F0))
        acc, tau = [V_b_dot], []
        for k, body in enumerate(self.bodies):
            acc.append(Ad[k + 1] @ acc[body.parent])
            tau.append(tau0[k] + o.dot(lift(o, body.screw), Ic[k + 1] @ acc[k + 1]))
        return V_b_dot, (o.vcat(tau) if self.n else o.zeros(0))

    def forward(self, R_sb, V_b, theta, theta_dot, tau, omega_inputs=None, hooks=None,
                fext=None, p_sb=None, rotor_accelerations=None):
        """FORWARD dynamics: ``(V̇_b, θ̈)`` from the joint torques ``τ`` — the articulated-body
        algorithm in thesis notation. Inward, each body's articulated inertia ``Gᴬ_c`` and bias
        wrench ``Pᴬ_c`` (so that ``B_c = Gᴬ_c V̇_c + Pᴬ_c``) are reduced by its joint equation
        ``τ_c = S_cᵀ B_c`` and folded into the parent with ``[Ad_{T_cp}]`` as in Algorithm 1;
        outward, ``V̇_b = −(Gᴬ_b)⁻¹ Pᴬ_b`` and ``θ̈_c = (τ_c − S_cᵀ(Gᴬ_c V̇'_c + Pᴬ_c)) / S_cᵀGᴬ_cS_c``.
        """
        o = self._checked(R_sb=R_sb, V_b=V_b, theta=theta, theta_dot=theta_dot, tau=tau,
                          omega_inputs=omega_inputs, rotor_accelerations=rotor_accelerations)
        V_b = lift(o, V_b)
        T_cp, Ad, V, adV, _, bias = self._outward(o, theta, theta_dot, V_b, None, None)
        E = self.external_wrenches(o, theta_dot, omega_inputs, V, T_cp, R_sb, p_sb, hooks, fext,
                                   rotor_accelerations)
        G = [lift(o, self.G_b)] + [lift(o, b.inertia) for b in self.bodies]
        IA = list(G)
        PA = [-adV[c].T @ (G[c] @ V[c]) - E[c] for c in range(self.n + 1)]
        U, D, u = [None] * self.n, [None] * self.n, [None] * self.n
        for k in range(self.n - 1, -1, -1):
            c, p, S = k + 1, self.bodies[k].parent, lift(o, self.bodies[k].screw)
            U[k] = IA[c] @ S
            D[k] = o.dot(S, U[k])
            u[k] = tau[k] - o.dot(S, PA[c])
            Ia = IA[c] - o.outer(U[k], U[k]) / D[k]
            pa = PA[c] + Ia @ bias[c] + U[k] * (u[k] / D[k])
            IA[p] = IA[p] + Ad[c].T @ Ia @ Ad[c]
            PA[p] = PA[p] + Ad[c].T @ pa
        acc = [o.to_vector(o.solve_spd(IA[0], -PA[0]))]  # V̇_b − (0, g_b)
        qdd = []
        for k, body in enumerate(self.bodies):
            a = Ad[k + 1] @ acc[body.parent] + bias[k + 1]
            qdd.append((u[k] - o.dot(U[k], a)) / D[k])
            acc.append(a + lift(o, body.screw) * qdd[k])
        return acc[0] + self._gravity_acc(o, R_sb), (o.vcat(qdd) if self.n else o.zeros(0))

    # -- motors ---------------------------------------------------------------------------
    def motor_voltages(self, theta_dot, tau, omega_inputs=None):
        """Motor voltages ``u = (R/k) τ + k θ̇`` (thesis eq. 3.1.22, :func:`mavpin.motor.motor_voltage`)
        as ``(names, values)``.

        Order: rotors with a motor (``vehicle.rotors`` order; rotor bodies take ``τ`` and ``θ̇``
        times ``direction``, massless rotors the drag balance ``τ = r_iᵀ K_d r_i θ̇²``), then
        tilt/arm joints with a motor.
        """
        names, values = [], []
        speeds = self.rotor_speeds(theta_dot, omega_inputs)
        for r, w in zip(self.rotors, speeds):
            if r.motor is None:
                continue
            torque = r.speed[2] * tau[r.speed[1]] if r.speed[0] == "joint" else r.drag_moment * w * w
            names.append(r.name)
            values.append(motor_voltage(r.motor, torque, w))
        for name, k, m in self.joint_motors:
            names.append(name)
            values.append(motor_voltage(m, tau[k], theta_dot[k]))
        return names, values
