"""Dense convex QPs with simple bounds, warm-started: ``min ½ xᵀHx + gᵀx  s.t.  l ≤ x ≤ u``.

The QPs of the real-time iterations (:mod:`optimal_control.rti`): a few hundred variables, the
rotor speeds of the horizon, most of them free while the vehicle tracks and most of them at a
bound in a saturated manoeuvre. :func:`solve_box_qp` starts from the previous control step's
working set with primal-dual active-set steps (one or two factorisations when the set hardly
changes), falls back on an interior-point method (about ten factorisations whatever the active
set) when they do not settle, and ends with the exact active set (the primal active-set method,
Nocedal & Wright, *Numerical Optimization*, Algorithm 16.3, for bounds only), so the answer is the
QP's solution to rounding. ``H`` must be positive definite (the Gauss–Newton Hessians are, by
their rotor-torque and speed-rate residuals).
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

    1. Primal-dual active-set steps (Hintermüller, Ito & Kunisch, SIAM J. Optim. 13, 2003): solve
       on the free variables of the working set, then move every variable whose value or
       multiplier has the wrong sign to the other side at once. From the previous control step's
       working set this ends in one or two factorisations of ``H_FF``; it stops when the set
       repeats (the exact solution) or after :data:`ACTIVE_SET_STEPS`.
    2. If it did not settle (it can cycle when many bounds change at once, as in a saturated
       manoeuvre), a primal-dual interior-point method (:func:`_interior_point`, Mehrotra's
       predictor-corrector; about ten factorisations whatever the number of active bounds)
       solves the QP, and its active set is confirmed or corrected by the primal active-set
       method (every iterate feasible; one bound in or out per step; it terminates).
    """
    n = g.size
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    W = np.zeros(n, np.int8) if active is None else np.array(active, np.int8)
    W[(W < 0) & ~np.isfinite(lo)] = 0
    W[(W > 0) & ~np.isfinite(hi)] = 0
    scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
    it = 0
    for _ in range(ACTIVE_SET_STEPS):
        x = _solution_on(H, g, lo, hi, W)
        it += 1
        mu = -(H @ x + g)  # > 0: the variable would rather increase
        free = W == 0
        Wn = W.copy()
        Wn[free & (x < lo - tol * (1 + np.abs(lo)))] = -1
        Wn[free & (x > hi + tol * (1 + np.abs(hi)))] = 1
        Wn[((W < 0) & (mu > tol * scale)) | ((W > 0) & (mu < -tol * scale))] = 0
        if np.array_equal(Wn, W):
            return BoxQPResult(np.clip(x, lo, hi), W, it, True)
        W = Wn
    x, k = _interior_point(H, g, lo, hi, tol)
    W = _active_of(x, lo, hi)
    res = _primal_active_set(H, g, lo, hi, W, max_iter, tol)
    return BoxQPResult(res.x, res.active, it + k + res.iterations, res.converged)


ACTIVE_SET_STEPS = 4
"""Primal-dual active-set steps before the interior-point method takes over."""
IPM_ITERATIONS = 40


def _active_of(x, lo, hi, rel: float = 1e-7):
    """Working set of a point near the solution: the variables within ``rel`` of a bound."""
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    return np.where(x <= lo + rel * span, -1, np.where(x >= hi - rel * span, 1, 0)).astype(np.int8)


def _interior_point(H, g, lo, hi, tol):
    """Mehrotra's predictor-corrector for the box QP: ``(x, factorisations)``.

    With slacks ``s_l = x − l``, ``s_u = u − x`` and multipliers ``z_l, z_u ≥ 0`` the Newton
    system reduces to ``(H + Z_l/S_l + Z_u/S_u) Δx = −r_d − r_l/s_l + r_u/s_u`` (one Cholesky
    factorisation, two solves per iteration). An infinite bound is taken at
    :data:`FAR` from the other (or from 0): its slack stays large and its multiplier small."""
    n = g.size
    lo = np.where(np.isfinite(lo), lo, np.where(np.isfinite(hi), hi - FAR, -FAR))
    hi = np.where(np.isfinite(hi), hi, lo + FAR)
    x = 0.5 * (lo + hi)
    sl, su = x - lo, hi - x
    zl, zu = np.ones(n), np.ones(n)
    m = 2 * n
    scale = max(1.0, float(np.max(np.abs(g), initial=0.0)), float(np.max(np.abs(np.diag(H)), initial=0.0)))
    diag = np.arange(n)
    v = np.empty(4 * n)
    dv = np.empty(4 * n)
    k = 0
    for k in range(1, IPM_ITERATIONS + 1):
        rd = H @ x + g - zl + zu
        mu = (sl @ zl + su @ zu) / m
        if mu <= tol * scale and np.max(np.abs(rd)) <= tol * scale:
            break
        dl, du = zl / sl, zu / su
        K = H.copy()
        K[diag, diag] += dl + du
        c, info = dpotrf(K, lower=1, clean=0)
        if info != 0:
            break
        v[:n], v[n:2 * n], v[2 * n:3 * n], v[3 * n:] = sl, su, zl, zu
        # predictor (σ = 0): r_l = s_l z_l, so r_l / s_l = z_l (and r_u / s_u = z_u)
        dx = dpotrs(c, zu - zl - rd, lower=1)[0]
        dzl, dzu = -zl - dl * dx, -zu + du * dx
        a_p, a_d = _steps(v, dv, dx, dzl, dzu, n, 1.0)
        mu_aff = ((sl + a_p * dx) @ (zl + a_d * dzl) + (su - a_p * dx) @ (zu + a_d * dzu)) / m
        sm = (mu_aff / mu) ** 3 * mu
        # corrector: r_l = s_l z_l + Δx Δz_l − σμ, r_u = s_u z_u − Δx Δz_u − σμ
        rl_s = zl + (dx * dzl - sm) / sl
        ru_s = zu + (-dx * dzu - sm) / su
        dx = dpotrs(c, -rd - rl_s + ru_s, lower=1)[0]
        dzl, dzu = -rl_s - dl * dx, -ru_s + du * dx
        a_p, a_d = _steps(v, dv, dx, dzl, dzu, n, 0.995)
        x = x + a_p * dx
        sl, su = sl + a_p * dx, su - a_p * dx
        zl, zu = zl + a_d * dzl, zu + a_d * dzu
    return np.clip(x, lo, hi), k


FAR = 1e8
"""Distance at which the interior-point method places an infinite bound."""


def _steps(v, dv, dx, dzl, dzu, n, frac):
    """Largest primal and dual steps ``≤ 1`` keeping slacks and multipliers positive, times ``frac``
    (``v`` holds ``(s_l, s_u, z_l, z_u)``)."""
    dv[:n], dv[n:2 * n], dv[2 * n:3 * n], dv[3 * n:] = dx, -dx, dzl, dzu
    with np.errstate(divide="ignore"):
        r = np.where(dv < 0, -v / dv, np.inf)
    return min(1.0, frac * float(r[:2 * n].min())), min(1.0, frac * float(r[2 * n:].min()))


def _solution_on(H, g, lo, hi, W):
    """Minimiser with the variables of ``W`` at their bounds."""
    x = np.where(W < 0, lo, np.where(W > 0, hi, 0.0))
    free = W == 0
    x[free] = _free_solution(H, g, x, free)
    return x


def _primal_active_set(H, g, lo, hi, W, max_iter, tol) -> BoxQPResult:
    """The primal active-set method of the module docstring from working set ``W``."""
    n = g.size
    x = np.clip(_solution_on(H, g, lo, hi, W), lo, hi)  # a feasible start
    W = np.where(x <= lo, -1, np.where(x >= hi, 1, 0)).astype(np.int8)
    limit = 4 * n + 10 if max_iter is None else int(max_iter)
    scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
    it = 1
    while it <= limit:
        free = W == 0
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
