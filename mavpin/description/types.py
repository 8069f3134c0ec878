"""Immutable description objects of a vehicle: rotors, motors, wings, body drag.

These are the *resolved* data of the vehicle file (``docs/vehicle-format.md``): names are
already bound to Pinocchio joint and frame ids of the loaded model. All spatial data are
numpy arrays made read-only; frames and orderings are those of ``docs/conventions.md``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np


def frozen_array(x, shape=None) -> np.ndarray:
    """A float64 copy of ``x`` that cannot be written to (for frozen dataclasses)."""
    a = np.array(x, dtype=float)
    if shape is not None:
        a = a.reshape(shape)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class Motor:
    """DC motor with inductance neglected (thesis eq. 3.1.22): ``u = (R/k) τ + k θ̇``.

    resistance [Ω], torque_constant [N·m/A = V·s/rad], optional limits [V], [A].
    """

    resistance: float
    torque_constant: float
    voltage_max: float | None = None
    current_max: float | None = None


@dataclass(frozen=True, slots=True)
class Servo:
    """A position servo on a joint (``<mavpin:servo>``): it takes a position command ``θ_c`` and
    responds to first order, ``θ̇ = (θ_c − θ) / time_constant``, with ``|θ̇| ≤ rate_max``.

    time_constant ``T_s > 0`` [s]; rate_max ``> 0`` [rad/s or m/s] (default: the URDF
    ``<limit velocity>``, ``inf`` without one); command_lower ≤ command_upper: the range of the
    command [rad or m] (default: the URDF position limits, ``±inf`` for a continuous joint).
    """

    time_constant: float
    rate_max: float = np.inf
    command_lower: float = -np.inf
    command_upper: float = np.inf


@dataclass(frozen=True, slots=True)
class RotorTable:
    """A propeller's measured coefficients against advance ratio (``<mavpin:rotor table="...">``).

    ``J`` (strictly increasing) the advance ratio ``V/(n D)``; ``CT``, ``CP`` the thrust and power
    coefficients ``T/(ρ n² D⁴)``, ``P/(ρ n³ D⁵)`` (``n`` rev/s, ``D`` diameter [m]); ``outside``
    what happens beyond the table (``"clamp"`` or ``"extrapolate"``, as for wing tables).
    """

    file: str
    J: np.ndarray
    CT: np.ndarray
    CP: np.ndarray
    outside: Literal["clamp", "extrapolate"] = "clamp"


@dataclass(frozen=True, slots=True)
class RotorFlow:
    """How a rotor's thrust and torque depend on the air it turns in (:mod:`mavpin.aero.rotor`).

    model : ``"static"`` (thesis eq. 3.1.5, ``k θ̇²`` whatever the flow), ``"momentum"``
        (momentum theory with Glauert's inflow and a linear blade element) or ``"table"``
        (``C_T(J)``, ``C_P(J)`` of a :class:`RotorTable`).
    radius : rotor radius [m] (``momentum`` and ``table``; disc area ``π R²``).
    pitch : geometric pitch [m] of a ``momentum`` rotor (its zero-thrust advance per turn).
    profile_factor : ``K`` of the profile power ``P₀ = P₀,h (1 + K μ²)`` (``μ`` the advance ratio
        in the disc plane), dimensionless.
    rotor_drag : in-plane "rotor drag" coefficient ``c`` [N·s²/(m·rad)]: force ``−c θ̇ v_∥`` at the
        hub against the in-plane airspeed ``v_∥`` (any model; 0 = none).
    table : the coefficient table of a ``table`` rotor.
    """

    model: Literal["static", "momentum", "table"] = "static"
    radius: float | None = None
    pitch: float | None = None
    profile_factor: float = 4.65
    rotor_drag: float = 0.0
    table: RotorTable | None = None

    @property
    def depends_on_air(self) -> bool:
        """True when the wrench depends on the airflow (any model but plain ``static``)."""
        return self.model != "static" or self.rotor_drag > 0.0


STATIC_FLOW = RotorFlow()
"""The thesis's rotor (eq. 3.1.5): thrust and torque ``∝ θ̇²`` in any airflow."""


@dataclass(frozen=True, slots=True)
class RotorCoefficients:
    """What a vehicle file states of a rotor's axis, thrust, drag and speed range, shared by the
    validated :class:`~mavpin.description.extension.RotorSpec` and the resolved :class:`Rotor`
    (attributes as documented there).
    """

    axis: np.ndarray
    direction: int
    spin: int
    k_thrust: np.ndarray
    k_drag: np.ndarray
    speed_min: float
    speed_max: float

    def thrust_wrench_coefficient(self) -> np.ndarray:
        """``C_i = (−K_d r_i, ε_i K_l r_i)`` in ``{ri}``, thesis order (τ, f) (eq. 3.1.5)."""
        r = self.axis
        return np.concatenate([-self.k_drag * r, self.spin * self.k_thrust * r])


@dataclass(frozen=True, slots=True)
class Rotor(RotorCoefficients):
    """One rotor, resolved against the loaded Pinocchio model.

    Attributes
    ----------
    name : unique rotor name.
    kind : ``"joint"`` (rotor body on a joint, present in the model only when the vehicle was
        loaded with ``rotors="bodies"``) or ``"frame"`` (massless rotor on a link).
    joint_name : URDF joint of the rotor body (``None`` for a massless rotor).
    link_name : the rotor link (joint rotors) or the carrier link (massless rotors).
    parent_joint_id : Pinocchio joint whose LOCAL frame carries the rotor frame ``{ri}``; for a
        rotor body in ``"bodies"`` mode this is the rotor joint itself.
    joint_id : Pinocchio id of the rotor joint when it is a joint of the model, else ``None``.
    placement : 4x4 pose ``T_{parent joint, ri}`` of ``{ri}`` at rotor angle zero.
    axis : unit rotor axis ``r_i`` in ``{ri}`` (already multiplied by ``direction``).
    direction : ``±1``, rotor speed = direction · joint velocity (joint rotors).
    spin : thesis ``ε_i`` (``+1``: thrust along ``+axis``).
    k_thrust, k_drag : diagonals of ``K_l`` [N·s²/rad²] and ``K_d`` [N·m·s²/rad²] in ``{ri}``.
    speed_min, speed_max : bounds of the rotor speed ``θ̇_i`` [rad/s].
    motor : its DC motor, if declared.
    frame_id : Pinocchio frame id of ``{ri}`` (an added operational frame).
    flow : its airflow model (:class:`RotorFlow`; default the thesis's static rotor).
    """

    name: str
    kind: Literal["joint", "frame"]
    joint_name: str | None
    link_name: str
    parent_joint_id: int
    joint_id: int | None
    placement: np.ndarray
    motor: Motor | None
    frame_id: int
    flow: RotorFlow = STATIC_FLOW


@dataclass(frozen=True, slots=True)
class AnalyticAero:
    """Parameters of the smooth analytic coefficient model (Beard & McLain ch. 4).

    ``params`` maps the attribute names of ``docs/vehicle-format.md`` to floats; every key
    is present (defaults filled in on load).
    """

    params: tuple[tuple[str, float], ...]

    def get(self, key: str) -> float:
        return dict(self.params)[key]


@dataclass(frozen=True, slots=True)
class TableAero:
    """Tabulated coefficients: ``alpha`` [rad] (and optionally ``beta``) → CL, CD, CY, Cl, Cm, Cn."""

    file: str
    alpha: np.ndarray
    beta: np.ndarray | None
    coefficients: np.ndarray  # (n_alpha, 6) or (n_alpha, n_beta, 6) in order CL CD CY Cl Cm Cn
    outside: Literal["clamp", "extrapolate"] = "clamp"


@dataclass(frozen=True, slots=True)
class Wing:
    """A wing: aerodynamic wrench applied at ``{wα'}`` (its centre of mass).

    parent_joint_id / placement : ``T_{parent joint, wα'}`` (4x4) of the aerodynamic frame.
    area [m²], chord [m], span [m]; ``aero`` is the coefficient model.
    slipstream_rotor / slipstream_fraction : the ``momentum`` rotor whose slipstream washes the
    fraction ``(0, 1]`` of the span (``None`` / 0: none; :func:`mavpin.aero.wing.wing_wrench_in_slipstream`);
    slipstream_placement : ``T_{parent joint, ri}`` (4x4) of that rotor's frame at rotor angle 0.
    """

    name: str
    link_name: str
    parent_joint_id: int
    placement: np.ndarray
    area: float
    chord: float
    span: float
    aero: AnalyticAero | TableAero
    frame_id: int
    slipstream_rotor: str | None = None
    slipstream_fraction: float = 0.0
    slipstream_placement: np.ndarray | None = None

    @property
    def aspect_ratio(self) -> float:
        return self.span**2 / self.area


@dataclass(frozen=True, slots=True)
class BodyDrag:
    """Per-axis linear and quadratic drag of one link (eq. 3.1.7's ``D_b``), link frame."""

    link_name: str
    parent_joint_id: int
    placement: np.ndarray  # T_{parent joint, link}
    linear: np.ndarray
    quadratic: np.ndarray
    angular_linear: np.ndarray
    angular_quadratic: np.ndarray
    frame_id: int


RotorMode = Literal["bodies", "lumped", "ignored"]
"""Thesis Table 3.1 options for rotor bodies:

* ``"bodies"``: rotors with joints are bodies of the multibody model (gyroscopic and reaction
  effects; rotor angles and speeds are part of the state);
* ``"lumped"``: rotor joints are locked; each rotor's mass and inertia is added to its parent;
* ``"ignored"``: rotor joints are locked and their masses and inertias removed.
"""


@dataclass(frozen=True, slots=True)
class JointInfo:
    """A non-root joint of the model (rotor, tilt, wing hinge, arm).

    joint_id : Pinocchio joint id; idx_q/nq, idx_v : its slices of ``q`` and ``v``.
    role : ``rotor`` (a rotor joint), ``tilt`` (revolute/continuous, carries a rotor or wing in its
        subtree), ``arm`` (any other).
    lower, upper : position limits [rad or m] (``±inf`` for continuous joints); effort [N·m or N]
        and velocity limits from the URDF ``<limit>`` (``inf`` when absent or written as 0).
    servo : its position servo (``<mavpin:servo>``, defaults resolved), or ``None``.
    """

    name: str
    joint_id: int
    idx_q: int
    nq: int
    idx_v: int
    role: Literal["rotor", "tilt", "arm", "other"]
    motor: Motor | None = None
    lower: float = -np.inf
    upper: float = np.inf
    effort: float = np.inf
    velocity: float = np.inf  # URDF <limit velocity> [rad/s or m/s]; 0 or absent: no limit
    servo: Servo | None = None


__all__ = [
    "frozen_array", "Motor", "Servo", "Rotor", "RotorFlow", "RotorTable", "STATIC_FLOW", "AnalyticAero", "TableAero", "Wing", "BodyDrag",
    "RotorMode", "JointInfo", "field",
]
