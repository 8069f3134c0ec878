"""The rigid-body plant an optimal-control problem is posed on (thesis eq. 4.1.5).

A :class:`Plant` is the constant data the transcriptions need: mass, spatial inertia of the
whole vehicle at the body frame ``{b}``, the allocation matrix ``K`` (body wrench per squared
rotor speed), rotor drag-torque and thrust coefficients, rotor-speed bounds and motors. It is
built either from a loaded :class:`mavpin.description.vehicle.Vehicle` (rotors lumped into the
body, or ignored) or, for the thesis experiments, from the constants of Table 4.1
(:func:`phantom2_table_4_1`).

Conventions (``docs/conventions.md``): twist ``V = (ω, v)`` in ``{b}``, wrench ``(τ, f)`` in
``{b}`` (thesis order); ``T_sb`` the pose of ``{b}`` in the world ``{s}``, ``z`` up; SI units.

The body dynamics (thesis eq. 4.1.5, 3.3.30)::

    G_grav(R_sb) + K diag(θ̇) θ̇ = G_b V̇ − [ad_V]ᵀ G_b V

is written once (:meth:`Plant.body_acceleration`) for numpy and CasADi.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mavpin import lie
from mavpin.backend import ops
from mavpin.description.types import Motor, frozen_array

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


@dataclass(frozen=True)
class Plant:
    """Rigid multirotor for optimal control.

    Attributes
    ----------
    name : vehicle name.
    mass : total mass [kg].
    com : centre of mass in ``{b}`` [m] (3,).
    G_b : 6×6 spatial inertia of the whole vehicle about the origin of ``{b}``, thesis order.
    K : 6×n allocation matrix, body wrench in ``{b}`` (τ, f) per ``θ̇_i²`` (thesis eq. 3.3.29).
    drag_torque : (n,) ``κ_i = r_iᵀ K_d r_i`` [N·m·s²/rad²]: motor torque of a massless rotor
        in steady rotation is ``κ_i θ̇_i²`` (thesis §4.1.1, ``|S_iᵀ C_i| = k_d``).
    thrust : (n,) ``‖K_l r_i‖`` [N·s²/rad²]: thrust magnitude per ``θ̇_i²``.
    speed_min, speed_max : (n,) rotor-speed bounds [rad/s].
    motors : per rotor, its DC motor (thesis eq. 3.1.22) or ``None``.
    gravity_world : (3,) gravity in ``{s}`` [m/s²].
    rotor_names : names, in the order of the columns of ``K``.
    vehicle : the :class:`Vehicle` it came from (used by the Pinocchio replay), or ``None``.
    source : human-readable origin ("Table 4.1 of the thesis", a file path).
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
    vehicle: Any = field(default=None, compare=False, repr=False)
    source: str = ""

    # -- derived constants -------------------------------------------------------------
    @property
    def n_rotors(self) -> int:
        return int(self.K.shape[1])

    @property
    def G_inv(self) -> np.ndarray:
        return np.linalg.inv(self.G_b)

    def gravity_wrench(self, R_sb):
        """Gravity wrench about the origin of ``{b}``, in ``{b}``, thesis order (τ, f) [N·m, N].

        ``f = m R_sbᵀ g_s``, ``τ = c × f`` (backend-generic: ``R_sb`` numpy or CasADi 3×3).
        """
        o = ops(R_sb)
        f = self.mass * (R_sb.T @ (self.gravity_world if o.name == "numpy" else
                                    o.vec(*self.gravity_world)))
        c = self.com if o.name == "numpy" else o.vec(*self.com)
        return o.vec(o.cross(c, f), f)

    def body_acceleration(self, R_sb, V_b, speeds_sq):
        """``V̇_b = G_b⁻¹ (G_grav(R_sb) + K θ̇² + [ad_V]ᵀ G_b V)`` (thesis eq. 4.1.5 / 4.2.7).

        ``R_sb`` 3×3, ``V_b`` (6,) twist in ``{b}`` (ω, v), ``speeds_sq`` (n,) squared rotor
        speeds [rad²/s²]. Returns the time derivative of the body twist [rad/s², m/s²].
        """
        o = ops(R_sb, V_b, speeds_sq)
        G, K, Gi = self.G_b, self.K, self.G_inv
        if o.name == "casadi":
            import casadi as ca

            G, K, Gi = ca.DM(G), ca.DM(K), ca.DM(Gi)
        F = self.gravity_wrench(R_sb) + K @ speeds_sq + lie.ad(V_b).T @ (G @ V_b)
        return Gi @ F

    def hover_speeds(self) -> np.ndarray:
        """Rotor speeds [rad/s] that hold the level vehicle at rest (minimum ``Σ θ̇⁴``).

        Solves ``K u = −G_grav(1)`` for ``u = θ̇²`` in the least-norm sense; raises
        ``ValueError`` when no non-negative solution balances gravity.
        """
        w = -self.gravity_wrench(np.eye(3))
        u = np.linalg.lstsq(self.K, w, rcond=None)[0]
        residual = float(np.linalg.norm(self.K @ u - w))
        if residual > 1e-9 * max(1.0, float(np.linalg.norm(w))) or np.any(u < 0):
            raise ValueError(f"plant {self.name!r}: the rotors cannot hold the level vehicle at rest "
                             f"(wrench residual {residual:.3g}, squared speeds {u})")
        return np.sqrt(u)

    def rotor_torques(self, speeds):
        """Motor torques ``κ_i θ̇_i²`` of massless rotors in steady rotation [N·m] (backend-generic)."""
        o = ops(speeds)
        kappa = self.drag_torque if o.name == "numpy" else o.vec(*self.drag_torque)
        return kappa * speeds * speeds

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def from_vehicle(cls, vehicle) -> "Plant":
        """Plant of a loaded :class:`Vehicle` (rotor bodies lumped into the body, as Table 3.1).

        Uses :func:`mavpin.wrenches.allocation_matrix` for ``K`` and the Pinocchio model's
        composite inertia at the neutral configuration for ``G_b``.
        """
        import pinocchio as pin

        from mavpin.spatial import inertia_from_pin
        from mavpin.wrenches import allocation_matrix

        model = vehicle.model
        data = model.createData()
        q0 = vehicle.neutral()
        pin.forwardKinematics(model, data, q0)
        Y = pin.Inertia.Zero()
        bMs = data.oMi[1].inverse()
        for j in range(1, model.njoints):
            Y += (bMs * data.oMi[j]).act(model.inertias[j])
        if vehicle.body_rotors and vehicle.rotor_mode == "bodies":
            raise ValueError(
                f"vehicle {vehicle.name!r} was loaded with rotors='bodies'; the rigid OCP plant needs "
                f"rotors='lumped' or 'ignored' (the full-fidelity variant uses the rotor bodies)")
        G_b = np.asarray(inertia_from_pin(Y), dtype=float)
        rotors = vehicle.rotors
        return cls(
            name=vehicle.name,
            mass=float(Y.mass),
            com=frozen_array(Y.lever),
            G_b=frozen_array(G_b),
            K=frozen_array(allocation_matrix(vehicle)),
            drag_torque=frozen_array([float(r.axis @ (r.k_drag * r.axis)) for r in rotors]),
            thrust=frozen_array([float(np.linalg.norm(r.k_thrust * r.axis)) for r in rotors]),
            speed_min=frozen_array([r.speed_min for r in rotors]),
            speed_max=frozen_array([r.speed_max for r in rotors]),
            motors=tuple(r.motor for r in rotors),
            gravity_world=frozen_array(vehicle.gravity_world),
            rotor_names=tuple(r.name for r in rotors),
            vehicle=vehicle,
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
    K = np.array([
        [0.0, -d * kl, 0.0, d * kl],
        [d * kl, 0.0, -d * kl, 0.0],
        [kd, -kd, kd, -kd],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [kl, kl, kl, kl],
    ])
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


def load_plant(name: str = "phantom2", *, speed_max: float | None = None) -> Plant:
    """Plant by vehicle name or file.

    ``"phantom2"`` is the thesis Table 4.1 vehicle; when the bundled ``phantom2`` vehicle loads
    (``mavpin.load_vehicle``) and agrees with Table 4.1, it is attached for the Pinocchio replay.
    Any other name or path is loaded with ``mavpin.load_vehicle(name, rotors="lumped")``.
    Raises ``ValueError`` naming the vehicle when it cannot be loaded.
    """
    import mavpin

    loader = getattr(mavpin, "load_vehicle", None)
    if name == "phantom2":
        plant = phantom2_table_4_1(speed_max=speed_max)
        if loader is not None:
            try:
                v = loader("phantom2", rotors="lumped", drag=False)
                pv = Plant.from_vehicle(v)
            except (OSError, ValueError, KeyError, ImportError):
                return plant
            from dataclasses import replace

            if (np.allclose(pv.G_b, plant.G_b, rtol=1e-9, atol=1e-12)
                    and np.allclose(pv.K, plant.K, rtol=1e-9, atol=1e-15)):
                plant = replace(plant, vehicle=v, source=f"{plant.source}; replay through {v.source}")
        return plant
    if loader is None:
        raise ValueError(f"unknown vehicle {name!r}: only 'phantom2' (thesis Table 4.1) is available "
                         f"until mavpin.load_vehicle lands")
    try:
        vehicle = loader(name, rotors="lumped")
    except (OSError, ValueError, KeyError) as exc:
        known = ", ".join(mavpin.list_vehicles()) if hasattr(mavpin, "list_vehicles") else "phantom2"
        raise ValueError(f"unknown or invalid vehicle {name!r} ({exc}); bundled vehicles: {known}") from exc
    plant = Plant.from_vehicle(vehicle)
    if speed_max is not None:
        from dataclasses import replace

        plant = replace(plant, speed_max=frozen_array(np.full(plant.n_rotors, float(speed_max))))
    return plant
