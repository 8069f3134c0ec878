"""The 12 thesis cases on one checkout, for an A/B comparison of two commits in the same run.

    python benchmarks/bench_thesis_ab.py --json OUT.json [--repeat 3] [--solvers ipopt fatrop]

Runs with whatever ``optimal_control`` is importable from the current directory (run it from the
root of each checkout, alternating A and B; ``benchmarks/compare_thesis_ab.py`` prints the
table). Per case and solver: the median solve time (guess included) over ``--repeat`` solves,
iterations and J/J_hover. The plant is ``load_plant("phantom2")`` in both (the Table 4.1 vehicle;
motor limits off where the planner has them, as for the thesis reproduction).
"""
from __future__ import annotations

import argparse
import inspect
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path.cwd()))

from optimal_control.plant import load_plant  # noqa: E402
from optimal_control.solve import Planner  # noqa: E402
from optimal_control.thesis import cases  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--solvers", nargs="+", default=["ipopt", "fatrop"])
    args = ap.parse_args(argv)
    plant = load_plant("phantom2")
    kw = {"motor_limits": False} if "motor_limits" in inspect.signature(Planner).parameters else {}
    verify = {"verify": False} if "verify" in inspect.signature(Planner.solve).parameters else {}
    out = {}
    for solver in args.solvers:
        t0 = time.perf_counter()
        planner = Planner(plant, 50, "shooting", solver, **kw)
        build = time.perf_counter() - t0
        rows = []
        for case in cases():
            problem = case.problem(plant)
            times, res = [], None
            for _ in range(args.repeat):
                res = planner.solve(problem, **verify)
                times.append(res.plan_time)
            rows.append({"case": case.label, "median_s": statistics.median(times), "iterations": res.iterations,
                         "objective_over_hover": res.objective_ratio, "solver_success": res.solver_success})
        out[solver] = {"build_s": build, "rows": rows}
        print(f"{solver}: median over cases {1e3 * statistics.median(r['median_s'] for r in rows):.1f} ms "
              f"(build {build:.1f} s)", file=sys.stderr, flush=True)
    Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
