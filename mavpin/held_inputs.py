"""Constant inputs to hold through a simulation: the hover, given rotor speeds, or a trim.

:func:`held_inputs` gives the initial state and the constant inputs that ``mavpin simulate``
holds (``--hover``, ``--speeds``, ``--trim V --climb GAMMA``), ready for
:func:`mavpin.simulation.simulate`. The vehicle starts at the origin of the world frame {s}
(z up), level and at rest, except for a trim, which starts in its steady flight along world x
(:func:`mavpin.steady_flight.trim`). Rotor speeds [rad/s] are in ``vehicle.rotors`` order (the
order of ``mavpin info``); rotors that are bodies of the model start at these speeds and their
motors apply the constant torque that balances their drag torque at t = 0
(:func:`mavpin.simulation.holding_torques`); the other rotors take the speeds as inputs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description.vehicle import Vehicle


@dataclass(frozen=True, slots=True)
class HeldInputs:
    """Initial state (Pinocchio ``q0`` (nq,), ``v0`` (nv,)) and the inputs held constant: ``speeds``
    of ``vehicle.input_rotors`` [rad/s] (``None`` if there are none) and joint ``torques``
    (nv − 6,) [N·m or N], in ``vehicle.joints`` order.

    ``violations``: what the run breaks by construction (a hover the rotors cannot hold), to be
    added to the result's violations (:meth:`SimulationResult.with_violations`); ``warnings``:
    what the caller should tell the user (a trim outside the limits, a hover at the closest speeds).
    """

    q0: np.ndarray
    v0: np.ndarray
    speeds: np.ndarray | None
    torques: np.ndarray
    violations: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


def held_inputs(vehicle: Vehicle, *, speeds=None, trim_speed: float | None = None,
                climb: float = 0.0) -> HeldInputs:
    """The hover (default), constant rotor ``speeds`` [rad/s] (one per rotor), or the steady-flight
    trim at airspeed ``trim_speed`` [m/s] and climb angle ``climb`` [rad] — see the module text.

    Raises ``ValueError`` for ``speeds`` of the wrong length, for both ``speeds`` and
    ``trim_speed``, for a ``climb`` without ``trim_speed``, and when no trim exists (the message
    is the trim's).
    """
    from .simulation import holding_torques, state_with_rotor_speeds

    if speeds is not None and trim_speed is not None:
        raise ValueError("give rotor speeds or a trim speed, not both")
    if climb != 0.0 and trim_speed is None:
        raise ValueError(f"a climb angle ({climb:g} rad) needs a trim speed")
    if trim_speed is not None:
        from .steady_flight import trim

        tr = trim(vehicle, trim_speed, climb)
        if not tr.success:
            raise ValueError(tr.message)
        ic = tr.initial_condition()
        warnings = () if tr.feasible else (f"the trim breaks limits: {tr.message}",)
        return HeldInputs(ic["q0"], ic["v0"], ic["speeds"], ic["torques"], warnings=warnings)
    violations, warnings = (), ()
    if speeds is None:
        from .wrenches import hover

        h = hover(vehicle)
        if not h.feasible:
            warnings = (f"{h.message}; using the closest speeds",)
            violations = (f"hover not held: {h.message}; the rotors run at the closest speeds "
                          "within their limits and the vehicle does not hover",)
        speeds = h.speeds
    q0, v0, om = state_with_rotor_speeds(vehicle, np.asarray(speeds, dtype=float))
    return HeldInputs(q0, v0, om, holding_torques(vehicle, q0, v0, om), violations, warnings)


__all__ = ["HeldInputs", "held_inputs"]
