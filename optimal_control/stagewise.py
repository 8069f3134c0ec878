"""A stage-wise NLP assembled from per-stage functions, with exact derivatives block by block.

For a shooting transcription with stage map ``x_{k+1} = F(x_k, u_k; p_k, h)`` and stage cost
``c_k = C(x_k, u_k; p_k, h)``, the NLP is::

    w = (x_0, u_0, x_1, u_1, …, x_N),   g_k = x_{k+1} − F(x_k, u_k) = 0,   f = Σ c_k / scale.

Its derivatives are sums of per-stage pieces: the constraint Jacobian has the blocks
``−∂F/∂(x_k, u_k)`` and identities, the gradient stacks ``∂c_k/∂(x_k, u_k)``, and the Hessian
of the Lagrangian ``σ f + λᵀ g`` is block diagonal with blocks
``∇²_{(x_k,u_k)} (σ c_k / scale − λ_kᵀ F)`` (``x_N`` enters linearly). The three per-stage
functions are exact CasADi AD on SX and are evaluated with ``map`` over the ``N`` stages, so
the CasADi ``nlpsol`` receives exactly the derivatives it would generate itself (custom
``grad_f``, ``jac_g``, ``hess_lag`` options), at the cost of ``N`` small compiled calls.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass
class StagewiseNLP:
    """MX NLP plus its custom derivative functions (``options`` for ``nlpsol``)."""

    x: ca.MX
    p: ca.MX
    f: ca.MX
    g: ca.MX
    J: ca.MX  # unscaled objective
    options: dict
    lbg: np.ndarray
    ubg: np.ndarray
    equality: list


def stage_functions(F: ca.Function, nx: int, nu: int) -> list[ca.Function]:
    """From ``F(x, u, p, h) -> (x_next, cost)`` (SX): the step, its first-order data and the
    Lagrangian Hessian block ``H(x, u, p, h, σ, λ) = triu ∇²(σ cost − λᵀ x_next)``."""
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    p, h = ca.SX.sym("p", F.size1_in(2)), ca.SX.sym("h")
    sig, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", nx)
    xn, c = F(x, u, p, h)
    z = ca.vertcat(x, u)
    step = ca.Function(f"{F.name()}_step", [x, u, p, h], [xn, c])
    first = ca.Function(f"{F.name()}_jac", [x, u, p, h],
                        [ca.jacobian(xn, z), ca.gradient(c, z)])
    cost = ca.Function(f"{F.name()}_cost", [x, u, p, h], [c, ca.gradient(c, z)])
    hess = ca.Function(f"{F.name()}_hess", [x, u, p, h, sig, lam],
                       [ca.triu(ca.hessian(sig * c - ca.dot(lam, xn), z)[0])])
    return [step, first, hess, cost]


def assemble(step: ca.Function, first: ca.Function, hess: ca.Function, cost: ca.Function, N: int,
             nx: int, nu: int, n_stage_params: int, cost_rate: float,
             step_fast: ca.Function | None = None) -> StagewiseNLP:
    """The MX NLP of the module docstring; parameters ``p = (tf, vec(P))``, ``P`` of shape
    ``(n_stage_params, N)``; objective scaled by ``cost_rate · tf``.

    ``step`` must be differentiable (SX): it defines ``f`` and ``g`` (CasADi derives the
    functions it needs besides the custom ones from them). ``first``, ``hess`` and
    ``step_fast`` (default ``step``) may be compiled externals; they are used in the custom
    ``grad_f``/``jac_g``/``hess_lag``, which the solver calls in every iteration.
    """
    nz = nx + nu
    nw = N * nz + nx
    w = ca.MX.sym("w", nw)
    p = ca.MX.sym("p", 1 + n_stage_params * N)
    tf = p[0]
    P = ca.reshape(p[1:], n_stage_params, N)
    h = tf / N
    XU = ca.reshape(w[:N * nz], nz, N)
    X, U = XU[:nx, :], XU[nx:, :]
    X1 = ca.horzcat(X[:, 1:], w[N * nz:])
    XN, _ = step.map(N)(X, U, P, h)
    g = ca.vec(X1 - XN)
    C, Gz = cost.map(N)(X, U, P, h)
    Jtot = ca.sum2(C)
    scale = cost_rate * tf
    f = Jtot / scale
    # first derivatives (and f, g again from the fast step)
    XNf, _ = (step_fast or step).map(N)(X, U, P, h)
    g_fast = ca.vec(X1 - XNf)
    Jz, _ = first.map(N)(X, U, P, h)
    blocks = ca.horzsplit(Jz, list(range(0, N * nz + 1, nz)))
    rows, cols = [], []
    for k in range(N):
        for i in range(nx):
            rows.append(k * nx + i)
            cols.append((k + 1) * nz + i)
    E = ca.DM(ca.Sparsity.triplet(N * nx, nw, rows, cols), 1.0)
    jac = ca.horzcat(-ca.diagcat(*blocks), ca.MX(N * nx, nx)) + E
    grad = ca.vertcat(ca.vec(Gz), ca.MX(nx, 1)) / scale
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", N * nx)
    Hb = hess.map(N)(X, U, P, h, lam_f / scale, ca.reshape(lam_g, nx, N))
    hblocks = ca.horzsplit(Hb, list(range(0, N * nz + 1, nz)))
    H = ca.diagcat(*hblocks, ca.MX(nx, nx))
    options = {
        "grad_f": ca.Function("nlp_grad_f", [w, p], [f, grad]),
        "jac_g": ca.Function("nlp_jac_g", [w, p], [g_fast, jac]),
        "hess_lag": ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [H]),
    }
    ng = N * nx
    return StagewiseNLP(x=w, p=p, f=f, g=g, J=Jtot, options=options, lbg=np.zeros(ng),
                        ubg=np.zeros(ng), equality=[True] * ng)
