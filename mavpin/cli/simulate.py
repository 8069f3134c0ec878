"""``mavpin simulate``: integrate a vehicle's dynamics from the command line.

    mavpin simulate VEHICLE [--duration T] [--dt DT] [--method rk4|adaptive]
                            [--hover | --speeds W1 W2 ... | --trim V [--climb GAMMA]]
                            [--csv FILE] [--npz FILE]
                            [--plot FILE.png|.svg] [--json]
    mavpin simulate [VEHICLE] --plan FILE.npz [--dt DT] [--method rk4|adaptive] ...

The held inputs are :func:`mavpin.held_inputs.held_inputs`, the run
:func:`mavpin.simulation.simulate`, the figure :func:`mavpin.simulate_plot.plot_simulation`.
"""
from __future__ import annotations

import argparse
import json
import sys

from .common import (ROTOR_MODES, VEHICLE_HELP, add_json_argument, airspeed, climb_angle,
                     finite_number, output_path_error, plot_path_error, positive_number, read_plan, refuse,
                     warn)

NAME = "simulate"
HELP = "integrate the forward dynamics on the Lie group"
DEFAULT_DURATION = 10.0
DESCRIPTION = """\
Integrates the forward dynamics (Pinocchio ABA with rotor thrust and drag torques, thesis
eq. 3.1.5, and wing/body-drag wrenches when the vehicle has them) on the configuration Lie
group, starting level and at rest at the origin of the world frame {s} (z up).
Inputs are held constant: --hover uses the hover rotor speeds (mavpin.wrenches.hover);
--speeds gives one speed per rotor [rad/s], in the order of 'mavpin info'; --trim V starts
at the steady-flight trim at V [m/s] (see 'mavpin trim') instead of at rest. Rotors that are
bodies of the model (--rotors bodies) start at these speeds and their motors apply the constant
torque that balances their drag torque at t = 0; other rotors take the speeds as inputs.
Units: SI (s, m, rad, rad/s, N, N*m, W, J). The summary reports the final position of {b} in
{s} [m], the drift (distance from the straight line at the initial velocity) [m], the
attitude change [rad], the maximum speed [m/s] and angular rate [rad/s].
CSV/NPZ columns: t, q (position in {s}, quaternion x y z w, joints), v (linear and angular
velocity of {b} in {b}, joint rates), rotor speeds, joint torques, mechanical and electrical
power per actuator.
Status: "success" needs the integration to reach the final time ("integration_ok") and the run
to break no limit; "violations" lists every limit broken (rotor speed limits, joint position,
velocity and effort limits, motor voltage/current saturation, a hover the rotors cannot hold).
--plan FILE.npz replays a saved trajectory open loop ('mavpin plan --npz', or 'mavpin simulate
--npz'; or the same trajectory as .csv, .json or .parquet, docs/trajectory-format.md): its first
state, its inputs by their hold rules (mavpin.simulate(vehicle, trajectory)),
over its duration, in the file's constant wind [m/s, in {s}] if it records one (a plan in a wind
field f(p, t) is refused: replay it from Python); the vehicle is VEHICLE or the one the file
names, loaded with the file's rotor model. The summary adds the difference between the replay's final state and the file's last
sample: position [m, in {s}], attitude [rad], linear and angular velocity of {b} in {b} [m/s,
rad/s], joint positions and rates. --plan excludes --hover, --speeds, --trim, --climb and
--duration (the file holds the inputs and the duration).
Exit code 0 for success, 1 for a failed or limit-breaking run, 2 for bad arguments.
At most 1,000,000 output times (duration/dt) per run."""


def _simulate(args, vehicle, *a, **kw):
    """:func:`mavpin.simulate` with ``--engine`` (``auto``: the library chooses); the note of an
    ``auto`` run that fell back to the Pinocchio engine goes to stderr."""
    from ..simulation import simulate

    res = simulate(vehicle, *a, engine=args.engine, **kw)
    note = res.settings.get("engine_note")
    if note and not args.quiet:
        print(f"mavpin simulate: note: {note}", file=sys.stderr)
    return res


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", nargs="?", default=None,
                        help=VEHICLE_HELP + " (with --plan: default the vehicle the file names)")
    parser.add_argument("--duration", type=positive_number("s"), default=None, metavar="T",
                        help=f"simulated time [s], > 0 (default {DEFAULT_DURATION:g})")
    parser.add_argument("--dt", type=positive_number("s"), default=0.01, metavar="DT",
                        help="RK4 step, and output interval of the adaptive method [s] (default 0.01)")
    parser.add_argument("--method", choices=["rk4", "adaptive"], default="rk4",
                        help="fixed-step RK4 on the Lie group, or adaptive Dormand-Prince 5(4) "
                             "(default rk4)")
    parser.add_argument("--rtol", type=positive_number("1"), default=1e-8,
                        help="adaptive: relative tolerance per step on the state's tangent "
                             "components (default 1e-8)")
    parser.add_argument("--atol", type=positive_number("SI unit of each component"), default=1e-10,
                        help="adaptive: absolute tolerance per step, in the SI unit of each tangent "
                             "component: m, rad, m/s, rad/s (default 1e-10)")
    parser.add_argument("--engine", choices=["auto", "pinocchio", "compiled"], default="auto",
                        help="pinocchio (ABA with the rotor and aerodynamic wrenches), compiled (the same RK4 "
                             "step of the closed form compiled to C once per vehicle and cached, equal to "
                             "rounding; --method rk4 and held inputs only; quad_tilt_wing 10 s at --dt 0.001: "
                             "5.6 s against 76 s), or auto (default: compiled where it applies, else pinocchio; "
                             "the summary names the engine and a note says why)")
    parser.add_argument("--rotors", choices=ROTOR_MODES, default=None,
                        help="rotor model (thesis Table 3.1): rotor bodies, locked and lumped into "
                             "their parent, or ignored (default: bodies; with --plan the file's)")
    parser.add_argument("--no-drag", action="store_true", help="ignore wings and body drag")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--hover", action="store_true", help="hold the hover rotor speeds (default)")
    group.add_argument("--speeds", type=finite_number("rad/s"), nargs="+", metavar="W",
                       help="constant rotor speeds [rad/s], one per rotor")
    group.add_argument("--trim", type=airspeed, metavar="V",
                       help="start at the steady-flight trim of airspeed V [m/s] along world x "
                            "('mavpin trim') and hold its inputs; the drift is then the distance "
                            "from the trim's straight path")
    group.add_argument("--plan", metavar="FILE.npz",
                       help="replay this saved trajectory (mavpin plan --npz, mavpin simulate --npz; "
                            "also .csv, .json, .parquet trajectory files) open loop: its first state, "
                            "inputs and duration")
    parser.add_argument("--climb", type=climb_angle, default=0.0, metavar="GAMMA",
                        help="with --trim: climb angle of the path [rad], in (-pi/2, pi/2) (default 0)")
    parser.set_defaults(simulate_parser=parser)
    parser.add_argument("--csv", metavar="FILE", help="write the trajectory as CSV")
    parser.add_argument("--npz", metavar="FILE", help="write all arrays as NumPy .npz")
    parser.add_argument("--plot", metavar="FILE",
                        help="write one figure to FILE (.png, .svg, ... by suffix): position in {s} [m], "
                             "roll/pitch/yaw (z-y-x) [deg], angular velocity in {b} [rad/s], rotor speeds "
                             "[rad/s], joints [deg or m], wing angle of attack [deg], power [W], energy [J]")
    parser.add_argument("--html", metavar="FILE",
                        help="write the run as a 3-D replay page (one offline .html file, mavpin.viewer; "
                             "with --plan the plan and the run in one scene)")
    add_json_argument(parser, "the summary (with the files written)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def _output_files(args) -> dict[str, str]:
    """The files this run will write, by option (``.npz`` appended as ``numpy.savez`` does)."""
    files = {}
    if args.csv:
        files["csv"] = args.csv
    if args.npz:
        files["npz"] = args.npz if args.npz.endswith(".npz") else args.npz + ".npz"
    if args.plot:
        files["plot"] = args.plot
    if args.html:
        files["html"] = args.html
    return files


def _progress_printer(quiet: bool, n_outputs: int):
    """Prints ``t / T`` to stderr every 10 % for runs with more than 2000 output times."""
    if quiet or n_outputs <= 2000:
        return None
    state = {"next": 0.1}

    def report(t, duration):
        if t >= state["next"] * duration - 1e-12:
            print(f"  simulated {t:8.3f} of {duration:g} s ({100 * t / duration:3.0f} %)",
                  file=sys.stderr, flush=True)
            state["next"] += 0.1
    return report


def _print_summary(s: dict) -> None:
    rows = [
        ("vehicle", s["vehicle"], ""), ("method", s["method"], ""),
        ("result", "success" if s["success"] else "FAILED", s["message"]),
        *[("violation", v, "") for v in s["violations"]],
        ("final time", f"{s['final_time']:.6g}", "s"),
        ("final position", "(" + ", ".join(f"{x:+.6e}" for x in s["final_position"]) + ")", "m, in {s}"),
        ("drift", f"{s['drift']:.3e}", "m, from the straight line at the initial velocity"),
        ("attitude change", f"{s['attitude_change']:.3e}", "rad"),
        ("max speed", f"{s['max_speed']:.6g}", "m/s"),
        ("max angular rate", f"{s['max_angular_rate']:.6g}", "rad/s"),
        ("mean mech. power", f"{s['mean_mechanical_power']:.6g}", "W (all actuators)"),
        ("electrical energy", "none" if s["electrical_energy"] is None else
         f"{s['electrical_energy']:.6g}", "J (actuators with a motor model)"),
        ("steps", f"{s['steps']} ({s['rejected']} rejected, {s['evaluations']} dynamics calls)", ""),
    ]
    for name, val, unit in rows:
        print(f"{name:<18}{val:<44} {unit}".rstrip())


def _argument_error(args) -> str | None:
    """What is wrong with the arguments (before the vehicle is loaded), or ``None``."""
    from ..simulation import output_count

    if args.climb != 0.0 and args.trim is None:
        return f"--climb {args.climb:g}: only meaningful with --trim V"
    if args.plan is None:
        try:
            output_count(args.duration, args.dt)
        except ValueError as exc:
            return f"--duration/--dt: {exc}"
    if args.plot:
        err = plot_path_error(args.plot)
        if err:
            return err
    for option, path in (("--csv", args.csv), ("--npz", _output_files(args).get("npz")), ("--html", args.html)):
        if path:
            err = output_path_error(option, path, {".html", ".htm"} if option == "--html" else None)
            if err:
                return err
    return None


def _check_plan_conflicts(args) -> None:
    """argparse's error (exit 2) for an option that ``--plan`` excludes and the mutually
    exclusive group does not catch; without ``--plan``, the defaults and the required vehicle."""
    parser = args.simulate_parser
    if args.plan is not None:
        for option, given in (("--duration", args.duration is not None), ("--climb", args.climb != 0.0)):
            if given:
                parser.error(f"argument {option}: not allowed with argument --plan")
        return
    if args.vehicle is None:
        parser.error("the following arguments are required: vehicle (or --plan FILE.npz)")
    if args.duration is None:
        args.duration = DEFAULT_DURATION
    if args.rotors is None:
        args.rotors = "bodies"


def plan_difference(trajectory, q, v) -> dict:
    """Difference between a replay's final state ``(q, v)`` (Pinocchio order) and the last sample
    of ``trajectory``: position [m, {s}], rotation angle of ``R_endᵀ R_last`` [rad], linear and
    angular velocity of {b} in {b} [m/s, rad/s] (norms), joint positions and rates (largest
    absolute difference, rad or m and rad/s or m/s; ``None`` without joints)."""
    import numpy as np

    from ..lie import log3
    from ..state import quaternion_to_rotation

    q_last, v_last = trajectory.q[-1], trajectory.v[-1]
    R = quaternion_to_rotation(q[3:7]).T @ quaternion_to_rotation(q_last[3:7])
    dq, dv = np.abs(q[7:] - q_last[7:]), np.abs(v[6:] - v_last[6:])
    return {"position_m": float(np.linalg.norm(q[:3] - q_last[:3])),
            "rotation_rad": float(np.linalg.norm(log3(R))),
            "linear_velocity_m_s": float(np.linalg.norm(v[0:3] - v_last[0:3])),
            "angular_velocity_rad_s": float(np.linalg.norm(v[3:6] - v_last[3:6])),
            "joint_positions": float(dq.max()) if dq.size else None,
            "joint_rates": float(dv.max()) if dv.size else None}


def _print_plan_difference(d: dict, path: str) -> None:
    print(f"{'plan file':<18}{path}")
    for label, key, unit in (("plan end |dp|", "position_m", "m, replay end - last sample, in {s}"),
                             ("plan end |dR|", "rotation_rad", "rad"),
                             ("plan end |dv|", "linear_velocity_m_s", "m/s, in {b}"),
                             ("plan end |dw|", "angular_velocity_rad_s", "rad/s, in {b}"),
                             ("plan end joints", "joint_positions", "rad or m (largest)"),
                             ("plan end rates", "joint_rates", "rad/s or m/s (largest)")):
        if d[key] is not None:
            print(f"{label:<18}{d[key]:<44.3e} {unit}".rstrip())


def run(args) -> int:
    """0 for a run that reached the final time within every limit, 1 for a failed or
    limit-breaking run, 2 for bad arguments."""
    from .. import load_vehicle
    from ..held_inputs import held_inputs
    from ..simulate_plot import plot_simulation
    from ..simulation import output_count
    from ..wind import wind_from_meta

    _check_plan_conflicts(args)
    err = _argument_error(args)
    if err:
        return refuse(NAME, err)
    traj = None
    if args.plan is not None:
        traj, vehicle = read_plan(NAME, args.plan, args.vehicle)
        if traj is None:
            return vehicle
        rotors = args.rotors or str(traj.meta.get("rotor_model") or "bodies")
        if rotors not in ROTOR_MODES:
            return refuse(NAME, f"--plan {args.plan}: unknown rotor model {rotors!r}; give --rotors")
        drag = not args.no_drag and bool(traj.meta.get("drag", True))
        try:
            output_count(traj.duration, args.dt)
        except ValueError as exc:
            return refuse(NAME, f"--plan/--dt: {exc}")
        try:
            wind = wind_from_meta(traj.meta.get("wind"), f"--plan {args.plan}: meta 'wind'")
        except ValueError as exc:
            return refuse(NAME, exc)
        veh = load_vehicle(vehicle, rotors=rotors, drag=drag)
        n_out = int(traj.duration / args.dt)
        try:
            res = _simulate(args, veh, traj, dt=args.dt, method=args.method, rtol=args.rtol, atol=args.atol,
                            wind=wind, progress=_progress_printer(args.quiet or args.json, n_out))
        except ValueError as exc:  # a trajectory of another vehicle, a bad argument
            return refuse(NAME, f"--plan {args.plan}: {exc}")
    else:
        veh = load_vehicle(args.vehicle, rotors=args.rotors, drag=not args.no_drag)
        try:
            held = held_inputs(veh, speeds=args.speeds, trim_speed=args.trim, climb=args.climb)
        except ValueError as exc:
            option = f"--trim {args.trim:g}" if args.trim is not None else "--speeds"
            return refuse(NAME, f"{option}: {exc}")
        for w in held.warnings:
            warn(NAME, w)
        n_out = int(args.duration / args.dt)
        try:
            res = _simulate(args, veh, args.duration, q0=held.q0, v0=held.v0, speeds=held.speeds,
                            torques=held.torques, dt=args.dt, method=args.method, rtol=args.rtol,
                            atol=args.atol, progress=_progress_printer(args.quiet or args.json, n_out))
        except ValueError as exc:  # the library's own argument checks
            return refuse(NAME, str(exc))
        res = res.with_violations(held.violations)
    files = _output_files(args)
    if args.csv:
        res.to_csv(args.csv)
    if args.npz:
        res.to_npz(args.npz)
    if args.plot:
        files["plot"] = str(plot_simulation(res, args.plot, vehicle=veh))
    if args.html:
        from ..viewer import Flight, ViewerError, write_html

        flights = ([Flight(traj, "plan")] if traj is not None else []) + [Flight(res.trajectory, "simulation")]
        try:
            write_html(args.html, veh, flights, title=f"mavpin simulate {veh.name}")
        except ViewerError as exc:
            return refuse(NAME, f"--html {args.html}: {exc}")
    s = res.summary()
    if traj is not None:
        s["plan"] = {"file": str(args.plan), "final_difference": plan_difference(traj, res.q[-1], res.v[-1])}
    if args.json:
        s["files"] = files
        print(json.dumps(s, indent=2))
    else:
        _print_summary(s)
        if traj is not None:
            _print_plan_difference(s["plan"]["final_difference"], str(args.plan))
        for option, path in files.items():
            print(f"{'wrote ' + option:<18}{path}")
    return 0 if res.success else 1
