"""Parameters of the closed-form dynamics, extracted from a loaded vehicle's Pinocchio model.

The closed-form modules (:mod:`mavpin.dynamics.recursive`, ``closed_form``, ``thesis_forms``,
``casadi_functions``) are the independent oracle checked against Pinocchio, so they import no
Pinocchio: everything they need of a model — joint placements ``M_k``, screws ``S_k``, spatial
inertias ``G_k`` (thesis order, :func:`mavpin.spatial.inertia_from_pin`), rotor columns — is
read here, once, into their plain numpy parameter objects. The Pinocchio ``(q, v)`` of a state
is translated by the state seam :class:`mavpin.state.VehicleState`; the ``state_from_pin``
methods of the parameter objects call the adapters at the end of this module.

The ``from_vehicle`` / ``from_model`` classmethods of those objects delegate to the functions
below (with a function-local import, so that the closed form loads without Pinocchio).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .. import lie
from ..dynamics.closed_form import RotorParams, WinglessParams
from ..dynamics.recursive import RotorLoad, TreeBody, TreeDynamics
from ..dynamics.thesis_forms import TiltAssembly, TiltRotorParams
from ..spatial import inertia_from_pin, motion_from_pin, se3_to_matrix
from ..state import VehicleState

__all__ = ["screw_of_joint", "tree_from_model", "tree_from_vehicle", "wingless_from_vehicle",
           "tiltrotor_from_vehicle", "tree_state_from_pin", "tree_state_to_pin",
           "wingless_state_from_pin", "tiltrotor_state_from_pin"]


# -- the recursive tree (mavpin.dynamics.recursive) -------------------------------------------
def screw_of_joint(model: pin.Model, j: int) -> tuple[np.ndarray, str]:
    """``(S, kind)``: the screw (6,) of joint ``j`` in its own frame, thesis order ``(ω, v)``
    (Pinocchio's motion subspace at the neutral configuration), and ``"revolute"`` or
    ``"prismatic"``. Raises ``ValueError`` for a joint with more than one degree of freedom."""
    joint = model.joints[j]
    if joint.nv != 1:
        raise ValueError(f"joint {model.names[j]!r} ({joint.shortname()}) has {joint.nv} degrees of "
                         "freedom; the recursive closed form handles revolute, continuous and "
                         "prismatic joints (one degree of freedom each)")
    data = joint.createData()
    joint.calc(data, pin.neutral(model)[joint.idx_q:joint.idx_q + joint.nq])
    S = motion_from_pin(np.array(data.S).ravel())
    return S, "revolute" if np.linalg.norm(S[0:3]) > 0.5 else "prismatic"


def tree_from_model(model: pin.Model, gravity_world=(0.0, 0.0, -9.81), rotors=(),
                    name: str = "tree") -> TreeDynamics:
    """The :class:`TreeDynamics` of a Pinocchio model whose joint 1 is a free flyer (``{b}``):
    body ``k ≥ 1`` is the child link of joint ``k + 1`` (placement, screw, inertia ``G_k``)."""
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError(f"model {model.name!r}: joint 1 must be a JointModelFreeFlyer (the body "
                         "{b}); build it with pin.JointModelFreeFlyer() as root joint")
    bodies = []
    for j in range(2, model.njoints):
        S, kind = screw_of_joint(model, j)
        if model.parents[j] < 1:
            raise ValueError(f"joint {model.names[j]!r} is not below the free flyer")
        I = model.inertias[j]
        G = lie.spatial_inertia(I.mass, I.lever, I.inertia)
        bodies.append(TreeBody(model.names[j], j, model.parents[j] - 1,
                               model.jointPlacements[j].homogeneous.copy(), S, kind, G,
                               model.joints[j].nq))
    I = model.inertias[1]
    return TreeDynamics(bodies, lie.spatial_inertia(I.mass, I.lever, I.inertia), rotors,
                        gravity_world, name=name)


def tree_from_vehicle(vehicle, rotor_spin_inertias=None) -> TreeDynamics:
    """The tree of ``vehicle.model`` with the vehicle's rotors (columns ``[Ad_{T_ri,c}]ᵀ C_i``,
    thesis eq. 3.1.5, in the carrier's frame) and its tilt/arm motors.

    ``rotor_spin_inertias``: ``{rotor name: J_i}`` [kg·m²], the moments of lumped rotors about
    their axes (:func:`rotor_spin_inertias`): those rotors keep their spin (the gyroscopic and
    spin-up torques on the carrier, :class:`~mavpin.dynamics.recursive.RotorLoad`)."""
    tree = tree_from_model(vehicle.model, vehicle.gravity_world, name=vehicle.name)
    spin_of = dict(rotor_spin_inertias or {})
    unknown = sorted(set(spin_of) - {r.name for r in vehicle.rotors if r.joint_id is None})
    if unknown:
        raise ValueError(f"vehicle {vehicle.name!r}: rotor_spin_inertias names {unknown}, which are not "
                         f"massless (input) rotors of it; those are {[r.name for r in vehicle.input_rotors]}")
    rotors, k_in = [], 0
    for r in vehicle.rotors:
        C_c = lie.adjoint(lie.inverse(r.placement)).T @ r.thrust_wrench_coefficient()
        spin = None
        if r.joint_id is not None:
            speed = ("joint", r.joint_id - 2, int(r.direction))
        else:
            speed, k_in = ("input", k_in), k_in + 1
            if r.name in spin_of:  # r.axis is the spin direction (direction already applied) in {ri}
                spin = float(spin_of[r.name]) * (r.placement[0:3, 0:3] @ r.axis)
        drag = float(r.axis @ (r.k_drag * r.axis))
        rotors.append(RotorLoad(r.name, r.parent_joint_id - 1, C_c, speed, drag, r.motor, spin))
    motors = [(j.name, j.joint_id - 2, j.motor) for j in vehicle.joints
              if j.motor is not None and j.role != "rotor"]
    return TreeDynamics(tree.bodies, tree.G_b, rotors, vehicle.gravity_world, motors, vehicle.name)


def rotor_spin_inertias(vehicle, strict: bool = True) -> dict[str, float]:
    """``{rotor name: J_i}`` [kg·m²] of a vehicle loaded with ``rotors="bodies"``: each rotor body's
    moment of inertia about its spin axis, for a lumped model that keeps the rotors' spin
    (:func:`tree_from_vehicle`). With ``strict``, raises ``ValueError`` for a rotor that is not
    symmetric about its axis or whose centre of mass is off it: its angle would enter the
    dynamics, and the lumped model (the rotor frozen at angle zero) with its spin would not equal
    the multibody one. ``strict=False`` returns the axial moments anyway (e.g. a two-blade
    propeller: the spin momentum ``J_i θ̇_i`` is still exact; the angle-dependent transverse
    inertia is what the lumped model approximates)."""
    if not vehicle.body_rotors:
        raise ValueError(f"vehicle {vehicle.name!r} has no rotor bodies: load it with rotors='bodies'")
    out = {}
    for r in vehicle.body_rotors:
        I = vehicle.model.inertias[r.joint_id]
        a, _ = screw_of_joint(vehicle.model, r.joint_id)
        a = a[0:3] / np.linalg.norm(a[0:3])
        P = np.eye(3) - np.outer(a, a)
        It = P @ I.inertia @ P
        ev = np.linalg.eigvalsh(It)[1:]  # the two transverse moments
        scale = max(float(np.abs(I.inertia).max()), 1e-300)
        if strict and (abs(ev[0] - ev[1]) > 1e-9 * scale or np.linalg.norm(P @ I.inertia @ a) > 1e-9 * scale
                or np.linalg.norm(P @ np.asarray(I.lever)) > 1e-9 * max(1.0, float(np.linalg.norm(I.lever)))):
            raise ValueError(f"vehicle {vehicle.name!r}: rotor {r.name!r} is not symmetric about its axis "
                             f"(or its centre of mass is off it): its spin cannot be kept in a lumped model")
        out[r.name] = float(a @ I.inertia @ a)
    return out


# -- the wingless MAV (mavpin.dynamics.closed_form) -------------------------------------------
def _refuse_airflow_rotors(vehicle, form: str) -> None:
    """The printed thesis forms have the static rotor of eq. 3.1.5: refuse a vehicle whose rotors
    depend on the airflow instead of dropping that dependence."""
    flow = getattr(vehicle, "flow_rotors", ())
    if flow:
        raise ValueError(
            f"vehicle {vehicle.name!r}: rotors {[r.name for r in flow]} use the airflow model "
            f"{sorted({r.flow.model for r in flow})} (docs/aerodynamics.md); the {form} has the thesis's "
            "static rotor (eq. 3.1.5). Load the vehicle with drag=False for the printed form, or use "
            "the recursive closed form mavpin.dynamics.recursive.TreeDynamics.from_vehicle(vehicle)")


def wingless_from_vehicle(vehicle) -> WinglessParams:
    """:meth:`WinglessParams.from_vehicle` (see there)."""
    _refuse_airflow_rotors(vehicle, "wingless closed form (thesis §3.1)")
    model = vehicle.model
    G_b = inertia_from_pin(model.inertias[1])
    rotors = []
    for rot in vehicle.rotors:
        P = np.asarray(rot.placement, float)  # T_{parent joint, ri}
        if rot.joint_id is not None:
            jid = rot.joint_id
            if model.parents[jid] != 1:
                raise ValueError(f"vehicle {vehicle.name!r}: rotor {rot.name!r} (joint {rot.joint_name!r}) is "
                                 "not directly on the body; the wingless closed form (thesis §3.1) needs rotors "
                                 "on the root body")
            T_bJ = se3_to_matrix(model.jointPlacements[jid])
            if rot.parent_joint_id == jid:
                M = T_bJ @ P
            else:
                raise ValueError(f"rotor {rot.name!r}: frame not carried by its own joint")
            G = lie.transform_inertia(inertia_from_pin(model.inertias[jid]), P)
            jinfo = next(j for j in vehicle.joints if j.joint_id == jid)
            idx = (jinfo.idx_q, jinfo.nq, jinfo.idx_v)
        else:
            if rot.parent_joint_id != 1:
                raise ValueError(f"vehicle {vehicle.name!r}: massless rotor {rot.name!r} is not on the body")
            M, G, idx = P, np.zeros((6, 6)), (None, None, None)
        S = np.concatenate([rot.axis, np.zeros(3)])
        mot = rot.motor
        rotors.append(RotorParams(rot.name, M, S, G, rot.thrust_wrench_coefficient(),
                                  None if mot is None else mot.resistance,
                                  None if mot is None else mot.torque_constant,
                                  *idx, rot.direction))
    # rotors are checked first (their message says more); then joints that carry none
    rotor_joints = {r.joint_id for r in vehicle.rotors if r.joint_id is not None}
    extra = [j for j in vehicle.joints if j.joint_id not in rotor_joints]
    if extra:
        j = extra[0]
        moved = model.inertias[j.joint_id].mass
        raise ValueError(
            f"vehicle {vehicle.name!r}: joint {j.name!r} ({j.role} joint; its link has {moved:.6g} kg) "
            f"carries no rotor; the wingless closed form (thesis §3.1) has only the body "
            f"and its rotors and would drop that joint and its mass"
            + (f" (other such joints: {', '.join(x.name for x in extra[1:])})" if extra[1:] else "")
            + ". Use the recursive closed form mavpin.dynamics.recursive.TreeDynamics"
            ".from_vehicle(vehicle), which handles any tree of joints")
    return WinglessParams.make(G_b, rotors, vehicle.gravity_world,
                               joint_nq=tuple(j.nq for j in vehicle.joints))


# -- the printed tilt-rotor forms (mavpin.dynamics.thesis_forms) ------------------------------
def tiltrotor_from_vehicle(vehicle) -> TiltRotorParams:
    """:meth:`TiltRotorParams.from_vehicle` (see there)."""
    _refuse_airflow_rotors(vehicle, "tilt-rotor form (thesis §3.3.2)")
    model = vehicle.model
    asm = []
    for rot in vehicle.rotors:
        jid = rot.joint_id
        tj = None if jid is None else model.parents[jid]
        if jid is None or tj == 1 or model.parents[tj] != 1 or model.joints[tj].nv != 1:
            raise ValueError(f"vehicle {vehicle.name!r}: rotor {rot.name!r} is not a rotor body on a 1-dof "
                             "tilt joint of the body; the tilt-rotor form (thesis §3.3.2) needs exactly that")
        S_a, _ = screw_of_joint(model, tj)
        P = np.asarray(rot.placement, float)
        rj = model.joints[jid]
        mot = rot.motor
        rp = RotorParams(rot.name, se3_to_matrix(model.jointPlacements[jid]) @ P,
                         np.concatenate([rot.axis, np.zeros(3)]),
                         lie.transform_inertia(inertia_from_pin(model.inertias[jid]), P),
                         rot.thrust_wrench_coefficient(), None if mot is None else mot.resistance,
                         None if mot is None else mot.torque_constant, rj.idx_q, rj.nq, rj.idx_v,
                         rot.direction)
        jm = model.joints[tj]
        asm.append(TiltAssembly(se3_to_matrix(model.jointPlacements[tj]), S_a,
                                inertia_from_pin(model.inertias[tj]), rp, jm.idx_q, jm.idx_v))
    return TiltRotorParams.make(inertia_from_pin(model.inertias[1]), asm, vehicle.gravity_world,
                                joint_nq=tuple(j.nq for j in vehicle.joints))


# -- Pinocchio (q, v) → the states of the closed-form objects (through the seam) --------------
def tree_state_from_pin(tree: TreeDynamics, q, v) -> dict[str, np.ndarray]:
    """:meth:`TreeDynamics.state_from_pin`: ``{"p_sb", "R_sb", "V_b", "theta", "theta_dot"}``."""
    return VehicleState.from_pin([b.nq for b in tree.bodies], q, v).as_dict()


def tree_state_to_pin(tree: TreeDynamics, p_sb, R_sb, V_b, theta, theta_dot):
    """:meth:`TreeDynamics.state_to_pin`: Pinocchio's ``(q, v)`` of a thesis state."""
    return VehicleState(p_sb, R_sb, V_b, theta, theta_dot, tuple(b.nq for b in tree.bodies)).as_pin()


def _joint_index(joint_nq, what: str) -> dict[int, int]:
    """``{idx_q: joint number}`` of a layout (joints follow the free flyer's 7 entries of ``q``)."""
    if joint_nq is None:
        raise ValueError(f"{what}: these parameters were not built by from_vehicle, so they do not "
                         "know the Pinocchio joint layout of q; build them with from_vehicle(vehicle)")
    out, i = {}, 7
    for k, n in enumerate(joint_nq):
        out[i], i = k, i + n
    return out


def wingless_state_from_pin(params: WinglessParams, q, v, omega_inputs=None):
    """:meth:`WinglessParams.state_from_pin`: ``(R_sb, V_b, θ, θ̇)`` of the rotors."""
    w = np.asarray([] if omega_inputs is None else omega_inputs, float).ravel()
    n_in = sum(r.idx_q is None for r in params.rotors)
    if w.shape != (n_in,):
        raise ValueError(f"omega_inputs has {w.size} entries; {n_in} rotors take their speed as an input "
                         f"({[r.name for r in params.rotors if r.idx_q is None]}) [rad/s]")
    s = VehicleState.from_pin(params.joint_nq, q, v)
    k_of = _joint_index(params.joint_nq, "WinglessParams.state_from_pin")
    inputs = iter(w)
    th, thd = [], []
    for r in params.rotors:
        if r.idx_q is None:
            th.append(0.0)
            thd.append(float(next(inputs)))
        else:
            k = k_of[r.idx_q]
            th.append(r.direction * s.theta[k])
            thd.append(r.direction * s.theta_dot[k])
    return np.array(s.R_sb), np.array(s.V_b), np.array(th), np.array(thd)


def tiltrotor_state_from_pin(params: TiltRotorParams, q, v):
    """:meth:`TiltRotorParams.state_from_pin`: ``(R_sb, V_b, φ, φ̇, θ, θ̇)``."""
    s = VehicleState.from_pin(params.joint_nq, q, v)
    k_of = _joint_index(params.joint_nq, "TiltRotorParams.state_from_pin")
    tilt = [k_of[a.tilt_idx_q] for a in params.assemblies]
    rot = [k_of[a.rotor.idx_q] for a in params.assemblies]
    d = np.array([a.rotor.direction for a in params.assemblies], dtype=float)
    return (np.array(s.R_sb), np.array(s.V_b), s.theta[tilt].copy(), s.theta_dot[tilt].copy(),
            d * s.theta[rot], d * s.theta_dot[rot])
