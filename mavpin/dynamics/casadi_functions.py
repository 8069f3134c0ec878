"""CasADi function factories for the recursive closed form (:mod:`mavpin.dynamics.recursive`).

Each factory builds the expressions of :class:`~mavpin.dynamics.recursive.TreeDynamics` once,
on ``casadi.SX`` (or ``MX``) symbols, and returns a ``casadi.Function`` with named inputs and
outputs, ready to evaluate numerically, differentiate (``jacobian``), ``map`` over many states
or generate C code. Orderings are the thesis's (``docs/conventions.md``):

==============  =========  ===========================================================
name            shape      meaning
==============  =========  ===========================================================
``R_sb``        3×3        attitude of ``{b}`` in ``{s}`` (``attitude="rotation"``)
``quat_sb``     4          the same as a quaternion ``(x, y, z, w)`` (``attitude="quaternion"``;
                           normalised inside, Pinocchio's ``q[3:7]``)
``V_b``         6          body twist ``(ω, v)`` in ``{b}`` [rad/s, m/s]
``theta``       n          joint angles [rad] / displacements [m], Pinocchio joint order
``theta_dot``   n          joint velocities (rotor bodies: ``direction ·`` rotor speed)
``tau``         n          joint torques [N·m] / forces [N] (rotors: ``direction ·`` motor torque)
``omega_in``    n_in       speeds of massless/locked rotors (``Vehicle.input_rotors``) [rad/s]
``p_sb``        3          optional position of ``{b}`` in ``{s}`` [m], for position-dependent
                           hooks (wind fields); ``position_input=True``
``F_ext``       6×(n+1)    optional extra wrench on every body (column 0 = ``{b}``, column ``k``
                           = Pinocchio joint ``k+1``), in that body's frame, thesis order (τ, f)
``V_b_dot``     6          ``V̇_b`` (thesis order)
``theta_ddot``  n          joint accelerations
``F_b``         6          body-equation residual (inverse dynamics), in ``{b}``, thesis order
==============  =========  ===========================================================

``omega_in`` is present only when the vehicle has input rotors, ``p_sb`` and ``F_ext`` only on
request (in that order, after the others).

Example: the DJI Phantom 2 hovers when each motor balances its rotor's drag torque
``r_iᵀ K_d r_i θ̇_i²`` (eq. 3.1.6; rotor-body joint values are ``direction ·`` rotor values):

>>> import numpy as np, mavpin
>>> from mavpin.wrenches import hover
>>> vehicle = mavpin.load_vehicle("phantom2")
>>> f = forward_dynamics_function(vehicle)
>>> speeds = hover(vehicle).speeds                                   # rad/s
>>> d = np.array([r.direction for r in vehicle.rotors])
>>> k_d = np.array([r.axis @ (r.k_drag * r.axis) for r in vehicle.rotors])
>>> out = f(R_sb=np.eye(3), V_b=np.zeros(6), theta=np.zeros(4), theta_dot=d * speeds,
...         tau=d * k_d * speeds**2)
>>> a_b, a_j = out["V_b_dot"].full(), out["theta_ddot"].full()          # casadi.DM -> numpy
>>> bool(np.abs(a_b).max() < 1e-9 and np.abs(a_j).max() < 1e-9)
True
"""
from __future__ import annotations

import casadi as ca

from .recursive import TreeDynamics


def tree_of(vehicle_or_tree) -> TreeDynamics:
    """The :class:`TreeDynamics` of a :class:`~mavpin.description.vehicle.Vehicle` (or the tree
    itself). A vehicle is recognised by its ``model``, ``rotors`` and ``joints`` (duck typing:
    this module imports neither Pinocchio nor the vehicle class)."""
    if isinstance(vehicle_or_tree, TreeDynamics):
        return vehicle_or_tree
    if all(hasattr(vehicle_or_tree, a) for a in ("model", "rotors", "joints")):
        return TreeDynamics.from_vehicle(vehicle_or_tree)
    raise TypeError(f"expected a mavpin Vehicle or TreeDynamics, got {type(vehicle_or_tree).__name__}")


def quaternion_to_rotation(quat):
    """``R_sb`` (3×3) of a quaternion ``(x, y, z, w)`` (normalised first; CasADi expression)."""
    qn = quat / ca.norm_2(quat)
    x, y, z, w = qn[0], qn[1], qn[2], qn[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def quaternion_rate(quat, omega_b):
    """``q̇ = ½ q ⊗ (ω_b, 0)`` for ``q = (x, y, z, w)`` and the body angular velocity ``ω_b``."""
    v, w = quat[0:3], quat[3]
    return ca.vertcat(0.5 * (w * omega_b + ca.cross(v, omega_b)), -0.5 * ca.dot(v, omega_b))


class _Symbols:
    """The named symbolic inputs shared by all factories."""

    def __init__(self, tree: TreeDynamics, attitude: str, fext_input: bool, symbol,
                 position_input: bool = False):
        if attitude not in ("rotation", "quaternion"):
            raise ValueError(f"attitude={attitude!r}: use 'rotation' (R_sb, 3×3) or 'quaternion' "
                             "(quat_sb = (x, y, z, w))")
        n = tree.n
        self.names, self.syms = [], []
        if attitude == "rotation":
            self.R_sb = self._add("R_sb", symbol.sym("R_sb", 3, 3))
        else:
            self.R_sb = quaternion_to_rotation(self._add("quat_sb", symbol.sym("quat_sb", 4)))
        self.V_b = self._add("V_b", symbol.sym("V_b", 6))
        self.theta = self._add("theta", symbol.sym("theta", n))
        self.theta_dot = self._add("theta_dot", symbol.sym("theta_dot", n))
        self.tree = tree
        self._fext_input = fext_input
        self._position_input = position_input
        self._symbol = symbol
        self.p_sb = None

    def _add(self, name, s):
        self.names.append(name)
        self.syms.append(s)
        return s

    def add(self, name, rows, cols=1):
        return self._add(name, self._symbol.sym(name, rows, cols))

    def finish(self):
        """Add ``omega_in``, ``p_sb`` and ``F_ext`` (when needed); return (omega_in, fext mapping)."""
        tree = self.tree
        omega = self.add("omega_in", tree.n_inputs) if tree.n_inputs else None
        if self._position_input:
            self.p_sb = self.add("p_sb", 3)
        fext = None
        if self._fext_input:
            F = self.add("F_ext", 6, tree.n + 1)
            fext = {c + 1: F[:, c] for c in range(tree.n + 1)}
        return omega, fext


def _tree_function(method, inputs, outputs, vehicle, attitude, hooks, fext_input, position_input,
                   symbol, name) -> ca.Function:
    """``casadi.Function`` of ``TreeDynamics.<method>``: the shared inputs of :class:`_Symbols`,
    then ``inputs`` (``(name, rows)``, ``rows=None``: one per joint), ``omega_in``, ``p_sb`` and
    ``F_ext`` as requested; the method's results named ``outputs``."""
    s = _Symbols(tree_of(vehicle), attitude, fext_input, symbol, position_input)
    extra = [s.add(label, s.tree.n if rows is None else rows) for label, rows in inputs]
    omega, fext = s.finish()
    out = getattr(s.tree, method)(s.R_sb, s.V_b, s.theta, s.theta_dot, *extra, omega, hooks, fext, s.p_sb)
    return ca.Function(name, s.syms, list(out), s.names, list(outputs))


def forward_dynamics_function(vehicle, *, attitude="rotation", hooks=None, fext_input=False,
                              position_input=False, symbol=ca.SX, name="forward_dynamics") -> ca.Function:
    """``(R_sb|quat_sb, V_b, theta, theta_dot, tau[, omega_in][, p_sb][, F_ext])``
    ``→ (V_b_dot, theta_ddot)``: the closed-form articulated-body recursion
    (:meth:`TreeDynamics.forward`).
    """
    return _tree_function("forward", [("tau", None)], ["V_b_dot", "theta_ddot"], vehicle, attitude,
                          hooks, fext_input, position_input, symbol, name)


def hybrid_dynamics_function(vehicle, *, attitude="rotation", hooks=None, fext_input=False,
                             position_input=False, symbol=ca.SX, name="hybrid_dynamics") -> ca.Function:
    """``(…, theta_ddot[, omega_in][, p_sb][, F_ext]) → (V_b_dot, tau)`` (thesis eq. 3.1.12,
    generalised to the whole tree: :meth:`TreeDynamics.hybrid`)."""
    return _tree_function("hybrid", [("theta_ddot", None)], ["V_b_dot", "tau"], vehicle, attitude,
                          hooks, fext_input, position_input, symbol, name)


def inverse_dynamics_function(vehicle, *, attitude="rotation", hooks=None, fext_input=False,
                              position_input=False, symbol=ca.SX, name="inverse_dynamics") -> ca.Function:
    """``(…, V_b_dot, theta_ddot[, omega_in][, p_sb][, F_ext]) → (F_b, tau)`` (Algorithm 1,
    :meth:`TreeDynamics.inverse`)."""
    return _tree_function("inverse", [("V_b_dot", 6), ("theta_ddot", None)], ["F_b", "tau"], vehicle,
                          attitude, hooks, fext_input, position_input, symbol, name)


def motor_voltage_function(vehicle, *, symbol=ca.SX, name="motor_voltages") -> tuple[ca.Function, list[str]]:
    """``(theta_dot, tau[, omega_in]) → u`` (thesis eq. 3.1.22) and the names of the entries of ``u``."""
    tree = tree_of(vehicle)
    thd, tau = symbol.sym("theta_dot", tree.n), symbol.sym("tau", tree.n)
    syms, names = [thd, tau], ["theta_dot", "tau"]
    omega = None
    if tree.n_inputs:
        omega = symbol.sym("omega_in", tree.n_inputs)
        syms.append(omega), names.append("omega_in")
    labels, values = tree.motor_voltages(thd, tau, omega)
    u = ca.vertcat(*values) if values else symbol(0, 1)
    return ca.Function(name, syms, [u], names, ["u"]), labels


def state_derivative_function(vehicle, *, control="torque", hooks=None, symbol=ca.SX,
                              name="state_derivative") -> ca.Function:
    """Continuous-time ``ẋ = f(x, u[, omega_in])`` for simulation and optimal control.

    State ``x = (p_sb [3, m, in {s}], quat_sb [4, (x, y, z, w)], V_b [6], θ [n], θ̇ [n])``;
    ``ṗ_sb = R_sb v_b``, ``q̇ = ½ q ⊗ (ω_b, 0)`` (so ``Ṫ_sb = T_sb [V_b]``, thesis f3), and
    ``(V̇_b, θ̈)`` from the closed form. ``control="torque"``: ``u = τ`` (forward dynamics);
    ``control="acceleration"``: ``u = θ̈`` (hybrid dynamics), with the joint torques as a second
    output ``tau``. ``hooks`` receive ``p_s`` (the body positions in ``{s}``), e.g. for wind fields.
    """
    if control not in ("torque", "acceleration"):
        raise ValueError(f"control={control!r}: use 'torque' (u = τ) or 'acceleration' (u = θ̈)")
    tree = tree_of(vehicle)
    n = tree.n
    x = symbol.sym("x", 13 + 2 * n)
    u = symbol.sym("u", n)
    p, quat, V_b, theta, theta_dot = x[0:3], x[3:7], x[7:13], x[13:13 + n], x[13 + n:]
    syms, names = [x, u], ["x", "u"]
    omega = None
    if tree.n_inputs:
        omega = symbol.sym("omega_in", tree.n_inputs)
        syms.append(omega), names.append("omega_in")
    R_sb = quaternion_to_rotation(quat)
    if control == "torque":
        Vd, qdd = tree.forward(R_sb, V_b, theta, theta_dot, u, omega, hooks, p_sb=p)
        outs, out_names = [], []
    else:
        qdd = u
        Vd, tau = tree.hybrid(R_sb, V_b, theta, theta_dot, u, omega, hooks, p_sb=p)
        outs, out_names = [tau], ["tau"]
    x_dot = ca.vertcat(R_sb @ V_b[3:6], quaternion_rate(quat, V_b[0:3]), Vd, theta_dot, qdd)
    return ca.Function(name, syms, [x_dot] + outs, names, ["x_dot"] + out_names)


def rk4_function(f: ca.Function, dt: float, steps: int = 1, name="rk4") -> ca.Function:
    """One explicit RK4 step of ``f`` (a :func:`state_derivative_function`) over ``dt`` [s]:
    ``x_next = F(x, u[, omega_in])`` with ``u`` held constant, in ``steps`` sub-steps.
    The quaternion is renormalised at the end."""
    args = [ca.SX.sym(nm, *f.size_in(i)) for i, nm in enumerate(f.name_in())]
    x, rest = args[0], args[1:]
    h = dt / steps

    def rate(z):
        return f.call([z, *rest])[0]

    for _ in range(steps):
        k1 = rate(x)
        k2 = rate(x + h / 2 * k1)
        k3 = rate(x + h / 2 * k2)
        k4 = rate(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    x = ca.vertcat(x[0:3], x[3:7] / ca.norm_2(x[3:7]), x[7:])
    return ca.Function(name, args, [x], f.name_in(), ["x_next"])


__all__ = ["tree_of", "quaternion_to_rotation", "quaternion_rate", "forward_dynamics_function",
           "hybrid_dynamics_function", "inverse_dynamics_function", "motor_voltage_function",
           "state_derivative_function", "rk4_function"]
