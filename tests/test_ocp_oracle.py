"""The block-wise NLP oracle (optimal_control.stagewise) against CasADi's own derivatives.

The shooting transcription hands the solvers hand-assembled derivatives (stage blocks gathered
into sparse matrices), interpreted or compiled into one library. Here every oracle function is
compared, at a random point with random multipliers, with what CasADi derives itself from the
same NLP written as one SX graph; then compiled and interpreted plans are compared.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from optimal_control.plant import load_plant
from optimal_control.problem import OCProblem, make_objective
from optimal_control.solve import Planner
from optimal_control.transcriptions.shooting import MultipleShooting

N = 4


@pytest.fixture(scope="module")
def plant():
    return load_plant("phantom2")  # the plant of `mavpin plan phantom2`: its stage code is cached


def _reference(plant):
    """CasADi-derived oracle of the expanded SX NLP (same layout, same parameters)."""
    tr = MultipleShooting(plant, N, make_objective("min_torque", plant), steps=2, compiled=False,
                          solver="fatrop")
    nlp = tr.nlp
    lf, lg = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", nlp.g.numel())
    gamma = lf * nlp.f + ca.dot(lg, nlp.g)
    H, grad_gamma = ca.hessian(gamma, nlp.x)
    return tr, ca.Function("ref", [nlp.x, nlp.p, lf, lg],
                           [nlp.f, nlp.g, ca.gradient(nlp.f, nlp.x), ca.jacobian(nlp.g, nlp.x), grad_gamma, H,
                            ca.gradient(gamma, nlp.p)])


def _point(tr, seed=3):
    rng = np.random.default_rng(seed)
    nx = tr.nlp.x.numel()
    x = 0.05 * rng.standard_normal(nx)
    x[12:16] += 1.0  # scaled rotor speeds near hover
    problem = OCProblem.point_to_point(tr.plant, (1.0, -0.5, 0.8), 0.7, duration=3.0)
    from optimal_control.guess import reference_guess

    p = tr.parameters(problem, reference_guess(problem, N))
    return x, p, 1.7, rng.standard_normal(tr.nlp.g.numel())


def _dense(a):
    return np.array(ca.densify(a))


@pytest.mark.parametrize("solver", ["ipopt", "fatrop"])
@pytest.mark.parametrize("compiled", [False, True])
def test_oracle_functions_equal_casadi_derivatives(plant, solver, compiled):
    tr_ref, ref = _reference(plant)
    x, p, lf, lg = _point(tr_ref)
    f, g, gf, J, gl, H, gp = (_dense(a) for a in ref(x, p, lf, lg))
    tr = MultipleShooting(plant, N, make_objective("min_torque", plant), steps=2, compiled=compiled,
                          solver=solver)
    if compiled:
        assert tr.nlp.library and "compiled" in tr.compile_status
        fn = {name: ca.external(name, tr.nlp.library) for name in
              ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l", "nlp_grad")}
    else:
        from optimal_control.stagewise import oracle_functions, stage_functions
        from optimal_control.transcriptions.shooting import _NP, _STAGE_KEYS

        fns = stage_functions(tr.stage, 16, 4, "t")
        fn = oracle_functions(dict(zip(_STAGE_KEYS, fns)), N, 16, 4, _NP, tr.objective_rate, solver).functions
    scale = 1e-12 * max(1.0, np.abs(H).max())
    assert _dense(fn["nlp_f"](x, p)) == pytest.approx(f, rel=1e-13)
    assert np.abs(_dense(fn["nlp_g"](x, p)) - g).max() <= 1e-13
    g2, J2 = fn["nlp_jac_g"](x, p)
    assert np.abs(_dense(g2) - g).max() <= 1e-13 and np.abs(_dense(J2) - J).max() <= 1e-12
    out = fn["nlp_grad"](x, p, lf, lg)
    assert np.abs(_dense(out[2]) - gl).max() <= 1e-12 and np.abs(_dense(out[3]) - gp).max() <= 1e-11
    if solver == "ipopt":
        f2, gf2 = fn["nlp_grad_f"](x, p)
        assert np.abs(_dense(gf2) - gf).max() <= 1e-13
        H2 = _dense(fn["nlp_hess_l"](x, p, lf, lg))
        assert np.abs(H2 - np.triu(H)).max() <= scale  # IPOPT takes the upper triangle
    else:
        gf2 = fn["nlp_grad_f"](x, p)
        assert gf2.is_dense() and np.abs(_dense(gf2) - gf).max() <= 1e-13  # fatrop reads it densely
        gl2, H2 = fn["nlp_hess_l"](x, p, lf, lg)
        assert np.abs(_dense(gl2) - gl).max() <= 1e-12 and np.abs(_dense(H2) - H).max() <= scale


def test_compiled_plans_equal_interpreted_plans(plant):
    # N = 20: fatrop 1.1.8 hangs on this problem at N = 10 (docs/optimal-control.md, watchdog)
    problem = OCProblem.point_to_point(plant, (1.0, 0.5, 0.5), 0.5, duration=3.0)
    ref = Planner(plant, 20, "shooting", "ipopt", compiled=False).solve(problem)
    assert ref.success
    for solver in ("ipopt", "fatrop"):
        r = Planner(plant, 20, "shooting", solver, compiled=True).solve(problem)
        assert r.success, (solver, r.status)
        assert r.objective == pytest.approx(ref.objective, rel=1e-7)
        assert np.abs(r.poses[-1] - problem.final.pose).max() <= 1e-9


def test_solver_objective_is_hover_normalised_and_scaled_with_N(plant):
    """f = (J / J_hover) · N / 50: the thesis's J/J_hover at N = 50, per-variable gradients kept."""
    from optimal_control.transcriptions.shooting import N_REF

    for n in (N_REF, 80):
        from optimal_control.guess import reference_guess

        tr = MultipleShooting(plant, n, make_objective("min_torque", plant), compiled=False)
        problem = OCProblem.point_to_point(plant, (1.0, -0.5, 0.8), 0.7, duration=3.0)
        guess = reference_guess(problem, n)
        x, p = tr.initial_point(problem, guess), tr.parameters(problem, guess)
        nlp = tr.nlp
        f = float(ca.Function("f", [nlp.x, nlp.p], [nlp.f])(x, p))
        J = float(ca.Function("J", [nlp.x, nlp.p], [nlp.J])(x, p))
        assert f == pytest.approx(J / (tr.hover_rate * p[0]) * n / N_REF, rel=1e-13)
