"""What every ``mavpin`` command shares: argument types, the vehicle and rotor-model arguments,
the output-path check, the ``--json`` rule, the frames epilog and the one-line error.

Argument types (argparse ``type=``) refuse a bad value with a message naming the value and its
unit; argparse then prints ``mavpin CMD: error: argument --X: …`` and exits with code 2.

The ``--json`` rule: with ``--json`` a command prints exactly one JSON document on stdout and
nothing else there; progress, warnings, summaries and "wrote FILE" lines go to stderr (or into
the JSON document).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

FRAMES_EPILOG = (
    "Frames: {s} world (z up, gravity along -z); {b} body = URDF root link frame. "
    "Twists are (angular, linear), wrenches (moment, force) in the thesis ordering; "
    "rotor speeds in rad/s about each rotor's axis. See docs/conventions.md."
)
VEHICLE_HELP = "bundled vehicle name (see 'mavpin list') or path to .urdf/.toml"
ROTOR_MODES = ("bodies", "lumped", "ignored")


def add_vehicle_argument(parser: argparse.ArgumentParser) -> None:
    """The positional ``vehicle``: a bundled name or a ``.urdf``/``.toml`` path."""
    parser.add_argument("vehicle", help=VEHICLE_HELP)


def add_rotor_model_argument(parser: argparse.ArgumentParser) -> None:
    """``--rotors bodies|lumped|ignored`` (thesis Table 3.1), default ``bodies``."""
    parser.add_argument("--rotors", choices=ROTOR_MODES, default="bodies",
                        help="rotor model (thesis Table 3.1): rotor bodies, locked and lumped into "
                             "their parent, or ignored (default: bodies)")


def add_json_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """``--json``: print ``what`` as the only output on stdout (the module's ``--json`` rule)."""
    parser.add_argument("--json", action="store_true",
                        help=f"print {what} as JSON on stdout, and nothing else there "
                             "(messages go to stderr)")


MESSAGE_LIMIT = 2000
"""Longest message [characters] :func:`refuse` and :func:`warn` print (the rest is cut, marked)."""


def one_line(message) -> str:
    """``message`` as one printable line: line breaks joined by ``"; "``, control characters
    escaped (:func:`mavpin.description.errors.printable`), at most :data:`MESSAGE_LIMIT` characters."""
    from ..description.errors import printable

    text = printable("; ".join(part.strip() for part in str(message).splitlines() if part.strip()))
    return text if len(text) <= MESSAGE_LIMIT else text[:MESSAGE_LIMIT - 3] + "..."


def refuse(command: str, message) -> int:
    """Print ``mavpin COMMAND: error: MESSAGE`` (:func:`one_line`, stderr) and return exit code 2."""
    print(f"mavpin {command}: error: {one_line(message)}", file=sys.stderr)
    return 2


def warn(command: str, message) -> None:
    """Print ``mavpin COMMAND: warning: MESSAGE`` (:func:`one_line`, stderr)."""
    print(f"mavpin {command}: warning: {one_line(message)}", file=sys.stderr)


def _parse(text: str, convert, expected: str):
    """``convert(text)``, or an ``ArgumentTypeError`` "'TEXT' is not EXPECTED"."""
    try:
        return convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {expected}") from None


def positive_number(unit: str):
    """argparse ``type=``: a finite number > 0 (the message names the value and the unit)."""
    def parse(text: str) -> float:
        x = _parse(text, float, f"a number; give a finite number > 0 [{unit}]")
        if not (math.isfinite(x) and x > 0):
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number > 0 [{unit}]")
        return x
    return parse


def finite_number(unit: str):
    """argparse ``type=``: a finite number."""
    def parse(text: str) -> float:
        x = _parse(text, float, f"a number [{unit}]")
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number [{unit}]")
        return x
    return parse


def positive_integer(text: str) -> int:
    """argparse ``type=``: an integer >= 1 (a count)."""
    n = _parse(text, int, "an integer; give a whole number >= 1")
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text}: must be at least 1")
    return n


def airspeed(text: str) -> float:
    """argparse ``type=``: an airspeed [m/s], finite and >= 0."""
    x = _parse(text, float, "a number; give the airspeed in m/s (>= 0)")
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"{text}: the airspeed must be a finite number >= 0 [m/s] "
                                         "(0: hover; the flight is along world x, so no negative speed)")
    return x


def climb_angle(text: str) -> float:
    """argparse ``type=``: a climb angle [rad] in (−π/2, π/2) (a path can not be vertical)."""
    x = _parse(text, float, "a number; give the climb angle in rad")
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
    p = Path(path).expanduser()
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


def plan_vehicle(meta: dict) -> str | None:
    """The vehicle a trajectory file names: its ``vehicle_file`` when that file exists, else its
    bundled ``vehicle`` name (the Table 4.1 plant of the planner is ``phantom2``)."""
    from ..description import list_vehicles

    path = meta.get("vehicle_file")
    if isinstance(path, str) and path and Path(path).is_file():
        return path
    name = meta.get("vehicle")
    if isinstance(name, str) and name in list_vehicles():
        return name
    if isinstance(path, str) and "Table 4.1" in path:
        return "phantom2"
    return None


def read_plan(command: str, path: str, vehicle: str | None):
    """``(trajectory, vehicle)`` of ``--plan FILE`` (any format :meth:`Trajectory.from_file`
    reads; ``vehicle`` the command's VEHICLE or the one the file names), or ``(None, exit code)``
    after a one-line refusal."""
    from ..trajectory import Trajectory, TrajectoryFileError

    try:
        traj = Trajectory.from_file(path)
    except TrajectoryFileError as exc:
        return None, refuse(command, f"--plan: {exc}")
    name = vehicle or plan_vehicle(traj.meta)
    if name is None:
        return None, refuse(command, f"--plan {path}: the file names no vehicle that can be loaded "
                                     f"(vehicle {traj.meta.get('vehicle')!r}); give VEHICLE")
    return traj, name


def plot_path_error(path: str) -> str | None:
    """Why ``--plot PATH`` cannot be written (matplotlib missing, a type it cannot write, an
    unwritable place), or ``None``: checked before any run."""
    from ..simulate_plot import plot_file_types

    suffixes = plot_file_types()
    if suffixes is None:
        return f"--plot {path}: plotting needs matplotlib, which is not installed (pip install 'mavpin[plot]')"
    return output_path_error("--plot", path, suffixes)
