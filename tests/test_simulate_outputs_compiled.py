"""The airflow outputs of a run (wing and body-drag wrenches, the airflow rotors' wrenches and
torques, moving rotor frames) from the compiled closed-form function equal the Pinocchio loop's
(issue 13: ``quad_tilt_wing`` at 1 kHz faster than 10x real time)."""
import numpy as np
import pytest

import mavpin
import mavpin.simulate_outputs as so
from mavpin.simulation import hover_initial_condition
from mavpin.wind import OneMinusCosineGust


@pytest.mark.parametrize("name", ["quad_tilt_wing", "quad_fixed_wing", "tiltrotor"])
def test_compiled_outputs_equal_the_pinocchio_loop(name, monkeypatch):
    veh = mavpin.load_vehicle(name)
    ic = hover_initial_condition(veh)
    v0 = ic["v0"].copy()
    v0[:6] += 0.5 * np.random.default_rng(0).normal(size=6)  # a tumbling start: wings at incidence
    kw = dict(q0=ic["q0"], v0=v0, speeds=ic["speeds"], torques=ic["torques"], dt=2e-3, engine="compiled",
              wind=OneMinusCosineGust((3.0, 1.0, 0.0), 0.05, 0.2, (1.0, 0.0, 0.0)))
    used = []
    real = so._compiled_outputs
    monkeypatch.setattr(so, "_compiled_outputs", lambda *a: used.append(real(*a)) or used[-1])
    a = mavpin.simulate(veh, 0.3, **kw)
    assert used and used[0] is not None  # the compiled function ran
    monkeypatch.setattr(so, "_compiled_outputs", lambda *a: None)  # the Pinocchio loop
    b = mavpin.simulate(veh, 0.3, **kw)
    compared = 0
    for f in a.__dataclass_fields__:
        x, y = getattr(a, f), getattr(b, f)
        if isinstance(x, np.ndarray) and x.dtype.kind == "f" and x.size and np.isfinite(y).any():
            scale = max(1e-12, float(np.nanmax(np.abs(y))))
            assert np.nanmax(np.abs(x - y)) <= 1e-10 * scale, f
            compared += 1
    assert compared >= 8 and np.abs(a.rotor_wrenches_b).max() > 0
    if veh.wings:
        assert np.abs(a.aero_wrench_b).max() > 0.01  # the wings carry load: the comparison is not of zeros
