"""The versioned trajectory schema (issue 14, part 5; docs/trajectory-format.md): every container
(NPZ, JSON, CSV, Parquet) round-trips a simulated, a planned and a hand-made trajectory exactly;
every file carries ``schema``/``format_version``; a newer major version and malformed files are
refused in one line naming the file and the field, echoing no file content."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import mavpin
import mavpin.trajectory as mt
from doc_examples import run_single_example
from mavpin.cli import main
from mavpin.simulation import hover_initial_condition, simulate
from mavpin.trajectory import FORMAT_VERSION, SCHEMA, Trajectory, TrajectoryFileError

FORMATS = {"npz": (Trajectory.to_npz, Trajectory.from_npz), "json": (Trajectory.to_json, Trajectory.from_json),
           "csv": (Trajectory.to_csv, Trajectory.from_csv),
           "parquet": (Trajectory.to_parquet, Trajectory.from_parquet)}
SECRET = "SECRET\x1b[31m"
DOC = Path(__file__).resolve().parents[1] / "docs" / "trajectory-format.md"


def _same(a: Trajectory, b: Trajectory):
    for k in ("t", "q", "v"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert set(a.inputs) == set(b.inputs) and set(a.input_slopes) == set(b.input_slopes)
    for g in a.inputs:
        np.testing.assert_array_equal(a.inputs[g], b.inputs[g])
    for g in a.input_slopes:
        np.testing.assert_array_equal(a.input_slopes[g], b.input_slopes[g])
    assert (a.input_names, a.input_rules, a.meta) == (b.input_names, b.input_rules, b.meta)
    assert (a.joint_names, a.joint_nq, a.joint_kinds) == (b.joint_names, b.joint_nq, b.joint_kinds)


def _one_line(err) -> str:
    msg = str(err.value)
    assert "\n" not in msg and SECRET not in msg and "\x1b" not in msg and "SECRET" not in msg, msg
    return msg


@pytest.fixture(scope="module")
def handmade():
    """A prismatic and a continuous joint, three input groups, Hermite slopes."""
    rng = np.random.default_rng(14)
    K = 5
    t = np.cumsum(rng.uniform(0.05, 0.2, K))
    q = np.zeros((K, 10))
    q[:, 0:3] = rng.normal(size=(K, 3))
    quat = rng.normal(size=(K, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1)[:, None]
    q[:, 7] = rng.uniform(-0.1, 0.1, K)
    a = rng.uniform(-3, 3, K)
    q[:, 8], q[:, 9] = np.cos(a), np.sin(a)
    return Trajectory(t, q, rng.normal(size=(K, 8)), ("slide", "spin"), (1, 2), ("prismatic", "continuous"),
                      inputs={"rotor_speeds": rng.uniform(300, 900, (K, 2)), "joint_torques": rng.normal(size=(K, 2)),
                              "voltages": rng.uniform(0, 12, (K, 1))},
                      input_names={"rotor_speeds": ("r1", "r2"), "joint_torques": ("slide", "spin"), "voltages": ("spin",)},
                      input_rules={"rotor_speeds": "hermite", "joint_torques": "hold", "voltages": "linear"},
                      input_slopes={"rotor_speeds": rng.normal(size=(K, 2)) * 100},
                      meta={"vehicle": "test", "vehicle_file": "none.urdf", "rotor_model": "lumped",
                            "source": "simulate", "note": "ünïcode, \"quotes\", a\nnewline"})


@pytest.fixture(scope="module")
def simulated():
    """A tiltrotor simulation (4 tilt joints, rotor speeds and joint torques)."""
    veh = mavpin.load_vehicle("tiltrotor", rotors="lumped")
    return simulate(veh, 0.06, speeds=hover_initial_condition(veh)["speeds"], dt=0.02)


@pytest.fixture(scope="module")
def planned():
    """A phantom2 plan, N = 10, interpreted."""
    from optimal_control import OCProblem, Planner, load_plant
    from optimal_control.guess import flat_guess

    plant = load_plant("phantom2")
    problem = OCProblem.point_to_point(plant, (1.0, 0.0, 0.5), 0.0, duration=2.0)
    r = Planner(plant, 10, "shooting", "ipopt", compiled=False).solve(problem, guess=flat_guess(problem, 10))
    assert r.success, r.summary()
    return r.trajectory


# -- round trips ------------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("which", ["handmade", "simulated", "planned"])
def test_every_format_round_trips_exactly(fmt, which, request, tmp_path):
    traj = request.getfixturevalue(which)
    traj = traj.trajectory if which == "simulated" else traj
    write, read = FORMATS[fmt]
    path = write(traj, tmp_path / f"a.{fmt}")
    assert Path(path).is_file()
    _same(read(path), traj)


def test_every_file_carries_schema_and_version(handmade, tmp_path):
    npz = np.load(handmade.to_npz(tmp_path / "a.npz"))
    header = json.loads(str(npz["header"][()]))
    d = json.loads(handmade.to_json(tmp_path / "a.json").read_text(encoding="utf-8"))
    first = handmade.to_csv(tmp_path / "a.csv").read_text(encoding="utf-8").splitlines()[0]
    import pyarrow.parquet as pq

    meta = pq.read_schema(handmade.to_parquet(tmp_path / "a.parquet")).metadata[SCHEMA.encode()]
    for h in (header, d, json.loads(first[2:]), json.loads(meta)):
        assert (h["schema"], h["format_version"]) == (SCHEMA, FORMAT_VERSION) == ("mavpin.trajectory", "1.1")
    assert d["columns"]["q"][:4] == ["x [m]", "y [m]", "z [m]", "qx"] and d["columns"]["t"] == "t [s]"


def test_csv_columns_have_units_and_a_simulation_csv_reads_back(simulated, tmp_path):
    simulated.to_csv(tmp_path / "s.csv")  # with the simulation's own columns after the trajectory's
    lines = (tmp_path / "s.csv").read_text(encoding="utf-8").splitlines()
    names = lines[1].split(",")
    assert names[:8] == ["t [s]", "x [m]", "y [m]", "z [m]", "qx", "qy", "qz", "qw"]
    assert names[8:12] == [f"tilt{i}_joint [rad]" for i in range(1, 5)]
    assert "wz_b [rad/s]" in names and "tilt1_joint_rate [rad/s]" in names and "tau_tilt1_joint [N·m]" in names
    assert "P_mech_rotor1 [W]" in names and json.loads(lines[0][2:])["columns"] < len(names)
    _same(Trajectory.from_csv(tmp_path / "s.csv"), simulated.trajectory)
    table = np.loadtxt(tmp_path / "s.csv", delimiter=",", skiprows=2)  # as documented for other tools
    np.testing.assert_array_equal(table, simulated.columns()[1])


def test_the_cli_csv_is_read_back(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["simulate", "phantom2", "--rotors", "lumped", "--duration", "0.05", "--csv", str(out)]) == 0
    assert re.search(rf"^wrote csv +{re.escape(str(out))}$", capsys.readouterr().out, flags=re.M)
    tr = Trajectory.from_csv(out)
    assert tr.K == 6 and tr.meta["vehicle"] == "phantom2" and tr.input_names["rotor_speeds"][0] == "rotor1"


# -- versions ---------------------------------------------------------------------------------
def test_a_newer_major_version_is_refused_and_a_newer_minor_read(handmade, tmp_path):
    d = handmade.to_dict()
    for fmt in ("json", "csv"):
        path = FORMATS[fmt][0](handmade, tmp_path / f"v.{fmt}")
        text = path.read_text(encoding="utf-8")
        path.write_text(text.replace('"format_version": "1.1"', '"format_version": "2.0"', 1), encoding="utf-8")
        with pytest.raises(TrajectoryFileError) as err:
            FORMATS[fmt][1](path)
        assert _one_line(err) == (f"{path}: field 'format_version' is 2.0, a newer major version than this "
                                  "mavpin reads (1.x); upgrade mavpin to read it")
        path.write_text(text.replace('"format_version": "1.1"', '"format_version": "1.7"', 1), encoding="utf-8")
        _same(FORMATS[fmt][1](path), handmade)  # same major: read, unknown fields ignored
    arrays = dict(handmade.npz_arrays())
    header = json.loads(str(arrays["header"][()]))
    for version, needle in (("2.0", "newer major version"), ("0.9", "reads 1.x only"),
                            (SECRET, "must be a string MAJOR.MINOR"), (3, "must be a string MAJOR.MINOR")):
        np.savez(tmp_path / "v.npz", **{**arrays, "header": np.array(json.dumps({**header, "format_version": version}))})
        with pytest.raises(TrajectoryFileError) as err:
            Trajectory.from_npz(tmp_path / "v.npz")
        assert needle in _one_line(err) and str(tmp_path / "v.npz") in str(err.value)
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_dict({**d, "schema": SECRET})
    assert "field 'schema' is not 'mavpin.trajectory'" in _one_line(err)


def test_version_1_0_files_are_read(handmade, tmp_path):
    """A file written before 1.1: the npz header with the ``format`` tag alone."""
    arrays = dict(handmade.npz_arrays())
    header = json.loads(str(arrays["header"][()]))
    del header["schema"], header["format_version"]
    np.savez(tmp_path / "old.npz", **{**arrays, "header": np.array(json.dumps(header))})
    _same(Trajectory.from_npz(tmp_path / "old.npz"), handmade)
    d = handmade.to_dict()
    del d["schema"], d["format_version"]
    _same(Trajectory.from_dict(d), handmade)


# -- malformed files --------------------------------------------------------------------------
def _csv_cases(good: str):
    head, names, *rows = good.splitlines()
    cols = names.split(",")
    bad_name = ",".join([cols[0], SECRET] + cols[2:])
    bad_cell = rows[1].split(",")
    bad_cell[3] = SECRET
    return {
        "no header line": ("\n".join([names, *rows]), "line 1: expected the header line '# {\"schema\""),
        "header not JSON": ("\n".join(["# {" + SECRET, names, *rows]), "line 1: the header after '# ' is not valid JSON"),
        "another schema": ("\n".join([head.replace('"mavpin.trajectory"', json.dumps(SECRET)), names, *rows]),
                           "field 'schema' is not 'mavpin.trajectory'"),
        "no version": ("\n".join([head.replace('"schema": "mavpin.trajectory", "format_version": "1.1", ', ""),
                                  names, *rows]), "fields 'schema' and 'format_version' are missing"),
        "column renamed": ("\n".join([head, bad_name, *rows]), "line 2: column 2 should be named 'x [m]'"),
        "columns missing": ("\n".join([head, ",".join(cols[:5]), *[",".join(r.split(",")[:5]) for r in rows]]),
                            "line 2: 5 columns; the header's joints and inputs need"),
        "ragged row": ("\n".join([head, names, rows[0], rows[1] + ",1.0"]), "line 4: "),
        "not a number": ("\n".join([head, names, rows[0], ",".join(bad_cell)]), "line 4, column 4: not a number"),
        "no names row": (head, "line 2: the row of column names is missing"),
        "no samples": ("\n".join([head, names]), "field 't' is empty"),
        "bad quaternion": ("\n".join([head, names, ",".join(c if i != 4 else "2.0" for i, c in
                                                             enumerate(rows[0].split(",")))]),
                           "field 'q': the quaternion q[0, 3:7] has norm"),
    }


CSV_CASES = ["no header line", "header not JSON", "another schema", "no version", "column renamed",
             "columns missing", "ragged row", "not a number", "no names row", "no samples", "bad quaternion"]


@pytest.mark.parametrize("case", CSV_CASES)
def test_bad_csv_files_are_named(handmade, tmp_path, case):
    good = handmade.to_csv(tmp_path / "good.csv").read_text(encoding="utf-8")
    cases = _csv_cases(good)
    assert list(cases) == CSV_CASES
    text, needle = cases[case]
    path = tmp_path / "bad.csv"
    path.write_text(text + "\n", encoding="utf-8")
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_csv(path)
    msg = _one_line(err)
    assert msg.startswith(f"{path}: ") and needle in msg, msg


@pytest.mark.parametrize("content,needle", [
    ('{"t": [1, 2', "not valid JSON (line 1, column 12)"),
    ("[1, 2, 3]", "expected a JSON object"),
    ('{"schema": "mavpin.trajectory", "format_version": "1.1", "t": [NaN]}', "holds NaN or Infinity"),
    ('{"t": [0.0], "q": [[0, 0, 0, 0, 0, 0, 1]], "v": [[0, 0, 0, 0, 0, 0]]}', "fields 'schema' and 'format_version' are missing"),
    ('{"schema": "mavpin.trajectory", "format_version": "1.1", "q": [], "v": []}', "field 't' is missing"),
    ('{"schema": "mavpin.trajectory", "format_version": "1.1", "t": [0.0], "q": [["SECRET"]], "v": [[0]]}',
     "field 'q' is not an array of numbers"),
])
def test_bad_json_files_are_named(tmp_path, content, needle):
    path = tmp_path / "bad.json"
    path.write_text(content, encoding="utf-8")
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_json(path)
    msg = _one_line(err)
    assert msg.startswith(f"{path}: ") and needle in msg, msg
    path.write_bytes(b"\xff\xfe" + SECRET.encode())
    with pytest.raises(TrajectoryFileError, match="not UTF-8 text"):
        Trajectory.from_json(path)


def test_bad_parquet_files_are_named(handmade, tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = tmp_path / "bad.parquet"
    path.write_text(f"PASSWORD={SECRET}\n")
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_parquet(path)
    assert "it is not an Apache Parquet file" in _one_line(err)
    names, data = handmade.csv_columns()
    table = pa.table({n: data[:, i] for i, n in enumerate(names)})
    pq.write_table(table, path)  # no mavpin header
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_parquet(path)
    assert "the schema metadata key 'mavpin.trajectory' is missing" in _one_line(err)
    header = json.dumps(handmade.file_header())
    strings = table.set_column(2, names[2], pa.array([SECRET] * handmade.K))
    pq.write_table(strings.replace_schema_metadata({SCHEMA: header}), path)
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_parquet(path)
    assert f"{path}: column 3 is not a column of numbers" in _one_line(err)
    renamed = table.rename_columns([names[0], SECRET, *names[2:]])
    pq.write_table(renamed.replace_schema_metadata({SCHEMA: header}), path)
    with pytest.raises(TrajectoryFileError) as err:
        Trajectory.from_parquet(path)
    assert "column 2 should be named 'x [m]'" in _one_line(err)


@pytest.mark.parametrize("fmt", FORMATS)
def test_missing_and_oversized_files(handmade, tmp_path, fmt, monkeypatch):
    write, read = FORMATS[fmt]
    with pytest.raises(TrajectoryFileError, match=re.escape(f"{tmp_path / ('none.' + fmt)}: no such file")):
        read(tmp_path / f"none.{fmt}")
    path = write(handmade, tmp_path / f"a.{fmt}")
    monkeypatch.setattr(mt, "MAX_FILE_BYTES", 100)
    monkeypatch.setattr(mt, "MAX_NPZ_BYTES", 100)
    with pytest.raises(TrajectoryFileError) as err:
        read(path)
    assert "MiB" in _one_line(err) and "a trajectory file may hold" in str(err.value)


def test_meta_that_json_cannot_hold_is_refused_when_writing(handmade, tmp_path):
    bad = Trajectory(handmade.t, handmade.q, handmade.v, handmade.joint_names, handmade.joint_nq,
                     handmade.joint_kinds, meta={"x": float("nan")})
    with pytest.raises(ValueError, match="meta holds NaN"):
        bad.to_json(tmp_path / "x.json")


# -- the documentation ------------------------------------------------------------------------
def test_the_format_doc_example_runs_and_prints_what_it_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    printed = run_single_example(DOC)
    documented = DOC.read_text(encoding="utf-8").split("prints\n\n", 1)[1]
    want = [line[4:] for line in documented.splitlines() if line.startswith("    ")]
    assert printed.splitlines() == want
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hover.csv", "hover.json", "hover.npz", "hover.parquet"]


def test_the_doc_lists_every_column_name_the_code_writes(simulated):
    text = DOC.read_text(encoding="utf-8")
    for name in ("`t [s]`", "`x [m]`", "`qx`", "`vx_b [m/s]`", "`wx_b [rad/s]`", "`<joint> [rad]`",
                 "`<joint>_rate [rad/s]`", "`omega_<rotor> [rad/s]`", "`tau_<joint> [N·m]`",
                 "`qdd_<joint> [rad/s²]`", "`u_<motor> [V]`", "`omega_<rotor>_slope [rad/s²]`"):
        assert name in text, name
    assert f'`format_version = "MAJOR.MINOR"`' in text and f'`"{FORMAT_VERSION}"`' in text


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_simulate_replays_a_trajectory_file_of_any_format(tmp_path, capsys, fmt):
    npz = tmp_path / "run.npz"
    assert main(["simulate", "phantom2", "--rotors", "lumped", "--duration", "0.05", "--npz", str(npz)]) == 0
    other = FORMATS[fmt][0](Trajectory.from_npz(npz), tmp_path / f"run.{fmt}")
    capsys.readouterr()
    assert main(["simulate", "--plan", str(other), "--dt", "0.01"]) == 0
    out = capsys.readouterr().out
    assert re.search(rf"^plan file +{re.escape(str(other))}$", out, flags=re.M)
    dp = float(re.search(r"^plan end \|dp\| +(\S+)", out, flags=re.M).group(1))
    assert dp < 1e-12  # the same run, replayed from the other container


def test_an_unknown_trajectory_suffix_is_one_line(tmp_path, capsys):
    (tmp_path / "run.txt").write_text(SECRET)
    assert main(["simulate", "--plan", str(tmp_path / "run.txt")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown trajectory file type '.txt'" in err and "SECRET" not in err
