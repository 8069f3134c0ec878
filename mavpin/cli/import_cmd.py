"""``mavpin import FILE -o VEHICLE.toml|VEHICLE.urdf``: a vehicle from another tool's format
(:mod:`mavpin.importers`; conventions in ``docs/importers.md``)."""
from __future__ import annotations

import argparse
import sys

from .common import FRAMES_EPILOG, output_path_error, refuse

NAME = "import"
HELP = "import a vehicle from gym-pybullet-drones, Gazebo/PX4/RotorS (SDF, URDF, xacro) or eagle_mpc"

FORMAT_HELP = ("source format (default: from the file): pybullet-drones (URDF with <properties kf= km= ...>), "
               "sdf (SDF model with libgazebo_motor_model.so plugins), gazebo-urdf (URDF with "
               "<gazebo><plugin ...motor_model.so>), xacro (RotorS-style .xacro, expanded by mavpin), "
               "eagle-mpc (platform .yaml; needs --urdf)")


def _xacro_arg(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: write NAME=VALUE, e.g. namespace=firefly")
    return name, value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..importers import FORMATS
    from ..importers.pybullet_drones import MODELS

    parser.add_argument("file", help="the file to import (.urdf, .sdf, .xacro, .yaml)")
    parser.add_argument("-o", "--output", required=True, metavar="VEHICLE",
                        help="output: VEHICLE.toml (a sidecar naming the source URDF, or a generated "
                             "VEHICLE.urdf written beside it) or VEHICLE.urdf (URDF with mavpin elements)")
    parser.add_argument("--format", choices=FORMATS, help=FORMAT_HELP)
    parser.add_argument("--urdf", metavar="FILE",
                        help="eagle-mpc only: the vehicle's URDF (mass, inertia, base_link_name), a path "
                             "or erd:<path> inside example-robot-data")
    parser.add_argument("--drone-model", choices=MODELS,
                        help="pybullet-drones only: the DroneModel whose spin directions apply (default: "
                             "the file name, else cf2x; racer reverses them)")
    parser.add_argument("--xacro-arg", action="append", type=_xacro_arg, default=[], metavar="NAME=VALUE",
                        help="xacro only: value of $(arg NAME), e.g. namespace=firefly (repeatable)")
    parser.epilog = (FRAMES_EPILOG + " Units: the output is SI (m, kg, s, rad; k_thrust N s^2/rad^2, k_drag N m s^2/rad^2, "
                     "speeds rad/s); source units are converted (gym-pybullet-drones kf, km per RPM^2). "
                     "Rotor poses are in the frame of the link they are on (URDF convention, "
                     "R = Rz Ry Rx). What the source lacks is listed, never invented. "
                     "See docs/importers.md.")


def run(args) -> int:
    from ..description.errors import VehicleFormatError
    from ..importers import import_vehicle
    from ..summary import vehicle_summary

    problem = output_path_error("-o", args.output, {".toml", ".urdf"})
    if problem:
        return refuse(NAME, problem)
    options = {}
    if args.urdf is not None:
        options["urdf"] = args.urdf
    if args.drone_model is not None:
        options["drone_model"] = args.drone_model
    if args.xacro_arg:
        if args.format not in (None, "xacro") and not args.file.endswith(".xacro"):
            return refuse(NAME, "--xacro-arg is for xacro files only")
        options["xacro_args"] = dict(args.xacro_arg)
    try:
        imp, files = import_vehicle(args.file, args.output, args.format, **options)
    except VehicleFormatError as exc:
        return refuse(NAME, exc)
    for line in imp.report.lines():
        print(line)
    from .. import load_vehicle
    s = vehicle_summary(load_vehicle(files[-1]))
    print(f"loaded: {s['name']}, {len(s['rotors'])} rotors, mass {s['mass']:.6g} kg, "
          f"allocation rank {s['allocation']['rank']}, {s['hover']['message']}")
    for f in files:
        print(f"wrote {f}")
    sys.stdout.flush()
    return 0
