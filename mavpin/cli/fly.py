"""``mavpin fly``: closed-loop flight in simulation (a controller tracking a plan or a target).

    mavpin fly VEHICLE --to X Y Z [--yaw PSI] [options]
    mavpin fly [VEHICLE] --plan FILE.npz [options]

The controller comes from the registry :func:`mavpin.control.make_controller` (``se3`` built in);
the run is :func:`mavpin.control.closed_loop.run_closed_loop`, the figure
:func:`mavpin.control.plot.plot_flight`.
"""
from __future__ import annotations

import argparse
import json
import sys

from .common import (ROTOR_MODES, VEHICLE_HELP, add_json_argument, finite_number, output_path_error,
                     plot_path_error, positive_number, read_plan, refuse, warn)

NAME = "fly"
HELP = "fly a plan or to a target in closed loop (SE(3) controller, disturbances)"
DEFAULT_TARGET_DURATION = 5.0
DEFAULT_BODY_DRAG = (0.05, 0.02)
DESCRIPTION = """\
Flies the vehicle in simulation under a feedback controller: the plant is the Pinocchio model
(rotor bodies by default, tilt/arm joints, wings and body drag, in the wind), integrated by RK4
on the Lie group; the controller sees the state at --rate [Hz] and its command is held until
the next sample (zero-order hold). Rotor bodies follow their speed command through a motor speed
loop (first-order lag, --motor-time-constant [s]); other rotors take the speeds directly.
Frames and units: world frame {s} (z up), body frame {b}; positions [m] and wind [m/s] in {s},
yaw [rad] about world z (0: body x along world x), time [s], rotor speeds [rad/s].
Targets: --to X Y Z hovers at that point of {s} (start: hover at rest at the origin); --plan
FILE.npz tracks a saved trajectory ('mavpin plan --npz', 'mavpin simulate --npz'): position,
velocity, acceleration and yaw of the plan (held at its end), starting from its first state.
Controller 'mpc': receding-horizon re-planning with real-time iterations (one Gauss-Newton SQP
step per control sample, warm-started from the shifted last solution) on the planner's model of
the nominal vehicle (massless rotors, wings, drag), tracking the plan's whole state or the hover
at the target with the minimum-torque term, rotor speeds within their limits; it estimates a
constant disturbance acceleration [m/s^2, in {s}] from its own prediction errors (a wrong mass,
wind). Its stage code is compiled to C once (about 10 s, cached). Rigid vehicles (rotor speeds as
the only inputs); it refuses vehicles with actuated joints, naming them.
Controller 'se3': geometric tracking on SE(3) (Lee, Leok & McClamroch 2010) with the vehicle's
allocation; it needs full thrust-and-torque authority (rank 4 of the allocation rows
tau_x, tau_y, tau_z, f_z) and refuses other vehicles naming the rank. Saturation: thrust first,
then roll/pitch, then yaw are kept; what does not fit is scaled down, then clipped to the rotor
speed limits.
Disturbances: --wind WX WY WZ a steady wind [m/s, in {s}]; --gust AX AY AZ START LENGTH a
1-cosine gust of peak AX AY AZ [m/s, in {s}] starting at START [s] lasting LENGTH [s];
--mass-error E and --inertia-error E make the plant's masses / inertias (1 + E) times the
controller's model (0.1: +10 %); --rotor-noise SIGMA [rad/s] adds Gaussian noise to every rotor
command at every control sample (seeded, --seed); --rotor-delay S [s] delays the commands by
whole control periods. Wind acts on wings and body drag only: a vehicle with neither gets body
drag on its root link when a wind or gust is given (--body-drag K1 K2 [N s/m, N s^2/m^2] per
axis, default 0.05 0.02; 0 0 for none).
The plant's RK4 step is compiled to C once per vehicle and setting (a few seconds, then cached in
$MAVPIN_CACHE or ~/.cache/mavpin); --engine pinocchio integrates with Pinocchio instead.
Report: tracking errors |p - p_ref| [m] (final, RMS over the output samples, max), the share of
control samples whose command saturated, the final position [m, in {s}], the limits broken;
for the mpc its solve time per control sample [ms] (median, 99th percentile, max).
Exit code 0 when the run reaches the end within every limit, 1 otherwise, 2 for bad arguments."""


def _controllers():
    from ..control import controller_names

    return controller_names()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", nargs="?", default=None,
                        help=VEHICLE_HELP + " (with --plan: default the vehicle the file names)")
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--to", type=finite_number("m"), nargs=3, metavar=("X", "Y", "Z"),
                        help="hover at this position [m] in the world frame {s} (z up)")
    target.add_argument("--plan", metavar="FILE.npz", help="track this saved trajectory")
    parser.add_argument("--yaw", type=finite_number("rad"), default=0.0, metavar="PSI",
                        help="with --to: heading [rad] about world z (default 0)")
    parser.add_argument("--controller", default="se3", metavar="NAME",
                        help="controller from the registry (se3 built in; mpc from the planner package; default se3)")
    parser.add_argument("--controller-option", action="append", default=[], metavar="NAME=VALUE",
                        help="an option of the controller, repeatable (mpc: N=20 intervals, horizon=1.0 [s], "
                             "iterations=1 SQP iterations per control sample, disturbance_time_constant=0.15 [s])")
    parser.add_argument("--rotors", choices=ROTOR_MODES, default="bodies",
                        help="rotor model of the plant (thesis Table 3.1; default bodies)")
    parser.add_argument("--duration", type=positive_number("s"), default=None, metavar="T",
                        help=f"flight time [s] (default: the plan's + 1 s, or {DEFAULT_TARGET_DURATION:g} s with --to)")
    parser.add_argument("--rate", type=positive_number("Hz"), default=200.0, metavar="HZ",
                        help="control rate [Hz] (default 200)")
    parser.add_argument("--dt", type=positive_number("s"), default=1e-3, metavar="DT",
                        help="largest RK4 step [s]; the steps land on the control samples (default 0.001)")
    parser.add_argument("--wind", type=finite_number("m/s"), nargs=3, metavar=("WX", "WY", "WZ"),
                        help="steady wind [m/s] in {s}")
    parser.add_argument("--gust", type=finite_number("m/s or s"), nargs=5,
                        metavar=("AX", "AY", "AZ", "START", "LENGTH"),
                        help="1-cosine gust: peak [m/s] in {s}, start [s], length [s] > 0")
    parser.add_argument("--mass-error", type=finite_number("1"), default=0.0, metavar="E",
                        help="plant masses are (1 + E) x the controller's (default 0; 0.1 = +10 %%)")
    parser.add_argument("--inertia-error", type=finite_number("1"), default=0.0, metavar="E",
                        help="plant rotational inertias are (1 + E) x the controller's (default 0)")
    parser.add_argument("--rotor-noise", type=finite_number("rad/s"), default=0.0, metavar="SIGMA",
                        help="standard deviation of the noise on every rotor command [rad/s] (default 0)")
    parser.add_argument("--rotor-delay", type=finite_number("s"), default=0.0, metavar="S",
                        help="delay of the rotor commands [s], whole control periods (default 0)")
    parser.add_argument("--motor-time-constant", type=positive_number("s"), default=0.02, metavar="S",
                        help="time constant of the rotor-body speed loops [s] (default 0.02)")
    parser.add_argument("--body-drag", type=finite_number("N s/m, N s^2/m^2"), nargs=2, default=None,
                        metavar=("K1", "K2"),
                        help="linear and quadratic drag per axis of the root link, for a vehicle "
                             "without wings or body drag in wind (default 0.05 0.02 when a wind or gust is given)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the rotor noise (default 0)")
    parser.add_argument("--engine", choices=("compiled", "pinocchio"), default="compiled",
                        help="plant integrator: the RK4 step compiled to C (built once, cached; CasADi's "
                             "interpreter without a C compiler) or Pinocchio's ABA in Python; the same "
                             "trajectory to rounding (default compiled)")
    parser.add_argument("--plot", metavar="FILE", help="write a figure of the flight (.png or .svg)")
    parser.add_argument("--npz", metavar="FILE", help="write the flown trajectory and outputs as .npz")
    add_json_argument(parser, "the report (with the files written)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    parser.set_defaults(fly_parser=parser)


def _argument_error(args) -> str | None:
    """What is wrong with the arguments (before any vehicle is loaded), or ``None``."""
    if args.controller not in _controllers():
        return f"--controller {args.controller}: unknown controller; known: {', '.join(_controllers())}"
    for option, e in (("--mass-error", args.mass_error), ("--inertia-error", args.inertia_error)):
        if e <= -1.0:
            return f"{option} {e:g}: must be > -1 (a relative error: 0.1 makes the plant 10 % heavier)"
    if args.rotor_noise < 0:
        return f"--rotor-noise {args.rotor_noise:g}: must be >= 0 [rad/s]"
    if args.rotor_delay < 0:
        return f"--rotor-delay {args.rotor_delay:g}: must be >= 0 [s]"
    if args.gust is not None and not args.gust[4] > 0:
        return f"--gust: LENGTH {args.gust[4]:g} must be > 0 [s]"
    if args.body_drag is not None and min(args.body_drag) < 0:
        return f"--body-drag {args.body_drag[0]:g} {args.body_drag[1]:g}: both must be >= 0"
    if args.plan is None and args.vehicle is None:
        return "give VEHICLE (or --plan FILE.npz, whose vehicle is used)"
    try:
        controller_options(args.controller_option)
    except ValueError as exc:
        return str(exc)
    if args.duration is not None:
        from ..simulation import output_count

        try:
            output_count(args.duration, min(args.dt, 1.0 / args.rate))
        except ValueError as exc:
            return f"--duration/--dt: {exc}"
    if args.plot:
        err = plot_path_error(args.plot)
        if err:
            return err
    if args.npz:
        err = output_path_error("--npz", _npz_path(args.npz))
        if err:
            return err
    return None


def controller_options(items) -> dict:
    """``{name: value}`` of ``--controller-option NAME=VALUE`` items: whole numbers become ``int``,
    other numbers ``float``, ``true``/``false`` booleans, the rest strings."""
    out = {}
    for item in items or ():
        name, sep, text = str(item).partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise ValueError(f"--controller-option {str(item)[:40]!r}: write NAME=VALUE, NAME a plain "
                             "identifier (e.g. N=20)")
        text = text.strip()
        value: object = text
        if text.lower() in ("true", "false"):
            value = text.lower() == "true"
        else:
            try:
                value = int(text)
            except ValueError:
                try:
                    value = float(text)
                except ValueError:
                    value = text
        out[name] = value
    return out


def _npz_path(path):
    return None if not path else (path if path.endswith(".npz") else path + ".npz")


def _wind(args, vehicle):
    """``(wind, plant vehicle with drag if needed, note)`` from --wind/--gust/--body-drag."""
    import numpy as np

    from ..control.models import with_body_drag
    from ..wind import OneMinusCosineGust

    base = np.zeros(3) if args.wind is None else np.array(args.wind, dtype=float)
    wind = None
    if args.gust is not None:
        wind = OneMinusCosineGust(tuple(args.gust[:3]), args.gust[3], args.gust[4], tuple(base))
    elif args.wind is not None:
        wind = base
    note = None
    drag = args.body_drag
    if drag is None and wind is not None and not (vehicle.wings or vehicle.body_drag):
        drag = DEFAULT_BODY_DRAG
        note = (f"vehicle {vehicle.name!r} has no wings or body drag; the wind acts through body drag "
                f"{drag[0]:g} N s/m, {drag[1]:g} N s^2/m^2 per axis on its root link (--body-drag)")
    if drag is not None and (drag[0] > 0 or drag[1] > 0):
        vehicle = with_body_drag(vehicle, drag[0], drag[1])
    return wind, vehicle, note


def _start_from_plan(vehicle, traj):
    """``(q0, v0)`` of ``vehicle`` at the plan's first sample: the free flyer from the plan, joints
    by name (else neutral), rotor bodies at the plan's rotor speeds (else the hover's)."""
    from ..simulation import hover_initial_condition

    ic = hover_initial_condition(vehicle)
    q0, v0 = ic["q0"].copy(), ic["v0"].copy()
    q0[0:7], v0[0:6] = traj.q[0, 0:7], traj.v[0, 0:6]
    names = list(traj.joint_names)
    for j in vehicle.joints:
        if j.name in names:
            k = names.index(j.name)
            iq = 7 + sum(traj.joint_nq[:k])
            if traj.joint_nq[k] == j.nq:
                q0[j.idx_q:j.idx_q + j.nq] = traj.q[0, iq:iq + j.nq]
            v0[j.idx_v] = traj.v[0, 6 + k]
    if "rotor_speeds" in traj.inputs:
        have = list(traj.input_names["rotor_speeds"])
        for r in vehicle.body_rotors:
            if r.name in have:
                v0[vehicle.model.joints[r.joint_id].idx_v] = r.direction * traj.inputs["rotor_speeds"][0, have.index(r.name)]
    return q0, v0


def _print_report(s: dict, out) -> None:
    rows = [("vehicle", s["vehicle"], ""), ("controller", f"{s['controller']} at {s['control_rate_hz']:g} Hz", ""),
            ("result", "success" if s["success"] else "FAILED", s["message"]),
            *[("violation", v, "") for v in s["violations"]],
            ("final time", f"{s['final_time']:.6g}", "s"),
            ("final error", f"{s['final_position_error_m']:.4g}", "m, |p - p_ref| at the end"),
            ("RMS error", f"{s['rms_position_error_m']:.4g}", "m, over the output samples"),
            ("max error", f"{s['max_position_error_m']:.4g}", "m"),
            ("saturation", f"{100 * s['saturation_fraction']:.1f} %", "of the control samples"),
            ("final position", "(" + ", ".join(f"{x:+.4f}" for x in s["final_position"]) + ")", "m, in {s}")]
    cs = s.get("controller_statistics") or {}
    if "solve_time_median_s" in cs:
        rows.append(("solve time", f"median {1e3 * cs['solve_time_median_s']:.2f}, 99th percentile "
                                   f"{1e3 * cs['solve_time_p99_s']:.2f}, max {1e3 * cs['solve_time_max_s']:.2f}",
                     "ms per control sample"))
    for name, val, unit in rows:
        print(f"{name:<16}{val:<44} {unit}".rstrip(), file=out)


def fly(args, vehicle, traj=None, progress=None, notes=None):
    """Fly ``vehicle`` (loaded) as the checked arguments ``args`` of ``mavpin fly`` say — to
    ``args.to`` or along ``traj`` (a :class:`~mavpin.trajectory.Trajectory`) — and return
    ``(result, summary)``: the :class:`~mavpin.control.closed_loop.ClosedLoopResult` and its
    summary with the disturbances. Raises ``ValueError`` (one line) for a request that cannot be
    flown (no allocation authority, a plan that does not fit the vehicle, a bad setting). A note
    (the body drag assumed for the wind) is printed as a warning, or appended to the list
    ``notes`` when one is given. Used by :func:`run` and by the sweep's ``[[tasks.fly]]``
    (``optimal_control.sweep``)."""
    from ..control import AllocationError, FixedTarget, TrajectoryReference, make_controller
    from ..control.closed_loop import Disturbances, run_closed_loop
    from ..control.models import scaled_vehicle
    from ..simulation import hover_initial_condition

    others = tuple(j.name for j in vehicle.joints if j.role != "rotor")
    if traj is not None:
        reference = TrajectoryReference(traj, joint_names=others)
        duration = args.duration or reference.duration + 1.0
        try:
            q0, v0 = _start_from_plan(vehicle, traj)
        except (ValueError, IndexError) as exc:
            raise ValueError(f"--plan {args.plan}: its first state does not fit vehicle {vehicle.name!r} ({exc})") from None
    else:
        reference = FixedTarget(args.to, args.yaw)
        duration = args.duration or DEFAULT_TARGET_DURATION
        ic = hover_initial_condition(vehicle)
        q0, v0 = ic["q0"], ic["v0"]
    options = controller_options(getattr(args, "controller_option", ()))
    try:
        controller = make_controller(args.controller, vehicle, reference, **options)
    except AllocationError as exc:
        raise ValueError(f"--controller {args.controller}: {exc}") from None
    except TypeError as exc:  # an option the controller does not take
        raise ValueError(f"--controller {args.controller}: {exc}") from None
    wind, plant, note = _wind(args, vehicle)
    if note and notes is not None:
        notes.append(note)
    elif note:
        warn(NAME, note)
    plant = scaled_vehicle(plant, args.mass_error, args.inertia_error)
    if progress is None and not (getattr(args, "quiet", True) or getattr(args, "json", False)) \
            and duration * args.rate > 400:
        state = {"next": 0.25}

        def progress(t, T):
            if t >= state["next"] * T - 1e-12:
                print(f"  flown {t:7.2f} of {T:g} s", file=sys.stderr, flush=True)
                state["next"] += 0.25
    res = run_closed_loop(plant, duration, controller, q0=q0, v0=v0, control_rate=args.rate, dt=args.dt,
                          wind=wind, disturbances=Disturbances(args.rotor_noise, args.rotor_delay, args.seed),
                          motor_time_constant=args.motor_time_constant, progress=progress, engine=args.engine)
    s = res.summary()
    s["disturbances"] = {"wind_m_s": None if args.wind is None else list(args.wind),
                         "gust": None if args.gust is None else {"peak_m_s": list(args.gust[:3]), "start_s": args.gust[3],
                                                                 "length_s": args.gust[4]},
                         "mass_error": args.mass_error, "inertia_error": args.inertia_error,
                         "rotor_noise_rad_s": args.rotor_noise, "rotor_delay_s": s["settings"]["rotor_delay"],
                         "body_drag": None if not plant.body_drag else
                         [float(plant.body_drag[-1].linear[0]), float(plant.body_drag[-1].quadratic[0])]}
    return res, s


def run(args) -> int:
    """0 for a run that reached the end within every limit, 1 otherwise, 2 for bad arguments."""
    import numpy as np

    from .. import load_vehicle

    err = _argument_error(args)
    if err:
        return refuse(NAME, err)
    traj = None
    if args.plan is not None:
        traj, name = read_plan(NAME, args.plan, args.vehicle)
        if traj is None:
            return name
    else:
        name = args.vehicle
    try:
        vehicle = load_vehicle(name, rotors=args.rotors)
    except (ValueError, OSError) as exc:
        return refuse(NAME, exc)
    out = sys.stderr if args.json else sys.stdout
    try:
        res, s = fly(args, vehicle, traj)
    except ValueError as exc:
        return refuse(NAME, exc)
    files = {}
    if args.npz:
        files["npz"] = str(res.run.to_npz(_npz_path(args.npz)) or _npz_path(args.npz))
    if args.plot:
        from ..control.plot import plot_flight

        files["plot"] = str(plot_flight(res, args.plot))
    if traj is not None:
        s["plan"] = str(args.plan)
    s["files"] = files
    if args.json:
        print(json.dumps(s, indent=2, default=lambda x: x.tolist() if isinstance(x, np.ndarray) else str(x)))
    else:
        _print_report(s, out)
        for option, path in files.items():
            print(f"{'wrote ' + option:<16}{path}", file=out)
    return 0 if res.success else 1
