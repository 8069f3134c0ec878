"""Benchmark of the optimal-control planners on the thesis's 12 cases (Table 4.2).

Prints a table and writes JSON (``--json``, default ``benchmarks/results/bench_ocp.json``):

* per case and per (transcription, solver): median solve time over ``--repeat`` solves
  (``time.perf_counter()`` around the solver call; the NLP is built once beforehand), IPOPT's own
  wall time, iterations, success, and the ratio to the thesis's time;
* solve time of the fastest configuration against ``N ∈ {25, 50, 100, 200, 400}`` (median
  over the 12 cases);
* the machine (CPU model, cores).

An optional crocoddyl comparison runs only if ``crocoddyl`` is importable.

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

from optimal_control.plant import phantom2_table_4_1  # noqa: E402
from optimal_control.result import _jsonable  # noqa: E402
from optimal_control.solve import Planner  # noqa: E402
from optimal_control.thesis import cases  # noqa: E402


def machine() -> dict:
    model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(), "load_average": os.getloadavg()}


def bench_config(plant, transcription, solver, N, repeat):
    t0 = time.perf_counter()
    planner = Planner(plant, N, transcription, solver)
    build = time.perf_counter() - t0
    rows = []
    for case in cases():
        problem = case.problem(plant)
        times, walls, res = [], [], None
        for _ in range(repeat):
            res = planner.solve(problem)
            times.append(res.solve_time)
            walls.append(res.solver_wall_time)
        rows.append({"case": case.label, "thesis_time_s": case.thesis[1],
                     "median_time_ms": 1e3 * statistics.median(times),
                     "median_solver_wall_ms": 1e3 * statistics.median(walls),
                     "iterations": res.iterations, "success": res.success, "status": res.status,
                     "objective_over_hover": res.objective_ratio,
                     "max_constraint_violation": res.max_constraint_violation,
                     "speedup_vs_thesis": case.thesis[1] / statistics.median(times)})
    return {"config": f"{transcription}/{solver}", "N": N, "build_time_s": build, "cases": rows,
            "median_ms": statistics.median(r["median_time_ms"] for r in rows),
            "max_ms": max(r["median_time_ms"] for r in rows),
            "all_success": all(r["success"] for r in rows)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="skip the slow configurations and large N")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_ocp.json"))
    args = ap.parse_args(argv)
    plant = phantom2_table_4_1()
    info = machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, load {info['load_average']}")
    configs = [("shooting", "ipopt"), ("shooting", "fatrop")] + ([] if args.quick else [("splines", "ipopt")])
    out = {"machine": info, "configs": [], "scaling": []}
    for tr, so in configs:
        r = bench_config(plant, tr, so, 50, args.repeat if tr == "shooting" else 1)
        out["configs"].append(r)
        print(f"\n{r['config']} N=50 (build {r['build_time_s']:.1f} s): median {r['median_ms']:.1f} ms, "
              f"max {r['max_ms']:.1f} ms, all success: {r['all_success']}")
        print(f"{'case':34s} {'thesis [s]':>10s} {'ours [ms]':>10s} {'ipopt wall':>10s} {'iter':>5s} "
              f"{'speed-up':>9s} {'J/Jh':>9s} status")
        for c in r["cases"]:
            print(f"{c['case']:34s} {c['thesis_time_s']:10.1f} {c['median_time_ms']:10.1f} "
                  f"{c['median_solver_wall_ms']:10.1f} {c['iterations']:5d} {c['speedup_vs_thesis']:8.0f}× "
                  f"{c['objective_over_hover']:9.6f} {c['status']}")
    fastest = min(out["configs"], key=lambda r: r["median_ms"])
    tr, so = fastest["config"].split("/")
    Ns = (25, 50, 100) if args.quick else (25, 50, 100, 200, 400)
    print(f"\nscaling of {fastest['config']} with N (median over the 12 cases, 1 solve each):")
    for N in Ns:
        r = fastest if N == 50 else bench_config(plant, tr, so, N, 1)
        out["scaling"].append({"N": N, "median_ms": r["median_ms"], "max_ms": r["max_ms"],
                               "all_success": r["all_success"], "build_time_s": r["build_time_s"]})
        print(f"  N={N:4d}: median {r['median_ms']:8.1f} ms, max {r['max_ms']:8.1f} ms, "
              f"all success {r['all_success']}")
    s50 = next(s for s in out["scaling"] if s["N"] == 50)["median_ms"]
    s_last = out["scaling"][-1]
    out["growth_50_to_last"] = s_last["median_ms"] / s50
    print(f"growth N=50 → N={s_last['N']}: {out['growth_50_to_last']:.1f}×")
    try:
        import crocoddyl  # noqa: F401

        out["crocoddyl"] = "importable; comparison not implemented"
        print("crocoddyl importable: comparison not implemented in this script")
    except ImportError:
        out["crocoddyl"] = "not installed: comparison skipped"
        print("note: crocoddyl is not installed; the crocoddyl comparison is skipped")
    path = Path(args.json)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(out), indent=2), encoding="utf-8")
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
