"""The summary figure of a sweep (``OUT/summary.png``).

One panel per figure of merit that the spec's tasks produce (at most three, in this order: the
first plan's ``objective_over_hover``, ``hover.power_W``, ``allocation.sigma_min``; or the
spec's ``[figure] value``). Over two parameters (the spec's ``[figure] x``/``y``, default the
first two): a heat map for a grid (a cell per combination, averaged over the other parameters),
a scatter coloured by the value for random and Latin-hypercube designs; over one parameter: a
line. Variants without the value (an error, an infeasible hover, a failed plan) are marked ×.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

UNITS = {"power_W": "W", "sigma_min": "N, N·m", "objective_over_hover": "J / J_hover",
         "objective": "", "mass_kg": "kg", "thrust_to_weight": "", "speed_margin": "", "condition": "",
         "rank": ""}


def metrics(spec, columns) -> list[str]:
    if spec.figure.get("value"):
        return [spec.figure["value"]]
    out = []
    if spec.tasks.plans:
        out.append(f"{spec.tasks.plans[0].name}.objective_over_hover")
    if spec.tasks.hover:
        out.append("hover.power_W")
    if spec.tasks.allocation:
        out.append("allocation.sigma_min")
    if not out:
        out.append("load.mass_kg")
    return [m for m in out if m in columns][:3]


def summary_figure(spec, table, path) -> Path | None:
    """Write the figure of ``table`` (the rows) to ``path``; ``None`` when the spec has no parameter."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from mavpin.plotting import save_figure

    names = [p.name for p in spec.parameters]
    if not names:
        return None
    cols = table.column_names
    ms = metrics(spec, cols)
    if not ms:
        return None
    x = spec.figure.get("x", names[0])
    y = spec.figure.get("y", names[1] if len(names) > 1 and names[1] != x else next((n for n in names if n != x), None))
    data = {c: np.array(table.column(c).to_pylist(), dtype=float) for c in [f"param.{n}" for n in names] + ms}
    units = {p.name: p.unit for p in spec.parameters}
    fig, axes = plt.subplots(1, len(ms), figsize=(4.6 * len(ms), 3.9), squeeze=False)
    label = lambda n: f"{n} [{units[n]}]" if units.get(n) else n  # noqa: E731
    for ax, m in zip(axes[0], ms):
        v = data[m]
        unit = UNITS.get(m.split(".")[-1], "")
        title = m + (f" [{unit}]" if unit else "")
        xs = data[f"param.{x}"]
        bad = ~np.isfinite(v)
        if y is None:
            order = np.argsort(xs)
            ax.plot(xs[order], v[order], "o-")
            ax.plot(xs[bad], np.full(bad.sum(), np.nanmin(v) if np.isfinite(v).any() else 0.0), "rx")
            ax.set_xlabel(label(x))
            ax.set_ylabel(title)
        else:
            ys = data[f"param.{y}"]
            if spec.design == "grid":
                ux, uy = np.unique(xs), np.unique(ys)
                grid = np.full((len(uy), len(ux)), np.nan)
                for j, yy in enumerate(uy):
                    for i, xx in enumerate(ux):
                        sel = (xs == xx) & (ys == yy) & np.isfinite(v)
                        if sel.any():
                            grid[j, i] = v[sel].mean()
                im = ax.pcolormesh(_edges(ux), _edges(uy), grid, shading="flat", cmap="viridis")
            else:
                im = ax.scatter(xs[~bad], ys[~bad], c=v[~bad], cmap="viridis", s=30)
            if bad.any():
                ax.plot(xs[bad], ys[bad], "rx", label="no value")
                ax.legend(loc="upper right", fontsize=7)
            fig.colorbar(im, ax=ax)
            ax.set_xlabel(label(x))
            ax.set_ylabel(label(y))
            ax.set_title(title, fontsize=9)
    fig.suptitle(f"sweep of {spec.base.name}: {len(v)} variants ({spec.design})", fontsize=10)
    fig.tight_layout()
    out = save_figure(fig, path)
    plt.close(fig)
    return Path(out)


def _edges(u: np.ndarray) -> np.ndarray:
    if len(u) == 1:
        return np.array([u[0] - 0.5, u[0] + 0.5]) if u[0] == 0 else np.array([u[0] * 0.95, u[0] * 1.05])
    mid = (u[:-1] + u[1:]) / 2
    return np.concatenate([[u[0] - (mid[0] - u[0])], mid, [u[-1] + (u[-1] - mid[-1])]])
