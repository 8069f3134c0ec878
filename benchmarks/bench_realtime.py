"""Benchmark of issue 13 (real time), in one run on this machine: table and JSON.

Sections (each prints its table as it finishes):

1. **Thesis cases** (Table 4.2, N = 50, phantom2 of Table 4.1): the planner with its *default*
   settings (shooting, IPOPT, the default stage code) and with the fastest (fatrop, stage code
   compiled with ``-O2 -march=native``); per case the median over ``--repeat`` rounds in which
   the configurations take turns (:func:`bench_ocp.bench_configs`: solver call plus the initial
   guess, from the planner's flat guess), success with the Pinocchio replay in the last round.
2. **Solve time against N** (default settings, N = 50 … 400; median over the 12 cases).
3. **MPC re-solves in closed loop**: the 12 thesis plans (N = 50) flown by the rotor-body
   phantom2 — 10 % heavier and 10 % more inertia than the controller's model, body drag, a 3 m/s
   1-cosine gust from 2 to 3 s — at 200 Hz under the MPC (N = 20 and N = 50 over 1 s, one
   real-time iteration per sample) and under the SE(3) controller; the MPC's time per control
   sample (measurement, shift, linearisation, QP, command: the controller call) pooled over the 12
   flights (median, 99th percentile, max), and every flight's tracking errors. The two horizons
   alternate flight by flight (ABBA), so that the machine's slow and fast minutes fall on both.
4. **MPC on every bundled vehicle class**: a flight to a target 0.6 m away (3 s, rotor bodies).
5. **Simulation** at 1 kHz RK4 with rotor bodies (``mavpin.simulate``, single process) and the
   batched compiled steps (:mod:`bench_sim`).

Usage: ``python benchmarks/bench_realtime.py [--repeat 3] [--quick] [--json FILE]`` (``--quick``:
three thesis cases, N ≤ 100, two vehicle classes; for a smoke test).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import numpy as np  # noqa: E402

import mavpin  # noqa: E402
from mavpin.control import FixedTarget, SE3Controller, TrajectoryReference, run_closed_loop  # noqa: E402
from mavpin.control.models import scaled_vehicle, with_body_drag  # noqa: E402
from mavpin.simulation import hover_initial_condition  # noqa: E402
from mavpin.wind import OneMinusCosineGust  # noqa: E402
from optimal_control.mpc import MPCController  # noqa: E402
from optimal_control.plant import load_plant  # noqa: E402
from optimal_control.solve import Planner  # noqa: E402
from optimal_control.thesis import cases  # noqa: E402
from bench_sim import machine  # noqa: E402

FAST_FLAGS = ("-O2", "-march=native")
CLASSES = ("phantom2", "hexarotor", "octorotor", "quad_fixed_wing", "tiltrotor", "quad_tilt_wing", "quad_arm",
           "hextilt_flying_arm_5", "iris", "hector")


def speed_gauge(reps: int = 200) -> float:
    """Median time [ms] of a fixed small-matrix workload on one BLAS thread (100 products of the
    MPC's condensing size and a 200×200 Cholesky factorisation): how fast the VM runs right now,
    printed before and after each section (its speed drifts by up to 1.6× within an hour)."""
    from optimal_control.blas_threads import SingleBlasThread

    rng = np.random.default_rng(0)
    A, B, out = rng.normal(size=(17, 34)), rng.normal(size=(34, 201)), np.empty((17, 201))
    M = rng.normal(size=(400, 200))
    H = M.T @ M
    times = []
    with SingleBlasThread():
        for _ in range(reps):
            t0 = time.perf_counter()
            for _ in range(100):
                np.matmul(A, B, out=out)
            np.linalg.cholesky(H)
            times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def thesis_section(repeat: int, quick: bool) -> dict:
    from bench_ocp import bench_configs

    plant = load_plant("phantom2")
    configs = [("shooting", "ipopt", None, repeat), ("shooting", "fatrop", FAST_FLAGS, repeat)]
    rows = bench_configs(plant, configs, 50, repeat, fatrop_timeout=10.0)
    return {"configs": rows}


def scaling_section(repeat: int, quick: bool) -> dict:
    from bench_ocp import bench_configs

    plant = load_plant("phantom2")
    Ns = (50, 100) if quick else (50, 100, 200, 400)
    rows = bench_configs(plant, [("shooting", "ipopt", None, repeat, {"N": N}) for N in Ns], 50, repeat)
    out = {"N": list(Ns), "median_ms": [r["median_ms"] for r in rows], "max_ms": [r["max_ms"] for r in rows],
           "all_success": [r["all_success"] for r in rows]}
    out["growth_50_to_last"] = out["median_ms"][-1] / out["median_ms"][0]
    return out


def _start(veh, traj):
    ic = hover_initial_condition(veh)
    q0, v0 = ic["q0"].copy(), ic["v0"].copy()
    q0[0:7], v0[0:6] = traj.q[0, 0:7], traj.v[0, 0:6]
    return q0, v0


def mpc_section(quick: bool) -> dict:
    plant_oc = load_plant("phantom2")
    planner = Planner(plant_oc, 50, "shooting", "ipopt", motor_limits=False)
    all_cases = cases()[::4] if quick else cases()
    plans = [(c.label, planner.solve(c.problem(plant_oc), verify=False).trajectory) for c in all_cases]
    veh = mavpin.load_vehicle("phantom2")  # rotor bodies; the controllers' model is nominal
    plant = scaled_vehicle(with_body_drag(veh, 0.05, 0.02), 0.1, 0.1)
    gust = OneMinusCosineGust((3.0, 0.0, 0.0), start=2.0, length=1.0)
    controllers = {20: None, 50: None}
    for N in controllers:  # built (and compiled, cached) before any timing
        controllers[N] = MPCController(veh, TrajectoryReference(plans[0][1]), N=N)
    times = {20: [], 50: []}
    rows = []
    for i, (label, traj) in enumerate(plans):
        q0, v0 = _start(veh, traj)
        row = {"case": label}
        order = (20, 50) if i % 2 == 0 else (50, 20)
        for N in order:
            c = MPCController(veh, TrajectoryReference(traj), N=N)
            r = run_closed_loop(plant, traj.duration + 1.0, c, q0=q0, v0=v0, control_rate=200.0, wind=gust,
                                engine="compiled")
            st = c.statistics()
            times[N] += c.solve_times
            row[f"mpc{N}"] = {**r.tracking(), "success": r.success, "violations": list(r.run.violations),
                              "solve_time_median_ms": 1e3 * st["solve_time_median_s"],
                              "solve_time_p99_ms": 1e3 * st["solve_time_p99_s"],
                              "solve_time_max_ms": 1e3 * st["solve_time_max_s"],
                              "qp_iterations_median": st["qp_iterations_median"],
                              "qp_iterations_max": int(max(c.qp_iterations)),
                              "at_bound_fraction": st["at_bound_fraction"]}
        r = run_closed_loop(plant, traj.duration + 1.0, SE3Controller(veh, TrajectoryReference(traj)), q0=q0, v0=v0,
                            control_rate=200.0, wind=gust, engine="compiled")
        row["se3"] = {**r.tracking(), "success": r.success, "violations": list(r.run.violations)}
        rows.append(row)
        print(f"  {label:28s} mpc20 final {row['mpc20']['final_position_error_m']:.4f} m rms "
              f"{row['mpc20']['rms_position_error_m']:.4f} m | se3 rms {row['se3']['rms_position_error_m']:.4f} m",
              flush=True)
    pooled = {}
    for N, ts in times.items():
        a = 1e3 * np.asarray(ts)
        pooled[N] = {"samples": int(a.size), "median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
                     "max_ms": float(a.max())}
    return {"plans": "Table 4.2, N = 50, planner defaults", "control_rate_hz": 200.0, "horizon_s": 1.0,
            "iterations_per_sample": 1, "mass_error": 0.1, "inertia_error": 0.1, "body_drag": [0.05, 0.02],
            "gust": {"peak_m_s": [3.0, 0.0, 0.0], "start_s": 2.0, "length_s": 1.0},
            "code": controllers[20].code, "resolve": pooled, "cases": rows}


def classes_section(quick: bool) -> list[dict]:
    out = []
    for name in (CLASSES[:2] if quick else CLASSES):
        veh = mavpin.load_vehicle(name)
        t0 = time.perf_counter()
        c = MPCController(veh, FixedTarget([0.4, -0.3, 0.35], 0.2))
        build = time.perf_counter() - t0
        ic = hover_initial_condition(veh)
        t0 = time.perf_counter()
        r = run_closed_loop(veh, 3.0, c, q0=ic["q0"], v0=ic["v0"], engine="compiled")
        wall = time.perf_counter() - t0
        st = c.statistics()
        out.append({"vehicle": name, "rotors": veh.n_rotors, "joints": list(c.plant.joint_names), "aero": c.plant.aero,
                    "success": r.success, "violations": list(r.run.violations), **r.tracking(),
                    "solve_time_median_ms": 1e3 * st["solve_time_median_s"],
                    "solve_time_p99_ms": 1e3 * st["solve_time_p99_s"], "build_s": build, "flight_wall_s": wall})
        o = out[-1]
        print(f"  {name:22s} final {o['final_position_error_m']:.2e} m, median {o['solve_time_median_ms']:.2f} ms, "
              f"success {o['success']}", flush=True)
    return out


def simulation_section(quick: bool) -> dict:
    from bench_sim import batched, open_loop

    out = {"open_loop": [open_loop(name, 3, quick) for name in ("phantom2", "quad_tilt_wing")]}
    out["batched"] = [batched("phantom2", 20000, 10, 5)]
    return out


def table(res: dict) -> str:
    m = res["machine"]
    L = [f"# bench_realtime — {m.get('cpu', '?')}, {m.get('cores_available', '?')} cores, Python "
         f"{m.get('python', '?')}, load average {m.get('load_average_1_5_15')} at the start", ""]
    if res.get("speed_gauge_ms"):
        L += ["speed gauge (a fixed small-matrix workload, ms; lower is faster) before/after each section: " +
              ", ".join(f"{k} {a:.3f}/{b:.3f}" for k, (a, b) in res["speed_gauge_ms"].items()), ""]
    if "thesis" in res:
        L += ["## Thesis cases, N = 50 (median over the rounds per case; median and max over the 12 cases)", "",
              "| configuration | median [ms] | max [ms] | all verified (replay) | code |", "|---|---|---|---|---|"]
        for r in res["thesis"]["configs"]:
            L.append(f"| {r['config']} | {r['median_ms']:.1f} | {r['max_ms']:.1f} | {r['all_success']} | "
                     f"{r['compile_status'][:60]} |")
        L.append("")
    if "scaling" in res:
        s = res["scaling"]
        L += ["## Solve time against N (default settings, median over the 12 cases)", "",
              "| N | median [ms] | max [ms] | all verified |", "|---|---|---|---|"]
        for N, a, b, ok in zip(s["N"], s["median_ms"], s["max_ms"], s["all_success"]):
            L.append(f"| {N} | {a:.1f} | {b:.1f} | {ok} |")
        L += ["", f"growth from N = {s['N'][0]} to {s['N'][-1]}: {s['growth_50_to_last']:.2f}x", ""]
    if "mpc" in res:
        mp = res["mpc"]
        L += ["## MPC re-solve time per control sample, closed loop on the thesis plans (pooled)", "",
              f"code: {mp['code']}; one real-time iteration per sample at 200 Hz, 1 s horizon", "",
              "| N | samples | median [ms] | 99th percentile [ms] | max [ms] |", "|---|---|---|---|---|"]
        for N, p in mp["resolve"].items():
            L.append(f"| {N} | {p['samples']} | {p['median_ms']:.3f} | {p['p99_ms']:.3f} | {p['max_ms']:.3f} |")
        L += ["", "## Closed loop: 12 thesis plans, +10 % mass and inertia, 3 m/s gust, rotor bodies, 200 Hz", "",
              "| case | MPC N=20 final [m] | MPC N=20 RMS [m] | MPC N=50 final [m] | MPC N=50 RMS [m] | "
              "SE(3) final [m] | SE(3) RMS [m] | MPC saturated | all within limits |",
              "|---|---|---|---|---|---|---|---|---|"]
        for r in mp["cases"]:
            a, b, c = r["mpc20"], r["mpc50"], r["se3"]
            ok = not (a["violations"] or b["violations"]) and a["success"] and b["success"]
            L.append(f"| {r['case']} | {a['final_position_error_m']:.4f} | {a['rms_position_error_m']:.4f} | "
                     f"{b['final_position_error_m']:.4f} | {b['rms_position_error_m']:.4f} | "
                     f"{c['final_position_error_m']:.4f} | {c['rms_position_error_m']:.4f} | "
                     f"{100 * a['at_bound_fraction']:.0f} % | {ok} |")
        worst = {k: max(r["mpc20"][k] for r in mp["cases"]) for k in ("final_position_error_m", "rms_position_error_m")}
        L += ["", f"MPC N=20 worst case: final {worst['final_position_error_m']:.4f} m (target <= 0.05), "
                  f"RMS {worst['rms_position_error_m']:.4f} m (target <= 0.10)", ""]
    if "classes" in res:
        L += ["## MPC on every bundled vehicle class: to (0.4, -0.3, 0.35) m, yaw 0.2 rad, 3 s, rotor bodies", "",
              "| vehicle | rotors | joints | aero | final error [m] | RMS [m] | median [ms] | p99 [ms] | "
              "within limits |", "|---|---|---|---|---|---|---|---|---|"]
        for o in res["classes"]:
            L.append(f"| {o['vehicle']} | {o['rotors']} | {len(o['joints'])} | {o['aero']} | "
                     f"{o['final_position_error_m']:.2e} | {o['rms_position_error_m']:.3f} | "
                     f"{o['solve_time_median_ms']:.2f} | {o['solve_time_p99_ms']:.2f} | "
                     f"{o['success'] and not o['violations']} |")
        L.append("")
    if "simulation" in res:
        sim = res["simulation"]
        L += ["## Simulation, 1 kHz RK4, rotor bodies, hover (median of 3 runs)", "",
              "| vehicle | mavpin.simulate (compiled engine) | compiled stepping | µs/step |", "|---|---|---|---|"]
        for o in sim["open_loop"]:
            L.append(f"| {o['vehicle']} | {o['compiled_engine']['real_time_factor']:.1f}x | "
                     f"{o['compiled_stepping']['real_time_factor']:.0f}x | "
                     f"{o['compiled_stepping']['microseconds_per_step']:.1f} |")
        L += ["", "| batched | vehicles x steps | threads | vehicle-steps/s |", "|---|---|---|---|"]
        for b in sim["batched"]:
            for key, val in b.items():
                if key.startswith("threads_"):
                    L.append(f"| {b['vehicle']} | {b['vehicles']} x {b['steps']} | {key[8:]} | "
                             f"{val['vehicle_steps_per_s']:.3g} |")
        L.append("")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="rounds of the thesis cases (default 3)")
    ap.add_argument("--quick", action="store_true", help="a smoke test: few cases, small N, two vehicles")
    ap.add_argument("--sections", default="thesis,scaling,mpc,classes,simulation",
                    help="comma-separated sections to run (default all)")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_realtime.json"))
    args = ap.parse_args(argv)
    sections = [s.strip() for s in args.sections.split(",") if s.strip()]
    res = {"machine": machine(), "command": "python benchmarks/bench_realtime.py " + " ".join(argv or sys.argv[1:])}
    print(f"machine: {res['machine']}", flush=True)
    steps = {"thesis": lambda: thesis_section(args.repeat, args.quick),
             "scaling": lambda: scaling_section(max(1, args.repeat - 1), args.quick),
             "mpc": lambda: mpc_section(args.quick), "classes": lambda: classes_section(args.quick),
             "simulation": lambda: simulation_section(args.quick)}
    for name in sections:
        if name not in steps:
            print(f"bench_realtime: unknown section {name!r}; choose from {', '.join(steps)}", file=sys.stderr)
            return 2
        t0 = time.perf_counter()
        gauge = [speed_gauge()]
        print(f"== {name} (speed gauge {gauge[0]:.3f} ms)", flush=True)
        res[name] = steps[name]()
        res.setdefault("section_wall_s", {})[name] = time.perf_counter() - t0
        gauge.append(speed_gauge())
        res.setdefault("speed_gauge_ms", {})[name] = gauge
        print(table({"machine": res["machine"], name: res[name]}).split("\n", 2)[-1], flush=True)
    text = table(res)
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1, default=lambda x: x.tolist() if isinstance(x, np.ndarray) else str(x)))
    txt = out.with_suffix(".txt")
    txt.write_text(text + "\n")
    print(text)
    print(f"wrote {out}\nwrote {txt}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
