"""A stage-wise NLP assembled from per-stage functions, with exact derivatives block by block.

For a shooting transcription with stage map ``x_{k+1} = F(x_k, u_k; p_k, h)`` and stage cost
``c_k = C(x_k, u_k; p_k, h)``, the NLP is::

    w = (x_0, u_0, x_1, u_1, …, x_N)
    g = (x_1 − F(x_0, u_0), …, x_N − F(x_{N−1}, u_{N−1}), x_N − x_f) = 0
    f = Σ c_k / scale

with ``x_0`` fixed by the simple bounds and the terminal state ``x_f`` a parameter (an
equality row: fatrop stalls on a stage whose every state is fixed by ``lbx = ubx``). This is
the layout fatrop's structure detection expects (gap rows with ``+I`` on ``x_{k+1}``).

Its derivatives are sums of per-stage pieces: the constraint Jacobian has the blocks
``−∂F/∂(x_k, u_k)`` and identities; the gradient stacks ``∂c_k/∂(x_k, u_k)``; the Hessian of
the Lagrangian ``σ f + λᵀ g`` is block diagonal with blocks ``∇²_{(x_k,u_k)} (σ c_k / scale −
λ_kᵀ F)`` (``x_N`` enters linearly). :func:`stage_functions` makes the per-stage pieces (exact
CasADi AD on SX, N-independent, compiled once), :func:`oracle_functions` the N-specific MX
functions under the names and input/output names CasADi's solver factories ask for, so that
they can either be handed to IPOPT as options (interpreted) or generated into one library that
the solver is created from (:func:`optimal_control.compiled.link_library`). The block matrices
are assembled by one constant-index gather each, not by N concatenations.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

SOLVER_LAYOUTS = ("ipopt", "fatrop")


def default_threads() -> int:
    """Threads that evaluate the stage Jacobians and Hessians of the Lagrangian (the bulk of an
    iteration): ``$MAVPIN_OCP_THREADS``, else the number of CPUs this process may run on, at
    most 4 (the stages are independent; CasADi's ``map(N, "thread", k)``, pthreads in the
    generated code)."""
    import os

    env = os.environ.get("MAVPIN_OCP_THREADS", "").strip()
    if env:
        try:
            k = int(env)
        except ValueError:
            raise ValueError(f"MAVPIN_OCP_THREADS={env!r}: expected a whole number of threads ≥ 1") from None
        if k < 1:
            raise ValueError(f"MAVPIN_OCP_THREADS={env!r}: expected a whole number of threads ≥ 1")
        return k
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


def stage_functions(F: ca.Function, nx: int, nu: int, label: str, C: ca.Function | None = None) -> list[ca.Function]:
    """From ``F(x, u, p, h) -> (x_next, cost)`` (SX) and optional path constraints
    ``C(x, u, p, h) -> c`` (``nc`` rows, bounded per problem) the six stage functions (``label_*``):

    * ``step(x, u, p, h) -> (x_next, cost)``;
    * ``jac(x, u, p, h) -> ∂x_next/∂(x, u)`` (``nx × (nx+nu)``, with its structural zeros);
    * ``cost(x, u, p, h) -> (cost, ∇_(x,u) cost)``;
    * ``lag(x, u, p, h, σ, λ, μ) -> (∇ L, ∇² L)`` of ``L = σ cost − λᵀ x_next + μᵀ c`` (full
      symmetric, with its structural zeros: they keep IPOPT's KKT matrix sparse);
    * ``lagp(x, u, p, h, σ, λ, μ) -> (∂L/∂p, ∂L/∂h)`` (only for the multipliers of parameters,
      which CasADi's solver set-up asks for);
    * ``path(x, u, p, h) -> (c, ∂c/∂(x, u))`` (``nc = 0`` rows without path constraints).
    """
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    p, h = ca.SX.sym("p", F.size1_in(2)), ca.SX.sym("h")
    sig, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", nx)
    xn, c = F(x, u, p, h)
    z = ca.vertcat(x, u)
    cp = C(x, u, p, h) if C is not None else ca.SX(0, 1)
    mu = ca.SX.sym("mu", cp.numel())
    L = sig * c - ca.dot(lam, xn) + (ca.dot(mu, cp) if cp.numel() else 0)
    H, gL = ca.hessian(L, z)
    # the Jacobian by forward or by reverse sweeps, whichever is the shorter code (reverse for a
    # step with fewer outputs than inputs: 2/3 of forward's instructions for the Cayley RK5 step)
    jac = min((ca.Function(f"{label}_jac", [x, u, p, h], [ca.jacobian(xn, z, {mode: False})])
               for mode in ("allow_forward", "allow_reverse")), key=lambda f: f.n_instructions())
    return [ca.Function(f"{label}_step", [x, u, p, h], [xn, c]),
            jac,
            ca.Function(f"{label}_cost", [x, u, p, h], [c, ca.densify(ca.gradient(c, z))]),
            ca.Function(f"{label}_lag", [x, u, p, h, sig, lam, mu], [ca.densify(gL), H]),
            ca.Function(f"{label}_lagp", [x, u, p, h, sig, lam, mu],
                        [ca.densify(ca.gradient(L, p)), ca.densify(ca.gradient(L, h))]),
            ca.Function(f"{label}_path", [x, u, p, h], [cp, ca.jacobian(cp, z)])]


@dataclass
class StagewiseNLP:
    """MX symbols of the NLP and the oracle functions (name → Function)."""

    x: ca.MX
    p: ca.MX
    f: ca.MX
    g: ca.MX
    J: ca.MX  # unscaled objective
    functions: dict
    lbg: np.ndarray
    ubg: np.ndarray
    equality: list

    def ipopt_options(self) -> dict:
        """The derivative functions as IPOPT ``nlpsol`` options (``grad_f``, ``jac_g``, ``hess_lag``)."""
        return {"grad_f": self.functions["nlp_grad_f"], "jac_g": self.functions["nlp_jac_g"],
                "hess_lag": self.functions["nlp_hess_l"]}


def _gather(shape, rows, cols, idx, values: ca.MX) -> ca.MX:
    """Sparse ``shape`` matrix with entries ``values[idx]`` at ``(rows, cols)`` (one MX node)."""
    rows, cols, idx = (np.asarray(a, dtype=np.int64) for a in (rows, cols, idx))
    order = np.lexsort((rows, cols))  # column-major order of the nonzeros
    sp = ca.Sparsity.triplet(shape[0], shape[1], rows[order].tolist(), cols[order].tolist())
    return ca.MX(sp, values[idx[order].tolist()])


def _block_entries(sp: ca.Sparsity, N: int, row_step: int, col_step: int, keep=None):
    """Rows, columns and nonzero indices of ``N`` copies of the block pattern ``sp`` placed at
    ``(k·row_step, k·col_step)``, as in the output of ``map(N)`` (blocks side by side, so the
    nonzeros of block ``k`` are the ``k``-th chunk of ``sp.nnz()``)."""
    r, c = (np.asarray(a, dtype=np.int64) for a in sp.get_triplet())
    e = np.arange(sp.nnz())
    if keep is not None:
        sel = keep(r, c)
        r, c, e = r[sel], c[sel], e[sel]
    k = np.arange(N)[:, None]
    return ((k * row_step + r).ravel(), (k * col_step + c).ravel(), (k * sp.nnz() + e).ravel())


def oracle_functions(stage: dict, N: int, nx: int, nu: int, n_stage_params: int, cost_rate: float,
                     solver: str, threads: int = 1) -> StagewiseNLP:
    """The NLP of the module docstring and its oracle functions for ``solver``'s interface.

    Path constraints (``stage["path"]`` with ``nc > 0`` rows, IPOPT only) come after the gap and
    terminal rows, stage by stage; their bounds are set per problem (``lbg``/``ubg`` here are
    ``−∞``/``+∞`` for them).

    ``stage`` maps the suffixes ``step, jac, cost, lag, lagp`` to the functions of
    :func:`stage_functions` (SX, or compiled externals). Parameters ``p = (tf, vec(P), x_f)``
    with ``P`` of shape ``(n_stage_params, N)``; objective scaled by ``cost_rate · tf``.
    Function names and I/O names follow CasADi's ``nlpsol`` factories: ``nlp``, ``nlp_f``,
    ``nlp_g``, ``nlp_grad`` (needed by the solver set-up) and, per solver, ``nlp_grad_f``,
    ``nlp_jac_g``, ``nlp_hess_l`` (IPOPT: ``[f, grad]`` and the upper triangle of the Hessian;
    fatrop: the dense gradient alone, and the full Hessian with the Lagrangian's gradient).
    ``threads`` (≥ 1) threads evaluate the stage Jacobians and Hessians (:func:`default_threads`).
    """
    if solver not in SOLVER_LAYOUTS:
        raise ValueError(f"unknown solver layout {solver!r}; choose one of {list(SOLVER_LAYOUTS)}")
    nz = nx + nu
    nc = stage["path"].size1_out(0)
    if nc and solver != "ipopt":
        raise ValueError(f"path constraints ({nc} per stage) need solver 'ipopt'")
    nw, ng0 = N * nz + nx, N * nx + nx
    ng = ng0 + N * nc
    w = ca.MX.sym("x", nw)
    p = ca.MX.sym("p", 1 + n_stage_params * N + nx)
    tf = p[0]
    P = ca.reshape(p[1:1 + n_stage_params * N], n_stage_params, N)
    xf = p[1 + n_stage_params * N:]
    h = tf / N
    XU = ca.reshape(w[:N * nz], nz, N)
    X, U = XU[:nx, :], XU[nx:, :]
    xN = w[N * nz:]
    X1 = ca.horzcat(X[:, 1:], xN)
    scale = cost_rate * tf

    XN, C = stage["step"].map(N)(X, U, P, h)
    if nc:
        Cp, Jp = stage["path"].map(N)(X, U, P, h)
    else:  # no path rows: no calls of the (empty) path function in the oracle
        Cp, Jp = ca.MX(0, N), ca.MX(0, N * nz)
    g = ca.vertcat(ca.vec(X1 - XN), xN - xf, ca.vec(Cp))
    J = ca.sum2(C)
    f = J / scale
    # gradient of f: stage gradients, nothing on x_N (dense: fatrop reads it as a dense vector)
    _, Gz = stage["cost"].map(N)(X, U, P, h)
    grad = ca.densify(ca.vertcat(ca.vec(Gz), ca.MX(nx, 1)) / scale)
    # Jacobian of g: −∂F/∂z_k blocks, +I on x_{k+1}, +I on x_N for the terminal rows
    # the two largest stage functions, evaluated by ``threads`` threads (each its own stages)
    par = (lambda f: f.map(N, "thread", min(threads, N))) if threads > 1 else (lambda f: f.map(N))
    Jz = par(stage["jac"])(X, U, P, h)
    jr, jc, je = _block_entries(stage["jac"].sparsity_out(0), N, nx, nz)
    diag_r = np.arange(ng0)
    diag_c = np.concatenate([(np.arange(N)[:, None] * nz + nz + np.arange(nx)[None, :]).ravel(),
                             N * nz + np.arange(nx)])
    pr, pc, pe = (_block_entries(stage["path"].sparsity_out(1), N, nc, nz) if nc else
                  (np.zeros(0, np.int64),) * 3)
    n1 = len(je)
    jac = _gather((ng, nw), np.concatenate([jr, diag_r, ng0 + pr]), np.concatenate([jc, diag_c, pc]),
                  np.concatenate([je, np.full(ng0, n1), n1 + 1 + pe]),
                  ca.vertcat((-Jz).nz[:], 1, Jp.nz[:]))
    # Hessian of the Lagrangian and its gradient
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)
    sig = lam_f / scale
    Lam = ca.reshape(lam_g[:N * nx], nx, N)
    Mu = ca.reshape(lam_g[ng0:], nc, N)
    Gl, Hb = par(stage["lag"])(X, U, P, h, sig, Lam, Mu)
    E = ca.DM(ca.Sparsity.triplet(nw, ng, diag_c.tolist(), diag_r.tolist()), 1.0)  # ∂g/∂w, identity part
    grad_lag = ca.densify(ca.vertcat(ca.vec(Gl), ca.MX(nx, 1)) + ca.mtimes(E, lam_g))
    upper = (lambda r, c: r <= c) if solver == "ipopt" else None
    hr, hc, he = _block_entries(stage["lag"].sparsity_out(1), N, nz, nz, upper)
    hess = _gather((nw, nw), hr, hc, he, Hb.nz[:])
    # gradient of the Lagrangian with respect to the parameters (tf, P, x_f)
    Lp, Lh = stage["lagp"].map(N)(X, U, P, h, sig, Lam, Mu)
    grad_p = ca.vertcat(ca.sum2(Lh) / N - lam_f * f / tf, ca.vec(Lp), -lam_g[N * nx:ng0])

    xp, lam = ["x", "p"], ["x", "p", "lam_f", "lam_g"]
    fns = {"nlp": ca.Function("nlp", [w, p], [f, g], xp, ["f", "g"]),
           "nlp_f": ca.Function("nlp_f", [w, p], [f], xp, ["f"]),
           "nlp_g": ca.Function("nlp_g", [w, p], [g], xp, ["g"]),
           "nlp_jac_g": ca.Function("nlp_jac_g", [w, p], [g, jac], xp, ["g", "jac_g_x"]),
           "nlp_grad": ca.Function("nlp_grad", [w, p, lam_f, lam_g], [f, g, grad_lag, grad_p], lam,
                                   ["f", "g", "grad_gamma_x", "grad_gamma_p"])}
    if solver == "ipopt":
        fns["nlp_grad_f"] = ca.Function("nlp_grad_f", [w, p], [f, grad], xp, ["f", "grad_f_x"])
        fns["nlp_hess_l"] = ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [hess], lam,
                                        ["triu_hess_gamma_x_x"])
    else:
        fns["nlp_grad_f"] = ca.Function("nlp_grad_f", [w, p], [grad], xp, ["grad_f_x"])
        fns["nlp_hess_l"] = ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [grad_lag, hess], lam,
                                        ["grad_gamma_x", "hess_gamma_x_x"])
    lbg = np.concatenate([np.zeros(ng0), np.full(N * nc, -np.inf)])
    ubg = np.concatenate([np.zeros(ng0), np.full(N * nc, np.inf)])
    return StagewiseNLP(x=w, p=p, f=f, g=g, J=J, functions=fns, lbg=lbg, ubg=ubg,
                        equality=[True] * ng0 + [False] * (N * nc))
