"""Figure of a simulation: position, attitude (roll/pitch/yaw), angular velocity, rotor speeds,
joint positions, wings' angle of attack, power and energy over time (:func:`plot_simulation`).

Needs matplotlib (``pip install 'mavpin[plot]'``); :func:`plot_file_types` says which file
types it can write (``None`` without matplotlib), so a caller can refuse a path before a run.
The panels and their readable axes are :func:`mavpin.plotting.flight_figure`'s.
"""
from __future__ import annotations

from pathlib import Path

from . import plotting


def plot_file_types() -> set[str] | None:
    """Suffixes (``".png"``, ``".svg"``, …) matplotlib can write, or ``None`` if it is not installed."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ModuleNotFoundError:
        return None
    return {"." + k for k in FigureCanvasBase.get_supported_filetypes()}


def simulation_title(result) -> str:
    """``phantom2: simulation, rk4, 1 s`` (plain numbers)."""
    return f"{result.vehicle}: simulation, {result.method}, {float(result.t[-1] - result.t[0]):g} s"


def simulation_figure(result, vehicle=None, wind=None):
    """The figure of a :class:`mavpin.simulate_outputs.SimulationResult` (not written; see
    :func:`mavpin.plotting.flight_figure` for the panels): the run's own rotor speeds [rad/s],
    shaft power ``τ·θ̇`` and electrical power ``u·i`` [W] per actuator, named as in the result.
    ``vehicle`` adds the angle of attack of its wings and tells rotor joints from other joints;
    ``wind`` (default: the constant wind the trajectory records) is the one of the run."""
    tr = result.trajectory
    if tr is None:
        raise ValueError(f"the run of {result.vehicle!r} has no finite output time to plot ({result.message})")
    K = tr.K
    n_rot = result.rotor_speeds.shape[1]
    if wind is None and isinstance(tr.meta.get("wind"), list):
        wind = tr.meta["wind"]
    power = (tuple(result.actuator_names), result.mechanical_power[:K], result.electrical_power[:K])
    return plotting.flight_figure(
        tr, title=simulation_title(result), vehicle=vehicle,
        rotor_speeds=(tuple(result.actuator_names[:n_rot]), result.rotor_speeds[:K]),
        power=power if power[0] else None, wind=wind)


def plot_simulation(result, path, vehicle=None, wind=None) -> Path:
    """Write :func:`simulation_figure` to ``path`` (the suffix picks the file type; nothing else
    is written) and return the path."""
    return plotting.save_figure(simulation_figure(result, vehicle, wind), path)


__all__ = ["plot_file_types", "plot_simulation", "simulation_figure", "simulation_title"]
