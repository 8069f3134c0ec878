"""The state seam and the independence of the closed form (issue 10, item 4).

* the closed-form modules import no Pinocchio (read from their source with ``ast``), and
  really run without it: a subprocess with ``sys.modules["pinocchio"] = None`` evaluates
  trees extracted here against Pinocchio's accelerations;
* ``(ω, v)`` / ``(v, ω)`` reorderings and quaternion conversions live only in
  :mod:`mavpin.spatial` and :mod:`mavpin.state`;
* :class:`mavpin.state.VehicleState` round-trips and keeps the power ``Fᵀ V``.
"""
from __future__ import annotations

import ast
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

CLOSED_FORM = (
    "mavpin/dynamics/recursive.py", "mavpin/dynamics/closed_form.py",
    "mavpin/dynamics/thesis_forms.py", "mavpin/dynamics/casadi_functions.py",
    "mavpin/lie.py", "mavpin/backend.py", "mavpin/motor.py", "mavpin/wind.py",
    "mavpin/aero/hooks.py", "mavpin/aero/wing.py", "mavpin/aero/drag.py",
    "mavpin/aero/coefficients.py", "mavpin/aero/table.py", "mavpin/description/types.py",
)
FORBIDDEN = ("pinocchio", "mavpin.spatial", "mavpin.state", "mavpin.wrenches",
             "mavpin.dynamics.pinocchio_dynamics", "mavpin.aero.pinocchio_path")
SEAM = ("mavpin/spatial.py", "mavpin/state.py")


# -- imports of the closed form -------------------------------------------------------------
def _module_name(path: str) -> str:
    return path[:-3].replace("/", ".")


def imports_of(path: Path, module: str):
    """``(absolute module name, imported names, inside a function?)`` of every import in a file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module.rsplit(".", 1)[0]
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend((a.name, (), in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    parts = package.split(".")
                    parts = parts[:len(parts) - child.level + 1]
                    base = ".".join(parts + ([child.module] if child.module else []))
                out.append((base, tuple(a.name for a in child.names), in_function))
            visit(child, inner)

    visit(tree, False)
    return out


def closed_form_import_problems(files=CLOSED_FORM, root=ROOT) -> list[str]:
    problems = []
    for rel in files:
        for mod, names, in_function in imports_of(root / rel, _module_name(rel)):
            targets = [mod] + [f"{mod}.{n}" for n in names]
            where = f"{rel}: import of {mod}{' ' + str(list(names)) if names else ''}"
            bad = [t for t in targets if any(t == f or t.startswith(f + ".") for f in FORBIDDEN)]
            if bad:
                problems.append(f"{where} ({bad[0]} is Pinocchio or a Pinocchio-side module)")
            subs = {t.split(".")[2] for t in targets if t.startswith("mavpin.description.")}
            if mod == "mavpin.description" and not names:
                subs.add("(the package)")
            for sub in sorted(subs):
                if sub == "types" or (sub == "parameters" and in_function):
                    continue
                problems.append(f"{where}: only description.types (and description.parameters inside a "
                                f"function) may be imported, not mavpin.description.{sub}"
                                + (" at module level" if sub == "parameters" else ""))
    return problems


def test_the_closed_form_imports_no_pinocchio():
    assert closed_form_import_problems() == []


def test_the_import_check_can_fail(tmp_path):
    """The checker sees module-level, function-local and relative imports."""
    bad = tmp_path / "mavpin" / "dynamics" / "bad.py"
    bad.parent.mkdir(parents=True)
    bad.write_text(textwrap.dedent("""\
        from ..description.vehicle import Vehicle
        from ..description import parameters
        def f():
            import pinocchio as pin
            from mavpin.spatial import motion_to_pin
            from ..description import parameters, loader
            from .. import state
    """))
    problems = closed_form_import_problems(["mavpin/dynamics/bad.py"], tmp_path)
    text = "\n".join(problems)
    for needle in ("mavpin.description.vehicle", "parameters at module level", "pinocchio is",
                   "mavpin.spatial", "mavpin.description.loader", "mavpin.state"):
        assert needle in text, (needle, problems)
    assert len(problems) == 6


# -- the closed form runs without Pinocchio -------------------------------------------------
_CHILD = r"""
import pickle, sys
sys.modules["pinocchio"] = None  # any import of Pinocchio now raises ImportError
import casadi as ca
import numpy as np
from types import SimpleNamespace
from mavpin.aero.hooks import aero_hooks
from mavpin.dynamics import casadi_functions as cf

cases = pickle.load(open(sys.argv[1], "rb"))
worst = {}
for c in cases:
    tree = c["tree"]
    hooks = aero_hooks(SimpleNamespace(**c["aero"])) if c["aero"] else None
    f = cf.forward_dynamics_function(tree, hooks=hooks)
    for s in c["states"]:
        args = [s["R_sb"], s["V_b"], s["theta"], s["theta_dot"], s["tau"]]
        om = [s["omega_in"]] if tree.n_inputs else []
        Vd, qdd = tree.forward(*args, *om, hooks=hooks)
        out = f(*args, *om)
        ref = s["ref"]
        scale = np.abs(ref).max()
        if hooks:  # the wings matter at these states (else the comparison would prove little)
            bare = np.concatenate(tree.forward(*args, *om))
            key = c["name"] + " without aero"
            worst[key] = min(worst.get(key, np.inf), float(np.abs(bare - ref).max() / scale))
        for label, x in (("numpy", np.concatenate([Vd, qdd])),
                         ("casadi", np.concatenate([np.array(out[0]).ravel(), np.array(out[1]).ravel()]))):
            key = c["name"] + " " + label
            worst[key] = max(worst.get(key, 0.0), float(np.abs(x - ref).max() / scale))
assert "pinocchio" not in [m for m in sys.modules if sys.modules[m] is not None]
print(repr(worst))
"""


def _cases(n_states: int = 4):
    import mavpin
    from mavpin.check import random_states
    from mavpin.dynamics import pinocchio_dynamics as pd
    from mavpin.dynamics.recursive import TreeDynamics
    from mavpin.spatial import motion_from_pin

    out = []
    for name in ("tiltrotor", "quad_tilt_wing", "quad_arm"):
        veh = mavpin.load_vehicle(name, rotors="bodies")
        tree = TreeDynamics.from_vehicle(veh)
        aero = None
        if veh.drag and (veh.wings or veh.body_drag):
            aero = {"drag": True, "wings": veh.wings, "body_drag": veh.body_drag,
                    "air_density": veh.air_density, "rotors": veh.rotors}  # rotors: momentum models
        s = random_states(veh, tree, n_states, np.random.default_rng(sum(map(ord, name))))
        states = []
        for i in range(n_states):
            a = pd.forward_dynamics(veh, s["q"][i], s["v"][i],
                                    np.concatenate([np.zeros(6), s["tau"][i]]), s["omega_in"][i])
            states.append({k: s[k][i] for k in ("R_sb", "V_b", "theta", "theta_dot", "tau", "omega_in")}
                          | {"ref": np.concatenate([motion_from_pin(a[0:6]), a[6:]])})
        out.append({"name": name, "tree": tree, "aero": aero, "states": states})
    return out


def test_the_closed_form_runs_without_pinocchio(tmp_path):
    cases = _cases()
    assert cases[1]["aero"] and cases[1]["aero"]["wings"], "quad_tilt_wing should carry its wings"
    data = tmp_path / "cases.pkl"
    data.write_bytes(pickle.dumps(cases))
    run = subprocess.run([sys.executable, "-c", _CHILD, str(data)], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    worst = ast.literal_eval(run.stdout.strip().splitlines()[-1])
    assert worst.pop("quad_tilt_wing without aero") > 1e-6
    assert len(worst) == 6
    for key, rel in worst.items():
        assert rel < 1e-10, (key, rel)


def test_the_child_notices_a_pinocchio_import(tmp_path):
    """The subprocess set-up can fail: importing the Pinocchio path there raises."""
    code = 'import sys; sys.modules["pinocchio"] = None\nimport mavpin.spatial'
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert run.returncode != 0 and "pinocchio" in run.stderr


# -- one converter: the detector ------------------------------------------------------------
SCANNED = ("mavpin", "optimal_control", "benchmarks")
_LINEAR = ((3, 6), (3, None))  # x[3:6], x[3:]
_ANGULAR = ((0, 3), (None, 3))  # x[0:3], x[:3]
_QUATERNION_CALLS = ("Quaternion", "XYZQUATToSE3", "SE3ToXYZQUAT")


def _half(node):
    """``(base, "hi"|"lo")`` if ``node`` is ``x[3:6]``, ``x[3:]`` (hi) or ``x[0:3]``, ``x[:3]`` (lo),
    also as the last index of ``x[..., 3:6]``; else ``None``."""
    if not isinstance(node, ast.Subscript):
        return None
    sl = node.slice
    if isinstance(sl, ast.Tuple) and sl.elts:
        sl = sl.elts[-1]
    if not isinstance(sl, ast.Slice) or sl.step is not None:
        return None

    def num(x):
        return x.value if isinstance(x, ast.Constant) and isinstance(x.value, int) else (None if x is None else "?")

    bounds = (num(sl.lower), num(sl.upper))
    key = ast.unparse(node.value)
    if bounds in _LINEAR:
        return key, "hi"
    if bounds in _ANGULAR:
        return key, "lo"
    return None


def _sequences(node):
    """Element lists that build one vector: call arguments (one level of list/tuple flattened),
    list/tuple displays, and ``np.r_[...]``-style index tuples."""
    if isinstance(node, ast.Call):
        items = []
        for a in node.args:
            items.extend(a.elts if isinstance(a, (ast.List, ast.Tuple)) else [a])
        yield items
    elif isinstance(node, (ast.List, ast.Tuple)):
        yield list(node.elts)
    elif isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Tuple):
        yield list(node.slice.elts)


def converter_findings(source: str, filename: str = "<source>") -> list[str]:
    """Every place in ``source`` that reorders 6-vectors (a ``3:6`` half before the ``0:3`` half
    of the same array, or the index list ``[3, 4, 5, 0, 1, 2]``) or converts quaternions
    (``pin.Quaternion(...)``, ``XYZQUATToSE3``, ``SE3ToXYZQUAT``)."""
    out = []
    for node in ast.walk(ast.parse(source, filename)):
        where = f"{filename}:{getattr(node, 'lineno', '?')}"
        for items in _sequences(node):
            seen_hi = set()
            for it in items:
                h = _half(it)
                if h is None:
                    continue
                base, part = h
                if part == "hi":
                    seen_hi.add(base)
                elif base in seen_hi:
                    out.append(f"{where}: halves of {base!r} swapped")
                    break
            if [getattr(x, "value", None) for x in items] == [3, 4, 5, 0, 1, 2] \
                    and all(isinstance(x, ast.Constant) for x in items):
                out.append(f"{where}: index [3, 4, 5, 0, 1, 2]")
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            if name in _QUATERNION_CALLS:
                out.append(f"{where}: {ast.unparse(f)}(...) — quaternion/pose conversion")
    return list(dict.fromkeys(out))


# Quaternion reads left in code owned elsewhere; route them through mavpin.state when it is
# next edited (path, number of calls). A new one anywhere else fails the test.
KNOWN_ELSEWHERE: dict[str, int] = {}


def scanned_files(root=ROOT):
    for top in SCANNED:
        for p in sorted((root / top).rglob("*.py")):
            rel = p.relative_to(root).as_posix()
            if rel not in SEAM:
                yield rel, p


def test_no_second_converter_outside_the_seam():
    found = {}
    for rel, p in scanned_files():
        hits = converter_findings(p.read_text(encoding="utf-8"), rel)
        if hits:
            found[rel] = hits
    known = {rel: hits for rel, hits in found.items()
             if rel in KNOWN_ELSEWHERE and len(hits) <= KNOWN_ELSEWHERE[rel]
             and all("quaternion/pose conversion" in h for h in hits)}
    assert {rel: hits for rel, hits in found.items() if rel not in known} == {}


BEFORE_THE_SEAM = "b0b0c305a76ff8be8a39069baf30e7f19f040183"  # the last commit with private converters


def _before_the_seam(path):
    run = subprocess.run(["git", "show", f"{BEFORE_THE_SEAM}:{path}"], cwd=ROOT,
                         capture_output=True, text=True)
    if run.returncode:
        pytest.skip(f"git history not available: {run.stderr.strip()}")
    return run.stdout


def test_the_import_check_fails_on_the_closed_form_before_the_seam(tmp_path):
    for rel in CLOSED_FORM:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(_before_the_seam(rel), encoding="utf-8")
    text = "\n".join(closed_form_import_problems(root=tmp_path))
    for needle in ("recursive.py: import of pinocchio", "recursive.py: import of mavpin.description.vehicle",
                   "closed_form.py: import of mavpin.spatial", "thesis_forms.py: import of pinocchio",
                   "casadi_functions.py: import of mavpin.description.vehicle"):
        assert needle in text, (needle, text)


def test_the_detector_finds_the_converters_that_the_seam_replaced():
    """On the code before the seam (git history) the detector finds the private converters of
    check.py, bench_dynamics.py and the quaternion reads of the closed form."""
    old = _before_the_seam

    expect = {"mavpin/check.py": ["78: halves of 'x6' swapped", "94: pin.Quaternion"],
              "benchmarks/bench_dynamics.py": ["129: halves of 'a_ref' swapped", "113: pin.Quaternion"],
              "mavpin/dynamics/recursive.py": ["186: pin.XYZQUATToSE3", "197: pin.SE3ToXYZQUAT"],
              "mavpin/dynamics/closed_form.py": ["174: pin.Quaternion"],
              "mavpin/dynamics/thesis_forms.py": ["200: pin.Quaternion"],
              "mavpin/steady_flight.py": ["180: pin.Quaternion"],
              "mavpin/simulate_outputs.py": ["85: pin.Quaternion", "89: pin.Quaternion"],
              "optimal_control/replay.py": ["101: pin.SE3ToXYZQUAT"]}
    for path, needles in expect.items():
        hits = "\n".join(converter_findings(old(path), path))
        for needle in needles:
            assert f"{path}:{needle}" in hits, (path, needle, hits)


@pytest.mark.parametrize("snippet", [
    "np.concatenate([x6[..., 3:6], x6[..., 0:3]], axis=-1)",
    "np.concatenate([a_ref[3:6], a_ref[0:3], a_ref[6:]])",
    "o.vec(v[3:], v[:3])",
    "np.r_[V[3:6], V[0:3]]",
    "a[[3, 4, 5, 0, 1, 2]]",
    "R = pin.Quaternion(q[6], q[3], q[4], q[5]).matrix()",
    "T = pin.XYZQUATToSE3(q[:7])",
    "x = pinocchio.SE3ToXYZQUAT(M)",
])
def test_the_detector_finds_converters(snippet):
    assert converter_findings(snippet)


@pytest.mark.parametrize("snippet", [
    "np.concatenate([x[0:3], x[3:6]])",          # no reordering
    "np.concatenate([a[3:6], b[0:3]])",          # different arrays
    "ca.vertcat(R @ V_b[3:6], rate(q, V_b[0:3]))",  # halves used, not swapped
    "np.linalg.norm(v[:, 3:6], axis=1)",
    "pin.Quaternion.FromTwoVectors(a, b)",
])
def test_the_detector_leaves_other_code_alone(snippet):
    assert converter_findings(snippet) == []


# -- VehicleState --------------------------------------------------------------------------
def test_vehicle_state_round_trip_and_power():
    import mavpin
    from mavpin.spatial import force_to_pin
    from mavpin.state import VehicleState, quaternion_to_rotation

    veh = mavpin.load_vehicle("quad_arm", rotors="bodies")
    rng = np.random.default_rng(5)
    m = len(veh.joints)
    assert any(j.nq == 2 for j in veh.joints)  # rotor joints are continuous
    s = VehicleState(rng.normal(size=3), quaternion_to_rotation(rng.normal(size=4)),
                     rng.normal(size=6), rng.uniform(-3, 3, m), rng.normal(size=m), veh)
    q, v = s.as_pin()
    assert q.shape == (veh.model.nq,) and v.shape == (veh.model.nv,)
    back = VehicleState.from_pin(veh, q, v)
    for k in ("p_sb", "R_sb", "V_b", "theta", "theta_dot"):
        np.testing.assert_allclose(getattr(back, k), getattr(s, k), atol=1e-12)
    F = rng.normal(size=6)  # a wrench (τ, f) in {b}
    assert abs(F @ s.V_b - force_to_pin(F) @ v[0:6]) < 1e-12
    with pytest.raises(ValueError, match="needs"):
        VehicleState.from_pin(veh, q[:-1], v)
    with pytest.raises(AttributeError):
        s.p_sb = np.zeros(3)


def test_tree_state_wrappers_use_the_seam():
    import mavpin
    from mavpin.dynamics.recursive import TreeDynamics
    from mavpin.state import VehicleState

    veh = mavpin.load_vehicle("tiltrotor", rotors="bodies")
    tree = TreeDynamics.from_vehicle(veh)
    rng = np.random.default_rng(1)
    args = (rng.normal(size=3), np.eye(3), rng.normal(size=6), rng.normal(size=tree.n),
            rng.normal(size=tree.n))
    q, v = tree.state_to_pin(*args)
    q2, v2 = VehicleState(*args, veh).as_pin()
    np.testing.assert_array_equal(q, q2)
    np.testing.assert_array_equal(v, v2)
    d = tree.state_from_pin(q, v)
    assert set(d) == {"p_sb", "R_sb", "V_b", "theta", "theta_dot"}
    for k, x in zip(("p_sb", "R_sb", "V_b", "theta", "theta_dot"), args):
        np.testing.assert_allclose(d[k], x, atol=1e-12)
