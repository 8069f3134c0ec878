"""Conformance with aerodynamics and wind: recursive closed form + :func:`mavpin.aero.aero_hooks`
(numpy and CasADi) vs Pinocchio ABA/RNEA + :func:`mavpin.aero.aero_wrenches`, ≤ 1e−10 relative.

Vehicles: the bundled winged vehicles, and random vehicles of ``tests/random_vehicles.py`` to
which this file adds more aerodynamics (documented in :func:`winged`): an analytic wing with every
coefficient non-zero on every arm and tilt link, a tabulated wing (the example CSV) on the body
and body drag on the body, so that every vehicle has wings on moving links and on the body.
"""
from __future__ import annotations

import re
import shutil
from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import mavpin
import mavpin.aero as aero_pkg
from mavpin.aero import aero_hooks, aero_wrenches
from mavpin.backend import ops
from mavpin.check import check_vehicle
from mavpin.dynamics import pinocchio_dynamics as pd
from mavpin.dynamics.recursive import TreeDynamics
from random_vehicles import random_vehicle

N_VEHICLES, SEED = 10, 424242
RTOL = 1e-10
EXAMPLE_TABLE = Path(aero_pkg.__file__).parent / "data" / "example_wing.csv"
WINGED_BUNDLED = ["quad_fixed_wing", "quad_tilt_wing"]


def winged(text: str, rng) -> str:
    """Add wings and body drag to a random vehicle's URDF text (see module docstring)."""
    links = re.findall(r'<link name="([^"]+)">', text)
    has_drag = set(re.findall(r'<mavpin:body_drag link="([^"]+)"', text))
    ext = [f'<mavpin:wing name="body_table" link="base_link" area="0.2" chord="0.25" span="1.1" '
           f'rpy="0.05 -0.1 0.02"><mavpin:table file="example_wing.csv" outside="clamp"/></mavpin:wing>']
    for link in links:
        if link.startswith(("arm", "tilt")):
            p = rng.uniform(-0.5, 0.5, 16)
            ext.append(
                f'<mavpin:wing name="{link}_aero" link="{link}" area="{rng.uniform(0.02, 0.2):.6g}" '
                f'chord="{rng.uniform(0.05, 0.3):.6g}" rpy="{" ".join(f"{x:.6g}" for x in rng.uniform(-3, 3, 3))}">'
                f'<mavpin:analytic CL0="{p[0]:.6g}" CL_q="{p[1]:.6g}" CD_q="{abs(p[2]):.6g}" '
                f'Cm0="{p[3]:.6g}" Cm_alpha="{p[4]:.6g}" Cm_q="{p[5]:.6g}" CY_beta="{p[6]:.6g}" '
                f'CY_p="{p[7]:.6g}" CY_r="{p[8]:.6g}" Cl_beta="{p[9]:.6g}" Cl_p="{p[10]:.6g}" '
                f'Cl_r="{p[11]:.6g}" Cn_beta="{p[12]:.6g}" Cn_p="{p[13]:.6g}" Cn_r="{p[14]:.6g}" '
                f'alpha_stall="{rng.uniform(0.2, 0.5):.6g}" blend_rate="{rng.uniform(20, 60):.6g}"/>'
                f'</mavpin:wing>')
    if "base_link" not in has_drag:
        ext.append('<mavpin:body_drag link="base_link" linear="0.05 0.07 0.1" quadratic="0.02 0.03 0.04" '
                   'angular_linear="0.003 0.002 0.004" angular_quadratic="0.001 0.001 0.002"/>')
    return text.replace("</robot>", "  " + "\n  ".join(ext) + "\n</robot>")


@pytest.fixture(scope="module")
def vehicles(tmp_path_factory):
    d = tmp_path_factory.mktemp("winged")
    shutil.copy(EXAMPLE_TABLE, d / "example_wing.csv")
    rng = np.random.default_rng(SEED)
    out = []
    for k in range(N_VEHICLES):
        path = d / f"winged_{k:02d}.urdf"
        path.write_text(winged(random_vehicle(rng, f"winged_{k:02d}"), rng))
        out.append(mavpin.load_vehicle(path))
    return out


def gust(p, t):
    """A sheared, gusting wind field, backend-generic: ``(p_world [m], t [s]) → w_s`` [m/s]."""
    o = ops(p, t)
    return o.vec(3.0 + 0.8 * p[2] + 1.5 * o.sin(0.7 * t + p[1]), -2.0 + 0.5 * o.cos(p[0]), 0.4 * p[0] - 0.3)


def random_state(tree, rng):
    R = pin.Quaternion(*rng.normal(size=4)).normalized().toRotationMatrix()
    p, V = rng.normal(size=3) * 2, rng.normal(size=6) * np.array([1, 1, 1, 6, 6, 6])
    th, thd = rng.uniform(-1, 1, tree.n), rng.normal(size=tree.n) * 3
    om = rng.uniform(300, 900, tree.n_inputs)
    return R, p, V, th, thd, om


def rel_err(got, ref):
    return np.abs(np.asarray(got) - ref).max() / max(1.0, np.abs(ref).max())


def _compare(vehicle, n_states, seed, wind, t=0.37):
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(seed)
    hooks = aero_hooks(vehicle, wind=wind, t=t)
    no_aero = replace(vehicle, drag=False)
    errs, effect = [], 0.0
    for _ in range(n_states):
        R, p, V, th, thd, om = random_state(tree, rng)
        om_arg = om if tree.n_inputs else None
        q, v = tree.state_to_pin(p, R, V, th, thd)
        tau = rng.normal(size=tree.n) * 0.02
        a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), tau]), om_arg, wind=wind, t=t)
        Vd, qdd = tree.forward(R, V, th, thd, tau, om_arg, hooks, p_sb=p)
        ref = np.concatenate([a[3:6], a[0:3], a[6:]])
        errs.append(rel_err(np.concatenate([Vd, qdd]), ref))
        # inverse: Pinocchio RNEA's joint torques at these accelerations, closed-form residual 0
        tau_full = pd.inverse_dynamics(vehicle, q, v, a, om_arg, wind=wind, t=t)
        F_b, tau_cf = tree.inverse(R, V, th, thd, Vd, qdd, om_arg, hooks, p_sb=p)
        errs.append(rel_err(tau_cf, tau_full[6:]) if tree.n else 0.0)
        errs.append(np.abs(F_b).max() / max(1.0, np.abs(tau_full).max(), np.abs(ref).max()))
        a_off = pd.forward_dynamics(no_aero, q, v, np.concatenate([np.zeros(6), tau]), om_arg)
        effect = max(effect, np.abs(a - a_off).max())
    return max(errs), effect, tree, hooks


def test_random_winged_vehicles_with_wind_field(vehicles):
    worst, effects = 0.0, []
    for k, vehicle in enumerate(vehicles):
        assert len(vehicle.wings) >= 1 and vehicle.body_drag
        err, effect, _, _ = _compare(vehicle, 6, SEED + k, gust)
        worst = max(worst, err)
        effects.append(effect)
    assert worst <= RTOL, worst
    # the aerodynamics matter: without them the accelerations differ clearly
    assert min(effects) > 1e-2, effects
    moving = sum(any(w.parent_joint_id > 1 for w in v.wings) for v in vehicles)
    assert moving >= N_VEHICLES // 2  # wings on tilt and arm links, not only on the body


@pytest.mark.parametrize("name", WINGED_BUNDLED)
@pytest.mark.parametrize("mode", ["bodies", "lumped"])
def test_bundled_winged_vehicles_with_wind(name, mode):
    vehicle = mavpin.load_vehicle(name, rotors=mode)
    for wind in (None, [4.0, -1.0, 0.5], gust):
        err, effect, _, _ = _compare(vehicle, 8, 11, wind)
        assert err <= RTOL, (wind, err)
        assert effect > 1e-3


def test_casadi_closed_form_with_aero_equals_pinocchio(vehicles):
    for k, vehicle in enumerate(vehicles[:4]):
        tree = TreeDynamics.from_vehicle(vehicle)
        hooks = aero_hooks(vehicle, wind=gust, t=0.37)
        R, p, V = ca.SX.sym("R", 3, 3), ca.SX.sym("p", 3), ca.SX.sym("V", 6)
        th, thd, tau = ca.SX.sym("th", tree.n), ca.SX.sym("thd", tree.n), ca.SX.sym("tau", tree.n)
        om = ca.SX.sym("om", tree.n_inputs)
        Vd, qdd = tree.forward(R, V, th, thd, tau, om if tree.n_inputs else None, hooks, p_sb=p)
        f = ca.Function("fwd", [R, p, V, th, thd, tau, om], [ca.vertcat(Vd, qdd)])
        rng = np.random.default_rng(k)
        for _ in range(4):
            Rn, pn, Vn, thn, thdn, omn = random_state(tree, rng)
            taun = rng.normal(size=tree.n) * 0.02
            q, v = tree.state_to_pin(pn, Rn, Vn, thn, thdn)
            a = pd.forward_dynamics(vehicle, q, v, np.concatenate([np.zeros(6), taun]),
                                    omn if tree.n_inputs else None, wind=gust, t=0.37)
            ref = np.concatenate([a[3:6], a[0:3], a[6:]])
            got = np.array(f(Rn, pn, Vn, thn, thdn, taun, omn)).ravel()
            assert rel_err(got, ref) <= RTOL


def test_check_vehicle_with_aero_hooks(vehicles):
    """``mavpin.check`` (every equation family, numpy and CasADi) with the aero hooks, calm air."""
    for k, vehicle in enumerate(vehicles[:3]):
        report = check_vehicle(vehicle, samples=4, seed=k, hooks=aero_hooks(vehicle))
        assert not report.notes
        bad = [f"{r.family} [{r.backend}] rel {r.max_rel:.2e}" for r in report.rows if not r.passed]
        assert not bad, bad


def test_a_wrong_hook_is_caught(vehicles):
    """The comparison can fail: the closed form with the wind reversed disagrees with Pinocchio."""
    vehicle = vehicles[0]
    tree = TreeDynamics.from_vehicle(vehicle)
    rng = np.random.default_rng(5)
    R, p, V, th, thd, om = random_state(tree, rng)
    om_arg = om if tree.n_inputs else None
    q, v = tree.state_to_pin(p, R, V, th, thd)
    tau = np.zeros(tree.n)
    a = pd.forward_dynamics(vehicle, q, v, np.zeros(vehicle.model.nv), om_arg, wind=[5.0, 0, 0])
    ref = np.concatenate([a[3:6], a[0:3], a[6:]])
    good = tree.forward(R, V, th, thd, tau, om_arg, aero_hooks(vehicle, wind=[5.0, 0, 0]), p_sb=p)
    wrong = tree.forward(R, V, th, thd, tau, om_arg, aero_hooks(vehicle, wind=[-5.0, 0, 0]), p_sb=p)
    assert rel_err(np.concatenate(good), ref) <= RTOL
    assert rel_err(np.concatenate(wrong), ref) > 1e-4


def test_pinocchio_forces_are_zero_without_drag(vehicles):
    vehicle = replace(vehicles[0], drag=False)
    q, v = pin.randomConfiguration(vehicle.model, -np.ones(vehicle.model.nq), np.ones(vehicle.model.nq)), \
        np.ones(vehicle.model.nv)
    q[3:7] /= np.linalg.norm(q[3:7])
    assert all(np.all(f.vector == 0) for f in aero_wrenches(vehicle, q, v, wind=gust))
    assert aero_hooks(vehicle) == {}
