"""Shared pieces of the figures of simulations (:mod:`mavpin.simulate_plot`) and plans
(``optimal_control.plots``): readable axes, the quantities people look at, one flight figure.

Readable axes (:func:`plain_axis`): no offset notation and no ``1e-9`` multiplier on the tick
labels, and a minimum span per quantity (:data:`MIN_SPAN`), so that numerical noise of a hover
(1e-13 m) or a flight in the plane ``y = 0`` is drawn as the flat line it is, not stretched over
the whole axis.

Quantities of a :class:`mavpin.trajectory.Trajectory` (Pinocchio order, ``docs/conventions.md``):

* :func:`attitude_zyx`: roll φ, pitch θ, yaw ψ [rad] of ``R_sb = Rot(z, ψ) Rot(y, θ) Rot(x, φ)``
  (intrinsic z-y-x, the yaw/pitch of ``mavpin plan``), yaw unwrapped to a continuous curve;
* :func:`joint_series`: the joints that are not rotors, revolute and continuous [rad]
  (continuous joints unwrapped), prismatic [m];
* :func:`angles_of_attack`: every wing's ``α = atan2(−w, u)`` [rad] of the air velocity in its
  frame ``{wα'}`` (:func:`mavpin.aero.wing.air_data`, the model's own definition), with the wind;
* :func:`rotor_speed_series`: rotor speeds [rad/s] by rotor name;
* :func:`actuator_power`: shaft power ``τ·θ̇`` [W] per rotor and per torque-driven joint, and the
  electrical power ``u·i`` [W] of those with a motor (:mod:`mavpin.motor`, eq. 3.1.22); a rotor
  without its own torque input (a massless rotor) has the motor torque that balances its drag
  torque ``r_iᵀ K_d r_i θ̇²`` (eq. 3.1.5), as :func:`mavpin.simulate` records it;
* :func:`cumulative_energy`: the trapezoid integral of a power [J].

:func:`flight_figure` draws them in one figure (optionally with the 3-D path beside);
:func:`save_figure` writes exactly the file asked for and returns its path. Needs matplotlib
(``pip install 'mavpin[plot]'``), imported when a figure is made.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["MIN_SPAN", "pyplot", "plain_axis", "format_point", "attitude_zyx", "joint_series",
           "angles_of_attack", "rotor_speed_series", "actuator_power", "cumulative_energy",
           "flight_figure", "path_axes", "save_figure", "REPLAY_LABEL", "MAX_POINTS"]

MIN_SPAN = {"position": 1.0, "attitude": 2.0, "angular_rate": 0.2, "rotor_speed": 20.0,
            "joint": 2.0, "joint_m": 0.02, "alpha": 2.0, "power": 2.0, "energy": 2.0}
"""Smallest span of a figure axis by quantity, in the unit it is drawn in: position [m], attitude
[deg], angular rate [rad/s], rotor speed [rad/s], joint [deg] or ``joint_m`` [m], angle of attack
[deg], power [W], energy [J]."""

MIN_AIRSPEED_ALPHA = 1.0
"""Airspeed [m/s] below which a flight figure leaves a wing's angle of attack out (a gap)."""

REPLAY_LABEL = "Pinocchio replay (open loop)"
"""Legend label of the dotted line of a plan's replay through Pinocchio's dynamics."""


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plain_axis(ax, min_span: float, which: str = "y") -> None:
    """Plain tick labels (no offset, no multiplier) on the axes ``which`` (any of ``"xyz"``) of
    ``ax``, and limits at least ``min_span`` wide (centred on the data). Call after plotting."""
    from matplotlib.ticker import ScalarFormatter

    for name in which:
        axis = getattr(ax, f"{name}axis")
        fmt = ScalarFormatter(useOffset=False)
        fmt.set_scientific(False)
        axis.set_major_formatter(fmt)
        lo, hi = getattr(ax, f"get_{name}lim")()
        if not (np.isfinite(lo) and np.isfinite(hi)):
            continue
        if hi - lo < min_span:
            c = 0.5 * (lo + hi)
            getattr(ax, f"set_{name}lim")(c - 0.5 * min_span, c + 0.5 * min_span)


def format_point(p, unit: str = "m") -> str:
    """``(7, 0, 5) m``: a point's coordinates as plain numbers (``:g`` of the value rounded to
    1e-6, so a solver's 0.9999999998 or -3e-13 reads 1 and 0), never ``np.float64(…)``."""
    xs = (round(float(x), 6) + 0.0 for x in np.asarray(p, dtype=float).ravel())
    return "(" + ", ".join(f"{x:g}" for x in xs) + f") {unit}".rstrip()


# -- quantities -------------------------------------------------------------------------------
def attitude_zyx(q) -> np.ndarray:
    """(K, 3) roll φ, pitch θ, yaw ψ [rad] of the quaternions ``q[:, 3:7]`` (x, y, z, w), with
    ``R_sb = Rot(z, ψ) Rot(y, θ) Rot(x, φ)``; yaw unwrapped (continuous across ±π)."""
    from .state import quaternion_to_rotation

    q = np.atleast_2d(np.asarray(q, dtype=float))
    out = np.empty((q.shape[0], 3))
    for k, quat in enumerate(q[:, 3:7]):
        R = quaternion_to_rotation(quat)
        out[k] = (np.arctan2(R[2, 1], R[2, 2]), np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)),
                  np.arctan2(R[1, 0], R[0, 0]))
    out[:, 0] = np.unwrap(out[:, 0])
    out[:, 2] = np.unwrap(out[:, 2])
    return out


def _rotor_joint_names(vehicle) -> set[str]:
    return {j.name for j in vehicle.joints if j.role == "rotor"} if vehicle is not None else set()


def joint_series(trajectory, vehicle=None) -> list[tuple[str, str, np.ndarray]]:
    """``[(name, unit, (K,) values)]`` of the joints of ``trajectory`` that are not rotors (rotor
    joints are known from ``vehicle``; without it every joint is listed): revolute and
    continuous joints [rad] (a continuous joint's ``atan2(sin, cos)`` unwrapped), prismatic [m]."""
    skip = _rotor_joint_names(vehicle)
    out, i = [], 7
    for name, nq, kind in zip(trajectory.joint_names, trajectory.joint_nq, trajectory.joint_kinds):
        if name not in skip:
            if nq == 2:
                x = np.unwrap(np.arctan2(trajectory.q[:, i + 1], trajectory.q[:, i]))
            else:
                x = np.array(trajectory.q[:, i])
            out.append((name, "m" if kind == "prismatic" else "rad", x))
        i += nq
    return out


def angles_of_attack(vehicle, t, q, v, wind=None, min_airspeed: float = 0.0) -> dict[str, np.ndarray]:
    """``{wing name: (K,) α}`` [rad] at the states ``(q, v)`` (Pinocchio order) and times ``t``
    [s]: the angle of attack of :func:`mavpin.aero.wing.air_data` of the wing frame's twist (its
    LOCAL velocity) relative to the wind (``None``, a constant [m/s] in ``{s}``, a field); NaN
    where the wing's airspeed is below ``min_airspeed`` [m/s] (there α is the direction of a
    vanishing air velocity, not a property of the flight)."""
    import pinocchio as pin

    from .aero.wing import air_data
    from .spatial import motion_from_pin
    from .wind import as_wind

    if not vehicle.wings:
        return {}
    model, w = vehicle.model, as_wind(wind)
    data = model.createData()
    out = {wing.name: np.empty(len(t)) for wing in vehicle.wings}
    for k, (tk, qk, vk) in enumerate(zip(t, q, v)):
        pin.forwardKinematics(model, data, np.asarray(qk, float), np.asarray(vk, float))
        pin.updateFramePlacements(model, data)
        for wing in vehicle.wings:
            V_f = motion_from_pin(pin.getFrameVelocity(model, data, wing.frame_id, pin.LOCAL))
            oMf = data.oMf[wing.frame_id]
            wind_f = oMf.rotation.T @ w.at(oMf.translation.copy(), float(tk))
            air = air_data(V_f, wind_f)
            out[wing.name][k] = (float(air["alpha"]) if float(air["airspeed2"]) >= min_airspeed ** 2
                                 else np.nan)
    return out


def _joint_rate(trajectory, name: str) -> np.ndarray | None:
    if name not in trajectory.joint_names:
        return None
    return trajectory.v[:, 6 + trajectory.joint_names.index(name)]


def rotor_speed_series(trajectory, vehicle=None) -> tuple[tuple[str, ...], np.ndarray]:
    """Rotor names and speeds (K, n) [rad/s]: the ``rotor_speeds`` input, and the rotors that are
    joints of the model (``direction ·`` joint rate; needs ``vehicle``)."""
    names, cols = [], []
    given = trajectory.input_names.get("rotor_speeds", ())
    for rotor in (vehicle.rotors if vehicle is not None else ()):
        if rotor.name in given:
            names.append(rotor.name)
            cols.append(trajectory.input("rotor_speeds", rotor.name))
        elif rotor.joint_name is not None and _joint_rate(trajectory, rotor.joint_name) is not None:
            names.append(rotor.name)
            cols.append(rotor.direction * _joint_rate(trajectory, rotor.joint_name))
    for name in given:
        if name not in names:
            names.append(name)
            cols.append(trajectory.input("rotor_speeds", name))
    return tuple(names), (np.column_stack(cols) if cols else np.zeros((trajectory.K, 0)))


def actuator_power(trajectory, vehicle) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Names, shaft power ``τ·θ̇`` (K, n) [W] and electrical power ``u·i`` (K, n) [W] (NaN without
    a motor) of the rotors and of the joints driven by ``joint_torques`` (see the module
    docstring; joints driven by ``joint_accelerations`` have no torque in the trajectory and are
    left out)."""
    from .motor import electrical_power, rotor_drag_load

    torques = dict(zip(trajectory.input_names.get("joint_torques", ()),
                       trajectory.inputs.get("joint_torques", np.zeros((trajectory.K, 0))).T))
    rnames, speeds = rotor_speed_series(trajectory, vehicle)
    by_name = {r.name: r for r in vehicle.rotors}
    names, mech, elec = [], [], []
    for i, name in enumerate(rnames):
        rotor, w = by_name.get(name), speeds[:, i]
        if rotor is None:
            continue
        if rotor.joint_name is not None and rotor.joint_name in torques:
            tau = rotor.direction * torques[rotor.joint_name]  # motor torque about the rotor axis
        else:
            tau = rotor_drag_load(rotor, w)  # massless: the motor balances the drag torque
        names.append(name)
        mech.append(tau * w)
        elec.append(electrical_power(rotor.motor, tau, w) if rotor.motor is not None
                    else np.full(trajectory.K, np.nan))
    for j in vehicle.joints:
        if j.role == "rotor" or j.name not in torques or _joint_rate(trajectory, j.name) is None:
            continue
        tau, rate = torques[j.name], _joint_rate(trajectory, j.name)
        names.append(j.name)
        mech.append(tau * rate)
        elec.append(electrical_power(j.motor, tau, rate) if j.motor is not None
                    else np.full(trajectory.K, np.nan))
    if not names:
        return (), np.zeros((trajectory.K, 0)), np.zeros((trajectory.K, 0))
    return tuple(names), np.column_stack(mech), np.column_stack(elec)


def cumulative_energy(t, power) -> np.ndarray:
    """``∫_0^t P dt`` [J] (trapezoid) of a power (K,) [W] on the times ``t`` (K,) [s]."""
    t, p = np.asarray(t, float), np.asarray(power, float)
    steps = 0.5 * (p[1:] + p[:-1]) * np.diff(t)
    return np.concatenate([[0.0], np.cumsum(steps)])


# -- figures ----------------------------------------------------------------------------------
def path_axes(ax, paths, replays=(), labels=None) -> None:
    """Draw 3-D paths (each (K, 3) positions of ``{b}`` in ``{s}`` [m]) on the 3-D axes ``ax``:
    solid lines (labelled by ``labels``), start and end markers, ``replays`` dotted black
    (labelled :data:`REPLAY_LABEL`); axis labels, plain ticks, 1 m minimum spans, a legend."""
    labels = list(labels) if labels is not None else [None] * len(paths)
    for k, (p, lab) in enumerate(zip(paths, labels)):
        p = np.asarray(p, float)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.5, label=lab)
        ax.scatter(*p[0], color="k", s=14, marker="o", label="start" if k == 0 else None)
        ax.scatter(*p[-1], color="r", s=14, marker="s", label="end" if k == 0 else None)
    for k, q in enumerate(replays):
        q = np.asarray(q, float)
        ax.plot(q[:, 0], q[:, 1], q[:, 2], "k:", lw=1.0, label=REPLAY_LABEL if k == 0 else None)
    ax.set_xlabel("x in {s} [m]")
    ax.set_ylabel("y in {s} [m]")
    ax.set_zlabel("z in {s} [m] (up)")
    plain_axis(ax, MIN_SPAN["position"], "xyz")
    spans = [np.ptp(getattr(ax, f"get_{a}lim")()) for a in "xyz"]
    ax.set_box_aspect([max(s, 0.3 * max(spans)) for s in spans])  # near true proportions, none flat
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.02))


def _legend(ax, n: int) -> None:
    ax.legend(fontsize=7, ncol=min(4, max(1, n)), loc="best")


def flight_figure(trajectory, *, title: str, vehicle=None, rotor_speeds=None, power=None,
                  replay=None, path3d: bool = False, wind=None, node_times=None):
    """A figure of a flight, one panel per quantity against ``t`` [s]: position of ``{b}`` in
    ``{s}`` [m]; attitude roll/pitch/yaw (z-y-x) [deg]; angular velocity of ``{b}`` in ``{b}``
    [rad/s]; rotor speeds by name [rad/s]; joint positions [deg or m] (when there are joints that
    are not rotors); wings' angle of attack [deg] (when ``vehicle`` has wings); shaft and
    electrical power [W]; the energy they add up to [J].

    trajectory : :class:`~mavpin.trajectory.Trajectory` (drawn at its samples);
    vehicle : its :class:`~mavpin.description.vehicle.Vehicle` (rotor names and joints, wings,
    power; without it only the state and the inputs are drawn); rotor_speeds : ``(names, (K, n))``
    instead of :func:`rotor_speed_series`; power : ``(names, shaft (K, n), electrical (K, n))``
    instead of :func:`actuator_power`; replay : ``(t, positions (M, 3))`` of a replay through
    Pinocchio, drawn dotted; path3d : add the 3-D path on the left; wind : for the angle of
    attack; node_times : times [s] marked on the position panel (a plan's nodes).
    """
    plt = pyplot()
    tr = trajectory
    rnames, speeds = rotor_speeds if rotor_speeds is not None else rotor_speed_series(tr, vehicle)
    if power is None and vehicle is not None:
        power = actuator_power(tr, vehicle)
    energy = None
    if power is not None and len(power[0]):  # integrated on every sample, before thinning
        energy = (cumulative_energy(tr.t, np.sum(power[1], axis=1)),
                  cumulative_energy(tr.t, np.nansum(power[2], axis=1)) if np.isfinite(power[2]).any() else None)
    idx = _thinned(tr.K)
    if idx is not None:
        tr = _subset(tr, idx)
        speeds = np.asarray(speeds)[idx]
        if power is not None:
            power = (power[0], np.asarray(power[1])[idx], np.asarray(power[2])[idx])
        if energy is not None:
            energy = tuple(None if e is None else e[idx] for e in energy)
    t = tr.t
    joints = joint_series(tr, vehicle)
    alphas = (angles_of_attack(vehicle, t, tr.q, tr.v, wind, MIN_AIRSPEED_ALPHA) if vehicle is not None
              else {})
    rows = ["position", "attitude", "angular_rate", "rotor_speed"]
    rows += ["joint"] if joints else []
    rows += ["alpha"] if alphas else []
    rows += ["power", "energy"] if power is not None and len(power[0]) else []
    n = len(rows)
    fig = plt.figure(figsize=(14.0 if path3d else 7.5, 1.75 * n + 1.0), layout="constrained")
    if path3d:
        left, right = fig.subfigures(1, 2, width_ratios=[1.0, 1.2])
        grid, col = right.add_gridspec(n, 1), 0
    else:
        right, grid, col = fig, fig.add_gridspec(n, 1), 0
    axes, first = {}, None
    for i, row in enumerate(rows):
        axes[row] = right.add_subplot(grid[i, col], sharex=first)
        first = first or axes[row]
    # position (and the replay's, dotted)
    ax = axes["position"]
    for i, lab in enumerate("xyz"):
        line, = ax.plot(t, tr.q[:, i], label=lab)
        if replay is not None:
            ax.plot(replay[0], np.asarray(replay[1])[:, i], ":", color=line.get_color(), lw=1.2)
    if replay is not None:
        ax.plot([], [], "k:", label=REPLAY_LABEL)
    if node_times is not None:
        ax.plot(node_times, np.interp(node_times, t, tr.q[:, 0]), "k.", ms=3, label="nodes (x)")
    ax.set_ylabel("position\nin {s} [m]")
    plain_axis(ax, MIN_SPAN["position"])
    _legend(ax, 5)
    ax = axes["attitude"]
    for i, lab in enumerate(("roll φ", "pitch θ", "yaw ψ")):
        ax.plot(t, np.degrees(attitude_zyx(tr.q)[:, i]), label=lab)
    ax.set_ylabel("attitude [deg]\nRot(z,ψ)Rot(y,θ)Rot(x,φ)", fontsize=8)
    plain_axis(ax, MIN_SPAN["attitude"])
    _legend(ax, 3)
    ax = axes["angular_rate"]
    for i, lab in enumerate(("ωx", "ωy", "ωz")):
        ax.plot(t, tr.v[:, 3 + i], label=lab)
    ax.set_ylabel("angular velocity\nof {b} in {b} [rad/s]", fontsize=8)
    plain_axis(ax, MIN_SPAN["angular_rate"])
    _legend(ax, 3)
    ax = axes["rotor_speed"]
    for i, name in enumerate(rnames):
        ax.plot(t, speeds[:, i], label=name)
    ax.set_ylabel("rotor speed\n[rad/s]")
    plain_axis(ax, MIN_SPAN["rotor_speed"])
    _legend(ax, len(rnames))
    if joints:
        ax = axes["joint"]
        units = {u for _, u, _ in joints}
        for name, unit, x in joints:
            ax.plot(t, np.degrees(x) if unit == "rad" else x, label=name if len(units) == 1 else f"{name} [{unit}]")
        shown = "deg" if units == {"rad"} else ("m" if units == {"m"} else "deg or m")
        ax.set_ylabel(f"joint position\n[{shown}]")
        plain_axis(ax, MIN_SPAN["joint_m"] if units == {"m"} else MIN_SPAN["joint"])
        _legend(ax, len(joints))
    if alphas:
        ax = axes["alpha"]
        for name, a in alphas.items():
            ax.plot(t, np.degrees(a), label=name)
        ax.set_ylabel(f"angle of attack α [deg]\n(airspeed ≥ {MIN_AIRSPEED_ALPHA:g} m/s)", fontsize=8)
        plain_axis(ax, MIN_SPAN["alpha"])
        _legend(ax, len(alphas))
    if "power" in axes:
        names, mech, elec = power
        ax = axes["power"]
        for i, name in enumerate(names):
            ax.plot(t, mech[:, i], lw=0.9, label=f"{name} shaft")
        ax.plot(t, np.sum(mech, axis=1), "k", lw=1.6, label="total shaft τ·θ̇")
        if energy[1] is not None:
            ax.plot(t, np.nansum(elec, axis=1), "k--", lw=1.6, label="total electrical u·i")
        ax.set_ylabel("power [W]")
        plain_axis(ax, MIN_SPAN["power"])
        _legend(ax, len(names) + 2)
        ax = axes["energy"]
        ax.plot(t, energy[0], "k", label="shaft")
        if energy[1] is not None:
            ax.plot(t, energy[1], "k--", label="electrical")
        ax.set_ylabel("energy since\nstart [J]")
        plain_axis(ax, MIN_SPAN["energy"])
        _legend(ax, 2)
    for row in rows[:-1]:
        axes[row].tick_params(labelbottom=False)
    axes[rows[-1]].set_xlabel("t [s]")
    plain_axis(axes[rows[-1]], 0.0, "x")
    if path3d:
        ax3 = left.add_axes((0.0, 0.12, 0.86, 0.8), projection="3d")  # room for the z label
        path_axes(ax3, [tr.q[:, 0:3]], [] if replay is None else [replay[1]], ["planned path"])
        fig.axes_3d = ax3
    fig.suptitle(title, fontsize=10)
    fig.panels = axes  # the time-series axes by quantity, for callers and tests
    return fig


MAX_POINTS = 20_000
"""Most samples a flight figure draws per line; a longer run is thinned to every k-th sample
(and its last) after its energy has been integrated on every sample."""


def _thinned(K: int):
    if K <= MAX_POINTS:
        return None
    step = -(-K // MAX_POINTS)
    return np.unique(np.r_[np.arange(0, K, step), K - 1])


def _subset(tr, idx):
    from .trajectory import Trajectory

    return Trajectory(tr.t[idx], tr.q[idx], tr.v[idx], tr.joint_names, tr.joint_nq, tr.joint_kinds,
                      {g: a[idx] for g, a in tr.inputs.items()}, dict(tr.input_names),
                      {g: ("linear" if r == "hermite" else r) for g, r in tr.input_rules.items()}, {},
                      dict(tr.meta))


def save_figure(fig, path) -> Path:
    """Write ``fig`` to ``path`` (the suffix picks the type: .png, .svg, .pdf …), nothing else;
    close it and return the path written."""
    plt = pyplot()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
