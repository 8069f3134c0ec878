"""PROTOTYPE (not used by mavpin; see fast_oracle_shooting_results.md): fast Lie-group multiple shooting for the thesis's minimum-torque problems (prototype).

Same discretisation as ``optimal_control/transcriptions/shooting.py`` (so objectives agree to
round-off): state ``x_k = (ξ_k, V_k, w_k)`` with the pose ``T_k = T̄_k exp([ξ_k])`` in the chart
of the guess pose ``T̄_k``, body twist ``V = (ω, v)`` in {b}, scaled rotor speeds
``w = θ̇/θ̇_hover``; control ``u_k = ẇ`` (rotor speeds piecewise linear); ``steps`` RKMK4 steps
per interval; cost by 3-point Gauss–Legendre (exact for θ̇⁴ on linear speeds); objective
scaled by the hover cost of the horizon.

What makes it fast (see RESULTS.md):

* ``mode="map"`` (default): per-stage SX functions (step, its Jacobian, the Hessian block of
  ``σ c_k − λ_kᵀ F``) mapped over the N stages and assembled into exact ``grad_f``, ``jac_g``,
  ``hess_lag`` (``optimal_control.stagewise``, imported read-only); then EVERY NLP function
  the solver calls (``nlp``, ``nlp_f``, ``nlp_g``, ``nlp_grad_f``, ``nlp_jac_g``,
  ``nlp_hess_l``, ``nlp_grad``) is generated as ONE C file — the maps become C loops, so the
  file (~0.35 MB) does not grow with N — compiled (``gcc -O2 -march=native`` recommended —
  ``build`` uses it —, ``-O1`` default of the class), cached on disk under the SHA-256 of the source, and IPOPT is
  created from the library (``nlpsol(name, "ipopt", "lib.so", opts)``). The MX assembly
  (block copies) then runs as C instead of in the MX virtual machine.
* ``mode="sx"``: the whole NLP as one SX graph (interpreted only: its generated C is ~270 MB
  at N = 50, far too large to compile).
* IPOPT: ``mu_strategy adaptive``, ``mu_init 0.1`` (as the existing planner), MUMPS,
  ``tol 1e-8``, ``constr_viol_tol 1e-9``, ``calc_lam_x/calc_lam_p`` off.
* ``guess="reference"`` (the existing smooth guess) or ``"flat"`` (differential flatness;
  no fewer iterations on these cases).

``build(N) -> FastShooting``; ``FastShooting.solve(p_f, yaw_deg)`` returns a ``Solve`` with
``x, status, iters, time, violation`` (time: ``perf_counter`` around the solver call only).
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from mavpin import lie  # noqa: E402
from optimal_control.plant import phantom2_table_4_1  # noqa: E402

GL3_NODES = np.array([0.5 - np.sqrt(15) / 10, 0.5, 0.5 + np.sqrt(15) / 10])
GL3_WEIGHTS = np.array([5 / 18, 8 / 18, 5 / 18])
_RK4_C = (0.0, 0.5, 0.5, 1.0)
NP = 21  # stage parameters: R̄_k (9), rotation (9) and translation (3) of T̄_{k+1}⁻¹ T̄_k
CACHE = Path(os.environ.get("MAVPIN_CACHE", Path.home() / ".cache" / "mavpin")) / "prototype_oracle"

DEFAULT_IPOPT = {
    "print_level": 0, "sb": "yes", "tol": 1e-8, "constr_viol_tol": 1e-9, "max_iter": 200,
    "hessian_approximation": "exact", "linear_solver": "mumps",
    "mu_strategy": "adaptive", "mu_init": 0.1,
}


def _dexp_inv_series(Om, V):
    adO = lie.ad(Om)
    w1 = adO @ V
    return V + 0.5 * w1 + (adO @ w1) / 12.0


def stage_function(plant, steps: int = 2, cost: str = "gl3") -> ca.Function:
    """``F(x, u, p, h) -> (x_next, cost)`` of one interval (SX), as in shooting.py."""
    n = plant.n_rotors
    sc = float(np.mean(plant.hover_speeds()))
    G, K, Gi = ca.DM(plant.G_b), ca.DM(plant.K), ca.DM(plant.G_inv)
    g_s = ca.DM(plant.gravity_world)
    kd = ca.DM(plant.drag_torque)

    def accel(R, V, w):
        f = plant.mass * (R.T @ g_s)
        Fw = ca.vertcat(ca.DM.zeros(3), f) + K @ ((sc * w) ** 2) + lie.ad(V).T @ (G @ V)
        return Gi @ Fw

    def L(w):
        return ca.sumsqr(kd * (sc * w) ** 2)

    x, u = ca.SX.sym("x", 12 + n), ca.SX.sym("u", n)
    pk, h = ca.SX.sym("pk", NP), ca.SX.sym("h")
    xi, V, w = x[0:6], x[6:12], x[12:]
    w0 = w
    Rbar = ca.reshape(pk[0:9], 3, 3)
    dT = ca.vertcat(ca.horzcat(ca.reshape(pk[9:18], 3, 3), pk[18:21]), ca.DM([[0, 0, 0, 1]]))
    T = lie.exp6(xi)
    hs = h / steps
    for _ in range(steps):
        R0 = Rbar @ T[0:3, 0:3]
        Ks, As, Ws = [], [], []
        for i, c in enumerate(_RK4_C):
            if i == 0:
                Om, Vi, wi = ca.SX.zeros(6), V, w
            else:
                Om, Vi, wi = (c * hs) * Ks[-1], V + (c * hs) * As[-1], w + (c * hs) * Ws[-1]
            Ri = R0 if i == 0 else R0 @ lie.exp3(Om[0:3])
            As.append(accel(Ri, Vi, wi))
            Ws.append(u)
            Ks.append(Vi if i == 0 else _dexp_inv_series(Om, Vi))
        Omega = hs / 6 * (Ks[0] + 2 * Ks[1] + 2 * Ks[2] + Ks[3])
        V = V + hs / 6 * (As[0] + 2 * As[1] + 2 * As[2] + As[3])
        w = w + hs / 6 * (Ws[0] + 2 * Ws[1] + 2 * Ws[2] + Ws[3])
        T = T @ lie.exp6(Omega)
    xn = ca.vertcat(lie.log6(dT @ T), V, w)
    if cost == "gl3":
        c = h * sum(wt * L(w0 + (tau * h) * u) for tau, wt in zip(GL3_NODES, GL3_WEIGHTS))
    elif cost == "simpson":  # exact to degree 3 only (θ̇⁴ is degree 4): an approximation
        c = h / 6 * (L(w0) + 4 * L(w0 + 0.5 * h * u) + L(w0 + h * u))
    else:
        raise ValueError(f"unknown cost rule {cost!r}")
    return ca.Function("stage", [x, u, pk, h], [xn, c], ["x", "u", "p", "h"], ["x_next", "cost"])


def _compile(functions, label: str, flags=("-O1",)) -> str:
    """C of ``functions`` (one file) -> shared library cached under the SHA-256 of the source."""
    import tempfile

    CACHE.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{label}.c", {"with_header": False})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        src = Path(tmp, f"{label}.c")
        digest = hashlib.sha256(src.read_bytes() + " ".join(flags).encode()).hexdigest()[:16]
        lib = CACHE / f"{label}_{digest}.so"
        if not lib.exists():
            part = lib.with_suffix(f".{os.getpid()}.tmp")
            subprocess.run(["gcc", *flags, "-fPIC", "-shared", str(src), "-o", str(part)], check=True)
            os.replace(part, lib)
    return str(lib)


@dataclass
class Solve:
    x: np.ndarray
    status: str
    iters: int
    time: float
    violation: float
    objective: float  # unscaled ∫ Σ k_d² θ̇⁴ dt [N²m²s]
    ratio: float  # objective / hover cost
    xs: np.ndarray = field(repr=False, default=None)
    us: np.ndarray = field(repr=False, default=None)
    chart: np.ndarray = field(repr=False, default=None)


class FastShooting:
    """The NLP built once for ``N`` intervals; :meth:`solve` re-solves it for new targets."""

    def __init__(self, N: int = 50, steps: int = 2, compiled: bool = True, ipopt: dict | None = None,
                 cost: str = "gl3", guess: str = "reference", duration: float = 5.0, plant=None,
                 flags=("-O1",), verbose: bool = False, mode: str = "map"):
        t0 = time.perf_counter()
        self.plant = plant or phantom2_table_4_1()
        self.N, self.steps, self.tf, self.guess_kind = int(N), int(steps), float(duration), guess
        n = self.n = self.plant.n_rotors
        self.nx, self.nu = 12 + n, n
        self.hover = self.plant.hover_speeds()
        self.sc = float(np.mean(self.hover))
        self.hover_rate = float(np.sum((self.plant.drag_torque * self.hover**2) ** 2))
        F = stage_function(self.plant, self.steps, cost)
        nx, nu, N = self.nx, self.nu, self.N
        opts = {"print_time": False, "record_time": True, "calc_lam_p": False, "calc_lam_x": False,
                "ipopt": {**DEFAULT_IPOPT, **(ipopt or {})}}
        self.ng = N * nx
        if mode == "map":
            self._build_map(F, opts, compiled, flags, cost)
            self.build_time = time.perf_counter() - t0
            if verbose:
                print(f"build N={N} (map): {self.build_time:.1f} s")
            return
        X = [ca.SX.sym(f"x{k}", nx) for k in range(N + 1)]
        U = [ca.SX.sym(f"u{k}", nu) for k in range(N)]
        P = ca.SX.sym("P", NP, N)
        tf = ca.SX.sym("tf")
        g, J, w = [], 0, []
        for k in range(N):
            xn, c = F(X[k], U[k], P[:, k], tf / N)
            g.append(X[k + 1] - xn)
            J = J + c
            w += [X[k], U[k]]
        w.append(X[N])
        self.w, self.p = ca.vertcat(*w), ca.vertcat(tf, ca.vec(P))
        self.J = ca.Function("J", [self.w, self.p], [J])
        self.g = ca.Function("g", [self.w, self.p], [ca.vertcat(*g)])
        nlp = {"x": self.w, "p": self.p, "f": J / (self.hover_rate * tf), "g": ca.vertcat(*g)}
        self.solver = ca.nlpsol("fs", "ipopt", nlp, opts)
        t1 = time.perf_counter()
        if compiled:  # warning: the C of the whole SX Hessian is ~270 MB at N = 50
            raise ValueError("mode='sx' is interpreted only (its C is too large to compile)")
        self.ng = N * nx
        self.build_time = time.perf_counter() - t0
        if verbose:
            print(f"build N={N}: graph+nlpsol {t1 - t0:.1f} s, compile/load {time.perf_counter() - t1:.1f} s")

    def _build_map(self, F, opts, compiled, flags, cost):
        """Stage-wise NLP: per-stage SX step / Jacobian / Lagrangian-Hessian blocks, mapped
        over the N stages (optimal_control.stagewise), custom exact derivatives; the MX
        functions (maps = C loops, so the C size does not grow with N) compiled as one library."""
        from optimal_control.stagewise import assemble, stage_functions

        step, first, hess, cst = stage_functions(F, self.nx, self.nu)
        a = assemble(step, first, hess, cst, self.N, self.nx, self.nu, NP, self.hover_rate)
        self.w, self.p = a.x, a.p
        self.J = ca.Function("J", [a.x, a.p], [a.J])
        self.g = ca.Function("g", [a.x, a.p], [a.g])
        o = {**opts, **a.options}
        self.solver = ca.nlpsol("fsm", "ipopt", {"x": a.x, "p": a.p, "f": a.f, "g": a.g}, o)
        if compiled:
            x, p = a.x, a.p
            fns = [ca.Function("nlp", [x, p], [a.f, a.g], ["x", "p"], ["f", "g"]),
                   ca.Function("nlp_f", [x, p], [a.f], ["x", "p"], ["f"]),
                   ca.Function("nlp_g", [x, p], [a.g], ["x", "p"], ["g"]),
                   ca.Function("nlp_grad_f", [x, p], o["grad_f"](x, p), ["x", "p"], ["f", "grad_f_x"]),
                   ca.Function("nlp_jac_g", [x, p], o["jac_g"](x, p), ["x", "p"], ["g", "jac_g_x"])]
            lf, lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", a.g.numel())
            fns.append(ca.Function("nlp_hess_l", [x, p, lf, lg], [o["hess_lag"](x, p, lf, lg)],
                                   ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]))
            lag = lf * a.f + ca.dot(lg, a.g)  # nlp_grad: asked for by nlpsol's init (multipliers)
            fns.append(ca.Function("nlp_grad", [x, p, lf, lg],
                                   [a.f, a.g, ca.gradient(lag, x), ca.gradient(lag, p)],
                                   ["x", "p", "lam_f", "lam_g"],
                                   ["f", "g", "grad_gamma_x", "grad_gamma_p"]))
            lib = _compile(fns, f"fsm_N{self.N}_s{self.steps}_{cost}", flags)
            self.solver = ca.nlpsol("fsm", "ipopt", lib, opts)

    # -- problem data -------------------------------------------------------------------
    def target(self, p_f, yaw_deg):
        c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
        return lie.se3(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.asarray(p_f, float))

    def bounds(self):
        N, sc = self.N, self.sc
        lo = np.concatenate([np.full(12, -np.inf), self.plant.speed_min / sc])
        hi = np.concatenate([np.full(12, np.inf), self.plant.speed_max / sc])
        xl, xu = np.tile(lo, (N + 1, 1)), np.tile(hi, (N + 1, 1))
        for k in (0, N):
            xl[k] = xu[k] = np.concatenate([np.zeros(12), self.hover / sc])
        ul, uu = np.full((N, self.nu), -np.inf), np.full((N, self.nu), np.inf)
        return self.join(xl, ul), self.join(xu, uu)

    def join(self, xs, us):
        parts = []
        for k in range(self.N):
            parts += [xs[k], us[k]]
        parts.append(xs[self.N])
        return np.concatenate(parts)

    def split(self, x):
        nz = self.nx + self.nu
        XU = x[:self.N * nz].reshape(self.N, nz)
        return np.vstack([XU[:, :self.nx], x[self.N * nz:][None]]), XU[:, self.nx:]

    def parameters(self, poses):
        P = np.empty((NP, self.N))
        for k in range(self.N):
            Tk, Tk1 = poses[k], poses[k + 1]
            dT = lie.inverse(Tk1) @ Tk
            P[0:9, k] = Tk[:3, :3].flatten(order="F")
            P[9:18, k] = dT[:3, :3].flatten(order="F")
            P[18:21, k] = dT[:3, 3]
        return np.concatenate([[self.tf], P.flatten(order="F")])

    def initial(self, Tf):
        """Chart-centre poses, node twists, node speeds [rad/s] of the initial guess."""
        import guesses

        if self.guess_kind == "reference":
            return guesses.reference(Tf, self.N, self.tf, self.hover)
        if self.guess_kind == "flat":
            return guesses.flat(Tf, self.N, self.tf, self.plant)
        raise ValueError(self.guess_kind)

    # -- solve ----------------------------------------------------------------------------
    def solve(self, p_f, yaw_deg) -> Solve:
        Tf = self.target(p_f, yaw_deg)
        poses, twists, speeds = self.initial(Tf)
        p = self.parameters(poses)
        lbx, ubx = self.bounds()
        xs = np.concatenate([np.zeros((self.N + 1, 6)), twists, speeds / self.sc], axis=1)
        xs[0, 6:12] = xs[-1, 6:12] = 0.0
        xs[0, 12:] = xs[-1, 12:] = self.hover / self.sc
        us = np.diff(xs[:, 12:], axis=0) / (self.tf / self.N)
        x0 = np.clip(self.join(xs, us), lbx, ubx)
        t0 = time.perf_counter()
        sol = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        dt = time.perf_counter() - t0
        st = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        gv = np.asarray(self.g(x, p)).ravel()
        viol = max(float(np.max(np.abs(gv))), float(np.max(np.maximum(lbx - x, x - ubx))), 0.0)
        J = float(self.J(x, p))
        xs, us = self.split(x)
        return Solve(x, str(st["return_status"]), int(st["iter_count"]), dt, viol, J,
                     J / (self.hover_rate * self.tf), xs, us, poses)

    def speeds(self, s: Solve) -> np.ndarray:
        """Node rotor speeds [rad/s] (linear in between)."""
        return self.sc * s.xs[:, 12:]

    def poses(self, s: Solve) -> np.ndarray:
        return np.array([s.chart[k] @ lie.exp6(s.xs[k, :6]) for k in range(self.N + 1)])


BEST_FLAGS = ("-O2", "-march=native")  # as fast as -O3 -ffast-math here, and IEEE-safe


def build(N: int = 50, **kw) -> FastShooting:
    """The recipe: ``build(N).solve(p_f, yaw_deg)`` (map mode, compiled with BEST_FLAGS,
    reference guess, adaptive μ). First build of a given N compiles for ~2 min; later builds
    load the cached library in < 1 s."""
    kw.setdefault("flags", BEST_FLAGS)
    kw.setdefault("mode", "map")
    return FastShooting(N, **kw)
