"""Test-session settings that keep the suite hermetic.

Every cache a test can write goes to a temporary folder made for this session, so a run
neither reads files left by an earlier run nor writes into the user's home:

* ``MAVPIN_CACHE``: the compiled optimal-control stage code (:mod:`optimal_control.compiled`);
  compiled once per test run and shared by the tests, the pytest-xdist worker processes (a
  folder beside theirs, in the run's own temporary directory) and the subprocesses they start,
  which inherit the environment;
* ``MPLCONFIGDIR``: matplotlib's font cache; ``MPLBACKEND=Agg``: no display;
* ``MAVPIN_OCP_CFLAGS=-O0``: the tests compile the stage code with ``-O0``, about
  9x faster to build than the default ``-O1`` (phantom2: 12 s against 106 s on the 2-core VM) and
  the same C source, so every compiled code path is exercised; ``.ci/run``'s own
  ``mavpin plan phantom2`` builds the default ``-O1`` code; ``MAVPIN_SIM_CFLAGS=-O0`` likewise for
  the compiled simulation step (:mod:`mavpin.compiled_step`, ``mavpin simulate``'s default engine
  where it applies);
* ``MAVPIN_OCP_BACKGROUND=0``: planners of vehicles with joints or wings stay interpreted instead
  of starting background compiles of their stage code (minutes of gcc each, which would compete
  with the tests for the CPUs; tests/test_ocp_background.py tests that path on small code).

The hypothesis fuzz tests run derandomized with no example database (their own settings).
"""
from __future__ import annotations

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def hermetic_caches(tmp_path_factory):
    saved = {k: os.environ.get(k) for k in ("MAVPIN_CACHE", "MPLCONFIGDIR", "MPLBACKEND", "MAVPIN_OCP_BACKGROUND",
                                            "MAVPIN_OCP_CFLAGS", "MAVPIN_SIM_CFLAGS")}
    os.environ["MAVPIN_OCP_BACKGROUND"] = "0"
    os.environ["MAVPIN_OCP_CFLAGS"] = "-O0"
    os.environ["MAVPIN_SIM_CFLAGS"] = "-O0"
    # one compile cache for all test processes of this run (pytest-xdist workers share the base
    # temporary folder's parent; compile_object locks each file, so none is compiled twice)
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    cache = shared / "mavpin-cache-shared"
    cache.mkdir(exist_ok=True)
    os.environ["MAVPIN_CACHE"] = str(cache)
    os.environ["MPLCONFIGDIR"] = str(tmp_path_factory.mktemp("matplotlib"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    yield
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
