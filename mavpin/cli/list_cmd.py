"""``mavpin list [--json]``: the names of the bundled vehicles.

(The module is ``list_cmd``, not ``list``: a submodule ``list`` would become the attribute
``mavpin.cli.list`` and hide the built-in ``list`` inside the package.)
"""
from __future__ import annotations

import argparse
import json

from .common import add_json_argument

NAME = "list"
HELP = "list the bundled vehicles"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_json_argument(parser, "the names as a list")


def run(args) -> int:
    from .. import list_vehicles

    names = list_vehicles()
    if args.json:
        print(json.dumps(names))
    else:
        for n in names:
            print(n)
    return 0
