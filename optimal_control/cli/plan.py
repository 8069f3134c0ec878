"""``mavpin plan [VEHICLE] --to X Y Z --yaw DEG ...``: a minimum-cost flight, verified by replay.

Argument parsing, the translation of the arguments into an :class:`optimal_control.problem.OCProblem`
(:func:`_problem_from_args`: checks of the numbers, the plant, the end state) and printing; the
planning itself is :class:`optimal_control.solve.Planner`.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from mavpin.cli.common import add_json_argument, output_path_error, plot_path_error, refuse

NAME = "plan"
HELP = "plan a minimum-torque (or -energy) trajectory with CasADi/IPOPT"
MAX_INTERVALS = 2000
DESCRIPTION = """Plan a minimum-cost point-to-point flight (hover to hover) of any bundled or user vehicle,
on its whole dynamics: actuated joints (tilt rotors, tilt wings, arms) with their URDF limits,
wing and body-drag wrenches, wind. Every plan is replayed through Pinocchio; it succeeds (exit
0) only if the solver converged, the constraints hold, and the replay reaches the target within
1e-3 m, 1e-3 rad and 1e-3 m/s while keeping every limit. Otherwise the exit code is 1 and the
reason is printed (and listed under "failures" in --json).

Frames and units: positions in the world frame {s} (z up) [m]; yaw and pitch [deg] of the target
attitude Rot(z, yaw) Rot(y, pitch) (positive yaw turns x towards y); start at --from with yaw
--from-yaw, level; zero body twist and hover rotor speeds at both ends; joint positions [rad, or m for
prismatic joints] in the order of `mavpin info VEHICLE`; wind [m/s] in {s}; duration [s]; rotor
speeds [rad/s]. Every boundary component is fixed unless --free leaves it free at the end or
--bound bounds it at the start or the end; the replay then checks a bounded component against
its bounds and a free one against the plan's last node (docs/optimal-control.md). The default objective is the thesis's minimum torque
∫ (Σ k_d² θ̇⁴ + Σ τ_joint²) dt [N²·m²·s].

Joints are driven by --actuation acceleration (default: ideal servos following a commanded joint
acceleration; their torques follow from the dynamics and the replay holds them to the URDF
effort limit), torque (the joint torques are the inputs, bounded by the effort limit) or servo
(first-order position servos of the vehicle's <mavpin:servo> elements: time constant T_s [s],
rate limit [rad/s]; the plan's position command theta + T_s theta_dot [rad] stays within the
command range and the replay drives each servo with it).

End states: --to with --yaw (and --pitch: a tilt-rotor's joints are then solved for a static
hover at that attitude), --to-speed V (trimmed level flight, final position free), or --frame
LINK (a link point at --to). Start state: hover at --from, or --from-speed V (trimmed level
flight there; the final position is then free along x_s: a transition back to hover). The first plan of a vehicle and objective runs interpreted
(seconds) while a low-priority background process compiles its stage code to C, once (rigid
vehicles 35-110 s of gcc, vehicles with joints or wings many minutes; cached in ~/.cache/mavpin/ocp
or $MAVPIN_CACHE; a note on stderr names the process and its log); later plans load it and solve
about 4x faster (phantom2; 13x on the tiltrotor). MAVPIN_OCP_COMPILE=1 compiles before planning, MAVPIN_OCP_BACKGROUND=0 starts no compile
(cached code is still used), MAVPIN_OCP_INTERPRETED=1 never compiles.
MAVPIN_OCP_CFLAGS="-O2 -march=native" makes the code about 1.2x faster per solve. The fastest
configuration is --solver fatrop (IPOPT, the default, is the more robust).

Scenes (--scene NAME|FILE, --via X Y Z; docs/scenes.md): obstacles (spheres, vertical cylinders,
boxes, half-spaces) and gates in the world frame {s} (z up) [m]. The vehicle's bounding sphere
(centred at the origin of {b}, from its URDF geometry and rotor discs) keeps the scene's margin [m]
from every obstacle at the nodes and the middles of the intervals, passes the gates in order and
the waypoints at the nodes nearest their times; the first guess follows a collision-free path.
The plan succeeds only if the replay also keeps the margin (less 1 mm) along its fine grid; the
closest approach to every obstacle is in the summary's failures and under "scene" in --json.
Scenes need --transcription shooting and --solver ipopt."""


def objective_spec(text: str):
    """``--objective``: a name of :data:`OBJECTIVES`, or ``NAME=W[,NAME=W...]`` (a weighted sum,
    returned as ``{name: weight}``)."""
    from mavpin.description.errors import printable

    from ..problem import OBJECTIVES

    if "=" not in text:
        if text not in OBJECTIVES:
            raise argparse.ArgumentTypeError(f"unknown objective {printable(text)!r}; choose from "
                                             f"{', '.join(OBJECTIVES)} or NAME=W[,NAME=W...]")
        return text
    weights = {}
    for item in text.split(","):
        name, _, w = item.partition("=")
        name = name.strip()
        if name not in OBJECTIVES:
            raise argparse.ArgumentTypeError(f"unknown objective {printable(name)!r} in the weighted sum; "
                                             f"choose from {', '.join(OBJECTIVES)}")
        if name in weights:
            raise argparse.ArgumentTypeError(f"objective {name!r} appears twice in the weighted sum")
        try:
            weights[name] = float(w)
        except ValueError:
            raise argparse.ArgumentTypeError(f"weight of {name!r} must be a number >= 0, got "
                                             f"{printable(w)!r}") from None
        if not (weights[name] >= 0 and weights[name] < float("inf")):
            raise argparse.ArgumentTypeError(f"weight of {name!r} must be finite and >= 0, got {w}")
    if not any(weights.values()):
        raise argparse.ArgumentTypeError("a weighted objective needs at least one positive weight")
    return weights


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..plant import ACTUATIONS
    from ..solve import SOLVERS, TRANSCRIPTIONS
    from ..transcriptions.shooting import INTEGRATORS

    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", nargs="?", default="phantom2",
                        help="bundled vehicle name (mavpin list) or URDF/TOML file (default: phantom2)")
    parser.add_argument("--to", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                        help="target position of {b} in {s} [m] (default: the scene's target, else 7 6 5)")
    parser.add_argument("--yaw", type=float, default=90.0, metavar="DEG",
                        help="target yaw about z_s [deg], standard Rot(z, yaw) (default: 90)")
    parser.add_argument("--pitch", type=float, default=0.0, metavar="DEG",
                        help="target pitch [deg], Rot(z, yaw) Rot(y, pitch); held at hover, needs "
                             "thrust that can tilt relative to the body (default: 0)")
    parser.add_argument("--from", dest="start", nargs=3, type=float, default=None, metavar=("X", "Y", "Z"),
                        help="start position of {b} in {s} [m] (default: the scene's start, else 0 0 0)")
    parser.add_argument("--scene", metavar="NAME|FILE",
                        help="plan among obstacles and through gates: a bundled scene (window, slalom, room, "
                             "gates) or a scene TOML file (docs/scenes.md; positions in the world frame {s}, "
                             "z up, metres; angles in degrees). The vehicle's bounding sphere (from its URDF) "
                             "keeps the scene's margin [m] from every obstacle; the replay reports the closest "
                             "approach. Its start, target and duration are the defaults of --from, --to, --duration")
    parser.add_argument("--via", nargs=3, type=float, action="append", default=[], metavar=("X", "Y", "Z"),
                        help="a waypoint of {b} in {s} [m] to pass, in order (repeatable; the time of each "
                             "from the scene-aware path's arc length, held at the nearest node)")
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
                             "at --from; the final x is then free and the x of --to is only its first guess "
                             "(unless --fix-x)")
    parser.add_argument("--fix-x", action="store_true",
                        help="with --from-speed or --to-speed: keep the final x of --to fixed (default: free)")
    parser.add_argument("--max-body-rate", type=float, metavar="RAD_S",
                        help="bound on every component of the body angular velocity in {b} at every node [rad/s]")
    parser.add_argument("--max-joint-rate", type=float, metavar="RAD_S",
                        help="bound on every joint rate at every node [rad/s or m/s], tightening the URDF's")
    parser.add_argument("--frame", metavar="LINK",
                        help="task-space target: put the point --frame-offset of this link (e.g. an "
                             "end effector) at --to, body level and at rest (inverse kinematics first)")
    parser.add_argument("--frame-offset", nargs=3, type=float, default=[0.0, 0.0, 0.0], metavar=("X", "Y", "Z"),
                        help="the point in the link's frame [m] (default: its origin)")
    parser.add_argument("--free", nargs="+", default=[], metavar="NAME",
                        help="final-state components left free (the target's value is then only the "
                             "guess): x y z (position of {b} in {s}), position (x y z), attitude, "
                             "wx wy wz (angular velocity of {b} in {b}), vx vy vz (linear velocity of "
                             "{b} in {b}), a joint's name, <joint>.rate, a rotor's name (its speed)")
    parser.add_argument("--bound", nargs=4, action="append", default=[], metavar=("END", "NAME", "LO", "HI"),
                        help="bound one boundary component instead of fixing it (repeatable): END start "
                             "or end, NAME as for --free, LO HI in its unit: m (x y z, in {s}), rad/s "
                             "(wx wy wz, in {b}), m/s (vx vy vz, in {b}), rad or m (joint), rad/s or m/s "
                             "(<joint>.rate), rad/s (rotor speed); 'none' for no bound on a side "
                             "(e.g. --bound end z 4.5 none). "
                             "Joint and rotor limits still hold (a wider bound acts as clipped to them)")
    parser.add_argument("--stall-limits", action="store_true",
                        help="keep every wing's angle of attack within ±alpha_stall of its model")
    parser.add_argument("--level", action="store_true",
                        help="keep the body level (zero roll and pitch) along the whole path")
    parser.add_argument("--actuation", choices=ACTUATIONS, default="acceleration",
                        help="how joints are driven: acceleration, torque [N·m] or servo (position "
                             "command [rad]; see above; default: acceleration)")
    parser.add_argument("--rotors", choices=("lumped", "bodies"), default="lumped",
                        help="lumped: massless rotors, their inertia in their carrier links (default); "
                             "bodies: the rotors keep their spin, J θ̇ about each axis (gyroscopic and "
                             "spin-up torques on the carriers, J [kg·m²] from the rotor links of the URDF, "
                             "which must be symmetric about their axes), and the replay runs Pinocchio with "
                             "the rotors as bodies. Needs --transcription shooting")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="horizon [s] (default: the scene's duration, else 5); with --min-time or "
                             "--time-weight the first guess of the free duration")
    parser.add_argument("--min-time", action="store_true",
                        help="free final time, minimum time: the cost is W * (cost of hovering per second) * T "
                             "plus the objective, W = --time-weight (default 100), T the duration [s]")
    parser.add_argument("--time-weight", type=float, metavar="W",
                        help="free final time with the cost objective + W * (hovering cost per second) * T "
                             "(W >= 0; 0: the objective with a free duration)")
    parser.add_argument("--duration-bounds", nargs=2, type=float, metavar=("LO", "HI"),
                        help="bounds of the free duration [s] (default: 0.1 and 3 times --duration)")
    parser.add_argument("--intervals", type=int, default=50, metavar="N",
                        help=f"number of intervals, 2..{MAX_INTERVALS} (default: 50)")
    parser.add_argument("--objective", type=objective_spec, default="min_torque", metavar="NAME[=W,...]",
                        help="min_torque [N²m²s], min_energy [J] (needs motors on rotors and joints), "
                             "min_power [J, Σ κ θ̇³], min_thrust2 [N²s], or a weighted sum such as "
                             "min_torque=1,min_power=0.01 (weights >= 0; default: min_torque)")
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
    parser.add_argument("--max-iter", type=int, default=500, metavar="K",
                        help="iteration limit of the NLP solver (default 500; 1..10000); a plan that "
                             "reaches it is reported as not solved")
    parser.add_argument("--speed-max", type=float, default=None, metavar="RAD_S",
                        help="override every rotor's maximum speed [rad/s]")
    parser.add_argument("--plot", metavar="FILE",
                        help="write one figure to FILE (.png, .svg, ... by suffix): the 3-D path in {s} [m] "
                             "with the Pinocchio replay dotted; over time [s] position [m], roll/pitch/yaw "
                             "(z-y-x) [deg], angular velocity in {b} [rad/s], rotor speeds [rad/s], joints "
                             "[deg or m], wing angle of attack [deg], shaft/electrical power [W], energy [J]")
    parser.add_argument("--html", metavar="FILE",
                        help="write the plan as a 3-D replay page (one offline .html file, mavpin.viewer)")
    parser.add_argument("--csv", metavar="FILE",
                        help="write the plan's trajectory at its N+1 nodes as CSV, the format of "
                             "'mavpin simulate --csv' (units in the headers: t [s], position of {b} "
                             "in {s} [m], quaternion x y z w, body velocity in {b} [m/s, rad/s], "
                             "joints, rotor speeds [rad/s], joint inputs)")
    parser.add_argument("--npz", metavar="FILE",
                        help="write the plan's trajectory as NumPy .npz (.npz appended when missing), "
                             "to replay with 'mavpin simulate --plan FILE'")
    add_json_argument(parser, "the result (statistics, failures, trajectories; the one-line summary "
                              "then goes to stderr)")
    parser.add_argument("--no-replay", action="store_true",
                        help="skip the Pinocchio replay (the plan is then reported as not verified, exit 1)")
    parser.add_argument("--starts", type=int, default=1, metavar="K",
                        help="multi-start: solve from K initial guesses in parallel on Dask (the default "
                             "guess and K-1 seeded perturbed ones: via points within ±5 m, extra attitude "
                             "turns) and return the best verified plan, with a table of the starts and the "
                             "spread of their objectives [%%] (default: 1, no Dask)")
    parser.add_argument("--seed", type=int, default=0, metavar="S",
                        help="seed of the perturbed guesses of --starts (default: 0)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="with --starts: use this running Dask scheduler (default: an embedded "
                             "LocalCluster, one worker process per core)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="with --starts: worker processes of the embedded cluster (default: one per core)")


def _npz_path(path: str | None) -> str | None:
    """The file ``--npz`` writes: ``.npz`` appended when missing, as ``numpy.savez`` does."""
    if not path:
        return None
    return path if path.endswith(".npz") else path + ".npz"


def _bounds_from_args(args) -> tuple[dict, dict]:
    """``(initial_bounds, final_bounds)`` of :class:`~optimal_control.problem.OCProblem` from the
    ``--bound END NAME LO HI`` options (names and ranges are checked by the problem)."""
    from ..problem import ProblemError

    ends = {"start": {}, "end": {}}
    for end, name, lo, hi in args.bound:
        where = f"--bound {end} {name} {lo} {hi}"
        if end not in ends:
            raise ProblemError(f"{where}: END must be 'start' or 'end', got {end!r}")
        try:  # 'none': no bound on that side (argparse takes '-inf' for an option)
            pair = (-np.inf if lo.lower() == "none" else float(lo), np.inf if hi.lower() == "none" else float(hi))
        except ValueError:
            raise ProblemError(f"{where}: LO and HI must be numbers, or 'none' for no bound on that side") from None
        if name in ends[end]:
            raise ProblemError(f"{where}: {name!r} is bounded twice at the {end}")
        ends[end][name] = pair
    return ends["start"], ends["end"]


def _problem_from_args(args, plant=None):
    """``(plant, problem)`` of the plan arguments ``args``; ``plant``: one already loaded with
    these arguments' vehicle and plant options (a planner cache of ``mavpin sweep`` and
    ``--starts`` reuses it), else it is loaded here."""
    from .. import targets
    from ..plant import load_plant
    from ..problem import OCProblem, ProblemError
    from ..scene import Waypoint

    scene = None
    if getattr(args, "scene", None):
        from ..scene_file import load_scene

        scene = load_scene(args.scene)
    via = getattr(args, "via", None) or []
    if len(via) > 100:
        raise ProblemError(f"--via is given {len(via)} times; at most 100 waypoints")
    for v in via:
        if not np.all(np.isfinite(v)):
            raise ProblemError(f"--via must be finite [m], got {list(v)}")
    waypoints = tuple(Waypoint(v) for v in via)
    if args.to is None:
        args.to = [7.0, 6.0, 5.0] if scene is None or scene.target is None else scene.target.tolist()
    if args.start is None:
        args.start = [0.0, 0.0, 0.0] if scene is None or scene.start is None else scene.start.tolist()
    if args.duration is None:
        args.duration = 5.0 if scene is None or scene.duration is None else scene.duration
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
    if not 1 <= getattr(args, "max_iter", 500) <= 10000:
        raise ProblemError(f"--max-iter must be between 1 and 10000, got {args.max_iter}")
    if args.speed_max is not None and not (np.isfinite(args.speed_max) and args.speed_max > 0):
        raise ProblemError(f"--speed-max must be a positive number of rad/s, got {args.speed_max:g}")
    if args.wind is not None and not np.all(np.isfinite(args.wind)):
        raise ProblemError(f"--wind must be finite [m/s], got {args.wind}")
    if args.min_altitude is not None and not np.isfinite(args.min_altitude):
        raise ProblemError(f"--min-altitude must be finite [m], got {args.min_altitude}")
    err = plot_path_error(args.plot) if args.plot else None  # every output checked before any solve
    if err:
        raise ProblemError(err)
    for option, path in (("--csv", args.csv), ("--npz", _npz_path(args.npz)), ("--html", args.html)):
        err = output_path_error(option, path, {".html", ".htm"} if option == "--html" else None) if path else None
        if err:
            raise ProblemError(err)
    rotors = getattr(args, "rotors", "lumped")
    if rotors == "bodies" and args.transcription != "shooting":
        raise ProblemError(f"--rotors bodies needs --transcription shooting, not {args.transcription!r} "
                           "(the rotor-bodies transcription has its own rotor bodies: leave --rotors out)")
    if plant is None:
        plant = load_plant(args.vehicle, speed_max=args.speed_max, wind=args.wind,
                           failed_rotors=args.fail_rotor, actuation=args.actuation, rotors=rotors)
    for option, vals in (("--joints-start", args.joints_start), ("--joints-target", args.joints_target)):
        if vals is not None and len(vals) != plant.n_joints:
            raise ProblemError(f"{option} has {len(vals)} values; vehicle {plant.name!r} has "
                               f"{plant.n_joints} actuated joints {list(plant.joint_names)}")
    for option, val in (("--to-speed", args.to_speed), ("--from-speed", args.from_speed)):
        if val is not None and not (np.isfinite(val) and 0 < val <= 100):
            raise ProblemError(f"{option} must be in (0, 100] m/s, got {val:g}")
    rates = dict(max_body_rate=args.max_body_rate, max_joint_rate=args.max_joint_rate)
    weight = getattr(args, "time_weight", None)
    if getattr(args, "min_time", False) and weight is None:
        weight = 100.0
    if weight is not None:
        if not (np.isfinite(weight) and 0 <= weight <= 1e6):
            raise ProblemError(f"--time-weight must be in [0, 1e6], got {weight:g}")
        db = getattr(args, "duration_bounds", None) or (0.1 * args.duration, 3.0 * args.duration)
        if not (np.all(np.isfinite(db)) and 0 < db[0] < db[1] <= 3600):
            raise ProblemError(f"--duration-bounds must be 0 < LO < HI <= 3600 s, got {list(db)}")
        if not db[0] <= args.duration <= db[1]:
            raise ProblemError(f"--duration {args.duration:g} s (the first guess) lies outside --duration-bounds "
                               f"[{db[0]:g}, {db[1]:g}] s")
        rates.update(duration_bounds=tuple(db), time_weight=weight)
    elif getattr(args, "duration_bounds", None):
        raise ProblemError("--duration-bounds needs --min-time or --time-weight (a free final time)")
    initial_bounds, final_bounds = _bounds_from_args(args)
    free = tuple(args.free)
    problem = OCProblem.point_to_point(plant, target, args.yaw, duration=args.duration,
                                       objective=args.objective, start_position=start,
                                       start_yaw_deg=args.from_yaw,
                                       pitch_deg=0.0 if plant.n_joints and args.joints_target is None else args.pitch,
                                       start_joints=args.joints_start, target_joints=args.joints_target,
                                       min_altitude=args.min_altitude, hold_level=args.level,
                                       wing_stall_limits=args.stall_limits, initial_bounds=initial_bounds,
                                       final_bounds=final_bounds, final_free=free, scene=scene,
                                       waypoints=waypoints, **rates)
    final = None
    if (args.from_speed is not None or args.to_speed is not None) and not (
            args.fix_x or {"x", "position"} & set(free) or "x" in final_bounds):
        free = ("x", *free)  # a trimmed end: the distance flown along x is the optimiser's
    if args.to_speed is not None:
        final = targets.trimmed_flight(plant, args.to_speed, target)
    elif args.frame is not None:
        final = targets.frame_target(plant, args.frame, target, args.frame_offset, args.yaw)
    elif args.pitch and plant.n_joints and args.joints_target is None:
        final = targets.static_hover(plant, target, args.yaw, args.pitch)  # joints solved for
    initial = problem.initial
    if args.from_speed is not None:
        initial = targets.trimmed_flight(plant, args.from_speed, start)
        if final is None:
            final = problem.final
    if final is not None:
        problem = OCProblem.between(plant, initial, final, duration=args.duration,
                                    objective=args.objective, min_altitude=args.min_altitude,
                                    hold_level=args.level, wing_stall_limits=args.stall_limits,
                                    final_free=free, initial_bounds=initial_bounds,
                                    final_bounds=final_bounds, scene=scene, waypoints=waypoints, **rates)
    return plant, problem


def run(args) -> int:
    """0 solved and verified by the replay, 1 not, 2 refused input."""
    from ..result import _jsonable
    from ..solve import Planner

    if args.starts != 1 or args.scheduler or args.workers:
        if args.scene or args.via or args.min_time or args.time_weight is not None:
            return refuse(NAME, "--starts (multi-start on Dask) does not take --scene, --via, --min-time or "
                                "--time-weight yet; plan once")
        return _run_starts(args)
    try:
        plant, problem = _problem_from_args(args)
        print(f"building {args.transcription}/{args.solver} NLP for {plant.name} (N={args.intervals}, "
              f"{plant.n_joints} joints, {'with' if plant.aero else 'no'} aerodynamics"
              f"{', rotors as bodies' if plant.spinning_rotors else ''}) ...",
              file=sys.stderr, flush=True)
        planner = Planner(plant, args.intervals, args.transcription, args.solver, problem.objective,
                          integrator=args.integrator, steps=args.steps, max_iter=args.max_iter,
                          scene=problem.scene,
                          time_weight=problem.time_weight if problem.duration_bounds is not None else None)
        planner.transcription.check(problem)  # e.g. bounded or free ends it cannot honour
    except ValueError as exc:
        return refuse(NAME, str(exc))
    try:
        result = planner.solve(problem, verify=not args.no_replay)
    except ValueError as exc:  # e.g. a start inside an obstacle, no collision-free path
        return refuse(NAME, str(exc))
    out = sys.stderr if args.json else sys.stdout  # the --json rule: only the document on stdout
    print(result.summary(), file=out)
    files = {}
    if args.csv:
        result.trajectory.to_csv(args.csv)
        files["csv"] = str(args.csv)
    if args.npz:
        files["npz"] = str(result.to_npz(args.npz))
    if args.plot:
        from mavpin.plotting import save_figure

        from .. import plots

        fig = plots.plan_figure(result)  # titled by the final node: a free or trimmed end is not --to
        files["plot"] = str(save_figure(fig, args.plot))
    if args.html:
        from mavpin.viewer import Flight, ViewerError, write_html

        try:
            shapes = ()
            if problem.scene is not None:  # the obstacles and gates in the page too
                from ..scene_plot import viewer_shapes

                shapes = viewer_shapes(problem.scene, result.positions)
            files["html"] = str(write_html(args.html, plant.vehicle, [Flight(result.trajectory, "plan")],
                                           title=f"{plant.name}: plan to {tuple(args.to)} m, yaw {args.yaw:g} deg",
                                           shapes=shapes))
        except ViewerError as exc:
            return refuse(NAME, f"--html {args.html}: {exc}")
    for option, path in files.items():
        print(f"wrote {path}", file=out)
    if args.json:
        stage_code = getattr(planner.transcription, "compile_status", "interpreted")
        print(json.dumps(_jsonable({**result.as_dict(), "stage_code": stage_code, "files": files}), indent=2))
    return 0 if (result.success and result.verified) else 1


def _run_starts(args) -> int:
    """``--starts K``: :func:`optimal_control.sweep.multistart.multi_start`; prints the starts'
    table and the spread; the outputs (--csv, --npz, --html, --plot, --json) are the best plan's."""
    from ..result import _jsonable
    from ..sweep.multistart import MAX_STARTS, multi_start

    if not 1 <= args.starts <= MAX_STARTS:
        return refuse(NAME, f"--starts must be between 1 and {MAX_STARTS}, got {args.starts}")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        return refuse(NAME, f"--workers must be between 1 and 1024, got {args.workers}")
    if args.scheduler and args.workers:
        return refuse(NAME, "--scheduler uses that cluster's workers: give no --workers with it")
    if not 0 <= args.seed < 2**32:
        return refuse(NAME, f"--seed must be between 0 and 2^32-1, got {args.seed}")
    from ..sweep.runner import SCHEDULER_RE

    if args.scheduler and not SCHEDULER_RE.match(args.scheduler):
        return refuse(NAME, f"--scheduler {args.scheduler!r} is not a scheduler address; give tcp://HOST:PORT "
                            "(or tls://HOST:PORT), e.g. tcp://127.0.0.1:8786")
    try:
        plant, problem = _problem_from_args(args)  # every input checked before the cluster starts
    except ValueError as exc:
        return refuse(NAME, str(exc))
    from ..sweep import ClusterError

    out = sys.stderr if args.json else sys.stdout
    print(f"{args.starts} starts of {args.transcription}/{args.solver} N={args.intervals} for {plant.name} on Dask ...",
          file=sys.stderr, flush=True)
    try:
        ms = multi_start(args, args.starts, seed=args.seed, scheduler=args.scheduler, workers=args.workers,
                         verify=not args.no_replay)
    except ClusterError as exc:
        return refuse(NAME, str(exc))
    except KeyboardInterrupt:
        print(f"mavpin {NAME}: interrupted", file=sys.stderr)
        return 1
    print(ms.table(), file=out)
    print(ms.spread_line(), file=out)
    best = ms.best_run
    if best is None:
        first = next((r for r in ms.runs if r.get("failures")), {"failures": "no start succeeded"})
        print(f"NOT SOLVED: no start gave a verified plan (start {first.get('index', 0)}: {first['failures']})", file=out)
        return 1
    print(f"best (start {best['index']}, {best['guess']}): {best['summary']}", file=out)
    files = {}
    from mavpin.trajectory import Trajectory

    traj = Trajectory.from_dict(best["trajectory"])
    if args.csv:
        files["csv"] = str(traj.to_csv(args.csv))
    if args.npz:
        files["npz"] = str(traj.to_npz(_npz_path(args.npz)))
    if args.html:
        from mavpin.viewer import Flight, ViewerError, write_html

        try:
            files["html"] = str(write_html(args.html, plant.vehicle, [Flight(traj, "plan")],
                                           title=f"{plant.name}: best of {args.starts} starts"))
        except ViewerError as exc:
            return refuse(NAME, f"--html {args.html}: {exc}")
    if args.plot:  # the figure needs the whole result: the best start solved once more here
        from mavpin.plotting import save_figure

        from .. import plots
        from ..solve import Planner
        from ..sweep.multistart import guess_for

        planner = Planner(plant, args.intervals, args.transcription, args.solver, problem.objective,
                          integrator=args.integrator, steps=args.steps, max_iter=args.max_iter)
        guess, _ = guess_for(problem, planner.N, best["index"], args.starts, args.seed)
        files["plot"] = str(save_figure(plots.plan_figure(planner.solve(problem, guess)), args.plot))
    for option, path in files.items():
        print(f"wrote {path}", file=out)
    if args.json:
        starts = [{k: v for k, v in r.items() if k not in ("positions", "trajectory", "as_dict", "summary")}
                  for r in ms.runs]
        doc = {**best["as_dict"], "starts": starts, "best_start": best["index"],
               "spread_percent": ms.spread_percent, "optima": [{"objective_over_hover": o, "starts": ix}
                                                               for o, ix in ms.optima],
               "compute": ms.compute, "wall_s": ms.wall_s, "files": files}
        print(json.dumps(_jsonable(doc), indent=2))
    return 0
