"""Benchmark: simulation speed (open loop, batched) and closed-loop SE(3) tracking (issue 13).

In one run, on this machine (named in the header, with its load: the machine may be shared):

1. **Real-time factors** at 1 kHz RK4 on the Lie group with rotor bodies, hovering, for
   ``phantom2`` and ``quad_tilt_wing`` (wings, tilt joints), side by side:
   * *old path*: :func:`mavpin.integrate.erk_step` on :func:`forward_dynamics` (a new ``pin.Data``
     and the external forces assembled in Python at every call) — what ``simulate`` did before,
     integration only;
   * *pinocchio engine*: ``mavpin.simulate(...)`` as it is now (one workspace, rotor wrenches as
     one product: :class:`~mavpin.dynamics.pinocchio_dynamics.ForwardDynamics`), whole call with
     the recorded outputs;
   * *compiled engine*: ``mavpin.simulate(..., engine="compiled")``, whole call (the C library
     already built; its build time is listed separately);
   * *compiled stepping*: :meth:`CompiledStepper.run` alone (no outputs).
   Real-time factor = simulated time / wall time; medians of ``--repeats`` runs.
2. **The command line as a new user runs it**: ``mavpin simulate VEHICLE --duration 10 --dt 0.001``
   (a subprocess, wall time including Python start-up and imports).
3. **Batched throughput**: :meth:`CompiledStepper.batch` on ``N`` vehicles × ``steps`` steps, one
   and all threads, in vehicle-steps per second.
4. **Closed loop**: the SE(3) controller on the thesis plans (Table 4.2 cases, ``N`` intervals,
   shooting/IPOPT with interpreted functions) flown by phantom2 with rotor bodies, 10 % heavier
   (masses and inertias) than the controller's model, through a 3 m/s 1-cosine gust along world x
   (start 2 s, length 1 s, body drag 0.05 N s/m and 0.02 N s²/m² per axis), control at 200 Hz,
   1 ms steps: final, RMS and max position error, saturation share.

Writes ``benchmarks/results/bench_sim.txt`` (the table) and ``bench_sim.json``.
Run: ``python benchmarks/bench_sim.py [--quick]``. Numbers are never asserted in tests.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import mavpin
from mavpin.compiled_step import CompiledStepper
from mavpin.dynamics.pinocchio_dynamics import forward_dynamics
from mavpin.integrate import RK4, erk_step
from mavpin.simulation import hover_initial_condition

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    from optimal_control.compiled import cpu_model

    return {"host": platform.node(), "cpu": cpu_model(), "cores_available": len(os.sched_getaffinity(0)),
            "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()], "python": platform.python_version(),
            "platform": platform.platform()}


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def open_loop(name: str, repeats: int, quick: bool) -> dict:
    veh = mavpin.load_vehicle(name)  # rotor bodies
    ic = hover_initial_condition(veh)
    dt = 1e-3
    kw = dict(q0=ic["q0"], v0=ic["v0"], speeds=ic["speeds"], torques=ic["torques"], dt=dt)
    tau = np.concatenate([np.zeros(6), ic["torques"]])
    T_old = 0.05 if quick else (0.5 if name == "phantom2" else 0.1)

    def old():
        q, v = ic["q0"], ic["v0"]
        for k in range(int(round(T_old / dt))):
            st = erk_step(veh.model, RK4, lambda t, qq, vv: forward_dynamics(veh, qq, vv, tau, ic["speeds"], t=t),
                          k * dt, q, v, dt)
            q, v = st.q, st.v

    T_pin = 0.2 if quick else (2.0 if name == "phantom2" else 0.5)
    T = 2.0 if quick else 10.0
    t0 = time.perf_counter()
    stepper = mavpin.simulation.compiled_stepper(veh)
    build = time.perf_counter() - t0
    out = {"vehicle": name, "nq": veh.model.nq, "nv": veh.model.nv, "dt_s": dt,
           "compiled_build_s": build, "compiled": stepper.compiled}
    w = median_time(old, repeats)
    out["old_path"] = {"simulated_s": T_old, "wall_s": w, "real_time_factor": T_old / w}
    w = median_time(lambda: mavpin.simulate(veh, T_pin, **kw), repeats)
    out["pinocchio_engine"] = {"simulated_s": T_pin, "wall_s": w, "real_time_factor": T_pin / w}
    w = median_time(lambda: mavpin.simulate(veh, T, engine="compiled", **kw), repeats)
    out["compiled_engine"] = {"simulated_s": T, "wall_s": w, "real_time_factor": T / w}
    K = int(round(T / dt))
    w = median_time(lambda: stepper.run(ic["q0"], ic["v0"], K, ic["torques"], ic["speeds"], 0.0, dt), repeats)
    out["compiled_stepping"] = {"simulated_s": T, "wall_s": w, "real_time_factor": T / w,
                                "microseconds_per_step": 1e6 * w / K}
    a = mavpin.simulate(veh, 0.2, engine="compiled", **kw)
    b = mavpin.simulate(veh, 0.2, **kw)
    out["engines_max_position_difference_m"] = float(np.abs(a.q[:, :3] - b.q[:, :3]).max())
    return out


def cli_run(name: str, duration: float) -> dict:
    cmd = [sys.executable, "-m", "mavpin.cli", "simulate", name, "--duration", f"{duration:g}", "--dt", "0.001", "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return {"command": "mavpin " + " ".join(cmd[3:]), "exit_code": proc.returncode, "wall_s": wall,
            "real_time_factor": duration / wall}


def batched(name: str, N: int, steps: int, repeats: int) -> dict:
    veh = mavpin.load_vehicle(name)
    ic = hover_initial_condition(veh)
    stepper = mavpin.simulation.compiled_stepper(veh)
    rng = np.random.default_rng(0)
    Q = np.tile(ic["q0"], (N, 1))
    V = np.tile(ic["v0"], (N, 1))
    V[:, :6] += 0.1 * rng.normal(size=(N, 6))  # N disturbance draws
    out = {"vehicle": name, "vehicles": N, "steps": steps}
    for threads in sorted({1, len(os.sched_getaffinity(0))}):
        w = median_time(lambda: stepper.batch(Q, V, ic["torques"], ic["speeds"], 0.0, 1e-3, steps, threads), repeats)
        out[f"threads_{threads}"] = {"wall_s": w, "vehicle_steps_per_s": N * steps / w}
    return out


def closed_loop(N: int, quick: bool) -> dict:
    os.environ.setdefault("MAVPIN_OCP_INTERPRETED", "1")
    from mavpin.control import SE3Controller, TrajectoryReference, run_closed_loop
    from mavpin.control.models import scaled_vehicle, with_body_drag
    from mavpin.wind import OneMinusCosineGust
    from optimal_control.plant import load_plant
    from optimal_control.solve import Planner
    from optimal_control.thesis import cases

    plant_oc = load_plant("phantom2")
    planner = Planner(plant_oc, N, "shooting", "ipopt", motor_limits=False)
    veh = mavpin.load_vehicle("phantom2")  # rotor bodies: the plant; the controller's model is nominal
    plant = scaled_vehicle(with_body_drag(veh, 0.05, 0.02), 0.1, 0.1)
    gust = OneMinusCosineGust((3.0, 0.0, 0.0), start=2.0, length=1.0)
    rows = []
    for case in (cases()[:2] if quick else cases()):
        t0 = time.perf_counter()
        plan = planner.solve(case.problem(plant_oc), verify=False)
        t_plan = time.perf_counter() - t0
        traj = plan.trajectory
        ic = hover_initial_condition(veh)
        q0, v0 = ic["q0"].copy(), ic["v0"].copy()
        q0[0:7], v0[0:6] = traj.q[0, 0:7], traj.v[0, 0:6]
        ctrl = SE3Controller(veh, TrajectoryReference(traj))
        t0 = time.perf_counter()
        r = run_closed_loop(plant, traj.duration + 1.0, ctrl, q0=q0, v0=v0, control_rate=200.0, dt=1e-3,
                            wind=gust, engine="compiled")
        wall = time.perf_counter() - t0
        tr = r.tracking()
        rows.append({"case": case.label, "plan_status": plan.status, "plan_s": t_plan, "flight_s": traj.duration + 1.0,
                     "flight_wall_s": wall, "success": r.success, "violations": list(r.run.violations),
                     **tr})
    return {"N": N, "gust": {"peak_m_s": [3.0, 0.0, 0.0], "start_s": 2.0, "length_s": 1.0},
            "mass_error": 0.1, "inertia_error": 0.1, "body_drag": [0.05, 0.02], "control_rate_hz": 200.0,
            "cases": rows}


def table(res: dict) -> str:
    m = res["machine"]
    lines = [f"# bench_sim — {m['host']}, {m['cpu']}, {m['cores_available']} cores, load average "
             f"{m['load_average_1_5_15']} at the start (a shared machine: other jobs were running)", ""]
    lines += ["## Real-time factors, 1 kHz RK4 on the Lie group, rotor bodies, hover (median of runs)", "",
              "| vehicle | old path (integration) | pinocchio engine (simulate) | compiled engine (simulate) | "
              "compiled stepping | µs/step | C build [s] | engines differ [m] |", "|---|---|---|---|---|---|---|---|"]
    for o in res["open_loop"]:
        lines.append(f"| {o['vehicle']} | {o['old_path']['real_time_factor']:.2f}× | "
                     f"{o['pinocchio_engine']['real_time_factor']:.2f}× | {o['compiled_engine']['real_time_factor']:.1f}× | "
                     f"{o['compiled_stepping']['real_time_factor']:.0f}× | {o['compiled_stepping']['microseconds_per_step']:.1f} | "
                     f"{o['compiled_build_s']:.1f} | {o['engines_max_position_difference_m']:.1e} |")
    lines += ["", "## The command line (pinocchio engine), wall time with start-up", "",
              "| command | exit | wall [s] | real-time factor |", "|---|---|---|---|"]
    for c in res["cli"]:
        lines.append(f"| `{c['command']}` | {c['exit_code']} | {c['wall_s']:.2f} | {c['real_time_factor']:.2f}× |")
    lines += ["", "## Batched compiled steps (N vehicles / disturbance draws)", "",
              "| vehicle | N × steps | threads | wall [s] | vehicle-steps/s |", "|---|---|---|---|---|"]
    for b in res["batched"]:
        for k, v in b.items():
            if k.startswith("threads_"):
                lines.append(f"| {b['vehicle']} | {b['vehicles']} × {b['steps']} | {k[8:]} | {v['wall_s']:.3f} | "
                             f"{v['vehicle_steps_per_s']:.3g} |")
    c = res["closed_loop"]
    lines += ["", f"## Closed loop, SE(3), thesis plans (N = {c['N']}), phantom2 rotor bodies +10 % mass and inertia, "
              f"3 m/s 1-cosine gust (2-3 s), {c['control_rate_hz']:g} Hz", "",
              "| case | final error [m] | RMS error [m] | max error [m] | saturated | within limits | flight wall [s] |",
              "|---|---|---|---|---|---|---|"]
    for r in c["cases"]:
        lines.append(f"| {r['case']} | {r['final_position_error_m']:.4f} | {r['rms_position_error_m']:.4f} | "
                     f"{r['max_position_error_m']:.4f} | {100 * r['saturation_fraction']:.1f} % | "
                     f"{'yes' if r['success'] else 'no: ' + '; '.join(r['violations'])[:80]} | {r['flight_wall_s']:.2f} |")
    fin = [r["final_position_error_m"] for r in c["cases"]]
    rms = [r["rms_position_error_m"] for r in c["cases"]]
    lines.append(f"| **all {len(fin)}** | max {max(fin):.4f} | max {max(rms):.4f} | | | | |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs, two plans (a smoke test)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--plan-intervals", type=int, default=20, help="N of the thesis plans (default 20)")
    args = ap.parse_args(argv)
    res = {"machine": machine()}
    res["open_loop"] = [open_loop(n, args.repeats, args.quick) for n in ("phantom2", "quad_tilt_wing")]
    res["cli"] = [cli_run("phantom2", 2.0 if args.quick else 10.0)]
    res["batched"] = [batched("phantom2", 2000 if args.quick else 20000, 10, args.repeats),
                      batched("quad_tilt_wing", 500 if args.quick else 5000, 10, args.repeats)]
    res["closed_loop"] = closed_loop(args.plan_intervals, args.quick)
    res["machine"]["load_average_1_5_15_end"] = [round(x, 2) for x in os.getloadavg()]
    text = table(res)
    print(text)
    if not args.quick:
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / "bench_sim.txt").write_text(text)
        (RESULTS / "bench_sim.json").write_text(json.dumps(res, indent=2))
        print(f"wrote {RESULTS / 'bench_sim.txt'}\nwrote {RESULTS / 'bench_sim.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
