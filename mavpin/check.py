"""The recursive closed form against Pinocchio on random states of a vehicle (``mavpin check``).

For ``samples`` seeded random states (attitude, body twist, joint angles and velocities, rotor
speeds, torques, accelerations) every equation family is evaluated three ways — Pinocchio
(:mod:`mavpin.dynamics.pinocchio_dynamics`: ABA, RNEA, the hybrid form, eq. 3.1.22), the numpy
closed form and the CasADi closed form (one ``casadi.Function`` per family, ``map``-ped over the
samples) — and the worst absolute and relative errors are reported:

* forward: ``V̇_b`` and ``θ̈`` from the joint torques;
* hybrid (eq. 3.1.12): ``V̇_b`` and the joint torques from ``θ̈``;
* inverse (Algorithm 1): the body-wrench residual ``F_b`` and the joint torques from ``V̇_b, θ̈``;
* voltages (eq. 3.1.22) of every motor, from the inverse-dynamics torques.

Joint torques are split by role (rotor motor torques, tilt, arm). A sample passes when its error
vector ``e`` meets ``‖e‖∞ ≤ atol`` or ``‖e‖∞ ≤ rtol ‖ref‖∞`` (defaults ``1e-9`` and ``1e-10``).
Orderings in the report are irrelevant (norms); the comparison converts Pinocchio's
linear-first vectors to the thesis order. The command line is :mod:`mavpin.cli.check`.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

RTOL, ATOL = 1e-10, 1e-9


@dataclass(frozen=True, slots=True)
class FamilyResult:
    """Worst errors of one equation family on one backend (``numpy`` or ``casadi``)."""

    family: str
    backend: str
    max_abs: float
    max_rel: float
    samples: int
    passed: bool


@dataclass(frozen=True, slots=True)
class CheckReport:
    """Result of :func:`check_vehicle`: one row per family and backend, plus notes."""

    vehicle: str
    samples: int
    seed: int
    rtol: float
    atol: float
    rows: tuple[FamilyResult, ...]
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.rows)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["passed"] = self.passed
        return d

    def table(self) -> str:
        head = f"{'family':<34}{'backend':<9}{'max abs':>11}{'max rel':>11}{'samples':>9}  result"
        lines = [f"mavpin check {self.vehicle}: {self.samples} random states, seed {self.seed}, "
                 f"pass if error <= {self.atol:g} or <= {self.rtol:g} relative", head, "-" * len(head)]
        for r in self.rows:
            lines.append(f"{r.family:<34}{r.backend:<9}{r.max_abs:>11.2e}{r.max_rel:>11.2e}"
                         f"{r.samples:>9}  {'ok' if r.passed else 'FAIL'}")
        lines += [f"note: {n}" for n in self.notes]
        lines.append("PASSED" if self.passed else "FAILED")
        return "\n".join(lines)


def random_states(vehicle, tree, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` random states and inputs, thesis order, plus Pinocchio's ``q``, ``v``.

    Attitudes uniform on SO(3); ``V_b`` ~ N(0, 1); ``θ`` uniform within the joint limits (at
    most ±π); rotor speeds uniform in ``[0.3, 1] · speed_max`` (times ``direction``); other joint
    velocities ~ N(0, 1); torques, accelerations ~ N(0, σ) with rotor-sized σ for rotor joints.
    """
    from .state import quaternion_to_rotation

    m, nj = vehicle.model, tree.n
    lo = np.array([max(j.lower, -np.pi) for j in vehicle.joints]) if nj else np.zeros(0)
    hi = np.array([min(j.upper, np.pi) for j in vehicle.joints]) if nj else np.zeros(0)
    is_rotor = np.array([j.role == "rotor" for j in vehicle.joints], dtype=bool)
    s = {"R_sb": np.array([quaternion_to_rotation(rng.normal(size=4), scalar_first=True)
                           for _ in range(n)]),
         "p_sb": rng.normal(size=(n, 3)), "V_b": rng.normal(size=(n, 6)),
         "theta": rng.uniform(lo, hi, size=(n, nj)), "theta_dot": rng.normal(size=(n, nj)),
         "tau": rng.normal(size=(n, nj)) * np.where(is_rotor, 0.02, 0.5),
         "theta_ddot": rng.normal(size=(n, nj)) * np.where(is_rotor, 100.0, 3.0),
         "V_b_dot": rng.normal(size=(n, 6)) * 3.0,
         "omega_in": np.array([[rng.uniform(0.3, 1.0) * r.speed_max for r in vehicle.input_rotors]
                               for _ in range(n)]).reshape(n, -1)}
    for r in vehicle.body_rotors:
        k = r.joint_id - 2
        s["theta_dot"][:, k] = r.direction * rng.uniform(0.3, 1.0, size=n) * r.speed_max
    qv = [tree.state_to_pin(*(s[k][i] for k in ("p_sb", "R_sb", "V_b", "theta", "theta_dot")))
          for i in range(n)]
    s["q"] = np.array([x[0] for x in qv]).reshape(n, m.nq)
    s["v"] = np.array([x[1] for x in qv]).reshape(n, m.nv)
    return s


def _pinocchio(vehicle, s, n):
    from .dynamics import pinocchio_dynamics as pd
    from .spatial import force_from_pin, motion_from_pin, motion_to_pin

    ref = {k: [] for k in ("fwd_V", "fwd_q", "hyb_V", "hyb_t", "inv_F", "inv_t", "volt")}
    for i in range(n):
        q, v, om = s["q"][i], s["v"][i], s["omega_in"][i]
        a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), s["tau"][i]]), om)
        ref["fwd_V"].append(motion_from_pin(a[0:6])), ref["fwd_q"].append(a[6:])
        a_b, t = pd.hybrid_dynamics(vehicle, q, v, s["theta_ddot"][i], om)
        ref["hyb_V"].append(motion_from_pin(a_b)), ref["hyb_t"].append(t)
        acc = np.concatenate([motion_to_pin(s["V_b_dot"][i]), s["theta_ddot"][i]])
        tau = pd.inverse_dynamics(vehicle, q, v, acc, om)
        ref["inv_F"].append(force_from_pin(tau[0:6])), ref["inv_t"].append(tau[6:])
        u = pd.motor_voltages(vehicle, q, v, tau, om)
        ref["volt"].append(np.array(list(u.values()))), ref.setdefault("volt_names", list(u))
    return {k: (np.array(x) if k != "volt_names" else x) for k, x in ref.items()}


def _numpy(tree, s, n, hooks):
    out = {k: [] for k in ("fwd_V", "fwd_q", "hyb_V", "hyb_t", "inv_F", "inv_t", "volt")}
    for i in range(n):
        st = (s["R_sb"][i], s["V_b"][i], s["theta"][i], s["theta_dot"][i])
        om = s["omega_in"][i]
        Vd, qdd = tree.forward(*st, s["tau"][i], om, hooks)
        out["fwd_V"].append(Vd), out["fwd_q"].append(qdd)
        Vd, t = tree.hybrid(*st, s["theta_ddot"][i], om, hooks)
        out["hyb_V"].append(Vd), out["hyb_t"].append(t)
        F, t = tree.inverse(*st, s["V_b_dot"][i], s["theta_ddot"][i], om, hooks)
        out["inv_F"].append(F), out["inv_t"].append(t)
        names, u = tree.motor_voltages(s["theta_dot"][i], t, om)
        out["volt"].append(np.array(u, dtype=float)), out.setdefault("volt_names", names)
    return {k: (np.array(x) if k != "volt_names" else x) for k, x in out.items()}


def _casadi(tree, s, n, hooks):
    from .dynamics import casadi_functions as cf

    def run(f, *args):
        cols = [np.hstack(list(a)) if a.ndim == 3 else np.asarray(a).T for a in args]
        if tree.n_inputs:
            cols.append(s["omega_in"].T)
        return [np.array(r).T.reshape(n, -1) for r in f.map(n).call(cols)]

    st = (s["R_sb"], s["V_b"], s["theta"], s["theta_dot"])
    out = {}
    out["fwd_V"], out["fwd_q"] = run(cf.forward_dynamics_function(tree, hooks=hooks), *st, s["tau"])
    out["hyb_V"], out["hyb_t"] = run(cf.hybrid_dynamics_function(tree, hooks=hooks), *st,
                                     s["theta_ddot"])
    out["inv_F"], out["inv_t"] = run(cf.inverse_dynamics_function(tree, hooks=hooks), *st,
                                     s["V_b_dot"], s["theta_ddot"])
    fu, out["volt_names"] = cf.motor_voltage_function(tree)
    out["volt"] = run(fu, s["theta_dot"], out["inv_t"])[0] if out["volt_names"] else np.zeros((n, 0))
    return out


def _errors(x: np.ndarray, ref: np.ndarray, rtol: float, atol: float):
    x, ref = x.reshape(len(x), -1), ref.reshape(len(ref), -1)
    if x.shape != ref.shape:
        return np.inf, np.inf, False
    e = np.abs(x - ref).max(axis=1) if x.shape[1] else np.zeros(len(x))
    scale = np.abs(ref).max(axis=1) if x.shape[1] else np.ones(len(x))
    rel = np.where(e == 0.0, 0.0, e / np.where(scale > 0, scale, np.inf))
    ok = (e <= atol) | (e <= rtol * scale)
    return float(e.max(initial=0.0)), float(np.nan_to_num(rel, nan=np.inf).max(initial=0.0)), bool(ok.all())


def perturbed(tree, rel: float):
    """A copy of ``tree`` whose body inertia ``G_b`` is scaled by ``1 + rel`` (to test the checker)."""
    from .dynamics.recursive import TreeDynamics

    return TreeDynamics(tree.bodies, tree.G_b * (1.0 + rel), tree.rotors, tree.gravity_world,
                        tree.joint_motors, tree.name)


def check_vehicle(vehicle, samples: int = 100, seed: int = 0, *, rtol: float = RTOL,
                  atol: float = ATOL, perturb: float | Callable | None = None, hooks=None,
                  backends=("numpy", "casadi")) -> CheckReport:
    """Compare the recursive closed form (numpy and CasADi) with Pinocchio on random states.

    ``perturb``: a relative error put into the closed form's body inertia (:func:`perturbed`),
    or a callable ``tree -> tree``, to show that the check fails when the closed form is wrong.
    ``hooks``: closed-form wrench hooks matching the vehicle's aerodynamics; by default
    :func:`mavpin.aero.aero_hooks` (still air) when the vehicle has wings, body drag or rotors
    whose model depends on the airflow and was loaded with ``drag=True`` — the Pinocchio side then uses :func:`mavpin.aero.aero_wrenches`.
    """
    from .dynamics.recursive import TreeDynamics

    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples}")
    notes = []
    if vehicle.has_aero and hooks is None:
        from .aero import aero_hooks  # wings, body drag, rotors in moving air; still air

        hooks = aero_hooks(vehicle)
        flow = vehicle.flow_rotors
        notes.append(f"aerodynamics included ({len(vehicle.wings)} wing(s), "
                     f"{len(vehicle.body_drag)} body-drag link(s), {len(flow)} rotor(s) whose model "
                     f"depends on the airflow"
                     + (f": {', '.join(sorted({r.flow.model for r in flow}))}" if flow else "")
                     + "; still air, the vehicle's own motion makes the airflow)")
    tree = TreeDynamics.from_vehicle(vehicle)
    if perturb is not None:
        tree = perturb(tree) if callable(perturb) else perturbed(tree, float(perturb))
        notes.append(f"closed form deliberately perturbed ({perturb!r})")
    s = random_states(vehicle, tree, samples, np.random.default_rng(seed))
    ref = _pinocchio(vehicle, s, samples)
    roles = np.array([j.role for j in vehicle.joints])
    rows = []
    for backend in backends:
        got = _numpy(tree, s, samples, hooks) if backend == "numpy" else _casadi(tree, s, samples, hooks)
        if sorted(got["volt_names"]) != sorted(ref.get("volt_names", [])):
            raise AssertionError(f"motor sets differ: closed form {got['volt_names']}, "
                                 f"Pinocchio {ref.get('volt_names')}")
        order = [ref["volt_names"].index(nm) for nm in got["volt_names"]] if got["volt_names"] else []
        fams = [("forward: body acceleration", got["fwd_V"], ref["fwd_V"]),
                ("forward: joint accelerations", got["fwd_q"], ref["fwd_q"]),
                ("hybrid: body acceleration", got["hyb_V"], ref["hyb_V"])]
        for label, role in (("rotor motor", "rotor"), ("tilt", "tilt"), ("arm", "arm"), ("other", "other")):
            sel = roles == role
            if sel.any():
                fams.append((f"hybrid: {label} torques", got["hyb_t"][:, sel], ref["hyb_t"][:, sel]))
        fams.append(("inverse: body wrench residual", got["inv_F"], ref["inv_F"]))
        for label, role in (("rotor motor", "rotor"), ("tilt", "tilt"), ("arm", "arm"), ("other", "other")):
            sel = roles == role
            if sel.any():
                fams.append((f"inverse: {label} torques", got["inv_t"][:, sel], ref["inv_t"][:, sel]))
        if order:
            fams.append(("voltages", got["volt"], ref["volt"][:, order]))
        for family, x, r in fams:
            e_abs, e_rel, ok = _errors(np.asarray(x), np.asarray(r), rtol, atol)
            rows.append(FamilyResult(family, backend, e_abs, e_rel, samples, ok))
    return CheckReport(vehicle.name, samples, seed, rtol, atol, tuple(rows), tuple(notes))
