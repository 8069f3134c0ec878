"""The shooting transcription's integrators against an independent fine integration.

The reference integrates the same rigid-body equations (``Ṙ = R[ω]``, ``ṗ = R v``,
``V̇ = f(R, V, θ̇²)``, ``ẇ = u``) with classical RK4 on the 12-dimensional embedding ``(R, p)``
and 1000 steps (global error ~1e−14 at h = 0.1 s): no Lie-group machinery, no chart. Each integrator's one-interval map, read back
through its chart, must match it, with the local error shrinking as its order says.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mavpin import lie
from optimal_control.plant import phantom2_table_4_1
from optimal_control.problem import make_objective
from optimal_control.transcriptions import shooting
from optimal_control.transcriptions.shooting import DEFAULT_STEPS, INTEGRATORS, MultipleShooting

ORDER = {"so3xr3-cayley-rk5": 5, "so3xr3-cayley-rk4": 4, "se3-exp-rk4": 4}
# bound on the pose and twist errors of one interval of 0.1 s at default steps (measured 3e−7 for
# rk5 with one step, 2e−6 for both rk4 with two steps, on these seeds)
BOUND = {"so3xr3-cayley-rk5": 1e-6, "so3xr3-cayley-rk4": 5e-6, "se3-exp-rk4": 5e-6}


@pytest.fixture(scope="module")
def plant():
    return phantom2_table_4_1()


def _transcription(plant, integrator):
    return MultipleShooting(plant, 2, make_objective("min_torque", plant), compiled=False,
                            integrator=integrator)


def _reference(plant, scale, R, p, V, w, u, h, n=1000):
    def rates(y):
        R, p, V, w = y[0:9].reshape(3, 3), y[9:12], y[12:18], y[18:]
        Vd = plant.body_acceleration(R, V, (scale * w) ** 2)
        return np.concatenate([(R @ lie.skew(V[0:3])).ravel(), R @ V[3:6], Vd, u])

    y = np.concatenate([R.ravel(), p, V, w])
    dt = h / n
    for _ in range(n):
        k1 = rates(y)
        k2 = rates(y + 0.5 * dt * k1)
        k3 = rates(y + 0.5 * dt * k2)
        k4 = rates(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[0:9].reshape(3, 3), y[9:12], y[12:18], y[18:]


def _case(seed):
    g = np.random.default_rng(seed)
    T0 = lie.se3(lie.exp3(g.normal(size=3)), g.normal(size=3))
    T1 = lie.se3(T0[:3, :3] @ lie.exp3(0.2 * g.normal(size=3)), T0[:3, 3] + g.normal(size=3))
    xi = np.concatenate([0.1 * g.normal(size=3), 0.1 * g.normal(size=3)])
    V = np.concatenate([g.normal(size=3), 2.0 * g.normal(size=3)])  # up to a few rad/s and m/s
    w = 1.0 + 0.1 * g.normal(size=4)
    u = 0.5 * g.normal(size=4)
    return T0, T1, xi, V, w, u


def _errors(tr, plant, T0, T1, xi, V, w, u, h):
    """Pose, twist and speed errors of one interval of length ``h``."""
    from optimal_control.guess import Guess

    guess = Guess(np.array([0.0, h, 2 * h]), np.array([T0, T1, T1]), np.zeros((3, 6)), np.ones((3, 4)))
    P = np.asarray(tr.parameters(_dummy_problem(plant), guess))[1:1 + shooting._NP]
    x = np.concatenate([xi, V, w])
    xn, _ = tr.stage(x, u, P, h)
    xn = np.asarray(xn).ravel()
    Tn = tr.chart_pose(T1, xn[0:6])
    Ts = tr.chart_pose(T0, xi)
    Rr, pr, Vr, wr = _reference(plant, tr.speed_scale, Ts[:3, :3], Ts[:3, 3], V, w, u, h)
    return (np.linalg.norm(lie.log3(Rr.T @ Tn[:3, :3])) + np.linalg.norm(pr - Tn[:3, 3]),
            np.linalg.norm(Vr - xn[6:12]), np.linalg.norm(wr - xn[12:]))


def _dummy_problem(plant):
    from optimal_control.problem import OCProblem

    return OCProblem.point_to_point(plant, (1.0, 0.0, 0.0), 0.0, duration=0.2)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_one_interval_matches_a_fine_reference(plant, integrator):
    """At the thesis's interval h = 0.1 s the one-interval map is accurate to ~1e−6 or better."""
    tr = _transcription(plant, integrator)
    assert tr.steps == DEFAULT_STEPS[integrator]
    for seed in range(3):
        pose, twist, speed = _errors(tr, plant, *_case(seed), h=0.1)
        assert pose < BOUND[integrator] and twist < BOUND[integrator], (integrator, seed, pose, twist)
        assert speed < 1e-11  # ẇ = u is integrated exactly (the reference's round-off: 4e−13)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_local_error_shrinks_with_the_order(plant, integrator):
    """Halving h divides the local error by about 2^(order+1)."""
    tr = _transcription(plant, integrator)
    case = _case(7)
    e1 = _errors(tr, plant, *case, h=0.2)[0]
    e2 = _errors(tr, plant, *case, h=0.1)[0]
    expected = 2.0 ** (ORDER[integrator] + 1)
    assert 0.5 * expected < e1 / e2 < 2.0 * expected, (integrator, e1, e2, e1 / e2)
