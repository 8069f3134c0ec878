"""Test vehicles for the closed-form checks: one description, two models.

``make_vehicle`` turns a list of rotor specifications into (a) the closed-form parameters of
thesis §3.1 (``WinglessParams``: ``M_i``, ``S_i = (r_i, −r_i × q_i)`` with an axis offset ``q_i``,
``G_i``, ``C_i`` in the rotor frame ``{ri}``) and (b) a real URDF string loaded by Pinocchio
(``pin.buildModelFromXML``), where the offset becomes a shifted joint placement. ``pin_hybrid``
is the reference: Pinocchio RNEA/CRBA with the thrust wrenches ``C_i θ̇_i²`` as external forces.

Knobs of ``random_rotor`` build the physical conditions that the errata tests need: rotors
balanced (centre of mass on the axis, axis a principal axis), axisymmetric, massless, on
parallel axes. The module also tests itself (a generated model is what it claims to be).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import pytest

from mavpin import lie
from mavpin.dynamics import closed_form as cf
from mavpin.spatial import force_to_pin, motion_from_pin, motion_to_pin

G0 = 9.81


def rotation(rng) -> np.ndarray:
    return pin.exp3(rng.normal(size=3))


def rotation_taking_z_to(r) -> np.ndarray:
    """A rotation R with R e_z = r (unit r)."""
    r = np.asarray(r, float) / np.linalg.norm(r)
    a = np.cross([0.0, 0.0, 1.0], r)
    s, c = np.linalg.norm(a), r[2]
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    return pin.exp3(a / s * np.arctan2(s, c))


def principal_inertia(rng, scale, axis=None, kind="general"):
    """Inertia about the COM [kg·m²] satisfying the triangle inequality.

    kind: "general" (random principal axes), "principal" (``axis`` is a principal axis, the other
    two moments differ), "axisymmetric" (about ``axis``).
    """
    a = rng.uniform(0.2, 1.0, 3) * scale
    d = np.array([a[1] + a[2], a[0] + a[2], a[0] + a[1]])
    if kind == "general":
        R = rotation(rng)
    else:
        R = rotation_taking_z_to(axis) @ pin.exp3(np.array([0, 0, rng.uniform(0, 6)]))
        if kind == "axisymmetric":
            d[1] = d[0]
    return R @ np.diag(d) @ R.T


@dataclass
class RotorSpec:
    """A rotor in thesis terms: ``M`` = T_bi(0), axis ``r`` and offset point ``q`` in {ri},
    mass ``m``, COM ``c`` and central inertia ``I`` in {ri}, ``K_l``, ``K_d`` diagonals, spin ε."""

    M: np.ndarray
    r: np.ndarray
    q: np.ndarray
    m: float
    c: np.ndarray
    I: np.ndarray
    Kl: np.ndarray
    Kd: np.ndarray
    eps: int
    name: str = "r"
    parent: str = "body"          # URDF parent link of the rotor joint (a fixed link, e.g. a wing)
    T_b_parent: np.ndarray = None  # its pose in {b} (identity for the body)

    @property
    def S(self):
        return np.concatenate([self.r, -np.cross(self.r, self.q)])

    @property
    def C(self):
        return np.concatenate([-self.Kd * self.r, self.eps * self.Kl * self.r])

    @property
    def G(self):
        return lie.spatial_inertia(self.m, self.c, self.I) if self.m > 0 else np.zeros((6, 6))


def random_rotor(rng, i=0, *, M=None, r=None, q=None, balanced=False, axisymmetric=False, massless=False,
                 mass=None, isotropic_k=False, imbalance=0.01):
    """A random rotor; ``balanced``: COM on the axis and the axis principal; ``axisymmetric``:
    balanced and inertia axisymmetric about the axis (a flywheel/disc)."""
    if M is None:
        M = lie.se3(rotation(rng), rng.normal(scale=0.2, size=3))
    if r is None:
        r = rng.normal(size=3)
    r = np.asarray(r, float) / np.linalg.norm(r)
    q = rng.normal(scale=0.02, size=3) if q is None else np.asarray(q, float)
    m = 0.0 if massless else (rng.uniform(0.01, 0.05) if mass is None else mass)
    if balanced or axisymmetric:
        c = q + rng.uniform(-0.01, 0.01) * r
        I = principal_inertia(rng, 2e-5, r, "axisymmetric" if axisymmetric else "principal")
    else:
        c = rng.normal(scale=imbalance, size=3)
        I = principal_inertia(rng, 2e-5)
    if isotropic_k:
        Kl, Kd = np.full(3, rng.uniform(1e-6, 5e-6)), np.full(3, rng.uniform(1e-8, 5e-8))
    else:
        Kl, Kd = rng.uniform(1e-6, 5e-6, 3), rng.uniform(1e-8, 5e-8, 3)
    return RotorSpec(np.asarray(M, float), r, q, m, c, I if m > 0 else np.zeros((3, 3)), Kl, Kd,
                     int(rng.choice([-1, 1])), f"rotor{i}")


@dataclass
class TestVehicle:
    """A generated vehicle: closed-form params, Pinocchio model, and the specs both came from."""

    __test__ = False
    params: cf.WinglessParams
    model: pin.Model
    rotors: list
    body: tuple
    extra_links: list = field(default_factory=list)

    @property
    def arm(self) -> float:
        return max(np.linalg.norm(r.M[:3, 3]) for r in self.rotors)


def _f(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.atleast_1d(x))


def _inertial(m, c, I) -> str:
    if m <= 0:
        return ""
    return (f'<inertial><origin xyz="{_f(c)}" rpy="0 0 0"/><mass value="{m:.17g}"/>'
            f'<inertia ixx="{I[0, 0]:.17g}" ixy="{I[0, 1]:.17g}" ixz="{I[0, 2]:.17g}" '
            f'iyy="{I[1, 1]:.17g}" iyz="{I[1, 2]:.17g}" izz="{I[2, 2]:.17g}"/></inertial>')


def _origin(T) -> str:
    return f'<origin xyz="{_f(T[:3, 3])}" rpy="{_f(pin.rpy.matrixToRpy(T[:3, :3]))}"/>'


def make_vehicle(body, rotors, fixed_links=()) -> TestVehicle:
    """body = (m, c, I) in {b}; rotors: RotorSpec list; fixed_links: (name, T_bα, m, c, I) rigidly
    attached (merged into the body by Pinocchio, e.g. fixed wings)."""
    mb, cb, Ib = body
    xml = [f'<robot name="closed_form_test"><link name="body">{_inertial(mb, cb, Ib)}</link>']
    for name, T, m, c, I in fixed_links:
        xml.append(f'<link name="{name}">{_inertial(m, c, I)}</link><joint name="{name}_joint" type="fixed">'
                   f'<parent link="body"/><child link="{name}"/>{_origin(T)}</joint>')
    for i, rs in enumerate(rotors):
        if rs.m <= 0:
            continue
        J = rs.M @ lie.se3(np.eye(3), rs.q)  # joint frame: on the axis, axes of {ri}
        if rs.T_b_parent is not None:
            J = lie.inverse(rs.T_b_parent) @ J
        xml.append(f'<link name="rotor{i}">{_inertial(rs.m, rs.c - rs.q, rs.I)}</link>'
                   f'<joint name="j{i}" type="continuous"><parent link="{rs.parent}"/><child link="rotor{i}"/>'
                   f'{_origin(J)}<axis xyz="{_f(rs.r)}"/></joint>')
    xml.append("</robot>")
    model = pin.buildModelFromXML("".join(xml), pin.JointModelFreeFlyer())
    G_b = lie.spatial_inertia(mb, cb, Ib)
    for name, T, m, c, I in fixed_links:
        G_b = G_b + lie.transform_inertia(lie.spatial_inertia(m, c, I), lie.inverse(T))
    params = cf.WinglessParams.make(G_b, [cf.RotorParams(rs.name, rs.M, rs.S, rs.G, rs.C) for rs in rotors])
    return TestVehicle(params, model, list(rotors), body, list(fixed_links))


def random_body(rng, at_com=False, symmetric_xy=False):
    m = rng.uniform(0.5, 2.0)
    c = np.zeros(3) if at_com else rng.normal(scale=0.03, size=3)
    if symmetric_xy:
        a = rng.uniform(0.01, 0.02)
        I = np.diag([a, a, rng.uniform(1.2, 1.8) * a])
    else:
        I = principal_inertia(rng, 0.02)
    return m, c, I


def random_vehicle(seed, n=None, **rotor_kw) -> TestVehicle:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7)) if n is None else n
    body = random_body(rng)
    return make_vehicle(body, [random_rotor(rng, i, **rotor_kw) for i in range(n)])


def random_state(rng, n, speed=(300.0, 900.0), omega=2.0, accel=3000.0):
    """(R_sb, V_b, θ, θ̇, θ̈) with V_b components ~N(0, omega²)."""
    return (rotation(rng), rng.normal(size=6) * omega, rng.uniform(-3, 3, n),
            rng.uniform(*speed, n), rng.normal(size=n) * accel)


def pin_hybrid_joints(model, R_sb, V_b, joints, fext_joint=None, body_wrench=None, position=(0.3, -0.2, 1.0)):
    """Pinocchio hybrid dynamics: body free, every joint's (angle, rate, acceleration) given.

    joints : {joint name: (angle, rate, acc)}; fext_joint : {joint name: wrench on the child link
    in the joint frame, thesis order}; body_wrench : on the body in {b}, thesis order.
    Returns (V̇_b thesis order, {joint name: joint torque}).
    """
    data = model.createData()
    q = pin.neutral(model)
    q[:3] = position
    q[3:7] = pin.Quaternion(np.asarray(R_sb)).coeffs()
    v = np.zeros(model.nv)
    v[:6] = motion_to_pin(np.asarray(V_b, float))
    a0 = np.zeros(model.nv)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for name, (x, xd, xdd) in joints.items():
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 2:
            q[jm.idx_q:jm.idx_q + 2] = [np.cos(x), np.sin(x)]
        else:
            q[jm.idx_q] = x
        v[jm.idx_v], a0[jm.idx_v] = xd, xdd
    for name, F in (fext_joint or {}).items():
        fext[model.getJointId(name)] = pin.Force(force_to_pin(np.asarray(F, float)))
    if body_wrench is not None:
        fext[1] = pin.Force(force_to_pin(np.asarray(body_wrench, float)))
    tau0 = pin.rnea(model, data, q, v, a0, fext)
    Mq = pin.crba(model, data, q)
    a = a0.copy()
    a[:6] = np.linalg.solve(Mq[:6, :6], -tau0[:6])
    tau = pin.rnea(model, data, q, v, a, fext)
    assert np.abs(tau[:6]).max() < 1e-9 * max(1.0, np.abs(tau0[:6]).max())
    return motion_from_pin(a[:6]), {n: tau[model.joints[model.getJointId(n)].idx_v] for n in joints}


def pin_hybrid(veh: TestVehicle, R_sb, V_b, th, thd, thdd, body_wrench=None, position=(0.3, -0.2, 1.0)):
    """Reference hybrid dynamics by Pinocchio: returns (V̇_b thesis order, rotor torques τ_i).

    Massless rotors enter only through their thrust, applied to the body (τ_i = nan).
    body_wrench: extra wrench on the body in {b}, thesis order.
    """
    F_body = np.zeros(6) if body_wrench is None else np.asarray(body_wrench, float).copy()
    joints, fj = {}, {}
    for i, rs in enumerate(veh.rotors):
        thrust = rs.C * thd[i] ** 2  # in {ri}
        if rs.m <= 0:  # massless: thrust at T_bi(θ) on the body
            F_body += lie.transform_wrench(thrust, lie.inverse(rs.M @ lie.exp6(rs.S * th[i])))
            continue
        joints[f"j{i}"] = (th[i], thd[i], thdd[i])
        # {ri} = J·T(−q): the wrench in J is [Ad_{T_{ri,J}}]ᵀ C θ̇², T_{ri,J} = T(q)
        fj[f"j{i}"] = lie.transform_wrench(thrust, lie.se3(np.eye(3), rs.q))
    Vd, tau = pin_hybrid_joints(veh.model, R_sb, V_b, joints, fj, F_body, position)
    return Vd, np.array([tau.get(f"j{i}", np.nan) for i in range(len(veh.rotors))])


@dataclass
class TiltSpec:
    """Tilt assembly: ``T_bα(0) = M``, tilt axis ``r`` through the {wα} origin, mass ``m``, COM ``c``,
    central inertia ``I`` in {wα}; ``rotor`` has its ``M`` relative to {wα}."""

    M: np.ndarray
    r: np.ndarray
    m: float
    c: np.ndarray
    I: np.ndarray
    rotor: RotorSpec

    @property
    def S(self):
        return np.concatenate([self.r, np.zeros(3)])

    @property
    def G(self):
        return lie.spatial_inertia(self.m, self.c, self.I) if self.m > 0 else np.zeros((6, 6))


def make_tiltrotor(body, tilts):
    """(TiltRotorParams, pin.Model) of body → tilt link α (joint t{α}) → rotor (joint j{α})."""
    from mavpin.dynamics import thesis_forms as tf

    mb, cb, Ib = body
    xml = [f'<robot name="tilt_test"><link name="body">{_inertial(mb, cb, Ib)}</link>']
    asm = []
    for k, t in enumerate(tilts):
        rs = t.rotor
        xml.append(f'<link name="tilt{k}">{_inertial(t.m, t.c, t.I)}</link>'
                   f'<joint name="t{k}" type="continuous"><parent link="body"/><child link="tilt{k}"/>'
                   f'{_origin(t.M)}<axis xyz="{_f(t.r)}"/></joint>')
        if rs.m > 0:
            xml.append(f'<link name="rotor{k}">{_inertial(rs.m, rs.c - rs.q, rs.I)}</link>'
                       f'<joint name="j{k}" type="continuous"><parent link="tilt{k}"/><child link="rotor{k}"/>'
                       f'{_origin(rs.M @ lie.se3(np.eye(3), rs.q))}<axis xyz="{_f(rs.r)}"/></joint>')
        asm.append(tf.TiltAssembly(t.M, t.S, t.G, cf.RotorParams(rs.name, rs.M, rs.S, rs.G, rs.C)))
    xml.append("</robot>")
    model = pin.buildModelFromXML("".join(xml), pin.JointModelFreeFlyer())
    return tf.TiltRotorParams.make(lie.spatial_inertia(mb, cb, Ib), asm), model


def pin_tiltrotor(model, tilts, R_sb, V_b, phi, phid, phidd, th, thd, thdd, A=None):
    """Pinocchio reference for :func:`make_tiltrotor` vehicles; A: aero wrenches in {wα}."""
    joints, fj = {}, {}
    for k, t in enumerate(tilts):
        rs = t.rotor
        joints[f"t{k}"] = (phi[k], phid[k], phidd[k])
        thrust = rs.C * thd[k] ** 2
        F_tilt = np.zeros(6) if A is None else np.asarray(A[k], float).copy()
        if rs.m > 0:
            joints[f"j{k}"] = (th[k], thd[k], thdd[k])
            fj[f"j{k}"] = lie.transform_wrench(thrust, lie.se3(np.eye(3), rs.q))
        else:
            F_tilt += lie.transform_wrench(thrust, lie.inverse(rs.M @ lie.exp6(rs.S * th[k])))
        fj[f"t{k}"] = F_tilt
    return pin_hybrid_joints(model, R_sb, V_b, joints, fj)


def hover_speeds(params, R_sb=np.eye(3), theta=None, assume=()):
    """θ̇ with Σ Y_i θ̇_i² = −G_grav at rest (least squares on θ̇², must be ≥ 0)."""
    n = params.n_rotors
    theta = np.zeros(n) if theta is None else theta
    t = cf.wingless_terms(params, theta, np.zeros(6), assume)
    Y = np.column_stack(t.Y)
    w, *_ = np.linalg.lstsq(Y, -cf.gravity_wrench(t.G_T, R_sb, params.gravity_world), rcond=None)
    return np.sqrt(np.clip(w, 0, None))


def accel_error(Vd, Vd_ref, L):
    """ε = ‖(L Δω̇, Δv̇)‖ / max(‖(L ω̇_ref, v̇_ref)‖, g): relative error of a body acceleration, the
    angular part scaled by the arm length L [m]; at hover (V̇ ≈ 0) it is relative to g."""
    w = np.array([L, L, L, 1, 1, 1])
    return np.linalg.norm(w * (Vd - Vd_ref)) / max(np.linalg.norm(w * Vd_ref), G0)


# -- tests of the generator itself -------------------------------------------------------------

def test_generated_urdf_has_the_masses_and_inertias_of_the_params():
    veh = random_vehicle(11, n=4)
    data = veh.model.createData()
    q = pin.neutral(veh.model)
    pin.forwardKinematics(veh.model, data, q)
    m_total = sum(I.mass for I in veh.model.inertias)
    assert m_total == pytest.approx(veh.params.G_b[3, 3] + sum(r.m for r in veh.rotors), rel=1e-14)
    com = pin.centerOfMass(veh.model, data, q)
    # closed form: COM of G_T at θ = 0
    G_T = cf.wingless_terms(veh.params, np.zeros(4), np.zeros(6)).G_T
    c = np.array([G_T[2, 4], G_T[0, 5], G_T[1, 3]]) / G_T[3, 3]
    np.testing.assert_allclose(com, c, atol=1e-14)


def test_reference_free_fall_is_g_with_rotors_at_rest():
    veh = random_vehicle(12, n=3)
    R = rotation(np.random.default_rng(0))
    Vd, _ = pin_hybrid(veh, R, np.zeros(6), np.zeros(3), np.zeros(3), np.zeros(3))
    # V̇_b of a body at rest in free fall: ω̇ = 0, v̇ = R_sbᵀ g (body-frame components)
    np.testing.assert_allclose(Vd, np.concatenate([np.zeros(3), R.T @ [0, 0, -G0]]), atol=1e-12)


def test_rotation_taking_z_to():
    r = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    np.testing.assert_allclose(rotation_taking_z_to(r)[:, 2], r, atol=1e-15)
    np.testing.assert_allclose(rotation_taking_z_to([0, 0, -1])[:, 2], [0, 0, -1], atol=1e-15)
