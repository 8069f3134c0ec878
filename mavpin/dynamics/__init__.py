"""Vehicle dynamics: the Pinocchio path, the closed form (numpy/CasADi) and one entry point.

``dynamics(vehicle, backend="pinocchio" | "numpy" | "casadi", *, wind=None)``
(:mod:`mavpin.dynamics.entry`, ``docs/dynamics.md``) gives forward, inverse and hybrid dynamics
and motor voltages with one signature on every backend, in Pinocchio's ``(q, v)`` ordering.
Exports are lazy (PEP 562): the closed-form submodules import without Pinocchio.
"""
from .._lazy import lazy_exports

_LAZY = {"dynamics": ".entry", "VehicleDynamics": ".entry", "BACKENDS": ".entry"}
__all__ = list(_LAZY)
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, [*globals(), *__all__])
