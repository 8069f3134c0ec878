"""What a tracking controller follows: position, velocity, acceleration and yaw in the world frame.

A :class:`Reference` is the desired motion at one time, in ``{s}`` (z up): position ``p`` [m],
velocity ``v`` [m/s], acceleration ``a`` [m/s²] of the body origin, the yaw ``ψ`` [rad] (heading
of the body ``x`` axis about world ``z``), the desired body angular velocity ``ω_b`` [rad/s] in
``{b}`` (feed-forward, zero when unknown) and the positions of the non-rotor joints (tilt/arm,
``vehicle.joints`` order without the rotors; ``None``: hold them at neutral).

Sources (each a callable ``reference(t) -> Reference``):

* :class:`FixedTarget`: a hover at a point with a yaw (``mavpin fly --to X Y Z``);
* :class:`TrajectoryReference`: a :class:`~mavpin.trajectory.Trajectory` (a plan's, a run's):
  resampled once on a fine grid (default 1 ms) — position and attitude on the Lie group
  (:meth:`Trajectory.sample`), velocity ``R_sb v_b`` in ``{s}``, acceleration by central
  differences of that velocity, yaw from ``R_sb`` (``atan2(R[1,0], R[0,0])``, unwrapped), ``ω_b``
  from ``v`` — then interpolated linearly; after its end the last position and yaw are held at
  rest (zero velocity and acceleration).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..state import quaternion_to_rotation


@dataclass(frozen=True, slots=True)
class Reference:
    """The desired motion at one time (module docstring)."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: float
    angular_velocity_b: np.ndarray
    joint_positions: np.ndarray | None = None


class FixedTarget:
    """Hover at ``position`` (3,) [m] in ``{s}`` with heading ``yaw`` [rad], at rest."""

    def __init__(self, position, yaw: float = 0.0):
        p = np.asarray(position, dtype=float).ravel()
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.isfinite(yaw):
            raise ValueError(f"target: position {np.asarray(position).tolist()} m, yaw {yaw!r} rad; give three "
                             "finite numbers [m] in {s} and a finite yaw [rad]")
        self._ref = Reference(p, np.zeros(3), np.zeros(3), float(yaw), np.zeros(3))
        self.duration = 0.0

    def __call__(self, t: float) -> Reference:
        return self._ref

    def positions(self, times) -> np.ndarray:
        """The target position (M, 3) [m] at every one of ``times`` (M,) [s]."""
        return np.repeat(self._ref.position[None, :], np.size(times), axis=0)


def _yaw(R: np.ndarray) -> np.ndarray:
    """Yaw of each (…, 3, 3) rotation: heading of its ``x`` axis about world ``z``, unwrapped."""
    return np.unwrap(np.arctan2(R[..., 1, 0], R[..., 0, 0]))


class TrajectoryReference:
    """A trajectory to track (module docstring). ``joint_names``: the non-rotor joints of the
    controlled vehicle, matched by name to the trajectory's joints (missing ones: neutral)."""

    def __init__(self, trajectory, step: float = 1e-3, joint_names=()):
        self.trajectory = trajectory  # the whole state, for controllers that need more (a model-predictive one)
        t0, T = float(trajectory.t[0]), trajectory.duration
        n = max(2, int(np.ceil(T / step)) + 1)
        ts = t0 + np.linspace(0.0, T, n)
        s = trajectory.sample(ts)
        R = np.array([quaternion_to_rotation(x) for x in s.q[:, 3:7]])
        self.t = ts - t0
        self.position = s.q[:, 0:3].copy()
        self.velocity = np.einsum("kij,kj->ki", R, s.v[:, 0:3])
        self.acceleration = np.gradient(self.velocity, self.t, axis=0) if n > 2 else np.zeros_like(self.velocity)
        self.yaw = _yaw(R)
        self.angular_velocity_b = s.v[:, 3:6].copy()
        self.duration = float(T)
        names = list(trajectory.joint_names)
        self.joints = None
        if joint_names:
            cols = []
            for name in joint_names:
                if name in names:
                    k = names.index(name)
                    iq = 7 + sum(trajectory.joint_nq[:k])
                    if trajectory.joint_nq[k] == 1:
                        cols.append(s.q[:, iq])
                    else:
                        cols.append(np.arctan2(s.q[:, iq + 1], s.q[:, iq]))
                else:
                    cols.append(np.zeros(n))
            self.joints = np.column_stack(cols)

    def __call__(self, t: float) -> Reference:
        if t >= self.duration:
            j = None if self.joints is None else self.joints[-1]
            return Reference(self.position[-1], np.zeros(3), np.zeros(3), float(self.yaw[-1]), np.zeros(3), j)
        t = max(float(t), 0.0)
        k = min(int(np.searchsorted(self.t, t, side="right")) - 1, len(self.t) - 2)
        s = (t - self.t[k]) / (self.t[k + 1] - self.t[k])

        def at(x):
            return (1 - s) * x[k] + s * x[k + 1]

        return Reference(at(self.position), at(self.velocity), at(self.acceleration), float(at(self.yaw)),
                         at(self.angular_velocity_b), None if self.joints is None else at(self.joints))

    def positions(self, times) -> np.ndarray:
        """Reference positions (M, 3) [m] at ``times`` (M,) [s] (held after the end)."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        return np.column_stack([np.interp(times, self.t, self.position[:, i]) for i in range(3)])


__all__ = ["Reference", "FixedTarget", "TrajectoryReference"]
