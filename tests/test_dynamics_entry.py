"""One dynamics entry point, three backends (issue 10, item 4): ``mavpin.dynamics.dynamics``.

The same methods (identical signatures) on Pinocchio, the closed form on numpy and on CasADi
agree to 1e-10 relative (normwise, per output) on random vehicles (``tests/random_vehicles.py``)
and on the bundled winged vehicles in wind and the arm; bad shapes are refused by name; the
example of ``docs/dynamics.md`` runs.
"""
from __future__ import annotations

import inspect
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import mavpin
from mavpin.backend import ops
from mavpin.dynamics import BACKENDS, dynamics
from mavpin.state import VehicleState
from doc_examples import run_single_example
from random_vehicles import vehicle_features, write_random_vehicles

N_VEHICLES, N_STATES, SEED = 20, 4, 20261216
RTOL = 1e-10
METHODS = ("forward", "inverse", "hybrid", "motor_voltages")
DOC = Path(__file__).resolve().parents[1] / "docs" / "dynamics.md"


@pytest.fixture(scope="module")
def random_paths(tmp_path_factory):
    return write_random_vehicles(tmp_path_factory.mktemp("entry_vehicles"), N_VEHICLES, SEED)


def _rotation(rng):
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def random_state(vehicle, rng, forward_speed=0.0):
    """Pinocchio ``(q, v)`` of a random thesis state (through the seam), rotors spinning."""
    n = vehicle.model.nv - 6
    theta_dot = rng.normal(size=n)
    for r in vehicle.body_rotors:
        theta_dot[r.joint_id - 2] = r.direction * rng.uniform(300.0, 900.0)
    V_b = rng.normal(size=6)
    V_b[3] += forward_speed  # flight along the body x axis (airspeed for the wings)
    nq = tuple(j.nq for j in vehicle.joints)
    return VehicleState(rng.normal(size=3), _rotation(rng), V_b, rng.uniform(-2, 2, n), theta_dot,
                        nq).as_pin()


def random_inputs(vehicle, rng):
    nv, n_in = vehicle.model.nv, len(vehicle.input_rotors)
    tau = np.concatenate([np.zeros(6), 0.05 * rng.normal(size=nv - 6)])
    return tau, rng.normal(size=nv), (rng.uniform(300.0, 900.0, n_in) if n_in else None)


def _np(x):
    return np.asarray(ca.DM(x).full() if isinstance(x, (ca.DM, ca.SX, ca.MX)) else x, dtype=float).ravel()


def _assert_close(got, ref, what):
    got, ref = _np(got), _np(ref)
    assert got.shape == ref.shape, (what, got.shape, ref.shape)
    err, scale = np.abs(got - ref).max(initial=0.0), np.abs(ref).max(initial=0.0)
    assert err <= RTOL * scale, f"{what}: |error| {err:.3e} > {RTOL:g} · {scale:.3e}"
    return err / scale if scale else 0.0


def compare_backends(vehicle, q, v, tau, a, omega, t, wind, label, functions=None):
    """Every method on the three backends (and the CasADi Functions, if given) vs Pinocchio."""
    d = {b: dynamics(vehicle, b, wind=wind) for b in BACKENDS}
    ref = {"forward": d["pinocchio"].forward(q, v, tau, omega, t),
           "inverse": d["pinocchio"].inverse(q, v, a, omega, t),
           "hybrid": np.concatenate(d["pinocchio"].hybrid(q, v, a[6:], omega, t)),
           "motor_voltages": d["pinocchio"].motor_voltages(q, v, tau, omega)}
    assert ref["forward"].shape == ref["inverse"].shape == ref["hybrid"].shape == (vehicle.model.nv,)
    worst = 0.0
    for b in ("numpy", "casadi"):
        got = {"forward": d[b].forward(q, v, tau, omega, t), "inverse": d[b].inverse(q, v, a, omega, t),
               "motor_voltages": d[b].motor_voltages(q, v, tau, omega)}
        a_b, tau_j = d[b].hybrid(q, v, a[6:], omega, t)
        assert _np(a_b).shape == (6,) and _np(tau_j).shape == (vehicle.model.nv - 6,)
        got["hybrid"] = np.concatenate([_np(a_b), _np(tau_j)])
        if b == "casadi":
            assert isinstance(got["forward"], ca.DM) and isinstance(got["inverse"], ca.DM)
        else:
            assert isinstance(got["forward"], np.ndarray) and isinstance(got["inverse"], np.ndarray)
        assert list(got["motor_voltages"]) == list(ref["motor_voltages"]), (label, b)
        for m in ("forward", "inverse", "hybrid"):
            worst = max(worst, _assert_close(got[m], ref[m], f"{label} {m} [{b}]"))
        worst = max(worst, _assert_close(list(got["motor_voltages"].values()),
                                         list(ref["motor_voltages"].values()), f"{label} volts [{b}]"))
    if functions is not None:
        extra = [omega] if d["casadi"].n_inputs else []
        f_fwd, f_inv, f_hyb, (f_u, names) = functions
        worst = max(worst, _assert_close(f_fwd(q, v, tau, *extra, t), ref["forward"],
                                         f"{label} forward_function"))
        worst = max(worst, _assert_close(f_inv(q, v, a, *extra, t), ref["inverse"],
                                         f"{label} inverse_function"))
        out = f_hyb(q, v, a[6:], *extra, t)
        worst = max(worst, _assert_close(np.concatenate([_np(o) for o in out]), ref["hybrid"],
                                         f"{label} hybrid_function"))
        assert names == list(ref["motor_voltages"])
        worst = max(worst, _assert_close(f_u(q, v, tau, *extra), list(ref["motor_voltages"].values()),
                                         f"{label} motor_voltage_function"))
    return ref, worst


def _functions(vehicle, wind=None):
    c = dynamics(vehicle, "casadi", wind=wind)
    return c.forward_function(), c.inverse_function(), c.hybrid_function(), c.motor_voltage_function()


# -- one signature ---------------------------------------------------------------------------
def test_signatures_are_identical_on_the_three_backends():
    vehicle = mavpin.load_vehicle("quad_arm")
    d = {b: dynamics(vehicle, b) for b in BACKENDS}
    expected = {"forward": ["q", "v", "tau", "omega_inputs", "t"],
                "inverse": ["q", "v", "a", "omega_inputs", "t"],
                "hybrid": ["q", "v", "joint_accelerations", "omega_inputs", "t"],
                "motor_voltages": ["q", "v", "tau", "omega_inputs"]}
    for m in METHODS:
        sigs = {b: inspect.signature(getattr(d[b], m)) for b in BACKENDS}
        assert len(set(sigs.values())) == 1, (m, sigs)
        assert list(sigs["numpy"].parameters) == expected[m]
        assert sigs["numpy"].parameters["omega_inputs"].default is None
        if "t" in expected[m]:
            assert sigs["numpy"].parameters["t"].default == 0.0
    assert {type(x) for x in d.values()} == {type(d["numpy"])}
    with pytest.raises(ValueError, match="backend='jax'"):
        dynamics(vehicle, "jax")


# -- agreement -------------------------------------------------------------------------------
def test_random_vehicles_agree_on_three_backends(random_paths):
    rng = np.random.default_rng(SEED)
    features, worst, compared = set(), 0.0, 0
    for k, path in enumerate(random_paths):
        vehicle = mavpin.load_vehicle(path)
        features |= vehicle_features(vehicle)
        wind = rng.normal(size=3) * 3.0 if vehicle.wings or vehicle.body_drag else None
        functions = _functions(vehicle, wind) if k < 5 else None
        for i in range(N_STATES):
            q, v = random_state(vehicle, rng, forward_speed=8.0 if vehicle.wings else 0.0)
            tau, a, omega = random_inputs(vehicle, rng)
            _, w = compare_backends(vehicle, q, v, tau, a, omega, 0.1 * i, wind, f"{path.name} #{i}",
                                    functions if i < 2 else None)
            worst, compared = max(worst, w), compared + 1
    assert compared == N_VEHICLES * N_STATES
    assert {"rotor", "tilt", "arm", "frame", "motor", "wing", "input"} <= features, features
    assert worst <= RTOL


@pytest.mark.parametrize("name", ["quad_fixed_wing", "quad_tilt_wing", "quad_arm"])
def test_bundled_vehicles_in_wind_agree(name):
    vehicle = mavpin.load_vehicle(name)
    rng = np.random.default_rng(11)
    wind = np.array([6.0, -3.0, 1.0])
    functions = _functions(vehicle, wind)
    for i in range(4):
        q, v = random_state(vehicle, rng, forward_speed=15.0)
        tau, a, omega = random_inputs(vehicle, rng)
        ref, _ = compare_backends(vehicle, q, v, tau, a, omega, 0.0, wind, f"{name} #{i}", functions)
        calm = dynamics(vehicle, "pinocchio").forward(q, v, tau, omega)
        moved = np.abs(calm - ref["forward"]).max() / np.abs(ref["forward"]).max()
        if vehicle.wings:  # the wind really reaches the wings on every backend
            assert moved > 1e-3, moved
        else:
            assert moved == 0.0  # no wing, no body drag: wind does nothing
    if name == "quad_tilt_wing":  # motors on rotors and on the tilt joints
        assert len(ref["motor_voltages"]) == 8


def test_time_varying_wind_field_agrees():
    vehicle = mavpin.load_vehicle("quad_fixed_wing")
    rng = np.random.default_rng(5)

    def field(p, t):  # [m/s], varying with height and time; backend-generic (numpy or CasADi)
        o = ops(p, t)
        return o.vec(4.0 + 0.2 * p[2] + 2.0 * o.sin(t), -2.0, 0.5)

    for t in (0.0, 0.7, 2.0):
        q, v = random_state(vehicle, rng, forward_speed=12.0)
        tau, a, omega = random_inputs(vehicle, rng)
        compare_backends(vehicle, q, v, tau, a, omega, t, field, f"field t={t}")
    d = dynamics(vehicle, "numpy", wind=field)
    assert np.abs(d.forward(q, v, tau, t=0.0) - d.forward(q, v, tau, t=1.5)).max() > 1e-3


# -- CasADi ----------------------------------------------------------------------------------
@pytest.mark.parametrize("symbol", [ca.SX, ca.MX])
def test_casadi_backend_takes_symbols(symbol):
    vehicle = mavpin.load_vehicle("quad_arm")
    c, p = dynamics(vehicle, "casadi"), dynamics(vehicle, "pinocchio")
    q, v, tau = symbol.sym("q", c.nq), symbol.sym("v", c.nv), symbol.sym("tau", c.nv)
    a = c.forward(q, v, tau)
    assert isinstance(a, symbol) and a.shape == (c.nv, 1)
    a_b, tau_j = c.hybrid(q, v, symbol.sym("qdd", c.n_joints))
    assert isinstance(a_b, symbol) and a_b.shape == (6, 1) and tau_j.shape == (c.n_joints, 1)
    u = c.motor_voltages(q, v, tau)
    assert list(u) == list(p.motor_voltages(*random_state(vehicle, np.random.default_rng(0)),
                                            np.zeros(c.nv)))
    f = ca.Function("f", [q, v, tau], [a, ca.jacobian(a, v)])
    rng = np.random.default_rng(2)
    qn, vn = random_state(vehicle, rng)
    taun = random_inputs(vehicle, rng)[0]
    a_num, J = f(qn, vn, taun)
    _assert_close(a_num, p.forward(qn, vn, taun), "symbolic forward")
    assert np.abs(np.array(J)).max() > 0  # differentiable through the seam


def test_forward_and_inverse_are_mutual_inverses():
    vehicle = mavpin.load_vehicle("quad_tilt_wing")
    rng = np.random.default_rng(9)
    q, v = random_state(vehicle, rng, forward_speed=10.0)
    tau = np.concatenate([rng.normal(size=6), 0.05 * rng.normal(size=vehicle.model.nv - 6)])
    for b in BACKENDS:
        d = dynamics(vehicle, b, wind=[3.0, 0.0, 0.0])
        _assert_close(d.inverse(q, v, _np(d.forward(q, v, tau))), tau, f"inverse(forward) [{b}]")


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
def test_bad_shapes_are_refused_by_name(backend):
    vehicle = mavpin.load_vehicle("phantom2", rotors="lumped")  # 4 input rotors, no joints
    d = dynamics(vehicle, backend)
    q, v = np.array([0.0, 0, 1, 0, 0, 0, 1]), np.zeros(6)  # level, at rest
    tau, om = np.zeros(6), np.full(4, 500.0)
    assert -9.81 < _np(d.forward(q, v, tau, om))[2] < 0  # ok input: it sinks at 500 rad/s
    cases = [(lambda: d.forward(q[:-1], v, tau, om), r"q has shape \(6,\).*needs \(7,\)"),
             (lambda: d.inverse(q, np.zeros(7), tau, om), r"v has shape \(7,\).*needs \(6,\)"),
             (lambda: d.forward(q, v, np.zeros((6, 1)), om), r"tau has shape \(6, 1\)"),
             (lambda: d.hybrid(q, v, np.zeros(2), om), r"joint_accelerations has shape \(2,\).*needs \(0,\)"),
             (lambda: d.forward(q, v, tau), "omega_inputs"),
             (lambda: d.motor_voltages(q, v, tau, om[:3]), r"omega_inputs has shape \(3,\)"),
             (lambda: d.forward(2 * q, v, tau, om), "not a valid configuration.*norm"),
             (lambda: d.forward(q, np.full(6, np.nan), tau, om), "v holds non-finite"),
             (lambda: d.inverse(q, v, tau, om, t="noon"), "t = 'noon': expected the time")]
    if backend != "casadi":
        cases.append((lambda: d.forward(ca.SX.sym("q", 7), v, tau, om), "use backend='casadi'"))
        cases.append((lambda: d.hybrid(q, v, np.zeros(0), om, ca.SX.sym("t")), "takes a number"))
    else:
        cases.append((lambda: d.forward(ca.SX.sym("q", 1, 7), v, tau, om), r"q has shape \(1, 7\)"))
    for call, message in cases:
        with pytest.raises(ValueError, match=message):
            call()
    arm = dynamics(mavpin.load_vehicle("quad_arm"), backend)
    with pytest.raises(ValueError, match="no input rotors"):
        arm.forward(*random_state(arm.vehicle, np.random.default_rng(0)), np.zeros(arm.nv), [1.0])
    if backend != "casadi":
        with pytest.raises(ValueError, match="needs backend='casadi'"):
            d.forward_function()


# -- docs ------------------------------------------------------------------------------------
def test_dynamics_doc_example_runs():
    printed = run_single_example(DOC)
    m = re.fullmatch(r"hover: \|a\| (\S+) m/s², numpy vs pinocchio (\S+), casadi vs pinocchio (\S+)\n"
                     r"motor voltages \[V\]: (.*)\n", printed)
    assert m, printed
    assert float(m.group(1)) < 1e-9 and float(m.group(2)) < 1e-12 and float(m.group(3)) < 1e-12
    assert m.group(4)  # phantom2 has motors


def test_dynamics_doc_names_existing_files_and_the_real_signatures():
    text = DOC.read_text(encoding="utf-8")
    root = DOC.parents[1]
    paths = re.findall(r"`(mavpin/[\w/]+\.py)`", text)
    assert len(paths) >= 4 and all((root / p).is_file() for p in paths), paths
    d = dynamics(mavpin.load_vehicle("quad_x"), "numpy")
    for m in METHODS:
        assert f"`{m}{inspect.signature(getattr(d, m))}`" in text, m


def test_one_function_per_dynamics_name():
    """Issue 10: two different ``forward_dynamics`` once shared a name and not a signature. Each
    public top-level function name of the dynamics layer is defined once (the closed form's
    thesis forms on ``WinglessParams`` are ``wingless_*``)."""
    import ast
    from collections import defaultdict
    from pathlib import Path

    import mavpin

    where = defaultdict(list)
    for path in sorted((Path(mavpin.__file__).parent / "dynamics").glob("*.py")):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                where[node.name].append(path.name)
    clashes = {name: files for name, files in where.items() if len(files) > 1}
    assert not clashes, clashes
    assert where["forward_dynamics"] == ["pinocchio_dynamics.py"]
