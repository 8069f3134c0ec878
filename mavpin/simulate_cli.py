"""``mavpin simulate``: integrate a vehicle's dynamics from the command line.

    mavpin simulate VEHICLE [--duration T] [--dt DT] [--method rk4|adaptive]
                            [--hover | --speeds W1 W2 ... | --trim V [--climb GAMMA]]
                            [--csv FILE] [--npz FILE]
                            [--plot FILE.png|.svg] [--json]
"""
from __future__ import annotations

import argparse
import json
import sys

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
power per actuator."""


def add_simulate_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mavpin simulate`` (called by :mod:`mavpin.cli`)."""
    parser.description = HELP
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("vehicle", help="bundled vehicle name (see 'mavpin list') or path to .urdf/.toml")
    parser.add_argument("--duration", type=float, default=10.0, metavar="T",
                        help="simulated time [s] (default 10)")
    parser.add_argument("--dt", type=float, default=0.01, metavar="DT",
                        help="RK4 step, and output interval of the adaptive method [s] (default 0.01)")
    parser.add_argument("--method", choices=["rk4", "adaptive"], default="rk4",
                        help="fixed-step RK4 on the Lie group, or adaptive Dormand-Prince 5(4) "
                             "(default rk4)")
    parser.add_argument("--rtol", type=float, default=1e-8,
                        help="adaptive: relative tolerance per step on the state's tangent "
                             "components (default 1e-8)")
    parser.add_argument("--atol", type=float, default=1e-10,
                        help="adaptive: absolute tolerance per step, in the SI unit of each tangent "
                             "component: m, rad, m/s, rad/s (default 1e-10)")
    parser.add_argument("--rotors", choices=["bodies", "lumped", "ignored"], default="bodies",
                        help="rotor model (thesis Table 3.1; default bodies)")
    parser.add_argument("--no-drag", action="store_true", help="ignore wings and body drag")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--hover", action="store_true", help="hold the hover rotor speeds (default)")
    group.add_argument("--speeds", type=float, nargs="+", metavar="W",
                       help="constant rotor speeds [rad/s], one per rotor")
    group.add_argument("--trim", type=float, metavar="V",
                       help="start at the steady-flight trim of airspeed V [m/s] along world x "
                            "('mavpin trim') and hold its inputs; the drift is then the distance "
                            "from the trim's straight path")
    parser.add_argument("--climb", type=float, default=0.0, metavar="GAMMA",
                        help="with --trim: climb angle of the path [rad] (default 0)")
    parser.add_argument("--csv", metavar="FILE", help="write the trajectory as CSV")
    parser.add_argument("--npz", metavar="FILE", help="write all arrays as NumPy .npz")
    parser.add_argument("--plot", metavar="FILE", help="plot position, attitude, speeds (.png or .svg)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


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


def run_simulate(args) -> int:
    """Run ``mavpin simulate``; returns the exit code (1 if the run failed)."""
    from . import load_vehicle
    from .simulation import holding_torques, simulate, state_with_rotor_speeds
    from .wrenches import hover

    veh = load_vehicle(args.vehicle, rotors=args.rotors, drag=not args.no_drag)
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
        speeds = h.speeds
    if args.trim is None:
        try:
            q0, v0, om = state_with_rotor_speeds(veh, speeds)
        except ValueError as exc:
            print(f"mavpin simulate: error: --speeds: {exc}", file=sys.stderr)
            return 2
        tau = holding_torques(veh, q0, v0, om)
    n_out = int(args.duration / args.dt) if args.dt > 0 else 0
    res = simulate(veh, args.duration, q0=q0, v0=v0, speeds=om, torques=tau, dt=args.dt,
                   method=args.method, rtol=args.rtol, atol=args.atol,
                   progress=_progress_printer(args.quiet or args.json, n_out))
    if args.csv:
        res.to_csv(args.csv)
    if args.npz:
        res.to_npz(args.npz)
    if args.plot:
        _plot(res, args.plot)
    s = res.summary()
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        _print_summary(s)
    return 0 if res.success else 1


__all__ = ["add_simulate_arguments", "run_simulate", "HELP"]
