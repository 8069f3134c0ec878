"""``mavpin view VEHICLE [--html FILE] [--rotors MODE] [--trajectory FILE.npz ...]``: the vehicle
(and trajectories) in one self-contained, offline HTML page (:mod:`mavpin.viewer`)."""
from __future__ import annotations

import argparse

from .common import (FRAMES_EPILOG, add_rotor_model_argument, add_vehicle_argument,
                     output_path_error, positive_number, refuse)

NAME = "view"
HELP = "the vehicle (and trajectories) in 3-D, one self-contained offline HTML page"
DESCRIPTION = """Write one self-contained HTML page (no network request of any kind; open it in any
browser with WebGL) with the vehicle: its URDF visuals or generated shapes (arms, rotor discs,
wings as plates), an arc arrow per rotor in the sense it turns at positive speed, thrust arrows
(length: rotor thrust over the hover share m g / n, scale printed in the page), body axes {b}
(x red, y green, z blue), the centre of mass (magenta). Lengths in m, world frame {s} z up.
Without --trajectory the vehicle stands at its neutral configuration with its hover thrust;
with trajectories (mavpin.trajectory .npz files, e.g. 'mavpin simulate --npz' or 'mavpin plan
--npz') it flies them all in one scene with paths and trails, play/pause and a time slider [s].
The page is at most 5 MiB; a trajectory of more than 1500 samples is shown at 1500 uniform times."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = FRAMES_EPILOG
    add_vehicle_argument(parser)
    add_rotor_model_argument(parser)
    parser.add_argument("--html", metavar="FILE", default=None,
                        help="the page to write (default: VEHICLE_NAME.html in the current folder)")
    parser.add_argument("--trajectory", metavar="FILE.npz", nargs="+", default=[],
                        help="trajectory files (mavpin.trajectory .npz) to fly in the page")
    parser.add_argument("--title", default=None, help="page title (default: the vehicle name)")
    parser.add_argument("--vehicle-scale", type=positive_number("1"), default=None, metavar="S",
                        help="draw the vehicle S times its size about its body origin, paths true to "
                             "scale (default: 1 alone; with trajectories, its span 2.5 %% of the scene)")


def run(args) -> int:
    """0 page written, 2 refused input."""
    from pathlib import Path

    from .. import load_vehicle
    from ..trajectory import Trajectory, TrajectoryFileError
    from ..viewer import ViewerError, write_html

    if args.vehicle_scale is not None and args.vehicle_scale > 1000:
        return refuse(NAME, f"--vehicle-scale {args.vehicle_scale:g}: must be at most 1000 (a factor, 1 = true size)")
    if args.html is not None:
        err = output_path_error("--html", args.html, {".html", ".htm"})
        if err:
            return refuse(NAME, err)
    flights = []
    for path in args.trajectory:
        try:
            flights.append((Trajectory.from_npz(path), Path(path).stem))
        except TrajectoryFileError as exc:
            return refuse(NAME, f"--trajectory: {exc}")
        except OSError as exc:
            return refuse(NAME, f"--trajectory {path}: cannot read it ({exc.strerror or exc}); "
                                "give a trajectory .npz file")
    veh = load_vehicle(args.vehicle, rotors=args.rotors)
    html = args.html or f"{veh.name}.html"
    if args.html is None:
        err = output_path_error("--html", html, {".html"})
        if err:
            return refuse(NAME, err)
    from ..viewer import flights_from

    try:
        path = write_html(html, veh, flights_from([t for t, _ in flights], [lab for _, lab in flights]),
                          title=args.title, vehicle_scale=args.vehicle_scale)
    except ViewerError as exc:
        return refuse(NAME, f"--html {html}: {exc}")
    except ValueError as exc:  # a trajectory of another vehicle
        return refuse(NAME, f"--trajectory: {exc}")
    print(f"wrote {path}")
    return 0
