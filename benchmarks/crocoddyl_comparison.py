"""The thesis's 12 minimum-torque quadrotor problems (Table 4.2) solved with Crocoddyl.

Crocoddyl is an optional extra (``pip install crocoddyl``, see ``pyproject.toml``'s ``bench``
extra): it is imported inside the functions only, so importing this module never needs it.
:func:`run` returns the results that ``benchmarks/bench_ocp.py`` prints beside our planners;
``python benchmarks/crocoddyl_comparison.py`` prints them as a table.

The model
---------
* **Body**: one Pinocchio free-flyer joint (named ``root_joint``, the name
  ``ActuationModelFloatingBaseThrusters`` requires) carrying the whole vehicle,
  ``pin.Inertia`` from ``plant.G_b`` (thesis order, converted by
  :func:`mavpin.spatial.inertia_to_pin`), gravity ``plant.gravity_world``; the joint frame is
  the body frame ``{b}`` and a body frame ``base`` is attached to it. State
  ``x = (p, quat_xyzw, v_b, ω_b)`` (Pinocchio order, twist in ``{b}``, ``docs/conventions.md``).
* **Thrusters**: one ``crocoddyl.Thruster`` per column ``i`` of ``plant.K``: with the force part
  ``f_i`` and torque part ``τ_i`` of the column (per ``θ̇_i²``), the thruster's ``z`` axis is
  ``n_i = f_i/‖f_i‖`` (``‖f_i‖ = k_t``), its origin the moment arm ``r_i = f_i × τ_i / ‖f_i‖²``
  (the point of the line of action nearest to the origin of ``{b}``, so ``τ_i = r_i × f_i + c_i
  n_i``), and its torque coefficient ``ctorque = |c_i| / k_t = κ_i / k_t`` [m], type ``CW`` when
  ``c_i > 0`` (Crocoddyl's ``CW`` adds ``+ctorque·thrust`` about the thruster's ``z``, ``CCW``
  subtracts it). :func:`allocation_error` checks that the actuation's body wrench equals
  ``plant.K θ̇²`` for random thrusts ``f = k_t θ̇²``.
* **Controls** ``u = f`` [N], the rotor thrusts, constant on each interval (zero-order hold),
  bounds ``[k_t θ̇_min², k_t θ̇_max²]``; ``DifferentialActionModelFreeFwdDynamics`` integrated by
  ``IntegratedActionModelRK`` (classical RK4, one step per interval), ``dt = duration / N``.
* **Running cost** = our objective rate ``Σ κ_i² θ̇_i⁴ = Σ (κ_i/k_t)² f_i²`` [N²m²]: a
  ``ResidualModelControl`` (``r = u``) with ``ActivationModelWeightedQuad`` weights
  ``w_i = (κ_i/k_t)²`` — that activation is ``½ Σ w_i r_i²`` — and cost weight **2**. The RK4
  model multiplies the stage-cost average by ``dt``, and with a constant control the four stage
  costs are equal, so Crocoddyl's running cost is exactly ``J = Σ_k dt Σ_i (κ_i/k_t)² f_ik²``
  [N²m²s], the same quantity as our planners' objective. :func:`run` recomputes ``J`` from the
  thrusts with that formula and checks it against Crocoddyl's own running cost.
* **Terminal cost** (soft), weight :data:`TERMINAL_WEIGHT` on the quadratic activation
  ``½‖r‖²``: ``ResidualModelFramePlacement`` of ``base`` to the target pose (``log6`` of the pose
  error, [m] and [rad]) and ``ResidualModelFrameVelocity`` of ``base`` (LOCAL) to the target
  twist (zero) [m/s, rad/s]. The terminal model has ``dt = 0`` (cost not multiplied by a time);
  :func:`build_problem` checks its value at the initial state against ``mavpin.lie.log6``.
  **Weight 100** (N²m²s per unit squared residual): the running cost is small in these units
  (hovering for 5 s costs ``J_h ≈ 4.2e-3 N²m²s``), so 100 already prices a 1 mm or 1 mrad
  terminal error at ``5e-5 ≈ 1 %`` of ``J_h``. Larger weights make the problem stiffer: on the
  case yaw 90°, (7, 6, 5) BoxFDDP stops at 500 iterations 9 % (weight 1e3) and 13 % (1e5) above
  the objective it reaches with 100. With 100, 11 of the 12 cases meet ``th_stop``; the case
  yaw 90°, (8, −9, 10) stops at 500 iterations with an objective already below our NLP's.
* **Initial state**: the problem's initial pose and twist; **initial guess**: hover thrusts on
  every interval and the states of their rollout (feasible, so ``solve(..., is_feasible=True)``).
  ``SolverBoxFDDP``, ``maxiter`` :data:`MAX_ITER`, ``th_stop`` :data:`TH_STOP`, one thread
  (``ShootingProblem.nthreads = 1``); the time is
  ``time.perf_counter()`` around ``solve`` only (problem and solver built beforehand), median
  over ``repeat`` solves from the same guess.

What differs from our NLP (``optimal_control``, multiple shooting + IPOPT/fatrop)
--------------------------------------------------------------------------------
* the terminal pose and twist are a penalty, not equality constraints: they are met only to
  the reported terminal errors;
* no rotor-speed boundary conditions: the thesis's hover speeds at ``t = 0`` and ``t = tf``
  cannot be imposed on thrust controls (the first and last thrusts are free);
* thrusts are piecewise constant, our rotor speeds piecewise linear (continuous), so the
  optimal objectives of the two discretisations differ slightly;
* one RK4 step on Crocoddyl's state manifold per interval, against our default one step of an
  order-5 Runge–Kutta–Munthe-Kaas method (Cayley map on SO(3) × R³).

Binary compatibility: the crocoddyl 3.2.1 wheels work with ``pin`` 4.0.0; with ``pin`` 4.1.0
(which pip picks by default) crocoddyl reads Pinocchio's data wrongly (frame placements of zero,
NaN costs, then a crash). :func:`build_problem` detects this and raises ``RuntimeError``.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mavpin import lie  # noqa: E402
from mavpin.spatial import force_from_pin, inertia_to_pin, motion_from_pin, motion_to_pin, se3_from_matrix  # noqa: E402
from mavpin.state import pose_from_pin, pose_to_pin  # noqa: E402
from optimal_control.plant import Plant  # noqa: E402
from optimal_control.problem import OCProblem  # noqa: E402
from optimal_control.thesis import cases  # noqa: E402

TERMINAL_WEIGHT = 100.0  # on ½‖r‖² of the terminal pose [m, rad] and twist [m/s, rad/s] residuals
MAX_ITER = 500
TH_STOP = 1e-9  # FDDP stopping criterion (expected improvement) [N²m²s]
BOUND_TOL = 1e-6  # a thrust within this of a bound counts as active [N]
FRAME = "base"


def available() -> bool:
    """Whether ``crocoddyl`` can be imported."""
    try:
        import crocoddyl  # noqa: F401
    except ImportError:
        return False
    return True


def thruster_geometry(plant: Plant) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Per rotor, ``(r, n, c)`` from the column of ``plant.K``: moment arm ``r`` [m] in ``{b}``,
    unit thrust axis ``n`` in ``{b}``, and drag torque about ``n`` per unit thrust ``c`` [m]
    (signed), such that ``K[:, i] = k_t (r × n + c n, n)`` (thesis order).

    Raises ``ValueError`` if a column has no force or a torque the model cannot represent.
    """
    out = []
    for i in range(plant.n_rotors):
        tau, f = plant.K[0:3, i], plant.K[3:6, i]
        kt = float(np.linalg.norm(f))
        if not kt > 0:
            raise ValueError(f"rotor {plant.rotor_names[i]!r}: column {i} of K has no force")
        n = f / kt
        r = np.cross(f, tau) / kt**2
        c = float(n @ tau) / kt
        residual = np.linalg.norm(tau - np.cross(r, f) - c * kt * n)
        if residual > 1e-12 * max(1.0, float(np.linalg.norm(tau))):
            raise ValueError(f"rotor {plant.rotor_names[i]!r}: torque column {tau} is not r × f + c f")
        out.append((r, n, c))
    return out


def _thrust_bounds(plant: Plant, problem: OCProblem) -> tuple[np.ndarray, np.ndarray]:
    """Thrust bounds ``k_t θ̇_min², k_t θ̇_max²`` [N] from the problem's rotor-speed bounds."""
    kt = np.asarray(plant.thrust, dtype=float)
    return kt * np.asarray(problem.speed_min) ** 2, kt * np.asarray(problem.speed_max) ** 2


def build_actuation(plant: Plant, problem: OCProblem):
    """Pinocchio model, ``crocoddyl.StateMultibody`` and thruster actuation of ``plant``."""
    import crocoddyl
    import pinocchio as pin

    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(joint, inertia_to_pin(plant.G_b), pin.SE3.Identity())
    model.addBodyFrame(FRAME, joint, pin.SE3.Identity(), 0)
    model.gravity.linear = np.asarray(plant.gravity_world, dtype=float)
    state = crocoddyl.StateMultibody(model)
    lo, hi = _thrust_bounds(plant, problem)
    thrusters = []
    for (r, n, c), f_lo, f_hi in zip(thruster_geometry(plant), lo, hi):
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), n).matrix()
        kind = crocoddyl.ThrusterType.CW if c > 0 else crocoddyl.ThrusterType.CCW
        thrusters.append(crocoddyl.Thruster(pin.SE3(R, r), abs(c), kind, float(f_lo), float(f_hi)))
    return model, state, crocoddyl.ActuationModelFloatingBaseThrusters(state, thrusters)


def allocation_error(plant: Plant, state, actuation, samples: int = 20, seed: int = 0) -> float:
    """Largest ``|wrench − K θ̇²|`` [N, N·m] over random speeds ``θ̇ ∈ [0, θ̇_max]``, where
    ``wrench`` is the actuation's generalized force on the free flyer (body wrench in ``{b}``,
    converted to thesis order) for the thrusts ``f = k_t θ̇²``."""
    rng = np.random.default_rng(seed)
    data = actuation.createData()
    x = state.zero()
    err = 0.0
    for _ in range(samples):
        speeds = rng.uniform(0.0, 1.0, plant.n_rotors) * np.asarray(plant.speed_max)
        actuation.calc(data, x, np.asarray(plant.thrust) * speeds**2)
        err = max(err, float(np.max(np.abs(force_from_pin(np.array(data.tau)) - plant.K @ speeds**2))))
    return err


def build_problem(plant: Plant, problem: OCProblem, N: int, terminal_weight: float = TERMINAL_WEIGHT):
    """``(crocoddyl.ShootingProblem, state, actuation, dt)`` of ``problem`` (see module docstring)."""
    import crocoddyl
    import pinocchio as pin

    model, state, actuation = build_actuation(plant, problem)
    nu = actuation.nu
    frame = model.getFrameId(FRAME)
    dt = problem.duration / N
    ratio = np.asarray(plant.drag_torque, dtype=float) / np.asarray(plant.thrust, dtype=float)
    lo, hi = _thrust_bounds(plant, problem)

    running = crocoddyl.CostModelSum(state, nu)
    running.addCost("torque", crocoddyl.CostModelResidual(
        state, crocoddyl.ActivationModelWeightedQuad(ratio**2), crocoddyl.ResidualModelControl(state, nu)), 2.0)
    terminal = crocoddyl.CostModelSum(state, nu)
    target = se3_from_matrix(problem.final.pose)
    terminal.addCost("pose", crocoddyl.CostModelResidual(
        state, crocoddyl.ResidualModelFramePlacement(state, frame, target, nu)), terminal_weight)
    terminal.addCost("twist", crocoddyl.CostModelResidual(
        state, crocoddyl.ResidualModelFrameVelocity(
            state, frame, pin.Motion(motion_to_pin(problem.final.twist)), pin.LOCAL, nu)), terminal_weight)

    def integrated(costs, step):
        dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, costs)
        dam.u_lb, dam.u_ub = lo, hi
        iam = crocoddyl.IntegratedActionModelRK(dam, crocoddyl.RKType.four, step)
        iam.u_lb, iam.u_ub = lo, hi
        return iam

    x0 = np.concatenate([pose_to_pin(problem.initial.pose),
                         motion_to_pin(problem.initial.twist)])
    shooting = crocoddyl.ShootingProblem(x0, [integrated(running, dt)] * N, integrated(terminal, 0.0))
    shooting.nthreads = 1  # single-threaded like our planners (2 threads do not help on 2 shared cores)
    shooting.terminalModel.calc(shooting.terminalData, x0)
    pose_error = lie.log6(lie.inverse(problem.final.pose) @ problem.initial.pose)
    twist_error = problem.initial.twist - problem.final.twist
    expected = 0.5 * terminal_weight * float(pose_error @ pose_error + twist_error @ twist_error)
    if not abs(shooting.terminalData.cost - expected) <= 1e-9 * max(1.0, expected):
        raise RuntimeError(
            f"crocoddyl's terminal cost at x0 is {shooting.terminalData.cost}, expected {expected}: the "
            f"crocoddyl and pin wheels disagree on pinocchio's data layout (crocoddyl "
            f"{crocoddyl.__version__}, pinocchio {pin.__version__}; crocoddyl 3.2.1 needs pin 4.0.0)")
    return shooting, state, actuation, dt


def _terminal_errors(problem: OCProblem, xN: np.ndarray) -> tuple[float, float, float]:
    """Position [m], rotation ``‖log(R_fᵀ R_N)‖`` [rad] and twist ``‖V_N − V_f‖`` (mixed) errors."""
    T_N = pose_from_pin(xN[:7])
    T_f = problem.final.pose
    dp = float(np.linalg.norm(T_N[:3, 3] - T_f[:3, 3]))
    dR = float(np.linalg.norm(lie.log3(T_f[:3, :3].T @ T_N[:3, :3])))
    dV = float(np.linalg.norm(motion_from_pin(xN[7:13]) - problem.final.twist))
    return dp, dR, dV


def solve_case(plant: Plant, problem: OCProblem, N: int = 50, repeat: int = 3,
               terminal_weight: float = TERMINAL_WEIGHT) -> dict:
    """Solve ``problem`` ``repeat`` times with ``SolverBoxFDDP`` from the guess "initial rotor
    speeds' thrusts on every interval" (hover); report the median solve time [ms], the last
    solution's objective and terminal errors."""
    import crocoddyl

    shooting, state, actuation, dt = build_problem(plant, problem, N, terminal_weight)
    lo, hi = _thrust_bounds(plant, problem)
    hover_thrust = np.asarray(plant.thrust) * np.asarray(problem.initial.speeds) ** 2
    us0 = [hover_thrust.copy() for _ in range(N)]
    xs0 = shooting.rollout(us0)
    times = []
    for _ in range(repeat):
        solver = crocoddyl.SolverBoxFDDP(shooting)
        solver.th_stop = TH_STOP
        t0 = time.perf_counter()
        converged = solver.solve(xs0, us0, MAX_ITER, True)
        times.append(time.perf_counter() - t0)
    shooting.calc(solver.xs, solver.us)
    us = np.array(solver.us)
    ratio = np.asarray(plant.drag_torque) / np.asarray(plant.thrust)
    J = float(dt * np.sum(ratio**2 * us**2))
    croc_running = float(sum(d.cost for d in shooting.runningDatas))
    dp, dR, dV = _terminal_errors(problem, np.array(solver.xs[-1]))
    return {
        "solve_ms": 1e3 * statistics.median(times), "iterations": int(solver.iter),
        "converged": bool(converged), "feasible": bool(solver.isFeasible), "stop": float(solver.stop),
        "objective": J, "objective_over_hover": J / problem.hover_cost,
        "running_cost_rel_diff": abs(croc_running - J) / J,
        "terminal_cost": float(shooting.terminalData.cost),
        "position_error_m": dp, "rotation_error_rad": dR, "twist_error": dV,
        "bounds_active": bool(np.any(us <= lo + BOUND_TOL) or np.any(us >= hi - BOUND_TOL)),
        "thrust_min_N": float(us.min()), "thrust_max_N": float(us.max()),
    }


def run(plant: Plant, repeat: int = 3, N: int = 50, terminal_weight: float = TERMINAL_WEIGHT) -> dict:
    """Solve the 12 cases of Table 4.2 with Crocoddyl (see module docstring).

    Returns ``{"version", "solver", "terminal_weight", "integrator", "N", "allocation_error",
    "cases": [per-case dict], "median_ms", "max_ms"}``; per case: ``case``, ``thesis_time_s``,
    ``solve_ms`` (median over ``repeat``), ``iterations``, ``converged`` (``solve``'s return
    value), ``feasible``, ``stop``, ``objective`` [N²m²s] (our formula on the thrusts),
    ``objective_over_hover``, ``running_cost_rel_diff`` (against Crocoddyl's running cost),
    ``terminal_cost``, terminal ``position_error_m``, ``rotation_error_rad``, ``twist_error``,
    ``bounds_active``, ``thrust_min_N``/``thrust_max_N``.
    """
    import crocoddyl

    rows = []
    for case in cases():
        problem = case.problem(plant)
        rows.append({"case": case.label, "thesis_time_s": case.thesis[1],
                     **solve_case(plant, problem, N, repeat, terminal_weight)})
    _, state, actuation = build_actuation(plant, cases()[0].problem(plant))
    return {"version": crocoddyl.__version__, "solver": "SolverBoxFDDP", "terminal_weight": terminal_weight,
            "integrator": "IntegratedActionModelRK (RK4, 1 step per interval)", "N": N,
            "allocation_error": allocation_error(plant, state, actuation), "cases": rows,
            "median_ms": statistics.median(r["solve_ms"] for r in rows),
            "max_ms": max(r["solve_ms"] for r in rows)}


def main(argv=None) -> int:
    import argparse

    from optimal_control.plant import phantom2_table_4_1

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="solves per case (median time)")
    ap.add_argument("--weight", type=float, default=TERMINAL_WEIGHT, help="terminal cost weight")
    args = ap.parse_args(argv)
    if not available():
        print("crocoddyl is not installed: nothing to compare")
        return 1
    out = run(phantom2_table_4_1(), repeat=args.repeat, terminal_weight=args.weight)
    print(f"crocoddyl {out['version']}, {out['solver']}, {out['integrator']}, N={out['N']}, "
          f"terminal weight {out['terminal_weight']:g}")
    print(f"allocation check: max |actuation wrench − K θ̇²| = {out['allocation_error']:.1e}")
    print(f"{'case':34s} {'thesis [s]':>10s} {'croc [ms]':>9s} {'iter':>5s} {'conv':>5s} {'J/Jh':>9s} "
          f"{'Δp [m]':>8s} {'ΔR [rad]':>8s} {'ΔV':>8s} {'bounds':>6s}")
    for c in out["cases"]:
        print(f"{c['case']:34s} {c['thesis_time_s']:10.1f} {c['solve_ms']:9.1f} {c['iterations']:5d} "
              f"{str(c['converged']):>5s} {c['objective_over_hover']:9.6f} {c['position_error_m']:8.1e} "
              f"{c['rotation_error_rad']:8.1e} {c['twist_error']:8.1e} {str(c['bounds_active']):>6s}")
    print(f"median {out['median_ms']:.1f} ms, max {out['max_ms']:.1f} ms; max |J_croc − J|/J = "
          f"{max(c['running_cost_rel_diff'] for c in out['cases']):.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
