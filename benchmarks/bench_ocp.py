"""Benchmark of the optimal-control planners on the thesis's 12 cases (Table 4.2).

Prints a table and writes JSON (``--json``, default ``benchmarks/results/bench_ocp.json``):

* per case and per configuration: median solve time over ``--repeat`` rounds
  (``time.perf_counter()`` around the solver call, plus the time to make the initial guess; the
  NLP is built once beforehand), the
  solver's own wall time, iterations, success, and the ratio to the thesis's time. In each round
  every configuration solves the 12 cases back to back (warm, as a planner in a loop), the
  configurations taking turns, so that the shared machine's slow and fast minutes fall on all;
* configurations: shooting with IPOPT and with fatrop, with the default stage code (``-O1``) and
  with stage code tuned for this CPU (``-O2 -march=native``); the tuned fatrop configuration also
  from the reference guess and with the SE(3)-exponential RK4 integrator (what the default
  integrator and guess contribute); and the thesis-faithful splines;
* solve time against ``N ∈ {25, 50, 100, 200, 400}`` of both tuned shooting configurations
  (median over the 12 cases), the growth from 50 to 400 intervals overall and per case;
* a calibration loop at the start and the end (how fast the machine ran);
* the machine (CPU model, cores).

The crocoddyl comparison (:mod:`crocoddyl_comparison`: the same 12 problems in
``SolverBoxFDDP`` with thrust controls and a terminal cost) runs only if ``crocoddyl`` is
importable, after our configurations in the same process.

Usage: ``python benchmarks/bench_ocp.py [--repeat 3] [--quick] [--json FILE]``
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from optimal_control.compiled import cpu_model  # noqa: E402
from optimal_control.guess import reference_guess  # noqa: E402
from optimal_control.plant import load_plant  # noqa: E402
from optimal_control.result import _jsonable  # noqa: E402
from optimal_control.solve import Planner  # noqa: E402
from optimal_control.thesis import cases  # noqa: E402


def machine() -> dict:
    import casadi
    import pinocchio

    return {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version(),
            "casadi": casadi.__version__, "pinocchio": pinocchio.__version__,
            "platform": platform.platform(), "load_average": os.getloadavg()}


def calibration_ms(repeat: int = 5) -> float:
    """Median time [ms] of a fixed pure-Python workload: how fast the shared machine runs now
    (it varied by 2× between runs of this benchmark); printed at the start and the end."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        s = 0
        for i in range(1_000_000):
            s += i
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


FAST_FLAGS = ("-O2", "-march=native")  # stage code tuned for this CPU (compiled once, ≈ 65 s)


def label_of(transcription, solver, flags, extra=None):
    extra = extra or {}
    notes = [" ".join(flags)] if flags else []
    notes += [extra["integrator"]] if "integrator" in extra else []
    notes += [f"{extra['guess']} guess"] if "guess" in extra else []
    return f"{transcription}/{solver}" + (f" [{', '.join(notes)}]" if notes else "")


def bench_configs(plant, configs, N, repeat, fatrop_timeout=60.0):
    """Solve the 12 cases with every configuration, in rounds: in each of ``repeat`` rounds every
    configuration solves the 12 cases back to back (as a planner used in a loop would, with its
    code warm in the caches), the configurations one after another, so that slow and fast
    minutes of the shared machine fall on all of them; per case the median over the rounds.
    ``configs``: ``(transcription, solver, flags, repeats[, extra])``; ``extra`` may set ``N``
    (overrides the default), ``integrator`` (Planner option) and ``guess="reference"`` (solve from
    :func:`reference_guess` instead of the planner's default :func:`flat_guess`).

    The time of a solve is the solver call plus making the initial guess (``solve_time +
    guess_time``): the guess is made before every solve, as a planner in a loop would."""
    planners = []
    for tr, so, flags, reps, *ex in configs:
        extra = ex[0] if ex else {}
        t0 = time.perf_counter()
        kw = {"compiler_flags": flags} if flags else {}
        kw.update({"integrator": extra["integrator"]} if "integrator" in extra else {})
        pl = Planner(plant, extra.get("N", N), tr, so, fatrop_timeout=fatrop_timeout, motor_limits=False,
                     **kw)  # the thesis's Table 4.1 has no motors
        planners.append((pl, time.perf_counter() - t0, reps, extra))
    problems = [(case, case.problem(plant)) for case in cases()]
    times = [[[] for _ in problems] for _ in configs]
    walls = [[[] for _ in problems] for _ in configs]
    last = [[None] * len(problems) for _ in configs]
    for r in range(repeat):
        for i, (pl, _, reps, extra) in enumerate(planners):
            if r >= reps:
                continue
            verify = r == min(repeat, reps) - 1  # the Pinocchio replay (outside the timing) in the last round
            for j, (_, problem) in enumerate(problems):
                if extra.get("guess") == "reference":
                    t0 = time.perf_counter()
                    guess = reference_guess(problem, pl.N)
                    tg = time.perf_counter() - t0
                    res = pl.solve(problem, guess, verify=verify)
                else:
                    res = pl.solve(problem, verify=verify)
                    tg = res.extra["guess_time"]
                times[i][j].append(res.solve_time + tg)
                walls[i][j].append(res.solver_wall_time)
                last[i][j] = res
    per = [[] for _ in configs]
    for i in range(len(configs)):
        for j, (case, _) in enumerate(problems):
            res, t = last[i][j], times[i][j]
            per[i].append({"case": case.label, "thesis_time_s": case.thesis[1],
                           "median_time_ms": 1e3 * statistics.median(t),
                           "median_solver_wall_ms": 1e3 * statistics.median(walls[i][j]),
                           "solves": len(t),
                           "iterations": res.iterations, "success": res.success, "status": res.status,
                           "objective_over_hover": res.objective_ratio,
                           "max_constraint_violation": res.max_constraint_violation,
                           "speedup_vs_thesis": case.thesis[1] / statistics.median(t)})
    out = []
    for (tr, so, flags, *_), (pl, build, _, extra), rows in zip(configs, planners, per):
        out.append({"config": label_of(tr, so, flags, extra), "transcription": tr, "solver": so,
                    "flags": list(flags or []),
                    "integrator": getattr(pl.transcription, "integrator", "n/a"),
                    "guess": extra.get("guess", "flat (planner default)"),
                    "compile_status": getattr(pl.transcription, "compile_status", "n/a"),
                    "N": pl.N, "build_time_s": build, "cases": rows,
                    "median_ms": statistics.median(r["median_time_ms"] for r in rows),
                    "max_ms": max(r["median_time_ms"] for r in rows),
                    "median_iterations": statistics.median(r["iterations"] for r in rows),
                    "all_success": all(r["success"] for r in rows)})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="rounds at N = 50 (default 3)")
    ap.add_argument("--scaling-repeat", type=int, default=5, help="rounds of the N scan (default 5)")
    ap.add_argument("--quick", action="store_true", help="skip the slow configurations and large N")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_ocp.json"))
    args = ap.parse_args(argv)
    plant = load_plant("phantom2")
    info = machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, load {info['load_average']}")
    calib = [calibration_ms()]
    print(f"calibration (1e6 Python additions): {calib[0]:.1f} ms")
    configs = [("shooting", "ipopt", None, args.repeat), ("shooting", "fatrop", None, args.repeat),
               ("shooting", "ipopt", FAST_FLAGS, args.repeat), ("shooting", "fatrop", FAST_FLAGS, args.repeat)]
    # what the integrator and the guess contribute: the fastest configuration from the reference
    # guess, and session 2's fastest (SE(3) exponential, two RK4 steps, reference guess)
    configs += [] if args.quick else [
        ("shooting", "fatrop", FAST_FLAGS, args.repeat, {"guess": "reference"}),
        ("shooting", "fatrop", FAST_FLAGS, args.repeat, {"integrator": "se3-exp-rk4", "guess": "reference"}),
        ("splines", "ipopt", None, 1)]
    out = {"machine": info, "configs": bench_configs(plant, configs, 50, args.repeat), "scaling": []}
    for r in out["configs"]:
        print(f"\n{r['config']} N=50 (build {r['build_time_s']:.1f} s, {r['compile_status']}): "
              f"median {r['median_ms']:.1f} ms, max {r['max_ms']:.1f} ms, all success: {r['all_success']}")
        print(f"{'case':34s} {'thesis [s]':>10s} {'ours [ms]':>10s} {'wall':>8s} {'iter':>5s} "
              f"{'speed-up':>9s} {'J/Jh':>9s} status")
        for c in r["cases"]:
            print(f"{c['case']:34s} {c['thesis_time_s']:10.1f} {c['median_time_ms']:10.1f} "
                  f"{c['median_solver_wall_ms']:8.1f} {c['iterations']:5d} {c['speedup_vs_thesis']:8.0f}× "
                  f"{c['objective_over_hover']:9.6f} {c['status']}")
    print("\nsummary, N = 50, 12 cases (per case the median over the rounds, then median/max over the"
          " cases; configurations take turns in each round):")
    print(f"{'configuration':66s} {'median [ms]':>11s} {'max [ms]':>9s} {'iter (med)':>10s} "
          f"{'speed-up (min/med)':>19s} {'all ok':>6s}")
    for r in out["configs"]:
        sp = sorted(c["speedup_vs_thesis"] for c in r["cases"])
        print(f"{r['config']:66s} {r['median_ms']:11.1f} {r['max_ms']:9.1f} {r['median_iterations']:10.1f} "
              f"{sp[0]:8.0f}× / {statistics.median(sp):6.0f}× {str(r['all_success']):>6s}")
    Ns = (25, 50, 100) if args.quick else (25, 50, 100, 200, 400)
    sr = args.scaling_repeat
    scans = [("ipopt", {}), ("fatrop", {}), ("fatrop", {"guess": "reference"})]
    scal = [("shooting", so, FAST_FLAGS, sr, {"N": N, **ex}) for so, ex in scans for N in Ns]
    print(f"\nsolve time against N (per case the median of {sr} rounds, then the median over "
          "the 12 cases; every (solver, N) takes its turn in each round; fatrop stopped after 10 s):")
    res = bench_configs(plant, scal, 50, sr, fatrop_timeout=10.0)
    out["growth_50_to_last"] = {}
    for si in range(len(scans)):
        rs = res[si * len(Ns):(si + 1) * len(Ns)]
        label = rs[0]["config"]
        for r in rs:
            print(f"  {label:54s} N={r['N']:4d}: median {r['median_ms']:8.1f} ms, max {r['max_ms']:8.1f} ms, "
                  f"iterations (median) {r['median_iterations']:5.1f}, all success {r['all_success']}")
        s50 = next(r for r in rs if r["N"] == 50)
        per_case = [b["median_time_ms"] / a["median_time_ms"] for a, b in zip(s50["cases"], rs[-1]["cases"])]
        growth = rs[-1]["median_ms"] / s50["median_ms"]
        out["growth_50_to_last"][label] = growth
        out["scaling"].append({"config": label, "rows": [{k: r[k] for k in ("N", "median_ms", "max_ms",
                               "median_iterations", "all_success", "build_time_s", "cases")} for r in rs],
                               "per_case_growth": per_case})
        print(f"growth N=50 → N={rs[-1]['N']} of {label}: {growth:.1f}× (per case: median "
              f"{statistics.median(per_case):.1f}×, {min(per_case):.1f}–{max(per_case):.1f}×)")
    import crocoddyl_comparison as croc  # benchmarks/, beside this script

    if croc.available():
        c = croc.run(plant, repeat=args.repeat)
        out["crocoddyl"] = c
        print(f"\ncrocoddyl {c['version']} {c['solver']} ({c['integrator']}, thrust controls, soft terminal "
              f"cost weight {c['terminal_weight']:g}), same 12 problems, after ours in the same run:")
        print(f"{'case':34s} {'croc [ms]':>10s} {'iter':>5s} {'conv':>5s} {'J/Jh':>9s} {'Δp [m]':>8s} "
              f"{'ΔR [rad]':>8s}")
        for r in c["cases"]:
            print(f"{r['case']:34s} {r['solve_ms']:10.1f} {r['iterations']:5d} {str(r['converged']):>5s} "
                  f"{r['objective_over_hover']:9.6f} {r['position_error_m']:8.1e} {r['rotation_error_rad']:8.1e}")
        print(f"crocoddyl: median {c['median_ms']:.1f} ms, max {c['max_ms']:.1f} ms, converged "
              f"{sum(r['converged'] for r in c['cases'])}/12")
    else:
        out["crocoddyl"] = "not installed: comparison skipped"
        print("note: crocoddyl is not installed; the crocoddyl comparison is skipped "
              "(benchmarks/crocoddyl_comparison.py says how to install it)")
    calib.append(calibration_ms())
    out["calibration_ms"] = {"start": calib[0], "end": calib[1]}
    print(f"calibration at the end: {calib[1]:.1f} ms (start {calib[0]:.1f} ms)")
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(out), indent=2), encoding="utf-8")
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
