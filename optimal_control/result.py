"""The outcome of one solve: trajectories, solver statistics, constraint violation, timings.

A :class:`PlanResult` never claims a success it did not get: :attr:`PlanResult.success` is
true only when the solver itself reported success (IPOPT ``return_status == "Solve_Succeeded"``,
fatrop ``success``), the maximum constraint violation, recomputed here from the NLP at the
returned point, is at most :attr:`PlanResult.tolerance`, **and**, when the plan was replayed
through Pinocchio (:mod:`.replay`; the planner does so by default), the replay reached the
final condition within :attr:`PlanResult.final_tolerance` and kept every limit along the way.
What failed is listed in :attr:`PlanResult.failures` (and in ``as_dict()["failures"]``).

Trajectories are sampled at the ``N + 1`` nodes ``t_k = k tf / N``: poses ``T_sb`` (4×4),
body twists ``V_b = (ω, v)`` [rad/s, m/s] in ``{b}``, rotor speeds [rad/s]. Between nodes the
rotor speeds follow :attr:`PlanResult.speed_function` exactly as the transcription implies
(piecewise linear for multiple shooting, cubic B-spline for the thesis transcription).

:attr:`PlanResult.trajectory` is the plan as a :class:`mavpin.trajectory.Trajectory`, the type
:func:`mavpin.simulate` returns too (and replays: ``mavpin.simulate(vehicle, result.trajectory)``).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class FinalTolerance:
    """How close the Pinocchio replay must end to the final condition for a plan to succeed.

    position [m], rotation [rad] (angle of ``R_endᵀ R_target``), linear [m/s] and angular
    [rad/s] velocity (each the norm of the difference), joint positions [rad or m] and rates
    [rad/s or m/s] (largest difference). The joint tolerances are also how far a joint may pass its
    position or velocity limit between the nodes along the replay (the NLP bounds the nodes).
    """

    position: float = 1e-3
    rotation: float = 1e-3
    linear_velocity: float = 1e-3
    angular_velocity: float = 1e-3
    joint_position: float = 1e-3
    joint_rate: float = 1e-3


@dataclass
class ReplayReport:
    """Independent check of a plan: its inputs replayed through Pinocchio (see :mod:`.replay`).

    position_error [m], rotation_error [rad] (angle of ``R_endᵀ R_target``), twist_error
    (‖V_end − V_target‖, rad/s and m/s mixed), angular/linear velocity errors [rad/s, m/s],
    joint position and rate errors (largest, rad or m), objective recomputed on the replay, steps
    used, and ``limit_violations``: every limit the replayed motion broke (joint positions and
    rates, minimum altitude), as readable strings.
    """

    position_error: float
    rotation_error: float
    twist_error: float
    objective: float
    steps: int
    integrator: str
    times: np.ndarray = field(repr=False)
    positions: np.ndarray = field(repr=False)
    angular_velocity_error: float = 0.0
    linear_velocity_error: float = 0.0
    joint_position_error: float = 0.0
    joint_rate_error: float = 0.0
    limit_violations: list = field(default_factory=list)
    max_joint_torques: np.ndarray | None = None  # largest |τ_j| along the replay [N·m or N]
    interval_defects: tuple | None = None  # (max m, max rad, summed m) replaying each interval alone, on a miss
    final_conditions: str = ""  # the final components that are bounded or free (replay.final_errors)
    max_body_rate: float | None = None  # largest |ω_i| in {b} along the replay [rad/s] (when bounded)
    scene: dict | None = None  # closest approaches, gate passages, waypoint misses (scene.scene_report)

    def misses(self, tol: FinalTolerance) -> list[str]:
        """What of the final condition the replay missed by more than ``tol`` (empty: reached)."""
        out = []
        for label, err, lim, unit in (("position", self.position_error, tol.position, "m"),
                                      ("rotation", self.rotation_error, tol.rotation, "rad"),
                                      ("linear velocity", self.linear_velocity_error, tol.linear_velocity, "m/s"),
                                      ("angular velocity", self.angular_velocity_error, tol.angular_velocity, "rad/s"),
                                      ("joint positions", self.joint_position_error, tol.joint_position, "rad or m"),
                                      ("joint rates", self.joint_rate_error, tol.joint_rate, "rad/s or m/s")):
            if not err <= lim:
                out.append(f"replay misses the final {label} by {err:.3g} {unit} (tolerance {lim:g})")
        if out and self.final_conditions:
            out.append(f"final components {self.final_conditions}")
        if out and self.interval_defects is not None:
            dp, dr, total = self.interval_defects
            unstable = dp <= tol.position and dr <= tol.rotation and self.position_error > 3 * total + tol.position
            why = ("far below the miss, so the open-loop motion is unstable: the plan agrees with the "
                   "dynamics but needs feedback to be flown" if unstable
                   else "of the order of the miss, so the plan's own integration is too coarse: use more "
                        "intervals or --steps")
            out.append(f"each interval replayed alone from the plan's nodes ends within {dp:.2g} m and "
                       f"{dr:.2g} rad ({total:.2g} m summed over the intervals), {why}")
        return out

    def as_dict(self) -> dict:
        return {"position_error_m": self.position_error, "rotation_error_rad": self.rotation_error,
                "twist_error": self.twist_error, "linear_velocity_error_m_s": self.linear_velocity_error,
                "angular_velocity_error_rad_s": self.angular_velocity_error,
                "joint_position_error": self.joint_position_error, "joint_rate_error": self.joint_rate_error,
                "limit_violations": list(self.limit_violations),
                "interval_defects_max_m_max_rad_sum_m": None if self.interval_defects is None else list(self.interval_defects),
                "final_conditions": self.final_conditions, "max_body_rate_rad_s": self.max_body_rate,
                "scene": self.scene,
                "objective": self.objective, "steps": self.steps, "integrator": self.integrator,
                "final_position_m": None if len(self.positions) == 0 else np.asarray(self.positions[-1]).tolist()}


@dataclass(frozen=True)
class ServoCommand:
    """The position commands ``θ_c(t)`` [rad or m] of a plan's first-order servos
    (``actuation="servo"``; ``docs/optimal-control.md``, "Servo joints").

    On interval ``k`` (``t_k ≤ t ≤ t_{k+1}``, ``τ = t − t_k``) the plan's joint moves on the parabola
    ``θ = θ_k + θ̇_k τ + ½ θ̈_k τ²`` (``θ̈_k`` its piecewise-constant control), so the command
    ``θ_c = θ + T_s θ̇`` for which the servo law ``θ̇ = (θ_c − θ)/T_s`` reproduces it is
    ``θ_c = θ_k + θ̇_k τ + ½ θ̈_k τ² + T_s (θ̇_k + θ̈_k τ)``, continuous, its rate
    ``θ̇_c = θ̇ + T_s θ̈`` jumping at the nodes by ``T_s Δθ̈``. ``time_constants`` are the ``T_s``
    of the plant the plan was made for, frozen here: a replay on a plant whose servos differ
    feeds them this command and shows the difference.

    times (N+1,) [s]; theta, theta_dot (N+1, m) the plan's joint states; theta_ddot (N, m) its
    joint accelerations per interval; time_constants (m,) [s]; joint_names.
    """

    times: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    time_constants: np.ndarray
    joint_names: tuple = ()

    @property
    def nodes(self) -> np.ndarray:
        """(N+1, m) the command at the nodes, ``θ_k + T_s θ̇_k``."""
        return self.theta + self.time_constants[None, :] * self.theta_dot

    def interval(self, t: float) -> int:
        """The interval ``k`` that holds time ``t`` (the last one for ``t = t_f``)."""
        N = len(self.times) - 1
        return int(min(max(np.searchsorted(self.times, t, side="right") - 1, 0), N - 1))

    def local(self, k: int, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(θ_c, θ̇_c)`` (m,) at time ``t`` on interval ``k`` (its formula, also at the nodes)."""
        tau = t - self.times[k]
        a, v, x, T = self.theta_ddot[k], self.theta_dot[k], self.theta[k], self.time_constants
        return x + v * tau + 0.5 * a * tau * tau + T * (v + a * tau), v + a * tau + T * a

    def __call__(self, t: float) -> np.ndarray:
        """``θ_c(t)`` (m,) [rad or m]."""
        return self.local(self.interval(t), t)[0]

    def rate(self, t: float) -> np.ndarray:
        """``θ̇_c(t)`` (m,) [rad/s or m/s] (at a node: the rate on the interval that starts there)."""
        return self.local(self.interval(t), t)[1]

    def node_slopes(self) -> np.ndarray:
        """(N+1, m) slopes at the nodes for a cubic Hermite through :attr:`nodes`: the mean of the
        rates on the two sides (one-sided at the ends). The Hermite cubic is then within
        ``0.15 h T_s |Δθ̈|`` of the command on an interval of length ``h`` next to an acceleration
        jump ``Δθ̈`` (exact where ``θ̈`` does not jump)."""
        T = self.time_constants[None, :]
        left = self.theta_dot[1:] + T * self.theta_ddot  # end of interval k, node k+1
        right = self.theta_dot[:-1] + T * self.theta_ddot  # start of interval k, node k
        mid = 0.5 * (left[:-1] + right[1:])
        return np.concatenate([right[:1], mid, left[-1:]], axis=0)

    def as_dict(self) -> dict:
        return {"joint_names": list(self.joint_names), "time_constants_s": self.time_constants.tolist(),
                "nodes": self.nodes.tolist(), "rule": "theta_k + T_s theta_dot_k at the nodes; between "
                "them theta + T_s theta_dot along the plan's joint parabola"}


@dataclass
class PlanResult:
    """Trajectories and statistics of one optimal-control solve.

    With ``actuation="servo"``, :attr:`servo_command` holds the servos' position commands
    (:class:`ServoCommand`, built when the result is)."""

    transcription: str
    solver: str
    N: int
    duration: float
    times: np.ndarray  # (N+1,) [s]
    poses: np.ndarray  # (N+1, 4, 4) T_sb
    twists: np.ndarray  # (N+1, 6) V_b = (ω, v) in {b}
    speeds: np.ndarray  # (N+1, n) rotor speeds [rad/s]
    speed_function: Callable[[float], np.ndarray] = field(repr=False)
    speed_interpolation: str = "linear"
    status: str = ""
    solver_success: bool = False
    iterations: int = 0
    objective: float = float("nan")
    hover_cost: float = float("nan")
    max_constraint_violation: float = float("inf")
    tolerance: float = 1e-8
    solve_time: float = float("nan")  # perf_counter around the solver call [s]
    solver_wall_time: float = float("nan")  # the solver's own t_wall [s]
    build_time: float = float("nan")  # NLP construction (excluded from solve_time) [s]
    message: str = ""
    objective_name: str = ""
    target_pose: np.ndarray | None = field(default=None, repr=False)
    target_twist: np.ndarray | None = field(default=None, repr=False)
    replay: ReplayReport | None = None
    plant: object = field(default=None, repr=False)
    extra: dict = field(default_factory=dict, repr=False)
    final_tolerance: FinalTolerance = field(default_factory=FinalTolerance)
    joint_names: tuple = ()
    joint_positions: np.ndarray | None = field(default=None, repr=False)  # (N+1, m) [rad or m]
    joint_rates: np.ndarray | None = field(default=None, repr=False)  # (N+1, m)
    joint_torques: np.ndarray | None = field(default=None, repr=False)  # (N, m), piecewise constant
    target_joint_positions: np.ndarray | None = field(default=None, repr=False)
    target_joint_rates: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self):
        if (self.extra.get("joint_actuation") == "servo" and "servo_command" not in self.extra
                and self.joint_positions is not None and self.plant is not None):
            self.extra["servo_command"] = ServoCommand(
                np.asarray(self.times, dtype=float), np.asarray(self.joint_positions, dtype=float),
                np.asarray(self.joint_rates, dtype=float), np.asarray(self.extra["joint_inputs"], dtype=float),
                np.asarray(self.plant.servo_time_constants, dtype=float), tuple(self.joint_names))

    @property
    def servo_command(self) -> ServoCommand | None:
        """The servos' position commands of a ``actuation="servo"`` plan (``None`` otherwise)."""
        return self.extra.get("servo_command")

    @property
    def failures(self) -> list[str]:
        """Everything that keeps this plan from success (empty list: success)."""
        out = []
        if not self.solver_success:
            out.append(f"solver did not succeed ({self.status})")
        if not self.max_constraint_violation <= self.tolerance:
            out.append(f"constraint violation {self.max_constraint_violation:.3g} above {self.tolerance:g}")
        if self.replay is not None:
            out += self.replay.misses(self.final_tolerance)
            out += list(self.replay.limit_violations)
        return out

    @property
    def verified(self) -> bool:
        """Whether the plan was replayed through Pinocchio (:mod:`.replay`)."""
        return self.replay is not None

    @property
    def success(self) -> bool:
        """Solver success, constraint violation ≤ tolerance and, when the plan was replayed, the
        replay reached the final condition and kept the limits (:attr:`failures` is empty)."""
        return not self.failures

    @property
    def objective_ratio(self) -> float:
        """Objective divided by the cost of hovering for the whole horizon."""
        return self.objective / self.hover_cost if self.hover_cost > 0 else float("nan")

    @property
    def plan_time(self) -> float:
        """``solve_time`` plus the time the planner took to make the default initial guess [s]
        (``extra["guess_time"]``; zero when the caller passed a guess)."""
        return self.solve_time + float(self.extra.get("guess_time", 0.0))

    @property
    def positions(self) -> np.ndarray:
        return self.poses[:, :3, 3]

    @property
    def trajectory(self):
        """The plan at its ``N + 1`` nodes as a :class:`mavpin.trajectory.Trajectory`.

        ``q``, ``v`` in the Pinocchio order of the plant's vehicle model (converted from the poses
        and thesis twists ``(ω, v)`` by :class:`mavpin.state.VehicleState`; the Table 4.1 plant
        without a vehicle: a free flyer alone). Inputs with the hold rules of the transcription
        (the replay, :mod:`.replay`, applies them the same way):

        * ``rotor_speeds`` [rad/s] by rotor name: ``"linear"`` between nodes for multiple
          shooting (the rotor accelerations are piecewise constant), ``"hermite"`` with the
          spline's slopes for the thesis spline transcription;
        * ``joint_accelerations`` [rad/s² or m/s²] (acceleration and servo actuations) or
          ``joint_torques`` [N·m or N] (torque actuation) by joint name: ``"hold"``, constant over
          each interval, the last node repeating the last interval's value;
        * ``servo_command`` [rad or m] by joint name (servo actuation): the command at the nodes,
          ``"hermite"`` with :meth:`ServoCommand.node_slopes` (exact between nodes where the joint
          acceleration does not jump; :attr:`servo_command` is the exact command);
        * rotor-body plans: ``joint_torques`` ``direction ·`` motor torque of each rotor joint
          (``"hold"``); the rotor angles in ``q`` (which the dynamics do not depend on) are the
          trapezoid integral of the speeds from zero.

        ``meta``: ``vehicle``, ``vehicle_file``, ``rotor_model``, ``source = "plan"``,
        ``transcription``, ``solver``, ``N``, ``success``.
        """
        from mavpin.trajectory import Trajectory

        return _plan_trajectory(self, Trajectory)

    def summary(self) -> str:
        verdict = ("SUCCESS" if self.verified else "SOLVED (not replayed)") if self.success else "NOT SOLVED"
        s = (f"{verdict}: {self.transcription}/{self.solver} N={self.N} status={self.status} "
             f"iter={self.iterations} objective={self.objective:.6g} ({self.objective_ratio:.6f}× hover) "
             f"max violation={self.max_constraint_violation:.2e} solve={1e3 * self.solve_time:.1f} ms")
        if self.extra.get("duration_bounds") is not None:
            lo, hi = self.extra["duration_bounds"]
            s += (f" duration={self.duration:.4f} s (free in [{lo:g}, {hi:g}] s, time weight "
                  f"{self.extra.get('time_weight', 0.0):g})")
        if self.replay is not None:
            s += (f"; replay: |Δp|={self.replay.position_error:.2e} m, |ΔR|={self.replay.rotation_error:.2e} rad, "
                  f"|ΔV|={self.replay.twist_error:.2e}, objective {self.replay.objective:.6g}")
        if self.message:
            s += f" — {self.message}"
        if self.replay is not None:
            checks = self.replay.misses(self.final_tolerance) + list(self.replay.limit_violations)
            if checks:
                s += " — " + "; ".join(checks)
        return s

    def as_dict(self, trajectories: bool = True) -> dict:
        d = {
            "transcription": self.transcription, "solver": self.solver, "N": self.N,
            "duration_s": self.duration, "objective_name": self.objective_name,
            "success": self.success, "verified_by_replay": self.verified, "failures": self.failures,
            "final_tolerance": asdict(self.final_tolerance),
            "solver_success": self.solver_success, "status": self.status,
            "iterations": self.iterations, "objective": self.objective, "hover_cost": self.hover_cost,
            "objective_over_hover": self.objective_ratio,
            "max_constraint_violation": self.max_constraint_violation, "tolerance": self.tolerance,
            "solve_time_s": self.solve_time, "solver_wall_time_s": self.solver_wall_time,
            "build_time_s": self.build_time, "message": self.message,
            "duration_bounds_s": (None if self.extra.get("duration_bounds") is None
                                  else list(self.extra["duration_bounds"])),
            "time_weight": self.extra.get("time_weight", 0.0) if self.extra.get("duration_bounds") else None,
            "speed_interpolation": self.speed_interpolation,
            "rotors": "bodies" if getattr(self.plant, "spinning_rotors", False) else "lumped",
            "replay": None if self.replay is None else self.replay.as_dict(),
            "boundary_bounds": {end: {k: list(v) for k, v in (self.extra.get(f"{end}_bounds") or {}).items()}
                                for end in ("initial", "final")},
        }
        if self.extra.get("scene") is not None or self.extra.get("waypoints"):
            sc = self.extra.get("scene")
            d["scene"] = {"scene": None if sc is None else sc.as_dict(),
                          "vehicle_radius_m": self.extra.get("vehicle_radius"),
                          "gate_times_s": self.extra.get("gate_times"),
                          "waypoints": [{"position_m": w.position.tolist(), "time_s": w.time}
                                        for w in self.extra.get("waypoints") or ()],
                          "guess": self.extra.get("scene_guess"),
                          "replay": None if self.replay is None else self.replay.scene}
        if trajectories:
            d["frames"] = "poses T_sb ({b} in {s}, z up); twists V_b=(omega, v) in {b}; speeds rad/s"
            d["times_s"] = self.times.tolist()
            d["positions_m"] = self.positions.tolist()
            d["rotations"] = self.poses[:, :3, :3].tolist()
            d["twists"] = self.twists.tolist()
            d["rotor_speeds_rad_s"] = self.speeds.tolist()
            if self.joint_names:
                d["joint_names"] = list(self.joint_names)
                d["joint_positions"] = self.joint_positions.tolist()
                d["joint_rates"] = self.joint_rates.tolist()
                d["joint_torques_piecewise_constant"] = self.joint_torques.tolist()
            if self.servo_command is not None:
                d["servo_command"] = self.servo_command.as_dict()
        return d

    def to_json(self, path, trajectories: bool = True) -> None:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(_jsonable(self.as_dict(trajectories)), fh, indent=2)

    def to_csv(self, path) -> None:
        """One row per node: t, position (3), rotation matrix row-major (9), twist (6), speeds (n).

        The trajectory CSV with units in the headers, as a simulation writes it, is
        ``result.trajectory.to_csv(path)`` (:meth:`mavpin.trajectory.Trajectory.to_csv`)."""
        n = self.speeds.shape[1]
        head = (["t_s", "x_m", "y_m", "z_m"] + [f"R{i}{j}" for i in range(3) for j in range(3)]
                + ["wx_rad_s", "wy_rad_s", "wz_rad_s", "vx_m_s", "vy_m_s", "vz_m_s"]
                + [f"speed{i + 1}_rad_s" for i in range(n)])
        rows = np.column_stack([self.times, self.positions, self.poses[:, :3, :3].reshape(-1, 9),
                                self.twists, self.speeds])
        np.savetxt(path, rows, delimiter=",", header=",".join(head), comments="", fmt="%.10g")

    def to_npz(self, path):
        """The plan's :attr:`trajectory` as ``.npz`` (:meth:`mavpin.trajectory.Trajectory.to_npz`;
        read back with ``Trajectory.from_npz``, replayed by ``mavpin.simulate``). Returns the path."""
        return self.trajectory.to_npz(path)


def _plan_trajectory(res: "PlanResult", Trajectory):
    """:attr:`PlanResult.trajectory` (see there)."""
    from mavpin.state import VehicleState
    from mavpin.wind import wind_meta

    plant = res.plant
    bodies = res.extra.get("vehicle_bodies")
    vehicle = bodies if bodies is not None else getattr(plant, "vehicle", None)
    K = len(res.times)
    joints = tuple(vehicle.joints) if vehicle is not None else ()
    layout = [j.nq for j in joints]
    theta, theta_dot = np.zeros((K, len(joints))), np.zeros((K, len(joints)))
    inputs, names, rules, slopes = {}, {}, {}, {}

    def per_node(u):  # (N, m) interval values -> (N + 1, m), the last node repeating the last interval
        u = np.asarray(u, dtype=float)
        return np.concatenate([u, u[-1:]], axis=0)

    if bodies is not None:
        rotor_of = {r.joint_id: r for r in bodies.body_rotors}
        d = np.array([rotor_of[j.joint_id].direction for j in joints], dtype=float)
        theta_dot = d * res.speeds
        steps = 0.5 * (theta_dot[1:] + theta_dot[:-1]) * np.diff(res.times)[:, None]
        theta = np.concatenate([np.zeros((1, len(joints))), np.cumsum(steps, axis=0)])
        inputs["joint_torques"] = per_node(d * np.asarray(res.extra["torques"]))
        names["joint_torques"], rules["joint_torques"] = tuple(j.name for j in joints), "hold"
    else:
        inputs["rotor_speeds"] = np.asarray(res.speeds, dtype=float)
        names["rotor_speeds"] = tuple(plant.rotor_names)
        if "cubic" in res.speed_interpolation or "spline" in res.speed_interpolation:
            rules["rotor_speeds"] = "hermite"
            slopes["rotor_speeds"] = _node_slopes(res.speed_function, res.times)
        else:
            rules["rotor_speeds"] = "linear"
        if joints and res.joint_positions is not None:
            theta, theta_dot = res.joint_positions, res.joint_rates
            group = ("joint_accelerations" if res.extra.get("joint_actuation") in ("acceleration", "servo")
                     else "joint_torques")
            inputs[group] = per_node(res.extra["joint_inputs"])
            names[group], rules[group] = tuple(res.joint_names), "hold"
            cmd = res.servo_command
            if cmd is not None:
                inputs["servo_command"] = cmd.nodes
                names["servo_command"], rules["servo_command"] = tuple(res.joint_names), "hermite"
                slopes["servo_command"] = cmd.node_slopes()
    qs, vs = [], []
    for k in range(K):
        T = res.poses[k]
        q, v = VehicleState(T[:3, 3], T[:3, :3], res.twists[k], theta[k], theta_dot[k], layout).as_pin()
        qs.append(q)
        vs.append(v)
    meta = {"transcription": res.transcription, "solver": res.solver, "N": int(res.N),
            "success": bool(res.success), "wind": wind_meta(plant.wind)}
    if vehicle is not None:
        return Trajectory.from_vehicle(vehicle, res.times, qs, vs, inputs, names, rules, slopes,
                                       source="plan", **meta)
    return Trajectory(np.asarray(res.times, float), np.array(qs), np.array(vs), inputs=inputs,
                      input_names=names, input_rules=rules, input_slopes=slopes,
                      meta={"vehicle": plant.name, "vehicle_file": plant.source, "rotor_model": "lumped",
                            "source": "plan", **meta})


def _node_slopes(f, times) -> np.ndarray:
    """Slopes ``df/dt`` (K, n) at the nodes of a function that is a cubic on every interval
    (exact for cubics: the derivative of the cubic through four equally spaced values)."""
    out = []
    for k in range(len(times)):
        if k < len(times) - 1:
            t0, h = times[k], times[k + 1] - times[k]
            y = [np.asarray(f(t0 + i * h / 3), dtype=float) for i in range(4)]
            out.append((-11 * y[0] + 18 * y[1] - 9 * y[2] + 2 * y[3]) / (2 * h))
        else:
            t0, h = times[k - 1], times[k] - times[k - 1]
            y = [np.asarray(f(t0 + i * h / 3), dtype=float) for i in range(4)]
            out.append((11 * y[3] - 18 * y[2] + 9 * y[1] - 2 * y[0]) / (2 * h))
    return np.array(out)


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None if np.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, (np.floating, np.integer)):
        return _jsonable(x.item())
    return x
