"""Optimal control: real CasADi/IPOPT solves on small horizons, checked independently.

Small sizes (N ≤ 20) and interpreted stage functions keep every test to seconds.
"""
from __future__ import annotations

import numpy as np
import pytest

from optimal_control.plant import THESIS_HOVER_SPEED, phantom2_table_4_1
from optimal_control.problem import OCProblem, ProblemError, make_objective
from optimal_control.replay import replay
from optimal_control.solve import Planner


@pytest.fixture(scope="module")
def plant():
    return phantom2_table_4_1()


@pytest.fixture(scope="module")
def shooting20(plant):
    # 4 RKMK4 steps per interval: the plan's own integration error is then far below 1 mm
    return Planner(plant, 20, "shooting", "ipopt", compiled=False, steps=4)


def test_hover_speed_matches_thesis(plant):
    # thesis §4.3: ω_hv = 800.1628 rad/s; with g = 9.81 exactly we get 800.1599 (0.0004 % lower)
    w = plant.hover_speeds()
    assert np.allclose(w, w[0])
    assert w[0] == pytest.approx(np.sqrt(9.81 / (4 * 3.8305e-6)), rel=1e-12)
    assert w[0] == pytest.approx(THESIS_HOVER_SPEED, rel=1e-5)


def test_hover_to_hover_optimum_is_hovering(plant, shooting20):
    problem = OCProblem.point_to_point(plant, (0.0, 0.0, 0.0), 0.0, duration=5.0)
    r = shooting20.solve(problem)
    assert r.status == "Solve_Succeeded" and r.success
    assert r.max_constraint_violation <= 1e-8
    assert r.objective_ratio == pytest.approx(1.0, abs=1e-9)
    assert np.max(np.abs(r.speeds - plant.hover_speeds())) < 1e-5
    assert np.max(np.abs(r.positions)) < 1e-7


def test_translation_replays_to_target(plant, shooting20):
    problem = OCProblem.point_to_point(plant, (3.0, -2.0, 1.5), 45.0, duration=5.0)
    r = shooting20.solve(problem)
    assert r.success, r.summary()
    # moving costs more than hovering (tilting needs extra thrust)
    assert r.objective_ratio > 1.0
    rep = replay(r, substeps=10)
    assert rep.position_error < 1e-3 and rep.rotation_error < 1e-3, r.summary()
    # the objective recomputed on the replay equals the exact quadrature of the plan
    assert rep.objective == pytest.approx(r.objective, rel=1e-9)


def test_unreachable_target_is_infeasible_not_success(plant):
    slow = phantom2_table_4_1(speed_max=700.0)  # ω_max below the hover speed
    problem = OCProblem.point_to_point(slow, (1.0, 1.0, 1.0), 0.0)
    r = Planner(slow, 10, "shooting", "ipopt", compiled=False).solve(problem)
    assert not r.success and not r.solver_success
    assert "infeasible" in r.message and "700" in r.message


def test_too_short_horizon_is_not_a_success(plant):
    problem = OCProblem.point_to_point(plant, (10.0, 10.0, 10.0), 0.0, duration=0.3)
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False, max_iter=60).solve(problem)
    assert not r.success
    assert r.status != "Solve_Succeeded" or r.max_constraint_violation > r.tolerance


@pytest.mark.parametrize("bad", [(np.nan, 0, 0), (np.inf, 1, 1)])
def test_non_finite_target_refused(plant, bad):
    with pytest.raises(ProblemError, match="finite"):
        OCProblem.point_to_point(plant, bad, 0.0)


def test_unknown_objective_and_missing_motor_refused(plant):
    with pytest.raises(ProblemError, match="unknown objective"):
        make_objective("min_fuel", plant)
    with pytest.raises(ProblemError, match="motor"):
        make_objective("min_energy", plant)


def test_unknown_vehicle_refused():
    from optimal_control.plant import load_plant

    with pytest.raises(ValueError, match="nosuch"):
        load_plant("nosuch")


def test_transcriptions_agree_as_N_grows(plant):
    """Thesis splines and multiple shooting converge to the same optimal objective."""
    problem = OCProblem.point_to_point(plant, (2.0, 1.0, 1.0), 30.0, duration=4.0)
    gaps = []
    for N in (10, 20):
        rs = Planner(plant, N, "shooting", "ipopt", compiled=False).solve(problem)
        # the splines collocate the dynamics only at the knots: their replay misses by metres, so
        # they are compared as solved NLPs (not verified), the shooting plan as a verified success
        rt = Planner(plant, N, "splines", "ipopt").solve(problem, verify=False)
        assert rs.success and rs.verified, rs.summary()
        assert rt.success and not rt.verified, rt.summary()
        gaps.append(abs(rs.objective - rt.objective) / rs.objective)
    # measured: 5.3e-3 at N=10, 3.9e-3 at N=20 (2.1e-3 at 40, 1.1e-3 at 80): the gap shrinks with h
    assert gaps[1] < 0.8 * gaps[0]
    assert gaps[1] < 5e-3


def test_rotor_bodies_hover_and_translation(plant):
    """Full fidelity (rotor bodies, motor torques): hovering is optimal at rest, moving costs more."""
    from optimal_control.problem import make_objective

    planner = Planner(plant, 10, "rotor-bodies", "ipopt", steps=4)
    rest = planner.solve(OCProblem.point_to_point(plant, (0.0, 0.0, 0.0), 0.0))
    assert rest.success and rest.objective_ratio == pytest.approx(1.0, abs=1e-8)
    move = planner.solve(OCProblem.point_to_point(plant, (1.0, 0.5, 0.5), 20.0))
    assert move.success, move.summary()
    assert move.objective_ratio > 1.0
    assert np.allclose(move.positions[-1], (1.0, 0.5, 0.5), atol=1e-8)
    # its motor torques drive Pinocchio's ABA of the multibody vehicle (rotor joints) to the target
    rep = replay(move)
    assert rep.position_error < 1e-4 and rep.rotation_error < 1e-4, move.summary()
    assert rep.objective == pytest.approx(move.objective, rel=1e-9)
    with pytest.raises(ValueError, match="min_torque"):
        Planner(plant, 10, "rotor-bodies", "ipopt", objective=make_objective("min_thrust2", plant))


def test_flat_guess_is_consistent_and_reaches_the_same_optimum(plant, shooting20):
    from optimal_control.guess import flat_guess

    problem = OCProblem.point_to_point(plant, (3.0, -2.0, 1.5), 45.0, duration=5.0)
    g = flat_guess(problem, 20)
    assert np.allclose(g.poses[0], problem.initial.pose) and np.allclose(g.poses[-1], problem.final.pose)
    # mid-flight the guessed thrust axis is tilted towards the acceleration (not level)
    assert g.poses[5][2, 2] < 1.0 - 1e-6
    a = shooting20.solve(problem)
    b = shooting20.solve(problem, g)
    assert a.success and b.success
    assert b.objective == pytest.approx(a.objective, rel=1e-8)


def test_min_energy_and_user_objective(plant):
    """The exact motor-model energy (thesis §4.1.2 without its approximation) and a user callable."""
    from mavpin.backend import ops
    from mavpin.description.types import Motor

    motor = Motor(resistance=0.2, torque_constant=0.0103)
    mplant = phantom2_table_4_1(motor=motor)
    w = mplant.hover_speeds()[0]
    tau = 2.2518e-8 * w**2
    power = 4 * (0.2 / 0.0103**2 * tau**2 + w * tau)  # [W] at hover
    rest = Planner(mplant, 10, "shooting", "ipopt", objective="min_energy", compiled=False).solve(
        OCProblem.point_to_point(mplant, (0, 0, 0), 0.0, objective="min_energy"))
    assert rest.success and rest.objective == pytest.approx(5.0 * power, rel=1e-9)

    def sum_sq(speeds, plant_):
        return ops(speeds).sumsqr(speeds)

    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.0), 0.0, objective=sum_sq)
    r = Planner(plant, 10, "shooting", "ipopt", objective=problem.objective, compiled=False).solve(problem)
    assert r.solver_success and r.objective_name == "custom:sum_sq" and r.objective_ratio > 1.0
    # 10 intervals of 0.5 s integrate too coarsely for the replay's 1 mm: not a success
    assert not r.success and any("replay misses" in f for f in r.failures)
