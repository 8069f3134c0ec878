"""``mavpin simulate``: integrate a vehicle's dynamics from the command line.

    mavpin simulate VEHICLE [--duration T] [--dt DT] [--method rk4|adaptive]
                            [--hover | --speeds W1 W2 ... | --trim V [--climb GAMMA]]
                            [--csv FILE] [--npz FILE]
                            [--plot FILE.png|.svg] [--json]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HELP = """\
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
Exit code 0 for success, 1 for a failed or limit-breaking run, 2 for bad arguments.
At most 1,000,000 output times (duration/dt) per run."""


def positive_number(unit: str):
    """argparse ``type=``: a finite number > 0 (the message names the value and the unit)."""
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number; give a finite number > 0 [{unit}]")
        if not (math.isfinite(x) and x > 0):
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number > 0 [{unit}]")
        return x
    return parse


def finite_number(unit: str):
    """argparse ``type=``: a finite number."""
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number [{unit}]")
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number [{unit}]")
        return x
    return parse


def climb_angle(text: str) -> float:
    """argparse ``type=``: a climb angle [rad] in (−π/2, π/2) (a path can not be vertical)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; give the climb angle in rad")
    if not (math.isfinite(x) and abs(x) < math.pi / 2):
        hint = (f"; {text} rad is {math.degrees(x):.4g} deg: for {text} deg write "
                f"{math.radians(x):.6g}" if math.isfinite(x) and abs(x) < 90 else "")
        raise argparse.ArgumentTypeError(
            f"{text}: the climb angle of the flight path is in radians and must be strictly between "
            f"-pi/2 and pi/2 (-1.5708 .. 1.5708 rad, i.e. less than 90 deg up or down){hint}")
    return x


def output_path_error(option: str, path: str, suffixes=None) -> str | None:
    """Why ``path`` cannot be written by ``option`` (``None`` if it can), checked before any work:
    the folder must exist and take a new file, the path must not be a folder, and its suffix must
    be one of ``suffixes`` (if given). Probes by creating the file (removed again if it was new)."""
    p = Path(path)
    where = f"{option} {path}"
    if suffixes is not None and p.suffix.lower() not in suffixes:
        return f"{where}: unsupported file type {p.suffix or '(none)'!r}; use one of {', '.join(sorted(suffixes))}"
    if p.is_dir():
        return f"{where}: is a directory; give a file name"
    folder = p.parent
    if not folder.is_dir():
        return f"{where}: the folder {str(folder)!r} does not exist; create it first or choose another path"
    existed = p.exists()
    try:
        with open(p, "a"):
            pass
    except OSError as exc:
        return f"{where}: cannot write this file ({exc.strerror or exc}); choose a writable folder"
    if not existed:
        p.unlink(missing_ok=True)
    return None


def _output_files(args) -> dict[str, str]:
    """The files this run will write, by option (``.npz`` appended as ``numpy.savez`` does)."""
    files = {}
    if args.csv:
        files["csv"] = args.csv
    if args.npz:
        files["npz"] = args.npz if args.npz.endswith(".npz") else args.npz + ".npz"
    if args.plot:
        files["plot"] = args.plot
    return files


def _plot_suffixes() -> set[str] | None:
    """File types matplotlib can write, or ``None`` if matplotlib is not installed."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ModuleNotFoundError:
        return None
    return {"." + k for k in FigureCanvasBase.get_supported_filetypes()}


def add_simulate_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mavpin simulate`` (called by :mod:`mavpin.cli`)."""
    parser.description = HELP
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", help="bundled vehicle name (see 'mavpin list') or path to .urdf/.toml")
    parser.add_argument("--duration", type=positive_number("s"), default=10.0, metavar="T",
                        help="simulated time [s], > 0 (default 10)")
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
    parser.add_argument("--rotors", choices=["bodies", "lumped", "ignored"], default="bodies",
                        help="rotor model (thesis Table 3.1; default bodies)")
    parser.add_argument("--no-drag", action="store_true", help="ignore wings and body drag")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--hover", action="store_true", help="hold the hover rotor speeds (default)")
    group.add_argument("--speeds", type=finite_number("rad/s"), nargs="+", metavar="W",
                       help="constant rotor speeds [rad/s], one per rotor")
    group.add_argument("--trim", type=airspeed, metavar="V",
                       help="start at the steady-flight trim of airspeed V [m/s] along world x "
                            "('mavpin trim') and hold its inputs; the drift is then the distance "
                            "from the trim's straight path")
    parser.add_argument("--climb", type=climb_angle, default=0.0, metavar="GAMMA",
                        help="with --trim: climb angle of the path [rad], in (-pi/2, pi/2) (default 0)")
    parser.add_argument("--csv", metavar="FILE", help="write the trajectory as CSV")
    parser.add_argument("--npz", metavar="FILE", help="write all arrays as NumPy .npz")
    parser.add_argument("--plot", metavar="FILE", help="plot position, attitude, speeds (.png or .svg)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def airspeed(text: str) -> float:
    """argparse ``type=``: an airspeed [m/s], finite and >= 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; give the airspeed in m/s (>= 0)")
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"{text}: the airspeed must be a finite number >= 0 [m/s] "
                                         "(0: hover; the flight is along world x, so no negative speed)")
    return x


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


def _plot(res, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for i, lab in enumerate("xyz"):
        ax[0].plot(res.t, res.position[:, i], label=lab)
    ax[0].set_ylabel("position of {b} in {s} [m]")
    ax[0].legend()
    ax[1].plot(res.t, res.attitude_error(), label="attitude change")
    ax[1].plot(res.t, np.linalg.norm(res.v[:, 3:6], axis=1), label="|angular rate|")
    ax[1].set_ylabel("[rad], [rad/s]")
    ax[1].legend()
    for i in range(res.rotor_speeds.shape[1]):
        ax[2].plot(res.t, res.rotor_speeds[:, i], label=res.actuator_names[i])
    ax[2].set_ylabel("rotor speed [rad/s]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize="small")
    fig.suptitle(f"{res.vehicle}: {res.method}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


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


def _check_arguments(args) -> str | None:
    """What is wrong with the arguments (before the vehicle is loaded), or ``None``."""
    from .simulation import output_count

    if args.climb != 0.0 and args.trim is None:
        return f"--climb {args.climb:g}: only meaningful with --trim V"
    try:
        output_count(args.duration, args.dt)
    except ValueError as exc:
        return f"--duration/--dt: {exc}"
    suffixes = None
    if args.plot:
        suffixes = _plot_suffixes()
        if suffixes is None:
            return (f"--plot {args.plot}: plotting needs matplotlib, which is not installed "
                    "(pip install 'mavpin[plot]')")
    for option, path in (("--csv", args.csv), ("--npz", _output_files(args).get("npz")),
                         ("--plot", args.plot)):
        if path:
            err = output_path_error(option, path, suffixes if option == "--plot" else None)
            if err:
                return err
    return None


def run_simulate(args) -> int:
    """Run ``mavpin simulate``; returns the exit code (1 if the run failed or broke a limit,
    2 for bad arguments)."""
    from . import load_vehicle
    from .simulation import holding_torques, simulate, state_with_rotor_speeds
    from .wrenches import hover

    err = _check_arguments(args)
    if err:
        print(f"mavpin simulate: error: {err}", file=sys.stderr)
        return 2
    veh = load_vehicle(args.vehicle, rotors=args.rotors, drag=not args.no_drag)
    intended = []  # violations only the command knows: the state it means to hold
    if args.trim is not None:
        from .steady_flight import trim

        tr = trim(veh, args.trim, args.climb)
        if not tr.success:
            print(f"mavpin simulate: error: --trim {args.trim:g}: {tr.message}", file=sys.stderr)
            return 2
        if not tr.feasible:
            print(f"mavpin simulate: warning: the trim breaks limits: {tr.message}", file=sys.stderr)
        ic = tr.initial_condition()
        q0, v0, om, tau = ic["q0"], ic["v0"], ic["speeds"], ic["torques"]
    elif args.speeds is not None:
        speeds = np.array(args.speeds, dtype=float)
    else:
        h = hover(veh)
        if not h.feasible:
            print(f"mavpin simulate: warning: {h.message}; using the closest speeds", file=sys.stderr)
            intended.append(f"hover not held: {h.message}; the rotors run at the closest speeds "
                            "within their limits and the vehicle does not hover")
        speeds = h.speeds
    if args.trim is None:
        try:
            q0, v0, om = state_with_rotor_speeds(veh, speeds)
        except ValueError as exc:
            print(f"mavpin simulate: error: --speeds: {exc}", file=sys.stderr)
            return 2
        tau = holding_torques(veh, q0, v0, om)
    n_out = int(args.duration / args.dt)
    try:
        res = simulate(veh, args.duration, q0=q0, v0=v0, speeds=om, torques=tau, dt=args.dt,
                       method=args.method, rtol=args.rtol, atol=args.atol,
                       progress=_progress_printer(args.quiet or args.json, n_out))
    except ValueError as exc:  # the library's own argument checks
        print(f"mavpin simulate: error: {exc}", file=sys.stderr)
        return 2
    res = res.with_violations(intended)
    files = _output_files(args)
    if args.csv:
        res.to_csv(args.csv)
    if args.npz:
        res.to_npz(args.npz)
    if args.plot:
        _plot(res, args.plot)
    s = res.summary()
    if args.json:
        s["files"] = files
        print(json.dumps(s, indent=2))
    else:
        _print_summary(s)
        for option, path in files.items():
            print(f"{'wrote ' + option:<18}{path}")
    return 0 if res.success else 1


__all__ = ["add_simulate_arguments", "run_simulate", "HELP", "positive_number", "finite_number",
           "airspeed", "climb_angle", "output_path_error"]
