"""Figure of a simulation: position, attitude change and angular rate, rotor speeds over time.

Needs matplotlib (``pip install 'mavpin[plot]'``); :func:`plot_file_types` says which file
types it can write (``None`` without matplotlib), so a caller can refuse a path before a run.
"""
from __future__ import annotations

import numpy as np


def plot_file_types() -> set[str] | None:
    """Suffixes (``".png"``, ``".svg"``, …) matplotlib can write, or ``None`` if it is not installed."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ModuleNotFoundError:
        return None
    return {"." + k for k in FigureCanvasBase.get_supported_filetypes()}


def plot_simulation(result, path) -> None:
    """Write the figure of a :class:`mavpin.simulate_outputs.SimulationResult` to ``path`` (the
    suffix picks the file type): position of {b} in {s} [m]; attitude change [rad] and
    ``|ω|`` [rad/s]; rotor speeds [rad/s]; against ``t`` [s]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for i, lab in enumerate("xyz"):
        ax[0].plot(result.t, result.position[:, i], label=lab)
    ax[0].set_ylabel("position of {b} in {s} [m]")
    ax[0].legend()
    ax[1].plot(result.t, result.attitude_error(), label="attitude change")
    ax[1].plot(result.t, np.linalg.norm(result.v[:, 3:6], axis=1), label="|angular rate|")
    ax[1].set_ylabel("[rad], [rad/s]")
    ax[1].legend()
    for i in range(result.rotor_speeds.shape[1]):
        ax[2].plot(result.t, result.rotor_speeds[:, i], label=result.actuator_names[i])
    ax[2].set_ylabel("rotor speed [rad/s]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(fontsize="small")
    fig.suptitle(f"{result.vehicle}: {result.method}")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


__all__ = ["plot_file_types", "plot_simulation"]
