"""Minimum-time point to point for phantom2 (issue 15): 0 → (7, 6, 5), hover to hover, yaw 0.

Free final time (``--min-time``: the cost ``100 · J_hover-rate · T + ∫ Σ k_d² θ̇⁴ dt``), N = 50,
interpreted stage code. Reports the duration, how many nodes hold each rotor at its speed bound
(bang-bang), and the two lower bounds of :mod:`optimal_control.min_time` (the point mass with the
vehicle's largest thrust, solved at N = 400, and the closed form ``2 √(D / a_max)``). Writes the
plan's figure to ``benchmarks/results/min_time_phantom2.png``. Imported by ``bench_scenes.py``
(its ``min_time`` row); run alone: ``python benchmarks/bench_min_time.py``.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def min_time_row(N: int = 50) -> dict:
    from mavpin.plotting import save_figure
    from optimal_control import plots
    from optimal_control.min_time import acceleration_bound, point_mass_min_time
    from optimal_control.plant import load_plant
    from optimal_control.problem import OCProblem
    from optimal_control.solve import Planner

    plant = load_plant("phantom2")
    pr = OCProblem.point_to_point(plant, (7.0, 6.0, 5.0), 0.0, duration=5.0, duration_bounds=(0.5, 15.0),
                                  time_weight=100.0)
    r = Planner(plant, N, compiled=False, time_weight=100.0, max_iter=1000).solve(pr)
    top, low = np.asarray(plant.speed_max), np.asarray(plant.speed_min)
    at_max = (r.speeds >= top - 1e-6 * top).sum(axis=0).tolist()
    at_min = (r.speeds <= low + 1e-6 * top).sum(axis=0).tolist()
    pm = point_mass_min_time(plant, (0, 0, 0), (7, 6, 5), 400)
    ab = acceleration_bound(plant, (0, 0, 0), (7, 6, 5))
    RESULTS.mkdir(exist_ok=True)
    fig = plots.plan_figure(r, title=f"phantom2: minimum time to (7, 6, 5) m, {r.duration:.3f} s (N={N})")
    png = save_figure(fig, RESULTS / "min_time_phantom2.png")
    row = {"success": bool(r.success), "failures": r.failures[:3], "duration_s": float(r.duration), "N": N,
           "violation": float(r.max_constraint_violation),
           "replay_error_m": None if r.replay is None else float(r.replay.position_error),
           "solve_time_s": float(r.solve_time), "iterations": r.iterations,
           "nodes_at_speed_max": at_max, "nodes_at_speed_min": at_min, "nodes": N + 1,
           "point_mass_time_s": pm["time_s"], "point_mass_success": pm["success"],
           "acceleration_bound_s": ab, "max_thrust_N": pm["max_thrust_N"], "figure": str(png)}
    row["line"] = (f"minimum time phantom2 0 -> (7, 6, 5) (N={N}): success {row['success']}, T = {row['duration_s']:.3f} s; "
                   f"nodes at speed_max per rotor {at_max}, at speed_min {at_min} of {N + 1}; point-mass lower bound "
                   f"{pm['time_s']:.3f} s (N=400), closed-form bound {ab:.3f} s; ratio T / point mass "
                   f"{row['duration_s'] / pm['time_s']:.2f}")
    print(f"wrote {png}")
    return row


if __name__ == "__main__":
    row = min_time_row()
    print(row["line"])
    print(json.dumps({k: v for k, v in row.items() if k != "line"}, indent=2))
