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
* ``"min_power"``: rotor shaft power ``Σ κ_i θ̇_i³`` [W] (drag torque times speed, thesis eq.
  3.1.5), integrated to the mechanical energy [J]; needs no motor data;
* ``"min_thrust2"``: ``Σ f_i²`` [N²] with ``f_i = ‖K_l r_i‖ θ̇_i²``;
* a user callable ``f(speeds, plant) -> scalar`` written with :mod:`mavpin.backend` operations
  (numpy and CasADi), ``speeds`` an (n,) vector [rad/s].

Vehicles with actuated joints (tilt rotors, tilt wings, arms) add the joints' effort: for
``"min_energy"`` the electrical power ``(R/k²) τ_j² + θ̇_j τ_j`` of each joint motor (every joint
needs a motor), for every other objective ``Σ τ_j²`` [N²·m²] (the joint torques of the plan).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from mavpin import lie
from mavpin.backend import ops

from .plant import Plant

OBJECTIVES = ("min_torque", "min_energy", "min_power", "min_thrust2")
POSE_COMPONENTS = ("x", "y", "z", "attitude")
TWIST_COMPONENTS = ("wx", "wy", "wz", "vx", "vy", "vz")
SHORTHANDS = {"position": ("x", "y", "z")}
FREE = (-np.inf, np.inf)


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
    parts: tuple = ()  # ((weight, Objective), ...) of a weighted sum (see weighted_objective)

    def __call__(self, speeds, plant: Plant):
        return self.integrand(speeds, plant)

    def joint_cost(self, tau, theta_dot, plant: Plant, theta_ddot=None, weight: float = 0.0):
        """Running cost of the joints at torques ``tau`` (m,) and rates ``theta_dot`` (m,)
        (module docstring): motor power for ``min_energy``, else ``Σ τ_j²``; plus, for joints
        driven by acceleration, ``weight · Σ θ̈_j²`` (``weight`` =
        :func:`joint_acceleration_weight`, computed once by the caller: it needs a hover solve)."""
        o = ops(tau)
        if self.parts:  # weighted sum: each part's joint cost, the acceleration term once
            total = 0.0
            for w, part in self.parts:
                total = total + w * part.joint_cost(tau, theta_dot, plant)
        elif self.name == "min_energy":
            from mavpin.motor import electrical_power

            total = 0.0
            for k, j in enumerate(plant.joints):
                total = total + electrical_power(j.motor, tau[k], theta_dot[k])
        else:
            total = o.sumsqr(tau)
        if theta_ddot is not None:
            total = total + weight * o.sumsqr(theta_ddot)
        return total


JOINT_ACCELERATION_REFERENCE = 10.0  # rad/s² (or m/s²)
JOINT_ACCELERATION_SHARE = 1e-3


def joint_acceleration_weight(hover_rate: float) -> float:
    """``ε`` of the joint-acceleration term from the objective's cost per second of hovering
    ``hover_rate``: holding a joint acceleration of :data:`JOINT_ACCELERATION_REFERENCE` costs
    :data:`JOINT_ACCELERATION_SHARE` of hovering (keeps servo-driven joints from moving for free
    when their torque costs almost nothing)."""
    return JOINT_ACCELERATION_SHARE * hover_rate / JOINT_ACCELERATION_REFERENCE**2


def _min_torque(speeds, plant):
    o = ops(speeds)
    tau = plant.rotor_torques(speeds)
    return o.sumsqr(tau)


def _min_thrust2(speeds, plant):
    o = ops(speeds)
    kl = plant.thrust if o.name == "numpy" else o.vec(*plant.thrust)
    return o.sumsqr(kl * speeds * speeds)


def _min_energy(speeds, plant):
    from mavpin.motor import electrical_power

    tau = plant.rotor_torques(speeds)
    total = 0.0
    for i, m in enumerate(plant.motors):
        total = total + electrical_power(m, tau[i], speeds[i])
    return total


def _min_power(speeds, plant):
    o = ops(speeds)
    kappa = plant.drag_torque if o.name == "numpy" else o.vec(*plant.drag_torque)
    return o.dot(kappa, speeds * speeds * speeds)


def weighted_objective(weights, plant: Plant) -> Objective:
    """``Σ wᵢ Lᵢ``: the weighted sum of objectives ``weights`` (mapping name, callable or
    :class:`Objective` → weight ``wᵢ ≥ 0``, at least one positive), each checked by
    :func:`make_objective`; the joints cost ``Σ wᵢ`` times each part's joint cost. Its unit is
    that of each part times its weight's (the weights carry the unit conversions)."""
    if not weights:
        raise ProblemError("a weighted objective needs at least one (objective, weight) pair")
    parts = []
    for obj, w in dict(weights).items():
        try:
            w = float(w)
        except (TypeError, ValueError):
            raise ProblemError(f"objective weight of {obj!r} must be a number, got {w!r}") from None
        if not np.isfinite(w) or w < 0:
            raise ProblemError(f"objective weight of {obj!r} must be finite and >= 0, got {w!r}")
        if isinstance(obj, Objective) and obj.parts:
            raise ProblemError("a weighted objective's parts cannot be weighted sums themselves")
        parts.append((w, make_objective(obj, plant)))
    if not any(w > 0 for w, _ in parts):
        raise ProblemError("a weighted objective needs at least one positive weight")

    def integrand(speeds, plant_):
        total = 0.0
        for w, part in parts:
            total = total + w * part(speeds, plant_)
        return total

    name = "weighted:" + "+".join(f"{w:g}*{part.name}" for w, part in parts)
    unit = " + ".join(f"w·{part.unit}" for _, part in parts)
    return Objective(name, integrand, unit, tuple(parts))


def make_objective(objective, plant: Plant) -> Objective:
    """An :class:`Objective` from a name, a callable, an :class:`Objective` or a mapping
    ``{objective: weight}`` (a weighted sum, :func:`weighted_objective`), checked against ``plant``."""
    if isinstance(objective, Objective):
        return objective
    if isinstance(objective, dict):
        return weighted_objective(objective, plant)
    if callable(objective):
        label = getattr(objective, "__name__", "user")
        return Objective(f"custom:{label}", objective, "user units·s")
    if objective == "min_torque":
        return Objective("min_torque", _min_torque, "N²·m²·s")
    if objective == "min_power":
        return Objective("min_power", _min_power, "J")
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
        no_motor = [j.name for j in plant.joints if j.motor is None]
        if no_motor:
            raise ProblemError(
                f"objective 'min_energy' needs a DC motor for every actuated joint; vehicle "
                f"{plant.name!r} has none for joints {no_motor}. Add <mavpin:motor joint=...> elements, "
                f"or use 'min_torque'.")
        return Objective("min_energy", _min_energy, "J")
    raise ProblemError(f"unknown objective {objective!r}; choose one of {list(OBJECTIVES)} or pass a "
                       f"callable f(speeds, plant) -> scalar")


@dataclass(frozen=True)
class BoundaryState:
    """``X = (T_sb, V_b, θ, θ̇_j, θ̇_rotor)`` at one end of the horizon: pose 4×4 ``T_sb``, body
    twist (6,) ``(ω, v)`` in ``{b}``, rotor speeds (n,) [rad/s], joint positions and rates (m,)
    [rad or m, rad/s or m/s] (empty for a rigid vehicle)."""

    pose: np.ndarray
    twist: np.ndarray
    speeds: np.ndarray
    joint_positions: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_rates: np.ndarray = field(default_factory=lambda: np.zeros(0))


def yaw_pitch_rotation(yaw_rad: float, pitch_rad: float = 0.0) -> np.ndarray:
    """``Rot(z, ψ) Rot(y, θ)`` with the standard elementary rotations (``docs/conventions.md``)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    ct, st = np.cos(pitch_rad), np.sin(pitch_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
        [[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])


def yaw_pose(position, yaw_rad: float) -> np.ndarray:
    """``T_sb = (Rot(z, ψ), p)`` with the standard ``Rot(z, ψ)`` (``docs/conventions.md``)."""
    return lie.se3(yaw_pitch_rotation(yaw_rad), np.asarray(position, dtype=float))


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
    ``speed_min``/``speed_max`` (n,) [rad/s], and the :class:`Objective`. The actuated joints'
    position, velocity and effort limits are the plant's (``Plant.joints``, from the URDF);
    ``min_altitude`` [m] bounds the height ``z_s`` of ``{b}`` at every node (``None``: none);
    ``hold_level`` keeps the body level (zero roll and pitch, yaw free) at every node;
    ``wing_stall_limits`` keeps every wing's angle of attack within ``±alpha_stall`` of its
    aerodynamic model at every node (the path constraints of the shooting transcription) once the
    airspeed component that would stall the wing exceeds ``stall_free_speed`` [m/s] (below it a
    wing may stall: a tilt-wing leaves hover with its wings across the flow). Path
    constraints that always hold: joint efforts (servo-driven joints) and the voltage and current
    limits of every motor that declares them. ``max_body_rate`` [rad/s] bounds every component
    of the body angular velocity ``ω`` in ``{b}`` at every node, ``max_joint_rate`` (a number or
    one per joint) [rad/s or m/s] tightens the joints' URDF velocity limits (``None``: no bound
    beyond the URDF's); the replay checks both along the motion. They keep a plan within what its
    integration resolves (a light body yawing at tens of rad/s is integrated coarsely and its
    integration error can be mistaken for thrust) and within a servo's rate.

    ``scene`` (:class:`~optimal_control.scene.Scene`): obstacles the vehicle's bounding sphere
    keeps the scene's margin from at every node, gates passed in order; ``waypoints``
    (:class:`~optimal_control.scene.Waypoint`): positions of ``{b}`` in ``{s}`` [m] held at the
    node nearest their times; ``gate_times`` [s]: when each gate is passed (``None``: the gates'
    own times, else the planner's from the scene-aware guess). See ``docs/scenes.md``.

    Free final time: ``duration_bounds = (lo, hi)`` [s] makes the duration a decision variable
    within them (``duration`` is then its first guess), and the cost
    ``J + time_weight · J_hover_rate · T``, with ``J_hover_rate`` the objective's cost per
    second of hovering: ``time_weight = 0`` is the objective with a free duration, a large
    weight (e.g. 100) a minimum-time flight regularised by the objective.

    Boundary values (``initial``/``final``) are fixed by default. ``initial_bounds`` and
    ``final_bounds`` map component names (:func:`boundary_components`) to ``(lo, hi)``: the
    component at that end then lies in ``[lo, hi]`` instead of at its :class:`BoundaryState`
    value, which stays the initial guess; ``(-inf, inf)`` leaves it free. Components:
    ``x``, ``y``, ``z`` (position of ``{b}`` in the world ``{s}`` [m]), ``attitude`` (free only:
    ``(-inf, inf)``), ``wx wy wz`` [rad/s] and ``vx vy vz`` [m/s] (body twist in ``{b}``), each
    actuated joint's position by its name [rad or m] and its rate as ``"<joint>.rate"`` [rad/s or
    m/s], each rotor's speed by its name [rad/s]; ``"position"`` stands for ``x``, ``y``, ``z``
    (free only). The plant's joint and rotor-speed limits hold at every node as always, so a
    bound reaching beyond them acts as clipped to them; a bound that does not meet them is refused.
    ``final_free`` is the shorthand for final components left free (``("x",)`` is
    ``final_bounds={"x": (-inf, inf)}``); a name in both is refused. Bad names or values raise
    :class:`ProblemError` naming the component and the allowed names.
    """

    plant: Plant
    duration: float
    initial: BoundaryState
    final: BoundaryState
    speed_min: np.ndarray
    speed_max: np.ndarray
    objective: Objective
    min_altitude: float | None = None
    hold_level: bool = False
    wing_stall_limits: bool = False
    final_free: tuple = ()
    stall_free_speed: float = 3.0
    initial_bounds: dict = field(default_factory=dict)
    final_bounds: dict = field(default_factory=dict)
    max_body_rate: float | None = None
    max_joint_rate: object = None
    scene: object = None
    waypoints: tuple = ()
    gate_times: tuple | None = None
    duration_bounds: tuple | None = None
    time_weight: float = 0.0

    def __post_init__(self):
        n, m = self.plant.n_rotors, self.plant.n_joints
        self._check_scene()
        if self.duration_bounds is not None:
            lo, hi = _bound_pair("duration_bounds", self.duration_bounds, "s")
            if not (0 < lo < hi < np.inf):
                raise ProblemError(f"duration_bounds must be 0 < lo < hi < inf [s], got ({lo:g}, {hi:g})")
            object.__setattr__(self, "duration_bounds", (lo, hi))
            if (self.scene is not None and self.scene.gates) or self.waypoints:
                raise ProblemError("a free final time with gates or waypoints is not supported (their nodes' "
                                   "times move with the duration); obstacles are")
        w = float(self.time_weight)
        if not (np.isfinite(w) and w >= 0):
            raise ProblemError(f"time_weight must be finite and >= 0, got {self.time_weight!r}")
        object.__setattr__(self, "time_weight", w)
        if not (np.isfinite(self.duration) and self.duration > 0):
            raise ProblemError(f"duration must be a positive finite number of seconds, got {self.duration!r}")
        for label, b in (("initial", self.initial), ("final", self.final)):
            T = _finite(f"{label} pose", b.pose, (4, 4))
            R = T[:3, :3]
            if np.linalg.norm(R.T @ R - np.eye(3)) > 1e-9 or np.linalg.det(R) < 0:
                raise ProblemError(f"{label} pose: rotation block is not a rotation matrix: {R.tolist()}")
            _finite(f"{label} twist", b.twist, (6,))
            _finite(f"{label} rotor speeds", b.speeds, (n,))
            q = _finite(f"{label} joint positions", b.joint_positions, (m,))
            _finite(f"{label} joint rates", b.joint_rates, (m,))
            for k, j in enumerate(self.plant.joints):
                if not (j.lower - 1e-12 <= q[k] <= j.upper + 1e-12):
                    raise ProblemError(f"{label} position {q[k]:g} of joint {j.name!r} lies outside its "
                                       f"limits [{j.lower:g}, {j.upper:g}] (URDF <limit>)")
        if isinstance(self.final_free, str):
            raise ProblemError(f"final_free must be a sequence of component names, got the string "
                               f"{self.final_free!r}; write ({self.final_free!r},)")
        object.__setattr__(self, "final_free", tuple(self.final_free))
        allowed = boundary_components(self.plant)
        bad = [f for f in self.final_free if f not in allowed and f not in SHORTHANDS]
        if bad:
            raise ProblemError(f"final_free: unknown parts {bad}; choose from "
                               f"{[*SHORTHANDS, *allowed]}")
        for end in ("initial", "final"):
            self.boundary_bounds(end)  # validates
        if self.hold_level:
            for label, b in (("initial", self.initial), ("final", self.final)):
                if abs(b.pose[2, 2] - 1.0) > 1e-12:
                    raise ProblemError(f"hold_level: the {label} attitude is not level")
        if self.max_body_rate is not None and not (np.isfinite(self.max_body_rate) and self.max_body_rate > 0):
            raise ProblemError(f"max_body_rate must be a positive number of rad/s, got {self.max_body_rate!r}")
        if self.max_joint_rate is not None:
            r = np.broadcast_to(np.asarray(self.max_joint_rate, dtype=float), (m,))
            if not np.all(np.isfinite(r) & (r > 0)):
                raise ProblemError(f"max_joint_rate must be positive and finite (one number or one per joint), "
                                   f"got {self.max_joint_rate!r}")
        for label, b in (("initial", self.initial), ("final", self.final)):
            if self.max_body_rate is not None and np.any(np.abs(b.twist[0:3]) > self.max_body_rate):
                raise ProblemError(f"the {label} body rate {b.twist[0:3].tolist()} rad/s exceeds max_body_rate "
                                   f"{self.max_body_rate:g} rad/s")
            if m and np.any(np.abs(b.joint_rates) > self.joint_rate_limits):
                raise ProblemError(f"the {label} joint rates {b.joint_rates.tolist()} exceed the joint rate limits "
                                   f"{self.joint_rate_limits.tolist()}")
        if self.min_altitude is not None and not np.isfinite(self.min_altitude):
            raise ProblemError(f"min_altitude must be finite [m], got {self.min_altitude!r}")
        lo = _finite("speed_min", self.speed_min, (n,))
        hi = _finite("speed_max", self.speed_max, (n,))
        if np.any(lo < 0) or np.any(hi < lo) or np.any((hi == lo) & (hi != 0)):
            raise ProblemError(f"rotor-speed bounds need 0 ≤ speed_min < speed_max (or both 0 for a "
                               f"failed rotor), got {lo} and {hi}")

    def _check_scene(self) -> None:
        """``scene`` (:class:`~optimal_control.scene.Scene` or ``None``), ``waypoints`` (a sequence
        of :class:`~optimal_control.scene.Waypoint`, times within the horizon) and ``gate_times``
        (one time [s] per gate of the scene, or ``None``: each gate's own time, else the planner's
        from the scene-aware guess)."""
        from .scene import Scene, Waypoint

        if self.scene is not None and not isinstance(self.scene, Scene):
            raise ProblemError(f"scene must be an optimal_control.scene.Scene, got {type(self.scene).__name__}")
        wps = tuple(self.waypoints)
        for w in wps:
            if not isinstance(w, Waypoint):
                raise ProblemError(f"waypoints must be optimal_control.scene.Waypoint objects, got {type(w).__name__}")
            if w.time is not None and not w.time < self.duration:
                raise ProblemError(f"waypoint time {w.time:g} s is not within the horizon (0, {self.duration:g}) s")
        object.__setattr__(self, "waypoints", wps)
        if self.gate_times is not None:
            gates = () if self.scene is None else self.scene.gates
            t = tuple(float(x) for x in self.gate_times)
            if len(t) != len(gates) or not all(0 < x < self.duration for x in t) or list(t) != sorted(t):
                raise ProblemError(f"gate_times must give one increasing time in (0, {self.duration:g}) s per "
                                   f"gate ({len(gates)}), got {list(t)}")
            object.__setattr__(self, "gate_times", t)

    def boundary_bounds(self, end: str) -> dict:
        """The components of the ``"initial"`` or ``"final"`` state that are not fixed:
        ``{name: (lo, hi)}`` in the units of :func:`boundary_components` (``(-inf, inf)``: free),
        shorthands expanded, ``final_free`` merged, each bound intersected with the plant's limits
        for joints and rotor speeds. Raises :class:`ProblemError` for a bad name or value."""
        if end not in ("initial", "final"):
            raise ProblemError(f"boundary_bounds: end must be 'initial' or 'final', got {end!r}")
        given = self.initial_bounds if end == "initial" else self.final_bounds
        option = f"{end}_bounds"
        if not isinstance(given, dict):
            raise ProblemError(f"{option} must be a dictionary {{component: (lo, hi)}}, got "
                               f"{type(given).__name__}")
        allowed = boundary_components(self.plant)
        out: dict = {}

        def put(name, lo, hi, where):
            if name in out:
                raise ProblemError(f"{where}: component {name!r} is given twice (through a shorthand "
                                   f"or final_free)")
            out[name] = (lo, hi)

        for name, value in given.items():
            if name not in allowed and name not in SHORTHANDS:
                raise ProblemError(f"{option}: unknown component {name!r}; choose from "
                                   f"{[*SHORTHANDS, *allowed]}")
            lo, hi = _bound_pair(f"{option}[{name!r}]", value, _unit(self.plant, name))
            if (name in SHORTHANDS or name == "attitude") and (lo, hi) != FREE:
                raise ProblemError(f"{option}[{name!r}]: {name} can only be left free, (-inf, inf); "
                                   + ("bound the axes 'x', 'y', 'z' one by one" if name in SHORTHANDS
                                      else "an attitude range is not supported"))
            for part in SHORTHANDS.get(name, (name,)):
                put(part, lo, hi, option)
        if end == "final":
            for name in self.final_free:
                for part in SHORTHANDS.get(name, (name,)):
                    put(part, *FREE, "final_free and final_bounds")
        return {name: self._clipped(option, name, lo, hi) for name, (lo, hi) in out.items()}

    def _clipped(self, option: str, name: str, lo: float, hi: float) -> tuple[float, float]:
        """``[lo, hi]`` of a joint or rotor intersected with the plant's limits (others as given)."""
        plant = self.plant
        limit = None
        if name in plant.rotor_names:
            i = plant.rotor_names.index(name)
            limit, what = (float(self.speed_min[i]), float(self.speed_max[i])), "rotor-speed bounds"
        elif name.endswith(".rate") and name[:-5] in plant.joint_names:
            j = plant.joints[plant.joint_names.index(name[:-5])]
            v = j.velocity if j.velocity > 0 else np.inf
            limit, what = (-v, v), "velocity limit (URDF <limit velocity>)"
        elif name in plant.joint_names:
            j = plant.joints[plant.joint_names.index(name)]
            limit, what = (j.lower, j.upper), "position limits (URDF <limit>)"
        if limit is None:
            return lo, hi
        a, b = max(lo, limit[0]), min(hi, limit[1])
        if a > b:
            raise ProblemError(f"{option}[{name!r}] = [{lo:g}, {hi:g}] {_unit(plant, name)} does not meet "
                               f"the {what} [{limit[0]:g}, {limit[1]:g}]")
        return a, b

    @property
    def joint_rate_limits(self) -> np.ndarray:
        """(m,) joint rate bounds [rad/s or m/s]: the URDF velocity limit (``inf`` when it gives
        none), tightened by the servos' ``rate_max`` (``plant.actuation == "servo"``) and by
        ``max_joint_rate``."""
        urdf = np.array([j.velocity if j.velocity > 0 else np.inf for j in self.plant.joints], dtype=float)
        if self.plant.actuation == "servo":
            urdf = np.minimum(urdf, [j.servo.rate_max for j in self.plant.joints])
        if self.max_joint_rate is None:
            return urdf
        return np.minimum(urdf, np.broadcast_to(np.asarray(self.max_joint_rate, dtype=float), urdf.shape))

    @property
    def hover_cost(self) -> float:
        """Objective of hovering for the whole horizon at :meth:`Plant.hover_speeds` (normaliser)."""
        return float(self.objective(self.plant.hover_speeds(bounded=False), self.plant)) * self.duration

    @classmethod
    def between(cls, plant: Plant, initial: BoundaryState, final: BoundaryState, *, duration: float = 5.0,
                objective="min_torque", **options) -> "OCProblem":
        """From ``initial`` to ``final`` (e.g. from :mod:`optimal_control.targets`: a static hover,
        a trimmed flight, a frame target) in ``duration`` [s]; ``options`` as the fields
        (``min_altitude``, ``hold_level``, ``wing_stall_limits``, ``final_free``,
        ``initial_bounds``, ``final_bounds``, ``max_body_rate``, ``max_joint_rate``)."""
        return cls(plant=plant, duration=float(duration), initial=initial, final=final,
                   speed_min=np.asarray(plant.speed_min, dtype=float),
                   speed_max=np.asarray(plant.speed_max, dtype=float),
                   objective=make_objective(objective, plant), **options)

    @classmethod
    def point_to_point(cls, plant: Plant, position, yaw_deg: float = 0.0, *, duration: float = 5.0,
                       objective="min_torque", start_position=(0.0, 0.0, 0.0),
                       start_yaw_deg: float = 0.0, pitch_deg: float = 0.0, start_joints=None,
                       target_joints=None, min_altitude: float | None = None,
                       hold_level: bool = False, wing_stall_limits: bool = False,
                       initial_bounds=None, final_bounds=None, final_free=(),
                       max_body_rate: float | None = None, max_joint_rate=None, scene=None,
                       waypoints=(), duration_bounds=None, time_weight: float = 0.0) -> "OCProblem":
        """Hover at ``start_position`` (yaw ``start_yaw_deg``) to hover at ``position`` [m] in
        ``{s}`` with yaw ``yaw_deg`` [deg] and pitch ``pitch_deg`` [deg] (``Rot(z, ψ) Rot(y, θ)``):
        zero twist, joints at rest at ``start_joints``/``target_joints`` (m,) [rad or m] (default:
        zero, the URDF's neutral configuration), and at both ends the hover rotor speeds of that
        pose and configuration (thesis §4.3). ``initial_bounds``, ``final_bounds``, ``final_free``:
        components of the ends that are bounded or free (see :class:`OCProblem`); ``scene`` and
        ``waypoints``: obstacles, gates and positions to pass (``docs/scenes.md``);
        ``duration_bounds``, ``time_weight``: a free final time (see :class:`OCProblem`).

        Raises :class:`ProblemError` (naming the reason: allocation rank, an unbalanced moment) when
        no rotor speeds within the bounds hold the vehicle at an end.
        """
        from .plant import PlantError

        p = _finite("target position", position, (3,))
        p0 = _finite("start position", start_position, (3,))
        yaw = float(_finite("target yaw", yaw_deg, ()))
        yaw0 = float(_finite("start yaw", start_yaw_deg, ()))
        pitch = float(_finite("target pitch", pitch_deg, ()))
        for label, a in (("target yaw", yaw), ("start yaw", yaw0), ("target pitch", pitch)):
            if abs(a) > 3600:
                raise ProblemError(f"{label} {a:g}° is beyond ±3600° (ten turns); give an angle in degrees")
        m = plant.n_joints
        q0 = np.zeros(m) if start_joints is None else _finite("start joint positions", start_joints, (m,))
        qf = np.zeros(m) if target_joints is None else _finite("target joint positions", target_joints, (m,))
        obj = make_objective(objective, plant)
        T0, Tf = yaw_pose(p0, np.radians(yaw0)), yaw_pose(p, np.radians(yaw))
        if pitch:
            c, s = np.cos(np.radians(pitch)), np.sin(np.radians(pitch))
            Tf[:3, :3] = Tf[:3, :3] @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        Rf = None if not pitch else Tf[:3, :3]
        try:
            hover0 = _hover(plant, q0, None)
            hoverf = hover0 if (np.allclose(q0, qf) and not pitch) else _hover(plant, qf, Rf)
        except PlantError as exc:
            raise ProblemError(f"infeasible: {exc}") from exc
        zero = np.zeros(6)
        return cls(plant=plant, duration=float(duration),
                   initial=BoundaryState(T0, zero, hover0, q0, np.zeros(m)),
                   final=BoundaryState(Tf, zero, hoverf, qf, np.zeros(m)),
                   speed_min=np.asarray(plant.speed_min, dtype=float),
                   speed_max=np.asarray(plant.speed_max, dtype=float),
                   objective=obj, min_altitude=min_altitude, hold_level=bool(hold_level),
                   wing_stall_limits=bool(wing_stall_limits), final_free=final_free,
                   initial_bounds=dict(initial_bounds or {}), final_bounds=dict(final_bounds or {}),
                   max_body_rate=max_body_rate, max_joint_rate=max_joint_rate, scene=scene,
                   waypoints=tuple(waypoints), duration_bounds=duration_bounds, time_weight=time_weight)


def boundary_components(plant: Plant) -> tuple[str, ...]:
    """Names of the boundary-state components that can be bounded or left free (see
    :class:`OCProblem`): ``x y z`` [m, {s}], ``attitude``, ``wx wy wz`` [rad/s] and ``vx vy vz``
    [m/s] in {b}, each joint's name [rad or m] and ``"<joint>.rate"`` [rad/s or m/s], each rotor's
    name [rad/s]."""
    return (*POSE_COMPONENTS, *TWIST_COMPONENTS, *plant.joint_names,
            *(f"{j}.rate" for j in plant.joint_names), *plant.rotor_names)


def _unit(plant: Plant, name: str) -> str:
    """The unit of a boundary component (:func:`boundary_components`)."""
    if name in ("x", "y", "z", "position"):
        return "m"
    if name == "attitude":
        return "rad"
    if name in TWIST_COMPONENTS:
        return "rad/s" if name.startswith("w") else "m/s"
    if name in plant.rotor_names:
        return "rad/s"
    return "rad/s or m/s" if name.endswith(".rate") else "rad or m"  # revolute or prismatic joint


def _bound_pair(where: str, value, unit: str) -> tuple[float, float]:
    """``(lo, hi)`` as floats: two numbers, not NaN, ``lo ≤ hi``, ``lo < +inf``, ``hi > −inf``."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ProblemError(f"{where} must be a pair (lo, hi) of numbers [{unit}] (-inf/inf for no "
                           f"bound), got {value!r}") from None
    if np.isnan(lo) or np.isnan(hi):
        raise ProblemError(f"{where} = ({lo}, {hi}): bounds must be numbers or ±inf, not NaN")
    if lo > hi:
        raise ProblemError(f"{where} = ({lo:g}, {hi:g}) [{unit}]: lo must not exceed hi")
    if lo == np.inf or hi == -np.inf:
        raise ProblemError(f"{where} = ({lo:g}, {hi:g}) [{unit}]: an empty range")
    return lo, hi


def _hover(plant: Plant, theta, R_sb):
    """Hover speeds within the bounds; if only ``speed_max`` is in the way, the unbounded ones
    (the planner then reports the boundary condition infeasible, naming the speeds)."""
    from .plant import PlantError

    try:
        return plant.hover_speeds(theta, R_sb)
    except PlantError:
        return plant.hover_speeds(theta, R_sb, bounded=False)
