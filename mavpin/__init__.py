"""mavpin: dynamics and optimal control of multirotor aerial vehicles of any design.

URDF (+ mavpin extension) → :class:`Vehicle` (Pinocchio model) → rotor and aerodynamic
wrenches → dynamics (Pinocchio RNEA/ABA, or the thesis's closed-form Lie-group equations on
numpy and CasADi) → simulation and optimal control. Conventions: ``docs/conventions.md``.
"""
__version__ = "0.1.0"
