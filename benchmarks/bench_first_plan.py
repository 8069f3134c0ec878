"""Benchmark: a fresh install's first ``mavpin plan phantom2`` (issue 13, part 5).

Each row runs the command exactly as a new user types it, as a subprocess (wall time including
Python start-up and imports), with the user's default settings except the compile cache, which is
a new empty folder per repeat (``MAVPIN_CACHE``; no other environment variable is set, and
``MAVPIN_OCP_*`` variables of the calling shell are removed):

1. ``cold``: empty cache. The default policy plans with interpreted functions and starts one
   low-priority background compile of the stage code; the row's time ends when the command has
   printed its verified result (the compile goes on).
2. ``unwritable``: ``MAVPIN_CACHE`` under a regular file (cannot be created): the command must
   still succeed and say why it is slower.
3. ``warm``: the same command once the background compile of row 1 has finished (waited for,
   its wall time reported as ``background compile``): the compiled code is loaded.

Success means exit 0 and ``"success": true`` in the ``--json`` output (solver, constraints, limits
and the Pinocchio replay agree). Medians of ``--repeat`` runs. Writes
``benchmarks/results/bench_first_plan.txt`` and ``.json``.

Run: ``python benchmarks/bench_first_plan.py [--repeat 3]``. Numbers are never asserted in tests.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
COMMAND = ["plan", "phantom2", "--json"]


def machine() -> dict:
    from optimal_control.compiled import cpu_model

    return {"cpu": cpu_model(), "cores_available": len(os.sched_getaffinity(0)),
            "load_average_1_5_15": [round(x, 2) for x in os.getloadavg()], "python": platform.python_version()}


def _env(cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAVPIN_")}
    env["MAVPIN_CACHE"] = str(cache)
    env["MPLBACKEND"] = "Agg"
    return env


def run_plan(cache: Path, cwd: Path) -> dict:
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "mavpin.cli", *COMMAND], cwd=cwd, env=_env(cache),
                       capture_output=True, text=True, timeout=1800)
    wall = time.perf_counter() - t0
    try:
        out = json.loads(p.stdout)
    except json.JSONDecodeError:
        out = {}
    notes = [line for line in p.stderr.splitlines() if line.startswith("mavpin:")]
    return {"wall_s": wall, "exit": p.returncode, "success": bool(out.get("success")),
            "solve_s": out.get("solve_time_s"), "compile_status": out.get("stage_code"), "notes": notes}


def wait_for_background(cache: Path, timeout: float = 1800.0) -> float:
    """Seconds until no ``*.lock`` (a running background compile) is left in ``cache``."""
    t0 = time.perf_counter()
    while list(cache.glob("*.lock")):
        if time.perf_counter() - t0 > timeout:
            raise RuntimeError(f"background compile in {cache} still running after {timeout:g} s")
        time.sleep(0.5)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per row (median reported)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="folder of the .txt and .json results")
    args = ap.parse_args(argv)
    rows: dict[str, list[dict]] = {"cold": [], "unwritable": [], "warm": []}
    compile_waits = []
    with tempfile.TemporaryDirectory(prefix="mavpin-first-plan-") as tmp:
        tmp = Path(tmp)
        blocker = tmp / "a-file"
        blocker.write_text("not a folder")
        for i in range(args.repeat):
            cache = tmp / f"cache{i}"
            print(f"[{i + 1}/{args.repeat}] cold ...", file=sys.stderr, flush=True)
            rows["cold"].append(run_plan(cache, tmp))
            print(f"[{i + 1}/{args.repeat}] unwritable cache ...", file=sys.stderr, flush=True)
            rows["unwritable"].append(run_plan(blocker / "cache", tmp))
            print(f"[{i + 1}/{args.repeat}] waiting for the background compile ...", file=sys.stderr, flush=True)
            compile_waits.append(rows["cold"][-1]["wall_s"] + wait_for_background(cache))
            print(f"[{i + 1}/{args.repeat}] warm ...", file=sys.stderr, flush=True)
            rows["warm"].append(run_plan(cache, tmp))
    m = machine()
    lines = [f"# python benchmarks/bench_first_plan.py --repeat {args.repeat}",
             f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; machine: {m['cpu']}, "
             f"{m['cores_available']} cores, load {m['load_average_1_5_15']}, Python {m['python']}",
             f"# command: mavpin {' '.join(COMMAND)} (default settings, new empty MAVPIN_CACHE per repeat)",
             "",
             f"{'row':<12} {'wall median [s]':>16} {'max [s]':>9} {'all verified':>13}  compile status (last run)"]
    for name, rs in rows.items():
        walls = [r["wall_s"] for r in rs]
        lines.append(f"{name:<12} {statistics.median(walls):16.2f} {max(walls):9.2f} "
                     f"{str(all(r['success'] and r['exit'] == 0 for r in rs)):>13}  {rs[-1]['compile_status']}")
    lines.append(f"{'background compile (from the cold start) [s]':<45} median {statistics.median(compile_waits):.1f}")
    lines.append("")
    lines.append("notes printed by the unwritable-cache run: " + " | ".join(rows["unwritable"][-1]["notes"]))
    text = "\n".join(lines)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_first_plan.txt").write_text(text + "\n")
    (args.out / "bench_first_plan.json").write_text(json.dumps(
        {"machine": m, "command": COMMAND, "repeat": args.repeat, "rows": rows,
         "background_compile_s": compile_waits}, indent=2))
    print(f"wrote {args.out / 'bench_first_plan.txt'}\nwrote {args.out / 'bench_first_plan.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
