"""One dynamics entry point per vehicle, the same on the three backends (issue 10, item 4).

``dynamics(vehicle, backend)`` returns a :class:`VehicleDynamics` whose methods have identical
signatures whichever backend computes them:

=============  ==================================================================================
backend        what computes
=============  ==================================================================================
"pinocchio"    :mod:`mavpin.dynamics.pinocchio_dynamics` (ABA, RNEA, the hybrid form; numpy)
"numpy"        the recursive closed form :class:`~mavpin.dynamics.recursive.TreeDynamics` on numpy
"casadi"       the same closed form on CasADi: ``SX``/``MX``/``DM`` inputs (numbers are lifted to
               ``DM``) give CasADi expressions; ``forward_function()``… give ``casadi.Function``\\ s
=============  ==================================================================================

Interface: Pinocchio's ordering (``docs/conventions.md``, ``docs/dynamics.md``)
-------------------------------------------------------------------------------
* ``q`` (nq,): ``p`` [m] of ``{b}`` in ``{s}``, quaternion ``(x, y, z, w)`` of ``{b}`` in ``{s}``
  (unit norm to 1e−8 for numeric ``q``), one entry per revolute/prismatic joint [rad, m],
  ``(cos θ, sin θ)`` per continuous joint;
* ``v`` (nv,): body twist in ``{b}`` (LOCAL), **linear first** ``(v [m/s], ω [rad/s])``, then one
  rate per joint; ``a = v̇`` (nv,) the same layout (``a[0:6]`` = ``V̇_b`` in Pinocchio order);
* ``tau`` (nv,): ``tau[0:6]`` a wrench ``(f [N], τ [N·m])`` on ``{b}`` in ``{b}`` (zero for a flying
  vehicle: external effects are the rotor and aerodynamic wrenches), ``tau[6:]`` the joint torques
  [N·m] / forces [N] (rotor bodies: ``direction ·`` motor torque);
* ``omega_inputs`` (n_in,): speeds [rad/s] of the massless/locked rotors, ordered as
  ``vehicle.input_rotors`` (required when there are any); ``t`` [s]: time, for the wind.

CasADi inputs are columns ``(n, 1)``; CasADi outputs are columns too. Wind: ``wind=`` (a constant
world-frame vector [m/s], a callable ``(p_world, t) -> (3,)`` or a :class:`mavpin.wind.Wind`)
acts on wings and body drag of a vehicle loaded with ``drag=True`` — through ``wind=``/``t`` of
the Pinocchio path and through the closed-form hooks :func:`mavpin.aero.hooks.aero_hooks`.

The thesis ordering ``(R_sb, V_b = (ω, v), θ, θ̇)`` of the closed form is reached only through
:class:`mavpin.state.VehicleState` and the :mod:`mavpin.spatial` reorderings.
"""
from __future__ import annotations

import numpy as np

from ..backend import is_symbolic

BACKENDS = ("pinocchio", "numpy", "casadi")

__all__ = ["BACKENDS", "VehicleDynamics", "dynamics"]


def dynamics(vehicle, backend: str = "pinocchio", *, wind=None) -> "VehicleDynamics":
    """The dynamics of ``vehicle`` (a :class:`~mavpin.description.vehicle.Vehicle`) on ``backend``
    (``"pinocchio"``, ``"numpy"`` or ``"casadi"``), in wind ``wind`` (see the module doc)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: use one of {', '.join(map(repr, BACKENDS))}")
    if not all(hasattr(vehicle, a) for a in ("model", "rotors", "joints")):
        raise TypeError(f"dynamics: expected a mavpin Vehicle (mavpin.load_vehicle), got "
                        f"{type(vehicle).__name__}")
    return VehicleDynamics(vehicle, backend, wind)


class VehicleDynamics:
    """Forward, inverse and hybrid dynamics and motor voltages of one vehicle on one backend.

    Build with :func:`dynamics`. The public methods are defined once here (one signature for all
    backends); they check shapes, then call the backend. Attributes: ``vehicle``, ``backend``,
    ``wind``, ``nq``, ``nv``, ``n_joints`` (= nv − 6), ``n_inputs`` (input rotors).
    """

    def __init__(self, vehicle, backend: str, wind=None):
        from ..wind import as_wind

        self.vehicle, self.backend, self.wind = vehicle, backend, wind
        self._wind = as_wind(wind)
        m = vehicle.model
        self.nq, self.nv, self.n_joints = m.nq, m.nv, m.nv - 6
        self.n_inputs = len(vehicle.input_rotors)
        self._tree = None
        if backend != "pinocchio":
            from .recursive import TreeDynamics

            self._tree = TreeDynamics.from_vehicle(vehicle)

    def __repr__(self):
        return f"<VehicleDynamics {self.vehicle.name!r} backend={self.backend!r}>"

    # -- the four entry points ---------------------------------------------------------------
    def forward(self, q, v, tau, omega_inputs=None, t=0.0):
        """FORWARD dynamics: ``a = v̇`` (nv,) from ``tau`` (nv,) at ``(q, v)`` (ABA; the closed
        form's articulated-body recursion, ``tau[0:6]`` entering as a wrench on ``{b}``)."""
        q, v, tau, omega_inputs = self._inputs(q, v, ("tau", tau, self.nv), omega_inputs)
        t = self._time(t)
        if self._tree is None:
            from . import pinocchio_dynamics as pd

            return pd.forward_dynamics(self.vehicle, q, v, tau, omega_inputs, wind=self.wind, t=t)
        from ..spatial import force_from_pin, motion_to_pin

        s, o = self._state(q, v)
        Vd, qdd = self._tree.forward(s.R_sb, s.V_b, s.theta, s.theta_dot, tau[6:], omega_inputs,
                                     self._hooks(t), {1: force_from_pin(tau[0:6])}, s.p_sb)
        return o.vec(motion_to_pin(Vd), qdd)

    def inverse(self, q, v, a, omega_inputs=None, t=0.0):
        """INVERSE dynamics: ``tau`` (nv,) that produces ``a`` at ``(q, v)`` (RNEA; Algorithm 1).

        ``tau[0:6]`` is the residual wrench ``(f, τ)`` on ``{b}`` in ``{b}`` that an outside agent
        would have to add (zero for a consistent ``a``; thesis eq. 3.2.27), ``tau[6:]`` the joint
        torques (eq. 3.1.6)."""
        q, v, a, omega_inputs = self._inputs(q, v, ("a", a, self.nv), omega_inputs)
        t = self._time(t)
        if self._tree is None:
            from . import pinocchio_dynamics as pd

            return pd.inverse_dynamics(self.vehicle, q, v, a, omega_inputs, wind=self.wind, t=t)
        from ..spatial import force_to_pin, motion_from_pin

        s, o = self._state(q, v)
        F_b, tau = self._tree.inverse(s.R_sb, s.V_b, s.theta, s.theta_dot, motion_from_pin(a[0:6]),
                                      a[6:], omega_inputs, self._hooks(t), None, s.p_sb)
        return o.vec(force_to_pin(F_b), tau)

    def hybrid(self, q, v, joint_accelerations, omega_inputs=None, t=0.0):
        """HYBRID dynamics (thesis eq. 3.1.12): ``(a_base (6,), joint_torques (nv − 6,))`` from the
        joint accelerations; ``a_base`` is ``V̇_b`` in Pinocchio order (linear first, LOCAL)."""
        q, v, qdd, omega_inputs = self._inputs(
            q, v, ("joint_accelerations", joint_accelerations, self.n_joints), omega_inputs)
        t = self._time(t)
        if self._tree is None:
            from . import pinocchio_dynamics as pd

            return pd.hybrid_dynamics(self.vehicle, q, v, qdd, omega_inputs, wind=self.wind, t=t)
        from ..spatial import motion_to_pin

        s, o = self._state(q, v)
        Vd, tau = self._tree.hybrid(s.R_sb, s.V_b, s.theta, s.theta_dot, qdd, omega_inputs,
                                    self._hooks(t), None, s.p_sb)
        return motion_to_pin(Vd), (tau if o.name == "casadi" else np.asarray(tau, dtype=float))

    def motor_voltages(self, q, v, tau, omega_inputs=None):
        """Motor voltages [V] (thesis eq. 3.1.22, 3.3.36) by rotor or joint name: rotors with a
        motor (``vehicle.rotors`` order; rotor bodies from ``tau``, massless rotors from the drag
        balance at ``omega_inputs``), then tilt/arm joints with a motor. Values are floats, or
        CasADi scalars on ``"casadi"``."""
        q, v, tau, omega_inputs = self._inputs(q, v, ("tau", tau, self.nv), omega_inputs)
        if self._tree is None:
            from . import pinocchio_dynamics as pd

            return pd.motor_voltages(self.vehicle, q, v, tau, omega_inputs)
        names, values = self._tree.motor_voltages(v[6:], tau[6:], omega_inputs)
        if self.backend == "numpy":
            values = [float(x) for x in values]
        return dict(zip(names, values))

    # -- casadi.Function conveniences ("casadi" backend) --------------------------------------
    def forward_function(self, symbol=None, name: str = "forward"):
        """``casadi.Function`` ``(q, v, tau[, omega_in], t) → a`` of :meth:`forward`."""
        return self._function("forward", [("tau", self.nv)], ["a"], symbol, name)

    def inverse_function(self, symbol=None, name: str = "inverse"):
        """``casadi.Function`` ``(q, v, a[, omega_in], t) → tau`` of :meth:`inverse`."""
        return self._function("inverse", [("a", self.nv)], ["tau"], symbol, name)

    def hybrid_function(self, symbol=None, name: str = "hybrid"):
        """``casadi.Function`` ``(q, v, joint_accelerations[, omega_in], t) → (a_base,
        joint_torques)`` of :meth:`hybrid`."""
        return self._function("hybrid", [("joint_accelerations", self.n_joints)],
                              ["a_base", "joint_torques"], symbol, name)

    def motor_voltage_function(self, symbol=None, name: str = "motor_voltages"):
        """``(casadi.Function (q, v, tau[, omega_in]) → u, names)`` of :meth:`motor_voltages`."""
        import casadi as ca

        symbol = symbol or ca.SX
        args = self._symbols(symbol, [("tau", self.nv)], time=False)
        u = self.motor_voltages(*(a for _, a in args))
        values = list(u.values())
        used = [(n, a) for n, a in args if a is not None]
        return (ca.Function(name, [a for _, a in used], [ca.vertcat(*values) if values else symbol(0, 1)],
                            [n for n, _ in used], ["u"]), list(u))

    def _symbols(self, symbol, extra, time=True):
        self._need_casadi("casadi.Function")
        args = [("q", symbol.sym("q", self.nq)), ("v", symbol.sym("v", self.nv))]
        args += [(n, symbol.sym(n, k)) for n, k in extra]
        args.append(("omega_in", symbol.sym("omega_in", self.n_inputs) if self.n_inputs else None))
        if time:
            args.append(("t", symbol.sym("t")))
        return args

    def _function(self, method, extra, outputs, symbol, name):
        import casadi as ca

        args = self._symbols(symbol or ca.SX, extra)
        out = getattr(self, method)(*(a for _, a in args))
        out = list(out) if isinstance(out, tuple) else [out]
        used = [(n, a) for n, a in args if a is not None]
        return ca.Function(name, [a for _, a in used], out, [n for n, _ in used], outputs)

    # -- helpers ---------------------------------------------------------------------------
    def _need_casadi(self, what):
        if self.backend != "casadi":
            raise ValueError(f"{what} needs backend='casadi' (this is {self.backend!r}): "
                             f"mavpin.dynamics.dynamics(vehicle, 'casadi')")

    def _time(self, t):
        """``t`` [s]: a real number, or a CasADi scalar on ``"casadi"``."""
        if is_symbolic(t):
            if self.backend != "casadi" or t.numel() != 1:
                raise ValueError(f"t is a CasADi {type(t).__name__} of shape {t.shape}; backend "
                                 f"{self.backend!r} takes a number (a CasADi scalar only on 'casadi')")
            return t
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"t = {t!r}: expected the time in seconds (a number)") from None
        if not np.isfinite(t):
            raise ValueError(f"t = {t}: the time must be finite")
        return t

    def _hooks(self, t):
        from ..aero.hooks import aero_hooks

        return aero_hooks(self.vehicle, self._wind, t)

    def _state(self, q, v):
        from ..backend import ops
        from ..state import VehicleState

        s = VehicleState.from_pin(self.vehicle, q, v)
        return s, ops(q, v)

    def _inputs(self, q, v, third, omega_inputs):
        """Checked ``(q, v, x, omega_inputs)``: shapes (a ``ValueError`` naming the argument, its
        shape and the vehicle's), finite numbers and unit norms for numeric inputs, CasADi
        values (numbers lifted to ``DM``) on ``"casadi"``."""
        name, x, n = third
        if omega_inputs is None and self.n_inputs:
            raise ValueError(
                f"vehicle {self.vehicle.name!r} has {self.n_inputs} rotor(s) whose speed is an input "
                f"({', '.join(r.name for r in self.vehicle.input_rotors)}): pass omega_inputs [rad/s], "
                "one per rotor (vehicle.input_rotors order)")
        if omega_inputs is not None and not self.n_inputs:
            size = omega_inputs.numel() if is_symbolic(omega_inputs) else np.size(omega_inputs)
            if size:
                raise ValueError(f"omega_inputs has {size} entries; vehicle {self.vehicle.name!r} has "
                                 "no input rotors (pass None)")
            omega_inputs = None
        if not is_symbolic(q):  # numeric q: unit quaternion and (cos, sin) pairs on every backend
            from .pinocchio_dynamics import check_configuration

            check_configuration(self.vehicle, self._vector("q", q, self.nq, lift=False))
        checked = [self._vector("q", q, self.nq), self._vector("v", v, self.nv),
                   self._vector(name, x, n)]
        checked.append(None if omega_inputs is None
                       else self._vector("omega_inputs", omega_inputs, self.n_inputs))
        return tuple(checked)

    def _vector(self, label, x, n, lift=True):
        hint = (f"; vehicle {self.vehicle.name!r} needs ({n},) (docs/dynamics.md: q = [p, quat xyzw, "
                f"joints], v = [v_b, ω_b, joint rates])")
        if is_symbolic(x):
            if self.backend != "casadi":
                raise ValueError(f"{label} is a CasADi {type(x).__name__}; backend {self.backend!r} "
                                 "takes numbers only (use backend='casadi')")
            if x.shape != (n, 1) and not (n == 0 and x.numel() == 0):
                raise ValueError(f"{label} has shape {x.shape}, expected a ({n}, 1) column{hint}")
            return x
        arr = np.asarray(x, dtype=float)
        if arr.shape != (n,):
            raise ValueError(f"{label} has shape {arr.shape}{hint}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{label} holds non-finite values: {arr.tolist()}")
        if lift and self.backend == "casadi":
            import casadi as ca

            return ca.DM(arr.reshape(-1, 1))
        return arr
