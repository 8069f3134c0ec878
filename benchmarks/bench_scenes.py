"""Benchmark: plans among obstacles and through gates (issue 15).

1. **Bundled scenes** (``optimal_control/scenes``: window, slalom, room, gates), phantom2, N = 50,
   each scene's own start, target and duration, yaw 0: solved from the scene-aware guess
   (:func:`optimal_control.scene_guess.scene_guess`) ``--repeat`` times (median solve time
   and median time to make the guess); solver success, the recomputed constraint violation, the
   replay's final position error, the closest approach of the vehicle's bounding sphere to any
   obstacle along the fine replay against the margin, every gate passed, and the whole verdict
   (``PlanResult.success``). Then the same problem from the straight-line flatness guess
   (:func:`optimal_control.guess.flat_guess`, through the obstacles).
2. **Minimum time** (:mod:`bench_min_time`): phantom2 0 → (7, 6, 5) hover to hover, free final
   time, against the point-mass lower bound.
3. **Random scenes** (``--random``, default 20, seeded; :func:`random_scene`): from (0, 0, 1.5)
   to a random target 8 m away over a floor, a wall across the straight line with a window off it
   and 1–3 spheres or poles on the line; N = 30; the success rate (verified plans) from the
   straight-line guess and from the scene-aware one.

Stage code: interpreted (``compiled=False``), or with ``--compiled`` for the bundled scenes the
compiled stage code (flags ``$MAVPIN_OCP_CFLAGS``, default ``-O1``; one gcc run per scene, since
its rows are part of the code: 35–110 s each on a 2-core VM, cached). The random scenes and the
minimum-time row are always interpreted. Solve times are ``time.perf_counter()`` around the
solver call (``PlanResult.solve_time``); the guess is timed separately.

Writes ``benchmarks/results/bench_scenes.txt`` and ``.json``. Run:
``python benchmarks/bench_scenes.py [--repeat 3] [--random 20] [--seed 0]``.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    from optimal_control.compiled import cpu_model

    return {"cpu": cpu_model(), "cores_available": len(os.sched_getaffinity(0)),
            "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()], "python": platform.python_version()}


def _row(r) -> dict:
    rep = r.replay.scene if r.replay is not None and r.replay.scene is not None else {}
    return {"success": bool(r.success), "solver_success": bool(r.solver_success), "status": r.status,
            "iterations": r.iterations, "violation": float(r.max_constraint_violation),
            "replay_error_m": None if r.replay is None else float(r.replay.position_error),
            "closest_approach_m": rep.get("closest_approach_m"), "margin_m": rep.get("margin_m"),
            "gates_passed": [g["passed"] for g in rep.get("gates", [])],
            "solve_time_s": float(r.solve_time), "guess_time_s": float(r.extra.get("guess_time", 0.0)),
            "objective_over_hover": float(r.objective_ratio), "failures": r.failures[:3]}


def bundled(repeat: int, N: int, compiled: bool) -> list[dict]:
    from optimal_control.guess import flat_guess
    from optimal_control.plant import load_plant
    from optimal_control.problem import OCProblem
    from optimal_control.scene_file import bundled_scenes, load_scene
    from optimal_control.solve import Planner

    plant = load_plant("phantom2")
    rows = []
    for name in bundled_scenes():
        sc = load_scene(name)
        pr = OCProblem.point_to_point(plant, sc.target, 0.0, duration=sc.duration, start_position=sc.start,
                                      scene=sc)
        t0 = time.perf_counter()
        planner = Planner(plant, N, scene=sc, compiled=compiled)
        build = time.perf_counter() - t0
        runs = [planner.solve(pr) for _ in range(repeat)]
        row = {"scene": name, "N": N, "build_time_s": build, "runs": [_row(r) for r in runs],
               "stage_code": planner.transcription.compile_status}
        row["median_solve_time_s"] = statistics.median(x["solve_time_s"] for x in row["runs"])
        row["median_guess_time_s"] = statistics.median(x["guess_time_s"] for x in row["runs"])
        row["scene_guess"] = runs[0].extra.get("scene_guess")
        straight = planner.solve(pr, flat_guess(pr, N))
        row["straight_guess"] = _row(straight)
        rows.append(row)
        print(f"{name}: success {row['runs'][0]['success']}, closest {row['runs'][0]['closest_approach_m']:.4f} m, "
              f"median solve {row['median_solve_time_s']:.3f} s; straight guess success {straight.success}",
              flush=True)
    return rows


def random_scene(rng, index: int):
    """A floor, a wall across the straight line (x in [2.5, 5.5], 0.2 m thick, yawed up to ±20°)
    with a 1.3 m square window 0.9–1.8 m off the line, and 1–3 spheres and poles on the line."""
    from optimal_control.scene import Box, Cylinder, HalfSpace, Scene, Sphere, rotation_zyx

    start = np.array([0.0, 0.0, 1.5])
    for _ in range(100):
        target = np.array([8.0, rng.uniform(-1.5, 1.5), rng.uniform(1.0, 2.5)])
        obstacles = [HalfSpace([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], "floor")]
        sw = rng.uniform(2.5 / 8, 5.5 / 8)
        c = start + sw * (target - start)  # where the line meets the wall
        off = rng.uniform(0.9, 1.8) * np.array([0.0, *(lambda a: (np.cos(a), np.sin(a)))(rng.uniform(0, 2 * np.pi))])
        win = c + off
        win[2] = float(np.clip(win[2], 1.0, 3.0))
        R = rotation_zyx(rng.uniform(-20.0, 20.0))
        ey = R[:, 1]  # the wall's horizontal axis
        a = 0.65  # half the window's side
        yw = float((win - c) @ ey)  # window centre along the wall, from the crossing point
        lo_y, hi_y, top = -6.0, 6.0, 5.0
        for name, y0, y1, z0, z1 in (("wall left", lo_y, yw - a, 0.0, top), ("wall right", yw + a, hi_y, 0.0, top),
                                     ("wall below", yw - a, yw + a, 0.0, win[2] - a),
                                     ("wall above", yw - a, yw + a, win[2] + a, top)):
            centre = c + ey * (0.5 * (y0 + y1))
            centre[2] = 0.5 * (z0 + z1)
            obstacles.append(Box(centre, [0.2, y1 - y0, z1 - z0], R, name))
        for j in range(int(rng.integers(1, 4))):
            s = rng.choice([rng.uniform(0.12, sw - 0.12), rng.uniform(sw + 0.12, 0.88)])
            p = start + s * (target - start) + rng.uniform(-0.2, 0.2, size=3) * np.array([1, 1, 0.5])
            if rng.uniform() < 0.5:
                obstacles.append(Sphere(p, rng.uniform(0.3, 0.6), f"ball {j}"))
            else:
                obstacles.append(Cylinder(p[:2], rng.uniform(0.15, 0.35), name=f"pole {j}"))
        sc = Scene(obstacles=tuple(obstacles), margin=0.1, name=f"random {index}", start=start, target=target,
                   duration=6.0, region=(np.array([-1.0, -4.0, 0.4]), np.array([9.0, 4.0, 4.0])))
        ends = sc.distances(np.stack([start, target]))
        if np.all(ends >= 0.3945 + 0.1 + 0.2):
            return sc
    raise RuntimeError("no random scene with clear end points")


def random_scenes(count: int, seed: int, N: int) -> dict:
    from optimal_control.guess import flat_guess
    from optimal_control.plant import load_plant
    from optimal_control.problem import OCProblem
    from optimal_control.solve import Planner

    plant = load_plant("phantom2")
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(count):
        sc = random_scene(rng, i)
        pr = OCProblem.point_to_point(plant, sc.target, 0.0, duration=sc.duration, start_position=sc.start,
                                      scene=sc)
        planner = Planner(plant, N, scene=sc, compiled=False, max_iter=300)
        straight = planner.solve(pr, flat_guess(pr, N))
        aware = planner.solve(pr)
        rows.append({"scene": sc.as_dict(), "straight": _row(straight), "scene_aware": _row(aware)})
        print(f"random {i}: straight {straight.success}, scene-aware {aware.success}", flush=True)
    n = len(rows)
    return {"count": n, "seed": seed, "N": N,
            "straight_success_rate": sum(r["straight"]["success"] for r in rows) / n,
            "scene_aware_success_rate": sum(r["scene_aware"]["success"] for r in rows) / n, "rows": rows}


def table(doc: dict) -> str:
    lines = ["bench_scenes (issue 15): phantom2, IPOPT; bundled scenes' stage code: "
             + doc["bundled"][0]["stage_code"].split(":")[0] + "; random scenes and minimum time: interpreted",
             f"machine: {doc['machine']}", "",
             f"{'scene':8} {'N':>3} {'success':>7} {'violation':>9} {'replay':>9} {'closest':>8} {'margin':>6} "
             f"{'gates':>6} {'solve':>8} {'guess':>7} {'straight':>8}",
             f"{'':8} {'':>3} {'':>7} {'':>9} {'[m]':>9} {'[m]':>8} {'[m]':>6} {'':>6} {'med [s]':>8} "
             f"{'[s]':>7} {'guess':>8}"]
    for r in doc["bundled"]:
        a = r["runs"][0]
        gates = "/".join("y" if g else "n" for g in a["gates_passed"]) or "-"
        lines.append(f"{r['scene']:8} {r['N']:>3} {str(all(x['success'] for x in r['runs'])):>7} "
                     f"{a['violation']:9.1e} {a['replay_error_m']:9.1e} {a['closest_approach_m']:8.4f} "
                     f"{a['margin_m']:6.3f} {gates:>6} {r['median_solve_time_s']:8.3f} "
                     f"{r['median_guess_time_s']:7.3f} {str(r['straight_guess']['success']):>8}")
    rs = doc.get("random")
    if rs:
        lines += ["", f"random scenes: {rs['count']} (seed {rs['seed']}, N={rs['N']}): success rate from the "
                      f"straight-line guess {rs['straight_success_rate']:.0%}, from the scene-aware guess "
                      f"{rs['scene_aware_success_rate']:.0%}"]
    mt = doc.get("min_time")
    if mt:
        lines += ["", mt["line"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--random", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--intervals", type=int, default=50)
    ap.add_argument("--compiled", action="store_true",
                    help="bundled scenes with compiled stage code (one gcc run per scene, cached)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    doc = {"machine": machine(), "bundled": bundled(args.repeat, args.intervals, args.compiled)}
    if args.random:
        doc["random"] = random_scenes(args.random, args.seed, 30)
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_min_time import min_time_row

    doc["min_time"] = min_time_row()
    doc["wall_s"] = time.perf_counter() - t0
    doc["machine_after"] = machine()
    RESULTS.mkdir(exist_ok=True)
    from optimal_control.result import _jsonable

    (RESULTS / "bench_scenes.json").write_text(json.dumps(_jsonable(doc), indent=2))
    (RESULTS / "bench_scenes.txt").write_text(table(doc))
    print(table(doc))
    print(f"wrote {RESULTS / 'bench_scenes.json'}")
    print(f"wrote {RESULTS / 'bench_scenes.txt'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
