"""Real-time iterations: Gauss–Newton SQP on the Lie-group shooting model, condensed, warm-started.

The receding-horizon problem of :mod:`optimal_control.mpc` on ``N`` intervals of ``h`` [s]::

    min  Σ_k ‖r_k(x_k, u_k)‖² + ‖r_N(x_N)‖²
    s.t. x_0 = x̂,   x_{k+1} = F(x_k, u_k),   w_min ≤ u_k^w ≤ w_max

(joint positions and rates are held by their tracking residuals, not by constraints)

``F`` is the planner's own interval map (:class:`~optimal_control.transcriptions.shooting.MultipleShooting`,
SO(3) × R³ with the Cayley map, one RK4 step per interval (Butcher's RK5 on request), the
plant's closed-form tree dynamics with rotors, wings, body drag and wind) with one change of
controls: the rotor part of ``u_k`` is the
scaled rotor speed at the *next* node, ``w_{k+1}`` (the speeds are linear in time between nodes,
``ẇ = (u^w − w)/h``), so the rotor-speed bounds are simple bounds on the controls. A constant
acceleration ``a_d`` [m/s²] in ``{s}`` (an estimated disturbance: model error, wind) is added to
the body's linear acceleration.

**One iteration** (:meth:`RTI.linearise`, :meth:`RTI.condense`, then the QP and the step, as
:class:`optimal_control.mpc.MPCController` runs them), at the current iterate (node poses
``T_k``, twists, joint states and speeds, controls):

1. every stage is linearised in the tangent chart at its own node (``ξ_k = 0``: ``R = R_k cay(r)``,
   ``p = p_k + s``) — ``A_k = ∂F/∂x``, ``B_k = ∂F/∂u``, the gap ``c_k = F(x_k, u_k) ⊖ x_{k+1}`` and
   the residuals with their Jacobians — by one call of a compiled function mapped over the stages;
2. the states are eliminated (condensing): ``Δx_{k+1} = A_k Δx_k + B_k Δu_k + c_k``, ``Δx_0 = 0``
   (node 0 is set to the measured state before the iteration);
3. the Gauss–Newton QP ``min ½ ΔUᵀ (MᵀM) ΔU + (Mᵀ m)ᵀ ΔU`` with ``M`` the residual Jacobian with
   respect to all controls (the Hessian ``JᵀJ``: exact for the squared residuals, without their
   second derivatives and without the constraints' curvature) is solved under the bounds
   (:mod:`optimal_control.boxqp`, warm-started from the previous active set);
4. the full step is taken on the group: ``R_k ← R_k cay(Δr_k)``, ``p_k ← p_k + Δs_k``, the rest
   additively.

The residuals (weights :class:`Weights`, square roots of costs per second, scaled by ``√h``): the
position error ``p − p_ref`` [m] in ``{s}``, the attitude error ``cay⁻¹(R_refᵀ R)`` (≈ the rotation
vector), the twist error ``V − V_ref`` in ``{b}``, the joint and rotor-speed errors, the rotor
torques or thrusts relative to hover (``(κ_i/κ̄) w_i²``: the thesis's minimum-torque objective,
eq. 4.1.1, as a sum of squares), the rotor-speed rates and the joint controls; the terminal node
has the state errors with their own weights.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from mavpin import lie

from .transcriptions.shooting import _NP, MultipleShooting


@dataclass(frozen=True)
class Weights:
    """Square roots of the running costs per second (terminal: of the terminal costs), each per
    unit of its error: position [1/m], attitude [1/rad], angular velocity [s/rad], linear velocity
    [s/m], joint position and rate, rotor speed relative to the hover speed, rotor torque relative
    to hover, rotor-speed rate [s], joint control; ``terminal`` multiplies the state weights at the
    last node (a cost, not a rate: it is not scaled by ``h``)."""

    position: float = 8.0
    attitude: float = 4.0
    angular_velocity: float = 0.4
    velocity: float = 2.0
    joint: float = 2.0
    joint_rate: float = 0.4
    rotor_speed: float = 0.3  # at the terminal node (the running cost weighs the speeds by their torque)
    torque: float = 0.3
    speed_rate: float = 0.05
    joint_control: float = 0.1
    terminal: float = 2.0


class _StageModel(MultipleShooting):
    """The planner's shooting step with the MPC's two changes (module docstring); builds no NLP."""

    def __init__(self, plant, N, objective, integrator):
        self._a_dist = ca.SX.sym("a_dist", 3)
        super().__init__(plant, N, objective, compiled=False, solver="ipopt", integrator=integrator, steps=1)

    def _build(self):
        return None

    def stage_rates(self, R, p, V, z, u, t):
        """The planner's stage rates plus the estimated disturbance acceleration ``a_dist``
        (world frame, a parameter of the stage; added outside the rates function that the
        planner traces once, which takes no parameters)."""
        Vd, zd, Lj = super().stage_rates(R, p, V, z, u, t)
        return Vd + ca.vertcat(ca.DM.zeros(3), R.T @ self._a_dist), zd, Lj


def _chart_params(Rk, pk, Rk1, pk1, tk):
    """Stage parameters of the SO(3) × R³ step (``MultipleShooting._step_so3xr3_cayley``)."""
    return ca.vertcat(ca.vec(Rk), ca.vec(Rk1.T @ Rk), pk - pk1, tk, pk)


class RTI:
    """Functions and workspace of the real-time iterations for one plant, ``N`` and ``h`` (module
    docstring). Node layout ``g = (vec R (9, column-major), p (3), V (6), z)``, ``z = (θ, θ̇, w)``."""

    def __init__(self, plant, objective, N: int, h: float, weights: Weights = Weights(),
                 integrator: str = "so3xr3-cayley-rk4"):
        if objective.name not in ("min_torque", "min_thrust2"):
            raise ValueError(f"objective {objective.name!r}: the Gauss–Newton residuals carry the rotor torques or "
                             "thrusts (a sum of squares); use 'min_torque' or 'min_thrust2'")
        if integrator not in ("so3xr3-cayley-rk4", "so3xr3-cayley-rk5"):
            raise ValueError(f"integrator {integrator!r}: the real-time iterations step on SO(3) x R3 "
                             "('so3xr3-cayley-rk4' or 'so3xr3-cayley-rk5', one step per interval)")
        self.plant, self.N, self.h = plant, int(N), float(h)
        self.integrator = integrator
        self.model = _StageModel(plant, N, objective, integrator)
        m, n = plant.n_joints, plant.n_rotors
        self.m, self.n = m, n
        self.nz = 2 * m + n
        self.nx = 12 + self.nz
        self.nu = n + m
        self.ng = 18 + self.nz
        self.weights = weights
        self.speed_scale = self.model.speed_scale
        if plant.joints and not self.model.acceleration_control:
            raise ValueError(f"plant {plant.name!r}: joints driven by {plant.actuation!r}; the real-time iterations "
                             "command joint accelerations (actuation 'acceleration' or 'servo')")
        kappa = np.asarray(plant.drag_torque if objective.name != "min_thrust2" else plant.thrust, dtype=float)
        self.torque_scale = kappa / max(float(np.mean(kappa)), 1e-300)
        self._build_functions()

    # -- symbolic ----------------------------------------------------------------------
    def _residuals(self, R, p, V, z, ref, W, running: bool, u=None, h=None):
        """Weighted residuals at a node (SX). ``ref`` the node's reference ``g``; ``W`` the weights
        vector (:meth:`weight_vector`)."""
        m, n = self.m, self.n
        Rr, pr, Vr, zr = ca.reshape(ref[0:9], 3, 3), ref[9:12], ref[12:18], ref[18:18 + self.nz]
        e = ca.vertcat(p - pr, lie.cayley3_inv(Rr.T @ R), V - Vr, z - zr)
        if not running:
            return W[0:12 + self.nz] * e
        w_ = z[2 * m:2 * m + n]
        tq = ca.DM(self.torque_scale) * w_ * w_
        wdot = (u[0:n] - w_) / h
        return W * ca.vertcat(e[0:12 + 2 * m], tq, wdot, u[n:n + m])  # the speeds by their torque only

    def weight_vector(self, running: bool) -> np.ndarray:
        """Weights of the residuals (:meth:`_residuals` order), unscaled by ``h``."""
        W, m, n = self.weights, self.m, self.n
        state = np.concatenate([np.full(3, W.position), np.full(3, W.attitude), np.full(3, W.angular_velocity),
                                np.full(3, W.velocity), np.full(m, W.joint), np.full(m, W.joint_rate),
                                np.full(n, W.rotor_speed)])
        if not running:
            return W.terminal * state
        return np.concatenate([state[:12 + 2 * m], np.full(n, W.torque), np.full(n, W.speed_rate), np.full(m, W.joint_control)])

    def _build_functions(self):
        nx, nu, nz, ng, m, n = self.nx, self.nu, self.nz, self.ng, self.m, self.n
        M = self.model
        # node k as stored, g = (vec R_k, p_k, V, z); the derivatives are taken with respect to the
        # chart state x = (ξ, V, z) about it and evaluated at ξ = 0
        cR, cp = ca.SX.sym("R", 9), ca.SX.sym("p", 3)
        xi, V, z = ca.SX.sym("xi", 6), ca.SX.sym("V", 6), ca.SX.sym("z", nz)
        g, x = ca.vertcat(cR, cp, V, z), ca.vertcat(xi, V, z)
        g1 = ca.SX.sym("g1", ng)  # node k + 1
        u = ca.SX.sym("u", nu)
        tk, h = ca.SX.sym("t"), ca.SX.sym("h")
        ref = ca.SX.sym("ref", ng)
        nr = self.nr = 12 + 2 * m + 2 * n + m
        W = ca.SX.sym("W", nr)
        Rk, pk = ca.reshape(cR, 3, 3), cp
        Rk1, pk1, Vk1, zk1 = ca.reshape(g1[0:9], 3, 3), g1[9:12], g1[12:18], g1[18:ng]
        w_ = z[2 * m:2 * m + n]
        uu = ca.vertcat((u[0:n] - w_) / h, u[n:nu])
        xi_n, V_n, z_n, _ = M._step_so3xr3_cayley(xi, V, z, uu, _chart_params(Rk, pk, Rk1, pk1, tk), h / M.steps)
        # the speeds are linear in time and end at the control: w_{k+1} = u^w exactly (the step gives
        # it to rounding)
        z_n = ca.vertcat(z_n[0:2 * m], u[0:n])
        gap = ca.vertcat(xi_n, V_n - Vk1, z_n - zk1)
        r = self._residuals(Rk @ lie.cayley3(xi[0:3]), pk + xi[3:6], V, z, ref, W, True, u, h)
        d = ca.densify

        def at_node(*exprs):  # ξ = 0: the linearisation point is the node itself
            return [d(e) for e in ca.substitute(list(exprs), [xi], [ca.DM.zeros(6)])]

        self.stage = ca.Function("rti_stage", [g, g1, u, tk, h, M._a_dist, ref, W],
                                 at_node(gap, ca.jacobian(gap, x), ca.jacobian(gap, u), r, ca.jacobian(r, x),
                                         ca.jacobian(r, u)),
                                 ["g", "g1", "u", "t", "h", "a", "ref", "W"],
                                 ["gap", "A", "B", "r", "Jx", "Ju"])
        WN = ca.SX.sym("W", 12 + nz)
        rN = self._residuals(Rk @ lie.cayley3(xi[0:3]), pk + xi[3:6], V, z, ref, WN, False)
        self.terminal = ca.Function("rti_terminal", [g, ref, WN], at_node(rN, ca.jacobian(rN, x)),
                                    ["g", "ref", "W"], ["r", "J"])
        # the joint torques [N·m or N] that give the commanded joint accelerations at a node (the
        # hybrid dynamics, thesis eq. 3.1.12): what a controller sends to the joints' motors
        if m:
            th, thd = z[0:m], z[m:2 * m]
            spin = {"rotor_accelerations": self.speed_scale * uu[0:n]} if self.plant.spinning_rotors else {}
            _, tau = self.plant.hybrid(Rk @ lie.cayley3(xi[0:3]), V, th, thd, self.speed_scale * w_,
                                       ca.DM(M.tau_scale) * u[n:nu], p_sb=pk + xi[3:6], t=tk, **spin)
        else:
            tau = ca.DM.zeros(0)
        self.torques = ca.Function("rti_torques", [g, u, tk, h], at_node(tau), ["g", "u", "t", "h"], ["tau"])

    # -- numeric ---------------------------------------------------------------------
    def functions(self) -> list[ca.Function]:
        """The stage linearisation mapped over the ``N`` stages and the terminal residuals (dense
        outputs): what is compiled."""
        return [self.stage.map(f"rti_lin_N{self.N}", "serial", self.N, [], []), self.terminal, self.torques]

    def load(self, compiled=True) -> str:
        """Make the numeric functions: compiled to C once per plant, ``N`` and code (cached like
        the planner's stage code, :mod:`optimal_control.compiled`), or CasADi's interpreter when
        ``compiled`` is false or no C compiler is found. Returns what was loaded."""
        from .compiled import CompilerUnavailable, code_key, compile_object, default_flags

        fns = self.functions()
        status = "interpreted"
        if compiled:
            flags = tuple(default_flags())
            label = "rti_{}_{}_N{}".format("".join(ch if ch.isalnum() else "_" for ch in self.plant.name),
                                           self.integrator.rsplit("-", 1)[-1], self.N)
            try:
                key = code_key([f.serialize() for f in fns], flags)
                _, ext = compile_object(lambda: fns, label, flags, background=False, key=key,
                                        names=[f.name() for f in fns])
                fns = [ext[f.name()] for f in fns]
                status = f"compiled ({' '.join(flags)})"
            except CompilerUnavailable as exc:
                status = f"interpreted ({exc})"
        self.code = status
        self._bind(*fns)
        return status

    def _bind(self, lin, term, torques):
        """Numpy buffers bound to the functions' inputs and outputs (no conversion per call): the
        constant inputs (``h``, weights) once, the time and disturbance per call, the iterate's own
        arrays (nodes, controls, reference) rebound per call (:meth:`linearise`)."""
        N, nx, nu, ng, nz = self.N, self.nx, self.nu, self.ng, self.nz
        nr = self.nr
        self._t = np.zeros(N)
        self._h = np.full(N, self.h)
        self._a = np.zeros((N, 3))
        self._W = np.tile(self.weight_vector(True) * np.sqrt(self.h), (N, 1))
        self._out = [np.zeros(lin.nnz_out(i)) for i in range(lin.n_out())]
        self._lin_buf, self._lin = lin.buffer()
        for i, a in ((3, self._t), (4, self._h), (5, self._a), (7, self._W)):
            self._lin_buf.set_arg(i, memoryview(a.reshape(-1)))
        for i, a in enumerate(self._out):
            self._lin_buf.set_res(i, memoryview(a))
        self._wt = self.weight_vector(False)
        self._tout = [np.zeros(term.nnz_out(i)) for i in range(term.n_out())]
        self._torques = torques
        self._term_buf, self._term = term.buffer()
        self._term_buf.set_arg(2, memoryview(self._wt))
        for i, a in enumerate(self._tout):
            self._term_buf.set_res(i, memoryview(a))
        self._bound = ()
        # condensing buffers (:meth:`condense`): Y_k = [Z_{k+1}; S_k], both (nx+1) × (1 + N·nu); S_k
        # = ∂[Δx_k; 1]/∂[1; ΔU] (its last row e_0ᵀ, the constant 1 of the free response; S_0 = [0; e_0ᵀ];
        # its columns right of B_{k-1} stay 0), Z_k the backward sensitivity of the stages k..N's
        # cost gradient (only the columns that the Hessian's lower triangle needs are kept)
        na, C = nx + 1, 1 + N * nu
        self._Y = np.zeros((N + 1, 2 * na, C))
        self._Y[:, -1, 0] = 1.0
        self._Hc = np.zeros((C, C))
        self._Ab = np.zeros((N, nx, na))  # [A_k c_k]
        self._Lz = np.zeros((N, na, 2 * na))  # [Ã_kᵀ Q̃_k]: Ã_k = [[A_k, c_k], [0, 1]]
        self._Lz[:, nx, nx] = 1.0
        self._Lr = np.zeros((N, nu, 2 * na))  # [B̃_kᵀ S̃_k], B̃_k = [B_k; 0]
        self._Jt = np.zeros((N, nr, na + nu))  # [J_x r J_u] per stage
        self._JNt = np.zeros((12 + nz, na))  # [J_N r_N]
        Y, Hc, col = self._Y, self._Hc, lambda k: 1 + k * nu
        self._views = dict(
            fsrc=[Y[k][na:, :col(k)] for k in range(N)],
            fdst=[Y[k + 1][na:na + nx, :col(k)] for k in range(N)],
            zsrc=[Y[k][:, :col(k)] for k in range(N)],
            zdst=[Y[k - 1][:na, :col(k)] if k else None for k in range(N)],
            rsrc=[Y[k][:, :col(k + 1)] for k in range(N)],
            rdst=[Hc[col(k):col(k + 1), :col(k + 1)] for k in range(N)])
        self._B_blocks = Y[1:, na:na + nx, 1:].reshape(N, nx, N, nu)  # S_{k+1}'s columns of Δu_k: B_k
        self._H = np.zeros((C, C))  # Hc (its lower block triangle) made symmetric
        self._L_blocks = Hc[1:, 1:].reshape(N, nu, N, nu)
        self._H_blocks = self._H[1:, 1:].reshape(N, nu, N, nu)
        self._diag = np.arange(N)
        self._tk = self.h * np.arange(N)

    def joint_torques(self, g, u, t) -> np.ndarray:
        """Joint torques (m,) that give the joint accelerations of control ``u`` at node ``g``
        (with the rotor accelerations of the interval, for a model whose rotors keep their spin)."""
        return np.asarray(self._torques(g, u, t, self.h)).ravel()

    def linearise(self, G, U, t0, a_dist, refs):
        """Evaluate the stage linearisations at the iterate ``G`` (N+1, ng), ``U`` (N, nu) with
        the reference ``refs`` (N+1, ng) (C-contiguous float arrays, read in place): returns
        ``(gap (N, nx), A (N, nx, nx), B (N, nx, nu), r (N, nr), Jx (N, nr, nx), Ju (N, nr, nu),
        rN, JN)`` (views of the output buffers, valid until the next call)."""
        N, nx, nu, nr = self.N, self.nx, self.nu, self.nr
        G, U, refs = (np.ascontiguousarray(a, dtype=float) for a in (G, U, refs))
        self._bound = (G, U, refs)  # the bound memory stays alive while the functions read it
        b = self._lin_buf
        b.set_arg(0, memoryview(G[:N].reshape(-1)))
        b.set_arg(1, memoryview(G[1:].reshape(-1)))
        b.set_arg(2, memoryview(U.reshape(-1)))
        b.set_arg(6, memoryview(refs[:N].reshape(-1)))
        np.add(self._tk, t0, out=self._t)
        self._a[:] = a_dist
        self._lin()
        o = self._out
        gap = o[0].reshape(N, nx)
        A = o[1].reshape(N, nx, nx).transpose(0, 2, 1)
        B = o[2].reshape(N, nu, nx).transpose(0, 2, 1)
        r = o[3].reshape(N, nr)
        Jx = o[4].reshape(N, nx, nr).transpose(0, 2, 1)
        Ju = o[5].reshape(N, nu, nr).transpose(0, 2, 1)
        tb = self._term_buf
        tb.set_arg(0, memoryview(G[N]))
        tb.set_arg(1, memoryview(refs[N]))
        self._term()
        rN = self._tout[0]
        JN = self._tout[1].reshape(nx, -1).T
        return gap, A, B, r, Jx, Ju, rN, JN

    def condense(self, gap, A, B, r, Jx, Ju, rN, JN):
        """``(H, g, step)``: the Gauss–Newton QP in the control steps ``ΔU`` (N·nu) and
        ``step(ΔU) -> Δx`` (N+1, nx), the state steps (``Δx_0 = 0``, module docstring).

        O(N²) condensing (the block-row form of Frison's and Andersson's condensing) on the
        state augmented with the constant 1, ``x̃ = [Δx; 1]``: forward, ``S_{k+1} = [A_k c_k] S_k``
        with ``B_k`` in the columns of ``Δu_k``; backward, with the stage's Gauss–Newton blocks
        ``[Q̃ S̃ᵀ; S̃ R] = [J_x r J_u]ᵀ[J_x r J_u]``, ``Z_N = Q̃_N S_N``, the rows of ``Δu_k``
        ``H_k = B_kᵀ Z_{k+1} + S̃_k S_k + R_k E_k`` (column 0: the gradient) and
        ``Z_k = Ã_kᵀ Z_{k+1} + Q̃_k S_k``, each on the columns left of ``Δu_{k+1}`` only; then the
        lower block triangle is mirrored. About a quarter of the products of the Gram matrix
        ``MᵀM`` of all residual rows that it replaced (1.5 against 2.6 ms at N = 50 on the 2-core
        VM), with two products per stage.

        (Eliminating the rotor speeds with the controls, which they follow exactly, and adding the
        rotor rows block-tridiagonally was measured on the Gram form: 6 % faster at N = 50, 40 %
        slower at N = 20, numpy's per-call cost outweighing the smaller products; not kept.)"""
        N, nx, nu = self.N, self.nx, self.nu
        na = nx + 1
        Y, Hc, Ab, Lz, Lr, Jt, JNt, v = self._Y, self._Hc, self._Ab, self._Lz, self._Lr, self._Jt, self._JNt, self._views
        Ab[:, :, :nx] = A
        Ab[:, :, nx] = gap
        self._B_blocks[self._diag, :, self._diag, :] = B
        for k in range(N):
            np.matmul(Ab[k], v["fsrc"][k], out=v["fdst"][k])
        Jt[:, :, :nx] = Jx
        Jt[:, :, nx] = r
        Jt[:, :, na:] = Ju
        G = np.matmul(Jt.transpose(0, 2, 1), Jt)  # (N, na+nu, na+nu): [Q̃ S̃ᵀ; S̃ R]
        Lz[:, :nx, :nx] = A.transpose(0, 2, 1)
        Lz[:, nx, :nx] = gap
        Lz[:, :, na:] = G[:, :na, :na]
        Lr[:, :, :nx] = B.transpose(0, 2, 1)
        Lr[:, :, na:] = G[:, na:, :na]
        JNt[:, :nx] = JN
        JNt[:, nx] = rN
        np.matmul(JNt.T @ JNt, Y[N][na:], out=Y[N - 1][:na])  # Z_N
        for k in range(N - 1, -1, -1):
            np.matmul(Lr[k], v["rsrc"][k], out=v["rdst"][k])
            if k:
                np.matmul(Lz[k], v["zsrc"][k], out=v["zdst"][k])
        d = self._diag
        self._L_blocks[d, :, d, :] += G[:, na:, na:]
        H = self._H  # the lower block triangle mirrored; the diagonal blocks (in both) once
        np.add(Hc, Hc.T, out=H)
        self._H_blocks[d, :, d, :] = self._L_blocks[d, :, d, :]
        return H[1:, 1:], H[1:, 0], self._state_step

    def _state_step(self, dU) -> np.ndarray:
        """``Δx`` (N+1, nx) of the control steps ``dU`` (N·nu): ``S_k [1; ΔU]``, as one product with
        the contiguous buffer (the rows of ``Z`` with it: cheaper than a strided product)."""
        na = self.nx + 1
        Y = self._Y
        e = np.empty(Y.shape[2])
        e[0] = 1.0
        e[1:] = dU
        return (Y.reshape(-1, e.size) @ e).reshape(self.N + 1, 2 * na)[:, na:na + self.nx]
