"""``mavpin reproduce thesis --out DIR``: the thesis's optimal-control experiments
(:func:`optimal_control.thesis.reproduce`)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from mavpin.cli.common import output_path_error, refuse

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
    parser.add_argument("--intervals", type=int, default=50, metavar="N",
                        help="intervals of every plan (default 50, the thesis's; fewer for a quick check: "
                             "the thesis's numbers are for N = 50)")
    parser.add_argument("--cases", metavar="LIST", type=_case_list,
                        help="only these rows of Table 4.2, comma-separated numbers 1-12 in the table's "
                             "order (1-4: yaw +90° to the four positions, 5-8: +45°, 9-12: 0°; default: all 12)")
    parser.add_argument("--html", metavar="FILE",
                        help="also write one 3-D replay page (offline .html, mavpin.viewer) with the "
                             "shooting/IPOPT paths of the cases of Table 4.2, labelled by final yaw and position [m]")


def _case_list(text: str) -> list[int]:
    from ..thesis import cases

    try:
        nums = [int(t) for t in text.split(",")]
        cases(nums)  # the one rule: distinct rows 1-12
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected distinct comma-separated rows 1-12 of Table 4.2, "
                                         f"got {text[:40]!r}") from None
    return nums


def thesis_page(path, results, numbers=None) -> Path:
    """The 3-D replay page of the plans of Table 4.2 (``results`` in the order of
    :func:`optimal_control.thesis.cases` of ``numbers``) in one scene, on the Phantom 2 they were
    planned for."""
    from mavpin import load_vehicle
    from mavpin.viewer import Flight, write_html

    from ..thesis import cases

    trajectories = [r.trajectory for r in results]
    vehicle = load_vehicle("phantom2", rotors=str(trajectories[0].meta.get("rotor_model") or "lumped"))
    chosen = cases(numbers)
    return write_html(path, vehicle, [Flight(t, c.label) for t, c in zip(trajectories, chosen)],
                      title=f"Table 4.2: {'the 12' if numbers is None else len(chosen)} minimum-torque "
                            "plans (Phantom 2, 5 s)")


def run(args) -> int:
    """0 if every shooting/IPOPT case succeeded, 1 otherwise, 2 refused input."""
    from ..thesis import reproduce

    if args.guesses < 1:
        return refuse(NAME, f"--guesses must be ≥ 1, got {args.guesses}")
    if args.intervals < 2:
        return refuse(NAME, f"--intervals must be ≥ 2, got {args.intervals}")
    err = output_path_error("--html", args.html, {".html", ".htm"}) if args.html else None
    if err:
        return refuse(NAME, err)

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    started = time.time()
    payload = reproduce(args.out, guesses=args.guesses, progress=progress, figures=not args.no_figures,
                        N=args.intervals, numbers=args.cases)
    ok = all(r["success"] for r in payload["rows"] if r["config"].startswith("shooting/ipopt"))
    for path in written_since(args.out, started):
        print(f"wrote {path}")
    configs = list(dict.fromkeys(r["config"] for r in payload["rows"]))
    print("verified plans (solver, constraints, limits and Pinocchio replay agree): " + ", ".join(
        f"{c} {sum(r['success'] for r in payload['rows'] if r['config'] == c)}/"
        f"{sum(r['config'] == c for r in payload['rows'])}" for c in configs))
    if args.html:
        from ..thesis import solve_cases

        from mavpin.viewer import ViewerError

        progress("the shooting/ipopt plans again for the 3-D page ...")
        try:
            plans = solve_cases([("shooting", "ipopt")], N=args.intervals, numbers=args.cases)["shooting/ipopt"]
            print(f"wrote {thesis_page(args.html, plans, args.cases)}")
        except ViewerError as exc:
            return refuse(NAME, f"--html {args.html}: {exc}")
    return 0 if ok else 1


def written_since(folder, started: float) -> list[Path]:
    """The files in ``folder`` (not below) modified at or after ``started`` (``time.time()``),
    sorted: what a run wrote there (tables, and each figure as PNG and SVG)."""
    return sorted(p for p in Path(folder).iterdir() if p.is_file() and p.stat().st_mtime >= started - 0.01)
