"""Benchmark: cost of one forward-dynamics evaluation (joint torques → V̇_b, θ̈).

Variants, per vehicle (``phantom2`` with rotor bodies, ``tiltrotor``):

* ``pin.aba`` called from Python with the rotor wrenches already built (the reference);
* ``pinocchio_dynamics.forward_dynamics`` (rotor wrenches built in Python, then ``pin.aba``);
* the numpy closed form (:meth:`TreeDynamics.forward`), one call;
* the CasADi ``Function`` (SX virtual machine), one call from Python;
* the same ``map``-ped over ``--batch`` states, cost per state;
* compiled: CasADi C code generation + ``gcc -O2`` (``casadi.external``), one call and ``map``-ped;
* ``Function.buffer()`` calls (numpy arrays bound once, then one trigger per evaluation): the
  per-call cost without CasADi's Python argument conversion, for the VM and the compiled code.

Every figure is the median over ``--repeats`` runs of the per-evaluation time. Results are
checked against ``pin.aba`` before timing. Prints a table and writes JSON (``--json PATH``).
Run: ``python benchmarks/bench_dynamics.py [--quick]``. Intended for a quiet machine; the numbers
are for comparison on one machine, never asserted in tests.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

import mavpin
from mavpin.dynamics import casadi_functions as cf
from mavpin.dynamics import pinocchio_dynamics as pd
from mavpin.dynamics.recursive import TreeDynamics
from mavpin.spatial import motion_from_pin
from mavpin.state import quaternion_to_rotation
from mavpin.wrenches import rotor_external_forces, rotor_speeds
from optimal_control.compiled import cpu_model


def machine() -> dict:
    cpu = cpu_model()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"host": platform.node(), "cpu": cpu, "cores_available": cores,
            "python": platform.python_version(), "numpy": np.__version__,
            "pinocchio": pin.__version__, "casadi": ca.__version__, "platform": platform.platform()}


def per_eval(fn, evals_per_call: int, repeats: int, min_time: float) -> float:
    """Median over ``repeats`` runs of the time per evaluation [s]; each run loops ≥ ``min_time``."""
    fn()
    loops, t = 1, 0.0
    while True:  # calibrate the loop count
        t0 = time.perf_counter()
        for _ in range(loops):
            fn()
        t = time.perf_counter() - t0
        if t >= min_time:
            break
        loops *= 2
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(loops):
            fn()
        runs.append((time.perf_counter() - t0) / (loops * evals_per_call))
    return statistics.median(runs)


def compile_function(f: ca.Function, workdir: Path) -> ca.Function:
    """C code of ``f`` compiled by gcc -O2 into a shared library, loaded with ``casadi.external``."""
    c_file = f"{f.name()}.c"
    cg = ca.CodeGenerator(c_file, {"with_header": False})
    cg.add(f)
    cwd = os.getcwd()
    try:
        os.chdir(workdir)
        cg.generate()
    finally:
        os.chdir(cwd)
    so = workdir / f"{f.name()}.so"
    subprocess.run(["gcc", "-O2", "-fPIC", "-shared", str(workdir / c_file), "-o", str(so)],
                   check=True, capture_output=True)
    return ca.external(f.name(), str(so))


def buffered(f: ca.Function, args: list[np.ndarray]):
    """``f.buffer()`` bound to column-major copies of ``args``: returns (trigger, result arrays)."""
    buf, trigger = f.buffer()
    keep = [np.asarray(a, dtype=float).ravel(order="F").copy() for a in args]
    outs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
    for i, a in enumerate(keep):
        buf.set_arg(i, memoryview(a))
    for i, r in enumerate(outs):
        buf.set_res(i, memoryview(r))
    trigger._keep = (buf, keep)  # the buffers must outlive the trigger
    return trigger, outs


def bench_vehicle(name: str, batch: int, repeats: int, min_time: float, workdir: Path) -> dict:
    vehicle = mavpin.load_vehicle(name, rotors="bodies")
    tree = TreeDynamics.from_vehicle(vehicle)
    hooks = None
    if vehicle.drag and (vehicle.wings or vehicle.body_drag):
        from mavpin.aero import aero_hooks

        hooks = aero_hooks(vehicle)
    model, data = vehicle.model, vehicle.data()
    rng = np.random.default_rng(0)
    R = quaternion_to_rotation(rng.normal(size=4), scalar_first=True)
    V, th = rng.normal(size=6), rng.uniform(-1, 1, tree.n)
    thd = rng.normal(size=tree.n)
    for r in vehicle.body_rotors:
        thd[r.joint_id - 2] = r.direction * 0.6 * r.speed_max
    om = np.array([0.6 * r.speed_max for r in vehicle.input_rotors])
    tau = rng.normal(size=tree.n) * 0.01
    q, v = tree.state_to_pin(np.zeros(3), R, V, th, thd)
    tau_pin = np.concatenate([np.zeros(6), tau])
    fext = rotor_external_forces(vehicle, rotor_speeds(vehicle, v, om))
    if hooks:  # include the aerodynamic forces on the Pinocchio side too
        from mavpin.aero import aero_wrenches
        from mavpin.wrenches import add_forces

        fext = add_forces(fext, aero_wrenches(vehicle, q, v))
    a_ref = pin.aba(model, data, q, v, tau_pin, fext).copy()
    ref = np.concatenate([motion_from_pin(a_ref[0:6]), a_ref[6:]])  # (V̇_b thesis order, θ̈)

    f = cf.forward_dynamics_function(tree, hooks=hooks)
    args = [R, V, th, thd, tau] + ([om] if tree.n_inputs else [])
    args_dm = [ca.DM(a) for a in args]
    fm = f.map(batch)
    args_batch = [ca.DM(np.hstack([a] * batch)) if a.ndim == 2 else ca.DM(np.tile(a[:, None], (1, batch)))
                  for a in args]
    t0 = time.perf_counter()
    fc = compile_function(f, workdir)
    fmc = compile_function(fm, workdir)
    t_compile = time.perf_counter() - t0

    def check(outs, label):  # single calls give (k, 1), mapped calls (k, batch): last column
        got = np.concatenate([o[:, -1] if o.ndim == 2 else o for o in map(np.asarray, outs)])
        err = np.abs(got - ref).max() / max(1.0, np.abs(ref).max())
        if err > 1e-10:
            raise AssertionError(f"{name} {label}: relative error {err:.2e} vs pin.aba")

    check(list(tree.forward(R, V, th, thd, tau, om if tree.n_inputs else None, hooks)), "numpy")
    for fn, a, label in ((f, args_dm, "casadi"), (fc, args_dm, "compiled"),
                         (fm, args_batch, "casadi map"), (fmc, args_batch, "compiled map")):
        check([np.array(o) for o in fn.call(a)], label)
    trig, outs_vm = buffered(f, args)
    trig_c, outs_c = buffered(fc, args)
    for t_, o_, label in ((trig, outs_vm, "casadi buffer"), (trig_c, outs_c, "compiled buffer")):
        t_()
        check(o_, label)

    om_or_none = om if tree.n_inputs else None
    rows = {
        "pin.aba (fext prebuilt)": per_eval(lambda: pin.aba(model, data, q, v, tau_pin, fext), 1, repeats, min_time),
        "pinocchio_dynamics.forward_dynamics": per_eval(
            lambda: pd.forward_dynamics(vehicle, q, v, tau_pin, om_or_none), 1, repeats, min_time),
        "numpy closed form": per_eval(lambda: tree.forward(R, V, th, thd, tau, om_or_none, hooks),
                                      1, repeats, min_time),
        "casadi Function, per call": per_eval(lambda: f.call(args_dm), 1, repeats, min_time),
        f"casadi map({batch}), per state": per_eval(lambda: fm.call(args_batch), batch, repeats, min_time),
        "casadi Function, buffer call": per_eval(trig, 1, repeats, min_time),
        "compiled (gcc -O2), per call": per_eval(lambda: fc.call(args_dm), 1, repeats, min_time),
        "compiled, buffer call": per_eval(trig_c, 1, repeats, min_time),
        f"compiled map({batch}), per state": per_eval(lambda: fmc.call(args_batch), batch, repeats, min_time),
    }
    return {"vehicle": name, "n_joints": tree.n, "n_rotors": vehicle.n_rotors,
            "sx_instructions": f.n_instructions(), "compile_seconds": t_compile,
            "seconds_per_evaluation": rows}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicles", nargs="+", default=["phantom2", "tiltrotor"])
    p.add_argument("--batch", type=int, default=1000, help="states per mapped call (default 1000)")
    p.add_argument("--repeats", type=int, default=7, help="timed runs per figure (median; default 7)")
    p.add_argument("--min-time", type=float, default=0.2, help="seconds per timed run (default 0.2)")
    p.add_argument("--quick", action="store_true", help="3 repeats of 0.05 s, batch 200")
    p.add_argument("--json", type=Path, default=Path("bench_dynamics.json"), help="output JSON file")
    args = p.parse_args(argv)
    if args.quick:
        args.repeats, args.min_time, args.batch = 3, 0.05, 200
    if shutil.which("gcc") is None:
        raise SystemExit("bench_dynamics: gcc not found (needed for the compiled variants)")
    results = {"machine": machine(), "batch": args.batch, "repeats": args.repeats,
               "statistic": "median seconds per forward-dynamics evaluation", "vehicles": []}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.vehicles:
            results["vehicles"].append(bench_vehicle(name, args.batch, args.repeats, args.min_time, Path(tmp)))
    m = results["machine"]
    print(f"forward dynamics, median time per evaluation [µs] — {m['cpu']}, {m['cores_available']} "
          f"cores available, host {m['host']}")
    labels = list(results["vehicles"][0]["seconds_per_evaluation"])
    head = f"{'variant':<40}" + "".join(f"{r['vehicle']:>14}" for r in results["vehicles"])
    print(head + "\n" + "-" * len(head))
    for lab in labels:
        print(f"{lab:<40}" + "".join(f"{1e6 * r['seconds_per_evaluation'][lab]:>14.2f}"
                                     for r in results["vehicles"]))
    for r in results["vehicles"]:
        t = r["seconds_per_evaluation"]
        best = min(v for k, v in t.items() if k.startswith(("compiled", "casadi map", "casadi Function")))
        r["acceptance_best_casadi_vs_pin_aba"] = best / t["pin.aba (fext prebuilt)"]
        print(f"{r['vehicle']}: {r['n_joints']} joints, {r['sx_instructions']} SX instructions; best "
              f"CasADi variant / pin.aba = {r['acceptance_best_casadi_vs_pin_aba']:.2f} "
              f"({'meets' if r['acceptance_best_casadi_vs_pin_aba'] <= 1.0 else 'MISSES'} the "
              f"'no slower than pin.aba' goal); codegen+gcc {r['compile_seconds']:.1f} s")
    args.json.write_text(json.dumps(results, indent=2))
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
