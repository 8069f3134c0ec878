"""``mavpin check VEHICLE``: the closed form against Pinocchio (:func:`mavpin.check.check_vehicle`)."""
from __future__ import annotations

import argparse
import json

from ..check import ATOL, RTOL
from .common import (add_json_argument, add_rotor_model_argument, add_vehicle_argument,
                     positive_integer)

NAME = "check"
HELP = "compare the closed-form Lie-group dynamics with Pinocchio on random states"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_vehicle_argument(parser)
    parser.add_argument("--samples", type=positive_integer, default=100,
                        help="random states, >= 1 (default 100)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_rotor_model_argument(parser)
    parser.add_argument("--no-drag", action="store_true",
                        help="load without wing aerodynamics and body drag (rotor wrenches only)")
    parser.add_argument("--rtol", type=float, default=RTOL,
                        help=f"relative tolerance (default {RTOL:g})")
    parser.add_argument("--atol", type=float, default=ATOL,
                        help=f"absolute tolerance, in the SI unit of each family: m/s^2, rad/s^2, "
                             f"N, N*m, V (default {ATOL:g})")
    parser.add_argument("--backend", choices=["numpy", "casadi", "both"], default="both",
                        help="closed-form backend(s) to check (default both)")
    parser.add_argument("--perturb", type=float, default=None, metavar="REL",
                        help="scale the closed form's body inertia by 1+REL (to see the check fail)")
    add_json_argument(parser, "the report")


def run(args) -> int:
    """0 if every family is within tolerance, 1 otherwise."""
    from .. import load_vehicle
    from ..check import check_vehicle

    vehicle = load_vehicle(args.vehicle, rotors=args.rotors, drag=not args.no_drag)
    backends = ("numpy", "casadi") if args.backend == "both" else (args.backend,)
    report = check_vehicle(vehicle, args.samples, args.seed, rtol=args.rtol, atol=args.atol,
                           perturb=args.perturb, backends=backends)
    print(json.dumps(report.as_dict(), indent=2) if args.json else report.table())
    return 0 if report.passed else 1
