"""Background compilation of stage code (optimal_control.compiled, Planner's default for plants
with joints or wings): the first planner runs interpreted while a detached process compiles, one
compile at a time, and a later planner loads the cached code; the plans agree."""
from __future__ import annotations

import time

import casadi as ca
import numpy as np
import pytest

from optimal_control import compiled as cc


def _wait_for(path, timeout=120.0):
    t0 = time.monotonic()
    while not path.exists():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"{path} not written within {timeout} s")
        time.sleep(0.2)


def test_background_compile_then_cached(tmp_path, monkeypatch, capfd):
    monkeypatch.setenv("MAVPIN_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("bgtest_f", [x], [ca.sin(x) * ca.dot(x, x)])
    with pytest.raises(cc.CompilePending) as first:
        cc.compile_object([f], "bgtest", ("-O1",), background=True)
    err = capfd.readouterr().err
    assert "in the background" in err and str(tmp_path) in err and "log" in err
    with pytest.raises(cc.CompilePending, match="being compiled in the background"):  # no second compile
        cc.compile_object([f], "bgtest", ("-O1",), background=True)
    assert "compiling" not in capfd.readouterr().err
    objs = list(tmp_path.glob("bgtest_*.lock"))
    assert len(objs) == 1
    so = objs[0].with_suffix(".so")
    _wait_for(so)
    t0 = time.monotonic()
    while objs[0].exists() and time.monotonic() - t0 < 30:  # the lock goes when the job is done
        time.sleep(0.1)
    obj, ext = cc.compile_object([f], "bgtest", ("-O1",), background=True)  # now cached: no raise
    assert obj.exists() and not objs[0].exists() and not obj.with_suffix(".c").exists()
    v = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.array(ext["bgtest_f"](v)).ravel(), np.sin(v) * v.dot(v), rtol=1e-14)


def test_planner_default_for_jointed_plants(monkeypatch):
    """Default policy: ``"background"`` for a plant with joints, ``"cached"`` with
    MAVPIN_OCP_BACKGROUND=0 (the test session's setting: interpreted unless the code is cached,
    never a compile), the same for a rigid plant (a fresh install's first plan answers at once)."""
    from optimal_control.plant import load_plant
    from optimal_control.solve import Planner

    plant = load_plant("tiltrotor")
    monkeypatch.setenv("MAVPIN_OCP_BACKGROUND", "0")
    p = Planner(plant, 4)
    assert p.transcription.compiled == "cached"
    assert p.transcription.compile_status.startswith("interpreted (the stage code ms1cay5_tiltrotor is not in")
    assert cc.background_allowed() is False
    from optimal_control.solve import default_compile_policy

    assert default_compile_policy(plant) == "cached"
    monkeypatch.setenv("MAVPIN_OCP_BACKGROUND", "1")
    assert cc.background_allowed() is True and default_compile_policy(plant) == "background"
    assert default_compile_policy(load_plant("phantom2")) == "background"
    monkeypatch.setenv("MAVPIN_OCP_COMPILE", "1")
    assert default_compile_policy(plant) is True
    monkeypatch.setenv("MAVPIN_OCP_INTERPRETED", "1")
    assert default_compile_policy(plant) is False


def test_code_too_large_is_not_compiled_in_the_background(tmp_path, monkeypatch):
    monkeypatch.setenv("MAVPIN_CACHE", str(tmp_path))
    monkeypatch.setattr(cc, "MAX_BACKGROUND_INSTRUCTIONS", 10)
    x = ca.SX.sym("x", 3)
    f = ca.Function("bgbig_f", [x], [ca.sin(x) * ca.dot(x, x) + ca.cos(x)])
    assert f.n_instructions() > 10
    with pytest.raises(cc.CompilerUnavailable, match=r"too large to compile in the background") as exc:
        cc.compile_object([f], "bgbig", ("-O1",), background=True)
    assert not isinstance(exc.value, cc.CompilePending)
    assert not list(tmp_path.glob("bgbig_*"))  # nothing started, nothing written


def test_concurrent_compiles_of_the_same_code_compile_it_once(tmp_path, monkeypatch, capfd):
    """Two planners (here threads) asking for the same uncached code at once: one compiles, the
    other waits on the file lock and loads the result."""
    import threading

    monkeypatch.setenv("MAVPIN_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 2)
    f = ca.Function("lockt_f", [x], [ca.exp(x) * x[0]])
    out = []
    threads = [threading.Thread(target=lambda: out.append(cc.compile_object([f], "lockt", ("-O1",))))
               for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(out) == 2 and out[0][0] == out[1][0] and out[0][0].exists()
    assert capfd.readouterr().err.count("compiling the stage code lockt") == 1
    v = np.array([0.5, -0.25])
    assert np.allclose(np.array(out[1][1]["lockt_f"](v)).ravel(), np.exp(v) * v[0], rtol=1e-14)


def _cli(args, env_extra, cwd):
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="Agg", **env_extra)
    return subprocess.run([sys.executable, "-m", "mavpin.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


def _stop_background_compiles(folder):
    import os
    import signal

    for lock in folder.glob("*.lock"):
        try:
            os.killpg(int(lock.read_text().strip()), signal.SIGKILL)  # the job's own session
        except (OSError, ValueError):
            pass


def test_a_fresh_install_plans_phantom2_at_once_and_compiles_in_the_background(tmp_path):
    """Empty cache, the user's defaults (background compiles on): the first ``mavpin plan
    phantom2`` returns a verified plan from interpreted functions and leaves one low-priority
    compile running for later plans (its speed is benchmarks/bench_first_plan.py's)."""
    import json

    cache = tmp_path / "cache"
    try:
        p = _cli(["plan", "phantom2", "--intervals", "20", "--json"], {"MAVPIN_CACHE": str(cache),
                                                                        "MAVPIN_OCP_BACKGROUND": "1"}, tmp_path)
        assert p.returncode == 0, p.stderr
        out = json.loads(p.stdout)
        assert out["success"] and out["replay"]["position_error_m"] <= 1e-3
        assert "in the background" in p.stderr and "this plan uses interpreted functions" in p.stderr
        running, done = list(cache.glob("ms1cay5_phantom2_*.lock")), list(cache.glob("ms1cay5_phantom2_*.so"))
        assert len(running) + len(done) == 1  # one compile, still running or done
    finally:
        _stop_background_compiles(cache)


def test_an_unwritable_cache_still_plans_and_says_why(tmp_path):
    import json

    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    p = _cli(["plan", "phantom2", "--intervals", "20", "--json"], {"MAVPIN_CACHE": str(blocker / "cache"),
                                                                    "MAVPIN_OCP_BACKGROUND": "1"}, tmp_path)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["success"]
    assert "cannot be written" in p.stderr and "MAVPIN_CACHE" in p.stderr
    assert p.stderr.count("cannot be written") == 1  # said once
    assert "Traceback" not in p.stderr
