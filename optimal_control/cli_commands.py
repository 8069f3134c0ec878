"""``mavpin plan`` and ``mavpin reproduce`` (wired into :mod:`mavpin.cli` by the lead).

Each command has ``add_*_arguments(parser)`` (argparse) and ``run_*(args) -> int`` (exit code:
0 solved, 1 not solved / infeasible, 2 refused input).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

PLAN_HELP = """Plan a minimum-cost point-to-point flight (hover to hover) of any bundled or user vehicle,
on its whole dynamics: actuated joints (tilt rotors, tilt wings, arms) with their URDF limits,
wing and body-drag wrenches, wind. Every plan is replayed through Pinocchio; it succeeds (exit
0) only if the solver converged, the constraints hold, and the replay reaches the target within
1e-3 m, 1e-3 rad and 1e-3 m/s while keeping every limit. Otherwise the exit code is 1 and the
reason is printed (and listed under "failures" in --json).

Frames and units: positions in the world frame {s} (z up) [m]; yaw and pitch [deg] of the target
attitude Rot(z, yaw) Rot(y, pitch) (positive yaw turns x towards y); start at --from with yaw
--from-yaw, level; zero body twist and hover rotor speeds at both ends; joint positions [rad, or
m for prismatic joints] in the order of `mavpin info VEHICLE`; wind [m/s] in {s}; duration [s];
rotor speeds [rad/s]. The default objective is the thesis's minimum torque
∫ (Σ k_d² θ̇⁴ + Σ τ_joint²) dt [N²·m²·s].

Joints are driven by --actuation acceleration (default: ideal servos following a commanded joint
acceleration; their torques follow from the dynamics and the replay holds them to the URDF
effort limit) or torque (the joint torques are the inputs, bounded by the effort limit).

End states: --to with --yaw (and --pitch: a tilt-rotor's joints are then solved for a static
hover at that attitude), --to-speed V (trimmed level flight, final position free), or --frame
LINK (a link point at --to). Start state: hover at --from, or --from-speed V (trimmed level
flight there; the final position is then free along x_s: a transition back to hover). The first plan of a rigid vehicle and objective compiles its stage
code to C (about 35 s, cached in ~/.cache/mavpin/ocp or $MAVPIN_CACHE); vehicles with joints or
wings are interpreted by default (their stage code takes minutes to compile; MAVPIN_OCP_COMPILE=1
compiles it once). MAVPIN_OCP_INTERPRETED=1 never compiles.
MAVPIN_OCP_CFLAGS="-O2 -march=native" makes the code about 1.2x faster per solve. The fastest
configuration is --solver fatrop (IPOPT, the default, is the more robust)."""


def add_plan_arguments(parser: argparse.ArgumentParser) -> None:
    from .plant import ACTUATIONS
    from .problem import OBJECTIVES
    from .solve import SOLVERS, TRANSCRIPTIONS
    from .transcriptions.shooting import INTEGRATORS

    parser.description = PLAN_HELP
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", nargs="?", default="phantom2",
                        help="bundled vehicle name (mavpin list) or URDF/TOML file (default: phantom2)")
    parser.add_argument("--to", nargs=3, type=float, default=[7.0, 6.0, 5.0], metavar=("X", "Y", "Z"),
                        help="target position of {b} in {s} [m] (default: 7 6 5)")
    parser.add_argument("--yaw", type=float, default=90.0, metavar="DEG",
                        help="target yaw about z_s [deg], standard Rot(z, yaw) (default: 90)")
    parser.add_argument("--pitch", type=float, default=0.0, metavar="DEG",
                        help="target pitch [deg], Rot(z, yaw) Rot(y, pitch); held at hover, needs "
                             "thrust that can tilt relative to the body (default: 0)")
    parser.add_argument("--from", dest="start", nargs=3, type=float, default=[0.0, 0.0, 0.0],
                        metavar=("X", "Y", "Z"), help="start position of {b} in {s} [m] (default: 0 0 0)")
    parser.add_argument("--from-yaw", type=float, default=0.0, metavar="DEG", help="start yaw [deg] (default: 0)")
    parser.add_argument("--joints-start", nargs="+", type=float, metavar="Q",
                        help="start joint positions [rad or m], one per joint (default: all 0)")
    parser.add_argument("--joints-target", nargs="+", type=float, metavar="Q",
                        help="target joint positions [rad or m], one per joint (default: all 0)")
    parser.add_argument("--fail-rotor", action="append", default=[], metavar="NAME",
                        help="hold this rotor at zero speed (repeatable; names from mavpin info)")
    parser.add_argument("--wind", nargs=3, type=float, metavar=("WX", "WY", "WZ"),
                        help="constant wind in {s} [m/s] (acts on wings and body drag)")
    parser.add_argument("--min-altitude", type=float, metavar="M",
                        help="lowest allowed height z_s of {b} at every node [m]")
    parser.add_argument("--to-speed", type=float, metavar="M_S",
                        help="end in trimmed level flight at this airspeed along x_s [m/s] (mavpin trim); "
                             "the final x is then free and the x of --to is only its first guess")
    parser.add_argument("--from-speed", type=float, metavar="M_S",
                        help="start in trimmed level flight at this airspeed along x_s [m/s] (mavpin trim) "
                             "at --from; the final x is then free and the x of --to is only its first guess")
    parser.add_argument("--frame", metavar="LINK",
                        help="task-space target: put the point --frame-offset of this link (e.g. an "
                             "end effector) at --to, body level and at rest (inverse kinematics first)")
    parser.add_argument("--frame-offset", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "Z"),
                        help="the point in the link's frame [m] (default: its origin)")
    parser.add_argument("--stall-limits", action="store_true",
                        help="keep every wing's angle of attack within ±alpha_stall of its model")
    parser.add_argument("--level", action="store_true",
                        help="keep the body level (zero roll and pitch) along the whole path")
    parser.add_argument("--actuation", choices=ACTUATIONS, default="acceleration",
                        help="how joints are driven (see above; default: acceleration)")
    parser.add_argument("--duration", type=float, default=5.0, metavar="S", help="horizon [s] (default: 5)")
    parser.add_argument("--intervals", type=int, default=50, metavar="N",
                        help=f"number of intervals, 2..{MAX_INTERVALS} (default: 50)")
    parser.add_argument("--objective", choices=OBJECTIVES, default="min_torque",
                        help="min_torque [N²m²s], min_energy [J] (needs motors on rotors and joints), "
                             "min_thrust2 [N²s]")
    parser.add_argument("--transcription", choices=TRANSCRIPTIONS, default="shooting",
                        help="shooting: Lie-group multiple shooting (default, any vehicle); splines: thesis "
                             "cubic splines (rigid vehicles); rotor-bodies (rigid vehicles, rotor inertia)")
    parser.add_argument("--solver", choices=SOLVERS, default="ipopt", help="NLP solver (default: ipopt)")
    parser.add_argument("--integrator", choices=INTEGRATORS, default=INTEGRATORS[0],
                        help="Runge-Kutta-Munthe-Kaas scheme of the shooting transcriptions: "
                             "so3xr3-cayley-rk5 (SO(3)xR3 with the Cayley map, order 5, one step per "
                             "interval; default, fastest), so3xr3-cayley-rk4 or se3-exp-rk4 (SE(3) with "
                             "the exponential, the thesis's group; two RK4 steps per interval)")
    parser.add_argument("--steps", type=int, metavar="K", help="integrator steps per interval (default: the integrator's)")
    parser.add_argument("--speed-max", type=float, default=None, metavar="RAD_S",
                        help="override every rotor's maximum speed [rad/s]")
    parser.add_argument("--plot", metavar="FILE", help="write the 3-D path and rotor speeds (PNG or SVG by suffix)")
    parser.add_argument("--csv", metavar="FILE", help="write node trajectories as CSV")
    parser.add_argument("--json", action="store_true",
                        help="print the result (statistics, failures, trajectories) as JSON on stdout "
                             "(the one-line summary then goes to stderr)")
    parser.add_argument("--no-replay", action="store_true",
                        help="skip the Pinocchio replay (the plan is then reported as not verified, exit 1)")


MAX_INTERVALS = 2000


def _check_output(option: str, path: str | None) -> None:
    """Refuse an output path whose folder does not exist or cannot be written (before any solve)."""
    import os
    from pathlib import Path

    from .problem import ProblemError

    if path is None:
        return
    folder = Path(path).expanduser().resolve().parent
    if not folder.is_dir():
        raise ProblemError(f"{option} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ProblemError(f"{option} {path}: folder {folder} is not writable")


def _problem_from_args(args):
    from .plant import load_plant
    from .problem import OCProblem, ProblemError

    target = np.asarray(args.to, dtype=float)
    start = np.asarray(args.start, dtype=float)
    for name, val in (("--to", target), ("--from", start), ("--yaw", args.yaw), ("--pitch", args.pitch),
                      ("--from-yaw", args.from_yaw), ("--duration", args.duration)):
        if not np.all(np.isfinite(val)):
            raise ProblemError(f"{name} must be finite, got {np.asarray(val).tolist()}")
    if not 2 <= args.intervals <= MAX_INTERVALS:
        raise ProblemError(f"--intervals must be between 2 and {MAX_INTERVALS}, got {args.intervals}")
    if not 0 < args.duration <= 3600:
        raise ProblemError(f"--duration must be in (0, 3600] s, got {args.duration:g}")
    if args.steps is not None and not 1 <= args.steps <= 50:
        raise ProblemError(f"--steps must be between 1 and 50, got {args.steps}")
    if args.speed_max is not None and not (np.isfinite(args.speed_max) and args.speed_max > 0):
        raise ProblemError(f"--speed-max must be a positive number of rad/s, got {args.speed_max:g}")
    if args.wind is not None and not np.all(np.isfinite(args.wind)):
        raise ProblemError(f"--wind must be finite [m/s], got {args.wind}")
    if args.min_altitude is not None and not np.isfinite(args.min_altitude):
        raise ProblemError(f"--min-altitude must be finite [m], got {args.min_altitude}")
    for option in ("csv", "plot"):
        _check_output(f"--{option}", getattr(args, option))
    plant = load_plant(args.vehicle, speed_max=args.speed_max, wind=args.wind,
                       failed_rotors=args.fail_rotor, actuation=args.actuation)
    for option, vals in (("--joints-start", args.joints_start), ("--joints-target", args.joints_target)):
        if vals is not None and len(vals) != plant.n_joints:
            raise ProblemError(f"{option} has {len(vals)} values; vehicle {plant.name!r} has "
                               f"{plant.n_joints} actuated joints {list(plant.joint_names)}")
    for option, val in (("--to-speed", args.to_speed), ("--from-speed", args.from_speed)):
        if val is not None and not (np.isfinite(val) and 0 < val <= 100):
            raise ProblemError(f"{option} must be in (0, 100] m/s, got {val:g}")
    problem = OCProblem.point_to_point(plant, target, args.yaw, duration=args.duration,
                                       objective=args.objective, start_position=start,
                                       start_yaw_deg=args.from_yaw,
                                       pitch_deg=0.0 if plant.n_joints and args.joints_target is None else args.pitch,
                                       start_joints=args.joints_start, target_joints=args.joints_target,
                                       min_altitude=args.min_altitude, hold_level=args.level,
                                       wing_stall_limits=args.stall_limits)
    from . import targets

    final, free = None, ()
    initial = problem.initial
    if args.from_speed is not None:
        initial, free = targets.trimmed_flight(plant, args.from_speed, start), ("x",)
        final = problem.final
    if args.to_speed is not None:
        final, free = targets.trimmed_flight(plant, args.to_speed, target), ("x",)
    elif args.frame is not None:
        final = targets.frame_target(plant, args.frame, target, args.frame_offset, args.yaw)
    elif args.pitch and plant.n_joints and args.joints_target is None:
        final = targets.static_hover(plant, target, args.yaw, args.pitch)  # joints solved for
    if final is not None:
        problem = OCProblem.between(plant, initial, final, duration=args.duration,
                                    objective=args.objective, min_altitude=args.min_altitude,
                                    hold_level=args.level, wing_stall_limits=args.stall_limits,
                                    final_free=free)
    return plant, problem


def run_plan(args) -> int:
    import json

    from .result import _jsonable
    from .solve import Planner

    try:
        plant, problem = _problem_from_args(args)
        print(f"building {args.transcription}/{args.solver} NLP for {plant.name} (N={args.intervals}, "
              f"{plant.n_joints} joints, {'with' if plant.aero else 'no'} aerodynamics) ...",
              file=sys.stderr, flush=True)
        planner = Planner(plant, args.intervals, args.transcription, args.solver, problem.objective,
                          integrator=args.integrator, steps=args.steps)
    except ValueError as exc:
        print(f"mavpin plan: error: {exc}", file=sys.stderr)
        return 2
    result = planner.solve(problem, verify=not args.no_replay)
    print(result.summary(), file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(_jsonable(result.as_dict()), indent=2))
    if args.csv:
        result.to_csv(args.csv)
        print(f"wrote {args.csv}", file=sys.stderr)
    if args.plot:
        from pathlib import Path

        from . import plots

        fig = plots.paths_figure([result], f"{plant.name}: plan to {tuple(args.to)} m, yaw {args.yaw:g}°")
        path = Path(args.plot)
        fig.savefig(path, dpi=120)
        speeds_path = plots.save(plots.speeds_figure([result], "rotor speeds"), path.with_name(path.stem + "_speeds"))
        import matplotlib.pyplot as plt

        plt.close(fig)
        print(f"wrote {path}, " + ", ".join(str(x) for x in speeds_path), file=sys.stderr)
    return 0 if (result.success and result.verified) else 1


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
