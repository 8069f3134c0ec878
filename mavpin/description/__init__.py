"""The vehicle description layer: vehicle files (URDF + mavpin extension, or sidecar TOML)
→ validated, immutable :class:`Vehicle` (``docs/vehicle-format.md``)."""
from .errors import VehicleFileNotFoundError, VehicleFormatError
from .loader import load_vehicle
from .registry import list_vehicles
from .vehicle import Vehicle

__all__ = ["load_vehicle", "list_vehicles", "Vehicle", "VehicleFormatError", "VehicleFileNotFoundError"]
