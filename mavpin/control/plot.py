"""The figure of a closed-loop flight (``mavpin fly --plot``): one page, four panels.

1. position of ``{b}`` in ``{s}`` [m], x/y/z flown (solid) and the reference (dashed);
2. tracking error ``|p − p_ref|`` [m];
3. rotor speeds [rad/s]: the plant's (solid) and the commands at the control samples (dots are
   too many: a thin step line), with the speed limits;
4. saturation: the share of control samples saturated so far [%].
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_flight(result, path) -> Path:
    """Write the figure of ``result`` (:class:`~mavpin.control.closed_loop.ClosedLoopResult`) to
    ``path`` (type by suffix); returns the path."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    run = result.run
    t = run.t
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True, constrained_layout=True)
    colors = ("tab:blue", "tab:orange", "tab:green")
    for i, (c, label) in enumerate(zip(colors, "xyz")):
        ax[0].plot(t, run.q[:, i], color=c, label=f"{label} flown")
        ax[0].plot(t, result.reference_position[:, i], color=c, ls="--", lw=1, label=f"{label} reference")
    ax[0].set_ylabel("position in {s} [m]")
    ax[0].legend(ncol=3, fontsize=8, loc="best")
    tr = result.tracking()
    ax[1].plot(t, result.position_error, color="tab:red")
    ax[1].set_ylabel("|p - p_ref| [m]")
    ax[1].set_title(f"final {tr['final_position_error_m']:.3g} m, RMS {tr['rms_position_error_m']:.3g} m, "
                    f"max {tr['max_position_error_m']:.3g} m", fontsize=9)
    for i in range(run.rotor_speeds.shape[1]):
        line, = ax[2].plot(t, run.rotor_speeds[:, i], lw=1.2, label=run.actuator_names[i])
        ax[2].step(result.command_times, result.commanded[:, i], where="post", lw=0.5, alpha=0.6,
                   color=line.get_color())
    hi = result.settings.get("rotor_speed_max")
    if hi is not None:
        ax[2].axhline(float(np.max(hi)), color="k", ls=":", lw=1, label="speed limit")
    ax[2].set_ylabel("rotor speed [rad/s]\n(thin: commands)")
    ax[2].legend(ncol=4, fontsize=8, loc="best")
    sat = np.cumsum(result.saturated) / np.arange(1, result.saturated.size + 1) if result.saturated.size else []
    ax[3].plot(result.command_times, 100 * np.asarray(sat), color="tab:purple")
    ax[3].set_ylabel("saturated so far [%]")
    ax[3].set_xlabel("time [s]")
    ax[3].set_ylim(bottom=0)
    fig.suptitle(f"{run.vehicle}: closed loop, controller {result.controller} at {result.control_rate:g} Hz, "
                 f"{float(t[-1]):g} s", fontsize=11)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["plot_flight"]
