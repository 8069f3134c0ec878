"""The vehicle description layer: vehicle files (URDF + mavpin extension, or sidecar TOML)
→ validated, immutable :class:`Vehicle` (``docs/vehicle-format.md``).

:func:`load_vehicle` and :class:`Vehicle` are imported on first use (PEP 562): they need
Pinocchio, and the closed-form dynamics import :mod:`.types` from this package without it.
"""
from .errors import VehicleFileNotFoundError, VehicleFormatError
from .registry import list_vehicles

__all__ = ["load_vehicle", "list_vehicles", "Vehicle", "VehicleFormatError", "VehicleFileNotFoundError"]


def __getattr__(name):
    """Lazy exports of the Pinocchio-backed loader and vehicle."""
    if name == "load_vehicle":
        from .loader import load_vehicle

        return load_vehicle
    if name == "Vehicle":
        from .vehicle import Vehicle

        return Vehicle
    raise AttributeError(f"module 'mavpin.description' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
