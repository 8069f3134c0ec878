"""``mavpin sweep SPEC.toml``: a design sweep on Dask, rows into Parquet, resumable.

Argument parsing and printing; the sweep is :func:`optimal_control.sweep.run_sweep`.
"""
from __future__ import annotations

import argparse
import json
import sys

from mavpin.cli.common import add_json_argument, refuse

NAME = "sweep"
HELP = "run a design sweep (vehicle variants x tasks) on Dask into a Parquet dataset"
DESCRIPTION = """Run the variants of a sweep spec (a TOML file: base vehicle, parameters addressed by path into
its URDF, mavpin extension or sidecar, a grid, random or Latin-hypercube design, and tasks) on
Dask, and append one row per variant to a Parquet dataset in OUT/rows/ as the tasks finish.
Tasks: load and validate; hover feasibility, rotor power [W], speed margin 1 - max speed/max [-]
and thrust-to-weight [-]; allocation rank, smallest singular value of A diag(speed_max^2)
[N, N*m] and condition number; trimmed level flight at airspeeds [m/s] (power [W], pitch [rad]);
plans (options of mavpin plan; objective [N^2 m^2 s], times [s]; trajectories written to
OUT/trajectories/ in the documented trajectory format); closed-loop flights (options of
mavpin fly: target [m] in the world frame {s}, z up; final, RMS and max position errors [m],
saturation fraction [-], electrical energy [J]; trajectories beside the plans'). Units: SI, angles in rad, parameters in
the units of the vehicle file (m, kg, rad, ...). A variant the loader refuses is a row with its
error. Rerunning the same spec skips the rows already written (resume); a worker killed
mid-sweep loses no written row and its tasks are retried; a task that kills more than
--allowed-failures workers is recorded as 'killed'. Progress (done, failed, rate, ETA) on stderr;
a summary figure in OUT/summary.png. Exit 0 when every variant has its row (whatever its
status), 1 when interrupted (rerun to resume), 2 for a refused spec. See docs/sweep.md."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("spec", metavar="SPEC.toml",
                        help="the sweep spec (docs/sweep.md), or the name of a bundled example "
                             "(hexa_arm_tilt: the hexarotor's arm length [m] x rotor tilt [rad]; results in "
                             "./NAME.sweep)")
    parser.add_argument("--out", metavar="DIR",
                        help="results folder (default: the spec's out key, else SPEC-STEM.sweep beside the spec)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="use this running Dask scheduler and its workers (default: an embedded "
                             "LocalCluster, one worker process per core, nothing to start)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the embedded cluster (default: one per core)")
    parser.add_argument("--serial", action="store_true",
                        help="run every task in this process, one after the other (no Dask)")
    parser.add_argument("--fresh", action="store_true", help="discard the rows already in the results folder")
    parser.add_argument("--limit", type=int, metavar="N", help="run at most N of the missing variants")
    parser.add_argument("--allowed-failures", type=int, default=2, metavar="K",
                        help="worker deaths a task may cause before it is recorded as 'killed' "
                             "(embedded cluster; an existing scheduler uses its own setting; default: 2)")
    parser.add_argument("--no-figure", action="store_true", help="do not write OUT/summary.png")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    add_json_argument(parser, "the run's summary (counts by status, folder, timings)")


def run(args) -> int:
    from mavpin.description.errors import VehicleFormatError

    from ..sweep import ClusterError, SpecError, StoreError, SweepInterrupted, run_sweep

    if args.workers is not None and not 1 <= args.workers <= 1024:
        return refuse(NAME, f"--workers must be between 1 and 1024, got {args.workers}")
    if args.limit is not None and args.limit < 0:
        return refuse(NAME, f"--limit must be >= 0, got {args.limit}")
    if not 0 <= args.allowed_failures <= 100:
        return refuse(NAME, f"--allowed-failures must be between 0 and 100, got {args.allowed_failures}")
    if args.scheduler and (args.serial or args.workers):
        return refuse(NAME, "--scheduler uses that cluster's workers: give no --serial or --workers with it")
    try:
        result = run_sweep(args.spec, out=args.out, scheduler=args.scheduler, workers=args.workers,
                           serial=args.serial, fresh=args.fresh, progress=not args.quiet, limit=args.limit,
                           allowed_failures=args.allowed_failures, figure=not args.no_figure)
    except (SpecError, StoreError, ClusterError, VehicleFormatError) as exc:
        return refuse(NAME, str(exc))
    except OSError as exc:  # e.g. --out names a file, a disk that is full
        return refuse(NAME, f"{type(exc).__name__}: {exc}")
    except SweepInterrupted as exc:
        print(f"mavpin {NAME}: {exc}", file=sys.stderr)
        return 1
    out = sys.stderr if args.json else sys.stdout
    print(result.summary(), file=out)
    if result.figure:
        print(f"wrote {result.figure}", file=out)
    if args.json:
        print(json.dumps({"out": str(result.out), "total": result.total, "skipped": result.skipped,
                          "written": result.written, "counts": result.counts, "compute": result.compute,
                          "wall_s": result.wall_s, "figure": str(result.figure) if result.figure else None},
                         indent=2))
    return 0 if result.done == result.total else 1
