"""The ``mavpin`` command line: one module per sub-command, all found through one registry.

Commands, in this (fixed, documented) order in ``mavpin --help``: ``list``, ``info``, ``check``,
``simulate``, ``trim``, ``fly``, ``view``, ``import`` (this package) and ``plan``, ``reproduce``,
``sweep`` (:mod:`optimal_control.cli`);
any other registered command follows, alphabetically. Units are SI throughout (m, kg, s, rad,
N, N·m, V); spatial quantities are stated in the body frame {b} of the vehicle (the URDF root
link) unless a help text says otherwise (:data:`mavpin.cli.common.FRAMES_EPILOG`).

A command module holds argument parsing and printing only (what it computes is a library
function) and has one interface:

* ``NAME``: the sub-command, equal to its registered name;
* ``HELP``: one line for ``mavpin --help``;
* ``add_arguments(parser)``: its ``argparse`` arguments;
* ``run(args) -> int``: the exit code, 0 success, 1 not achieved (failed, infeasible, a limit
  broken), 2 refused input. Errors are one line on stderr, never a traceback.

Registration: every command, core or not, is an entry point of the group ``mavpin.commands``
(``[project.entry-points."mavpin.commands"]`` in ``pyproject.toml``), read with
:func:`importlib.metadata.entry_points`. One mechanism for all, because ``plan`` and ``reproduce``
live in ``optimal_control``, which ``mavpin`` must never import (layering rule): a list of
modules here would have to name them, a registration hook would have to be imported by someone.
A registered command whose module cannot be imported, or lacks the interface, stops the command
line with a one-line error naming the command and the module (exit code 2) — it neither
vanishes nor turns into a stub. No registered command at all means the installation's metadata
is missing (run ``pip install -e .``).
"""
from __future__ import annotations

import argparse
import sys
from importlib import metadata
from types import ModuleType

from .common import FRAMES_EPILOG, refuse

GROUP = "mavpin.commands"
ORDER = ("list", "info", "check", "simulate", "trim", "fly", "view", "import", "plan", "reproduce", "sweep")
INTERFACE = ("NAME", "HELP", "add_arguments", "run")


class CommandLoadError(RuntimeError):
    """A registered command cannot be loaded (message: one line naming command and module)."""


def _entry_points():
    return metadata.entry_points(group=GROUP)


def load_commands(entry_points=None) -> list[ModuleType]:
    """The command modules of the entry points of :data:`GROUP` (default: the installed ones),
    in the order of :data:`ORDER`, then alphabetically; raises :class:`CommandLoadError`."""
    eps = list(_entry_points() if entry_points is None else entry_points)
    if not eps:
        raise CommandLoadError(f"no commands are registered (entry-point group {GROUP!r}); the "
                               "installation's metadata is missing: run pip install -e . in the "
                               "repository")
    by_name: dict[str, ModuleType] = {}
    for ep in eps:
        where = f"command {ep.name!r} ({ep.value})"
        if ep.name in by_name:
            raise CommandLoadError(f"{where}: a command of this name is registered twice")
        try:
            module = ep.load()
        except Exception as exc:  # any import failure of a command module: one line, no traceback
            reason = " ".join(str(exc).split())  # one line, whatever the exception says
            raise CommandLoadError(f"{where} cannot be loaded: {type(exc).__name__}: {reason}") from exc
        missing = [a for a in INTERFACE if not hasattr(module, a)]
        if missing:
            raise CommandLoadError(f"{where} lacks {', '.join(missing)} of the command interface "
                                   f"{', '.join(INTERFACE)}")
        if module.NAME != ep.name:
            raise CommandLoadError(f"{where}: its NAME is {module.NAME!r}, not {ep.name!r}")
        by_name[ep.name] = module
    rank = {name: i for i, name in enumerate(ORDER)}
    return [by_name[n] for n in sorted(by_name, key=lambda n: (rank.get(n, len(ORDER)), n))]


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The ``mavpin`` parser with one sub-parser per command (default: :func:`load_commands`)."""
    parser = argparse.ArgumentParser(
        prog="mavpin",
        description="Dynamics and optimal control of multirotor aerial vehicles described in URDF.",
        epilog=FRAMES_EPILOG)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in load_commands() if commands is None else commands:
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP,
                           epilog=FRAMES_EPILOG)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The console script ``mavpin`` (and ``python -m mavpin.cli``): returns the exit code."""
    from ..description.errors import VehicleFormatError

    try:
        parser = build_parser()
    except CommandLoadError as exc:
        print(f"mavpin: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (VehicleFormatError, FileNotFoundError, KeyError) as exc:
        return refuse(args.command, exc.args[0] if isinstance(exc, KeyError) and exc.args else exc)


__all__ = ["main", "build_parser", "load_commands", "CommandLoadError", "GROUP", "ORDER"]
