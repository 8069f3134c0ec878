"""Feedback control and closed-loop flight (issue 13).

* :mod:`mavpin.control.se3`: the geometric tracking controller on SE(3) (Lee, Leok & McClamroch
  2010) with the vehicle's allocation and thrust-priority saturation;
* :mod:`mavpin.control.reference`: what a controller tracks (a fixed target, a trajectory);
* :mod:`mavpin.control.closed_loop`: the closed-loop run on the Pinocchio model (control rate,
  zero-order hold, rotor speed loops, noise, delay; tracking errors);
* :mod:`mavpin.control.models`: plant variants (mass/inertia mismatch, body drag for gusts).

**Controller registry** (the extension point of ``mavpin fly --controller NAME``): a controller
*factory* ``factory(vehicle, reference, **options) -> controller`` is registered under a name,
either in Python (:func:`register_controller`) or by a package, with an entry point in the group
``mavpin.controllers`` (``name = "package.module:factory"``), so a planner package can add a
model-predictive controller without mavpin importing it. ``controller(t, q, v)`` returns a
:class:`~mavpin.control.se3.Command` (or an array of rotor speeds [rad/s], ``vehicle.rotors``
order); ``reference`` is a callable ``t -> Reference`` (:mod:`mavpin.control.reference`).
"""
from __future__ import annotations

from typing import Callable

from .closed_loop import ClosedLoopResult, Disturbances, run_closed_loop
from .reference import FixedTarget, Reference, TrajectoryReference
from .se3 import AllocationError, Command, SE3Controller, SE3Gains

ENTRY_POINT_GROUP = "mavpin.controllers"

_FACTORIES: dict[str, Callable] = {"se3": SE3Controller}


def register_controller(name: str, factory: Callable) -> None:
    """Make ``factory(vehicle, reference, **options)`` available as controller ``name``."""
    if not (isinstance(name, str) and name.isidentifier()):
        raise ValueError(f"controller name {name!r}: use a plain identifier such as 'mpc'")
    _FACTORIES[name] = factory


def _entry_points() -> dict:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def controller_names() -> tuple[str, ...]:
    """Names of the registered controllers (built-in, registered, and installed entry points)."""
    return tuple(sorted(set(_FACTORIES) | set(_entry_points())))


def make_controller(name: str, vehicle, reference, **options):
    """The controller ``name`` for ``vehicle`` tracking ``reference``; ``ValueError`` naming the
    known controllers for an unknown name."""
    factory = _FACTORIES.get(name)
    if factory is None:
        ep = _entry_points().get(name)
        if ep is None:
            raise ValueError(f"unknown controller {name!r}; known: {', '.join(controller_names())}")
        factory = ep.load()
    return factory(vehicle, reference, **options)


__all__ = ["SE3Controller", "SE3Gains", "Command", "AllocationError", "Reference", "FixedTarget",
           "TrajectoryReference", "run_closed_loop", "ClosedLoopResult", "Disturbances",
           "register_controller", "make_controller", "controller_names", "ENTRY_POINT_GROUP"]
