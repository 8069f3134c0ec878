"""Aerodynamics of wings and body drag (thesis §3.2.1 and eq. 3.1.7), numpy and CasADi.

Data flow: wind (:mod:`mavpin.wind`) and a frame's twist → airspeed, ``α``, ``β`` and wind axes
(:mod:`.wing`) → coefficients, analytic or tabulated (:mod:`.coefficients`, :mod:`.table`) →
wrench at the wing frame ``{wα'}``; per-axis body drag (:mod:`.drag`). Two consumers:
:func:`aero_wrenches` (Pinocchio external forces, :mod:`.pinocchio_path`) and :func:`aero_hooks`
(closed-form hooks for the recursive dynamics, :mod:`.hooks`). The Pinocchio path is imported on
first use (PEP 562), so that the closed form and its hooks load without Pinocchio.
"""
from .coefficients import analytic_aero, analytic_coefficients, coefficients, default_lift_slope
from .drag import body_drag_wrench
from .hooks import aero_hooks, aero_wrench_on_joint, body_drag_closed_form, wing_wrench_closed_form
from .table import CoefficientTable, TableRangeWarning, coefficient_table
from .wing import AIRSPEED_EPS, air_data, wind_to_wing_rotation, wing_coefficients, wing_wrench

__all__ = [
    "analytic_aero", "analytic_coefficients", "coefficients", "default_lift_slope",
    "body_drag_wrench", "aero_hooks", "aero_wrench_on_joint", "body_drag_closed_form",
    "wing_wrench_closed_form", "aero_wrenches", "frame_wrenches", "CoefficientTable",
    "TableRangeWarning", "coefficient_table", "AIRSPEED_EPS", "air_data", "wind_to_wing_rotation",
    "wing_coefficients", "wing_wrench",
]

_PINOCCHIO_PATH = ("aero_wrenches", "frame_wrenches")


def __getattr__(name):
    """Lazy exports of :mod:`.pinocchio_path` (it imports Pinocchio)."""
    if name in _PINOCCHIO_PATH:
        from . import pinocchio_path

        return getattr(pinocchio_path, name)
    raise AttributeError(f"module 'mavpin.aero' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
