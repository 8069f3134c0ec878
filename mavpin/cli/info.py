"""``mavpin info VEHICLE [--rotors MODE] [--json]``: tables of :func:`mavpin.summary.vehicle_summary`."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .common import add_json_argument, add_rotor_model_argument, add_vehicle_argument

NAME = "info"
HELP = "mass, inertia, rotors, allocation and hover of a vehicle"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_vehicle_argument(parser)
    add_rotor_model_argument(parser)
    add_json_argument(parser, "the summary (mavpin.summary.vehicle_summary) instead of tables")


def _model_text(m: dict) -> str:
    """``momentum R 0.127 m, pitch 0.119 m, FM 0.94`` and the like (docs/aerodynamics.md)."""
    text = m["name"]
    if m["name"] == "momentum":
        text += f" R {m['radius']:g} m, pitch {m['pitch']:g} m, FM {m['figure_of_merit']:.2f}"
    elif m["name"] == "table":
        text += f" R {m['radius']:g} m, {Path(m['table']).name}"
    if m["rotor_drag"]:
        text += f", rotor drag {m['rotor_drag']:g}"
    if not m["applied"]:
        text += " (off: drag=False)"
    return text


def _print(s: dict) -> None:
    print(f"vehicle   {s['name']}  ({s['source']})")
    print(f"rotors    {len(s['rotors'])} ({s['rotor_mode']} mode);  nq = {s['nq']}, nv = {s['nv']}")
    print(f"mass      {s['mass']:.6g} kg;  centre of mass in {{b}}: {s['com_b']} m")
    print("inertia   about the centre of mass, axes of {b} [kg m^2]:")
    for row in np.array(s["inertia_com"]):
        print("            " + "  ".join(f"{x + 0.0:11.4e}" for x in row))
    if s["joints"]:
        print("joints    " + ", ".join(f"{j['name']} ({j['role']})" for j in s["joints"]))
    print()
    hdr = f"{'rotor':<14}{'kind':<6}{'position in {b} [m]':<28}{'axis in {b}':<24}{'spin':>5}" \
          f"{'k_thrust':>11}{'k_drag':>11}{'max [rad/s]':>12}{'hover [rad/s]':>14}  model"
    print(hdr)
    print("-" * len(hdr))
    for r in s["rotors"]:
        pos = "(" + ", ".join(f"{x:+.3f}" for x in r["position_b"]) + ")"
        ax = "(" + ", ".join(f"{x:+.3f}" for x in r["axis_b"]) + ")"
        print(f"{r['name']:<14}{r['kind']:<6}{pos:<28}{ax:<24}{r['spin']:>+5d}"
              f"{max(r['k_thrust']):>11.3e}{max(r['k_drag']):>11.3e}"
              f"{r['speed_max']:>12.1f}{r['hover_speed']:>14.2f}  {_model_text(r['model'])}")
    if s["wings"]:
        print()
        for w in s["wings"]:
            print(f"wing {w['name']}: link {w['link']}, area {w['area']} m^2, chord {w['chord']} m, "
                  f"span {w['span']} m")
    a = s["allocation"]
    print()
    print(f"allocation  rank {a['rank']} of 6, condition number {a['condition_number']:.4g}")
    print(f"hover       {s['hover']['message']}")


def run(args) -> int:
    from .. import load_vehicle
    from ..summary import vehicle_summary

    s = vehicle_summary(load_vehicle(args.vehicle, rotors=args.rotors))
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        _print(s)
    return 0
