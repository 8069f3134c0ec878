"""The vehicle description layer: vehicle files (URDF + mavpin extension, or sidecar TOML)
→ validated, immutable :class:`Vehicle` (``docs/vehicle-format.md``).

:func:`load_vehicle` and :class:`Vehicle` are imported on first use (PEP 562): they need
Pinocchio, and the closed-form dynamics import :mod:`.types` from this package without it.
"""
from .._lazy import lazy_exports
from .errors import VehicleFileNotFoundError, VehicleFormatError
from .registry import list_vehicles

__all__ = ["load_vehicle", "list_vehicles", "Vehicle", "VehicleFormatError", "VehicleFileNotFoundError"]
# Lazy exports of the Pinocchio-backed loader and vehicle.
__getattr__, __dir__ = lazy_exports(__name__, {"load_vehicle": ".loader", "Vehicle": ".vehicle"},
                                    [*globals(), *__all__])
