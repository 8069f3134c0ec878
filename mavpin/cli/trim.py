"""``mavpin trim VEHICLE [--speed V] [--climb GAMMA] [--json]``: hover or steady-flight trim
(:func:`mavpin.steady_flight.trim`)."""
from __future__ import annotations

import argparse
import json

import numpy as np

from .common import (add_json_argument, add_rotor_model_argument, add_vehicle_argument, airspeed,
                     climb_angle, refuse)

NAME = "trim"
HELP = "hover or steady (level/climbing) flight trim"
DESCRIPTION = """\
Finds the steady straight flight of a vehicle: constant velocity V along world x tilted up by
the climb angle GAMMA (v_s = V (cos GAMMA, 0, sin GAMMA) in the world frame {s}, z up, calm
air), zero angular velocity, rotors at constant speed, tilt/wing joints at rest. V = 0 is the
hover (mavpin.wrenches.hover). For V > 0 CasADi/IPOPT finds roll, pitch (R_sb = Rot(y, pitch)
Rot(x, roll); a positive pitch lowers the nose), rotor speeds [rad/s] and joint angles [rad]
with zero body acceleration (closed-form dynamics with wing aerodynamics), within rotor, joint
and motor limits, minimising the rotors' shaft power sum(Q w) [W] (Q the rotor torque: k_d w^2
for a static rotor, from the airflow for a momentum or table rotor, docs/aerodynamics.md; the
power is printed with its split into axial, induced and profile parts). The trim is re-checked with the
Pinocchio dynamics: success needs IPOPT to converge and a residual acceleration <= 1e-8.
The body angle of attack is atan2(-v_z, v_x) of the velocity in {b} (x forward, z up).
Rotor joints: a rotor's speed is bounded by its joint's <limit velocity> as well as by its
speed limits, and a rotor on a revolute joint whose range is less than one turn cannot spin
(reported as a violation). Without a trim (success false) the JSON has null for every figure of
the trim (attitude, speeds, power, power saved, ...). Exit code 0 for a trim within all limits,
1 otherwise, 2 for bad arguments."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    add_vehicle_argument(parser)
    parser.add_argument("--speed", type=airspeed, default=0.0, metavar="V",
                        help="airspeed along the flight path [m/s], >= 0 (default 0: hover)")
    parser.add_argument("--climb", type=climb_angle, default=0.0, metavar="GAMMA",
                        help="climb angle of the flight path [rad], in (-pi/2, pi/2) "
                             "(default 0: level)")
    add_rotor_model_argument(parser)
    parser.add_argument("--no-limits", action="store_true",
                        help="leave motor voltage/current and joint effort limits out of the "
                             "solve (they are still checked and reported)")
    add_json_argument(parser, "the result")


def _print(r) -> None:
    print(f"vehicle          {r.vehicle}")
    print(f"flight           speed {r.speed:g} m/s, climb {r.climb:g} rad "
          f"({np.degrees(r.climb):.3f} deg), along world x")
    print(f"result           {'trim found' if r.success else 'NO TRIM'}"
          f"{'' if not r.success else (', within limits' if r.feasible else ', OUTSIDE LIMITS')}")
    print(f"                 {r.message}")
    if not r.success:
        print(f"hover power      {r.hover_power:.4f} W (rotor shaft power, sum k_d w^3 in still air)")
        return
    print(f"attitude         roll {r.roll:+.6f} rad ({np.degrees(r.roll):+.4f} deg), "
          f"pitch {r.pitch:+.6f} rad ({np.degrees(r.pitch):+.4f} deg)")
    print(f"angle of attack  {r.angle_of_attack:+.6f} rad ({np.degrees(r.angle_of_attack):+.4f} deg) of {{b}}")
    for name, a in r.joint_angles.items():
        print(f"joint            {name}: {a:+.6f} rad ({np.degrees(a):+.4f} deg)")
    print("rotor speeds     " + "  ".join(f"{w:.3f}" for w in r.rotor_speeds) + " rad/s")
    print(f"rotor power      {r.power:.4f} W (shaft power, sum of rotor torque x speed); hover "
          f"{r.hover_power:.4f} W; saved {100 * r.power_saved:+.2f} %")
    b = r.power_breakdown or {}
    parts = [f"{k} {b[k]:.4f}" for k in ("axial", "induced", "profile", "static") if abs(b.get(k, 0.0)) > 0]
    if parts:
        print("  breakdown      " + ", ".join(parts) + " W (axial = thrust x axial speed; induced, "
              "profile: momentum rotors; static: k_d w^3 of rotors without an airflow model)")
    if r.electrical_power is not None:
        print(f"electrical power {r.electrical_power:.4f} W (sum u i of the rotor motors, eq. 3.1.22)")
    if r.voltages:
        print("motor voltages   " + "  ".join(f"{k} {u:.4f}" for k, u in r.voltages.items()) + " V")
    print(f"residual         {r.residual:.3e} (max |a| of the Pinocchio dynamics, m/s^2 | rad/s^2)")


def run(args) -> int:
    """0 for a trim within all limits, 1 otherwise, 2 for bad arguments."""
    from .. import load_vehicle
    from ..steady_flight import trim

    veh = load_vehicle(args.vehicle, rotors=args.rotors)
    try:
        r = trim(veh, args.speed, args.climb, limits=not args.no_limits)
    except ValueError as exc:
        return refuse(NAME, str(exc))
    if args.json:
        print(json.dumps(r.as_dict(), indent=2))
    else:
        _print(r)
    return 0 if r.feasible else 1
