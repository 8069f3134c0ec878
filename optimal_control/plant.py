"""The plant an optimal-control problem is posed on: the whole vehicle (thesis eq. 4.1.5, 3.1.12).

A :class:`Plant` is built from a loaded :class:`mavpin.description.vehicle.Vehicle` (rotors
lumped into their carrier links) by :meth:`Plant.from_vehicle`, and holds everything of the
vehicle file that the dynamics of a plan need:

* the rotors (massless; their speeds are inputs): allocation at the neutral configuration ``K``
  (body wrench per squared rotor speed, thesis eq. 3.3.29), drag-torque and thrust coefficients,
  speed bounds and DC motors;
* the actuated joints (tilt rotors, tilt wings, arms; ``Vehicle.joints`` order) with the URDF's
  position, velocity and effort limits and their position servos (``<mavpin:servo>``); how they
  are driven is :attr:`Plant.actuation` (:data:`ACTUATIONS`);
* the wings and body-drag links (when ``vehicle.drag``), and a wind (constant, or a callable of
  world position and time, :mod:`mavpin.wind`);
* the recursive closed-form dynamics of the whole tree, on numpy and CasADi
  (:class:`mavpin.dynamics.recursive.TreeDynamics`, verified against Pinocchio).

A rigid multirotor (no joint, no aerodynamic wrench) is the special case :attr:`Plant.rigid`:
its tree is one body and its dynamics reduce to the thesis's eq. 4.1.5,
``G_grav(R_sb) + K diag(θ̇) θ̇ = G_b V̇ − [ad_V]ᵀ G_b V``, which :meth:`Plant.body_acceleration`
evaluates with the constant ``G_b⁻¹`` (the fast path of the same plant; a test checks it
against the tree). :func:`phantom2_table_4_1` keeps the constants of the thesis's Table 4.1 for
the tests that prove the bundled ``phantom2`` URDF carries them.

Conventions (``docs/conventions.md``): twist ``V = (ω, v)`` in ``{b}``, wrench ``(τ, f)`` in
``{b}`` (thesis order); ``T_sb`` the pose of ``{b}`` in the world ``{s}``, ``z`` up; SI units.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mavpin import lie
from mavpin.backend import lift, ops
from mavpin.description.types import JointInfo, Motor, Servo, frozen_array
from mavpin.dynamics.closed_form import gravity_wrench
from mavpin.dynamics.recursive import spin_torque
from mavpin.dynamics.thesis_forms import quadrotor_matrices

# Table 4.1 of the thesis (DJI Phantom 2).
TABLE_4_1 = {
    "mass": 1.0,  # kg
    "d": 0.175,  # m, half of the diagonal (rotor distance from the centre)
    "k_drag": 2.2518e-8,  # N·m·s²/rad²
    "k_thrust": 3.8305e-6,  # N·s²/rad²
    "speed_max": 1047.197,  # rad/s
    "Ix": 0.081, "Iy": 0.081, "Iz": 0.142,  # kg·m²
    "gravity": 9.81,  # m/s²
}
THESIS_HOVER_SPEED = 800.1628  # rad/s, thesis §4.3 (ω_hv)


ACTUATIONS = ("acceleration", "torque", "servo")
"""Joint actuations (:attr:`Plant.actuation`)."""
HYBRID_ACTUATIONS = ("acceleration", "servo")
"""Actuations whose NLP controls are the joint accelerations (the torques follow from the hybrid
dynamics)."""


class PlantError(ValueError):
    """A vehicle the planner cannot represent; the message names what (joint, rotor, limit)."""


@dataclass(frozen=True)
class Plant:
    """A vehicle for optimal control (see the module docstring).

    Attributes
    ----------
    name : vehicle name.
    mass : total mass [kg].
    com : centre of mass in ``{b}`` at the neutral configuration [m] (3,).
    G_b : 6×6 spatial inertia of the whole vehicle about the origin of ``{b}`` at the neutral
        configuration, thesis order (the body's own inertia when the plant is rigid).
    K : 6×n allocation matrix at the neutral configuration, body wrench in ``{b}`` (τ, f) per
        ``θ̇_i²`` (thesis eq. 3.3.29).
    drag_torque : (n,) ``κ_i = r_iᵀ K_d r_i`` [N·m·s²/rad²]: motor torque of a massless rotor
        in steady rotation is ``κ_i θ̇_i²`` (thesis §4.1.1, ``|S_iᵀ C_i| = k_d``).
    thrust : (n,) ``‖K_l r_i‖`` [N·s²/rad²]: thrust magnitude per ``θ̇_i²``.
    speed_min, speed_max : (n,) rotor-speed bounds [rad/s].
    motors : per rotor, its DC motor (thesis eq. 3.1.22) or ``None``.
    gravity_world : (3,) gravity in ``{s}`` [m/s²].
    rotor_names : names, in the order of the columns of ``K``.
    joints : the actuated joints (``Vehicle.joints`` order): limits ``lower``/``upper`` [rad or
        m], ``velocity`` [rad/s or m/s], ``effort`` [N·m or N], optional ``motor`` and ``servo``.
    vehicle : the :class:`Vehicle` it came from (its Pinocchio model replays every plan), or
        ``None`` for the Table 4.1 constants.
    tree : its :class:`~mavpin.dynamics.recursive.TreeDynamics` (``None`` without a vehicle).
    aero : whether wing or body-drag wrenches act (``vehicle.drag`` and any wing or drag link).
    wind : the :class:`mavpin.wind.Wind` the plant flies in (``None``: still air).
    source : human-readable origin (a file path, "Table 4.1 of the thesis").
    actuation : how the joints are driven: ``"acceleration"`` (default; an ideal servo that
        follows a commanded joint acceleration, the torque it takes follows from the hybrid
        dynamics, thesis eq. 3.1.12, and is held to the effort limit) or ``"torque"`` (the joint
        torques are the inputs; forward dynamics). Servo links are light, so torque control makes
        the joint equations stiff: the integrator then needs many more steps per interval.
        ``"servo"``: every joint is a first-order position servo (its :class:`Servo`, the
        vehicle's ``<mavpin:servo>``): it follows a position command ``θ_c`` as
        ``θ̇ = (θ_c − θ)/T_s`` with ``|θ̇| ≤ rate_max``. The plan is posed as for
        ``"acceleration"`` (the controls are ``θ̈``) and the command is ``θ_c = θ + T_s θ̇``, held
        within its range; the replay drives the joints by the servo law from that command
        (``docs/optimal-control.md``, "Servo joints").
    """

    name: str
    mass: float
    com: np.ndarray
    G_b: np.ndarray
    K: np.ndarray
    drag_torque: np.ndarray
    thrust: np.ndarray
    speed_min: np.ndarray
    speed_max: np.ndarray
    motors: tuple[Motor | None, ...]
    gravity_world: np.ndarray
    rotor_names: tuple[str, ...]
    joints: tuple[JointInfo, ...] = ()
    vehicle: Any = field(default=None, compare=False, repr=False)
    tree: Any = field(default=None, compare=False, repr=False)
    aero: bool = False
    wind: Any = field(default=None, compare=False, repr=False)
    source: str = ""
    actuation: str = "acceleration"

    # -- derived constants -------------------------------------------------------------
    @property
    def n_rotors(self) -> int:
        return int(self.K.shape[1])

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def rigid(self) -> bool:
        """No actuated joint and no aerodynamic wrench: the thesis's rigid body (eq. 4.1.5; with
        the rotors' spin torques when they keep it, :meth:`body_acceleration`)."""
        return not self.joints and not self.aero

    @property
    def spinning_rotors(self) -> bool:
        """Whether the rotors keep their spin (:meth:`with_rotor_spin`): gyroscopic and spin-up
        torques on their carriers."""
        return bool(self.tree is not None and self.tree.spinning)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def G_inv(self) -> np.ndarray:
        return np.linalg.inv(self.G_b)

    def gravity_wrench(self, R_sb):
        """Gravity wrench about the origin of ``{b}``, in ``{b}``, thesis order (τ, f) [N·m, N]:
        ``G_b (0, R_sbᵀ g_s)`` (:func:`mavpin.dynamics.closed_form.gravity_wrench`;
        backend-generic: ``R_sb`` numpy or CasADi 3×3)."""
        return gravity_wrench(self.G_b, R_sb, self.gravity_world)

    def body_acceleration(self, R_sb, V_b, speeds_sq, speeds=None, rotor_accelerations=None):
        """``V̇_b = G_b⁻¹ (G_grav(R_sb) + K θ̇² + [ad_V]ᵀ G_b V)`` (thesis eq. 4.1.5 / 4.2.7).

        The rigid plant's fast path. ``R_sb`` 3×3, ``V_b`` (6,) twist in ``{b}`` (ω, v),
        ``speeds_sq`` (n,) squared rotor speeds [rad²/s²]. Returns ``V̇_b`` [rad/s², m/s²].
        Refused for a plant with joints or aerodynamics (use :meth:`accelerations`).
        When the rotors keep their spin (:meth:`with_rotor_spin`) the wrench has each rotor's spin
        torque (:func:`mavpin.dynamics.recursive.spin_torque`), which needs ``speeds`` (n,) [rad/s]
        and ``rotor_accelerations`` (n,) [rad/s²] (``None``: steady).
        """
        if not self.rigid:
            raise PlantError(f"plant {self.name!r} has joints {list(self.joint_names)} or aerodynamic "
                             "wrenches: its body acceleration is not the rigid eq. 4.1.5; use "
                             "Plant.accelerations")
        o = ops(R_sb, V_b, speeds_sq)
        G, K, Gi = self.G_b, self.K, self.G_inv
        if o.name == "casadi":
            import casadi as ca

            G, K, Gi = ca.DM(G), ca.DM(K), ca.DM(Gi)
        F = self.gravity_wrench(R_sb) + K @ speeds_sq + lie.ad(V_b).T @ (G @ V_b)
        if self.spinning_rotors:
            if speeds is None:
                raise PlantError(f"plant {self.name!r}: its rotors keep their spin; body_acceleration "
                                 "needs the rotor speeds (speeds=...)")
            for i, r in enumerate(self.tree.rotors):  # a rigid plant's rotors are all on {b}
                if r.spin is not None:
                    wd = None if rotor_accelerations is None else rotor_accelerations[i]
                    F = F + o.vec(spin_torque(o, V_b[0:3], lift(o, r.spin), speeds[i], wd), o.zeros(3))
        return Gi @ F

    def accelerations(self, R_sb, V_b, theta, theta_dot, speeds, tau, p_sb=None, t=0.0,
                      rotor_accelerations=None):
        """``(V̇_b, θ̈)``: forward dynamics of the whole vehicle (thesis eq. 3.1.12, Algorithm 1).

        ``R_sb`` 3×3 and ``p_sb`` (3,) [m] the pose of ``{b}`` in ``{s}``, ``V_b`` (6,) the body
        twist ``(ω, v)`` in ``{b}``, ``theta``/``theta_dot`` (m,) the joint positions and rates,
        ``speeds`` (n,) the rotor speeds [rad/s], ``tau`` (m,) the joint torques [N·m or N], ``t``
        [s] the time (for a wind that varies), ``rotor_accelerations`` (n,) [rad/s²] the rotors'
        (used by a plant whose rotors keep their spin, :meth:`with_rotor_spin`; ``None``: steady).
        numpy or CasADi (backend of the inputs). The rigid plant takes the fast path
        :meth:`body_acceleration`.
        """
        o = ops(R_sb, V_b, speeds)
        if self.rigid:
            return self.body_acceleration(R_sb, V_b, speeds * speeds), o.zeros(0)
        if self.tree is None:
            raise PlantError(f"plant {self.name!r} has no vehicle tree")
        from mavpin.aero.hooks import aero_hooks

        hooks = aero_hooks(self.vehicle, wind=self.wind, t=t) if self.aero else None
        return self.tree.forward(R_sb, V_b, theta, theta_dot, tau, speeds, hooks=hooks, p_sb=p_sb,
                                 rotor_accelerations=rotor_accelerations)

    def configuration(self, theta=None):
        """``(K, c)`` at joint positions ``theta`` (m,) (``None`` or zero: the stored neutral
        values): the allocation matrix (6×n, thesis order, in ``{b}``) and the centre of mass of
        the whole vehicle in ``{b}`` [m], from the Pinocchio model
        (:func:`mavpin.wrenches.allocation_matrix`)."""
        if theta is None or not self.joints or np.allclose(theta, 0.0):
            return self.K, np.asarray(self.com)
        import pinocchio as pin

        from mavpin.wrenches import allocation_matrix

        q = self.tree.state_to_pin(np.zeros(3), np.eye(3), np.zeros(6), np.asarray(theta, float),
                                   np.zeros(self.n_joints))[0]
        model = self.vehicle.model
        return allocation_matrix(self.vehicle, q), np.asarray(pin.centerOfMass(model, model.createData(), q))

    def hybrid(self, R_sb, V_b, theta, theta_dot, speeds, theta_ddot, p_sb=None, t=0.0,
               rotor_accelerations=None):
        """``(V̇_b, τ)``: hybrid dynamics of the whole vehicle (thesis eq. 3.1.12 generalised):
        body acceleration and the joint torques [N·m or N] that produce the joint accelerations
        ``theta_ddot`` (m,). Arguments as :meth:`accelerations`; numpy or CasADi."""
        if self.tree is None:
            raise PlantError(f"plant {self.name!r} has no vehicle tree")
        from mavpin.aero.hooks import aero_hooks

        hooks = aero_hooks(self.vehicle, wind=self.wind, t=t) if self.aero else None
        return self.tree.hybrid(R_sb, V_b, theta, theta_dot, theta_ddot, speeds, hooks=hooks, p_sb=p_sb,
                                rotor_accelerations=rotor_accelerations)

    @property
    def airflow_rotors(self) -> bool:
        """Whether some rotor's torque depends on the air (``momentum``/``table`` rotors of a plant
        with aerodynamics, :mod:`mavpin.aero.rotor`)."""
        return bool(self.aero and self.vehicle is not None and self.vehicle.flow_rotors)

    def rotor_torques_at(self, R_sb, p_sb, V_b, theta, theta_dot, speeds, t=0.0):
        """Drag torques ``Q_i`` [N·m] of the (massless) rotors at a state, in steady rotation — what
        their motors deliver: the airflow-dependent torque of a ``momentum`` or ``table`` rotor
        (:func:`mavpin.aero.hooks.rotor_loads_on_tree`), ``κ_i θ̇_i²`` otherwise (:meth:`rotor_torques`).
        Arguments as :meth:`accelerations`; a list, numpy floats or CasADi scalars."""
        if not self.airflow_rotors:
            o = ops(speeds)
            tau = self.rotor_torques(speeds)
            return [tau[i] for i in range(self.n_rotors)] if o.name != "numpy" else list(tau)
        from mavpin.aero.hooks import rotor_loads_on_tree

        loads = rotor_loads_on_tree(self.vehicle, self.tree, R_sb, V_b, theta, theta_dot, speeds, p_sb,
                                    wind=self.wind, t=t)
        return [L["torque"] for L in loads]

    def wing_airflow(self, R_sb, p_sb, V_b, theta, theta_dot, t=0.0) -> list:
        """Air velocity relative to each wing, in its aerodynamic frame ``{wα'}`` [m/s]
        (``vehicle.wings`` order; backend of the inputs): ``v_a = v_f − R_sfᵀ w_s(p_f, t)``
        with the wing frame's twist from the outward recursion (thesis eq. 3.1.10, 2.2.10)."""
        from mavpin.aero.hooks import frame_motion

        if not self.vehicle.wings:
            return []
        T_b, V = self.tree.kinematics(theta, theta_dot, V_b)
        out = []
        for wing in self.vehicle.wings:
            c = wing.parent_joint_id - 1
            R_s = R_sb @ T_b[c][0:3, 0:3]
            p_s = None if p_sb is None else p_sb + R_sb @ T_b[c][0:3, 3]
            V_f, wind_f = frame_motion(V[c], R_s, p_s, wing.placement, self.wind, t)
            out.append(V_f[3:6] - wind_f)
        return out

    def with_actuation(self, actuation: str) -> "Plant":
        """The same plant with its joints driven by ``"acceleration"`` (ideal servo following a
        commanded acceleration), ``"torque"`` or ``"servo"`` (first-order position servos: every
        joint needs its :class:`Servo`, else :class:`PlantError` names the joints without one)."""
        if actuation not in ACTUATIONS:
            raise PlantError(f"joint actuation {actuation!r}: choose one of {list(ACTUATIONS)}")
        if actuation == "servo":
            missing = [j.name for j in self.joints if j.servo is None]
            if missing:
                where = f" ({self.source})" if self.source else ""
                raise PlantError(
                    f"actuation 'servo' needs servo data for every actuated joint; vehicle {self.name!r}"
                    f"{where} has none for joints {missing}: add <mavpin:servo joint=\"...\" "
                    f"time_constant=\"...\"/> (or a [[servo]] table to its sidecar), or use actuation "
                    f"'acceleration' or 'torque'")
        return replace(self, actuation=actuation)

    def with_servos(self, servos) -> "Plant":
        """The same plant with the joints' servos replaced: ``servos`` one :class:`Servo` for every
        joint, or a mapping joint name → :class:`Servo` (the other joints keep theirs)."""
        table = servos if isinstance(servos, dict) else {j.name: servos for j in self.joints}
        unknown = [n for n in table if n not in self.joint_names]
        if unknown:
            raise PlantError(f"vehicle {self.name!r} has no joint {unknown}; joints: {list(self.joint_names)}")
        for n, sv in table.items():
            if not isinstance(sv, Servo) or not (np.isfinite(sv.time_constant) and sv.time_constant > 0
                                                 and sv.rate_max > 0 and sv.command_lower < sv.command_upper):
                raise PlantError(f"servo of joint {n!r} must be a Servo with a positive finite time_constant "
                                 f"[s], a positive rate_max and command_lower < command_upper, got {sv!r}")
        return replace(self, joints=tuple(replace(j, servo=table.get(j.name, j.servo)) for j in self.joints))

    @property
    def servo_time_constants(self) -> np.ndarray:
        """(m,) the joints' servo time constants ``T_s`` [s] (``nan`` for a joint without a servo)."""
        return np.array([np.nan if j.servo is None else j.servo.time_constant for j in self.joints], dtype=float)

    def hover_speeds(self, theta=None, R_sb=None, bounded: bool = True) -> np.ndarray:
        """Rotor speeds [rad/s] that hold the vehicle at rest — level, or at attitude ``R_sb`` —
        at joint positions ``theta`` (m,) (default: the neutral configuration; joints held by
        their torques), within the speed bounds (failed rotors at 0), of least ``Σ θ̇⁴``
        (thesis §4.3).

        Solves ``K u = −G_grav`` for ``u = θ̇²`` with :func:`mavpin.wrenches.hover_squared_speeds`
        (as :func:`mavpin.wrenches.hover` does). Raises
        :class:`PlantError` naming the unbalanced component and the allocation rank when no
        speeds within the bounds balance gravity. ``bounded=False`` keeps only ``θ̇ ≥ 0`` and the
        failed rotors (``speed_max = 0``), so that a ``speed_max`` below the hover speed shows as an
        infeasible boundary condition instead.
        """
        from mavpin.wrenches import allocation_rank, hover_squared_speeds

        K, c = self.configuration(theta)
        R = np.eye(3) if R_sb is None else np.asarray(R_sb, dtype=float)
        # the gravity wrench needs only the mass and centre of mass of the inertia
        w = -gravity_wrench(lie.spatial_inertia(self.mass, c, np.zeros((3, 3))), R, self.gravity_world)
        lo, hi = np.asarray(self.speed_min) ** 2, np.asarray(self.speed_max) ** 2
        if not bounded:
            big = (10.0 * max(float(np.max(self.speed_max, initial=0.0)), 1.0)) ** 2
            lo, hi = np.zeros_like(lo), np.where(hi > 0, big, 0.0)
        u = hover_squared_speeds(K, w, lo, hi)
        r = K @ u - w
        weight = max(1.0, float(np.linalg.norm(w)))
        if float(np.linalg.norm(r)) > 1e-9 * weight:
            active = np.asarray(self.speed_max) > 0
            rank, _ = allocation_rank(K[:, active])
            names = ("roll moment", "pitch moment", "yaw moment", "x force", "y force", "z force")
            worst = int(np.argmax(np.abs(r) / np.where(np.arange(6) < 3, 0.1, 1.0)))
            failed = [n for n, a in zip(self.rotor_names, active) if not a]
            where = "level" if R_sb is None else "at the requested attitude"
            raise PlantError(
                f"plant {self.name!r}: no rotor speeds within the bounds hold the vehicle at rest ({where})"
                + (f" with rotors {failed} failed" if failed else "")
                + f": the {names[worst]} in {{b}} stays unbalanced by {abs(r[worst]):.3g} "
                f"{'N·m' if worst < 3 else 'N'} (allocation rank {rank} with {int(active.sum())} working "
                f"rotors; rotor speeds are ≥ 0, so each rotor's drag torque has one sign)")
        return np.sqrt(u)

    def rotor_torques(self, speeds):
        """Motor torques ``κ_i θ̇_i²`` of massless rotors in steady rotation [N·m] (backend-generic)."""
        o = ops(speeds)
        kappa = self.drag_torque if o.name == "numpy" else o.vec(*self.drag_torque)
        return kappa * speeds * speeds

    def with_speed_max(self, speed_max: float) -> "Plant":
        """The same plant with every rotor's maximum speed set to ``speed_max`` [rad/s]."""
        return replace(self, speed_max=frozen_array(np.full(self.n_rotors, float(speed_max))))

    def with_wind(self, wind) -> "Plant":
        """The same plant in ``wind`` (anything :func:`mavpin.wind.as_wind` takes; ``None``: still).

        Wind acts through the wings and body drag only; a plant without them is unchanged
        except for the record of the wind.
        """
        from mavpin.wind import as_wind

        w = None if wind is None else as_wind(wind)
        return replace(self, wind=w)

    def with_rotor_spin(self, inertias) -> "Plant":
        """The same plant whose rotors keep their spin: ``inertias`` ``{rotor name: J_i}`` [kg·m²],
        each rotor's moment about its axis (:func:`mavpin.description.parameters.rotor_spin_inertias`
        of the vehicle loaded with ``rotors="bodies"``). The dynamics then add, on each rotor's
        carrier, the gyroscopic and spin-up torques of the rotor's relative angular momentum
        (:class:`mavpin.dynamics.recursive.RotorLoad`): for rotors symmetric about their axes this
        equals the multibody model with rotor bodies (``tests/test_rotor_spin.py``), with the
        rotor speeds and their rates as the only rotor states. ``{}``: the massless rotors again."""
        from mavpin.dynamics.recursive import TreeDynamics

        if self.vehicle is None:
            raise PlantError(f"plant {self.name!r} has no vehicle to keep rotor spin on")
        tree = TreeDynamics.from_vehicle(self.vehicle, dict(inertias))
        return replace(self, tree=tree)

    def with_failed_rotors(self, names) -> "Plant":
        """The same plant with the rotors ``names`` failed: their speed bounds are ``[0, 0]``."""
        names = list(names)
        unknown = [n for n in names if n not in self.rotor_names]
        if unknown:
            raise PlantError(f"vehicle {self.name!r} has no rotor {unknown}; rotors: {list(self.rotor_names)}")
        lo, hi = np.array(self.speed_min), np.array(self.speed_max)
        for n in names:
            i = self.rotor_names.index(n)
            lo[i] = hi[i] = 0.0
        return replace(self, speed_min=frozen_array(lo), speed_max=frozen_array(hi))

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def from_vehicle(cls, vehicle) -> "Plant":
        """Plant of a loaded :class:`Vehicle` with massless rotors (``rotors="lumped"`` or
        ``"ignored"``): every joint of the model becomes an actuated joint of the plan, every wing
        and drag link (when ``vehicle.drag``) an aerodynamic wrench.

        ``K`` and ``G_b`` are the neutral-configuration allocation
        (:func:`mavpin.wrenches.allocation_matrix`) and composite inertia. Raises
        :class:`PlantError` for what the planner cannot represent (rotor bodies, joints with more
        than one degree of freedom), naming it.
        """
        from mavpin.dynamics.recursive import TreeDynamics
        from mavpin.wrenches import allocation_matrix, composite_inertia

        if vehicle.body_rotors:
            raise PlantError(
                f"vehicle {vehicle.name!r} was loaded with rotors='bodies' (rotors "
                f"{[r.name for r in vehicle.body_rotors]} are joints); the planner treats rotors as "
                f"massless with their speeds as inputs: load it with rotors='lumped' (the 'rotor-bodies' "
                f"transcription plans rigid vehicles with rotor bodies)")
        for j in vehicle.joints:
            if vehicle.model.joints[j.joint_id].nv != 1:
                raise PlantError(f"vehicle {vehicle.name!r}: joint {j.name!r} has "
                                 f"{vehicle.model.joints[j.joint_id].nv} degrees of freedom; the planner "
                                 "handles revolute, continuous and prismatic joints")
        G_T = np.asarray(composite_inertia(vehicle), dtype=float)  # neutral joints, thesis order
        mass = float(G_T[3, 3])
        rotors = vehicle.rotors
        aero = vehicle.has_aero
        G_b = _denoise(G_T)
        K = _denoise(allocation_matrix(vehicle))
        com = _denoise(np.asarray(lie.unskew(G_T[0:3, 3:6]), dtype=float).ravel() / mass, scale=1.0)  # m [c]
        return cls(
            name=vehicle.name,
            mass=mass,
            com=frozen_array(com),
            G_b=frozen_array(G_b),
            K=frozen_array(K),
            drag_torque=frozen_array([float(r.axis @ (r.k_drag * r.axis)) for r in rotors]),
            thrust=frozen_array([float(np.linalg.norm(r.k_thrust * r.axis)) for r in rotors]),
            speed_min=frozen_array([r.speed_min for r in rotors]),
            speed_max=frozen_array([r.speed_max for r in rotors]),
            motors=tuple(r.motor for r in rotors),
            gravity_world=frozen_array(vehicle.gravity_world),
            rotor_names=tuple(r.name for r in rotors),
            joints=tuple(vehicle.joints),
            vehicle=vehicle,
            tree=TreeDynamics.from_vehicle(vehicle),
            aero=aero,
            source=str(vehicle.source),
        )


def phantom2_table_4_1(speed_max: float | None = None, motor: Motor | None = None) -> Plant:
    """The DJI Phantom 2 of thesis Table 4.1 as a plant (massless rotors, body at its COM).

    Rotor ``i`` sits at ``(−d,0,0), (0,−d,0), (d,0,0), (0,d,0)`` with axis ``(0,0,(−1)^i)`` and
    ``ε_i = (−1)^i`` (thesis eq. 3.3.29), so every thrust points along ``+z_b``; ``K`` is the
    restored 6×4 matrix of eq. 3.3.29. ``speed_max`` overrides ``ω_max`` (e.g. to make a target
    unreachable); ``motor`` gives every rotor a DC motor (Table 4.1 has none).
    """
    c = TABLE_4_1
    d, kl, kd = c["d"], c["k_thrust"], c["k_drag"]
    K, _ = quadrotor_matrices(d, kl, kd, 0.0)
    G_b = np.diag([c["Ix"], c["Iy"], c["Iz"], c["mass"], c["mass"], c["mass"]])
    wmax = c["speed_max"] if speed_max is None else float(speed_max)
    return Plant(
        name="phantom2",
        mass=c["mass"],
        com=frozen_array(np.zeros(3)),
        G_b=frozen_array(G_b),
        K=frozen_array(K),
        drag_torque=frozen_array(np.full(4, kd)),
        thrust=frozen_array(np.full(4, kl)),
        speed_min=frozen_array(np.zeros(4)),
        speed_max=frozen_array(np.full(4, wmax)),
        motors=(motor,) * 4,
        gravity_world=frozen_array([0.0, 0.0, -c["gravity"]]),
        rotor_names=("rotor1", "rotor2", "rotor3", "rotor4"),
        vehicle=None,
        source="thesis Table 4.1 (DJI Phantom 2)",
    )


def _denoise(A: np.ndarray, rel: float = 1e-14, scale: float | None = None) -> np.ndarray:
    """``A`` with the entries below ``rel`` times its largest (or ``scale``) set to exactly zero.

    The composite inertia and allocation of a URDF carry rounding noise (1e−19 products of
    inertia of a symmetric frame); exact zeros keep the symbolic stage code of a rigid plan as
    small as the thesis's constants make it (CasADi drops products with an exact zero).
    """
    A = np.array(A, dtype=float)
    s = float(np.abs(A).max(initial=0.0)) if scale is None else scale
    A[np.abs(A) < rel * s] = 0.0
    return A


def rotor_joint_limits(vehicle) -> list[str]:
    """Reasons why rotors of ``vehicle`` cannot turn as the plan assumes (empty when they can).

    A rotor on a revolute joint with position limits cannot spin continuously (a range of more
    than an hour of turns at ``speed_max``, such as Gazebo's ±1e16, counts as none); a rotor joint's
    velocity limit below the rotor's ``speed_max`` caps its speed. The lumped model has no rotor
    joints, so the file is read again with its rotor bodies to see their limits.
    """
    import mavpin

    if not any(r.kind == "joint" for r in vehicle.rotors):
        return []
    bodies = mavpin.load_vehicle(vehicle.source, rotors="bodies", drag=vehicle.drag)
    out = []
    for r in bodies.body_rotors:
        j = bodies.joint(r.joint_name)
        if j.upper - j.lower < 3600.0 * r.speed_max:  # less than an hour of turning at full speed
            out.append(f"rotor {r.name!r} sits on joint {j.name!r} limited to [{j.lower:g}, {j.upper:g}] "
                       f"rad: it cannot spin (declare the joint 'continuous' or remove its limits)")
        elif 0 < j.velocity < r.speed_max:
            out.append(f"rotor {r.name!r}: its joint {j.name!r} has a velocity limit of {j.velocity:g} "
                       f"rad/s, below the rotor's speed_max {r.speed_max:g} rad/s (make them agree)")
    return out


def load_plant(name: str = "phantom2", *, speed_max: float | None = None, wind=None,
               failed_rotors=(), drag: bool = True, actuation: str = "acceleration",
               rotors: str = "lumped") -> Plant:
    """Plant by bundled vehicle name or file path (``mavpin.load_vehicle(name, rotors="lumped")``).

    Every plant comes from its URDF (``phantom2``'s carries the constants of Table 4.1).
    ``speed_max`` overrides every rotor's maximum speed [rad/s]; ``wind`` as in
    :func:`mavpin.wind.as_wind`; ``failed_rotors`` names rotors held at zero speed; ``drag=False``
    drops the wing and body-drag wrenches (stated in the plant's ``aero``); ``actuation`` of the
    joints, see :class:`Plant`. ``rotors="bodies"``: the rotors keep their spin
    (:meth:`Plant.with_rotor_spin` with the axial inertias of the rotor links of the URDF, which
    must be symmetric about their axes): the plan then carries the gyroscopic and spin-up torques of
    rotor bodies, and its replay runs Pinocchio on the vehicle loaded with ``rotors="bodies"``.
    Raises :class:`PlantError` naming the vehicle and what is wrong when it cannot be planned on.
    """
    import mavpin

    if rotors not in ("lumped", "bodies"):
        raise PlantError(f"rotors must be 'lumped' or 'bodies', not {rotors!r}")

    try:
        vehicle = mavpin.load_vehicle(name, rotors="lumped", drag=drag)
    except (OSError, ValueError, KeyError) as exc:
        raise PlantError(f"cannot load vehicle {name!r}: {exc}") from exc
    bad = rotor_joint_limits(vehicle)
    if bad:
        raise PlantError(f"vehicle {vehicle.name!r} ({vehicle.source}): " + "; ".join(bad))
    plant = Plant.from_vehicle(vehicle)
    if rotors == "bodies":
        from mavpin.description.parameters import rotor_spin_inertias

        try:
            with_bodies = mavpin.load_vehicle(name, rotors="bodies", drag=drag)
            if not with_bodies.body_rotors:
                raise ValueError("its rotors are not links of the description (no rotor inertia to spin): "
                                 "rotors as bodies need a link per rotor with its inertia")
            inertias = rotor_spin_inertias(with_bodies, strict=True)
        except (OSError, ValueError, KeyError) as exc:
            raise PlantError(f"vehicle {vehicle.name!r} ({vehicle.source}): rotors as bodies: {exc}") from None
        plant = plant.with_rotor_spin(inertias)
    if speed_max is not None:
        plant = plant.with_speed_max(speed_max)
    if wind is not None:
        plant = plant.with_wind(wind)
    if failed_rotors:
        plant = plant.with_failed_rotors(failed_rotors)
    return plant.with_actuation(actuation)
