"""mavpin sweep without a cluster: specs and their errors, paths into the vehicle text, safe
expressions, variants through the real loader (bad ones are rows), designs, resume, the figure.
The Dask tests are in tests/test_sweep_dask.py."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from optimal_control.sweep import (AddressError, BaseVehicle, SpecError, StoreError, load_spec, parse_path,
                                   read_rows, run_sweep)
from optimal_control.sweep import expressions

HEXA = """vehicle = "hexarotor"
[design]
kind = "grid"
[[parameter]]
name = "mass"
unit = "kg"
values = [1.2, 1.5, -1.0]
path = "link.base_link.inertial.mass"
[[parameter]]
name = "kt"
values = [8e-6, 1e-5]
set = [ { path = "rotor.rotor1.k_thrust", value = "kt" }, { path = "rotor.rotor2.k_thrust", value = "kt * 1.0" } ]
[tasks]
hover = true
allocation = true
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_serial_sweep_rows_bad_variant_and_resume(tmp_path):
    spec = write(tmp_path, HEXA)
    r = run_sweep(spec, serial=True, progress=False, figure=False)
    assert (r.total, r.written, r.skipped) == (6, 6, 0)
    t = read_rows(tmp_path / "s.sweep").to_pylist()
    assert sorted(x["index"] for x in t) == list(range(6))
    by = {(x["param.mass"], x["param.kt"]): x for x in t}
    bad = by[(-1.0, 8e-6)]  # a negative mass: refused by the loader, a row with its error
    assert bad["status"] == "error" and "must be positive" in bad["load.error"]
    assert bad["hover.status"] == "skipped" and bad["hover.power_W"] is None
    good = by[(1.5, 8e-6)]
    assert good["status"] == "ok" and good["load.mass_kg"] == pytest.approx(1.5 + 6 * 0.005)
    assert good["hover.feasible"] and good["allocation.rank"] == 4 and good["allocation.sigma_min"] == 0.0
    # a heavier body needs more hover power; the variant file is in the results folder and loads
    assert by[(1.2, 8e-6)]["hover.power_W"] < good["hover.power_W"]
    assert (tmp_path / "s.sweep" / good["vehicle_file"]).is_file()
    import mavpin

    v = mavpin.load_vehicle(tmp_path / "s.sweep" / good["vehicle_file"])
    assert v.rotors[0].k_thrust[0] == 8e-6 and v.rotors[2].k_thrust[0] == 8.54858e-06
    # the spec travels with the rows
    md = pq.read_schema(next((tmp_path / "s.sweep" / "rows").glob("part-*.parquet"))).metadata
    assert md[b"mavpin.sweep.spec"].decode() == HEXA
    # rerun: nothing to do; a changed spec is refused for this folder
    r2 = run_sweep(spec, serial=True, progress=False, figure=False)
    assert (r2.skipped, r2.written) == (6, 0)
    write(tmp_path, HEXA.replace("1.2, 1.5", "1.3, 1.5"))
    with pytest.raises(StoreError, match="another spec"):
        run_sweep(spec, serial=True, progress=False)
    r3 = run_sweep(spec, serial=True, progress=False, fresh=True, figure=False)
    assert r3.written == 6 and len(read_rows(tmp_path / "s.sweep")) == 6


def test_figure_is_written(tmp_path):
    spec = write(tmp_path, HEXA.replace(", -1.0", ""))
    r = run_sweep(spec, serial=True, progress=False)
    assert r.figure is not None and r.figure.stat().st_size > 10_000
    lhs = write(tmp_path, """vehicle = "hexarotor"
[design]
kind = "lhs"
samples = 5
[[parameter]]
name = "mass"
low = 1.0
high = 2.0
path = "link.base_link.inertial.mass"
[[parameter]]
name = "g"
low = 9.0
high = 10.0
path = "vehicle.gravity"
[tasks]
allocation = false
""", "lhs.toml")
    r = run_sweep(lhs, serial=True, progress=False)
    assert r.figure == tmp_path / "lhs.sweep" / "summary.png" and r.figure.stat().st_size > 10_000
    out = tmp_path / "a_file"
    out.write_text("x")
    cp = run_cli(["sweep", str(lhs), "--out", str(out), "--serial"])
    assert cp.returncode == 2 and cp.stderr.count("\n") == 1 and "a_file" in cp.stderr


def test_sidecar_variant_and_trim(tmp_path):
    spec = write(tmp_path, """vehicle = "iris"
[[parameter]]
name = "kt"
values = [5.84e-6, 7e-6]
set = [ { path = "rotor.rotor_0.k_thrust", value = "kt" }, { path = "link.iris__base_link.inertial.mass", value = "1.5" } ]
[tasks]
allocation = false
trim = [3.0]
""")
    r = run_sweep(spec, serial=True, progress=False, figure=False)
    rows = read_rows(tmp_path / "s.sweep").to_pylist()
    assert r.counts["ok"] + r.counts["not_achieved"] == 2
    assert all(x["vehicle_file"].endswith(".toml") for x in rows)
    assert "allocation.status" not in read_rows(tmp_path / "s.sweep").column_names
    assert all(x["trim@3.status"] in ("ok", "not_achieved") and x["trim@3.time_s"] > 0 for x in rows)
    assert all(x["load.mass_kg"] > 1.5 for x in rows)
    side = (tmp_path / "s.sweep" / rows[0]["vehicle_file"]).read_text()
    assert f'urdf = "{rows[0]["variant"]}.urdf"' in side


def test_paths_resolve_or_say_what_exists():
    b = BaseVehicle.load("hexarotor")
    b.check(parse_path("rotor.rotor1.xyz[0]"))  # a joint rotor: its joint's origin
    b.check(parse_path("joint.rotor2_joint.axis.xyz[2]"))
    b.check(parse_path("vehicle.gravity"))
    urdf, side = b.variant([(parse_path("rotor.rotor1.xyz[0]"), 0.5), (parse_path("vehicle.air_density"), 1.0)])
    assert side is None and 'xyz="0.5 0.1075 0.037"' in urdf and 'air_density="1.0"' in urdf
    for path, words in (("rotor.nope.k_thrust", "'rotor1', 'rotor2'"), ("link.base_link.inertial.nope", "'mass'"),
                        ("joint.rotor1_joint.origin.xyz[3]", "indices 0-2"), ("wheel.x.y", "a path starts with"),
                        ("link.base_link", "link.NAME.ATTRIBUTE"), ("link..x", "KIND.NAME")):
        with pytest.raises(AddressError, match=words.replace("[", r"\[").replace("(", r"\(")):
            b.check(parse_path(path))


def test_expressions_are_arithmetic_only():
    t = expressions.parse("arm * cos(radians(30)) + 2 ** 2", ["arm"])
    assert expressions.evaluate(t, {"arm": 1.0}) == pytest.approx(math.cos(math.pi / 6) + 4)
    for bad in ("__import__('os')", "arm.real", "[1][0]", "lambda: 1", "'a'", "arm if 1 else 2", "open(1)",
                "x + 1", "1" * 600):
        with pytest.raises(expressions.ExpressionError):
            expressions.parse(bad, ["arm"])
    with pytest.raises(expressions.ExpressionError, match="cannot be evaluated"):
        expressions.evaluate(expressions.parse("1 / (arm - 1)", ["arm"]), {"arm": 1.0})
    with pytest.raises(expressions.ExpressionError, match="too large"):
        expressions.evaluate(expressions.parse("2 ** 9999", []), {})


def test_random_and_lhs_designs_are_seeded_and_stratified(tmp_path):
    text = """vehicle = "phantom2"
[design]
kind = "{kind}"
samples = 20
seed = 7
[[parameter]]
name = "m"
low = 1.0
high = 2.0
path = "link.base_link.inertial.mass"
[[parameter]]
name = "g"
low = 9.0
high = 10.0
path = "vehicle.gravity"
"""
    for kind in ("random", "lhs"):
        a = load_spec(write(tmp_path, text.format(kind=kind))).points()
        b = load_spec(write(tmp_path, text.format(kind=kind))).points()
        assert a == b and len(a) == 20
        m = np.array([p["m"] for p in a])
        assert np.all((m >= 1) & (m <= 2))
        if kind == "lhs":  # one sample in each of the 20 strata of every parameter
            assert sorted(np.floor((m - 1) * 20).astype(int)) == list(range(20))
            g = np.array([p["g"] for p in a])
            assert sorted(np.floor((g - 9) * 20).astype(int)) == list(range(20))


BAD_SPECS = [
    ('vehicle = 3', "vehicle = 3: give the base vehicle"),
    ('vehicle = "phantom2"\nfoo = 1', "foo: unknown key"),
    ('vehicle = "phantom2"\n[design]\nkind = "sobol"', "design.kind = 'sobol': choose one of grid, random, lhs"),
    ('vehicle = "phantom2"\n[design]\nkind = "lhs"', "design.samples: a lhs design needs samples"),
    ('vehicle = "phantom2"\n[[parameter]]\nname = "m"\nvalues = [1]\npath = "link.nope.inertial.mass"',
     "parameter[0].set[0].path = 'link.nope.inertial.mass': phantom2.urdf has no <link name='nope'>"),
    ('vehicle = "phantom2"\n[[parameter]]\nname = "m"\nvalues = [1]\nset = [{path = "vehicle.gravity", value = "m + q"}]',
     "unknown name 'q'"),
    ('vehicle = "phantom2"\n[[parameter]]\nname = "m"\nvalues = ["a"]\npath = "vehicle.gravity"',
     "parameter[0].values = 'a': must be a finite number"),
    ('vehicle = "phantom2"\n[[parameter]]\nname = "m"\nlow = 1\nhigh = 2\ncount = 400000\npath = "vehicle.gravity"',
     "count = 400000: must be between 1 and 10000"),
    ('vehicle = "phantom2"\n' + "".join(f'[[parameter]]\nname = "p{i}"\nvalues = [1,2,3,4,5,6,7,8,9,10]\npath = "vehicle.gravity"\n'
                                       for i in range(6)), "the grid has 1000000 variants; a sweep has at most 100000"),
    ('vehicle = "phantom2"\n[tasks]\nfly = true', "tasks.fly: write each closed-loop flight as a [[tasks.fly]] table"),
    ('vehicle = "phantom2"\n[[tasks.fly]]\nduration = 2', "tasks.fly[0].to: give the target"),
    ('vehicle = "phantom2"\n[[tasks.fly]]\nto = [1, 0, 0]\nnpz = "a.npz"', "tasks.fly[0].npz: not a flight task option"),
    ('vehicle = "phantom2"\n[[tasks.fly]]\nto = [1, 0, 0]\nmass_error = -2', "tasks.fly[0]: --mass-error -2: must be > -1"),
    ('vehicle = "phantom2"\n[[tasks.fly]]\nto = [1, 0, 0]\nduration = 1000', "tasks.fly[0].duration = 1000.0: at most 120 s"),
    ('vehicle = "phantom2"\n[[tasks.plan]]\nname = "a"\n[[tasks.fly]]\nname = "a"\nto = [1, 0, 0]',
     "tasks.fly[0].name = 'a': each plan and flight has its own name"),
    ('vehicle = "phantom2"\n[tasks]\ntrim = [-1]', "tasks.trim = -1: must be between 0 and 100"),
    ('vehicle = "phantom2"\n[[tasks.plan]]\nyaw = "x"', "tasks.plan[0]: not a valid mavpin plan option set"),
    ('vehicle = "phantom2"\n[[tasks.plan]]\nplot = "a.png"', "tasks.plan[0].plot: not a plan task option"),
    ('vehicle = "phantom2"\n[[tasks.plan]]\nintervals = 1', "tasks.plan[0].intervals = 1: must be between 2 and 2000"),
    ('vehicle = "phantom2"\n[[tasks.plan]]\ncompiled = "yes"', "tasks.plan[0].compiled = 'yes'"),
    ('vehicle = [', "not valid TOML"),
]


@pytest.mark.parametrize("text,message", BAD_SPECS)
def test_bad_specs_one_clear_error(tmp_path, text, message):
    with pytest.raises(SpecError) as e:
        load_spec(write(tmp_path, text))
    assert str(e.value).startswith("s.toml") and message in str(e.value) and "\n" not in str(e.value)


def run_cli(args, keep=None):
    """``mavpin ARGS`` in this process: exit code, stdout, stderr (``keep`` receives stdout first)."""
    import contextlib
    import io

    from mavpin.cli import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(args)
    finally:
        if keep is not None:
            keep.append(out.getvalue())
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def test_spec_size_bound_and_cli_errors(tmp_path):
    big = write(tmp_path, "vehicle = \"phantom2\"\n#" + "x" * 300_000, "big.toml")
    with pytest.raises(SpecError, match="at most 262144 bytes"):
        load_spec(big)
    secret = "SECRET-CONTENT-123"
    p = write(tmp_path, f'vehicle = "phantom2"\n[design]\nkind = "nope{secret}"\n')
    cp = run_cli(["sweep", str(p)])
    assert cp.returncode == 2 and cp.stdout == ""
    assert cp.stderr.count("\n") == 1 and "Traceback" not in cp.stderr
    assert cp.stderr.startswith("mavpin sweep: error: s.toml: design.kind = 'nope") and "choose one of" in cp.stderr
    with pytest.raises(SystemExit):
        run_cli(["sweep", "--help"], out := [])
    help_ = out[0]
    assert "[W]" in help_ and "[m/s]" in help_ and "[rad]" in help_


def test_plan_task_options_become_plan_arguments(tmp_path):
    spec = load_spec(write(tmp_path, """vehicle = "phantom2"
[tasks]
[[tasks.plan]]
name = "hop"
to = [2.0, 1, 1]
yaw = 45
intervals = 20
duration = 3
free = ["yaw"]
bound = [["end", "z", "0.5", "none"]]
compiled = "cached"
""".replace('free = ["yaw"]\n', "")))
    (p,) = spec.tasks.plans
    assert p.name == "hop" and p.compiled == "cached"
    assert p.argv == ("--to", "2.0", "1", "1", "--yaw", "45", "--intervals", "20", "--duration", "3",
                      "--bound", "end", "z", "0.5", "none")
    assert spec.tasks.names() == ["load", "hover", "allocation", "hop"]


def test_fly_tasks_fly_each_variant_closed_loop(tmp_path):
    """[[tasks.fly]]: mavpin fly's SE(3) controller flies each variant to the target through a
    gust, with a mass error (the plant heavier than the controller's model); the rows carry the
    tracking figures, the trajectory is stored beside them; both variants settle at the target
    and the heavier one spends more electrical energy."""
    spec = load_spec(write(tmp_path, """vehicle = "phantom2"
[[parameter]]
name = "mass"
unit = "kg"
values = [0.96, 1.1]
path = "link.base_link.inertial.mass"
[tasks]
hover = false
allocation = false
[[tasks.fly]]
name = "hop"
to = [1.0, 0.0, 0.5]
duration = 6
dt = 0.002
rate = 100
gust = [2.0, 0.0, 0.0, 0.5, 1.0]
mass_error = 0.1
"""))
    (f,) = spec.tasks.flights
    assert f.argv == ("--to", "1.0", "0.0", "0.5", "--duration", "6", "--dt", "0.002", "--rate", "100",
                      "--gust", "2.0", "0.0", "0.0", "0.5", "1.0", "--mass-error", "0.1")
    assert spec.tasks.names() == ["load", "hop"]
    r = run_sweep(spec, out=tmp_path / "out", serial=True, progress=False, figure=False)
    rows = r.rows().to_pylist()
    assert [row["hop.status"] for row in rows] == ["ok", "ok"], [row["hop.error"] for row in rows]
    for row in rows:
        assert row["hop.success"] and row["hop.controller"] == "se3"
        # the step starts 1.118 m from the target (the largest error) and settles within 6 s, up to
        # the few-cm offset a 10 % mass error leaves (the SE(3) law has no integral action)
        assert 0.0 <= row["hop.final_position_error_m"] < 0.05 and abs(row["hop.max_position_error_m"] - 1.118) < 0.01
        assert row["hop.rms_position_error_m"] < row["hop.max_position_error_m"]
        assert 0.0 <= row["hop.saturation_fraction"] < 0.5
    assert rows[1]["hop.electrical_energy_J"] > 1.05 * rows[0]["hop.electrical_energy_J"] > 0
    assert len(list((tmp_path / "out").rglob("*hop*"))) == 2  # one stored trajectory per variant


def test_a_value_the_expression_cannot_give_is_a_row(tmp_path):
    spec = write(tmp_path, """vehicle = "phantom2"
[[parameter]]
name = "m"
values = [1.0, 1.5]
set = [ { path = "link.base_link.inertial.mass", value = "m + 0 / (m - 1.5)" } ]
[tasks]
hover = false
allocation = false
""")
    r = run_sweep(spec, serial=True, progress=False, figure=False)
    rows = {x["param.m"]: x for x in read_rows(tmp_path / "s.sweep").to_pylist()}
    assert r.written == 2 and rows[1.0]["status"] == "ok"
    assert rows[1.5]["status"] == "error" and "cannot be evaluated" in rows[1.5]["error"]
    assert rows[1.5]["load.status"] == "error"


def test_bad_scheduler_address_is_one_line(tmp_path):
    spec = write(tmp_path, 'vehicle = "phantom2"\n')
    for cmd in (["sweep", str(spec), "--scheduler", "nonsense"], ["plan", "--starts", "2", "--scheduler", "tcp://x"]):
        cp = run_cli(cmd)
        assert cp.returncode == 2 and cp.stderr.count("\n") == 1 and "give tcp://HOST:PORT" in cp.stderr, cp.stderr


def test_bundled_example_is_the_documented_spec(tmp_path, monkeypatch):
    import re

    from optimal_control.sweep.spec import EXAMPLES, examples

    doc = (Path(__file__).resolve().parents[1] / "docs" / "sweep.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"```toml\n(.*?)```", doc, flags=re.S) if b.startswith("# file: hexa_arm_tilt.toml"))
    assert (EXAMPLES / "hexa_arm_tilt.toml").read_text(encoding="utf-8") == block
    assert "hexa_arm_tilt" in examples()
    monkeypatch.chdir(tmp_path)
    spec = load_spec("hexa_arm_tilt")  # a bundled name: its results go to the current folder
    assert spec.out == tmp_path / "hexa_arm_tilt.sweep" and len(spec.points()) == 9
