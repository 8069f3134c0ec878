"""mavpin: dynamics and optimal control of multirotor aerial vehicles of any design.

URDF (+ mavpin extension) → :class:`Vehicle` (Pinocchio model) → rotor and aerodynamic
wrenches → dynamics (Pinocchio RNEA/ABA, or the thesis's closed-form Lie-group equations on
numpy and CasADi) → simulation and optimal control. Conventions: ``docs/conventions.md``.
"""
__version__ = "0.1.0"

_DESCRIPTION_EXPORTS = ("load_vehicle", "list_vehicles", "Vehicle", "VehicleFormatError")
__all__ = ["__version__", *_DESCRIPTION_EXPORTS, "simulate", "trim"]


def __getattr__(name):
    """Lazy exports, so that ``import mavpin`` stays cheap (Pinocchio loads on first use)."""
    if name in _DESCRIPTION_EXPORTS:
        from . import description

        return getattr(description, name)
    if name == "simulate":
        from .simulation import simulate

        return simulate
    if name == "trim":
        from .steady_flight import trim

        return trim
    raise AttributeError(f"module 'mavpin' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
