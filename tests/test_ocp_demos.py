"""The demonstrations of ``optimal_control.demos`` at small N (interpreted, no compile): each plan
succeeds with its replay within 1e−3 m / 1e−3 rad and its limits kept, and each infeasible
request comes back infeasible with a reason. The full-size runs, with times, are
``benchmarks/bench_demos.py``. Not here as successes: the tilt-wing transitions, the winged
transit and the hextilt arm posture, which do not converge yet (see docs/optimal-control.md)."""
import numpy as np
import pytest

from optimal_control import Planner, ProblemError
from optimal_control.demos import demo

SMALL = {"tiltrotor-sideways": 20, "tiltrotor-pitch": 20, "arm-reach": 20, "hexarotor-failed": 30,
         "octorotor-failed": 30, "fixed-wing-transit-no-wing": 40}


@pytest.mark.parametrize("name", sorted(SMALL))
def test_demonstration_plans_are_verified(name):
    d = demo(name)
    plant, problem = d.build()
    r = Planner(plant, SMALL[name], objective=d.objective, compiled=False, steps=d.steps).solve(problem)
    assert r.success, r.summary()
    assert r.max_constraint_violation <= 1e-8
    assert r.replay.position_error <= 1e-3 and r.replay.rotation_error <= 1e-3
    assert not r.replay.limit_violations
    for j, tau in zip(plant.joints, r.replay.max_joint_torques if plant.n_joints else []):
        assert tau <= j.effort


@pytest.mark.parametrize("name", ["phantom2-sideways", "phantom2-pitch", "quad_x-failed"])
def test_infeasible_requests_say_why(name):
    d = demo(name)
    assert d.expect == "infeasible"
    try:
        plant, problem = d.build()
    except ProblemError as exc:
        assert "infeasible" in str(exc) and ("unbalanced" in str(exc) or "cannot" in str(exc))
        return
    r = Planner(plant, 20, objective=d.objective, compiled=False, max_iter=200).solve(problem)
    assert not r.success and not r.solver_success
    assert "Infeasible" in r.status or r.max_constraint_violation > 1e-6


def test_failed_rotor_is_held_at_zero_along_the_plan():
    plant, problem = demo("hexarotor-failed").build()
    r = Planner(plant, 30, compiled=False).solve(problem)
    assert r.success and np.all(r.speeds[:, 0] == 0.0)


def test_winged_transit_is_not_claimed():
    """The winged 200 m transit does not converge yet (its plans at N = 100 solve but the replay
    diverges): whatever the planner returns, it must not be a success with a missed replay."""
    d = demo("fixed-wing-transit")
    plant, problem = d.build()
    r = Planner(plant, 20, objective=d.objective, compiled=False, steps=d.steps, max_iter=40).solve(problem)
    assert r.success == (not r.failures)
    if not r.success:
        assert r.failures
