"""One pipeline from any vehicle to a verified plan (issue 10).

* The planner's plant is the vehicle: its CasADi dynamics (the recursive closed form with
  joints, wings, body drag and wind, the ones the NLP's stage function calls) equal the Pinocchio
  path at random states of random vehicles.
* No plan says success while its Pinocchio replay misses the final condition or breaks a limit:
  every bundled vehicle, and the commands that used to report SUCCESS while missing by metres.
* What the planner cannot represent is refused with a reason.

Plans here are interpreted (``compiled=False``) and small (N = 20) so that no C compile runs.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics, hybrid_dynamics
from mavpin.spatial import motion_from_pin
from optimal_control.plant import Plant, PlantError, load_plant, phantom2_table_4_1
from optimal_control.problem import OCProblem, ProblemError
from optimal_control.solve import Planner
from random_vehicles import write_random_vehicles


def _random_state(plant, rng):
    m = plant.n_joints
    R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
    p = rng.uniform(-5, 5, size=3)
    V = rng.normal(size=6) * np.array([1, 1, 1, 3, 3, 3])
    lo = np.array([max(j.lower, -2.0) for j in plant.joints])
    hi = np.array([min(j.upper, 2.0) for j in plant.joints])
    theta = rng.uniform(lo, hi) if m else np.zeros(0)
    theta_dot = rng.normal(size=m)
    speeds = rng.uniform(100, 900, size=plant.n_rotors)
    u = rng.normal(size=m)
    return R, p, V, theta, theta_dot, speeds, u


def _symbolic_dynamics(plant, actuation):
    """The plant's dynamics as a CasADi function, built exactly as the NLP's stage step calls them."""
    m, n = plant.n_joints, plant.n_rotors
    R, p, V = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("V", 6)
    th, thd, w, u, t = ca.SX.sym("th", m), ca.SX.sym("thd", m), ca.SX.sym("w", n), ca.SX.sym("u", m), ca.SX.sym("t")
    if actuation == "torque":
        out = plant.accelerations(R, V, th, thd, w, u, p_sb=p, t=t)
    else:
        out = plant.hybrid(R, V, th, thd, w, u, p_sb=p, t=t)
    return ca.Function("f", [R, p, V, th, thd, w, u, t], list(out))


def _gust(p, t):
    o = mavpin.backend.ops(p, t)
    return o.vec(3.0 + 0.5 * o.sin(t), -1.0 + 0.1 * p[0], 0.5 * o.cos(0.3 * t))


def test_stage_dynamics_match_pinocchio_on_random_vehicles(tmp_path):
    """≥ 1000 random states over ≥ 20 random vehicles (joints, wings, body drag, a gusting wind):
    both actuations, relative error ≤ 1e−10."""
    rng = np.random.default_rng(20261216)
    paths = write_random_vehicles(tmp_path, 24, seed=1216)
    states, worst, vehicles = 0, 0.0, 0
    for path in paths:
        # (not load_plant: the generator's rotor joints are revolute with limits, which the planner
        # refuses for a spinning rotor; the dynamics do not depend on them)
        plant = Plant.from_vehicle(mavpin.load_vehicle(path, rotors="lumped")).with_wind(_gust)
        vehicles += 1
        v = plant.vehicle
        for actuation in ("torque", "acceleration"):
            f = _symbolic_dynamics(plant, actuation)
            for _ in range(22):
                R, p, V, th, thd, w, u, = _random_state(plant, rng)
                t = float(rng.uniform(0, 10))
                q, vq = plant.tree.state_to_pin(p, R, V, th, thd)
                idx = [j.idx_v - 6 for j in plant.joints]
                if actuation == "torque":
                    Vd, qdd = (np.asarray(x).ravel() for x in f(R, p, V, th, thd, w, u, t))
                    tau = np.zeros(v.model.nv)
                    tau[[i + 6 for i in idx]] = u
                    a = forward_dynamics(v, q, vq, tau, omega_inputs=w, wind=_gust, t=t)
                    got, ref = np.concatenate([Vd, qdd]), np.concatenate([motion_from_pin(a[:6]), a[6:]])
                else:
                    Vd, tau = (np.asarray(x).ravel() for x in f(R, p, V, th, thd, w, u, t))
                    qdd = np.zeros(v.model.nv - 6)
                    qdd[idx] = u
                    a_b, tau_ref = hybrid_dynamics(v, q, vq, qdd, omega_inputs=w, wind=_gust, t=t)
                    got, ref = np.concatenate([Vd, tau]), np.concatenate([motion_from_pin(a_b), tau_ref[idx]])
                err = np.max(np.abs(got - ref)) / max(1.0, np.max(np.abs(ref)))
                worst = max(worst, err)
                states += 1
    assert vehicles >= 20 and states >= 1000
    assert worst <= 1e-10, worst


def test_rigid_fast_path_is_the_tree_of_the_same_plant():
    """The rigid plant's eq. 4.1.5 with constant G_b⁻¹ equals its tree's forward dynamics."""
    rng = np.random.default_rng(3)
    for name in ("phantom2", "hexarotor", "octorotor", "quad_x", "iris"):
        plant = load_plant(name)
        assert plant.rigid
        for _ in range(20):
            R, p, V, _, _, w, _ = _random_state(plant, rng)
            fast = plant.body_acceleration(R, V, w * w)
            tree = plant.tree.forward(R, V, np.zeros(0), np.zeros(0), np.zeros(0), w)[0]
            assert np.allclose(fast, tree, rtol=1e-11, atol=1e-11 * np.abs(tree).max())


def test_phantom2_plant_comes_from_its_urdf_which_carries_table_4_1():
    plant, table = load_plant("phantom2"), phantom2_table_4_1()
    assert plant.vehicle is not None and str(plant.source).endswith("phantom2.urdf")
    assert np.allclose(plant.G_b, table.G_b, rtol=1e-11, atol=1e-15)  # I_zz: 2.3e-12 relative (URDF digits)
    assert np.allclose(plant.K, table.K, rtol=1e-12, atol=1e-18)
    assert np.allclose(plant.speed_max, table.speed_max) and plant.mass == pytest.approx(table.mass)


BUNDLED = ["phantom2", "quad_x", "hexarotor", "octorotor", "tiltrotor", "quad_arm", "quad_fixed_wing",
           "quad_tilt_wing", "iris", "hector", "hextilt_flying_arm_5"]


@pytest.mark.parametrize("name", BUNDLED)
def test_no_bundled_vehicle_reports_success_while_its_replay_misses(name):
    """Every bundled vehicle plans on its whole dynamics; success ⇔ the replay reaches the target."""
    plant = load_plant(name)
    # hextilt: its light body needs the body-rate bound of its demonstration to converge (unbounded:
    # 80 iterations without converging, 48 s); bounded, IPOPT succeeds in ~15 iterations and the
    # replay at N = 20 misses by 2.5 mm: a solver success that must not be reported as a success
    options = {"max_body_rate": 1.0} if name == "hextilt_flying_arm_5" else {}
    problem = OCProblem.point_to_point(plant, (1.0, 0.5, 0.5), 20.0, duration=3.0, **options)
    r = Planner(plant, 20, compiled=False, max_iter=80).solve(problem)  # success or an honest failure
    assert r.verified
    reached = (r.replay.position_error <= 1e-3 and r.replay.rotation_error <= 1e-3
               and r.replay.linear_velocity_error <= 1e-3 and r.replay.angular_velocity_error <= 1e-3
               and r.replay.joint_position_error <= 1e-3 and not r.replay.limit_violations)
    assert r.success == (r.solver_success and r.max_constraint_violation <= r.tolerance and reached)
    assert r.success or r.failures, r.summary()
    d = r.as_dict(trajectories=False)
    assert d["success"] == r.success and d["failures"] == r.failures


@pytest.mark.parametrize("argv", [
    ["quad_fixed_wing", "--to", "20", "0", "2", "--duration", "4"],
    ["tiltrotor", "--to", "3", "0", "1", "--yaw", "0"],
])
def test_the_commands_that_used_to_claim_success_are_honest(argv, capsys, monkeypatch):
    """Either exit 0 with a replay within 1e−3 m and 1e−3 rad, or exit 1 naming the reason."""
    import json

    from mavpin.cli import main

    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    code = main(["plan", *argv, "--intervals", "20", "--max-iter", "150", "--json"])
    out = json.loads(capsys.readouterr().out)
    rep = out["replay"]
    if code == 0:
        assert out["success"] and rep["position_error_m"] <= 1e-3 and rep["rotation_error_rad"] <= 1e-3
    else:
        assert code == 1 and not out["success"] and out["failures"]


def test_wing_and_drag_vehicle_from_the_docs(tmp_path, capsys, monkeypatch):
    """The documented user quadrotor with a wing and body drag: its plan is honest too."""
    import json
    import re
    from pathlib import Path

    from mavpin.cli import main

    doc = (Path(__file__).resolve().parents[1] / "docs" / "vehicle-format.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```xml\n(.*?)```", doc, re.S)
    urdf = next(b for b in blocks if "<robot" in b and "mavpin:wing" in b and "mavpin:body_drag" in b)
    path = tmp_path / "my_quad.urdf"
    path.write_text(urdf, encoding="utf-8")
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    code = main(["plan", str(path), "--to", "3", "0", "1", "--yaw", "0", "--duration", "4",
                 "--intervals", "20", "--json"])
    cap = capsys.readouterr()
    if code == 2:  # refused before planning (this 3-rotor example cannot hover): the reason is named
        assert "cannot" in cap.err or "no rotor speeds" in cap.err, cap.err
        return
    out = json.loads(cap.out)
    assert (code == 0) == out["success"]
    if code == 0:
        assert out["replay"]["position_error_m"] <= 1e-3
    else:
        assert out["failures"]


def test_tiltrotor_translates_at_level_attitude_and_phantom2_cannot():
    tilt = load_plant("tiltrotor")
    r = Planner(tilt, 20, compiled=False).solve(
        OCProblem.point_to_point(tilt, (0.0, 3.0, 0.0), 0.0, duration=3.0, hold_level=True))
    assert r.success, r.summary()
    assert np.max(np.abs(r.poses[:, 2, 2] - 1.0)) < 1e-9  # level at every node
    assert r.replay.position_error <= 1e-3 and not r.replay.limit_violations
    assert np.ptp(r.joint_positions) > 0.05  # the rotors tilt to push sideways
    quad = load_plant("phantom2")
    q = Planner(quad, 20, compiled=False, max_iter=200).solve(
        OCProblem.point_to_point(quad, (0.0, 3.0, 0.0), 0.0, duration=3.0, hold_level=True))
    assert not q.success and not q.solver_success


def test_pitched_hover_is_refused_with_the_reason_for_a_fixed_rotor_quadrotor():
    with pytest.raises(ProblemError, match="x force"):
        OCProblem.point_to_point(load_plant("phantom2"), (0, 0, 0), 0.0, pitch_deg=15)


def test_arm_plan_keeps_torque_limits_and_reaches_joint_targets():
    arm = load_plant("quad_arm")
    problem = OCProblem.point_to_point(arm, (1.0, 0.0, 0.0), 0.0, duration=3.0, target_joints=[0.6, -0.4])
    r = Planner(arm, 20, compiled=False).solve(problem)
    assert r.success, r.summary()
    assert r.replay.joint_position_error <= 1e-3
    eff = np.array([j.effort for j in arm.joints])
    assert np.all(r.replay.max_joint_torques <= eff)


def test_failed_rotor_plans_or_reports_why():
    hexa = load_plant("hexarotor", failed_rotors=["rotor1"])
    assert hexa.speed_max[0] == 0.0
    r = Planner(hexa, 30, compiled=False).solve(OCProblem.point_to_point(hexa, (5.0, 5.0, 3.0), 0.0))
    assert r.success, r.summary()
    assert np.all(r.speeds[:, 0] == 0.0)
    quad = load_plant("quad_x", failed_rotors=["rotor1"])
    with pytest.raises(ProblemError, match="allocation rank"):
        OCProblem.point_to_point(quad, (5.0, 5.0, 3.0), 0.0)


def test_what_the_planner_cannot_represent_is_refused(tmp_path):
    # rotor bodies: the planner's rotors are massless inputs
    with pytest.raises(PlantError, match="rotors='bodies'"):
        Plant.from_vehicle(mavpin.load_vehicle("phantom2", rotors="bodies"))
    # the thesis transcriptions are rigid only
    with pytest.raises(PlantError, match="rigid vehicles only"):
        Planner(load_plant("tiltrotor"), 10, "splines")
    # a rotor on a position-limited joint cannot spin
    from test_description_helpers import quad_urdf, write

    text = quad_urdf()
    limited = text.replace('type="continuous"', 'type="revolute"', 1)
    first = limited.index('type="revolute"')
    end = limited.index("</joint>", first)
    limited = limited[:end] + '<limit lower="-0.01" upper="0.01" effort="1" velocity="1"/>' + limited[end:]
    path = write(tmp_path, limited, "limited.urdf")
    with pytest.raises(PlantError, match="cannot spin"):
        load_plant(str(path))


@pytest.mark.parametrize("argv, words", [
    (["--yaw", "1e300"], "3600"),
    (["--intervals", "100000"], "between 2 and 2000"),
    (["--duration", "-1"], "(0, 3600]"),
    (["--speed-max", "nan"], "positive"),
    (["--wind", "nan", "0", "0"], "finite"),
    (["--fail-rotor", "rotor9"], "no rotor"),
    (["--joints-target", "0.1"], "actuated joints"),
])
def test_plan_refuses_bad_requests_before_building(argv, words, capsys):
    """Issue 11's plan findings: bounded sizes and angles, named options, exit 2, no solve."""
    from mavpin.cli import main

    code = main(["plan", "phantom2", *argv])
    err = capsys.readouterr().err
    assert code == 2 and words in err and "building" not in err, err


def test_hermite_guess_carries_the_boundary_velocities():
    """A trimmed-flight end: the default guess starts and ends with the boundary twists and keeps
    the reference guess's attitudes and rotor speeds."""
    from optimal_control.guess import hermite_guess, reference_guess
    from optimal_control.targets import static_hover, trimmed_flight

    plant = load_plant("quad_tilt_wing")
    problem = OCProblem.between(plant, static_hover(plant), trimmed_flight(plant, 12.0, (48.0, 0, 0)),
                                duration=8.0, final_free=("x",))
    g, ref = hermite_guess(problem, 20), reference_guess(problem, 20)
    assert np.allclose(g.twists[0, 3:], problem.initial.twist[3:], atol=1e-12)
    assert np.allclose(g.twists[-1, 3:], problem.final.twist[3:], atol=1e-9)
    assert np.allclose(g.poses[:, :3, :3], ref.poses[:, :3, :3]) and np.allclose(g.speeds, ref.speeds)
    assert np.allclose(g.poses[-1], problem.final.pose)


@pytest.mark.parametrize("stall", [False, True])
def test_trim_sequence_guess_is_a_chain_of_accelerated_trims(stall):
    """The tilt-wing transition's guess: boundary nodes are the problem's; at every interior node
    the hybrid dynamics with the node's pitch, joints and rotor speeds (body twist ``(0, Rᵀ v)``,
    joints at rest) give no angular acceleration and a world acceleration along the flight path
    only (a quasi-steady trim of the speed-up, to 1e-6); the wings turn from hover to cruise
    without jumping between trim branches; with stall limits the nodes keep the stall rows."""
    from optimal_control.guess import trim_sequence_guess
    from optimal_control.targets import static_hover, trimmed_flight

    # the thesis's static rotors: with the bundled momentum rotors the minimum-power trims stop a
    # pair of rotors towards cruise (a stopped rotor saves its profile power and makes no force in
    # the model, docs/aerodynamics.md), so that the chain switches branch where they stop
    from dataclasses import replace

    from mavpin.description.types import STATIC_FLOW
    from optimal_control.plant import Plant

    tw = load_plant("quad_tilt_wing").vehicle
    plant = Plant.from_vehicle(replace(tw, rotors=tuple(replace(r, flow=STATIC_FLOW) for r in tw.rotors)))
    problem = OCProblem.between(plant, static_hover(plant), trimmed_flight(plant, 12.0, (48.0, 0, 0)),
                                duration=8.0, final_free=("x",), wing_stall_limits=stall)
    N = 20
    g = trim_sequence_guess(problem, N)
    assert g.label == "trim-sequence", g.label  # every node trim converged
    assert np.allclose(g.poses[0], problem.initial.pose) and np.allclose(g.poses[-1], problem.final.pose)
    assert np.allclose(g.joint_positions[-1], problem.final.joint_positions)
    assert np.allclose(g.speeds[0], problem.initial.speeds)
    m = plant.n_joints
    ta = np.tan(plant.vehicle.wings[0].aero.get("alpha_stall"))
    for k in range(1, N):
        R = g.poses[k][:3, :3]
        V = np.concatenate([np.zeros(3), g.twists[k, 3:]])
        th = g.joint_positions[k]
        Vd, _ = plant.hybrid(R, V, th, np.zeros(m), g.speeds[k], np.zeros(m), p_sb=np.zeros(3))
        Vd = np.asarray(Vd, dtype=float).ravel()
        a_s = R @ Vd[3:]
        assert np.abs(Vd[:3]).max() < 1e-6 and np.abs(a_s[1:]).max() < 1e-6 and a_s[0] > -1e-6, (k, Vd)
        if stall:
            for va in plant.wing_airflow(R, np.zeros(3), V, th, np.zeros(m)):
                va = np.asarray(va, dtype=float).ravel()
                assert abs(va[2]) - ta * va[0] <= problem.stall_free_speed + 1e-6, (k, va)
    th = g.joint_positions[1:-1]
    asym = max(np.abs(th[:, 0] - th[:, 1]).max(), np.abs(th[:, 2] - th[:, 3]).max())
    assert asym < 0.02, asym  # one symmetric branch of trims: left and right wings turn together
    assert np.abs(np.diff(g.joint_positions, axis=0)).max() < 0.5  # no jump from hover to cruise
    lo = np.array([j.lower for j in plant.joints])
    hi = np.array([j.upper for j in plant.joints])
    slack = 2e-8 * np.maximum(1.0, np.abs([lo, hi]))  # IPOPT relaxes bounds by 1e-8·max(1, |b|) (bound_relax_factor)
    assert np.all(g.joint_positions >= lo - slack[0]) and np.all(g.joint_positions <= hi + slack[1])


def test_solve_from_a_previous_result_is_a_continuation_step():
    """``Planner.solve(start=result)`` starts from that result's point and chart centres: solving
    the same problem again takes fewer iterations to the same optimum (IPOPT restarts its barrier:
    a primal start saves iterations, it does not make them vanish); another objective (min_thrust2
    after min_torque) starts from the first plan; a result of another N is refused."""
    plant = phantom2_table_4_1()
    problem = OCProblem.point_to_point(plant, (2.0, 1.0, 1.0), 30.0, duration=3.0)
    planner = Planner(plant, 10, compiled=False)
    first = planner.solve(problem)
    again = planner.solve(problem, start=first)
    assert first.success and again.success and again.iterations < first.iterations, (first.iterations, again.iterations)
    assert abs(again.objective - first.objective) <= 1e-8 * first.objective
    other = Planner(plant, 10, objective="min_thrust2", compiled=False)
    cont = other.solve(OCProblem.point_to_point(plant, (2.0, 1.0, 1.0), 30.0, duration=3.0,
                                                objective="min_thrust2"), start=first)
    assert cont.success
    with pytest.raises(ValueError):
        Planner(plant, 12, compiled=False).solve(problem, start=first)
