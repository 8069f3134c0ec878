"""Planning with the rotors as bodies (``load_plant(..., rotors="bodies")``, ``mavpin plan
--rotors bodies``): the plan's lumped dynamics keep the rotors' spin, and its replay runs
Pinocchio on the vehicle loaded with ``rotors="bodies"`` (``optimal_control.replay._RotorBodies``).

* the replay's model with rotor bodies equals the spinning plant at random states (hybrid and
  forward dynamics, with the wings' aerodynamics) on every bundled vehicle whose rotors are links,
  so the replay checks the plan with an independent multibody recursion;
* the documented tilt-rotor plan with rotor bodies verifies;
* what cannot be planned this way is refused with a reason.
"""
import json
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from mavpin.spatial import motion_from_pin
from mavpin.state import VehicleState
from optimal_control.plant import PlantError, load_plant
from optimal_control.replay import _RotorBodies


def _random_state(plant, rng):
    m = plant.n_joints
    lo = np.array([j.lower for j in plant.joints]) if m else np.zeros(0)
    hi = np.array([j.upper for j in plant.joints]) if m else np.zeros(0)
    lo, hi = np.maximum(lo, -1.5), np.minimum(hi, 1.5)
    a = rng.normal(size=3)
    angle = np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]) / angle
    R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return (R, rng.normal(size=3), rng.normal(size=6) * [1, 1, 1, 3, 3, 3], lo + rng.random(m) * (hi - lo),
            rng.normal(size=m), rng.uniform(200, 900, plant.n_rotors), rng.normal(size=plant.n_rotors) * 300)


WITH_ROTOR_LINKS = ["phantom2", "quad_x", "hexarotor", "octorotor", "tiltrotor", "quad_arm", "quad_fixed_wing",
                    "quad_tilt_wing"]
"""The bundled vehicles whose rotors are links with symmetric inertias (iris's are not symmetric;
hector's and hextilt_flying_arm_5's are massless points: refused below)."""


@pytest.mark.parametrize("name", WITH_ROTOR_LINKS)
def test_replay_model_with_rotor_bodies_equals_the_spinning_plant(name):
    plant = load_plant(name, rotors="bodies")
    assert plant.spinning_rotors
    bodies = _RotorBodies(plant)
    model = plant.vehicle.model
    layout = [model.joints[j].nq for j in range(2, model.njoints)]
    idx = [j.idx_v for j in plant.joints]
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(20):
        R, p, V, th, thd, w, wd = _random_state(plant, rng)
        q, v = VehicleState(p, R, V, th, thd, layout).as_pin()
        thdd = rng.normal(size=plant.n_joints)
        Vd, tau = plant.hybrid(R, V, th, thd, w, thdd, p_sb=p, rotor_accelerations=wd)
        a, tl = bodies.mixed(q, v, w, wd, np.zeros(model.nv), idx, thdd)
        scale = 1.0 + np.abs(Vd).max()
        worst = max(worst, np.abs(motion_from_pin(a[:6]) - np.asarray(Vd)).max() / scale)
        if plant.n_joints:
            worst = max(worst, np.abs(tl[idx] - np.asarray(tau)).max() / (1.0 + np.abs(tau).max()))
            torque = rng.normal(size=plant.n_joints) * 0.1  # forward dynamics: joints by torque
            Vd2, thdd2 = plant.accelerations(R, V, th, thd, w, torque, p_sb=p, rotor_accelerations=wd)
            t_full = np.zeros(model.nv)
            t_full[idx] = torque
            a2, _ = bodies.mixed(q, v, w, wd, t_full)
            worst = max(worst, np.abs(motion_from_pin(a2[:6]) - np.asarray(Vd2)).max() / (1 + np.abs(Vd2).max()),
                        np.abs(a2[idx] - np.asarray(thdd2)).max() / (1 + np.abs(thdd2).max()))
    assert worst < 1e-10, worst
    # and the spin matters: without it the body acceleration differs (the check is not vacuous)
    lumped = load_plant(name)
    Vd0, _ = lumped.hybrid(R, V, th, thd, w, thdd, p_sb=p)
    assert np.abs(np.asarray(Vd0) - np.asarray(Vd)).max() > 1e-3


def test_tiltrotor_plan_with_rotor_bodies_verifies_on_pinocchio_rotor_bodies(capsys):
    from mavpin.cli import main

    doc = (Path(__file__).resolve().parents[1] / "docs" / "optimal-control.md").read_text(encoding="utf-8")
    (command,) = [line for block in re.findall(r"```bash\n(.*?)```", doc, flags=re.S)
                  for line in block.splitlines() if "--rotors bodies" in line]  # the documented command
    argv = shlex.split(command)
    assert argv[:3] == ["mavpin", "plan", "tiltrotor"]
    code = main(argv[1:] + ["--json"])
    cap = capsys.readouterr()
    assert code == 0 and "rotors as bodies" in cap.err, cap.err[-2000:]
    d = json.loads(cap.out)
    assert d["success"] and d["rotors"] == "bodies"
    rep = d["replay"]
    assert "rotors as bodies" in rep["integrator"]
    assert rep["position_error_m"] <= 1e-3 and rep["rotation_error_rad"] <= 1e-3 and not rep["limit_violations"]


def test_what_cannot_keep_its_rotors_spin_is_refused(tmp_path, capsys):
    from mavpin.cli import main

    with pytest.raises(PlantError, match="rotor_0.*not symmetric about its axis"):
        load_plant("iris", rotors="bodies")  # two-blade propellers: their angle enters the dynamics
    for name in ("hector", "hextilt_flying_arm_5"):
        with pytest.raises(PlantError, match="rotors are not links of the description"):
            load_plant(name, rotors="bodies")
    with pytest.raises(PlantError, match="'lumped' or 'bodies'"):
        load_plant("phantom2", rotors="spinning")
    code = main(["plan", "phantom2", "--rotors", "bodies", "--transcription", "splines"])
    err = capsys.readouterr().err
    assert code == 2 and "--rotors bodies needs --transcription shooting" in err and "Traceback" not in err
