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

from .problem import OCProblem


@dataclass(frozen=True)
class Guess:
    """Node trajectories: times (N+1,), poses (N+1,4,4), twists (N+1,6), speeds (N+1,n)."""

    times: np.ndarray
    poses: np.ndarray
    twists: np.ndarray
    speeds: np.ndarray
    label: str = "reference"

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
