"""``mavpin fly``: closed-loop flight from the command line (issue 13, part 6)."""
import json

import numpy as np
import pytest

from mavpin.cli import main
from mavpin.trajectory import Trajectory


def fly(capsys, *args):
    code = main(["fly", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help_states_units_and_frames(capsys):
    with pytest.raises(SystemExit):
        main(["fly", "--help"])
    text = capsys.readouterr().out
    for word in ("[m]", "[m/s]", "[rad]", "[Hz]", "{s}", "z up", "allocation", "Saturation", "--gust"):
        assert word in text


def test_to_target_through_a_gust_with_mass_error_json(capsys, tmp_path):
    plot = tmp_path / "fly.png"
    code, out, err = fly(capsys, "phantom2", "--to", "0.2", "0", "0.2", "--duration", "4", "--gust", "3", "0", "0",
                         "1", "1", "--mass-error", "0.1", "--inertia-error", "0.1", "--rotor-noise", "1",
                         "--rotor-delay", "0.005",
                         "--plot", str(plot), "--json")
    assert code == 0, err
    s = json.loads(out)  # the only thing on stdout
    assert s["success"] and s["controller"] == "se3" and s["control_rate_hz"] == 200
    assert s["final_position_error_m"] < 0.05 < s["max_position_error_m"]
    assert 0.0 <= s["saturation_fraction"] <= 1.0
    assert s["disturbances"]["mass_error"] == 0.1 and s["disturbances"]["body_drag"] == [0.05, 0.02]
    assert s["files"]["plot"] == str(plot) and plot.stat().st_size > 10_000
    assert "body drag" in err  # the note: phantom2 has none of its own


def test_plan_file_is_tracked_and_npz_written(capsys, tmp_path):
    """A trajectory file (here a short open-loop run of the lumped phantom2 drifting sideways) is
    tracked by the rotor-body plant from its first state."""
    import mavpin
    from mavpin.simulation import hover_initial_condition

    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    ic = hover_initial_condition(veh)
    run = mavpin.simulate(veh, 1.0, speeds=ic["speeds"] * np.array([1.0, 1.002, 1.0, 0.998]), dt=0.05)
    plan = tmp_path / "plan.npz"
    run.trajectory.to_npz(plan)
    out_npz = tmp_path / "flown.npz"
    code, out, err = fly(capsys, "--plan", str(plan), "--rate", "100", "--dt", "0.002", "--engine", "pinocchio",
                         "--npz", str(out_npz))
    assert code == 0, err
    assert "RMS error" in out and f"wrote npz       {out_npz}" in out
    flown = Trajectory.from_npz(out_npz)
    assert flown.duration == pytest.approx(2.0) and flown.meta["vehicle"] == "phantom2"
    rms = float(out.split("RMS error")[1].split()[0])
    assert rms < 0.02


@pytest.mark.parametrize("args, words", [
    (["phantom2", "--to", "0", "0", "1", "--mass-error", "-1.5"], ["--mass-error", "> -1"]),
    (["phantom2", "--to", "0", "0", "1", "--controller", "pid"], ["--controller pid", "known: ", "se3"]),
    (["--plan", "/nonexistent/plan.npz"], ["/nonexistent/plan.npz"]),
    (["phantom2", "--to", "0", "0", "1", "--gust", "3", "0", "0", "1", "0"], ["--gust", "LENGTH"]),
    (["phantom2", "--to", "0", "0", "1", "--plot", "/nonexistent/dir/f.png"], ["--plot", "does not exist"]),
])
def test_bad_input_is_one_line_naming_the_option(capsys, args, words):
    code, out, err = fly(capsys, *args)
    assert code == 2 and out == ""
    line = err.strip()
    assert "\n" not in line and line.startswith("mavpin fly: error:") and "Traceback" not in line
    for w in words:
        assert w in line


def test_missing_target_is_an_argument_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fly", "phantom2"])
    assert exc.value.code == 2 and "--to" in capsys.readouterr().err
