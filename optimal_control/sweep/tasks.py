"""What a worker does for one variant: write its files, load it, run its tasks, return one row.

Runs in a Dask worker process (or in the calling process for ``serial=True``). The row is a flat
dict of the columns of :func:`optimal_control.sweep.store.schema`; the plans' trajectories go
back beside it (``"_trajectories"``, :meth:`mavpin.trajectory.Trajectory.to_dict`), for the
client to write. Nothing a task raises escapes: it becomes the task's ``status = "error"`` and
its message (a variant the loader refuses is a row with the loader's error and the later tasks
``skipped``).

Each worker process keeps the last :data:`PLANNER_CACHE` planners (plant + built NLP + solver),
keyed by the vehicle's text and the planner options: plans of one variant with the same planner
options (a list of targets) and the starts of a multi-start plan build the NLP and load (or
compile) its stage code once per worker.
"""
from __future__ import annotations

import atexit
import hashlib
import json
import os
import shutil
import tempfile
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np

PLANNER_CACHE = 4
"""Planners kept per worker process."""
STATUSES = ("ok", "not_achieved", "error", "skipped", "killed")
_WORKDIR: Path | None = None
_PLANNERS: "OrderedDict[tuple, tuple]" = OrderedDict()


def _workdir() -> Path:
    global _WORKDIR
    if _WORKDIR is None or not _WORKDIR.is_dir():
        _WORKDIR = Path(tempfile.mkdtemp(prefix="mavpin-sweep-"))
        atexit.register(shutil.rmtree, _WORKDIR, True)
    return _WORKDIR


def worker_name() -> str:
    """The Dask worker's address, or ``"local"`` outside a worker."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return "local"


def one_line(exc: BaseException, limit: int = 600) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, ValueError):
        text = f"{type(exc).__name__}: {text}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def planner_for(args, vehicle_key: str, compiled):
    """``(plant, planner)`` for the plan arguments ``args`` (a ``mavpin plan`` namespace), from the
    worker's cache or built now (one thread for the stage derivatives: one worker per core)."""
    from ..plant import load_plant
    from ..solve import Planner

    key = (vehicle_key, args.speed_max, tuple(args.wind or ()), tuple(args.fail_rotor), args.actuation,
           args.intervals, args.transcription, args.solver, json.dumps(args.objective, sort_keys=True),
           args.integrator, args.steps, getattr(args, "max_iter", 500), compiled)
    if key in _PLANNERS:
        _PLANNERS.move_to_end(key)
        return _PLANNERS[key]
    plant = load_plant(args.vehicle, speed_max=args.speed_max, wind=args.wind, failed_rotors=args.fail_rotor,
                       actuation=args.actuation)
    from ..problem import make_objective  # noqa: F401  (objective names are checked by the planner)

    planner = Planner(plant, args.intervals, args.transcription, args.solver, args.objective,
                      integrator=args.integrator, steps=args.steps, compiled=compiled, threads=1,
                      max_iter=getattr(args, "max_iter", 500))
    _PLANNERS[key] = (plant, planner)
    while len(_PLANNERS) > PLANNER_CACHE:
        _PLANNERS.popitem(last=False)
    return plant, planner


def plan_record(result, planner) -> dict:
    """The figures of one plan result (the columns ``PLAN.*``)."""
    return {"success": bool(result.success), "objective": float(result.objective),
            "objective_over_hover": float(result.objective_ratio), "iterations": int(result.iterations),
            "solve_time_s": float(result.plan_time), "build_time_s": float(planner.build_time),
            "replay_position_error_m": float(result.replay.position_error) if result.replay else float("nan"),
            "failures": "; ".join(result.failures),
            "stage_code": str(getattr(planner.transcription, "compile_status", "interpreted"))}


def _load(path: Path) -> tuple[dict, object]:
    import mavpin
    import pinocchio as pin

    v = mavpin.load_vehicle(path)
    joints = [j for j in v.joints if j.role != "rotor"]
    return {"mass_kg": float(pin.computeTotalMass(v.model)), "rotors": len(v.rotors),
            "joints": len(joints)}, v


def _hover(v) -> tuple[dict, str, str | None]:
    from mavpin.steady_flight import rotor_power
    from mavpin.wrenches import allocation_matrix, gravity_wrench_body, hover, rotor_speed_bounds

    h = hover(v)
    _, hi = rotor_speed_bounds(v)
    A = allocation_matrix(v)
    weight = float(np.linalg.norm(gravity_wrench_body(v)[3:]))
    lift = float(np.sum(np.clip(A[5], 0.0, None) * hi ** 2))  # thrust along z_b, every rotor at its maximum
    fig = {"feasible": bool(h.feasible), "thrust_to_weight": lift / weight if weight > 0 else float("nan"),
           "power_W": float(rotor_power(v, h.speeds)) if h.feasible else float("nan"),
           "speed_margin": float(1.0 - np.max(h.speeds / hi)) if h.feasible and len(hi) else float("nan")}
    return fig, ("ok" if h.feasible else "not_achieved"), (None if h.feasible else h.message)


def _allocation(v) -> tuple[dict, str, None]:
    """Rank and condition number of ``A``; the smallest singular value of ``A diag(θ̇_max²)``, the
    wrench [N, N·m] per unit of the squared speeds scaled to their maxima (0 for rank < 6)."""
    from mavpin.wrenches import allocation_matrix, allocation_rank, rotor_speed_bounds

    A = allocation_matrix(v)
    rank, cond = allocation_rank(A)
    _, hi = rotor_speed_bounds(v)
    sv = np.linalg.svd(A * hi ** 2, compute_uv=False) if A.size else np.zeros(1)
    return {"rank": int(rank), "sigma_min": float(sv[min(A.shape) - 1]) if A.size else 0.0,
            "condition": float(cond)}, "ok", None


def _trim(v, speed: float) -> tuple[dict, str, str | None]:
    from mavpin.steady_flight import trim

    r = trim(v, speed)
    ok = bool(r.success and r.feasible)
    return {"success": ok, "power_W": float(r.power) if r.success else float("nan"),
            "pitch_rad": float(r.pitch) if r.success else float("nan")}, ("ok" if ok else "not_achieved"), \
        (None if ok else r.message)


def _plan(path: Path, task, vehicle_key: str) -> tuple[dict, str, str | None, dict]:
    from ..cli.plan import _problem_from_args
    from .spec import plan_parser

    args = plan_parser().parse_args([str(path), *task.argv])
    plant, planner = planner_for(args, vehicle_key, task.compiled)
    _, problem = _problem_from_args(args, plant=plant)
    planner.transcription.check(problem)
    result = planner.solve(problem)
    rec = plan_record(result, planner)
    return rec, ("ok" if result.success else "not_achieved"), (None if result.success else rec["failures"]), \
        result.trajectory.to_dict()


def _fly(path: Path, task) -> tuple[dict, str, str | None, dict]:
    """A closed-loop flight (``mavpin fly`` with the task's options) of the variant's vehicle:
    tracking errors [m], saturation, the run's success (every limit kept, no divergence)."""
    import mavpin
    from mavpin.cli.fly import fly

    from .spec import fly_parser

    args = fly_parser().parse_args([str(path), *task.argv])
    args.quiet, args.json = True, False
    vehicle = mavpin.load_vehicle(path, rotors=args.rotors)
    res, s = fly(args, vehicle, notes=[])  # the wind's assumed body drag is in the docs, not on each row
    fig = {"success": bool(res.success), "final_position_error_m": s["final_position_error_m"],
           "rms_position_error_m": s["rms_position_error_m"], "max_position_error_m": s["max_position_error_m"],
           "saturation_fraction": s["saturation_fraction"], "controller": str(s["controller"]),
           "electrical_energy_J": float("nan") if s.get("electrical_energy") is None else float(s["electrical_energy"])}
    why = None if res.success else (s.get("message") or "the closed-loop run did not succeed")
    out = (fig, ("ok" if res.success else "not_achieved"), why)
    return out + (res.trajectory.to_dict(),) if res.trajectory is not None else out


def run_variant(payload: dict) -> dict:
    """One row: ``payload`` has ``variant``, ``index``, ``files`` ({name: text}), ``load`` (the
    file to load), ``tasks`` (:class:`~optimal_control.sweep.spec.Tasks`) and ``custom``
    (``[(name, callable(vehicle, path))]``, the Python API's own tasks)."""
    t_start, cpu_start = time.perf_counter(), time.thread_time()
    row: dict = {"variant": payload["variant"], "index": payload["index"], "worker": worker_name(),
                 "pid": os.getpid()}
    trajectories: dict = {}
    folder = _workdir() / payload["variant"]
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in payload["files"].items():
        (folder / name).write_text(text, encoding="utf-8")
    path = folder / payload["load"]
    key = hashlib.sha256(json.dumps(payload["files"], sort_keys=True).encode()).hexdigest()
    tasks = payload["tasks"]
    vehicle = None
    failed_load = None

    def record(name, fn):
        nonlocal vehicle
        t0 = time.perf_counter()
        if failed_load is not None:
            row[f"{name}.status"], row[f"{name}.error"] = "skipped", f"not run: the variant does not load ({failed_load})"
            row[f"{name}.time_s"] = 0.0
            return
        try:
            out = fn()
        except Exception as exc:  # noqa: BLE001 - any failure of a task is the task's row entry
            row[f"{name}.status"], row[f"{name}.error"] = "error", one_line(exc)
        else:
            figures, status, error = out[:3]
            if len(out) > 3:
                trajectories[name] = out[3]
            for k, val in figures.items():
                row[f"{name}.{k}"] = val
            row[f"{name}.status"], row[f"{name}.error"] = status, error
        row[f"{name}.time_s"] = time.perf_counter() - t0

    def load():
        nonlocal vehicle
        fig, vehicle = _load(path)
        return fig, "ok", None

    record("load", load)
    if row["load.status"] != "ok":
        failed_load = row["load.error"]
    if tasks.hover:
        record("hover", lambda: _hover(vehicle))
    if tasks.allocation:
        record("allocation", lambda: _allocation(vehicle))
    from .spec import trim_name

    for speed in tasks.trim:
        record(trim_name(speed), lambda s=speed: _trim(vehicle, s))
    for task in tasks.plans:
        record(task.name, lambda t=task: _plan(path, t, key))
    for task in getattr(tasks, "flights", ()):
        record(task.name, lambda t=task: _fly(path, t))
    for name, fn in payload.get("custom", ()):
        def custom(fn=fn):
            out = fn(vehicle, path)
            if isinstance(out, dict):
                return {"value": float(out.get("value", float("nan"))), "figures": json.dumps(out, default=float)}, "ok", None
            return {"value": float(out), "figures": None}, "ok", None
        record(name, custom)
    names = tasks.names() + [n for n, _ in payload.get("custom", ())]
    statuses = [row.get(f"{n}.status") for n in names]
    errors = [row.get(f"{n}.error") for n in names if row.get(f"{n}.status") in ("error", "not_achieved")]
    row["status"] = "error" if "error" in statuses else "not_achieved" if "not_achieved" in statuses else "ok"
    row["error"] = next((e for n, e in ((n, row.get(f"{n}.error")) for n in names)
                         if row.get(f"{n}.status") == "error"), None) or (errors[0] if errors else None)
    row["time_s"] = time.perf_counter() - t_start
    row["cpu_s"] = time.thread_time() - cpu_start  # CPU time of this thread: below time_s when the CPU was shared
    shutil.rmtree(folder, ignore_errors=True)
    row["_trajectories"] = trajectories
    return row
