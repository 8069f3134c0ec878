"""Weighted sums of objectives (library and ``mavpin plan --objective NAME=W,...``)."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from optimal_control import load_plant
from optimal_control.problem import ProblemError, make_objective


def test_weighted_sum_is_the_sum_of_its_parts_rotors_and_joints():
    plant = load_plant("tiltrotor")
    rng = np.random.default_rng(5)
    w = rng.uniform(300, 700, plant.n_rotors)
    tau, rate, acc = rng.normal(size=(3, plant.n_joints))
    a, b = make_objective("min_torque", plant), make_objective("min_power", plant)
    c = make_objective({"min_torque": 2.0, "min_power": 0.25}, plant)
    assert c(w, plant) == pytest.approx(2.0 * a(w, plant) + 0.25 * b(w, plant), rel=1e-14)
    assert c.joint_cost(tau, rate, plant, acc, 0.1) == pytest.approx(
        2.0 * a.joint_cost(tau, rate, plant) + 0.25 * b.joint_cost(tau, rate, plant) + 0.1 * acc @ acc, rel=1e-14)
    assert c.name == "weighted:2*min_torque+0.25*min_power"
    import casadi as ca

    ws = ca.SX.sym("w", plant.n_rotors)
    f = ca.Function("f", [ws], [c(ws, plant)])
    assert float(f(w)) == pytest.approx(c(w, plant), rel=1e-13)


@pytest.mark.parametrize("weights,needle", [
    ({}, "at least one"), ({"min_torque": -1.0}, ">= 0"), ({"min_torque": float("nan")}, ">= 0"),
    ({"min_torque": 0.0}, "positive weight"), ({"nope": 1.0}, "unknown objective"),
    ({"min_energy": 1.0}, "needs a DC motor"),
])
def test_weighted_sum_refusals(weights, needle):
    plant = load_plant("quad_x")  # no motor data: min_energy is refused
    with pytest.raises(ProblemError, match=needle):
        make_objective(weights, plant)


@pytest.mark.parametrize("spec,needle", [
    ("min_torque=-1", "finite and >= 0"), ("foo", "unknown objective 'foo'"),
    ("min_torque=1,min_torque=2", "appears twice"), ("min_torque=0", "positive weight"),
    ("min_torque=x\x1b", "must be a number"),
])
def test_plan_objective_option_refusals(spec, needle):
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "plan", "phantom2", "--objective", spec],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and needle in out.stderr, out.stderr
    assert "\x1b" not in out.stderr and "Traceback" not in out.stderr


def test_plan_with_a_weighted_objective_verifies():
    import json
    import os

    env = {**os.environ, "MAVPIN_OCP_INTERPRETED": "1"}
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", "plan", "phantom2", "--to", "1", "0", "0.5",
                          "--yaw", "0", "--duration", "2", "--intervals", "10", "--objective",
                          "min_torque=1,min_power=0.01", "--json"], capture_output=True, text=True,
                         timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    d = json.loads(out.stdout)
    assert d["success"] and d["objective_name"] == "weighted:1*min_torque+0.01*min_power", d.get("failures")
