"""Rotor wrenches, the allocation matrix and the hover solution.

Each rotor ``i`` produces, in its frame ``{ri}`` and in thesis order ``(τ, f)``, the wrench
``T_i = C_i θ̇_i²`` with ``C_i = (−K_d r_i, ε_i K_l r_i)`` (thesis eq. 3.1.5). On the Pinocchio
path the wrench is applied as an external force of the joint whose LOCAL frame carries
``{ri}`` (``Rotor.parent_joint_id``), so rotors on the body, on tilt mechanisms, on wings and
on arm links are all handled by the same two lines.

Rotor speeds: a rotor that is a joint of the model ("bodies" mode) has its speed in the
velocity vector ``v``; every other rotor (massless, locked or ignored) takes its speed from
``omega_inputs``, ordered as :attr:`Vehicle.input_rotors`. See ``docs/conventions.md``.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from .description.vehicle import Vehicle
from .dynamics.closed_form import gravity_wrench
from .spatial import force_from_pin, force_to_pin, inertia_from_pin


def rotor_speeds(vehicle: Vehicle, v: np.ndarray, omega_inputs=None) -> np.ndarray:
    """Speeds ``θ̇_i`` [rad/s] of all rotors, ordered as ``vehicle.rotors``.

    Rotor bodies read ``direction · v[idx_v]``; the others take ``omega_inputs`` (ordered as
    ``vehicle.input_rotors``; required when the vehicle has such rotors).
    """
    inputs = vehicle.input_rotors
    if inputs:
        if omega_inputs is None:
            raise ValueError(
                f"vehicle {vehicle.name!r} has {len(inputs)} rotor(s) whose speed is an input "
                f"({', '.join(r.name for r in inputs)}): pass omega_inputs (rad/s), one per rotor")
        omega_inputs = np.asarray(omega_inputs, dtype=float).ravel()
        if omega_inputs.shape != (len(inputs),):
            raise ValueError(f"omega_inputs has shape {omega_inputs.shape}; vehicle {vehicle.name!r} "
                             f"needs ({len(inputs)},) for rotors {[r.name for r in inputs]}")
        if not np.all(np.isfinite(omega_inputs)):
            raise ValueError(f"omega_inputs holds non-finite values {omega_inputs.tolist()} (rad/s, "
                             f"rotors {[r.name for r in inputs]}); every speed must be a finite number")
    speeds = np.empty(vehicle.n_rotors)
    k = 0
    for i, r in enumerate(vehicle.rotors):
        if r.joint_id is not None:
            speeds[i] = r.direction * v[vehicle.model.joints[r.joint_id].idx_v]
        else:
            speeds[i] = omega_inputs[k]
            k += 1
    return speeds


def rotor_external_forces(vehicle: Vehicle, speeds: np.ndarray) -> pin.StdVec_Force:
    """Rotor thrust and drag torque as Pinocchio external forces (thesis eq. 3.1.5).

    ``speeds`` are the speeds of all rotors (:func:`rotor_speeds`). Returns one ``pin.Force``
    per joint of ``vehicle.model``, in that joint's LOCAL frame, Pinocchio order (f, τ).
    """
    fext = pin.StdVec_Force()
    for _ in range(vehicle.model.njoints):
        fext.append(pin.Force.Zero())
    for r, w in zip(vehicle.rotors, np.asarray(speeds, dtype=float)):
        F_ri = pin.Force(force_to_pin(r.thrust_wrench_coefficient() * w * w))
        fext[r.parent_joint_id] += pin.SE3(r.placement).act(F_ri)
    return fext


def add_forces(a: pin.StdVec_Force, b: pin.StdVec_Force | None) -> pin.StdVec_Force:
    """Joint-wise sum of two external-force vectors (``b`` may be ``None``)."""
    if b is None:
        return a
    if len(b) != len(a):
        raise ValueError(f"external forces have {len(b)} entries, the model has {len(a)} joints")
    out = pin.StdVec_Force()
    for fa, fb in zip(a, b):
        out.append(fa + fb)
    return out


def rotor_poses_in_body(vehicle: Vehicle, q: np.ndarray | None = None) -> list[pin.SE3]:
    """``T_b,ri`` of every rotor at configuration ``q`` (default: neutral)."""
    model = vehicle.model
    data = model.createData()
    q = vehicle.neutral() if q is None else np.asarray(q, dtype=float)
    pin.forwardKinematics(model, data, q)
    bMs = data.oMi[1].inverse()
    return [bMs * data.oMi[r.parent_joint_id] * pin.SE3(r.placement) for r in vehicle.rotors]


def allocation_matrix(vehicle: Vehicle, q: np.ndarray | None = None) -> np.ndarray:
    """Body wrench per squared rotor speed, ``(6, n_rotors)``, in ``{b}``, thesis order (τ, f).

    Column ``i`` is ``C_i^b = [Ad_{T_{ri,b}}]ᵀ C_i`` (thesis eq. 3.1.18) at configuration ``q``
    (default: neutral, i.e. tilt and arm angles zero). For the standard quadrotor this is the
    matrix ``K`` of eq. 3.3.29 / 4.1.5.
    """
    cols = []
    for r, bMri in zip(vehicle.rotors, rotor_poses_in_body(vehicle, q)):
        F_ri = pin.Force(force_to_pin(r.thrust_wrench_coefficient()))
        cols.append(force_from_pin(bMri.act(F_ri)))
    return np.column_stack(cols) if cols else np.zeros((6, 0))


def composite_inertia(vehicle: Vehicle, q: np.ndarray | None = None) -> np.ndarray:
    """Spatial inertia (6×6, thesis order) of the whole vehicle about the origin of ``{b}``, in
    ``{b}``, at configuration ``q`` (default: neutral): every body's inertia moved to ``{b}``
    (thesis eq. 2.2.12) and summed (``G_T`` of eq. 3.1.16 for any tree)."""
    return _composite_and_attitude(vehicle, q)[0]


def gravity_wrench_body(vehicle: Vehicle, q: np.ndarray | None = None) -> np.ndarray:
    """Gravity wrench of the whole vehicle about the body-frame origin, in ``{b}``, thesis order.

    ``G_T (0, R_sbᵀ g_s)`` (:func:`mavpin.dynamics.closed_form.gravity_wrench`) with the
    :func:`composite_inertia` ``G_T`` and the body attitude ``R_sb`` of ``q`` (default: level,
    neutral joints).
    """
    G_T, R_sb = _composite_and_attitude(vehicle, q)
    return gravity_wrench(G_T, R_sb, vehicle.gravity_world)


def _composite_and_attitude(vehicle: Vehicle, q):
    """``(G_T, R_sb)``: :func:`composite_inertia` and the attitude of ``{b}`` at ``q``."""
    model = vehicle.model
    data = model.createData()
    q = vehicle.neutral() if q is None else np.asarray(q, dtype=float)
    pin.forwardKinematics(model, data, q)
    bMs = data.oMi[1].inverse()
    Y = pin.Inertia.Zero()
    for j in range(1, model.njoints):
        Y += (bMs * data.oMi[j]).act(model.inertias[j])
    return inertia_from_pin(Y), np.array(data.oMi[1].rotation)


def rotor_speed_bounds(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest allowed speed [rad/s] of every rotor (``vehicle.rotors`` order).

    The rotor's ``speed_min``/``speed_max``, and for a rotor on a joint of the model also its
    joint's URDF ``<limit velocity>``: ``hi = min(speed_max, velocity)``, ``lo = min(speed_min, hi)``
    (a velocity limit below ``speed_min`` leaves the single speed ``hi``, which breaks ``speed_min``).
    """
    velocity = {j.joint_id: j.velocity for j in vehicle.joints}
    hi = np.array([min(r.speed_max, velocity.get(r.joint_id, np.inf)) for r in vehicle.rotors])
    lo = np.minimum(np.array([r.speed_min for r in vehicle.rotors]), hi)
    return lo, hi


def _speed_limit_text(vehicle: Vehicle, i: int, lo: float, hi: float) -> str:
    """``"limits 0..1000 rad/s"``, naming the joint velocity limit when it is the tighter one."""
    r = vehicle.rotors[i]
    text = f"limits {lo:.1f}..{hi:.1f} rad/s"
    if hi < r.speed_max:
        text += f": speed_max {r.speed_max:g}, but its joint {r.joint_name!r} has <limit velocity=\"{hi:g}\">"
    return text


@dataclass(frozen=True, slots=True)
class HoverSolution:
    """Rotor speeds that hold the vehicle at rest, level, neutral joints.

    speeds [rad/s] ordered as ``vehicle.rotors``; ``feasible`` is True only when the speeds
    are within every rotor's limits (:func:`rotor_speed_bounds`: speed limits and the velocity
    limit of a rotor's joint) and the body-wrench residual is below ``1e-9`` of the
    weight; ``residual`` [N and N·m] is ``‖A θ̇² + G_grav‖``; ``message`` says why not.
    """

    speeds: np.ndarray
    feasible: bool
    residual: float
    message: str
    rank: int
    condition_number: float


def hover(vehicle: Vehicle, q: np.ndarray | None = None) -> HoverSolution:
    """Hover solution: ``A u = −G_grav`` with ``u = θ̇²`` within ``[speed_min², speed_max²]``.

    Among all solutions the one of minimum ``Σ u_i²`` (least total squared thrust) is chosen: the
    minimum-norm solution if it is within bounds, else a bounded least-squares QP (CasADi
    ``qrqp``) followed by an exact polish on the free rotors.
    """
    A = allocation_matrix(vehicle, q)
    w = -gravity_wrench_body(vehicle, q)
    n = A.shape[1]
    weight = max(float(np.linalg.norm(w)), 1e-12)
    rank, cond = allocation_rank(A)
    if n == 0:
        return HoverSolution(np.zeros(0), False, weight, "vehicle has no rotors", 0, cond)
    w_lo, w_hi = rotor_speed_bounds(vehicle)
    lo, hi = w_lo ** 2, w_hi ** 2
    u_free = np.linalg.lstsq(A, w, rcond=None)[0]
    balances = float(np.linalg.norm(A @ u_free - w)) <= 1e-9 * weight
    u = hover_squared_speeds(A, w, lo, hi, u_free)
    residual = float(np.linalg.norm(A @ u - w))
    feasible = residual <= 1e-9 * weight
    if feasible:
        msg = "hover feasible"
    elif balances:
        msg = (f"hover needs rotor speeds outside their limits: {_rotors_outside(vehicle, u_free, w_lo, w_hi)}, "
               "and no other combination within the limits balances gravity")
    else:
        msg = (f"the rotors cannot balance gravity at this configuration (wrench residual "
               f"{residual:.3g} N of weight {weight:.3g} N; allocation rank {rank})")
    return HoverSolution(np.sqrt(np.maximum(u, 0.0)), feasible, residual, msg, rank, cond)


def _rotors_outside(vehicle: Vehicle, u, w_lo, w_hi) -> str:
    """What each rotor outside its limits would need in the minimum-norm hover ``u = θ̇²``.

    A negative ``u`` is a thrust against the rotor's thrust direction, which no speed gives (a
    rotor's thrust is ``k θ̇²``, one sign only): it is called a reversed thrust, not a speed.
    """
    lo, hi = w_lo ** 2, w_hi ** 2
    out = []
    for i in np.flatnonzero((u < lo - 1e-9 * hi) | (u > hi * (1 + 1e-12))):
        name, limits = vehicle.rotors[i].name, _speed_limit_text(vehicle, i, w_lo[i], w_hi[i])
        if u[i] < 0:
            out.append(f"rotor {name!r} would need a reversed thrust ({u[i]:.4g} rad^2/s^2 in place "
                       f"of its squared speed: it would have to pull the other way; {limits})")
        else:
            out.append(f"rotor {name!r} would need {np.sqrt(u[i]):.1f} rad/s ({limits})")
    return "; ".join(out)


def allocation_rank(A) -> tuple[int, float]:
    """``(rank, condition number)`` of an allocation matrix (6×n): singular values above
    ``1e-12`` of the largest count; the condition number is over those (``inf`` for rank 0)."""
    A = np.asarray(A, dtype=float)
    if A.size == 0:
        return 0, float("inf")
    sv = np.linalg.svd(A, compute_uv=False)
    rank = int(np.sum(sv > 1e-12 * sv[0]))
    return rank, (float(sv[0] / sv[rank - 1]) if rank else float("inf"))


def hover_squared_speeds(A, w, lo, hi, u_free=None) -> np.ndarray:
    """Squared rotor speeds ``u = θ̇²`` of least ``Σ u_i²`` with ``A u = w`` within ``[lo, hi]``:
    the minimum-norm solution (``u_free`` if given) when it lies within the bounds, else the
    bounded least-squares QP; clipped to the bounds. ``A u − w`` tells whether it balances."""
    u = np.linalg.lstsq(A, w, rcond=None)[0] if u_free is None else u_free
    if np.any(u < lo - 1e-9 * hi) or np.any(u > hi * (1 + 1e-12)):
        u = _bounded_least_squares(A, w, lo, hi)
    return np.clip(u, lo, hi)


def _bounded_least_squares(A, w, lo, hi) -> np.ndarray:
    """min ‖A u − w‖² + 1e-12 ‖u‖² s.t. lo ≤ u ≤ hi (CasADi qrqp), then polish the free set."""
    n = A.shape[1]
    scale = np.maximum(hi, 1.0)
    As = A * scale  # u = scale * x
    H = ca.DM(As.T @ As + 1e-12 * np.eye(n))
    g = ca.DM(-As.T @ w)
    qp = {"h": H.sparsity(), "a": ca.Sparsity(0, n)}
    solver = ca.conic("hover_qp", "qrqp", qp, {"print_iter": False, "print_header": False,
                                                "print_info": False, "error_on_fail": False})
    sol = solver(h=H, g=g, lbx=lo / scale, ubx=hi / scale)
    u = np.asarray(sol["x"]).ravel() * scale
    free = (u > lo + 1e-9 * scale) & (u < hi - 1e-9 * scale)
    if np.any(free):
        fixed = ~free
        rhs = w - A[:, fixed] @ u[fixed]
        u_free = np.linalg.lstsq(A[:, free], rhs, rcond=None)[0]
        cand = u.copy()
        cand[free] = u_free
        if np.all(cand >= lo - 1e-12 * scale) and np.all(cand <= hi + 1e-12 * scale):
            u = cand
    return u
