"""Free final time (issue 15): a minimum-time flight saturates the rotor speeds, is verified by the
replay, and is not faster than the point mass with the vehicle's largest thrust."""
import json

import numpy as np
import pytest

from mavpin.cli import main
from optimal_control.min_time import acceleration_bound, max_thrust, point_mass_min_time
from optimal_control.plant import load_plant
from optimal_control.problem import OCProblem, ProblemError
from optimal_control.solve import Planner


@pytest.fixture(scope="module")
def plant():
    return load_plant("phantom2")


def test_minimum_time_saturates_the_rotors_and_respects_the_point_mass_bound(plant, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    from test_scene_plan import _doc_commands

    (argv,) = _doc_commands("min-time")  # the command of docs/scenes.md
    assert argv == ["mavpin", "plan", "phantom2", "--to", "3", "2", "2", "--yaw", "0", "--min-time", "--duration",
                    "3", "--intervals", "20", "--json"]
    assert main(argv[1:]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and d["failures"] == [] and d["time_weight"] == 100.0
    T = d["duration_s"]
    assert d["duration_bounds_s"] == [pytest.approx(0.3), pytest.approx(9.0)]
    assert d["times_s"][-1] == pytest.approx(T) and T < 3.0
    speeds = np.asarray(d["rotor_speeds_rad_s"])
    top = plant.speed_max[0]
    assert np.all(speeds <= top * (1 + 1e-9))
    # bang-bang: every rotor at its upper bound at several nodes, and some at its lower bound
    assert np.all((speeds >= top * (1 - 1e-6)).sum(axis=0) >= 3)
    assert (speeds <= 1e-6 * top).sum() >= 1
    pm = point_mass_min_time(plant, (0, 0, 0), (3, 2, 2), N=100)
    assert pm["success"]
    assert acceleration_bound(plant, (0, 0, 0), (3, 2, 2)) < pm["time_s"] < T
    assert d["replay"]["position_error_m"] <= 1e-3


def test_the_largest_thrust_of_phantom2():
    p = load_plant("phantom2")
    assert max_thrust(p) == pytest.approx(4 * 3.8305e-06 * 1047.197 ** 2, rel=1e-12)


def test_free_time_is_refused_where_it_cannot_hold(plant, capsys):
    with pytest.raises(ValueError, match="free final time needs solver 'ipopt'"):
        Planner(plant, 5, solver="fatrop", time_weight=1.0, compiled=False)
    with pytest.raises(ValueError, match="needs transcription 'shooting'"):
        Planner(plant, 5, transcription="splines", time_weight=1.0)
    fixed = OCProblem.point_to_point(plant, (1, 0, 1), 0.0, duration=2.0)
    with pytest.raises(ValueError, match="final time is fixed; this NLP was built for a free one"):
        Planner(plant, 5, time_weight=1.0, compiled=False).solve(fixed)
    with pytest.raises(ProblemError, match="duration_bounds must be 0 < lo < hi"):
        OCProblem.point_to_point(plant, (1, 0, 1), 0.0, duration=2.0, duration_bounds=(0.0, 3.0))
    assert main(["plan", "phantom2", "--min-time", "--duration", "5", "--duration-bounds", "6", "9"]) == 2
    assert "lies outside --duration-bounds" in capsys.readouterr().err
    assert main(["plan", "phantom2", "--duration-bounds", "1", "9"]) == 2
    assert "needs --min-time or --time-weight" in capsys.readouterr().err
