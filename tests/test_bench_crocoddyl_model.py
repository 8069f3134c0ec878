"""The crocoddyl comparison's thruster model, checked without crocoddyl (an optional extra).

`benchmarks/crocoddyl_comparison.py` turns every column of the allocation matrix into a
thruster (axis, moment arm, drag-torque coefficient); the benchmark then checks the actuation
wrench with crocoddyl itself. Here the geometry is checked on plants crocoddyl is not needed for.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import crocoddyl_comparison as croc  # noqa: E402

from optimal_control.plant import load_plant, phantom2_table_4_1  # noqa: E402


@pytest.mark.parametrize("make", [phantom2_table_4_1, lambda: load_plant("hexarotor")])
def test_thrusters_reproduce_the_allocation_matrix(make):
    plant = make()
    geometry = croc.thruster_geometry(plant)
    assert len(geometry) == plant.n_rotors
    for i, (r, n, c) in enumerate(geometry):
        kt = np.linalg.norm(plant.K[3:6, i])
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-15)
        column = kt * np.concatenate([np.cross(r, n) + c * n, n])
        assert np.abs(column - plant.K[:, i]).max() <= 1e-15 * max(1.0, np.abs(plant.K[:, i]).max())
        assert abs(c) == pytest.approx(plant.drag_torque[i] / plant.thrust[i], rel=1e-12)


def test_a_column_without_force_is_refused():
    plant = phantom2_table_4_1()
    K = plant.K.copy()
    K[3:6, 0] = 0.0
    object.__setattr__(plant, "K", K)
    with pytest.raises(ValueError, match="has no force"):
        croc.thruster_geometry(plant)
