"""The ``mavpin`` command line.

Sub-commands: ``list``, ``info``, ``check``, ``simulate``, ``trim``, ``plan``, ``reproduce``.
Units are SI throughout (m, kg, s, rad, N, N·m, V); spatial quantities are stated in the body
frame {b} of the vehicle (the URDF root link) unless a help text says otherwise.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

FRAMES_EPILOG = (
    "Frames: {s} world (z up, gravity along -z); {b} body = URDF root link frame. "
    "Twists are (angular, linear), wrenches (moment, force) in the thesis ordering; "
    "rotor speeds in rad/s about each rotor's axis. See docs/conventions.md."
)


def _vehicle_summary(name: str, rotors: str) -> dict:
    from . import load_vehicle
    from .wrenches import allocation_matrix, hover, rotor_poses_in_body
    import pinocchio as pin

    veh = load_vehicle(name, rotors=rotors)
    model = veh.model
    data = model.createData()
    q0 = veh.neutral()
    pin.ccrba(model, data, q0, np.zeros(model.nv))
    com = pin.centerOfMass(model, data, q0)
    # inertia of the whole vehicle about its centre of mass, axes of {b}
    Ig = data.Ig
    A = allocation_matrix(veh)
    hv = hover(veh)
    rotor_rows = []
    for r, bMri, w in zip(veh.rotors, rotor_poses_in_body(veh), hv.speeds):
        rotor_rows.append({
            "name": r.name, "kind": r.kind, "link": r.link_name, "joint": r.joint_name,
            "position_b": bMri.translation.round(6).tolist(),
            "axis_b": (bMri.rotation @ r.axis).round(6).tolist(),
            "spin": r.spin, "k_thrust": r.k_thrust.tolist(), "k_drag": r.k_drag.tolist(),
            "speed_min": r.speed_min, "speed_max": r.speed_max,
            "hover_speed": float(w), "motor": None if r.motor is None else {
                "resistance": r.motor.resistance, "torque_constant": r.motor.torque_constant},
        })
    return {
        "name": veh.name, "source": str(veh.source), "urdf": str(veh.urdf_path),
        "rotor_mode": veh.rotor_mode, "mass": veh.mass,
        "com_b": np.asarray(com).round(9).tolist(),
        "inertia_com": np.asarray(Ig.inertia).round(9).tolist(),
        "nq": model.nq, "nv": model.nv,
        "joints": [{"name": j.name, "role": j.role, "lower": j.lower, "upper": j.upper}
                   for j in veh.joints],
        "rotors": rotor_rows,
        "wings": [{"name": w.name, "link": w.link_name, "area": w.area, "chord": w.chord,
                   "span": w.span} for w in veh.wings],
        "allocation": {"rank": hv.rank, "condition_number": hv.condition_number,
                       "matrix_b": A.tolist()},
        "hover": {"feasible": hv.feasible, "message": hv.message, "speeds": hv.speeds.tolist(),
                  "residual": hv.residual},
    }


def _print_info(s: dict) -> None:
    print(f"vehicle   {s['name']}  ({s['source']})")
    print(f"rotors    {len(s['rotors'])} ({s['rotor_mode']} mode);  nq = {s['nq']}, nv = {s['nv']}")
    print(f"mass      {s['mass']:.6g} kg;  centre of mass in {{b}}: {s['com_b']} m")
    I = np.array(s["inertia_com"])
    print("inertia   about the centre of mass, axes of {b} [kg m^2]:")
    for row in I:
        print("            " + "  ".join(f"{x + 0.0:11.4e}" for x in row))
    if s["joints"]:
        print("joints    " + ", ".join(f"{j['name']} ({j['role']})" for j in s["joints"]))
    print()
    hdr = f"{'rotor':<14}{'kind':<6}{'position in {b} [m]':<28}{'axis in {b}':<24}{'spin':>5}" \
          f"{'k_thrust':>11}{'k_drag':>11}{'max [rad/s]':>12}{'hover [rad/s]':>14}"
    print(hdr)
    print("-" * len(hdr))
    for r in s["rotors"]:
        pos = "(" + ", ".join(f"{x:+.3f}" for x in r["position_b"]) + ")"
        ax = "(" + ", ".join(f"{x:+.3f}" for x in r["axis_b"]) + ")"
        kt = max(r["k_thrust"])
        kd = max(r["k_drag"])
        print(f"{r['name']:<14}{r['kind']:<6}{pos:<28}{ax:<24}{r['spin']:>+5d}{kt:>11.3e}{kd:>11.3e}"
              f"{r['speed_max']:>12.1f}{r['hover_speed']:>14.2f}")
    if s["wings"]:
        print()
        for w in s["wings"]:
            print(f"wing {w['name']}: link {w['link']}, area {w['area']} m^2, chord {w['chord']} m, "
                  f"span {w['span']} m")
    a = s["allocation"]
    print()
    print(f"allocation  rank {a['rank']} of 6, condition number {a['condition_number']:.4g}")
    print(f"hover       {s['hover']['message']}")


def cmd_list(args) -> int:
    from . import list_vehicles

    names = list_vehicles()
    if args.json:
        print(json.dumps(names))
    else:
        for n in names:
            print(n)
    return 0


def cmd_info(args) -> int:
    s = _vehicle_summary(args.vehicle, args.rotors)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        _print_info(s)
    return 0


def _add_optional(sub, name: str, module: str, add: str, run: str, help_text: str) -> None:
    """Sub-commands implemented in other modules; imported only when present."""
    import importlib

    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:  # a capability not built yet says so instead of vanishing
        if exc.name != module:
            raise
        p = sub.add_parser(name, help=f"{help_text} (unavailable: {exc})")
        p.set_defaults(func=lambda a, e=exc: _unavailable(name, e))
        return
    p = sub.add_parser(name, help=help_text, description=help_text, epilog=FRAMES_EPILOG)
    getattr(mod, add)(p)
    p.set_defaults(func=getattr(mod, run))


def _unavailable(name, exc) -> int:
    print(f"mavpin {name}: not available in this installation ({exc})", file=sys.stderr)
    return 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mavpin",
        description="Dynamics and optimal control of multirotor aerial vehicles described in URDF.",
        epilog=FRAMES_EPILOG)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("list", help="list the bundled vehicles")
    p.add_argument("--json", action="store_true", help="print a JSON list")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("info", help="mass, inertia, rotors, allocation and hover of a vehicle",
                       epilog=FRAMES_EPILOG)
    p.add_argument("vehicle", help="bundled vehicle name (see 'mavpin list') or path to .urdf/.toml")
    p.add_argument("--rotors", choices=["bodies", "lumped", "ignored"], default="bodies",
                   help="rotor model (thesis Table 3.1): rotor bodies, locked and lumped into "
                        "their parent, or ignored (default: bodies)")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.set_defaults(func=cmd_info)

    _add_optional(sub, "check", "mavpin.check", "add_check_arguments", "run_check",
                  "compare the closed-form Lie-group dynamics with Pinocchio on random states")
    _add_optional(sub, "simulate", "mavpin.simulate_cli", "add_simulate_arguments", "run_simulate",
                  "integrate the forward dynamics on the Lie group")
    _add_optional(sub, "trim", "mavpin.trim_cli", "add_trim_arguments", "run_trim",
                  "hover or steady (level/climbing) flight trim")
    _add_optional(sub, "plan", "optimal_control.cli_commands", "add_plan_arguments", "run_plan",
                  "plan a minimum-torque (or -energy) trajectory with CasADi/IPOPT")
    _add_optional(sub, "reproduce", "optimal_control.cli_commands", "add_reproduce_arguments",
                  "run_reproduce", "reproduce the thesis's optimal-control experiments")
    return parser


def main(argv: list[str] | None = None) -> int:
    from .description.errors import VehicleFormatError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (VehicleFormatError, FileNotFoundError, KeyError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"mavpin {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
