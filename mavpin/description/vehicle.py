"""The :class:`Vehicle`: a Pinocchio model with a free-flyer root plus resolved rotor, motor,
wing and drag data. Constant after loading (Pinocchio's model/data split: create a
``pin.Data`` per computation with :meth:`Vehicle.data`).

CONTRACT (filled in by the description layer; other modules rely on exactly these names).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from .types import BodyDrag, JointInfo, Rotor, RotorMode, Wing


@dataclass(frozen=True, slots=True)
class Vehicle:
    """A loaded vehicle.

    Attributes
    ----------
    name : vehicle name (bundled name, or the file stem).
    source : the file it was loaded from (URDF or sidecar TOML).
    urdf_path : the URDF file.
    model : Pinocchio model, ``JointModelFreeFlyer`` root (joint 1) — do not mutate.
    rotors, wings, body_drag : resolved description objects (ids refer to ``model``).
    joints : every non-root joint of ``model`` in Pinocchio order (rotor joints only in
        ``"bodies"`` mode).
    rotor_mode : Table 3.1 option the model was built with.
    drag : whether the aerodynamics are applied: body drag, wings and the airflow dependence of
        rotors (:mod:`mavpin.aero.rotor`); ``False`` leaves every rotor the thesis's static one.
    air_density [kg/m³]; gravity_world (3,) [m/s²] in ``{s}``.
    """

    name: str
    source: Path
    urdf_path: Path
    model: pin.Model
    rotors: tuple[Rotor, ...]
    wings: tuple[Wing, ...]
    body_drag: tuple[BodyDrag, ...]
    joints: tuple[JointInfo, ...]
    rotor_mode: RotorMode
    drag: bool
    air_density: float
    gravity_world: np.ndarray

    # -- convenience ------------------------------------------------------------------
    def data(self) -> pin.Data:
        """A fresh Pinocchio workspace for :attr:`model`."""
        return self.model.createData()

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    @property
    def mass(self) -> float:
        """Total mass of the model [kg] (rotors included unless ``rotors="ignored"``)."""
        return float(sum(I.mass for I in self.model.inertias))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def joint(self, name: str) -> JointInfo:
        """The actuated joint called ``name``."""
        return self._named("joint", self.joints, name)

    def idx_q(self, name: str) -> slice:
        """Slice of ``q`` holding joint ``name`` (``docs/conventions.md``, "State")."""
        j = self.joint(name)
        return slice(j.idx_q, j.idx_q + j.nq)

    def idx_v(self, name: str) -> slice:
        """Slice of ``v`` holding joint ``name``."""
        j = self.joint(name)
        return slice(j.idx_v, j.idx_v + self.model.joints[j.joint_id].nv)

    def rotor(self, name: str) -> Rotor:
        """The rotor called ``name``."""
        return self._named("rotor", self.rotors, name)

    def wing(self, name: str) -> Wing:
        """The wing called ``name``."""
        return self._named("wing", self.wings, name)

    def _named(self, kind: str, items, name: str):
        """The item of ``items`` called ``name``; ``KeyError`` naming the ``kind``'s that exist."""
        for x in items:
            if x.name == name:
                return x
        raise KeyError(f"vehicle {self.name!r} has no {kind} {name!r}; {kind}s: {[x.name for x in items]}")

    @property
    def body_rotors(self) -> tuple[Rotor, ...]:
        """Rotors that are joints of the model (their speed is a joint velocity)."""
        return tuple(r for r in self.rotors if r.joint_id is not None)

    @property
    def flow_rotors(self) -> tuple[Rotor, ...]:
        """Rotors whose wrench depends on the airflow (model ``momentum`` or ``table``, or rotor
        drag), when the aerodynamics are on (``drag``); empty otherwise."""
        return tuple(r for r in self.rotors if r.flow.depends_on_air) if self.drag else ()

    @property
    def has_aero(self) -> bool:
        """Whether any airflow-dependent wrench applies: ``drag`` and wings, body drag or
        :attr:`flow_rotors`."""
        return bool(self.drag and (self.wings or self.body_drag or self.flow_rotors))

    @property
    def input_rotors(self) -> tuple[Rotor, ...]:
        """Rotors whose speed is an *input* (massless, locked or ignored rotors)."""
        return tuple(r for r in self.rotors if r.joint_id is None)

    def neutral(self) -> np.ndarray:
        """Neutral configuration ``q`` (identity pose, joint angles zero)."""
        return pin.neutral(self.model)
