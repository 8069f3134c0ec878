"""mavpin: dynamics and optimal control of multirotor aerial vehicles of any design.

URDF (+ mavpin extension) → :class:`Vehicle` (Pinocchio model) → rotor and aerodynamic
wrenches → dynamics (Pinocchio RNEA/ABA, or the thesis's closed-form Lie-group equations on
numpy and CasADi) → simulation and optimal control. Conventions: ``docs/conventions.md``.
"""
from ._lazy import lazy_exports

__version__ = "0.1.0"

_LAZY = {"load_vehicle": ".description", "list_vehicles": ".description", "Vehicle": ".description",
         "VehicleFormatError": ".description", "simulate": ".simulation", "trim": ".steady_flight",
         "Trajectory": ".trajectory"}
__all__ = ["__version__", *_LAZY]
# Lazy exports, so that ``import mavpin`` stays cheap (Pinocchio loads on first use).
__getattr__, __dir__ = lazy_exports(__name__, _LAZY, [*globals(), *__all__])
