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


def _reference(tr):
    """CasADi-derived oracle of the expanded SX NLP of ``tr`` (same layout: gaps, terminal rows,
    then the path rows stage by stage; same parameters)."""
    N_, nx, nu = tr.N, 12 + tr.nz, tr.nu
    from optimal_control.transcriptions.shooting import _NP

    C, _ = tr._path_function() if tr.path_rows else (None, [])
    tf, P, xf = ca.SX.sym("tf"), ca.SX.sym("P", _NP, N_), ca.SX.sym("xf", nx)
    X = [ca.SX.sym(f"x{k}", nx) for k in range(N_ + 1)]
    U = [ca.SX.sym(f"u{k}", nu) for k in range(N_)]
    gaps, path, J, w = [], [], 0, []
    for k in range(N_):
        xn, Lk = tr.stage(X[k], U[k], P[:, k], tf / N_)
        gaps.append(X[k + 1] - xn)
        if C is not None:
            path.append(C(X[k], U[k], P[:, k], tf / N_))
        J = J + Lk
        w += [X[k], U[k]]
    w.append(X[N_])
    x, pp = ca.vertcat(*w), ca.vertcat(tf, ca.vec(P), xf)
    f = J / (tr.objective_rate * tf)
    g = ca.vertcat(*gaps, X[N_] - xf, *path)
    lf, lg = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    gamma = lf * f + ca.dot(lg, g)
    H, grad_gamma = ca.hessian(gamma, x)
    return ca.Function("ref", [x, pp, lf, lg], [f, g, ca.gradient(f, x), ca.jacobian(g, x), grad_gamma, H,
                                                ca.gradient(gamma, pp)])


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
    """With IPOPT the NLP has path rows (phantom2's motor voltage limits); fatrop has none."""
    tr = MultipleShooting(plant, N, make_objective("min_torque", plant), compiled=compiled,
                          solver=solver)
    assert bool(tr.path_rows) == (solver == "ipopt")
    ref = _reference(tr)
    x, p, lf, lg = _point(tr)
    f, g, gf, J, gl, H, gp = (_dense(a) for a in ref(x, p, lf, lg))
    if compiled:
        assert tr.nlp.library and "compiled" in tr.compile_status
        fn = {name: ca.external(name, tr.nlp.library) for name in
              ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l", "nlp_grad")}
    else:
        from optimal_control.stagewise import oracle_functions, stage_functions
        from optimal_control.transcriptions.shooting import _NP, _STAGE_KEYS

        fns = stage_functions(tr.stage, 16, 4, "t", tr._path_function()[0] if tr.path_rows else None)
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


@pytest.mark.parametrize("compiled", [False, True])
def test_threaded_stage_evaluation_gives_the_same_oracle(plant, compiled):
    """The stage Jacobians and Hessians evaluated by 3 threads (N = 4 stages: uneven shares) are
    the single-threaded ones, bit for bit; a planner's default is ``default_threads()``."""
    from optimal_control.stagewise import default_threads

    x = p = None
    outs = {}
    for threads in (1, 3):
        tr = MultipleShooting(plant, N, make_objective("min_torque", plant), compiled=compiled,
                              threads=threads)
        if x is None:
            x, p, lf, lg = _point(tr)
        nlp = tr.nlp
        fn = ({name: ca.external(name, nlp.library) for name in ("nlp_jac_g", "nlp_hess_l")} if compiled else
              {"nlp_jac_g": nlp.options["jac_g"], "nlp_hess_l": nlp.options["hess_lag"]})
        outs[threads] = (_dense(fn["nlp_jac_g"](x, p)[1]), _dense(fn["nlp_hess_l"](x, p, lf, lg)))
    assert np.abs(outs[1][0]).max() > 0 and np.abs(outs[1][1]).max() > 0
    assert np.array_equal(outs[1][0], outs[3][0]) and np.array_equal(outs[1][1], outs[3][1])
    assert MultipleShooting(plant, N, make_objective("min_torque", plant), compiled=False).threads == default_threads()


def test_default_threads_reads_the_environment(monkeypatch):
    from optimal_control.stagewise import default_threads

    monkeypatch.setenv("MAVPIN_OCP_THREADS", "3")
    assert default_threads() == 3
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("MAVPIN_OCP_THREADS", bad)
        with pytest.raises(ValueError, match="MAVPIN_OCP_THREADS"):
            default_threads()
    monkeypatch.delenv("MAVPIN_OCP_THREADS")
    assert 1 <= default_threads() <= 4
