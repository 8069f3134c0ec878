"""What every transcription provides: a parametric NLP built once, and the maps to and from it.

A transcription turns an :class:`~optimal_control.problem.OCProblem` *family* (one plant, one
objective, one number of intervals ``N``) into a CasADi NLP (``SX`` or ``MX``; possibly with a compiled oracle library)::

    min_x f(x, p)   s.t.  lbg ≤ g(x, p) ≤ ubg,   lbx ≤ x ≤ ubx

whose parameters ``p`` carry everything that changes from one problem to the next (duration,
boundary poses or chart centres); boundary twists and rotor speeds enter through ``lbx``/``ubx``.
The NLP is built once (:meth:`Transcription.__init__`) and solved many times.

Rotor speeds inside the NLP are scaled by the plant's mean hover speed (decision variable
``w = θ̇ / θ̇_hover``) and the objective by the cost of hovering for the horizon, so that both
are of order one.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from ..guess import Guess
from ..plant import Plant
from ..problem import Objective, OCProblem

# Gauss–Legendre nodes and weights on [0, 1]
GL3_NODES = np.array([0.5 - np.sqrt(15) / 10, 0.5, 0.5 + np.sqrt(15) / 10])
GL3_WEIGHTS = np.array([5 / 18, 8 / 18, 5 / 18])


@dataclass
class NLP:
    """Symbolic NLP: ``x``, ``p`` (SX columns), ``f`` (scaled objective), ``g`` with constant
    bounds, the unscaled objective ``J``, and per-row equality flags (for fatrop)."""

    x: ca.SX | ca.MX
    p: ca.SX | ca.MX
    f: ca.SX | ca.MX
    g: ca.SX | ca.MX
    lbg: np.ndarray
    ubg: np.ndarray
    J: ca.SX | ca.MX
    equality: list = field(default_factory=list)
    stagewise: bool = False  # True when x = (x0,u0,x1,...,xN) and g = gap constraints in order
    options: dict = field(default_factory=dict)  # extra nlpsol options (custom derivatives)
    library: str | None = None  # compiled oracle library the solver is created from


@dataclass
class Unpacked:
    """Node trajectories of a solution and the rotor-speed interpolant it implies."""

    times: np.ndarray
    poses: np.ndarray
    twists: np.ndarray
    speeds: np.ndarray
    speed_function: Callable[[float], np.ndarray]
    interpolation: str
    extra: dict = field(default_factory=dict)  # e.g. a motor-torque function for rotor bodies


class Transcription(ABC):
    """Base class. Subclasses set :attr:`name`, :attr:`speed_interpolation` and build :attr:`nlp`."""

    name = "abstract"
    speed_interpolation = "linear"

    def __init__(self, plant: Plant, N: int, objective: Objective):
        if int(N) != N or N < 2:
            raise ValueError(f"number of intervals N must be an integer ≥ 2, got {N!r}")
        self.plant = plant
        self.N = int(N)
        self.objective = objective
        self.n = plant.n_rotors
        self.speed_scale = float(np.mean(plant.hover_speeds(bounded=False)))
        self.hover_rate = float(objective(plant.hover_speeds(bounded=False), plant))  # cost per second of hovering
        self.nlp = self._build()

    # -- to be provided --------------------------------------------------------------------
    @abstractmethod
    def _build(self) -> NLP: ...

    @abstractmethod
    def parameters(self, problem: OCProblem, guess: Guess) -> np.ndarray: ...

    @abstractmethod
    def bounds(self, problem: OCProblem, guess: Guess | None = None) -> tuple[np.ndarray, np.ndarray]: ...

    @abstractmethod
    def initial_point(self, problem: OCProblem, guess: Guess) -> np.ndarray: ...

    @abstractmethod
    def unpack(self, problem: OCProblem, guess: Guess, x: np.ndarray) -> Unpacked: ...

    # -- shared helpers ----------------------------------------------------------------------
    def constraint_bounds(self, problem: OCProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(lbg, ubg)`` of the NLP for ``problem`` (default: the NLP's own, the same for every
        problem of the family)."""
        return self.nlp.lbg, self.nlp.ubg

    def check(self, problem: OCProblem) -> None:
        """Refuse a problem of another family (plant, objective) than the one built."""
        if problem.plant is not self.plant and problem.plant != self.plant:
            raise ValueError(f"problem is for plant {problem.plant.name!r}; this {self.name} NLP was "
                             f"built for {self.plant.name!r}")
        if problem.objective.name != self.objective.name:
            raise ValueError(f"problem objective {problem.objective.name!r} differs from the NLP's "
                             f"{self.objective.name!r}; build another planner")
        if not hasattr(self, "time_weight") and getattr(problem, "duration_bounds", None) is not None:
            raise ValueError(f"the problem's final time is free (duration_bounds); the {self.name} transcription "
                             "has a fixed one: use transcription 'shooting' with solver 'ipopt'")
        if not hasattr(self, "scene") and (getattr(problem, "scene", None) is not None or problem.waypoints):
            raise ValueError(f"a scene or waypoints need transcription 'shooting' with solver 'ipopt'; the "
                             f"{self.name} transcription has no path constraints")
        self.check_boundaries(problem)

    def check_boundaries(self, problem: OCProblem) -> None:
        """Refuse boundary components that are bounded or free
        (:meth:`~optimal_control.problem.OCProblem.boundary_bounds`) when this transcription
        cannot honour them (default: it fixes both boundary states)."""
        loose = _loose_components(problem)
        if loose:
            raise ValueError(f"the {self.name} transcription fixes both boundary states; the bounded or "
                             f"free components ({loose}) need transcription 'shooting' with solver 'ipopt'")

    def running_cost(self, w):
        """Unscaled running cost ``L(θ̇)`` at scaled speeds ``w`` (CasADi)."""
        return self.objective(self.speed_scale * w, self.plant)


def _loose_components(problem: OCProblem, names=None) -> str:
    """``"initial wz; final z, vx"``: the bounded or free boundary components of ``problem``
    (only those in ``names``, if given), or ``""``."""
    parts = []
    for end in ("initial", "final"):
        loose = [k for k in problem.boundary_bounds(end) if names is None or k in names]
        if loose:
            parts.append(f"{end} {', '.join(loose)}")
    return "; ".join(parts)
