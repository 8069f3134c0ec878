"""Figures of plans (matplotlib, Agg backend): one figure of a plan (:func:`plan_figure`), the 3-D
paths of several plans as in thesis Fig. 4.1–4.4 (:func:`paths_figure`) and their rotor speeds
(:func:`speeds_figure`). A plan with a scene draws its obstacles and gates in the 3-D path
(:func:`optimal_control.scene_plot.draw_scene`).

Positions are the body-frame origin in the world frame ``{s}`` (``z`` up) [m]; rotor speeds
[rad/s], by rotor name, over time [s]; the dotted line is the plan's replay through Pinocchio's
dynamics, open loop (:data:`mavpin.plotting.REPLAY_LABEL`). Axes have plain tick labels and
minimum spans (:func:`mavpin.plotting.plain_axis`). :func:`save` writes PNG and SVG (the
reproduction's figures); ``mavpin plan --plot FILE`` writes the one file it is given.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mavpin import plotting

plt = plotting.pyplot()

SAMPLES_PER_INTERVAL = 10
"""Points drawn per interval of a plan: its inputs by their hold rules, the state interpolated
between the nodes (:meth:`mavpin.trajectory.Trajectory.sample`)."""


def _rotor_names(r) -> tuple[str, ...]:
    names = getattr(getattr(r, "plant", None), "rotor_names", None)
    n = r.speeds.shape[1]
    return tuple(names) if names is not None and len(names) == n else tuple(f"rotor {i + 1}" for i in range(n))


def plan_title(name: str, target, yaw_deg) -> str:
    """``phantom2: plan to (7, 0, 5) m, yaw 90°``: plain numbers whatever their type (the yaw
    rounded to 1e-3°, so a solver's -1e-15 reads 0)."""
    return f"{name}: plan to {plotting.format_point(target)}, yaw {round(float(yaw_deg), 3) + 0.0:g}°"


def _final_yaw_deg(r) -> float:
    R = r.poses[-1][:3, :3]
    return float(np.degrees(np.arctan2(R[1, 0], R[0, 0])))


def plan_figure(result, title: str | None = None):
    """One figure of a :class:`~optimal_control.result.PlanResult`: the 3-D path with the
    Pinocchio replay dotted, and over time position, roll/pitch/yaw, angular velocity, rotor
    speeds by name, joints, wings' angle of attack, shaft/electrical power and energy
    (:func:`mavpin.plotting.flight_figure`). Default title: vehicle, final position and yaw."""
    plant = result.plant
    vehicle = getattr(plant, "vehicle", None)
    tr = result.trajectory
    t = np.linspace(tr.t[0], tr.t[-1], SAMPLES_PER_INTERVAL * (tr.K - 1) + 1)
    s = tr.sample(t)
    from mavpin.trajectory import Trajectory

    fine = Trajectory(t, s.q, s.v, tr.joint_names, tr.joint_nq, tr.joint_kinds, s.inputs,
                      dict(tr.input_names), {g: "linear" for g in s.inputs}, {}, dict(tr.meta))
    if title is None:
        name = getattr(plant, "name", "") or tr.meta.get("vehicle", "plan")
        title = plan_title(name, result.positions[-1], _final_yaw_deg(result))
    replay = None
    if result.replay is not None:
        replay = (result.replay.times, result.replay.positions)
    wind = getattr(plant, "wind", None)
    bodies = result.extra.get("vehicle_bodies") if isinstance(result.extra, dict) else None
    fig = plotting.flight_figure(fine, title=title, vehicle=bodies or vehicle, replay=replay, path3d=True,
                                 wind=wind, node_times=result.times)
    scene = result.extra.get("scene") if isinstance(result.extra, dict) else None
    if scene is not None:  # obstacles and gates in the 3-D path (optimal_control.scene_plot)
        from .scene_plot import draw_scene

        for ax in fig.axes:
            if getattr(ax, "name", "") == "3d":
                draw_scene(ax, scene)
    return fig


def _target_label(r) -> str:
    return f"to {plotting.format_point(r.positions[-1])}"


def paths_figure(results, title: str = ""):
    """3-D paths from start to end of every result (node positions, labelled by their end; the
    replay dotted black when present)."""
    fig = plt.figure(figsize=(6.8, 5.6))
    ax = fig.add_subplot(111, projection="3d")
    plotting.path_axes(ax, [r.positions for r in results],
                       [r.replay.positions for r in results if r.replay is not None],
                       [_target_label(r) for r in results])
    ax.set_title(title, fontsize=9)
    return fig


def speeds_figure(results, title: str = ""):
    """Rotor speeds over time by rotor name, one panel per result (interpolated as the
    transcription implies)."""
    n = len(results)
    fig, axes = plt.subplots(n, 1, figsize=(6.8, 1.9 * n + 0.7), sharex=True, squeeze=False)
    for ax, r in zip(axes[:, 0], results):
        t = np.linspace(0.0, r.duration, SAMPLES_PER_INTERVAL * r.N + 1)
        s = np.array([r.speed_function(tk) for tk in t])
        for i, name in enumerate(_rotor_names(r)):
            ax.plot(t, s[:, i], lw=1.0, label=name)
        ax.set_ylabel("rotor speed\n[rad/s]", fontsize=8)
        ax.set_title(_target_label(r), fontsize=8)
        plotting.plain_axis(ax, plotting.MIN_SPAN["rotor_speed"])
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig


def save(fig, stem) -> list[Path]:
    """Write ``stem.png`` and ``stem.svg`` (both, by design: the reproduction's figures for the
    screen and for print); close the figure; return both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for ext in ("png", "svg"):
        path = stem.with_suffix(f".{ext}")
        fig.savefig(path, dpi=120)
        out.append(path)
    plt.close(fig)
    return out
