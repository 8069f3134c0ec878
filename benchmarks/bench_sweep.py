"""Benchmark: ``mavpin sweep`` and ``mavpin plan --starts`` on Dask (issue 16's acceptance).

Rows, all measured in one run on this machine:

1. **64-variant sweep**: the bundled hexarotor, arm length (8 values, 0.18-0.32 m) × alternating
   rotor tilt about the arms (8 values, 0-0.35 rad); tasks per variant: load, hover, allocation and
   one plan (hover to (2, 1, 1) m, yaw 90°, 3 s, N = 20, interpreted stage code, replayed through
   Pinocchio) — once as the **serial loop** (``run_sweep(serial=True)``: the same tasks in this
   process, one after the other), once on the **default LocalCluster** (one worker process per
   core). Throughput = variants / mean wall time over ``--rounds`` rounds of each, run in the
   order cluster, serial, serial, cluster (this VM's speed drifts by up to 1.5x over minutes; the
   ABBA order cancels a linear drift, and every round's time is printed); the cluster's wall time is
   given without and with starting the cluster. Beside them, the **machine's ceiling** for this
   work: the two halves of the sweep as two plain serial processes at once (no Dask; a CPU-bound
   CasADi/IPOPT process does not run at full speed beside another on this VM, so 2.0x is not
   reachable by any scheduler). Each cluster round starts its own cluster (its
   workers import mavpin, Pinocchio and CasADi while it starts: the start-up time) and closes it
   before the serial round, so the serial loop never shares its process with a Dask client. Target: ratio ≥ 1.7 on 2 cores.
2. **Per-task overhead on short tasks**: 128 variants with load + hover + allocation only (tens of
   ms each), on a warm cluster (4 such variants run first): overhead = (wall × worker slots − Σ task times) / tasks
   [ms], i.e. the time a slot spends per task on anything but the task (submission, scheduling,
   transfer, the client writing the rows). Target ≤ 50 ms.
3. **Multi-start**: ``mavpin plan``'s thesis case Rot(z, π/2) to (7, 6, 5) m (phantom2, 5 s,
   N = 50, default stage-code policy) from 8 starts on the LocalCluster: the best verified
   J/J_hover against the best-known optimum 1.237289 (docs/thesis-reproduction/table.md), the
   spread and the distinct optima.

Each row also gives the tasks' Σ CPU time / Σ wall time (``cpu_s``/``time_s`` of the rows): 1.0
when every task had a core to itself, lower when other processes shared the CPUs (the load
average at start and end is printed too). Writes ``benchmarks/results/bench_sweep.txt`` and ``.json``. Run on a quiet machine:
``python benchmarks/bench_sweep.py``. Numbers are never asserted in tests.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
BEST_KNOWN = 1.237289  # J/J_hover of Rot(z, pi/2) (7, 6, 5), shooting/ipopt N = 50 (thesis reproduction)


def machine() -> dict:
    out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    info = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
    info = {k.strip(): v.strip() for k, v in info.items()}
    return {"cpu": info.get("Model name", platform.processor()), "cpus": info.get("CPU(s)"),
            "threads_per_core": info.get("Thread(s) per core"), "cores_available": len(os.sched_getaffinity(0)),
            "load_average_1_5_15_at_start": [round(x, 2) for x in os.getloadavg()],
            "python": platform.python_version()}


def wait_quiet(limit: float, timeout: float, label: str) -> float:
    """Wait (polling every 10 s, at most ``timeout`` s) until the 1-minute load average is below
    ``limit``; returns the load the phase starts at."""
    t0 = time.time()
    while os.getloadavg()[0] >= limit and time.time() - t0 < timeout:
        time.sleep(10)
    load = round(os.getloadavg()[0], 2)
    print(f"{label}: starts at load {load}", flush=True)
    return load


def hexa_spec(folder: Path, arms, tilts, plan: bool, name: str | None = None) -> Path:
    lines = ['vehicle = "hexarotor"', "[[parameter]]", 'name = "arm"', 'unit = "m"', f"values = {list(arms)}", "set = ["]
    for i in range(6):
        a = 30 + 60 * i
        lines += [f'  {{ path = "rotor.rotor{i + 1}.xyz[0]", value = "arm * cos(radians({a}))" }},',
                  f'  {{ path = "rotor.rotor{i + 1}.xyz[1]", value = "arm * sin(radians({a}))" }},']
    lines += ["]", "[[parameter]]", 'name = "tilt"', 'unit = "rad"', f"values = {list(tilts)}", "set = ["]
    for i in range(6):
        a = 30 + 60 * i
        lines += [f'  {{ path = "rotor.rotor{i + 1}.rpy[0]", value = "{"" if i % 2 == 0 else "-"}tilt" }},',
                  f'  {{ path = "rotor.rotor{i + 1}.rpy[2]", value = "radians({a})" }},']
    lines += ["]", "[tasks]", "hover = true", "allocation = true"]
    if plan:
        lines += ["[[tasks.plan]]", 'name = "hop"', "to = [2.0, 1.0, 1.0]", "yaw = 90", "duration = 3",
                  "intervals = 20", "compiled = false"]
    path = folder / (name or ("hexa64.toml" if plan else "short.toml"))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def task_seconds(result, column: str = "time_s") -> float:
    return float(sum(result.rows().column(column).to_pylist()))


def cpu_share(result) -> float:
    """Σ CPU time / Σ wall time of the tasks: 1.0 when each task had its core to itself."""
    return task_seconds(result, "cpu_s") / task_seconds(result)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--short", type=int, default=128, help="short tasks for the overhead row (default 128)")
    ap.add_argument("--starts", type=int, default=8, help="starts of the multi-start row (default 8)")
    ap.add_argument("--grid", type=int, default=8, help="values per parameter of the sweep (default 8: 64 variants)")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of each sweep, run in the order dask, serial, serial, dask (default 2: a drift "
                         "of the machine's speed during the run cancels to first order)")
    ap.add_argument("--quiet-load", type=float, default=0.7,
                    help="wait before each phase until the 1-minute load is below this (default 0.7; 99: never wait)")
    ap.add_argument("--quiet-timeout", type=float, default=900, help="longest wait per phase [s] (default 900)")
    args = ap.parse_args()
    from optimal_control.sweep import Cluster, run_sweep
    from optimal_control.sweep.multistart import multi_start
    from optimal_control.sweep.spec import plan_parser

    m = machine()
    tmp = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    arms = [round(0.18 + 0.14 * i / max(args.grid - 1, 1), 4) for i in range(args.grid)]
    tilts = [round(0.35 * i / max(args.grid - 1, 1), 4) for i in range(args.grid)]
    n = args.grid ** 2
    spec64 = hexa_spec(tmp, arms, tilts, plan=True)
    quiet = open(os.devnull, "w")
    print(f"machine: {m['cpu']}, {m['cores_available']} cores; load {m['load_average_1_5_15_at_start']}", flush=True)

    loads = {}
    serial_walls, dask_walls, startups = [], [], []
    pair_walls = []
    halves = [hexa_spec(tmp, arms[: len(arms) // 2], tilts, plan=True, name="half1.toml"),
              hexa_spec(tmp, arms[len(arms) // 2:], tilts, plan=True, name="half2.toml")]
    order = (["dask", "serial", "pair", "pair", "serial", "dask"] * args.rounds)[: 3 * max(1, args.rounds)]
    names = {"dask": "default LocalCluster", "serial": "serial loop", "pair": "two serial processes side by side"}
    for i, kind in enumerate(order):
        # each cluster phase starts its own LocalCluster and closes it before the next phase: the
        # serial loop never shares the process with a client
        label = f"{n}-variant sweep, {names[kind]} (phase {i + 1}/{len(order)})"
        loads[label] = wait_quiet(args.quiet_load, args.quiet_timeout, label)
        if kind == "pair":
            # the machine's own ceiling for this work: the two halves of the sweep as two plain
            # serial processes at once (no Dask), each importing before its clock starts
            code = ("import sys, time, os; from optimal_control.sweep import run_sweep; import mavpin, casadi, pinocchio; "
                    "from optimal_control import solve; "
                    "sys.stdin.readline(); t = time.perf_counter(); "
                    "run_sweep(sys.argv[1], out=sys.argv[2], serial=True, progress=False, figure=False); "
                    "print(time.perf_counter() - t)")
            procs = [subprocess.Popen([sys.executable, "-c", code, str(h), str(tmp / f"pair{i}-{k}")],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
                     for k, h in enumerate(halves)]
            time.sleep(8.0)  # both have imported
            t1 = time.perf_counter()
            for pr in procs:
                pr.stdin.write("go\n")
                pr.stdin.flush()
            outs = [pr.communicate()[0] for pr in procs]
            pair_walls.append(time.perf_counter() - t1)
            print(f"  pair: {pair_walls[-1]:.1f} s (each {', '.join(o.strip()[:6] for o in outs)} s)", flush=True)
            continue
        if kind == "dask":
            t0 = time.perf_counter()
            with Cluster() as cluster:
                startups.append(time.perf_counter() - t0)
                workers, compute = cluster.threads, cluster.describe()
                t1 = time.perf_counter()
                dask64 = run_sweep(spec64, out=tmp / f"dask{i}", cluster=cluster, progress=quiet, figure=False)
                dask_walls.append(time.perf_counter() - t1)
            print(f"  cluster: {dask_walls[-1]:.1f} s (+ start-up {startups[-1]:.1f} s)", flush=True)
        else:
            t1 = time.perf_counter()
            serial = run_sweep(spec64, out=tmp / f"serial{i}", serial=True, progress=quiet, figure=False)
            serial_walls.append(time.perf_counter() - t1)
            print(f"  serial: {serial_walls[-1]:.1f} s", flush=True)
    startup = sum(startups) / len(startups)
    short_spec = hexa_spec(tmp, [round(0.18 + 0.001 * i, 4) for i in range(args.short)], [0.2], plan=False)
    warm_spec = hexa_spec(tmp, [0.18, 0.19, 0.2, 0.21], [0.1], plan=False, name="warm.toml")
    loads["short tasks, LocalCluster"] = wait_quiet(args.quiet_load, args.quiet_timeout,
                                                    "short tasks on a warm cluster")
    with Cluster() as cluster:
        run_sweep(warm_spec, out=tmp / "warm", cluster=cluster, progress=quiet, figure=False)  # imports done
        t2 = time.perf_counter()
        short = run_sweep(short_spec, out=tmp / "short", cluster=cluster, progress=quiet, figure=False)
        short_wall = time.perf_counter() - t2
    t3 = time.perf_counter()
    short_serial = run_sweep(short_spec, out=tmp / "short-serial", serial=True, progress=quiet, figure=False)
    short_serial_wall = time.perf_counter() - t3
    serial_wall, dask_wall = sum(serial_walls) / len(serial_walls), sum(dask_walls) / len(dask_walls)
    pair_wall = sum(pair_walls) / len(pair_walls)

    ok64 = (serial.counts.get("ok", 0), dask64.counts.get("ok", 0))
    plans_ok = sum(bool(x) for x in dask64.rows().column("hop.success").to_pylist())
    thr_serial, thr_dask = n / serial_wall, n / dask_wall
    thr_dask_cold = n / (dask_wall + startup)
    short_task_ms = 1e3 * task_seconds(short) / args.short
    overhead_ms = 1e3 * (short_wall * workers - task_seconds(short)) / args.short
    serial_overhead_ms = 1e3 * (short_serial_wall - task_seconds(short_serial)) / args.short

    loads["multi-start"] = wait_quiet(args.quiet_load, args.quiet_timeout, f"multi-start --starts {args.starts}")
    plan_args = plan_parser().parse_args(["phantom2"])  # mavpin plan's defaults: the thesis case
    ms = multi_start(plan_args, args.starts, progress=quiet)
    best = ms.best_run
    best_ratio = best["objective_over_hover"] if best else float("nan")

    load_end = [round(x, 2) for x in os.getloadavg()]
    rows = [
        (f"{n} variants (hover+allocation+plan), serial loop", f"{serial_wall:.1f} s", f"{thr_serial:.3f} variants/s",
         f"{ok64[0]} ok; tasks' CPU/wall {cpu_share(serial):.2f}; rounds "
         + ", ".join(f"{w:.1f}" for w in serial_walls) + " s"),
        (f"{n} variants, default LocalCluster (fresh each round)", f"{dask_wall:.1f} s", f"{thr_dask:.3f} variants/s",
         f"{ok64[1]} ok, {plans_ok} plans verified; tasks' CPU/wall {cpu_share(dask64):.2f}; rounds "
         + ", ".join(f"{w:.1f}" for w in dask_walls) + " s"),
        ("  throughput ratio LocalCluster / serial", "", f"{thr_dask / thr_serial:.2f}x (target >= 1.7x)", ""),
        (f"{n} variants as two serial processes side by side (no Dask)", f"{pair_wall:.1f} s",
         f"{n / pair_wall:.3f} variants/s", "rounds " + ", ".join(f"{w:.1f}" for w in pair_walls) + " s"),
        ("  the machine's ceiling for this work: pair / serial", "", f"{serial_wall / pair_wall:.2f}x",
         f"LocalCluster reaches {(serial_wall / dask_wall) / (serial_wall / pair_wall):.0%} of it"),
        ("  with the cluster's start-up", f"{dask_wall + startup:.1f} s", f"{thr_dask_cold / thr_serial:.2f}x",
         f"start-up {startup:.1f} s"),
        (f"{args.short} short tasks (load+hover+allocation), cluster", f"{short_wall:.2f} s",
         f"{args.short / short_wall:.1f} tasks/s", f"task {short_task_ms:.1f} ms"),
        ("  per-task overhead (wall x slots - task time) / tasks", "", f"{overhead_ms:.1f} ms (target <= 50 ms)",
         f"serial loop: {serial_overhead_ms:.1f} ms"),
        (f"--starts {args.starts}, Rot(z, pi/2) (7, 6, 5), phantom2 N=50", f"{ms.wall_s:.1f} s",
         f"best J/J_hover {best_ratio:.6f}", f"best known {BEST_KNOWN:.6f}: "
                                             f"{'reached' if abs(best_ratio - BEST_KNOWN) < 1e-6 else 'NOT reached'}"),
        ("  spread of the verified starts", "", f"{ms.spread_percent:.3g} %",
         f"{len(ms.verified)}/{len(ms.runs)} verified; optima " + ", ".join(f"{o:.6f} x{len(ix)}" for o, ix in ms.optima)),
    ]
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    lines = [f"bench_sweep: {m['cpu']}, {m['cores_available']} cores ({compute}); Python {m['python']}",
             "1-minute load at the start of each phase: " + ", ".join(f"{k} {v}" for k, v in loads.items())
             + f"; load average at the end {load_end}", ""]
    lines += [" | ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in rows]
    lines += ["", "starts:", ms.table()]
    text = "\n".join(lines)
    print("\n" + text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_sweep.txt").write_text(text + "\n", encoding="utf-8")
    doc = {"machine": {**m, "load_average_1_5_15_at_end": load_end}, "load_at_phase_start": loads, "compute": compute,
           "sweep": {"variants": n, "serial_wall_s": serial_wall, "dask_wall_s": dask_wall,
                     "phase_order": order, "serial_rounds_s": serial_walls, "dask_rounds_s": dask_walls, "pair_rounds_s": pair_walls,
                     "pair_wall_s": pair_wall, "ceiling_ratio": serial_wall / pair_wall, "cluster_startup_s": startup, "cluster_startups_s": startups,
                       "throughput_serial": thr_serial, "throughput_dask": thr_dask,
                       "ratio": thr_dask / thr_serial, "ratio_with_startup": thr_dask_cold / thr_serial,
                       "ok_serial": ok64[0], "ok_dask": ok64[1], "plans_verified": plans_ok,
                       "task_cpu_over_wall_serial": cpu_share(serial), "task_cpu_over_wall_dask": cpu_share(dask64)},
           "short_tasks": {"count": args.short, "wall_s": short_wall, "mean_task_ms": short_task_ms,
                           "overhead_ms": overhead_ms, "serial_overhead_ms": serial_overhead_ms, "slots": workers},
           "multistart": {"starts": args.starts, "wall_s": ms.wall_s, "best_start": ms.best,
                          "best_objective_over_hover": best_ratio, "best_known": BEST_KNOWN,
                          "spread_percent": ms.spread_percent,
                          "optima": [{"objective_over_hover": o, "starts": ix} for o, ix in ms.optima],
                          "runs": [{k: v for k, v in r.items() if k not in ("positions", "trajectory", "as_dict", "summary")}
                                   for r in ms.runs]}}
    (RESULTS / "bench_sweep.json").write_text(json.dumps(doc, indent=2, default=float) + "\n", encoding="utf-8")
    print(f"\nwrote {RESULTS / 'bench_sweep.txt'} and .json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
