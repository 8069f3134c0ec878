"""Optimal control of any mavpin vehicle with CasADi: vehicle → plant → problem →
transcription/solver → result → Pinocchio replay.

>>> from optimal_control import OCProblem, Planner, load_plant
>>> plant = load_plant("phantom2")                       # the vehicle's URDF (Table 4.1)
>>> problem = OCProblem.point_to_point(plant, (1, 0, 0), 0.0, duration=3.0)
>>> result = Planner(plant, 20, compiled=False).solve(problem)   # replayed through Pinocchio
>>> result.success, result.failures
(True, [])

Public names: :func:`load_plant`, :class:`Plant` (the vehicle for planning), :class:`OCProblem`
and :class:`BoundaryState` (the problem), :class:`Planner` and :func:`plan` (build once, solve
many), :class:`PlanResult`, :class:`FinalTolerance` and :class:`ReplayReport` (results),
:func:`replay`, and the errors :class:`PlantError`, :class:`ProblemError`.
See ``docs/optimal-control.md``.
"""
from .plant import Plant, PlantError, load_plant, phantom2_table_4_1
from .problem import BoundaryState, OCProblem, ProblemError, make_objective
from .replay import replay
from .result import FinalTolerance, PlanResult, ReplayReport
from .solve import Planner, plan

__all__ = ["Plant", "PlantError", "load_plant", "phantom2_table_4_1", "BoundaryState", "OCProblem",
           "ProblemError", "make_objective", "replay", "FinalTolerance", "PlanResult", "ReplayReport",
           "Planner", "plan"]
