"""The thesis's transcription (§4.2–4.3): every state component a cubic spline.

The state ``X = (S, V, Θ) ∈ R¹⁶`` (exponential coordinates ``S = (r, s)`` of ``T_sb``, body twist
``V``, rotor speeds ``Θ``) is, component by component, the C² cubic interpolating spline of
its values at the ``N + 1`` knots ``t_j = j tf/N`` with *not-a-knot* end conditions (MATLAB's
``spline``; the thesis names "specific points for a cubic spline" as its spline parameters).
Decision variables are the knot values ``y_j`` and knot slopes ``m_j`` of all 16 components,
tied by the spline equations ``m_{j−1} + 4 m_j + m_{j+1} = 3 (y_{j+1} − y_{j−1}) / h`` and the
not-a-knot conditions, so that between knots every component is the cubic Hermite segment of
``(y_j, m_j, y_{j+1}, m_{j+1})``. At the knots (the collocation points) the NLP enforces

* the kinematics ``[V] = T⁻¹ Ṫ`` (eq. 4.1.6) through the derivative of ``exp`` (§2.4):
  ``V = body_twist_from_exp_coords(S, Ṡ)``;
* the dynamics ``G_grav + K diag(Θ) Θ = G V̇ − [ad_V]ᵀ G V`` (eq. 4.1.5);

the boundary conditions ``X(0) = X_0``, ``X(tf) = X_f`` (eq. 4.1.2–3, ``S = log T``) and the
rotor-speed bounds (eq. 4.1.4) at the knots. As in the thesis ("``J_i`` for each rotor and each
time step") the objective is the running cost summed over the knots (trapezoidal weights).
Rotor speeds between knots follow the cubic spline; the replay uses exactly that.

The exponential coordinates are global: this transcription needs rotation angles below ``π``
along the path, as in the thesis.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from mavpin import lie

from ..guess import Guess
from ..problem import OCProblem
from .base import NLP, Transcription, Unpacked



def _hermite(s: float, h: float) -> np.ndarray:
    """Weights of ``(y_0, m_0, y_1, m_1)`` for the cubic Hermite value at local ``s ∈ [0, 1]``."""
    return np.array([2 * s**3 - 3 * s**2 + 1, h * (s**3 - 2 * s**2 + s), -2 * s**3 + 3 * s**2, h * (s**3 - s**2)])


class ThesisSplines(Transcription):
    """Cubic-spline collocation in exponential coordinates (see module docstring)."""

    name = "splines"
    speed_interpolation = "cubic B-spline"

    def _build(self) -> NLP:
        N, n, sc, plant = self.N, self.n, self.speed_scale, self.plant
        ns = 12 + n
        Y = ca.SX.sym("Y", ns, N + 1)
        M = ca.SX.sym("M", ns, N + 1)
        tf = ca.SX.sym("tf")
        S0, Sf = ca.SX.sym("S0", 6), ca.SX.sym("Sf", 6)
        V0, Vf = ca.SX.sym("V0", 6), ca.SX.sym("Vf", 6)
        w0, wf = ca.SX.sym("w0", n), ca.SX.sym("wf", n)
        lo, hi = ca.SX.sym("lo", n), ca.SX.sym("hi", n)
        h = tf / N
        g, lbg, ubg = [], [], []

        def eq(expr):
            g.append(expr)
            lbg.extend([0.0] * expr.numel())
            ubg.extend([0.0] * expr.numel())

        # spline equations (C² interpolation, not-a-knot ends)
        eq(2 * (Y[:, 0] - 2 * Y[:, 1] + Y[:, 2]) + h * (M[:, 0] - M[:, 2]))
        for j in range(1, N):
            eq(h * (M[:, j - 1] + 4 * M[:, j] + M[:, j + 1]) - 3 * (Y[:, j + 1] - Y[:, j - 1]))
        eq(2 * (Y[:, N - 2] - 2 * Y[:, N - 1] + Y[:, N]) + h * (M[:, N - 2] - M[:, N]))
        J = 0
        for j in range(N + 1):
            S, V, w = Y[0:6, j], Y[6:12, j], Y[12:ns, j]
            Sd, Vd = M[0:6, j], M[6:12, j]
            eq(lie.body_twist_from_exp_coords(S, Sd) - V)
            eq(Vd - plant.body_acceleration(lie.exp3(S[0:3]), V, (sc * w) ** 2))
            g += [w - lo, hi - w]
            lbg += [0.0] * (2 * n)
            ubg += [np.inf] * (2 * n)
            weight = 0.5 if j in (0, N) else 1.0
            J = J + weight * h * self.running_cost(w)
        eq(ca.vertcat(Y[0:6, 0] - S0, Y[6:12, 0] - V0, Y[12:ns, 0] - w0))
        eq(ca.vertcat(Y[0:6, N] - Sf, Y[6:12, N] - Vf, Y[12:ns, N] - wf))
        p = ca.vertcat(tf, S0, Sf, V0, Vf, w0, wf, lo, hi)
        return NLP(x=ca.vertcat(ca.vec(Y), ca.vec(M)), p=p, f=J / (self.hover_rate * tf),
                   g=ca.vertcat(*g), lbg=np.array(lbg), ubg=np.array(ubg), J=J,
                   equality=[a == b for a, b in zip(lbg, ubg)])

    # -- numeric maps ------------------------------------------------------------------
    def parameters(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        sc = self.speed_scale
        return np.concatenate([[problem.duration], lie.log6(problem.initial.pose), lie.log6(problem.final.pose),
                               problem.initial.twist, problem.final.twist,
                               problem.initial.speeds / sc, problem.final.speeds / sc,
                               problem.speed_min / sc, problem.speed_max / sc])

    def bounds(self, problem: OCProblem, guess: Guess | None = None):
        nx = 2 * (12 + self.n) * (self.N + 1)
        return np.full(nx, -np.inf), np.full(nx, np.inf)

    def initial_point(self, problem: OCProblem, guess: Guess) -> np.ndarray:
        if guess.N != self.N:
            raise ValueError(f"initial guess has {guess.N} intervals; the NLP has N={self.N}")
        sc = self.speed_scale
        S = np.array([lie.log6(T) for T in guess.poses])
        Y = np.concatenate([S, guess.twists, guess.speeds / sc], axis=1)  # (N+1, ns)
        M = np.gradient(Y, problem.duration / self.N, axis=0)
        return np.concatenate([Y.T.flatten(order="F"), M.T.flatten(order="F")])

    def unpack(self, problem: OCProblem, guess: Guess, x: np.ndarray) -> Unpacked:
        N, n, sc = self.N, self.n, self.speed_scale
        ns = 12 + n
        x = np.asarray(x, dtype=float).ravel()
        Y = x[:ns * (N + 1)].reshape(ns, N + 1, order="F")
        M = x[ns * (N + 1):].reshape(ns, N + 1, order="F")
        tf = problem.duration
        h = tf / N
        t = np.linspace(0.0, tf, N + 1)
        poses = np.array([lie.exp6(Y[0:6, k]) for k in range(N + 1)])

        def speed_function(tq: float, _Y=Y[12:ns], _M=M[12:ns]) -> np.ndarray:
            j = int(min(max(np.floor(tq / h), 0), N - 1))
            s = min(max(tq / h - j, 0.0), 1.0)
            wts = _hermite(s, h)
            return sc * (wts[0] * _Y[:, j] + wts[1] * _M[:, j] + wts[2] * _Y[:, j + 1] + wts[3] * _M[:, j + 1])

        return Unpacked(t, poses, Y[6:12].T.copy(), sc * Y[12:ns].T.copy(), speed_function, "cubic spline")
