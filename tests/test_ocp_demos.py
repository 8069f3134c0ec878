"""The demonstrations of ``optimal_control.demos`` at small N (interpreted, no compile): each plan
succeeds with its replay within 1e−3 m / 1e−3 rad and its limits kept, and each infeasible
request comes back infeasible with a reason. The full-size runs, with times, are
``benchmarks/bench_demos.py``. Not here as successes: the winged transit and the hextilt arm
posture, which do not converge yet, and the tilt-wing transitions, which converge and verify at
N = 50 with 3 steps (benchmarks/results/tiltwing_research.md) but take minutes to solve
interpreted; fewer intervals need proportionally more steps (the wings' stiff damping), so a
small-N solve is not cheaper. Their commands are tested to state the demonstrations' problems."""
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


@pytest.mark.parametrize("name", ["tilt-wing-transition", "tilt-wing-back"])
def test_tilt_wing_commands_state_the_demonstration(name):
    """The documented ``mavpin plan`` command of each tilt-wing transition builds the problem of
    the demonstration (boundary states, objective, stall rows, free final x) and its steps."""
    import shlex

    from mavpin.cli import build_parser
    from optimal_control.cli_commands import _problem_from_args

    d = demo(name)
    _, expected = d.build()
    args = build_parser().parse_args(shlex.split(d.command)[1:])
    _, problem = _problem_from_args(args)
    assert args.steps == d.steps and problem.objective.name == d.objective == "min_energy"
    assert problem.wing_stall_limits and problem.final_free == ("x",) and problem.duration == expected.duration
    for a, b in ((problem.initial, expected.initial), (problem.final, expected.final)):
        assert np.allclose(a.pose, b.pose, atol=1e-9) and np.allclose(a.twist, b.twist, atol=1e-9)
        assert np.allclose(a.speeds, b.speeds, atol=1e-6) and np.allclose(a.joint_positions, b.joint_positions, atol=1e-9)
