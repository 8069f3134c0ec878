"""``mavpin plan`` and ``mavpin reproduce`` (wired into :mod:`mavpin.cli` by the lead).

Each command has ``add_*_arguments(parser)`` (argparse) and ``run_*(args) -> int`` (exit code:
0 solved, 1 not solved / infeasible, 2 refused input).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

PLAN_HELP = """Plan a minimum-cost point-to-point flight (hover to hover).

Frames and units: positions in the world frame {s} (z up) [m]; yaw [deg] about z_s with the
standard rotation Rot(z, yaw) (positive turns x towards y); start at the origin with identity
attitude; zero body twist and hover rotor speeds at both ends; duration [s]; rotor speeds
[rad/s]. The default objective is the thesis's minimum torque  ∫ Σ k_d² θ̇⁴ dt  [N²·m²·s].

The first plan for a vehicle and objective compiles its stage code to C (about 35 s, cached in
~/.cache/mavpin/ocp or $MAVPIN_CACHE). MAVPIN_OCP_CFLAGS="-O2 -march=native" makes the code
about 1.2x faster per solve and takes about 65 s to compile once. The fastest configuration is
--solver fatrop (IPOPT, the default, is the more robust)."""


def add_plan_arguments(parser: argparse.ArgumentParser) -> None:
    from .problem import OBJECTIVES
    from .solve import SOLVERS, TRANSCRIPTIONS
    from .transcriptions.shooting import INTEGRATORS

    parser.description = PLAN_HELP
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", nargs="?", default="phantom2",
                        help="vehicle name or file (default: phantom2, thesis Table 4.1)")
    parser.add_argument("--to", nargs=3, type=float, default=[7.0, 6.0, 5.0], metavar=("X", "Y", "Z"),
                        help="target position in {s} [m] (default: 7 6 5)")
    parser.add_argument("--yaw", type=float, default=90.0, metavar="DEG",
                        help="target yaw about z_s [deg], standard Rot(z, yaw) (default: 90)")
    parser.add_argument("--duration", type=float, default=5.0, metavar="S", help="horizon [s] (default: 5)")
    parser.add_argument("--intervals", type=int, default=50, metavar="N", help="number of intervals (default: 50)")
    parser.add_argument("--objective", choices=OBJECTIVES, default="min_torque",
                        help="min_torque [N²m²s], min_energy [J] (needs motors), min_thrust2 [N²s]")
    parser.add_argument("--transcription", choices=TRANSCRIPTIONS, default="shooting",
                        help="shooting: Lie-group multiple shooting (default); splines: thesis cubic splines")
    parser.add_argument("--solver", choices=SOLVERS, default="ipopt", help="NLP solver (default: ipopt)")
    parser.add_argument("--integrator", choices=INTEGRATORS, default=INTEGRATORS[0],
                        help="Runge-Kutta-Munthe-Kaas scheme of the shooting transcriptions: "
                             "so3xr3-cayley-rk5 (SO(3)xR3 with the Cayley map, order 5, one step per "
                             "interval; default, fastest), so3xr3-cayley-rk4 or se3-exp-rk4 (SE(3) with "
                             "the exponential, the thesis's group; two RK4 steps per interval)")
    parser.add_argument("--speed-max", type=float, default=None, metavar="RAD_S",
                        help="override every rotor's maximum speed [rad/s]")
    parser.add_argument("--plot", metavar="FILE", help="write the 3-D path and rotor speeds (PNG or SVG by suffix)")
    parser.add_argument("--csv", metavar="FILE", help="write node trajectories as CSV")
    parser.add_argument("--json", metavar="FILE", help="write the result (statistics and trajectories) as JSON")
    parser.add_argument("--no-replay", action="store_true", help="skip the Pinocchio replay check")


def run_plan(args) -> int:
    from .plant import load_plant
    from .problem import OCProblem, ProblemError
    from .replay import replay
    from .solve import Planner

    try:
        target = np.asarray(args.to, dtype=float)
        for name, val in (("--to", target), ("--yaw", args.yaw), ("--duration", args.duration)):
            if not np.all(np.isfinite(val)):
                raise ProblemError(f"{name} must be finite, got {np.asarray(val).tolist()}")
        if args.intervals < 2:
            raise ProblemError(f"--intervals must be at least 2, got {args.intervals}")
        plant = load_plant(args.vehicle, speed_max=args.speed_max)
        problem = OCProblem.point_to_point(plant, target, args.yaw, duration=args.duration,
                                           objective=args.objective)
    except ValueError as exc:
        print(f"mavpin plan: error: {exc}", file=sys.stderr)
        return 2
    print(f"building {args.transcription}/{args.solver} NLP for {plant.name} (N={args.intervals}) ...",
          file=sys.stderr, flush=True)
    planner = Planner(plant, args.intervals, args.transcription, args.solver, problem.objective,
                      integrator=args.integrator)
    result = planner.solve(problem)
    if not args.no_replay and result.iterations > 0:
        replay(result)
    print(result.summary())
    if args.json:
        result.to_json(args.json)
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        from pathlib import Path

        from . import plots

        fig = plots.paths_figure([result], f"{plant.name}: plan to {tuple(target)} m, yaw {args.yaw:g}°")
        path = Path(args.plot)
        fig.savefig(path, dpi=120)
        plots.save(plots.speeds_figure([result], "rotor speeds"), path.with_name(path.stem + "_speeds"))
        import matplotlib.pyplot as plt

        plt.close(fig)
    return 0 if result.success else 1


REPRODUCE_HELP = """Reproduce the thesis's optimal-control experiments (§4.3): the 12 cases of Table 4.2
(Phantom 2 of Table 4.1, 5 s, 50 intervals, hover to hover from the origin; final yaw +90°,
+45°, 0° with the standard Rot(z, ·); final positions in {s} [m]) with every transcription and
solver, each plan replayed through Pinocchio, and the initial-guess study of §4.3.2. Writes
table.md, table.json and figures (PNG and SVG) into --out."""


def add_reproduce_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = REPRODUCE_HELP
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("what", nargs="?", choices=["thesis"], default="thesis", help="what to reproduce")
    parser.add_argument("--out", default="thesis_reproduction", metavar="DIR", help="output directory")
    parser.add_argument("--guesses", type=int, default=10, help="initial guesses in the study (default 10)")
    parser.add_argument("--no-figures", action="store_true", help="tables only")


def run_reproduce(args) -> int:
    from .thesis import reproduce

    if args.guesses < 1:
        print(f"mavpin reproduce: error: --guesses must be ≥ 1, got {args.guesses}", file=sys.stderr)
        return 2

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    payload = reproduce(args.out, guesses=args.guesses, progress=progress, figures=not args.no_figures)
    ok = all(r["success"] for r in payload["rows"] if r["config"].startswith("shooting/ipopt"))
    print(f"wrote {args.out}/table.md, table.json" + ("" if args.no_figures else " and figures"))
    return 0 if ok else 1


def main(argv=None) -> int:
    """Stand-alone entry point: ``python -m optimal_control.cli_commands plan|reproduce ...``."""
    parser = argparse.ArgumentParser(prog="mavpin")
    sub = parser.add_subparsers(dest="command", required=True)
    add_plan_arguments(sub.add_parser("plan", help="plan an optimal flight"))
    add_reproduce_arguments(sub.add_parser("reproduce", help="reproduce the thesis experiments"))
    args = parser.parse_args(argv)
    return run_plan(args) if args.command == "plan" else run_reproduce(args)


if __name__ == "__main__":
    sys.exit(main())
