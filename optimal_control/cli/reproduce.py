"""``mavpin reproduce thesis --out DIR``: the thesis's optimal-control experiments
(:func:`optimal_control.thesis.reproduce`)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from mavpin.cli.common import refuse

NAME = "reproduce"
HELP = "reproduce the thesis's optimal-control experiments"
DESCRIPTION = """Reproduce the thesis's optimal-control experiments (§4.3): the 12 cases of Table 4.2
(Phantom 2 of Table 4.1, 5 s, 50 intervals, hover to hover from the origin; final yaw +90°,
+45°, 0° with the standard Rot(z, ·); final positions in {s} [m]) with every transcription and
solver, each plan replayed through Pinocchio, and the initial-guess study of §4.3.2. Writes
table.md, table.json and figures (each as PNG and SVG) into --out, and
prints the path of every file written."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("what", nargs="?", choices=["thesis"], default="thesis", help="what to reproduce")
    parser.add_argument("--out", default="thesis_reproduction", metavar="DIR", help="output directory")
    parser.add_argument("--guesses", type=int, default=10, help="initial guesses in the study (default 10)")
    parser.add_argument("--no-figures", action="store_true", help="tables only")


def run(args) -> int:
    """0 if every shooting/IPOPT case succeeded, 1 otherwise, 2 refused input."""
    from ..thesis import reproduce

    if args.guesses < 1:
        return refuse(NAME, f"--guesses must be ≥ 1, got {args.guesses}")

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    started = time.time()
    payload = reproduce(args.out, guesses=args.guesses, progress=progress, figures=not args.no_figures)
    ok = all(r["success"] for r in payload["rows"] if r["config"].startswith("shooting/ipopt"))
    for path in written_since(args.out, started):
        print(f"wrote {path}")
    return 0 if ok else 1


def written_since(folder, started: float) -> list[Path]:
    """The files in ``folder`` (not below) modified at or after ``started`` (``time.time()``),
    sorted: what a run wrote there (tables, and each figure as PNG and SVG)."""
    return sorted(p for p in Path(folder).iterdir() if p.is_file() and p.stat().st_mtime >= started - 0.01)
