"""Full-fidelity multiple shooting: rotors as bodies, motor torques as controls.

The same Lie-group multiple shooting as :mod:`.shooting` (chart coordinates, Runge–Kutta–Munthe-Kaas steps), but
the dynamics are the recursive closed form of the whole multibody vehicle
(:func:`mavpin.dynamics.casadi_functions.forward_dynamics_function`: body and rotor inertias,
gyroscopic and reaction torques, thrust and drag of eq. 3.1.5): ``(V̇_b, θ̈) = f(R_sb, V_b, θ,
θ̇, τ)``. States: chart coordinates, body twist, scaled rotor speeds ``w = θ̇/θ̇_hover``;
controls: motor torques ``τ_i`` (thesis eq. 3.1.6) scaled by the hover torque ``κ θ̇_hover²``,
piecewise constant. The rotor angles are not states: they do not enter the dynamics of a rotor
whose inertia is symmetric about its axis (checked when the NLP is built).

Objective: minimum motor torque ``∫ Σ τ_i² dt`` [N²·m²·s], the quantity the rigid model's
``min_torque`` objective approximates by ``Σ (κ_i θ̇_i²)²`` (thesis §4.1.1).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .base import Transcription
from .shooting import MultipleShooting


class RotorBodyShooting(MultipleShooting):
    """Multiple shooting with rotor bodies. ``vehicle`` loaded with ``rotors="bodies"``."""

    name = "shooting-rotor-bodies"

    def __init__(self, plant, N, objective, vehicle, steps: int | None = None, compiled: bool = True,
                 integrator: str | None = None):
        from mavpin.dynamics.casadi_functions import forward_dynamics_function

        if objective.name != "min_torque":
            raise ValueError(f"the rotor-body transcription minimises motor torque (objective "
                             f"'min_torque'), not {objective.name!r}")
        body = vehicle.body_rotors
        if vehicle.rotor_mode != "bodies" or len(body) != vehicle.n_rotors or len(vehicle.joints) != len(body):
            raise ValueError(f"vehicle {vehicle.name!r} must be loaded with rotors='bodies' and have "
                             f"no joints other than its rotors")
        for r in body:
            I = vehicle.model.inertias[r.joint_id].inertia
            a = r.axis / np.linalg.norm(r.axis)
            P = np.eye(3) - np.outer(a, a)
            It = P @ I @ P
            ev = np.linalg.eigvalsh(It)[1:]  # the two transverse moments
            if abs(ev[0] - ev[1]) > 1e-9 * max(ev[1], 1e-12) or np.linalg.norm(P @ I @ a) > 1e-12:
                raise ValueError(f"rotor {r.name!r} of {vehicle.name!r} is not axisymmetric: its angle "
                                 f"would enter the dynamics (inertia {I.tolist()})")
        self.vehicle = vehicle
        self.fd = forward_dynamics_function(vehicle)
        self.direction = np.array([r.direction for r in body], dtype=float)
        self.torque_scale = float(np.mean(plant.rotor_torques(plant.hover_speeds(bounded=False))))
        super().__init__(plant, N, objective, steps=steps, compiled=compiled, solver="ipopt",
                         integrator=integrator, motor_limits=False)

    def check_boundaries(self, problem) -> None:
        """Both boundary states fixed (its replay checks the fixed target only): bounded or free
        components are refused, as by every transcription but :class:`MultipleShooting`."""
        Transcription.check_boundaries(self, problem)

    def rates(self, R, p, V, w, u, t):
        sc, d = self.speed_scale, ca.DM(self.direction)
        tau = self.torque_scale * u
        out = self.fd(R_sb=R, V_b=V, theta=ca.DM.zeros(self.n), theta_dot=d * (sc * w), tau=d * tau)
        return out["V_b_dot"], d * out["theta_ddot"] / sc, 0

    def stage_cost(self, w, u, h):
        return h * ca.sumsqr(self.torque_scale * u)

    def initial_controls(self, problem, xs, joint_accelerations: bool = False):
        w = 0.5 * (xs[:-1, 12:] + xs[1:, 12:])
        return w**2  # steady drag torque κ θ̇² in units of the hover torque

    def unpack(self, problem, guess, x):
        up = super().unpack(problem, guess, x)
        _, us = self._split(np.asarray(x, dtype=float).ravel())
        torques = self.torque_scale * us  # (N, n), piecewise constant
        h = problem.duration / self.N

        def torque_function(t: float, _tau=torques):
            k = int(min(max(np.floor(t / h), 0), self.N - 1))
            return _tau[k].copy()

        up.interpolation = "speeds: state (integrated); torques: piecewise constant"
        up.extra = {"torque_function": torque_function, "torques": torques, "vehicle_bodies": self.vehicle}
        return up
