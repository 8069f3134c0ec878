"""The demonstrations of ``optimal_control.demos`` at small N (interpreted, no compile): each plan
succeeds with its replay within 1e−3 m / 1e−3 rad and its limits kept, and each infeasible
request comes back infeasible with a reason. The full-size runs, with times, are
``benchmarks/bench_demos.py``. Not here as successes: the winged hover-to-hover 200 m transit,
whose NLP solves but whose open-loop replay diverges at about 1 /s
(benchmarks/results/demos_research.md), and the tilt-wing transitions, which converge and verify
at N = 50 with 3 steps (benchmarks/results/tiltwing_research.md) but take minutes to solve
interpreted; fewer intervals need proportionally more steps (the wings' stiff damping), so a
small-N solve is not cheaper. Their commands are tested to state the demonstrations' problems.
The winged 50 m dash (``fixed-wing-dash``: hover to hover with stall limits, 6 steps per
interval) verifies at N = 50 only, where its interpreted solve with the momentum rotors costs
60-100 s of the suite's CPU: it is verified by ``benchmarks/bench_demos.py``, and here the winged
plans are the trimmed cruise (same vehicle, wing and momentum rotors) and the wingless dash."""
import functools

import numpy as np
import pytest

from optimal_control import Planner, ProblemError
from optimal_control.demos import demo

SMALL = {"tiltrotor-sideways": 20, "tiltrotor-pitch": 20, "arm-reach": 20, "hexarotor-failed": 30,
         "octorotor-failed": 30, "fixed-wing-transit-no-wing": 40, "hextilt-arm-posture": 40,
         "fixed-wing-cruise": 20, "fixed-wing-cruise-no-wing": 20, "fixed-wing-dash-no-wing": 50}


# the plans that further tests read too: solved once per worker (they run in one xdist group)
SHARED = {"hextilt-arm-posture", "hexarotor-failed", "fixed-wing-cruise", "fixed-wing-cruise-no-wing"}


@functools.lru_cache(maxsize=None)
def _solved(name):
    """``(plant, problem, result)`` of demonstration ``name`` at its small N (interpreted)."""
    d = demo(name)
    plant, problem = d.build()
    return plant, problem, Planner(plant, SMALL[name], objective=d.objective, compiled=False,
                                   steps=d.steps).solve(problem)


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xdist_group("demo-plans")) if n in SHARED
                                  else n for n in sorted(SMALL)])
def test_demonstration_plans_are_verified(name):
    plant, problem, r = _solved(name)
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


@pytest.mark.xdist_group("demo-plans")
def test_failed_rotor_is_held_at_zero_along_the_plan():
    plant, problem, r = _solved("hexarotor-failed")
    assert r.success and np.all(r.speeds[:, 0] == 0.0)


@pytest.mark.xdist_group("demo-plans")
def test_body_and_joint_rate_bounds_hold_at_the_nodes():
    """The hextilt plan keeps |ω| ≤ max_body_rate and |θ̇| ≤ max_joint_rate at every node, and the
    unbounded request differs (its joint rates pass the bound): the bounds are active."""
    plant, problem, r = _solved("hextilt-arm-posture")
    assert problem.max_body_rate == 1.0 and np.all(problem.joint_rate_limits == 1.0)
    assert r.success, r.summary()
    assert np.abs(r.twists[:, 0:3]).max() <= 1.0 + 1e-9
    assert np.abs(r.joint_rates).max() <= 1.0 + 1e-9
    assert np.abs(r.joint_rates).max() >= 1.0 - 1e-6  # active: unbounded plans move faster


def test_rate_bounds_are_checked():
    from optimal_control.plant import load_plant
    from optimal_control.problem import OCProblem

    plant = load_plant("hextilt_flying_arm_5")
    with pytest.raises(ProblemError, match="max_body_rate"):
        OCProblem.point_to_point(plant, (1.0, 0.0, 0.0), 0.0, max_body_rate=-1.0)
    with pytest.raises(ProblemError, match="max_joint_rate"):
        OCProblem.point_to_point(plant, (1.0, 0.0, 0.0), 0.0, max_joint_rate=[1.0, 0.0, 1.0, 1.0, 1.0])


@pytest.mark.xdist_group("demo-plans")
def test_the_cruise_diverges_open_loop_yet_verifies():
    """Along the trimmed 10 m/s cruise both plans amplify an initial error open loop (a multirotor is
    open-loop unstable) and still verify, their interval defects being ~1e−13 m. The gain is
    measured over the second half of the 20 s (from node N/2; half the replays' cost): rates 0.62 /s
    winged and 0.74 /s without aerodynamics at N = 20, gains 471 and 1710 m per unit (over the
    whole 20 s: 0.38 and 0.47 /s, gains 2.2e3 and 1.3e4). With the momentum rotors (issue 12) the winged
    cruise diverges *more slowly* than the wingless one: a rotor's thrust falls as the air flows in
    through it, which damps the motion that the wing's unstable mode drives (with the thesis's
    static rotors the winged gain was more than 5 times the wingless one)."""
    from optimal_control.replay import open_loop_gain

    gains = {}
    # RK4 substeps per interval of the perturbed replays: 8 resolve the wing's stiff damping (6 do
    # not: the replay stops as unsafe), 4 the wingless plant; both give the gain of 10 substeps to
    # 1e-7 relative (measured) at 70 % and 45 % of the cost
    for name, substeps in (("fixed-wing-cruise", 8), ("fixed-wing-cruise-no-wing", 4)):
        plant, problem, r = _solved(name)
        assert r.success, r.summary()
        gains[name] = open_loop_gain(r, substeps=substeps, start=r.N // 2)
    (g_w, rate_w), (g_n, rate_n) = gains["fixed-wing-cruise"], gains["fixed-wing-cruise-no-wing"]
    assert 0.3 < rate_w < rate_n and g_w > 100, gains
@pytest.mark.parametrize("name", ["tilt-wing-transition", "tilt-wing-back"])
def test_tilt_wing_commands_state_the_demonstration(name):
    """The documented ``mavpin plan`` command of each tilt-wing transition builds the problem of
    the demonstration (boundary states, objective, stall rows, free final x) and its steps."""
    import shlex

    from mavpin.cli import build_parser
    from optimal_control.cli.plan import _problem_from_args

    d = demo(name)
    _, expected = d.build()
    args = build_parser().parse_args(shlex.split(d.command)[1:])
    _, problem = _problem_from_args(args)
    assert args.steps == d.steps and problem.objective.name == d.objective == "min_energy"
    assert problem.wing_stall_limits and problem.final_free == ("x",) and problem.duration == expected.duration
    for a, b in ((problem.initial, expected.initial), (problem.final, expected.final)):
        assert np.allclose(a.pose, b.pose, atol=1e-9) and np.allclose(a.twist, b.twist, atol=1e-9)
        assert np.allclose(a.speeds, b.speeds, atol=1e-6) and np.allclose(a.joint_positions, b.joint_positions, atol=1e-9)


def test_quad_x_comparison_command_states_the_demonstration():
    """The comparison of demonstration 2: quad_x over the tilt-wing transition's distance, in
    the same 8 s, from hover to level flight at 12 m/s; its command builds the same problem.
    (Solved and verified at N = 50 by benchmarks/bench_demos.py; at N = 30 with one step its
    open-loop replay misses by 2.5 cm, so it has no cheaper small-N solve here.)"""
    import shlex

    from mavpin.cli import build_parser
    from optimal_control.cli.plan import _problem_from_args
    from optimal_control.demos import TILT_WING_TRANSIT_M

    d = demo("quad_x-same-transit")
    _, expected = d.build()
    assert expected.duration == demo("tilt-wing-transition").build()[1].duration == 8.0
    assert np.allclose(expected.final.pose[:3, 3], (TILT_WING_TRANSIT_M, 0.0, 0.0))
    args = build_parser().parse_args(shlex.split(d.command)[1:])
    _, problem = _problem_from_args(args)
    assert problem.objective.name == d.objective == "min_power" and problem.final_free == ()
    assert args.steps == d.steps == 2
    for a, b in ((problem.initial, expected.initial), (problem.final, expected.final)):
        assert np.allclose(a.pose, b.pose, atol=1e-9) and np.allclose(a.twist, b.twist, atol=1e-9)
        assert np.allclose(a.speeds, b.speeds, atol=1e-6)
