"""Model-predictive control (issue 13, part 3): the condensed Gauss–Newton QP, the box-QP solver,
and closed-loop flights of the MPC on the Pinocchio plant (rotor bodies, a heavier plant, a gust)."""
import json

import numpy as np
import pytest

import mavpin
from mavpin import lie
from mavpin.cli import main
from mavpin.control import FixedTarget, TrajectoryReference, make_controller, run_closed_loop
from mavpin.control.models import scaled_vehicle, with_body_drag
from mavpin.simulation import hover_initial_condition
from mavpin.wind import OneMinusCosineGust
from optimal_control.boxqp import ACTIVE_SET_STEPS, _interior_point, solve_box_qp
from optimal_control.mpc import MPCController
from optimal_control.plant import load_plant
from optimal_control.problem import make_objective
from optimal_control.rti import RTI


def _kkt_error(H, g, lo, hi, x):
    """Largest violation of the box QP's optimality conditions at ``x`` (feasibility, stationarity
    of the free variables, the sign of the multipliers of the bound ones), relative to ``g``."""
    grad = H @ x + g
    scale = max(1.0, np.abs(g).max())
    at_lo, at_hi = np.isclose(x, lo, rtol=0, atol=1e-9), np.isclose(x, hi, rtol=0, atol=1e-9)
    free = ~(at_lo | at_hi)
    return max(float(np.max(np.maximum(lo - x, 0) + np.maximum(x - hi, 0))),
               float(np.max(np.abs(grad[free]), initial=0.0)) / scale,
               float(np.max(np.maximum(-grad[at_lo], 0), initial=0.0)) / scale,
               float(np.max(np.maximum(grad[at_hi], 0), initial=0.0)) / scale)


def _random_qp(rng, n, ill=False, infinite=False):
    M = rng.normal(size=(3 * n, n))
    H = M.T @ M / n + 0.01 * np.eye(n)
    if ill:  # a direction 500 times stiffer than the others
        H = H + 5 * np.outer(M[0], M[0]) / n
    g = 3 * rng.normal(size=n)
    lo, hi = -np.ones(n), rng.uniform(0.2, 1.5, n)
    if infinite:
        lo[::3] = -np.inf
    return H, g, lo, hi


@pytest.mark.parametrize("n", [5, 40, 120])
def test_box_qp_meets_the_optimality_conditions_cold_and_warm(n):
    rng = np.random.default_rng(n)
    for trial in range(6):
        H, g, lo, hi = _random_qp(rng, n, ill=trial % 2 == 1, infinite=trial >= 4)
        r = solve_box_qp(H, g, lo, hi)
        assert r.converged and _kkt_error(H, g, lo, hi, r.x) < 1e-8
        assert np.array_equal(r.active != 0, np.isclose(r.x, lo) | np.isclose(r.x, hi))
        # warm: the next problem of a sequence, from this working set, in at most two factorisations
        g2 = g + 1e-3 * rng.normal(size=n)
        w = solve_box_qp(H, g2, lo, hi, r.active)
        assert w.converged and _kkt_error(H, g2, lo, hi, w.x) < 1e-8 and w.iterations <= 2


def test_box_qp_interior_point_fallback_solves_a_saturated_qp():
    """A QP with nearly every variable at a bound (a bang-bang manoeuvre): the active-set steps
    do not settle from an empty working set, the interior-point method and the final active-set
    polish find the exact solution."""
    rng = np.random.default_rng(7)
    n = 80
    H, g, lo, hi = _random_qp(rng, n, ill=True)
    g = 30 * g  # push most variables to their bounds
    r = solve_box_qp(H, g, lo, hi)
    assert r.converged and _kkt_error(H, g, lo, hi, r.x) < 1e-8
    assert np.count_nonzero(r.active) > 0.7 * n
    x, k = _interior_point(H, g, lo, hi, 1e-10)
    assert k < 40 and abs((0.5 * x @ H @ x + g @ x) - (0.5 * r.x @ H @ r.x + g @ r.x)) < 1e-7 * abs(g).max()
    assert ACTIVE_SET_STEPS >= 1


@pytest.mark.parametrize("N, vehicle", [(3, "phantom2"), (7, "phantom2"), (5, "quad_arm")])
def test_condensing_equals_the_stagewise_gauss_newton_qp(N, vehicle):
    """H and g of the condensed QP are JᵀJ and Jᵀr of the residuals as functions of the control
    steps, and the state steps those of the linearised dynamics (random stage data)."""
    plant = load_plant(vehicle)
    rti = RTI(plant, make_objective("min_torque", plant), N, 0.1)
    rti.load(compiled=False)
    nx, nu, nr = rti.nx, rti.nu, rti.nr
    rng = np.random.default_rng(N)
    gap, A, B = rng.normal(size=(N, nx)), 0.3 * rng.normal(size=(N, nx, nx)), rng.normal(size=(N, nx, nu))
    r, Jx, Ju = rng.normal(size=(N, nr)), rng.normal(size=(N, nr, nx)), rng.normal(size=(N, nr, nu))
    rN, JN = rng.normal(size=12 + rti.nz), rng.normal(size=(12 + rti.nz, nx))
    rti.condense(*(rng.normal(size=np.shape(a)) for a in (gap, A, B, r, Jx, Ju, rN, JN)))  # buffers reused
    H, g, step = rti.condense(gap, A, B, r, Jx, Ju, rN, JN)

    def residuals(dU):
        dU, dx, out = dU.reshape(N, nu), np.zeros(nx), []
        for k in range(N):
            out.append(r[k] + Jx[k] @ dx + Ju[k] @ dU[k])
            dx = A[k] @ dx + B[k] @ dU[k] + gap[k]
        out.append(rN + JN @ dx)
        return np.concatenate(out)

    r0 = residuals(np.zeros(N * nu))
    J = np.column_stack([residuals(e) - r0 for e in np.eye(N * nu)])
    assert np.allclose(H, J.T @ J, rtol=1e-12, atol=1e-12 * np.abs(H).max())
    assert np.allclose(g, J.T @ r0, rtol=1e-12, atol=1e-12 * np.abs(g).max())
    dU = rng.normal(size=N * nu)  # the state steps
    dx, steps = np.zeros(nx), [np.zeros(nx)]
    for k in range(N):
        dx = A[k] @ dx + B[k] @ dU.reshape(N, nu)[k] + gap[k]
        steps.append(dx)
    assert np.allclose(step(dU), np.array(steps))


def test_linearisation_matches_finite_differences_of_the_step():
    """The compiled stage's A, B are the Jacobians of its gap in the tangent chart of the node
    (``R cay(r)``, ``p + s``; central differences of the same function)."""
    plant = load_plant("phantom2")
    rti = RTI(plant, make_objective("min_torque", plant), 2, 0.05)
    st = rti.stage
    rng = np.random.default_rng(3)
    R = lie.exp3(rng.normal(size=3) * 0.3)
    p, V, z = rng.normal(size=3), 0.5 * rng.normal(size=6), 1 + 0.05 * rng.normal(size=4)
    g1 = np.concatenate([R.flatten(order="F"), p + 0.01, np.zeros(6), np.ones(4)])
    u = 1 + 0.05 * rng.normal(size=4)
    rest = [0.0, 0.05, np.array([0.1, -0.2, 0.3]), g1, np.ones(rti.nr)]

    def node(x):  # the node moved by chart coordinates x = (ξ, V, z)
        return np.concatenate([(R @ lie.cayley3(x[0:3])).flatten(order="F"), p + x[3:6], V + x[6:12], z + x[12:]])

    def gap(x, uu):
        return np.array(st(node(x), g1, uu, *rest)[0]).ravel()

    _, A, B = (np.array(o) for o in st(node(np.zeros(rti.nx)), g1, u, *rest)[:3])
    eps = 1e-6
    for j in range(rti.nx):
        e = np.zeros(rti.nx)
        e[j] = eps
        assert np.allclose((gap(e, u) - gap(-e, u)) / (2 * eps), A[:, j], rtol=1e-6, atol=1e-7)
    for j in range(rti.nu):
        e = np.zeros(rti.nu)
        e[j] = eps
        x0 = np.zeros(rti.nx)
        assert np.allclose((gap(x0, u + e) - gap(x0, u - e)) / (2 * eps), B[:, j], rtol=1e-6, atol=1e-7)


@pytest.fixture(scope="module")
def thesis_plan():
    """Table 4.2's case Rot(z, π/4) to (7, 6, 5) m at N = 20 (the planner's defaults)."""
    from optimal_control.solve import Planner
    from optimal_control.thesis import cases

    plant = load_plant("phantom2")
    case = next(c for c in cases() if "π/4" in c.label and "(7, 6, 5)" in c.label)
    plan = Planner(plant, 20, "shooting", "ipopt", motor_limits=False).solve(case.problem(plant), verify=False)
    return plan.trajectory


def _fly(controller, vehicle, traj, plant_vehicle, wind=None):
    ic = hover_initial_condition(vehicle)
    q0, v0 = ic["q0"].copy(), ic["v0"].copy()
    q0[0:7], v0[0:6] = traj.q[0, 0:7], traj.v[0, 0:6]
    return run_closed_loop(plant_vehicle, traj.duration + 1.0, controller, q0=q0, v0=v0, wind=wind,
                           engine="compiled")


def test_mpc_tracks_a_thesis_plan_through_a_gust_with_a_heavier_plant(thesis_plan):
    """The issue's closed-loop line on one thesis plan: a 3 m/s gust and a plant 10 % heavier (and
    10 % more inertia) than the controller's model, rotor bodies behind speed loops. The MPC ends
    within 5 cm and tracks within 10 cm RMS; the SE(3) controller, same conditions, does worse."""
    veh = mavpin.load_vehicle("phantom2")
    plant = scaled_vehicle(with_body_drag(veh, 0.05, 0.02), 0.1, 0.1)
    gust = OneMinusCosineGust((3.0, 0.0, 0.0), start=2.0, length=1.0)
    mpc = make_controller("mpc", veh, TrajectoryReference(thesis_plan))  # through the registry's entry point
    assert isinstance(mpc, MPCController)
    res = _fly(mpc, veh, thesis_plan, plant, gust)
    tr = res.tracking()
    assert res.success and not res.run.violations
    assert tr["final_position_error_m"] <= 0.05 and tr["rms_position_error_m"] <= 0.10
    assert np.linalg.norm(mpc.a_dist) > 0.3  # it estimated the missing thrust (≈ 0.09 g) and the gust
    st = res.summary()["controller_statistics"]
    assert st["solves"] == len(res.command_times) and st["solve_time_median_s"] > 0
    se3 = _fly(make_controller("se3", veh, TrajectoryReference(thesis_plan)), veh, thesis_plan, plant, gust)
    assert se3.tracking()["rms_position_error_m"] > 2 * tr["rms_position_error_m"]


@pytest.mark.parametrize("name", ["hexarotor", "quad_fixed_wing"])
def test_mpc_flies_to_a_target_on_other_vehicle_classes(name):
    """A rigid hexarotor and the quadrotor with fixed wings (wing forces in the MPC's model) reach
    a target 0.6 m away within 1 cm, rotor speeds within their limits."""
    veh = mavpin.load_vehicle(name)
    target = FixedTarget([0.4, -0.3, 0.35], 0.2)
    mpc = MPCController(veh, target, N=10)
    ic = hover_initial_condition(veh)
    res = run_closed_loop(veh, 3.0, mpc, q0=ic["q0"], v0=ic["v0"], control_rate=100.0, engine="compiled")
    assert res.success and not res.run.violations
    assert res.tracking()["final_position_error_m"] < 0.01
    assert np.all(res.commanded <= mpc._whi + 1e-9) and np.all(res.commanded >= mpc._wlo - 1e-9)


@pytest.mark.parametrize("name, N, horizon, rate, duration", [("quad_arm", 10, 1.0, 100.0, 3.0),
                                                              ("tiltrotor", 30, 0.75, 200.0, 2.0)])
def test_mpc_flies_vehicles_with_joints(name, N, horizon, rate, duration):
    """An arm and four tilt joints, rotor bodies: joint accelerations in the QP, joint torques by
    the model's hybrid dynamics at the measured state, the rotors' spin in the model. (Without the
    spin the tilt-rotor's flight diverges, at N = 20 and 40; with it but intervals of 50 ms it
    settles 6-8 cm off: its light tilt links coupled to spinning rotors need intervals of 25 ms,
    here 30 of them over 0.75 s: 1.2 mm after 2 s, 0.5 mm with 40 over 1 s.)"""
    veh = mavpin.load_vehicle(name, rotors="bodies")
    mpc = MPCController(veh, FixedTarget([0.3, 0.2, 0.3]), N=N, horizon=horizon)
    ic = hover_initial_condition(veh)
    res = run_closed_loop(veh, duration, mpc, q0=ic["q0"], v0=ic["v0"], control_rate=rate, engine="compiled")
    assert res.success and not res.run.violations
    assert res.tracking()["final_position_error_m"] < 0.01
    assert mpc.rti.m == len(mpc.plant.joints) > 0
    assert mpc.plant.spinning_rotors


def test_mpc_refuses_joints_it_cannot_command():
    plant_vehicle = mavpin.load_vehicle("tiltrotor")
    from optimal_control.plant import Plant

    plant = Plant.from_vehicle(mavpin.load_vehicle("tiltrotor", rotors="lumped")).with_actuation("torque")
    with pytest.raises(ValueError, match="torque.*acceleration"):
        RTI(plant, make_objective("min_torque", plant), 5, 0.1)
    rigid = load_plant("phantom2")
    with pytest.raises(ValueError, match="min_power.*sum of squares"):  # not silently a torque residual
        RTI(rigid, make_objective("min_power", rigid), 5, 0.1)
    assert plant_vehicle.n_rotors == 4


def test_cli_fly_mpc_reports_solve_times(capsys):
    code = main(["fly", "phantom2", "--to", "0.3", "0", "0.3", "--duration", "1.5", "--controller", "mpc",
                 "--controller-option", "N=10", "--controller-option", "horizon=0.8", "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    s = json.loads(out.out)
    st = s["controller_statistics"]
    assert s["controller"] == "mpc" and st["N"] == 10 and st["horizon_s"] == 0.8
    assert 0 < st["solve_time_median_s"] <= st["solve_time_p99_s"] <= st["solve_time_max_s"]
    code = main(["fly", "phantom2", "--to", "0.3", "0", "0.3", "--duration", "1", "--controller", "mpc", "--quiet"])
    out = capsys.readouterr()
    assert code == 0 and "solve time" in out.out and "ms per control sample" in out.out


@pytest.mark.parametrize("option, words", [("N=1", "N = 1"), ("horizon=-1", "horizon"), ("speed=3", "speed"),
                                           ("N", "NAME=VALUE"), ("rotor_spin=maybe", "true or false")])
def test_cli_fly_mpc_bad_option_is_one_line(capsys, option, words):
    code = main(["fly", "phantom2", "--to", "0", "0", "1", "--controller", "mpc", "--controller-option", option])
    err = capsys.readouterr().err
    assert code == 2 and words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1

