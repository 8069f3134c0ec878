"""Initial guesses: smooth hover-to-target motions on SE(3), and perturbed variants of them.

A :class:`Guess` is a trajectory sampled at the ``N + 1`` nodes of a transcription: poses
``T_sb`` (4×4), body twists ``V_b = (ω, v)`` in ``{b}`` and rotor speeds. It need not satisfy
the dynamics (the thesis's guesses did not either); the multiple-shooting transcription uses
its poses as the centres of the local charts of the decision variables.

:func:`reference_guess` interpolates position and attitude separately with the smoothstep
``σ(s) = 10s³ − 15s⁴ + 6s⁵`` (zero velocity and acceleration at both ends):
``p(t) = p_0 + σ (p_f − p_0)``, ``R(t) = R_0 exp(σ [r])`` with ``r = log(R_0ᵀ R_f)`` (plus
``2π k`` turns about the same axis if asked), so the body twist is ``ω = σ̇ r``,
``v = Rᵀ ṗ`` exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavpin import lie

from .problem import OCProblem, yaw_pitch_rotation


@dataclass(frozen=True)
class Guess:
    """Node trajectories: times (N+1,), poses (N+1,4,4), twists (N+1,6), speeds (N+1,n), and
    optionally joint positions and rates (N+1,m) [rad or m, rad/s or m/s] (``None``: the
    transcription interpolates the boundary joint positions linearly)."""

    times: np.ndarray
    poses: np.ndarray
    twists: np.ndarray
    speeds: np.ndarray
    label: str = "reference"
    joint_positions: np.ndarray | None = None
    joint_rates: np.ndarray | None = None

    @property
    def N(self) -> int:
        return len(self.times) - 1


def _smoothstep(s):
    return 10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4)


def reference_guess(problem: OCProblem, N: int, *, extra_turns: int = 0,
                    via_offset=(0.0, 0.0, 0.0), label: str = "reference") -> Guess:
    """Smooth hover-to-target guess at ``N + 1`` nodes (see module docstring).

    ``extra_turns`` adds ``2π·extra_turns`` to the rotation angle about the same axis (a guess in
    another homotopy class of the attitude path); ``via_offset`` [m] bends the path by
    ``4 s (1 − s) · via_offset`` (zero at both ends).
    """
    tf = problem.duration
    t = np.linspace(0.0, tf, N + 1)
    s = t / tf
    sig, dsig = _smoothstep(s)
    dsig = dsig / tf
    T0, Tf = problem.initial.pose, problem.final.pose
    R0, p0 = T0[:3, :3], T0[:3, 3]
    Rf, pf = Tf[:3, :3], Tf[:3, 3]
    r = lie.log3(R0.T @ Rf)
    angle = np.linalg.norm(r)
    if extra_turns:
        axis = r / angle if angle > 1e-12 else np.array([0.0, 0.0, 1.0])
        r = axis * (angle + 2 * np.pi * extra_turns)
    off = np.asarray(via_offset, dtype=float)
    bump, dbump = 4 * s * (1 - s), (4 - 8 * s) / tf
    poses = np.empty((N + 1, 4, 4))
    twists = np.empty((N + 1, 6))
    for k in range(N + 1):
        R = R0 @ lie.exp3(sig[k] * r)
        p = p0 + sig[k] * (pf - p0) + bump[k] * off
        pdot = dsig[k] * (pf - p0) + dbump[k] * off
        poses[k] = lie.se3(R, p)
        twists[k] = np.concatenate([dsig[k] * r, R.T @ pdot])
    # rotor speeds: linear blend of the two boundary values
    speeds = (1 - s)[:, None] * problem.initial.speeds[None, :] + s[:, None] * problem.final.speeds[None, :]
    return Guess(t, poses, twists, speeds, label)


def perturbed_guesses(problem: OCProblem, N: int, count: int, seed: int = 0) -> list[Guess]:
    """``count`` guesses for the initial-guess study (thesis §4.3.2), seeded.

    The first is :func:`reference_guess`; the others bend the path through random via offsets
    (uniform in a ±5 m box) and, for every third one, add a full turn (``±2π``) of the attitude
    path, so that some guesses lie in another homotopy class of the rotation.
    """
    rng = np.random.default_rng(seed)
    out = [reference_guess(problem, N, label="reference")]
    for i in range(1, count):
        off = rng.uniform(-5.0, 5.0, size=3)
        turns = 0 if i % 3 else (1 if (i // 3) % 2 else -1)
        out.append(reference_guess(problem, N, extra_turns=turns, via_offset=off,
                                   label=f"via ({off[0]:+.1f},{off[1]:+.1f},{off[2]:+.1f}) m, "
                                         f"{turns:+d} turn"))
    return out


def flat_guess(problem: OCProblem, N: int, label: str = "flat", positions=None) -> Guess:
    """Dynamically consistent guess from differential flatness (multirotor thrusting along ``z_b``).

    Position ``p(t) = p_0 + σ(t)(p_f − p_0)`` and yaw ``ψ(t) = ψ_0 + σ(t)(ψ_f − ψ_0)`` as in
    :func:`reference_guess`; the attitude makes the body ``z`` axis carry the thrust
    ``f = m (p̈ − g)`` (``x_b`` in the vertical plane of yaw ``ψ``), the body twist follows from
    ``Rᵀ ṗ`` and the attitude rates, and the rotor speeds from ``K θ̇² = (I ω̇ + ω × I ω, 0, 0, ‖f‖)``
    (least squares, clipped at zero). Falls back to :func:`reference_guess` when the allocation
    matrix produces force along ``x_b`` or ``y_b`` or the thrust would point down.

    ``positions``: ``(p, ṗ, p̈)`` at the nodes, each (N+1, 3) in ``{s}`` [m, m/s, m/s²], instead of
    the smoothstep line (the scene-aware guess, :mod:`optimal_control.scene_guess`).
    """
    plant = problem.plant
    K = plant.K
    if np.any(np.abs(K[3:5]) > 1e-12 * np.abs(K).max()) or np.any(np.abs(plant.com) > 1e-12):
        return reference_guess(problem, N)
    tf = problem.duration
    t = np.linspace(0.0, tf, N + 1)
    s = t / tf
    sig = 10 * s**3 - 15 * s**4 + 6 * s**5
    dsig = (30 * s**2 - 60 * s**3 + 30 * s**4) / tf
    ddsig = (60 * s - 180 * s**2 + 120 * s**3) / tf**2
    T0, Tf = problem.initial.pose, problem.final.pose
    p0, pf = T0[:3, 3], Tf[:3, 3]
    psi0 = np.arctan2(T0[1, 0], T0[0, 0])
    r = lie.log3(T0[:3, :3].T @ Tf[:3, :3])
    if abs(r[0]) > 1e-12 or abs(r[1]) > 1e-12 or abs(T0[2, 2] - 1) > 1e-12:
        return reference_guess(problem, N)  # boundary attitudes not level: no yaw-only path
    dpsi = r[2]
    g = plant.gravity_world
    # vectorised over the nodes (a planner calls this before every solve: ~1 ms at N = 50)
    if positions is None:
        ps = p0[None, :] + sig[:, None] * (pf - p0)[None, :]
        pdot = dsig[:, None] * (pf - p0)[None, :]
        pddot = ddsig[:, None] * (pf - p0)[None, :]
    else:
        ps, pdot, pddot = (np.array(a, dtype=float) for a in positions)
    f = plant.mass * (pddot - g[None, :])  # thrust vectors in {s}
    if np.any(f[:, 2] <= 0):
        return reference_guess(problem, N)
    thrust = np.linalg.norm(f, axis=1)
    zb = f / thrust[:, None]
    psi = psi0 + sig * dpsi
    xc = np.stack([np.cos(psi), np.sin(psi), np.zeros_like(psi)], axis=1)
    yb = np.cross(zb, xc)
    yb /= np.linalg.norm(yb, axis=1)[:, None]
    xb = np.cross(yb, zb)
    Rs = np.stack([xb, yb, zb], axis=2)  # columns x_b, y_b, z_b
    Rs[0], Rs[N] = T0[:3, :3], Tf[:3, :3]
    ps[0], ps[N] = p0, pf
    poses = np.zeros((N + 1, 4, 4))
    poses[:, :3, :3], poses[:, :3, 3], poses[:, 3, 3] = Rs, ps, 1.0
    h = tf / N
    omega = np.zeros((N + 1, 3))  # central differences of the attitude: ω ≈ log(R_{k-1}ᵀ R_{k+1}) / 2h
    omega[1:N] = lie.log3_batch(np.einsum("kji,kjl->kil", Rs[:N - 1], Rs[2:])) / (2 * h)
    domega = np.gradient(omega, h, axis=0)
    I = plant.G_b[:3, :3]
    tau = domega @ I.T + np.cross(omega, omega @ I.T)
    Kr = np.vstack([K[0:3], K[5:6]])
    u = np.concatenate([tau, thrust[:, None]], axis=1) @ np.linalg.pinv(Kr).T  # least-norm θ̇²
    speeds = np.sqrt(np.clip(u, 0.0, None))
    twists = np.concatenate([omega, np.einsum("kji,kj->ki", Rs, pdot)], axis=1)  # (ω, Rᵀ ṗ)
    speeds[0], speeds[N] = problem.initial.speeds, problem.final.speeds
    twists[0], twists[N] = problem.initial.twist, problem.final.twist
    return Guess(t, poses, twists, np.clip(speeds, problem.speed_min, problem.speed_max), label)


def hermite_guess(problem: OCProblem, N: int, label: str = "hermite") -> Guess:
    """Guess for boundary states that move (a trimmed flight at one end): :func:`reference_guess`
    (attitudes, rotor speeds) with the position on the cubic Hermite curve between the boundary
    positions and world velocities ``R V_b[3:6]``, so that it starts and ends with the boundary
    velocities; body velocities ``Rᵀ ṗ``."""
    g = reference_guess(problem, N, label=label)
    tf = problem.duration
    s = g.times / tf
    T0, Tf = problem.initial.pose, problem.final.pose
    p0, pf = T0[:3, 3], Tf[:3, 3]
    v0, vf = T0[:3, :3] @ problem.initial.twist[3:6], Tf[:3, :3] @ problem.final.twist[3:6]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = (6 * s**2 - 6 * s) / tf, 3 * s**2 - 4 * s + 1, (-6 * s**2 + 6 * s) / tf, 3 * s**2 - 2 * s
    P = h00[:, None] * p0 + (h10 * tf)[:, None] * v0 + h01[:, None] * pf + (h11 * tf)[:, None] * vf
    Pd = d00[:, None] * p0 + d10[:, None] * v0 + d01[:, None] * pf + d11[:, None] * vf
    poses, twists = g.poses.copy(), g.twists.copy()
    poses[:, :3, 3] = P
    poses[0], poses[N] = T0, Tf
    twists[:, 3:6] = np.einsum("kji,kj->ki", poses[:, :3, :3], Pd)  # Rᵀ ṗ
    return Guess(g.times, poses, twists, g.speeds, label)


def _yaw_pitch_roll(R: np.ndarray) -> tuple[float, float, float]:
    """``(ψ, θ, φ)`` of ``R = Rot(z, ψ) Rot(y, θ) Rot(x, φ)`` [rad]."""
    return (float(np.arctan2(R[1, 0], R[0, 0])), float(np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))),
            float(np.arctan2(R[2, 1], R[2, 2])))


def trim_sequence_guess(problem: OCProblem, N: int, label: str = "trim-sequence",
                        pitch_weight: float = 10.0, smooth_weight: float = 1.0) -> Guess:
    """Nearly dynamically consistent guess through a sequence of quasi-steady trims (a VTOL
    transition: hover to level flight and back).

    The world velocity blends the boundary velocities ``v_0 = R_0 v_b(0)`` and ``v_f`` with the
    smoothstep ``σ`` of :func:`reference_guess`, ``v(t) = v_0 + σ (v_f − v_0)``; the position is
    its integral (plus ``σ`` times whatever is left to reach the final position). At every node the
    body keeps zero roll and the yaw blended between the boundaries; its pitch ``θ``, the joint
    positions and the rotor speeds solve the *accelerated trim*: with the body twist
    ``(0, Rᵀ v)``, joints at rest, the hybrid dynamics (:meth:`Plant.hybrid`) give
    ``V̇_b = (0, Rᵀ a)``, ``a = v̇`` (6 equations), of least ``Σ (κ θ̇²)²`` (normalised) plus
    ``pitch_weight · (θ − θ_ref)²`` (``θ_ref`` the blend of the boundary pitches) plus
    ``smooth_weight`` times the squared step from the previous node's (pitch, joints, scaled
    speeds) (one continuous branch of trims, not a jump between branches), within the joint
    and speed bounds and — when the problem asks — the wing stall rows of the transcription. The
    nodes are solved in two chains, each node from its neighbour: forward from the initial state to
    the middle, backward from the final state to the middle, so that each boundary's own family of
    trims is followed away from it (one chain from the start drifted onto an asymmetric branch —
    a left wing up, a right one down, which the trims barely distinguish — and then stepped by
    0.6 rad into the final trim). Angular velocities and joint rates are central
    differences of the nodes; the end nodes are the problem's boundary states. Falls back to
    :func:`hermite_guess` for a plant without joints, or boundary attitudes with roll.
    """
    import casadi as ca

    plant = problem.plant
    T0, Tf = problem.initial.pose, problem.final.pose
    psi0, th0, phi0 = _yaw_pitch_roll(T0[:3, :3])
    psif, thf, phif = _yaw_pitch_roll(Tf[:3, :3])
    if plant.rigid or plant.n_joints == 0 or abs(phi0) > 1e-9 or abs(phif) > 1e-9:
        return hermite_guess(problem, N, label=label)
    m, n = plant.n_joints, plant.n_rotors
    tf = problem.duration
    t = np.linspace(0.0, tf, N + 1)
    s = t / tf
    sig, dsig = _smoothstep(s)
    ddsig = 60 * s - 180 * s**2 + 120 * s**3
    isig = 2.5 * s**4 - 3 * s**5 + s**6  # ∫_0^s σ
    p0, pf = T0[:3, 3], Tf[:3, 3]
    v0, vf = T0[:3, :3] @ problem.initial.twist[3:6], Tf[:3, :3] @ problem.final.twist[3:6]
    corr = pf - (p0 + tf * v0 + 0.5 * tf * (vf - v0))
    P = p0 + t[:, None] * v0 + (tf * isig)[:, None] * (vf - v0) + sig[:, None] * corr
    Vs = v0 + sig[:, None] * (vf - v0) + (dsig / tf)[:, None] * corr
    As = (dsig / tf)[:, None] * (vf - v0) + (ddsig / tf**2)[:, None] * corr
    dpsi = np.angle(np.exp(1j * (psif - psi0)))
    psi = psi0 + sig * dpsi
    pitch_ref = th0 + sig * (thf - th0)

    # the accelerated trim at one node, parametric in (v, a, ψ, θ_ref)
    sc = float(np.max(plant.speed_max))
    th_s, x_j, w = ca.SX.sym("pitch"), ca.SX.sym("theta", m), ca.SX.sym("w", n)
    par = ca.SX.sym("par", 8 + 1 + m + n)  # (v, a, ψ, θ_ref, previous node's z)
    cps, sps, cth, sth = ca.cos(par[6]), ca.sin(par[6]), ca.cos(th_s), ca.sin(th_s)
    Rz = ca.vertcat(ca.horzcat(cps, -sps, 0), ca.horzcat(sps, cps, 0), ca.horzcat(0, 0, 1))
    Ry = ca.vertcat(ca.horzcat(cth, 0, sth), ca.horzcat(0, 1, 0), ca.horzcat(-sth, 0, cth))
    R = Rz @ Ry
    V_b = ca.vertcat(ca.DM.zeros(3), R.T @ par[0:3])
    zero_m = ca.DM.zeros(m)
    Vd, _ = plant.hybrid(R, V_b, x_j, zero_m, sc * w, zero_m, p_sb=ca.DM.zeros(3))
    g = [Vd - ca.vertcat(ca.DM.zeros(3), R.T @ par[3:6])]
    lbg, ubg = [np.zeros(6)], [np.zeros(6)]
    if problem.wing_stall_limits and plant.aero and plant.vehicle.wings:
        for wing, va in zip(plant.vehicle.wings, plant.wing_airflow(R, ca.DM.zeros(3), V_b, x_j, zero_m)):
            a_s = wing.aero.get("alpha_stall") if hasattr(wing.aero, "get") else None
            if a_s is None:
                continue
            ta = float(np.tan(a_s))
            g.append(ca.vertcat(-va[2] - ta * va[0], va[2] - ta * va[0]))
            lbg.append(np.full(2, -np.inf))
            ubg.append(np.full(2, problem.stall_free_speed))
    kap = ca.DM(plant.drag_torque / max(plant.drag_torque.max(), 1e-300))
    x = ca.vertcat(th_s, x_j, w)
    f = ca.sumsqr(kap * w * w) + pitch_weight * (th_s - par[7]) ** 2 + smooth_weight * ca.sumsqr(x - par[8:])
    solver = ca.nlpsol("trim_node", "ipopt", {"x": x, "p": par, "f": f, "g": ca.vertcat(*g)},
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10,
                                                       "max_iter": 200}})
    lbx = np.concatenate([[-np.pi / 2], [j.lower for j in plant.joints], problem.speed_min / sc])
    ubx = np.concatenate([[np.pi / 2], [j.upper for j in plant.joints], problem.speed_max / sc])
    Z = np.empty((N + 1, 1 + m + n))
    failed = 0
    # two chains that meet in the middle: from the start forward, from the end backward, so that
    # each boundary's own branch of trims is followed away from it
    for b, nodes in ((problem.initial, range(0, N // 2 + 1)), (problem.final, range(N, N // 2, -1))):
        z = np.clip(np.concatenate([[_yaw_pitch_roll(b.pose[:3, :3])[1]], b.joint_positions,
                                    b.speeds / sc]), lbx, ubx)
        for k in nodes:
            sol = solver(x0=z, p=np.concatenate([Vs[k], As[k], [psi[k], pitch_ref[k]], z]), lbx=lbx, ubx=ubx,
                         lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
            failed += not solver.stats()["success"]
            z = np.asarray(sol["x"]).ravel()
            Z[k] = z
    Rs = np.array([yaw_pitch_rotation(psi[k], Z[k, 0]) for k in range(N + 1)])
    Rs[0], Rs[N] = T0[:3, :3], Tf[:3, :3]
    poses = np.zeros((N + 1, 4, 4))
    poses[:, :3, :3], poses[:, :3, 3], poses[:, 3, 3] = Rs, P, 1.0
    poses[0], poses[N] = T0, Tf
    h = tf / N
    omega = np.zeros((N + 1, 3))
    omega[1:N] = lie.log3_batch(np.einsum("kji,kjl->kil", Rs[:N - 1], Rs[2:])) / (2 * h)
    twists = np.concatenate([omega, np.einsum("kji,kj->ki", Rs, Vs)], axis=1)
    theta = Z[:, 1:1 + m].copy()
    theta[0], theta[N] = problem.initial.joint_positions, problem.final.joint_positions
    speeds = sc * Z[:, 1 + m:]
    speeds[0], speeds[N] = problem.initial.speeds, problem.final.speeds
    twists[0], twists[N] = problem.initial.twist, problem.final.twist
    theta_dot = np.gradient(theta, h, axis=0)
    theta_dot[0], theta_dot[N] = problem.initial.joint_rates, problem.final.joint_rates
    tag = label if not failed else f"{label} ({failed} of {N + 1} node trims not converged)"
    return Guess(t, poses, twists, np.clip(speeds, problem.speed_min, problem.speed_max), tag,
                 joint_positions=theta, joint_rates=theta_dot)
