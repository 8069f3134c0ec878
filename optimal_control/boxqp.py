"""Dense convex QPs with simple bounds, warm-started: ``min ½ xᵀHx + gᵀx  s.t.  l ≤ x ≤ u``.

A primal active-set method (Nocedal & Wright, *Numerical Optimization*, Algorithm 16.3, for
bounds only): every iterate is feasible; the working set ``W`` holds variables fixed at a bound;
each iteration solves the equality-constrained problem on the free variables (one Cholesky
factorisation of ``H_FF``), then either steps to its solution or to the first bound in the way
(which joins ``W``); at a working-set optimum the variable with the most negative multiplier
leaves ``W``. The warm start (:attr:`BoxQPResult.active`) is the previous solution's working set:
in model-predictive control consecutive problems share most of it, so a solve takes one or two
factorisations. ``H`` must be positive definite on every free subspace (the Gauss–Newton
Hessians of :mod:`optimal_control.rti` are, by their control and rate residuals).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs


@dataclass(frozen=True)
class BoxQPResult:
    """``x`` the minimiser; ``active`` (n,) int8: −1 at the lower bound, +1 at the upper, 0 free;
    ``iterations`` factorisations; ``converged`` (False: the iteration limit, ``x`` feasible)."""

    x: np.ndarray
    active: np.ndarray
    iterations: int
    converged: bool


def solve_box_qp(H, g, lower, upper, active=None, max_iter: int | None = None, tol: float = 1e-10) -> BoxQPResult:
    """Solve the QP of the module docstring. ``active``: a working set to start from (values −1,
    0, +1 per variable; a variable whose bound is infinite is free).

    First a primal-dual active-set iteration (Hintermüller, Ito & Kunisch 2003, a semismooth
    Newton method: it moves many variables to or off their bounds at once, and stops when the
    active set repeats — then it has the exact solution); if that does not settle within
    :data:`PDAS_ITERATIONS`, the primal active-set method finishes from its working set."""
    n = g.size
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    W = np.zeros(n, np.int8) if active is None else np.array(active, np.int8)
    W[(W < 0) & ~np.isfinite(lo)] = 0
    W[(W > 0) & ~np.isfinite(hi)] = 0
    scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
    d = np.maximum(np.diag(H), 1e-300)  # c = diag(H): the step a variable alone would take
    it = 0
    for _ in range(PDAS_ITERATIONS):
        x = _solution_on(H, g, lo, hi, W)
        it += 1
        mu = -(H @ x + g)  # > 0 pushes up (against an upper bound), < 0 down
        # the next active set: x + μ/c outside the bounds
        y = x + mu / d
        Wn = np.where(y > hi, 1, np.where(y < lo, -1, 0)).astype(np.int8)
        if np.array_equal(Wn, W):
            feasible = np.all(x >= lo - tol * (1 + np.abs(lo))) and np.all(x <= hi + tol * (1 + np.abs(hi)))
            signs = np.all(mu[W > 0] >= -tol * scale) and np.all(mu[W < 0] <= tol * scale)
            if feasible and signs:
                return BoxQPResult(np.clip(x, lo, hi), W, it, True)
            break
        W = Wn
    res = _primal_active_set(H, g, lo, hi, W, max_iter, tol)
    return BoxQPResult(res.x, res.active, it + res.iterations, res.converged)


PDAS_ITERATIONS = 12
"""Primal-dual active-set iterations before the primal method takes over (it never cycles)."""


def _solution_on(H, g, lo, hi, W):
    """Minimiser with the variables of ``W`` at their bounds."""
    x = np.where(W < 0, lo, np.where(W > 0, hi, 0.0))
    free = W == 0
    x[free] = _free_solution(H, g, x, free)
    return x


def _primal_active_set(H, g, lo, hi, W, max_iter, tol) -> BoxQPResult:
    """The primal active-set method of the module docstring from working set ``W``."""
    n = g.size
    x = _solution_on(H, g, lo, hi, W)
    clipped = np.clip(x, lo, hi)
    fresh = bool(np.array_equal(clipped, x))  # x[free] already minimises on this working set
    free0 = W == 0
    x = clipped
    W = np.where(x <= lo, -1, np.where(x >= hi, 1, 0)).astype(np.int8)
    fresh = fresh and bool(np.array_equal(W != 0, ~free0))
    limit = 4 * n + 10 if max_iter is None else int(max_iter)
    scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
    it = 1
    while it <= limit:
        free = W == 0
        if fresh:
            step = np.zeros(n)
            fresh = False
        else:
            target = x.copy()
            target[free] = _free_solution(H, g, x, free)
            it += 1
            step = target - x
        if np.all(np.abs(step[free]) <= tol * (1.0 + np.abs(x[free]))) or not free.any():
            grad = H @ x + g
            lam = np.where(W < 0, grad, np.where(W > 0, -grad, 0.0))  # ≥ 0 at an optimum
            j = int(np.argmin(lam))
            if lam[j] >= -tol * scale:
                return BoxQPResult(x, W, it, True)
            W[j] = 0
            continue
        # ratio test: the largest α ≤ 1 keeping the free variables within their bounds
        alpha, block, side = 1.0, -1, 0
        d = step[free]
        xf, lf, uf = x[free], lo[free], hi[free]
        idx = np.flatnonzero(free)
        with np.errstate(divide="ignore", invalid="ignore"):
            a_lo = np.where(d < 0, (lf - xf) / d, np.inf)
            a_hi = np.where(d > 0, (uf - xf) / d, np.inf)
        k_lo, k_hi = int(np.argmin(a_lo)), int(np.argmin(a_hi))
        if a_lo[k_lo] < alpha:
            alpha, block, side = float(a_lo[k_lo]), idx[k_lo], -1
        if a_hi[k_hi] < alpha:
            alpha, block, side = float(a_hi[k_hi]), idx[k_hi], 1
        x = x + max(alpha, 0.0) * step
        if block >= 0:
            x[block] = lo[block] if side < 0 else hi[block]
            W[block] = side
    return BoxQPResult(np.clip(x, lo, hi), W, it, False)


def _free_solution(H, g, x, free):
    """Minimiser over the free variables with the others fixed at ``x``."""
    if not free.any():
        return x[free]
    fixed = ~free
    rhs = -g[free]
    if fixed.any():
        rhs = rhs - H[free][:, fixed] @ x[fixed]
    Hf = H[free][:, free] if fixed.any() else H
    c, info = dpotrf(Hf, lower=1, clean=0)
    if info != 0:  # not positive definite on this subspace: least squares
        return np.linalg.lstsq(Hf, rhs, rcond=None)[0]
    return dpotrs(c, rhs, lower=1)[0]


__all__ = ["solve_box_qp", "BoxQPResult"]
