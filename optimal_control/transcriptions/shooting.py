"""Multiple shooting on the Lie group SE(3) × R⁶ × Rⁿ with Runge–Kutta–Munthe-Kaas steps.

Decision variables (stage-wise, ``x = (x_0, u_0, x_1, u_1, …, x_N)``, the layout fatrop needs):

* state ``x_k = (ξ_k, V_k, w_k)``: the pose in the tangent space of a chart centre ``T̄_k``,
  ``T_k = T̄_k exp([ξ_k])`` (``ξ = (r, s)``, thesis §2.3), the body twist ``V_k = (ω, v)`` in
  ``{b}``, and the scaled rotor speeds ``w_k = θ̇_k / θ̇_hover``;
* control ``u_k = ẇ`` on ``[t_k, t_{k+1}]``: rotor speeds are **piecewise linear** in time
  (continuous, their bounds hold on the whole horizon because they hold at the nodes).

The chart centres ``T̄_k`` are the poses of the initial guess (parameters of the NLP); since
``T̄_0 = T_0`` and ``T̄_N = T_f``, the pose boundary conditions are ``ξ_0 = ξ_N = 0``: the
initial state is fixed by simple bounds, the terminal state by equality rows ``x_N = x_f``
(see :mod:`optimal_control.stagewise`).

One step (gap constraint ``x_{k+1} = F(x_k, u_k)``) integrates ``Ṫ = T [V]``,
``V̇ = f(R, V, θ̇²)`` (thesis eq. 4.1.5–6) with the classical RK4 tableau in the Lie algebra
(RKMK4): stage poses ``T_k exp([Ω_i])``, increments ``dexp⁻¹_{−Ω}(V) ≈ V + ½[ad_Ω]V +
(1/12)[ad_Ω]²V`` (the next term of the series is of order 4, so the scheme is of order 4), and
``T_{k+1} = T_k exp([Ω])``. The new chart coordinates are ``ξ_{k+1} = log(T̄_{k+1}⁻¹ T_{k+1})``.

The running cost is integrated exactly for polynomial integrands up to degree 5 in time
(3-point Gauss–Legendre on each interval), which covers ``θ̇⁴`` objectives on linear speeds.
"""
from __future__ import annotations

import re

import casadi as ca
import numpy as np

from mavpin import lie

from ..guess import Guess
from ..problem import OCProblem
from ..compiled import CompilerUnavailable, compile_object, default_flags, link_library
from ..stagewise import oracle_functions, stage_functions
from .base import GL3_NODES, GL3_WEIGHTS, NLP, Transcription, Unpacked

_RK4_C = (0.0, 0.5, 0.5, 1.0)
_STAGE_KEYS = ("step", "jac", "cost", "lag", "lagp")
_NP = 21  # stage parameters: R̄_k (9), rotation (9) and translation (3) of T̄_{k+1}⁻¹ T̄_k


def dexp_inv_series(Omega, V):
    """``dexp⁻¹_{−Ω}(V) = V + ½ [ad_Ω] V + (1/12) [ad_Ω]² V + O(‖Ω‖⁴ ‖V‖)`` (body-twist form).

    For ``T(t) = T_k exp([Ω(t)])`` with body twist ``V``, ``Ω̇ = dexp⁻¹_{−Ω}(V)``.
    """
    adO = lie.ad(Omega)
    w1 = adO @ V
    return V + 0.5 * w1 + (adO @ w1) / 12.0


class MultipleShooting(Transcription):
    """Lie-group multiple shooting (see module docstring).

    ``steps`` RKMK4 steps per interval. ``solver`` (``"ipopt"`` or ``"fatrop"``) selects the
    oracle layout. ``compiled`` (default) compiles the per-stage functions to C once (cached on
    disk, flags ``compiler_flags``, default :func:`optimal_control.compiled.default_flags`) and
    links the N-specific NLP oracle into a library the solver is created from
    (:mod:`optimal_control.stagewise`, :mod:`optimal_control.compiled`); otherwise IPOPT gets
    the same block-wise exact derivatives as interpreted functions, and fatrop one expanded SX
    NLP (its CasADi interface takes no custom derivative functions).
    """

    name = "shooting"
    speed_interpolation = "linear"

    def __init__(self, plant, N, objective, steps: int = 1, compiled: bool = True,
                 solver: str = "ipopt", compiler_flags=None):
        self.steps = int(steps)
        self.compiled = bool(compiled)
        self.solver = solver
        self.compiler_flags = compiler_flags
        self.compile_status = "interpreted"
        super().__init__(plant, N, objective)

    # -- symbolic ------------------------------------------------------------------------
    def rates(self, R, V, w, u):
        """``(V̇, ẇ)`` at attitude ``R``, twist ``V``, scaled speeds ``w``, control ``u`` (SX).

        Rigid plant (thesis eq. 4.1.5): ``u = ẇ`` is the rotor-speed rate itself.
        """
        return self.plant.body_acceleration(R, V, (self.speed_scale * w) ** 2), u

    def stage_cost(self, w, u, h):
        """Running cost over one interval: exact for degree ≤ 5 in time on the linear speeds."""
        L = 0
        for tau, wt in zip(GL3_NODES, GL3_WEIGHTS):
            L = L + wt * self.running_cost(w + (tau * h) * u)
        return h * L

    def _stage_function(self) -> ca.Function:
        n = self.n
        x = ca.SX.sym("x", 12 + n)
        u = ca.SX.sym("u", n)
        pk = ca.SX.sym("pk", _NP)
        h = ca.SX.sym("h")
        xi, V, w = x[0:6], x[6:12], x[12:12 + n]
        w_start = w
        Rbar = ca.reshape(pk[0:9], 3, 3)
        dR = ca.reshape(pk[9:18], 3, 3)
        dT = ca.vertcat(ca.horzcat(dR, pk[18:21]), ca.DM([[0, 0, 0, 1]]))
        T = lie.exp6(xi)
        hs = h / self.steps
        for _ in range(self.steps):
            R0 = Rbar @ T[0:3, 0:3]
            Ks, As, Ws = [], [], []
            for i, c in enumerate(_RK4_C):
                if i == 0:
                    Om, Vi, wi = ca.SX.zeros(6), V, w
                else:
                    Om, Vi, wi = (c * hs) * Ks[-1], V + (c * hs) * As[-1], w + (c * hs) * Ws[-1]
                Ri = R0 if i == 0 else R0 @ lie.exp3(Om[0:3])
                a, wd = self.rates(Ri, Vi, wi, u)
                As.append(a)
                Ws.append(wd)
                Ks.append(Vi if i == 0 else dexp_inv_series(Om, Vi))
            Omega = hs / 6 * (Ks[0] + 2 * Ks[1] + 2 * Ks[2] + Ks[3])
            V = V + hs / 6 * (As[0] + 2 * As[1] + 2 * As[2] + As[3])
            w = w + hs / 6 * (Ws[0] + 2 * Ws[1] + 2 * Ws[2] + Ws[3])
            T = T @ lie.exp6(Omega)
        xi_next = lie.log6(dT @ T)
        x_next = ca.vertcat(xi_next, V, w)
        return ca.Function("shooting_stage", [x, u, pk, h], [x_next, self.stage_cost(w_start, u, h)],
                           ["x", "u", "p", "h"], ["x_next", "cost"])

    def _build(self) -> NLP:
        nx = 12 + self.n
        F = self._stage_function()
        self.stage = F
        label = "ms{}_{}".format(self.steps, re.sub(r"\W", "_", self.plant.name))
        fns = stage_functions(F, nx, self.n, label)
        if self.compiled:
            try:
                obj, ext = compile_object(fns, label, self.compiler_flags)
                stage = {k: ext[f"{label}_{k}"] for k in _STAGE_KEYS}
                a = oracle_functions(stage, self.N, nx, self.n, _NP, self.hover_rate, self.solver)
                lib = link_library(list(a.functions.values()), f"{label}_{self.solver}_N{self.N}", [obj])
                self.compile_status = f"compiled ({' '.join(self.compiler_flags or default_flags())}): {lib.name}"
                return NLP(x=a.x, p=a.p, f=a.f, g=a.g, lbg=a.lbg, ubg=a.ubg, J=a.J, equality=a.equality,
                           stagewise=True, library=str(lib))
            except CompilerUnavailable as exc:
                self.compile_status = f"interpreted ({exc})"
        if self.solver == "fatrop":
            return self._build_sx(F)
        a = oracle_functions(dict(zip(_STAGE_KEYS, fns)), self.N, nx, self.n, _NP, self.hover_rate, "ipopt")
        return NLP(x=a.x, p=a.p, f=a.f, g=a.g, lbg=a.lbg, ubg=a.ubg, J=a.J, equality=a.equality,
                   stagewise=True, options=a.ipopt_options())

    def _build_sx(self, F) -> NLP:
        """The same NLP as one expanded SX graph (for solvers that derive their own functions)."""
        N, n = self.N, self.n
        nx = 12 + n
        tf = ca.SX.sym("tf")
        P = ca.SX.sym("P", _NP, N)
        X = [ca.SX.sym(f"x{k}", nx) for k in range(N + 1)]
        U = [ca.SX.sym(f"u{k}", n) for k in range(N)]
        g, J, w = [], 0, []
        for k in range(N):
            xn, Lk = F(X[k], U[k], P[:, k], tf / N)
            g.append(X[k + 1] - xn)
            J = J + Lk
            w += [X[k], U[k]]
        w.append(X[N])
        # terminal state as an equality constraint (fatrop stalls on a stage whose every state is
        # fixed by lbx = ubx), its value as parameters
        xf = ca.SX.sym("xf", nx)
        g.append(X[N] - xf)
        gs = ca.vertcat(*g)
        ng = gs.numel()
        return NLP(x=ca.vertcat(*w), p=ca.vertcat(tf, ca.vec(P), xf), f=J / (self.hover_rate * tf), g=gs,
                   lbg=np.zeros(ng), ubg=np.zeros(ng), J=J, equality=[True] * ng, stagewise=True)

    # -- numeric maps ------------------------------------------------------------------
    def _split(self, x):
        N, n = self.N, self.n
        nx, nu = 12 + n, n
        xs = np.empty((N + 1, nx))
        us = np.empty((N, nu))
        i = 0
        for k in range(N):
            xs[k] = x[i:i + nx]
            i += nx
            us[k] = x[i:i + nu]
            i += nu
        xs[N] = x[i:i + nx]
        return xs, us

    def _join(self, xs, us):
        parts = []
        for k in range(self.N):
            parts += [xs[k], us[k]]
        parts.append(xs[self.N])
        return np.concatenate(parts)

    def parameters(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        P = np.empty((_NP, self.N))
        for k in range(self.N):
            Tk, Tk1 = guess.poses[k], guess.poses[k + 1]
            dT = lie.inverse(Tk1) @ Tk
            P[0:9, k] = Tk[:3, :3].flatten(order="F")
            P[9:18, k] = dT[:3, :3].flatten(order="F")
            P[18:21, k] = dT[:3, 3]
        b = problem.final  # terminal state x_f (an equality row of the NLP)
        return np.concatenate([[problem.duration], P.flatten(order="F"), np.zeros(6), b.twist,
                               b.speeds / self.speed_scale])

    def bounds(self, problem: OCProblem):
        N, n, sc = self.N, self.n, self.speed_scale
        inf = np.inf
        lo_x = np.concatenate([np.full(12, -inf), problem.speed_min / sc])
        hi_x = np.concatenate([np.full(12, inf), problem.speed_max / sc])
        xl = np.tile(lo_x, (N + 1, 1))
        xu = np.tile(hi_x, (N + 1, 1))
        b = problem.initial  # x_0 fixed by the bounds; x_N by the terminal equality rows
        xl[0] = xu[0] = np.concatenate([np.zeros(6), b.twist, b.speeds / sc])
        ul = np.full((N, n), -inf)
        uu = np.full((N, n), inf)
        return self._join(xl, ul), self._join(xu, uu)

    def initial_point(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        self._check_guess(problem, guess)
        N, sc = self.N, self.speed_scale
        xs = np.concatenate([np.zeros((N + 1, 6)), guess.twists, guess.speeds / sc], axis=1)
        xs[0, 6:12], xs[N, 6:12] = problem.initial.twist, problem.final.twist
        xs[0, 12:], xs[N, 12:] = problem.initial.speeds / sc, problem.final.speeds / sc
        return self._join(xs, self.initial_controls(problem, xs))

    def initial_controls(self, problem: OCProblem, xs: np.ndarray) -> np.ndarray:
        """Controls of the initial point (rigid plant: the rotor-speed rates of the guess)."""
        return np.diff(xs[:, 12:], axis=0) / (problem.duration / self.N)

    def _check_guess(self, problem: OCProblem, guess: Guess) -> None:
        if guess.N != self.N:
            raise ValueError(f"initial guess has {guess.N} intervals; the NLP has N={self.N}")
        for k, T in ((0, problem.initial.pose), (self.N, problem.final.pose)):
            if np.linalg.norm(guess.poses[k] - T) > 1e-9:
                raise ValueError(f"multiple shooting needs a guess whose pose at node {k} is the "
                                 f"boundary pose (it is the chart centre there)")

    def unpack(self, problem: OCProblem, guess: Guess, x: np.ndarray) -> Unpacked:
        xs, us = self._split(np.asarray(x, dtype=float).ravel())
        N, n, sc = self.N, self.n, self.speed_scale
        t = np.linspace(0.0, problem.duration, N + 1)
        poses = np.array([guess.poses[k] @ lie.exp6(xs[k, 0:6]) for k in range(N + 1)])
        speeds = sc * xs[:, 12:12 + n]

        def speed_function(tq: float, _t=t, _s=speeds):
            return np.array([np.interp(tq, _t, _s[:, i]) for i in range(_s.shape[1])])

        return Unpacked(t, poses, xs[:, 6:12].copy(), speeds, speed_function, "linear")
