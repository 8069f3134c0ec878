"""One trajectory type for simulate and plan (issue 10, item 4): files, sampling, replay."""
from __future__ import annotations

import csv
import json
import pickle

import numpy as np
import pytest

import mavpin
from mavpin import lie
from mavpin.simulation import hover_initial_condition, simulate
from mavpin.state import quaternion_to_rotation
from mavpin.trajectory import Trajectory, TrajectoryFileError


def _angle(R):
    return float(np.linalg.norm(lie.log3(R)))


@pytest.fixture
def traj():
    """A hand-made trajectory: a prismatic and a continuous joint, three input groups."""
    rng = np.random.default_rng(10)
    K = 6
    t = np.cumsum(rng.uniform(0.05, 0.2, K)) - 0.05
    q = np.zeros((K, 7 + 1 + 2))
    q[:, 0:3] = rng.normal(size=(K, 3))
    quat = rng.normal(size=(K, 4))
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    q[:, 3:7] = quat
    q[:, 7] = rng.uniform(-0.1, 0.1, K)
    a = rng.uniform(-3, 3, K)
    q[:, 8], q[:, 9] = np.cos(a), np.sin(a)
    v = rng.normal(size=(K, 8))
    return Trajectory(t, q, v, ("slide", "spin"), (1, 2), ("prismatic", "continuous"),
                      inputs={"rotor_speeds": rng.uniform(300, 900, (K, 2)),
                              "joint_torques": rng.normal(size=(K, 2)),
                              "voltages": rng.uniform(0, 12, (K, 1))},
                      input_names={"rotor_speeds": ("rotor1", "rotor2"), "joint_torques": ("slide", "spin"),
                                   "voltages": ("spin",)},
                      input_rules={"rotor_speeds": "hermite", "joint_torques": "hold", "voltages": "linear"},
                      input_slopes={"rotor_speeds": rng.normal(size=(K, 2)) * 100},
                      meta={"vehicle": "test", "vehicle_file": "none.urdf", "rotor_model": "lumped",
                            "source": "simulate"})


def _assert_same(a: Trajectory, b: Trajectory):
    for k in ("t", "q", "v"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert set(a.inputs) == set(b.inputs) and set(a.input_slopes) == set(b.input_slopes)
    for g in a.inputs:
        np.testing.assert_array_equal(a.inputs[g], b.inputs[g])
    for g in a.input_slopes:
        np.testing.assert_array_equal(a.input_slopes[g], b.input_slopes[g])
    assert (a.input_names, a.input_rules, a.meta) == (b.input_names, b.input_rules, b.meta)
    assert (a.joint_names, a.joint_nq, a.joint_kinds) == (b.joint_names, b.joint_nq, b.joint_kinds)


# -- files ----------------------------------------------------------------------------------
def test_dict_round_trip_is_exact_also_through_json(traj):
    _assert_same(Trajectory.from_dict(traj.to_dict()), traj)
    _assert_same(Trajectory.from_dict(json.loads(json.dumps(traj.to_dict()))), traj)


def test_npz_round_trip_is_exact(traj, tmp_path):
    path = traj.to_npz(tmp_path / "a")  # .npz appended, as numpy.savez does
    assert path == tmp_path / "a.npz" and path.exists()
    back = Trajectory.from_npz(path)
    _assert_same(back, traj)
    with np.load(path, allow_pickle=False) as z:  # readable without pickle
        assert z["q"].shape == traj.q.shape


def test_csv_has_units_in_the_headers(traj, tmp_path):
    traj.to_csv(tmp_path / "a.csv")
    with open(tmp_path / "a.csv", encoding="utf-8") as fh:
        assert fh.readline().startswith('# {"schema": "mavpin.trajectory", "format_version": "1.1"')
        head = next(csv.reader(fh))
    assert head[:11] == ["t [s]", "x [m]", "y [m]", "z [m]", "qx", "qy", "qz", "qw", "slide [m]",
                         "spin.cos", "spin.sin"]
    assert head[11:19] == ["vx_b [m/s]", "vy_b [m/s]", "vz_b [m/s]", "wx_b [rad/s]", "wy_b [rad/s]",
                           "wz_b [rad/s]", "slide_rate [m/s]", "spin_rate [rad/s]"]
    assert head[19:] == ["omega_rotor1 [rad/s]", "omega_rotor2 [rad/s]", "omega_rotor1_slope [rad/s²]",
                         "omega_rotor2_slope [rad/s²]", "tau_slide [N]", "tau_spin [N·m]", "u_spin [V]"]
    data = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=2, encoding="utf-8")
    np.testing.assert_array_equal(data, traj.csv_columns()[1])
    np.testing.assert_array_equal(data[:, 1:11], traj.q)


def _write(path, **arrays):
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize("case,needle", [
    ("missing", "field 'v' is missing"),
    ("shape", "field 'q' has shape (6, 9)"),
    ("nan", "field 'v' holds a non-finite value nan at index (2, 3)"),
    ("quaternion", "the quaternion q[4, 3:7] has norm 1.1"),
    ("circle", "continuous joint 'spin'"),
    ("rule", "hold rule 'cubic'"),
    ("input", "field 'input.rotor_speeds' has shape (6, 3)"),
])
def test_bad_npz_files_are_named(traj, tmp_path, case, needle):
    arrays = dict(traj.npz_arrays())
    header = json.loads(str(arrays["header"]))
    if case == "missing":
        del arrays["v"]
    elif case == "shape":
        arrays["q"] = arrays["q"][:, :9]
    elif case == "nan":
        arrays["v"] = arrays["v"].copy()
        arrays["v"][2, 3] = np.nan
    elif case == "quaternion":
        arrays["q"] = arrays["q"].copy()
        arrays["q"][4, 3:7] *= 1.1
    elif case == "circle":
        arrays["q"] = arrays["q"].copy()
        arrays["q"][1, 8:10] *= 0.5
    elif case == "rule":
        header["inputs"]["joint_torques"]["rule"] = "cubic"
        arrays["header"] = np.array(json.dumps(header))
    elif case == "input":
        arrays["input.rotor_speeds"] = np.ones((6, 3))
    path = _write(tmp_path / f"{case}.npz", **arrays)
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_npz(path)
    assert str(path) in str(err.value) and needle in str(err.value), str(err.value)


def test_pickles_and_other_files_are_refused(traj, tmp_path):
    pkl = tmp_path / "p.npz"
    pkl.write_bytes(pickle.dumps({"t": traj.t}))
    with pytest.raises(TrajectoryFileError, match=r"p\.npz: cannot read the trajectory: it holds pickled"):
        Trajectory.from_npz(pkl)
    obj = _write(tmp_path / "o.npz", **{**traj.npz_arrays(), "t": np.array([1.0, "a"], dtype=object)})
    with pytest.raises(TrajectoryFileError, match=r"o\.npz: .*pickled"):
        Trajectory.from_npz(obj)
    txt = tmp_path / "x.npz"
    txt.write_text("t,q\n1,2\n")
    with pytest.raises(TrajectoryFileError, match=r"x\.npz: cannot read the trajectory: it is not a NumPy"):
        Trajectory.from_npz(txt)
    with pytest.raises(TrajectoryFileError, match=r"nothing\.npz: no such file"):
        Trajectory.from_npz(tmp_path / "nothing.npz")
    plain = _write(tmp_path / "plain.npz", t=traj.t, q=traj.q)
    with pytest.raises(TrajectoryFileError, match="field 'header' is missing"):
        Trajectory.from_npz(plain)


# -- sampling -------------------------------------------------------------------------------
def test_sample_at_the_samples_returns_them_exactly(traj):
    s = traj.sample(traj.t)
    np.testing.assert_array_equal(s.q, traj.q)
    np.testing.assert_array_equal(s.v, traj.v)
    for g in traj.inputs:
        np.testing.assert_array_equal(s.inputs[g], traj.inputs[g])
    one = traj.sample(float(traj.t[3]))
    np.testing.assert_array_equal(one.q, traj.q[3])
    assert one.q.shape == (10,) and one.inputs["rotor_speeds"].shape == (2,)


def test_orientation_follows_the_geodesic_and_stays_unit(traj):
    k = 2
    Ra, Rb = (quaternion_to_rotation(traj.q[i, 3:7]) for i in (k, k + 1))
    theta = _angle(Ra.T @ Rb)
    assert theta > 0.5  # a large rotation: componentwise lerp would be far off
    for s in (0.1, 0.25, 0.5, 0.8):
        tq = traj.t[k] + s * (traj.t[k + 1] - traj.t[k])
        quat = traj.sample(tq).q[3:7]
        assert abs(np.linalg.norm(quat) - 1.0) < 1e-14
        R = quaternion_to_rotation(quat)
        assert _angle(Ra.T @ R) == pytest.approx(s * theta, rel=1e-10)
        assert _angle(R.T @ Rb) == pytest.approx((1 - s) * theta, rel=1e-10)
    # the componentwise (normalised) lerp at s = 0.25 is not on the geodesic's constant-speed point
    qa, qb = traj.q[k, 3:7], traj.q[k + 1, 3:7]
    nl = (0.75 * qa + 0.25 * qb) / np.linalg.norm(0.75 * qa + 0.25 * qb)
    assert abs(_angle(Ra.T @ quaternion_to_rotation(nl)) - 0.25 * theta) > 1e-3


def test_hold_rules_of_the_inputs(traj):
    k, s = 1, 0.3
    h = traj.t[k + 1] - traj.t[k]
    x = traj.sample(traj.t[k] + s * h)
    np.testing.assert_array_equal(x.inputs["joint_torques"], traj.inputs["joint_torques"][k])
    np.testing.assert_allclose(x.inputs["voltages"], (1 - s) * traj.inputs["voltages"][k]
                               + s * traj.inputs["voltages"][k + 1], rtol=1e-14)
    y, m = traj.inputs["rotor_speeds"], traj.input_slopes["rotor_speeds"]
    # the Hermite cubic: its value and slope at both ends are the samples and slopes
    f = traj.input_function("rotor_speeds")
    taus = traj.t[k] + h * np.array([0.1, 0.4, 0.6, 0.9])
    for i in range(2):
        c = np.polyfit(taus, [f(x)[i] for x in taus], 3)  # the cubic through four inner values
        for end in (k, k + 1):
            assert np.polyval(c, traj.t[end]) == pytest.approx(y[end, i], rel=1e-9)
            assert np.polyval(np.polyder(c), traj.t[end]) == pytest.approx(m[end, i], rel=1e-6)
    np.testing.assert_allclose(f(traj.t[k] + s * h), x.inputs["rotor_speeds"], rtol=1e-14)
    assert not np.allclose(x.inputs["rotor_speeds"], (1 - s) * y[k] + s * y[k + 1])
    # the continuous joint moves along its circle, the prismatic one linearly
    assert np.hypot(*x.q[8:10]) == pytest.approx(1.0, abs=1e-14)
    assert x.q[7] == pytest.approx((1 - s) * traj.q[k, 7] + s * traj.q[k + 1, 7], rel=1e-14)


def test_refusals_echo_no_file_content(traj, tmp_path, monkeypatch):
    """A format tag, an input value or a file's text never appears in the message (secrets,
    terminal escapes); the unpacked size of an archive is bounded before its arrays are read."""
    import mavpin.trajectory as mt

    secret = "SECRET\x1b[31m"
    arrays = traj.npz_arrays()
    header = json.loads(str(arrays["header"][()]))
    header["format"] = secret
    bad = _write(tmp_path / "fmt.npz", **{**arrays, "header": np.array(json.dumps(header))})
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_npz(bad)
    assert "SECRET" not in str(err.value) and "\x1b" not in str(err.value), str(err.value)
    assert "format tag" in str(err.value)
    d = traj.to_dict()
    group = next(iter(d["inputs"]))
    d["inputs"][group]["values"] = [[secret]]
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_dict(d)
    assert "SECRET" not in str(err.value) and "field 'inputs' is malformed" in str(err.value)
    txt = tmp_path / "env.npz"
    txt.write_text(f"PASSWORD={secret}\n")
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_npz(txt)
    assert "SECRET" not in str(err.value) and "not a NumPy .npz archive" in str(err.value)
    ok = traj.to_npz(tmp_path / "ok.npz")
    monkeypatch.setattr(mt, "MAX_NPZ_BYTES", 100)
    with pytest.raises(TrajectoryFileError, match=r"MiB unpacked, more than"):
        Trajectory.from_npz(ok)
    monkeypatch.undo()
    np.save(tmp_path / "single.npy", traj.t)
    single = (tmp_path / "single.npy").rename(tmp_path / "single.npz")
    with pytest.raises(TrajectoryFileError, match="single NumPy array"):
        Trajectory.from_npz(single)


# -- simulate and plan ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def phantom2_plan():
    from optimal_control import OCProblem, Planner, load_plant
    from optimal_control.guess import flat_guess

    plant = load_plant("phantom2")
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.5), 0.0, duration=2.0)
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False).solve(problem, guess=flat_guess(problem, 10))
    assert r.success, r.summary()
    return r


def test_simulate_and_plan_return_the_same_layout(phantom2_plan, tmp_path):
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    ic = hover_initial_condition(veh)
    run = simulate(veh, 0.1, speeds=ic["speeds"], dt=0.01)
    a, b = run.trajectory, phantom2_plan.trajectory
    assert isinstance(a, Trajectory) and isinstance(b, Trajectory)
    assert a.same_layout(b) and a.input_rules == b.input_rules == {"rotor_speeds": "linear"}
    assert (a.meta["source"], b.meta["source"]) == ("simulate", "plan")
    for t in (a, b):
        assert {"vehicle", "vehicle_file", "rotor_model", "source"} <= set(t.meta)
        assert t.meta["vehicle"] == "phantom2" and t.meta["rotor_model"] == "lumped"
    assert a.csv_columns()[0] == b.csv_columns()[0]
    # the plan's nodes in Pinocchio order: positions and quaternions of its poses, v = (v, ω)
    np.testing.assert_allclose(b.q[:, 0:3], phantom2_plan.positions, atol=0)
    np.testing.assert_allclose(b.v[:, 0:3], phantom2_plan.twists[:, 3:6], atol=0)
    np.testing.assert_allclose(b.v[:, 3:6], phantom2_plan.twists[:, 0:3], atol=0)
    for qk, T in zip(b.q, phantom2_plan.poses):
        np.testing.assert_allclose(quaternion_to_rotation(qk[3:7]), T[:3, :3], atol=1e-14)
    # simulate's files are the trajectory's: the npz reads back as a Trajectory, the CSV has units
    _assert_same(Trajectory.from_npz(run.to_npz(tmp_path / "run.npz")), a)
    names, _ = run.columns()
    assert names[:2] == ["t [s]", "x [m]"] and "omega_rotor1 [rad/s]" in names and "P_mech_rotor1 [W]" in names
    # a plan's files are the same writer's
    phantom2_plan.trajectory.to_csv(tmp_path / "plan.csv")
    with open(tmp_path / "plan.csv", encoding="utf-8") as fh:
        fh.readline()  # the '# {header}' line
        assert next(csv.reader(fh)) == b.csv_columns()[0] == names[:len(b.csv_columns()[0])]
    _assert_same(Trajectory.from_npz(phantom2_plan.to_npz(tmp_path / "plan.npz")), b)


def test_a_plan_replayed_by_simulate_ends_where_the_plan_replay_ends(phantom2_plan):
    r = phantom2_plan
    h = r.duration / (r.N * r.replay.steps // r.N)  # the plan replay's step
    run = simulate(r.plant.vehicle, r.trajectory, dt=h)
    assert run.success, run.message
    assert run.t[-1] == pytest.approx(r.duration, abs=0)
    assert np.linalg.norm(run.q[-1, :3] - r.replay.positions[-1]) <= 1e-6
    # the nodes are output times, and the inputs applied there are the plan's
    idx = np.searchsorted(run.t, r.times)
    np.testing.assert_array_equal(run.t[idx], r.times)
    np.testing.assert_allclose(run.input_speeds[idx], r.speeds, rtol=1e-14)
    # a plan file replays the same way
    back = Trajectory.from_dict(json.loads(json.dumps(r.trajectory.to_dict())))
    again = simulate(r.plant.vehicle, trajectory=back, dt=h)
    np.testing.assert_array_equal(again.q, run.q)


def test_a_tiltrotor_plan_with_held_joint_accelerations_replays_alike():
    """The servo accelerations jump at the nodes: the replay's steps must land on them."""
    from optimal_control import OCProblem, Planner, load_plant

    plant = load_plant("tiltrotor")
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.0), 0.0, duration=2.0)
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False).solve(problem)
    assert r.success, r.summary()
    tr = r.trajectory
    assert tr.input_rules == {"rotor_speeds": "linear", "joint_accelerations": "hold"}
    assert tr.input_names["joint_accelerations"] == plant.joint_names
    run = simulate(plant.vehicle, tr, dt=r.duration / r.replay.steps)
    assert np.linalg.norm(run.q[-1, :3] - r.replay.positions[-1]) <= 1e-6
    # the joints followed the plan: node joint angles within the plan's replay accuracy
    idx = np.searchsorted(run.t, r.times)
    np.testing.assert_allclose(run.q[idx, 7:], tr.q[:, 7:], atol=1e-6)
    assert "joint_accelerations" in run.trajectory.inputs and "joint_torques" in run.trajectory.inputs


def test_a_simulation_replays_itself():
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    ic = hover_initial_condition(veh)
    rng = np.random.default_rng(4)
    grid = np.linspace(0.0, 0.5, 5)  # binary-exact times, on the output grid: the record is exact
    speeds = ic["speeds"][None, :] * (1 + 0.01 * rng.normal(size=(5, 4)))
    for rule in ("linear", "hold"):
        first = simulate(veh, 0.5, speeds=speeds, t_grid=grid, interpolation=rule, dt=0.03125)
        assert first.trajectory.input_rules == {"rotor_speeds": rule}
        again = simulate(veh, first.trajectory, dt=0.03125)
        np.testing.assert_allclose(again.q, first.q, rtol=0, atol=1e-12)


def test_a_trajectory_that_does_not_fit_the_vehicle_is_refused(phantom2_plan):
    tilt = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    with pytest.raises(ValueError, match=r"trajectory of 'phantom2' \(plan\) has nq = 7.*tiltrotor"):
        simulate(tilt, phantom2_plan.trajectory)
    veh = phantom2_plan.plant.vehicle
    with pytest.raises(ValueError, match="q0, speeds cannot be given with a trajectory"):
        simulate(veh, phantom2_plan.trajectory, q0=veh.neutral(), speeds=np.ones(4))


def test_the_trajectory_example_of_the_simulation_doc_runs(tmp_path, monkeypatch):
    """docs/simulation.md's trajectory block (tests/test_simulate_docs.py runs its first block)."""
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "simulation.md").read_text(encoding="utf-8")
    section = doc.split("### Trajectory (", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(tmp_path)  # the example writes hover_wobble.npz
    ns = {}
    exec(compile(blocks[0], "docs/simulation.md", "exec"), ns)
    assert (tmp_path / "hover_wobble.npz").exists() and ns["again"].success
    assert ns["mid"].q.shape == (7,)


def test_body_wrench_sums_the_joint_forces_in_the_body_frame():
    """simulate_outputs.body_wrench (the aero wrench of the records) against the allocation."""
    from mavpin.simulate_outputs import body_wrench
    from mavpin.wrenches import allocation_matrix, rotor_external_forces

    veh = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    rng = np.random.default_rng(11)
    q = veh.neutral()
    q[[j.idx_q for j in veh.joints]] = rng.uniform(-0.5, 0.5, len(veh.joints))
    w = rng.uniform(200, 900, veh.n_rotors)
    expected = allocation_matrix(veh, q) @ w**2
    np.testing.assert_allclose(body_wrench(veh, q, rotor_external_forces(veh, w)), expected,
                               rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_spline_and_rotor_body_plans_replay_alike_in_simulate():
    """The thesis splines' rotor speeds are cubic Hermite between nodes (slopes kept); a rotor-body
    plan's motor torques are held and its rotor speeds are joint rates."""
    from optimal_control import OCProblem, Planner, load_plant, phantom2_table_4_1

    p2 = load_plant("phantom2")
    rs = Planner(p2, 10, "splines", "ipopt", compiled=False).solve(
        OCProblem.point_to_point(p2, (1.0, 0.0, 0.5), 0.0, duration=2.0))
    tr = rs.trajectory
    assert tr.input_rules == {"rotor_speeds": "hermite"}
    for x in np.linspace(0.0, 2.0, 37):
        np.testing.assert_allclose(tr.sample(x).inputs["rotor_speeds"], rs.speed_function(x), rtol=1e-12)
    run = simulate(p2.vehicle, tr, dt=rs.duration / rs.replay.steps)
    assert np.linalg.norm(run.q[-1, :3] - rs.replay.positions[-1]) <= 1e-6

    plant = phantom2_table_4_1()
    rb = Planner(plant, 10, "rotor-bodies", "ipopt", steps=4, compiled=False).solve(
        OCProblem.point_to_point(plant, (1.0, 0.5, 0.5), 20.0))
    assert rb.success, rb.summary()
    tb = rb.trajectory
    assert tb.meta["rotor_model"] == "bodies" and tb.input_rules == {"joint_torques": "hold"}
    veh = rb.extra["vehicle_bodies"]
    run = simulate(veh, tb, dt=rb.duration / rb.replay.steps)
    assert np.linalg.norm(run.q[-1, :3] - rb.replay.positions[-1]) <= 1e-6
    idx = [veh.model.joints[r.joint_id].idx_v for r in veh.body_rotors]
    np.testing.assert_allclose(np.abs(tb.v[:, idx]), rb.speeds, rtol=1e-14)


def test_replay_over_another_duration_keeps_the_sample_times():
    veh = mavpin.load_vehicle("phantom2", rotors="lumped")
    ic = hover_initial_condition(veh)
    run = simulate(veh, 0.3, speeds=ic["speeds"], dt=0.1)
    short = simulate(veh, 0.25, trajectory=run.trajectory, dt=0.1)
    np.testing.assert_array_equal(short.t, [0.0, 0.1, 0.2, 0.25])
    longer = simulate(veh, 0.5, trajectory=run.trajectory, dt=0.04, method="adaptive")
    assert longer.success and longer.t[-1] == 0.5
    np.testing.assert_array_equal(longer.t[[0, 3, 6, 9]], run.t)  # the samples stay output times
    assert np.abs(longer.q[-1, :3]).max() < 1e-9  # the hover speeds are held after the end
