"""The optimal-control problem, stated independently of any transcription (thesis §4.1).

::

    min  ∫_0^tf Σ_i J_i(θ̇(t)) dt                                       (thesis eq. 4.1.1)
    s.t. X(0) = X_0,  X(tf) = X_f,  X = (T_sb, V_b, θ̇)                 (4.1.2–3)
         θ̇_min ≤ θ̇(t) ≤ θ̇_max                                          (4.1.4)
         G_grav + K diag(θ̇) θ̇ = G V̇ − [ad_V]ᵀ G V,  [V] = T⁻¹ Ṫ          (4.1.5–6)

Poses are 4×4 ``T_sb`` (``{b}`` in the world ``{s}``, ``z`` up), twists ``V_b = (ω, v)`` in
``{b}`` [rad/s, m/s], rotor speeds [rad/s]. Yaw angles use the standard rotation
``Rot(z, ψ)`` (``docs/conventions.md``: positive ``ψ`` turns ``x`` towards ``y``).

Objectives (per unit time, summed over rotors, integrated over the horizon):

* ``"min_torque"``: ``Σ (κ_i θ̇_i²)²`` = ``Σ k_d² θ̇_i⁴`` [N²·m²] (thesis §4.1.1);
* ``"min_energy"``: electrical power ``Σ (R_i/k_i²) τ_i² + θ̇_i τ_i`` [W] with ``τ_i = κ_i θ̇_i²``,
  the motor model of eq. 3.1.22 *without* the thesis's approximation (§4.1.2); needs motors;
* ``"min_thrust2"``: ``Σ f_i²`` [N²] with ``f_i = ‖K_l r_i‖ θ̇_i²``;
* a user callable ``f(speeds, plant) -> scalar`` written with :mod:`mavpin.backend` operations
  (numpy and CasADi), ``speeds`` an (n,) vector [rad/s].
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from mavpin import lie
from mavpin.backend import ops

from .plant import Plant

OBJECTIVES = ("min_torque", "min_energy", "min_thrust2")


class ProblemError(ValueError):
    """An optimal-control problem that cannot be stated (bad target, objective, horizon)."""


@dataclass(frozen=True)
class Objective:
    """A running cost ``L(θ̇)`` per unit time, integrated over the horizon.

    name : ``"min_torque"``, ``"min_energy"``, ``"min_thrust2"`` or ``"custom:<label>"``.
    integrand : ``(speeds, plant) -> scalar``, backend-generic.
    unit : unit of the *integral* (e.g. ``"N²·m²·s"``).
    """

    name: str
    integrand: Callable
    unit: str

    def __call__(self, speeds, plant: Plant):
        return self.integrand(speeds, plant)


def _min_torque(speeds, plant):
    o = ops(speeds)
    tau = plant.rotor_torques(speeds)
    return o.sumsqr(tau)


def _min_thrust2(speeds, plant):
    o = ops(speeds)
    kl = plant.thrust if o.name == "numpy" else o.vec(*plant.thrust)
    return o.sumsqr(kl * speeds * speeds)


def _min_energy(speeds, plant):
    o = ops(speeds)
    tau = plant.rotor_torques(speeds)
    total = 0.0
    for i, m in enumerate(plant.motors):
        total = total + (m.resistance / m.torque_constant**2) * tau[i] ** 2 + speeds[i] * tau[i]
    return total


def make_objective(objective, plant: Plant) -> Objective:
    """An :class:`Objective` from a name, a callable or an :class:`Objective` (checked against ``plant``)."""
    if isinstance(objective, Objective):
        return objective
    if callable(objective):
        label = getattr(objective, "__name__", "user")
        return Objective(f"custom:{label}", objective, "user units·s")
    if objective == "min_torque":
        return Objective("min_torque", _min_torque, "N²·m²·s")
    if objective == "min_thrust2":
        return Objective("min_thrust2", _min_thrust2, "N²·s")
    if objective == "min_energy":
        missing = [n for n, m in zip(plant.rotor_names, plant.motors) if m is None]
        if missing:
            raise ProblemError(
                f"objective 'min_energy' needs a DC motor (resistance, torque_constant) for every rotor; "
                f"vehicle {plant.name!r} ({plant.source}) has none for {missing}. Add <mavpin:motor> "
                f"elements to the vehicle file, or build the plant with explicit motors "
                f"(optimal_control.plant.phantom2_table_4_1(motor=Motor(resistance, torque_constant))).")
        return Objective("min_energy", _min_energy, "J")
    raise ProblemError(f"unknown objective {objective!r}; choose one of {list(OBJECTIVES)} or pass a "
                       f"callable f(speeds, plant) -> scalar")


@dataclass(frozen=True)
class BoundaryState:
    """``X = (T_sb, V_b, θ̇)`` at one end of the horizon: pose 4×4, twist (6,), speeds (n,)."""

    pose: np.ndarray
    twist: np.ndarray
    speeds: np.ndarray


def yaw_pose(position, yaw_rad: float) -> np.ndarray:
    """``T_sb = (Rot(z, ψ), p)`` with the standard ``Rot(z, ψ)`` (``docs/conventions.md``)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return lie.se3(R, np.asarray(position, dtype=float))


def _finite(name: str, x, shape) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != shape:
        raise ProblemError(f"{name} has shape {a.shape}; expected {shape}")
    if not np.all(np.isfinite(a)):
        raise ProblemError(f"{name} must be finite, got {a.tolist()}")
    return a


@dataclass(frozen=True)
class OCProblem:
    """A point-to-point optimal-control problem for a :class:`Plant`.

    plant, duration ``tf`` [s], initial and final :class:`BoundaryState`, rotor-speed bounds
    ``speed_min``/``speed_max`` (n,) [rad/s], and the :class:`Objective`.
    """

    plant: Plant
    duration: float
    initial: BoundaryState
    final: BoundaryState
    speed_min: np.ndarray
    speed_max: np.ndarray
    objective: Objective

    def __post_init__(self):
        n = self.plant.n_rotors
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ProblemError(f"duration must be a positive finite number of seconds, got {self.duration!r}")
        for label, b in (("initial", self.initial), ("final", self.final)):
            T = _finite(f"{label} pose", b.pose, (4, 4))
            R = T[:3, :3]
            if np.linalg.norm(R.T @ R - np.eye(3)) > 1e-9 or np.linalg.det(R) < 0:
                raise ProblemError(f"{label} pose: rotation block is not a rotation matrix: {R.tolist()}")
            _finite(f"{label} twist", b.twist, (6,))
            _finite(f"{label} rotor speeds", b.speeds, (n,))
        lo = _finite("speed_min", self.speed_min, (n,))
        hi = _finite("speed_max", self.speed_max, (n,))
        if np.any(lo < 0) or np.any(hi <= lo):
            raise ProblemError(f"rotor-speed bounds need 0 ≤ speed_min < speed_max, got {lo} and {hi}")

    @property
    def hover_cost(self) -> float:
        """Objective of hovering for the whole horizon at :meth:`Plant.hover_speeds` (normaliser)."""
        return float(self.objective(self.plant.hover_speeds(), self.plant)) * self.duration

    @classmethod
    def point_to_point(cls, plant: Plant, position, yaw_deg: float = 0.0, *, duration: float = 5.0,
                       objective="min_torque", start_position=(0.0, 0.0, 0.0),
                       start_yaw_deg: float = 0.0) -> "OCProblem":
        """Hover at ``start_position`` (yaw ``start_yaw_deg``) to hover at ``position`` [m] in {s}
        with yaw ``yaw_deg`` [deg]: zero twist and hover rotor speeds at both ends (thesis §4.3).

        A hover speed outside ``[speed_min, speed_max]`` is kept as the boundary value: the
        problem is then infeasible and the solver reports so (never a false success).
        """
        p = _finite("target position", position, (3,))
        p0 = _finite("start position", start_position, (3,))
        yaw = float(_finite("target yaw", yaw_deg, ()))
        yaw0 = float(_finite("start yaw", start_yaw_deg, ()))
        obj = make_objective(objective, plant)
        w = -plant.gravity_wrench(np.eye(3))
        u = np.linalg.lstsq(plant.K, w, rcond=None)[0]
        if np.any(u < 0) or np.linalg.norm(plant.K @ u - w) > 1e-9 * max(1.0, np.linalg.norm(w)):
            raise ProblemError(f"vehicle {plant.name!r} cannot hover (no rotor speeds balance gravity)")
        hover = np.sqrt(u)
        zero = np.zeros(6)
        return cls(plant=plant, duration=float(duration),
                   initial=BoundaryState(yaw_pose(p0, np.radians(yaw0)), zero, hover),
                   final=BoundaryState(yaw_pose(p, np.radians(yaw)), zero, hover),
                   speed_min=np.asarray(plant.speed_min, dtype=float),
                   speed_max=np.asarray(plant.speed_max, dtype=float),
                   objective=obj)
