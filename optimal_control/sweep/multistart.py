"""Multi-start planning (``mavpin plan ... --starts K``): K initial guesses solved in parallel on
the sweep's Dask runner, the best verified plan returned with the spread of the others.

Start 0 is the planner's own default guess (what ``mavpin plan`` uses); starts 1..K−1 are
:func:`optimal_control.guess.perturbed_guesses` (seeded): the reference path bent through a
random via point within ±5 m and, every third one, a full extra turn of the attitude path (a
guess in another homotopy class). Each worker builds the planner once (plant, NLP, and stage code
loaded or compiled per its policy, :func:`optimal_control.sweep.tasks.planner_for`) and solves
its starts with it. The best plan is the verified one (:attr:`PlanResult.success`) of least
objective (of the starts that reached it, within the grouping tolerance below, the first);
the spread is ``(max − min) / min`` of the verified objectives, and the verified
plans are grouped into distinct optima as in the thesis's initial-guess study (objectives within
1e−6 relative and paths within 1 cm at every node).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

MAX_STARTS = 256


@dataclass
class MultiStartResult:
    """``runs``: one dict per start (index, guess, success, objective, objective_over_hover,
    iterations, solve_time_s, worker, summary, failures); ``best``: the index of the best verified
    run (``None`` if none); ``optima``: ``[(objective_over_hover, [start indices])]``."""

    runs: list
    best: int | None
    optima: list = field(default_factory=list)
    wall_s: float = 0.0
    compute: str = ""

    @property
    def verified(self) -> list:
        return [r for r in self.runs if r.get("success")]

    @property
    def spread_percent(self) -> float:
        objs = [r["objective"] for r in self.verified]
        return float(100 * (max(objs) - min(objs)) / min(objs)) if objs else float("nan")

    @property
    def best_run(self) -> dict | None:
        return None if self.best is None else next(r for r in self.runs if r["index"] == self.best)

    def table(self) -> str:
        lines = [" start | guess                                | result       | J/J_hover  |  iter | time [s]",
                 "-------|--------------------------------------|--------------|------------|-------|---------"]
        for r in sorted(self.runs, key=lambda r: r["index"]):
            mark = "*" if r["index"] == self.best else " "
            res = "verified" if r.get("success") else ("killed" if r.get("killed") else "not verified")
            ratio = f"{r['objective_over_hover']:.6f}" if np.isfinite(r.get("objective_over_hover", np.nan)) else "-"
            lines.append(f" {r['index']:4d}{mark} | {r['guess'][:36]:36s} | {res:12s} | {ratio:>10s} | "
                         f"{r.get('iterations', 0):5d} | {r.get('solve_time_s', 0.0):7.2f}")
        return "\n".join(lines)

    def spread_line(self) -> str:
        v = self.verified
        opt = ", ".join(f"{o:.6f} x{len(ix)}" for o, ix in self.optima)
        return (f"starts: {len(v)}/{len(self.runs)} verified; spread of the verified objectives "
                f"{self.spread_percent:.3g} %; {len(self.optima)} distinct optim{'a' if len(self.optima) != 1 else 'um'}"
                f" (J/J_hover x starts: {opt or 'none'}); best: start {self.best}")


def guess_for(problem, N: int, index: int, count: int, seed: int):
    """The guess of start ``index`` of ``count`` (``None``: the planner's default)."""
    from ..guess import perturbed_guesses

    if index == 0:
        return None, "default (planner's own)"
    g = perturbed_guesses(problem, N, count, seed=seed)[index]
    return g, g.label


def solve_start(payload: dict) -> dict:
    """One start on a worker: ``payload`` has ``args`` (a ``mavpin plan`` namespace), ``index``,
    ``count``, ``seed``, ``compiled`` and ``verify``."""
    from ..cli.plan import _problem_from_args
    from .tasks import planner_for, plan_record, worker_name

    args = payload["args"]
    vehicle = str(args.vehicle)
    key = vehicle
    if os.path.exists(vehicle):
        st = os.stat(vehicle)
        key = f"{os.path.abspath(vehicle)}:{st.st_mtime_ns}:{st.st_size}"
    plant, planner = planner_for(args, key, payload["compiled"])
    _, problem = _problem_from_args(args, plant=plant)
    planner.transcription.check(problem)
    guess, label = guess_for(problem, planner.N, payload["index"], payload["count"], payload["seed"])
    result = planner.solve(problem, guess, verify=payload.get("verify", True))
    rec = plan_record(result, planner)
    return {**rec, "index": payload["index"], "guess": label, "worker": worker_name(), "summary": result.summary(),
            "positions": np.asarray(result.positions), "as_dict": result.as_dict(trajectories=False),
            "trajectory": result.trajectory.to_dict() if result.success else None}


def group_optima(runs: list, tol: float = 1e-6) -> list:
    groups: list = []
    for r in sorted((r for r in runs if r.get("success")), key=lambda r: r["objective"]):
        for g in groups:
            ref = g["run"]
            if abs(r["objective"] - ref["objective"]) <= tol * abs(ref["objective"]) and \
                    np.max(np.linalg.norm(r["positions"] - ref["positions"], axis=1)) < 1e-2:
                g["starts"].append(r["index"])
                break
        else:
            groups.append({"run": r, "starts": [r["index"]]})
    return [(g["run"]["objective_over_hover"], g["starts"]) for g in groups]


def multi_start(args, starts: int, *, seed: int = 0, scheduler: str | None = None, workers: int | None = None,
                serial: bool = False, compiled=None, verify: bool = True, progress=True,
                allowed_failures: int = 2, cluster=None) -> MultiStartResult:
    """Solve the plan of ``args`` (a ``mavpin plan`` namespace) from ``starts`` guesses on Dask
    (:class:`~optimal_control.sweep.runner.Cluster`: embedded ``LocalCluster`` by default, or the
    open ``cluster``)."""
    import contextlib

    from .runner import KILLED, Cluster, Progress

    if not 1 <= starts <= MAX_STARTS:
        raise ValueError(f"--starts must be between 1 and {MAX_STARTS}, got {starts}")
    t0 = time.perf_counter()
    runs: list = []

    def on_result(index, rec, error):
        if rec is None:
            rec = {"index": index, "guess": "?", "success": False, "objective": float("nan"),
                   "objective_over_hover": float("nan"), "iterations": 0, "solve_time_s": 0.0,
                   "failures": "the start killed its workers" if error == KILLED else error,
                   "killed": error == KILLED, "positions": None}
        runs.append(rec)

    items = ((i, {"args": args, "index": i, "count": starts, "seed": seed, "compiled": compiled, "verify": verify})
             for i in range(starts))
    bar = Progress(starts, label="starts") if progress is True else (
        Progress(starts, label="starts", stream=progress) if progress else None)
    with (contextlib.nullcontext(cluster) if cluster is not None else
          Cluster(scheduler, workers, serial=serial, allowed_failures=allowed_failures)) as cluster:
        compute = cluster.describe()
        cluster.run(solve_start, items, on_result, progress=bar, ok=lambda r: bool(r and r.get("success")))
    optima = group_optima(runs)
    best = min(optima[0][1]) if optima else None  # the first start that reached the least optimum
    return MultiStartResult(sorted(runs, key=lambda r: r["index"]), best, optima, time.perf_counter() - t0, compute)
