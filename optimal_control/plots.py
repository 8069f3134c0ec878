"""Figures of plans (matplotlib, Agg backend): 3-D paths as in thesis Fig. 4.1–4.4 and rotor speeds.

Positions are the body-frame origin in the world frame ``{s}`` (``z`` up) [m]; rotor speeds
[rad/s] over time [s]. :func:`save` writes PNG and SVG.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def paths_figure(results, title: str = ""):
    """3-D paths from start to end of every result (node positions, plus the replay if present)."""
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(111, projection="3d")
    for r in results:
        p = r.positions
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.5)
        ax.scatter(*p[0], color="k", s=12)
        ax.scatter(*p[-1], color="r", s=12)
        ax.text(*p[-1], " end", fontsize=7)
        if r.replay is not None:
            q = r.replay.positions
            ax.plot(q[:, 0], q[:, 1], q[:, 2], "k:", lw=0.8)
    ax.text(0, 0, 0, " start", fontsize=7)
    ax.set_xlabel("x position [m]")
    ax.set_ylabel("y position [m]")
    ax.set_zlabel("z position [m]")
    ax.set_title(title, fontsize=9)
    return fig


def speeds_figure(results, title: str = ""):
    """Rotor speeds over time, one panel per result (interpolated as the transcription implies)."""
    n = len(results)
    fig, axes = plt.subplots(n, 1, figsize=(6.4, 1.8 * n + 0.6), sharex=True, squeeze=False)
    for ax, r in zip(axes[:, 0], results):
        t = np.linspace(0.0, r.duration, 10 * r.N + 1)
        s = np.array([r.speed_function(tk) for tk in t])
        for i in range(s.shape[1]):
            ax.plot(t, s[:, i], lw=1.0, label=f"rotor {i + 1}")
        p = r.positions[-1]
        ax.set_ylabel("θ̇ [rad/s]", fontsize=8)
        ax.set_title(f"to ({p[0]:g}, {p[1]:g}, {p[2]:g}) m", fontsize=8)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def save(fig, stem) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg``; close the figure."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for ext in ("png", "svg"):
        path = stem.with_suffix(f".{ext}")
        fig.savefig(path, dpi=120)
        out.append(path)
    plt.close(fig)
    return out
