"""Benchmark: one scene with every bundled vehicle class (issue 15: scenes "for every vehicle the
planner supports").

The scene: hover at (0, 0, 1.5) m to hover at (4, 0, 1.5) m in 5 s, a ball of radius 0.3 m at
(2, 0, 1.5) m on the straight path, a floor, margin 0.1 m. Each bundled vehicle plans it with
``mavpin plan VEHICLE --scene ball.toml --yaw 0 --intervals N --json`` (interpreted stage code,
a fresh cache) plus the options its class needs elsewhere (the fixed wing's 3 steps per interval,
the hextilt's body and joint rate bounds of its demonstration); the table gives, per vehicle,
the outcome, the closest approach of its bounding sphere to the ball along the Pinocchio replay,
the replay's final miss, the wall time of the command, and the first failure when it failed.
Writes ``benchmarks/results/bench_scene_classes.txt`` and ``.json``. Run on a quiet machine:
``python benchmarks/bench_scene_classes.py``.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
BALL = """name = "ball"
margin = 0.1
start = [0.0, 0.0, 1.5]
target = [4.0, 0.0, 1.5]
duration = 5.0
[[halfspace]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
[[sphere]]
name = "ball"
center = [2.0, 0.0, 1.5]
radius = 0.3
"""
# vehicle: (class, intervals, extra options)
VEHICLES = {
    "phantom2": ("rigid quadrotor (thesis)", 30, []),
    "quad_x": ("rigid quadrotor", 30, []),
    "iris": ("rigid quadrotor (example-robot-data)", 30, []),
    "hector": ("rigid quadrotor (example-robot-data)", 30, []),
    "hexarotor": ("rigid hexarotor", 30, []),
    "octorotor": ("rigid octorotor", 30, []),
    "tiltrotor": ("tilt-rotor", 30, []),
    "quad_arm": ("arm", 30, []),
    "quad_fixed_wing": ("fixed wing", 30, ["--steps", "3"]),
    "quad_tilt_wing": ("tilt-wing", 30, []),
    "hextilt_flying_arm_5": ("tilt-rotor hexa with arm (example-robot-data)", 40,
                             ["--max-body-rate", "1", "--max-joint-rate", "1"]),
}


def main() -> int:
    tmp = Path(tempfile.mkdtemp(prefix="bench-scene-classes-"))
    (tmp / "ball.toml").write_text(BALL, encoding="utf-8")
    env = dict(os.environ, MAVPIN_CACHE=str(tmp / "cache"), MAVPIN_OCP_BACKGROUND="0")
    rows = []
    for v, (cls, N, extra) in VEHICLES.items():
        argv = ["plan", v, "--scene", "ball.toml", "--yaw", "0", "--intervals", str(N), *extra, "--json"]
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "mavpin.cli", *argv], cwd=tmp, env=env, capture_output=True,
                           text=True, timeout=1200)
        wall = time.perf_counter() - t0
        try:
            d = json.loads(p.stdout)
        except json.JSONDecodeError:
            d = {}
        rep = ((d.get("scene") or {}).get("replay") or {})
        ball = next((o for o in rep.get("obstacles", []) if "ball" in o["obstacle"]), {})
        replay = d.get("replay") or {}
        rows.append({"vehicle": v, "class": cls, "intervals": N, "options": " ".join(extra), "exit": p.returncode,
                     "success": bool(d.get("success")), "ball_closest_m": ball.get("closest_approach_m"),
                     "radius_m": (d.get("scene") or {}).get("vehicle_radius_m"),
                     "replay_position_error_m": replay.get("position_error_m"), "wall_s": wall,
                     "first_failure": (d.get("failures") or [None])[0] if d else p.stderr.strip()[-300:]})
        r = rows[-1]
        print(f"{v}: {'verified' if r['success'] else 'NOT verified'} in {wall:.1f} s", flush=True)
    head = (f"bench_scene_classes: the ball scene with every bundled vehicle; "
            f"{platform.processor() or platform.machine()}, {len(os.sched_getaffinity(0))} cores, Python "
            f"{platform.python_version()}; interpreted stage code")
    lines = [head, "", f"{'vehicle':22} {'class':46} {'N':>3} {'verified':>8} {'radius':>7} {'ball':>7} "
                       f"{'|dp| [m]':>9} {'wall [s]':>8}  options / first failure"]
    for r in rows:
        f = lambda x, fmt: "-" if x is None else format(x, fmt)  # noqa: E731
        lines.append(f"{r['vehicle']:22} {r['class']:46} {r['intervals']:3d} {str(r['success']):>8} "
                     f"{f(r['radius_m'], '7.3f')} {f(r['ball_closest_m'], '7.3f')} "
                     f"{f(r['replay_position_error_m'], '9.1e')} {r['wall_s']:8.1f}  {r['options']}"
                     + ("" if r["success"] else f"  FAILED: {r['first_failure']}"))
    lines.append("")
    lines.append("ball: closest approach of the bounding sphere to the ball along the replay [m] (margin 0.1 m)")
    text = "\n".join(lines)
    print("\n" + text)
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "bench_scene_classes.txt").write_text(text + "\n", encoding="utf-8")
    (RESULTS / "bench_scene_classes.json").write_text(json.dumps({"rows": rows}, indent=2) + "\n", encoding="utf-8")
    print(f"\nwrote {RESULTS / 'bench_scene_classes.txt'} and .json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
