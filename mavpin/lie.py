"""Lie-group operators of SO(3) and SE(3) (thesis ch. 2), written once for numpy and CasADi.

Every function takes numpy arrays (or lists) and returns numpy arrays, or takes CasADi
``SX``/``MX``/``DM`` and returns the same CasADi type (see :mod:`mavpin.backend`).

Conventions (``docs/conventions.md``)
------------------------------------
* Twist ``V = (ω, v)``: angular velocity first [rad/s], then linear velocity of the frame
  origin [m/s], both in the frame the twist is expressed in. ``[V] = [[ [ω], v ], [0, 0]]``.
* Wrench ``F = (τ, f)``: moment about the frame origin [N·m] first, then force [N].
* ``T_ab = [[R_ab, p_ab], [0, 1]]`` is the pose of ``{b}`` in ``{a}`` [m].
* Exponential coordinates ``S = (r, s)`` of ``T``: ``T = exp([S])`` with ``[S]`` as a twist
  matrix, ``x = ‖r‖`` the rotation angle [rad] (thesis §2.3).
* Spatial inertia ``G`` (6×6, thesis order): ``[[I_o, m[c]], [-m[c], m·1]]`` about the frame
  origin ``o``, ``c`` the centre of mass in that frame [kg, kg·m, kg·m²].

Removable singularities at ``x → 0`` are handled by series branches selected with
``ops.if_else`` on ``x²``; the closed-form branch is evaluated at a guarded ``x`` so that
values *and* CasADi derivatives stay finite at ``S = 0``.
"""
from __future__ import annotations

from fractions import Fraction
from math import comb, factorial

import casadi as ca
import numpy as np

from mavpin.backend import NUMPY, lift, ops

# --------------------------------------------------------------------------------------------
# backend helpers


def _vec(o, x, n=None):
    """A vector: 1-D numpy array or CasADi column; ``n`` components if given (else ValueError)."""
    x = lift(o, x)
    x = x.ravel() if o is NUMPY else ca.vec(x)
    if n is not None and x.shape[0] != n:
        raise ValueError(f"mavpin.lie: expected a {n}-vector, got {x.shape[0]} components")
    return x


def _mat(o, X, n):
    """An ``n``×``n`` matrix (else ValueError)."""
    X = lift(o, X)
    if tuple(X.shape) != (n, n):
        raise ValueError(f"mavpin.lie: expected a {n}x{n} matrix, got shape {tuple(X.shape)}")
    return X


# --------------------------------------------------------------------------------------------
# coefficient functions with series branches

_SMALL = 1.0  # series branch for x² < _SMALL; the closed-form branch never sees x < 1
_N_TERMS = 12  # truncation error < 1e-17 relative for every series below at x² < 1


def _bernoulli(n: int) -> Fraction:
    """Bernoulli number B_n (B_1 = -1/2 convention), exact."""
    b = [Fraction(1)]
    for m in range(1, n + 1):
        b.append(-sum(comb(m + 1, k) * b[k] for k in range(m)) / (m + 1))
    return b[n]


def _series(term) -> tuple[float, ...]:
    return tuple(float(term(k)) for k in range(_N_TERMS))


# Taylor coefficients in x² (k-th entry multiplies x^(2k)), derived exactly.
_SER_A = _series(lambda k: Fraction((-1) ** k, factorial(2 * k + 1)))            # sin x / x
_SER_B = _series(lambda k: Fraction((-1) ** k, factorial(2 * k + 2)))            # (1 - cos x)/x²
_SER_C = _series(lambda k: Fraction((-1) ** k, factorial(2 * k + 3)))            # (x - sin x)/x³
_SER_D = _series(lambda k: Fraction((-1) ** (k + 1) * (2 * k + 2), factorial(2 * k + 4)))  # see _d
_SER_E = _series(lambda k: Fraction((-1) ** (k + 1) * (2 * k + 2), factorial(2 * k + 5)))  # see _e
_SER_INV = _series(lambda k: (-1) ** k * _bernoulli(2 * k + 2) / factorial(2 * k + 2))  # see _g
_SER_ASIN = _series(lambda k: Fraction(factorial(2 * k), 4 ** k * factorial(k) ** 2 * (2 * k + 1)))
# ^ asin(s)/s, for θ/sin θ in log3


def _horner(coeffs, x2):
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = acc * x2 + c
    return acc


def _coef(o, x2, series, closed, small=_SMALL):
    """``series(x²)`` if ``x² < small`` else ``closed(o, x)``, with ``x`` guarded away from 0."""
    is_small = x2 < small
    x = o.sqrt(o.if_else(is_small, 1.0, x2))
    return o.if_else(is_small, _horner(series, x2), closed(o, x))


def _a(o, x2):  # sin x / x
    return _coef(o, x2, _SER_A, lambda o, x: o.sin(x) / x)


def _b(o, x2):  # (1 - cos x) / x², written 2 sin²(x/2)/x² (no cancellation)
    return _coef(o, x2, _SER_B, lambda o, x: 2.0 * (o.sin(x / 2) / x) ** 2)


def _c(o, x2):  # (x - sin x) / x³
    return _coef(o, x2, _SER_C, lambda o, x: (x - o.sin(x)) / x ** 3)


def _d(o, x2):  # (x sin x - 2 + 2 cos x) / x⁴  (= b'(x)/x for b = (1-cos x)/x²)
    return _coef(o, x2, _SER_D, lambda o, x: (x * o.sin(x) - 4.0 * o.sin(x / 2) ** 2) / x ** 4)


def _e(o, x2):  # (3 sin x - 2x - x cos x) / x⁵  (= c'(x)/x for c = (x-sin x)/x³)
    return _coef(o, x2, _SER_E, lambda o, x: (3.0 * o.sin(x) - 2.0 * x - x * o.cos(x)) / x ** 5)


def _g(o, x2):  # (1 - (x/2) cot(x/2)) / x², the [r]² coefficient of P⁻¹ and Q⁻¹ (x < 2π)
    return _coef(o, x2, _SER_INV,
                 lambda o, x: 1.0 / x ** 2 - o.cos(x / 2) / (2.0 * x * o.sin(x / 2)))


# --------------------------------------------------------------------------------------------
# so(3), se(3) matrices and adjoints


def skew(w):
    """``[w]`` (3×3) with ``[w] u = w × u``."""
    o = ops(w)
    w = _vec(o, w, 3)
    return o.mat([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def unskew(W):
    """The vector ``w`` of a skew-symmetric 3×3 ``W = [w]`` (the antisymmetric part is used)."""
    o = ops(W)
    W = _mat(o, W, 3)
    return o.vec(0.5 * (W[2, 1] - W[1, 2]), 0.5 * (W[0, 2] - W[2, 0]), 0.5 * (W[1, 0] - W[0, 1]))


def se3(R, p):
    """The 4×4 homogeneous transform ``[[R, p], [0, 1]]`` (``p`` in metres)."""
    o = ops(R, p)
    return o.block([[_mat(o, R, 3), o.hcat([_vec(o, p, 3)])], [o.zeros(1, 3), o.eye(1)]])


def inverse(T):
    """``T⁻¹ = [[Rᵀ, -Rᵀ p], [0, 1]]``."""
    o = ops(T)
    T = _mat(o, T, 4)
    R, p = T[0:3, 0:3], _vec(o, T[0:3, 3])
    return se3(R.T, -(R.T @ p))


def twist_matrix(V):
    """``[V] = [[ [ω], v ], [0, 0]]`` (4×4) of a twist ``V = (ω, v)`` (thesis eq. 2.1.6)."""
    o = ops(V)
    V = _vec(o, V, 6)
    return o.block([[skew(V[0:3]), o.hcat([V[3:6]])], [o.zeros(1, 4)]])


def adjoint(T):
    """``[Ad_T] = [[R, 0], [[p]R, R]]`` (6×6, thesis order) so that ``V_a = [Ad_{T_ab}] V_b``."""
    o = ops(T)
    T = _mat(o, T, 4)
    R, p = T[0:3, 0:3], _vec(o, T[0:3, 3])
    return o.block([[R, o.zeros(3, 3)], [skew(p) @ R, R]])


def ad(V):
    """``[ad_V] = [[ [ω], 0 ], [ [v], [ω] ]]`` (6×6, thesis eq. 2.1.8); ``[ad_V] W = [V, W]``."""
    o = ops(V)
    V = _vec(o, V, 6)
    W, U = skew(V[0:3]), skew(V[3:6])
    return o.block([[W, o.zeros(3, 3)], [U, W]])


def coadjoint(V):
    """``[ad_V]ᵀ``, the 6×6 operator of the wrench term ``[ad_V]ᵀ G V`` (thesis eq. 2.1.9)."""
    return ad(V).T


# --------------------------------------------------------------------------------------------
# frame changes and the rigid-body equation (thesis §2.1–2.2)


def transform_twist(V_b, T_ab):
    """Twist of ``{b}`` from ``{b}`` coordinates to ``{a}``: ``V_a = [Ad_{T_ab}] V_b`` (eq. 2.2.10)."""
    o = ops(V_b, T_ab)
    return adjoint(_mat(o, T_ab, 4)) @ _vec(o, V_b, 6)


def transform_wrench(F_b, T_ba):
    """Wrench from ``{b}`` to ``{a}``: ``F_a = [Ad_{T_ba}]ᵀ F_b`` (eq. 2.2.11); ``T_ba`` = pose of ``{a}`` in ``{b}``."""
    o = ops(F_b, T_ba)
    return adjoint(_mat(o, T_ba, 4)).T @ _vec(o, F_b, 6)


def transform_inertia(G_b, T_ba):
    """Spatial inertia from ``{b}`` to ``{a}``: ``G_a = [Ad_{T_ba}]ᵀ G_b [Ad_{T_ba}]`` (eq. 2.2.12)."""
    o = ops(G_b, T_ba)
    A = adjoint(_mat(o, T_ba, 4))
    return A.T @ _mat(o, G_b, 6) @ A


def spatial_inertia(mass, com, I_com):
    """Spatial inertia ``G`` (6×6, thesis order) about the origin of a frame ``{a}``.

    ``mass`` [kg]; ``com`` the centre of mass in ``{a}`` [m]; ``I_com`` the 3×3 rotational inertia
    about the centre of mass, axes of ``{a}`` [kg·m²]. Result
    ``[[I_com - m[c]², m[c]], [-m[c], m·1]]``, i.e. eq. 2.1.7 moved by eq. 2.2.12.
    """
    o = ops(mass, com, I_com)
    C = skew(_vec(o, com, 3))
    m = lift(o, mass) if o is NUMPY else mass
    return o.block([[_mat(o, I_com, 3) - m * (C @ C), m * C], [-m * C, m * o.eye(3)]])


def rigid_body_wrench(G, V, V_dot):
    """Newton–Euler wrench ``F = G V̇ − [ad_V]ᵀ G V`` (thesis eq. 2.1.9), all in one body frame.

    ``G`` spatial inertia about the frame origin, ``V`` body twist (ω, v), ``V_dot`` its time
    derivative [rad/s², m/s²]; returns the total wrench (τ, f) acting on the body [N·m, N].
    """
    o = ops(G, V, V_dot)
    G, V = _mat(o, G, 6), _vec(o, V, 6)
    return G @ _vec(o, V_dot, 6) - ad(V).T @ (G @ V)


# --------------------------------------------------------------------------------------------
# exponential coordinates (thesis §2.3)


def exp3(r):
    """``e^{[r]} = I + (sin x/x)[r] + ((1−cos x)/x²)[r]²``, ``x = ‖r‖`` [rad] (thesis §2.3)."""
    o = ops(r)
    r = _vec(o, r, 3)
    x2, K = o.sumsqr(r), skew(r)
    return o.eye(3) + _a(o, x2) * K + _b(o, x2) * (K @ K)


def P_matrix(r):
    """``P = ∫₀¹ e^{[r]τ} dτ = I + ((1−cos x)/x²)[r] + ((x−sin x)/x³)[r]²`` (thesis §2.3).

    The left Jacobian of SO(3); ``exp6(r, s)`` has translation ``P s``.
    """
    o = ops(r)
    r = _vec(o, r, 3)
    x2, K = o.sumsqr(r), skew(r)
    return o.eye(3) + _b(o, x2) * K + _c(o, x2) * (K @ K)


def P_inv(r):
    """``P⁻¹ = I − ½[r] + ((1 − (x/2)cot(x/2))/x²)[r]²`` (valid for ``‖r‖ < 2π``)."""
    o = ops(r)
    r = _vec(o, r, 3)
    K = skew(r)
    return o.eye(3) - 0.5 * K + _g(o, o.sumsqr(r)) * (K @ K)


def exp6(S):
    """``T = exp([S]) = [[e^{[r]}, P s], [0, 1]]`` for ``S = (r, s)`` (4×4, thesis §2.3)."""
    o = ops(S)
    S = _vec(o, S, 6)
    return se3(exp3(S[0:3]), P_matrix(S[0:3]) @ S[3:6])


def log3(R):
    """Rotation vector ``r`` with ``e^{[r]} = R``, ``‖r‖ ∈ [0, π]`` [rad].

    Angle ``θ = atan2(‖w‖, (tr R − 1)/2)`` with ``[w]`` the antisymmetric part of ``R``;
    ``r = (θ/sin θ) w`` away from ``π``, and near ``π`` the axis from the symmetric part
    ``(R + Rᵀ)/2 − cos θ·1 = (1 − cos θ) k kᵀ`` (column of the largest diagonal entry), its sign
    taken from ``w``. At ``θ = π`` exactly either of ``±r`` is returned.
    """
    o = ops(R)
    R = _mat(o, R, 3)
    w = unskew(R)
    s2 = o.sumsqr(w)  # sin²θ
    cth = 0.5 * (o.trace(R) - 1.0)
    # ordinary branch: r = (θ / sin θ) w ; θ/sinθ = asin(s)/s by series for small s (then θ < π/2)
    f = _coef(o, s2, _SER_ASIN, lambda o, s: o.arctan2(s, cth) / s, small=1e-2)
    near_pi = cth < -0.7
    # near-π branch: guarded so that it stays finite when not selected
    omc = o.if_else(near_pi, 1.0 - cth, 1.0)
    B = 0.5 * (R + R.T) - cth * o.eye(3)
    b0, b1, b2 = B[0, 0], B[1, 1], B[2, 2]
    pick0 = (b0 >= b1) * (b0 >= b2)
    pick1 = (1 - pick0) * (b1 >= b2)
    col = o.if_else(pick0, _vec(o, B[:, 0]), o.if_else(pick1, _vec(o, B[:, 1]), _vec(o, B[:, 2])))
    bjj = o.if_else(pick0, b0, o.if_else(pick1, b1, b2))
    bjj = o.if_else(near_pi, bjj, 1.0)
    k = col / o.sqrt(omc * bjj)
    k = o.if_else(o.dot(k, w) < 0, -k, k)
    theta = o.arctan2(o.sqrt(o.if_else(near_pi, s2, 1.0)), cth)
    return o.if_else(near_pi, theta * k, f * w)



def log3_batch(R: np.ndarray) -> np.ndarray:
    """:func:`log3` of a stack of rotations ``R`` (K×3×3, numpy) → (K, 3) [rad], vectorised.

    The ordinary branch ``r = (θ / sin θ) w`` over the whole stack; rotations of angle beyond π/2
    (``cos θ < 0``, where that branch loses accuracy towards π) go through :func:`log3` one by
    one. Equal to :func:`log3` row by row to rounding (tested). For numpy only (a planner's
    initial guess, before every solve); CasADi expressions take :func:`log3`.
    """
    R = np.asarray(R, dtype=float)
    if R.ndim != 3 or R.shape[1:] != (3, 3):
        raise ValueError(f"log3_batch expects a (K, 3, 3) stack of rotations, got shape {R.shape}")
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.linalg.norm(w, axis=1)  # sin θ
    c = 0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0)  # cos θ
    tiny = s < 1e-6
    f = np.where(tiny, 1.0 + s * s / 6.0, np.arctan2(s, c) / np.where(tiny, 1.0, s))  # θ / sin θ
    out = w * f[:, None]
    for k in np.flatnonzero(c < 0.0):
        out[k] = log3(R[k])
    return out

def log6(T):
    """Exponential coordinates ``S = (r, s)`` of ``T``: ``r = log3(R)``, ``s = P(r)⁻¹ p`` (§2.3)."""
    o = ops(T)
    T = _mat(o, T, 4)
    r = log3(T[0:3, 0:3])
    return o.vec(r, P_inv(r) @ _vec(o, T[0:3, 3]))


# --------------------------------------------------------------------------------------------
# time derivatives of the exponential (thesis §2.4)


def Q_matrix(r):
    """``Q = ∫₀¹ e^{−[r]τ} dτ = I − ((1−cos x)/x²)[r] + ((x−sin x)/x³)[r]²`` (thesis §2.4).

    ``Ṙ = R [Q ṙ]`` for ``R = e^{[r]}``: the right Jacobian of SO(3). (The extracted thesis text
    lost the final ``[r]²``; see ``docs/errata-lie.md``.)
    """
    o = ops(r)
    r = _vec(o, r, 3)
    x2, K = o.sumsqr(r), skew(r)
    return o.eye(3) - _b(o, x2) * K + _c(o, x2) * (K @ K)


def Q_inv(r):
    """``Q⁻¹ = I + ½[r] + ((1 − (x/2)cot(x/2))/x²)[r]²`` (valid for ``‖r‖ < 2π``)."""
    o = ops(r)
    r = _vec(o, r, 3)
    K = skew(r)
    return o.eye(3) + 0.5 * K + _g(o, o.sumsqr(r)) * (K @ K)


def P_dot(r, r_dot):
    """``Ṗ`` (3×3) for ``P = P_matrix(r)`` along ``ṙ`` (thesis §2.4)::

        Ṗ = D (rᵀṙ)[r] + B [ṙ] + C ([ṙ][r] + [r][ṙ]) + E (rᵀṙ)[r]²

    with ``B = (1−cos x)/x²``, ``C = (x−sin x)/x³``, ``D = (x sin x − 2 + 2cos x)/x⁴``,
    ``E = (3 sin x − 2x − x cos x)/x⁵``.
    """
    o = ops(r, r_dot)
    r, rd = _vec(o, r, 3), _vec(o, r_dot, 3)
    x2, K, Kd = o.sumsqr(r), skew(r), skew(rd)
    rr = o.dot(r, rd)
    return (_d(o, x2) * rr) * K + _b(o, x2) * Kd + _c(o, x2) * (Kd @ K + K @ Kd) \
        + (_e(o, x2) * rr) * (K @ K)


def exp6_dot(S, S_dot):
    """``Ṫ = [[Ṙ, Ṗ s + P ṡ], [0, 0]]`` with ``Ṙ = R [Q ṙ]`` (4×4, thesis §2.4)."""
    o = ops(S, S_dot)
    S, Sd = _vec(o, S, 6), _vec(o, S_dot, 6)
    r, s, rd, sd = S[0:3], S[3:6], Sd[0:3], Sd[3:6]
    R = exp3(r)
    pd = P_dot(r, rd) @ s + P_matrix(r) @ sd
    return o.block([[R @ skew(Q_matrix(r) @ rd), o.hcat([pd])], [o.zeros(1, 4)]])


def body_twist_from_exp_coords(S, S_dot):
    """Body twist ``V = (ω, v)`` with ``[V] = T⁻¹ Ṫ``, ``T = exp6(S)`` (thesis §2.4, chapter 4).

    ``ω = Q ṙ``, ``v = Rᵀ (Ṗ s + P ṡ)`` [rad/s, m/s], in the moving frame ``T``.
    """
    o = ops(S, S_dot)
    S, Sd = _vec(o, S, 6), _vec(o, S_dot, 6)
    r, s, rd, sd = S[0:3], S[3:6], Sd[0:3], Sd[3:6]
    v = exp3(r).T @ (P_dot(r, rd) @ s + P_matrix(r) @ sd)
    return o.vec(Q_matrix(r) @ rd, v)


def _dexp_block(o, r, s):
    """``M`` (3×3) with ``M ṙ = Rᵀ Ṗ(r, ṙ) s``: the lower-left block of :func:`dexp`."""
    x2, K, Ks = o.sumsqr(r), skew(r), skew(s)
    Kr_s = K @ s
    Pd_s = (_d(o, x2) * o.outer(Kr_s, r) - _b(o, x2) * Ks
            - _c(o, x2) * (skew(Kr_s) + K @ Ks) + _e(o, x2) * o.outer(K @ Kr_s, r))
    return exp3(r).T @ Pd_s


def dexp(S):
    """Right Jacobian of SE(3) in thesis order: ``V = dexp(S) Ṡ`` for ``[V] = T⁻¹Ṫ``, ``T = exp6(S)``.

    ``dexp(S) = [[Q, 0], [M, Q]]`` with ``M ṙ = Rᵀ Ṗ(r, ṙ) s`` (6×6). Equals Pinocchio's
    ``Jexp6`` (LOCAL convention) with rows and columns reordered to (ω, v).
    """
    o = ops(S)
    S = _vec(o, S, 6)
    r, s = S[0:3], S[3:6]
    Q = Q_matrix(r)
    return o.block([[Q, o.zeros(3, 3)], [_dexp_block(o, r, s), Q]])


def dexp_inv(S):
    """Inverse of :func:`dexp`: ``Ṡ = dexp_inv(S) V`` (6×6, ``‖r‖ < 2π``).

    ``[[Q⁻¹, 0], [−Q⁻¹ M Q⁻¹, Q⁻¹]]``; equals Pinocchio's ``Jlog6`` of ``exp6(S)`` reordered.
    """
    o = ops(S)
    S = _vec(o, S, 6)
    r, s = S[0:3], S[3:6]
    Qi = Q_inv(r)
    return o.block([[Qi, o.zeros(3, 3)], [-(Qi @ _dexp_block(o, r, s) @ Qi), Qi]])


def dexp_inv_series(S, V, order: int = 2):
    """``dexp⁻¹(S) V`` by its series truncated after the ``[ad_S]^order`` term (6-vector):

        ``Σ_{k=0}^{order} (−1)^k (B_k / k!) [ad_S]^k V = V + ½[ad_S]V + (1/12)[ad_S]²V − (1/720)[ad_S]⁴V + …``

    (``B_k`` the Bernoulli numbers, ``B_1 = −½``; thesis order ``(ω, v)`` for ``S`` and ``V``). The
    exact operator is :func:`dexp_inv` (``Ṡ = dexp_inv(S) V`` for ``[V] = T⁻¹Ṫ``, ``T = exp6(S)``);
    the truncation error is ``O(‖S‖^{order+1} ‖V‖)`` (``order + 2`` for even ``order``). A
    Runge–Kutta–Munthe-Kaas method of order ``p`` keeps its order with ``order ≥ p − 2``
    (Munthe-Kaas 1999): the RKMK4 steps of the SE(3) shooting transcription and of the replay use
    ``order = 2``, the series being cheaper than the exact operator in symbolic stage code.
    """
    if not (isinstance(order, int) and order >= 0):
        raise ValueError(f"dexp_inv_series: order = {order!r}; it must be an integer ≥ 0")
    o = ops(S, V)
    adS = ad(S)
    out = w = _vec(o, V, 6)
    for k in range(1, order + 1):
        w = adS @ w
        c = (-1) ** k * _bernoulli(k) / factorial(k)
        if c:  # (w · numerator) / denominator: 1/12 is not a binary fraction, divide exactly once
            out = out + (w if c.numerator == 1 else c.numerator * w) / c.denominator
    return out


# --------------------------------------------------------------------------------------------
# the Cayley map of SO(3): a rational retraction (no trigonometry, no series branches)


def cayley3(g):
    """``cay(g) = (1 − [g]/2)⁻¹ (1 + [g]/2) = 1 + ([g] + ½[g]²) / (1 + ‖g‖²/4)`` (3×3).

    A rotation by the angle ``θ = 2 atan(‖g‖/2)`` about ``g``: ``g = 2 tan(θ/2) k`` (twice the
    Gibbs vector), so ``cay(g) = exp3(g) + O(‖g‖³)``. Rational in ``g``: cheap, with no removable
    singularity, and smooth everywhere; covers the rotations with ``θ < π``.
    """
    o = ops(g)
    g = _vec(o, g, 3)
    K = skew(g)
    return o.eye(3) + (K + 0.5 * (K @ K)) / (1.0 + 0.25 * o.sumsqr(g))


def cayley3_batch(g: np.ndarray) -> np.ndarray:
    """:func:`cayley3` of a stack of vectors ``g`` (K×3, numpy) → (K, 3, 3), vectorised, with
    ``[g]² = g gᵀ − ‖g‖² 1`` (equal to :func:`cayley3` row by row to rounding; tested)."""
    g = np.asarray(g, dtype=float)
    if g.ndim != 2 or g.shape[1] != 3:
        raise ValueError(f"cayley3_batch expects a (K, 3) stack of vectors, got shape {g.shape}")
    n2 = np.einsum("ki,ki->k", g, g)
    d = 1.0 / (1.0 + 0.25 * n2)
    out = (0.5 * d)[:, None, None] * (g[:, :, None] * g[:, None, :])
    diag = 1.0 - 0.5 * d * n2
    for i in range(3):
        out[:, i, i] += diag
    gd = g * d[:, None]
    out[:, 0, 1] -= gd[:, 2]
    out[:, 1, 0] += gd[:, 2]
    out[:, 0, 2] += gd[:, 1]
    out[:, 2, 0] -= gd[:, 1]
    out[:, 1, 2] -= gd[:, 0]
    out[:, 2, 1] += gd[:, 0]
    return out


def cayley3_inv(R):
    """``g`` with ``cayley3(g) = R``: ``g = 2 vee(R − Rᵀ) / (1 + tr R)`` (rotation angle ``< π``).

    Not defined at ``θ = π`` (``tr R = −1``), as the coordinates ``2 tan(θ/2) k`` are not.
    """
    o = ops(R)
    R = _mat(o, R, 3)
    w = o.vec(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    return (2.0 / (1.0 + o.trace(R))) * w


def dcayley3_inv(g, omega):
    """``ġ = (1 + ½[g] + ¼ g gᵀ) ω`` for ``R(t) = R₀ cayley3(g(t))`` with body angular velocity
    ``ω`` (``Rᵀ Ṙ = [ω]``): the exact inverse of the Cayley map's left-trivialised differential
    (the Cayley counterpart of ``Q⁻¹`` for the exponential, :func:`Q_inv`)."""
    o = ops(g, omega)
    g, omega = _vec(o, g, 3), _vec(o, omega, 3)
    return omega + 0.5 * o.cross(g, omega) + (0.25 * o.dot(g, omega)) * g
