"""Demonstrations of the whole-vehicle pipeline (issue 10): solve time, iterations, first-use
build/compile time, verification, and a figure per demonstration.

    python benchmarks/bench_demos.py [--N 50] [--repeat 3] [--only NAME ...] [--out benchmarks/results]

For every demonstration of :mod:`optimal_control.demos`: build the planner once (its time, with
any C compile, is the first-use time), solve ``--repeat`` times from the default guess (median
solve time including the guess), replay the last plan through Pinocchio, and report success,
iterations, constraint violation, replay errors and limits. Infeasible requests are reported
with their reason. Prints a table, writes ``bench_demos.json`` and one PNG per plan into
``--out``. Compile policy is the planner's default (cached compiled code if present, else interpreted
while a background process compiles it); set MAVPIN_OCP_COMPILE=1 to compile every vehicle first.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from optimal_control import Planner, ProblemError  # noqa: E402
from optimal_control.compiled import cpu_model  # noqa: E402
from optimal_control.demos import DEMOS  # noqa: E402
from optimal_control.result import _jsonable  # noqa: E402


def figure(result, plant, title, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = 3 if plant.n_joints else 2
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.6 * rows + 1), constrained_layout=True)
    t = result.times
    p = result.positions
    for i, lab in enumerate("xyz"):
        axes[0].plot(t, p[:, i], label=f"{lab} [m]")
    axes[0].set_title(title)
    axes[0].set_ylabel("position in {s} [m]")
    axes[0].legend(loc="best", fontsize=8)
    for i, name in enumerate(plant.rotor_names):
        axes[1].plot(t, result.speeds[:, i], label=name)
    axes[1].set_ylabel("rotor speed [rad/s]")
    axes[1].legend(loc="best", fontsize=7, ncol=4)
    if plant.n_joints:
        for i, name in enumerate(plant.joint_names):
            axes[2].plot(t, result.joint_positions[:, i], label=name)
        axes[2].set_ylabel("joint position [rad]")
        axes[2].legend(loc="best", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rotor_shaft_energy(result, plant) -> float:
    """Rotor shaft energy ``∫ Σ κ_i θ̇_i³ dt`` [J] of a plan (the ``min_power`` integrand) with its
    piecewise-linear rotor speeds, by 3-point Gauss–Legendre per interval (exact: degree 3)."""
    from optimal_control.problem import make_objective
    from optimal_control.transcriptions.base import GL3_NODES, GL3_WEIGHTS

    power = make_objective("min_power", plant)
    t, w = np.asarray(result.times), np.asarray(result.speeds)
    E = 0.0
    for k in range(len(t) - 1):
        h = t[k + 1] - t[k]
        E += h * sum(wt * float(power(w[k] + s * (w[k + 1] - w[k]), plant)) for s, wt in zip(GL3_NODES, GL3_WEIGHTS))
    return E


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, default=50, help="intervals (default 50)")
    ap.add_argument("--repeat", type=int, default=3, help="solves per demonstration (default 3)")
    ap.add_argument("--only", nargs="*", help="demonstration names")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"), help="output folder")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for d in DEMOS:
        if args.only and d.name not in args.only:
            continue
        print(f"[{d.name}] {d.vehicle}: {d.request} ...", file=sys.stderr, flush=True)
        row = {"demo": d.name, "vehicle": d.vehicle, "request": d.request, "expect": d.expect,
               "objective": d.objective, "command": d.command, "N": args.N}
        try:
            plant, problem = d.build()
        except ProblemError as exc:
            row.update(outcome="refused", reason=str(exc), ok=d.expect == "infeasible")
            rows.append(row)
            continue
        t0 = time.perf_counter()
        planner = Planner(plant, args.N, objective=d.objective, steps=d.steps)
        row["build_s"] = time.perf_counter() - t0
        row["compile_status"] = getattr(planner.transcription, "compile_status", "")
        times, res = [], None
        for k in range(args.repeat):
            res = planner.solve(problem, verify=(k == args.repeat - 1))
            times.append(res.plan_time)
            if not res.solver_success and k < args.repeat - 1:  # a failure is not timed again
                res = planner.solve(problem)
                break
        rep = res.replay
        row.update(outcome="success" if res.success else "not solved", solver_status=res.status,
                   solve_s_median=statistics.median(times), solve_s_all=times, iterations=res.iterations,
                   max_constraint_violation=res.max_constraint_violation, objective=res.objective,
                   objective_unit=problem.objective.unit, failures=res.failures,
                   replay=None if rep is None else rep.as_dict(),
                   max_joint_torques=None if rep is None or rep.max_joint_torques is None
                   else np.asarray(rep.max_joint_torques).tolist())
        if res.solver_success:
            row["rotor_shaft_energy_J"] = rotor_shaft_energy(res, plant)
        row["ok"] = res.success if d.expect == "plan" else (not res.success and not res.solver_success)
        if res.success:
            png = out / f"demo_{d.name}.png"
            figure(res, plant, f"{d.vehicle}: {d.request}", png)
            row["figure"] = str(png.relative_to(ROOT)) if png.is_relative_to(ROOT) else str(png)
        rows.append(row)
    print(f"\nmachine: {cpu_model()}, {platform.python_version()}; N = {args.N}; solve = median of "
          f"{args.repeat} (guess included); build = first use (compile included when compiled)\n")
    head = f"{'demonstration':28s} {'expect':10s} {'outcome':11s} {'solve [s]':>9s} {'iter':>5s} " \
           f"{'build [s]':>9s} {'viol':>8s} {'|Δp| [m]':>9s} {'|ΔR| [rad]':>10s} {'E_shaft [J]':>11s}  ok"
    print(head)
    for r in rows:
        rp = r.get("replay") or {}
        print(f"{r['demo']:28s} {r['expect']:10s} {r['outcome']:11s} {r.get('solve_s_median', float('nan')):9.3f} "
              f"{r.get('iterations', 0):5d} {r.get('build_s', float('nan')):9.1f} "
              f"{r.get('max_constraint_violation', float('nan')):8.1e} {rp.get('position_error_m', float('nan')):9.1e} "
              f"{rp.get('rotation_error_rad', float('nan')):10.1e} {r.get('rotor_shaft_energy_J', float('nan')):11.2f}"
              f"  {r['ok']}")
        if r["outcome"] == "refused":
            print(f"{'':28s} reason: {r['reason'][:150]}")
        elif not r["ok"] or r["expect"] == "infeasible":
            print(f"{'':28s} {'; '.join(r['failures'])[:150]}")
    js = out / "bench_demos.json"
    js.write_text(json.dumps(_jsonable({"machine": cpu_model(), "N": args.N, "repeat": args.repeat,
                                        "rows": rows}), indent=2))
    print(f"\nwrote {js}" + "".join(f", {r['figure']}" for r in rows if "figure" in r))
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
