"""The suite writes no cache outside its own temporary folders (see ``tests/conftest.py``)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def _run_temp(tmp_path_factory):
    """This test run's temporary folder: the session's, or with pytest-xdist the folder of all
    its workers (they share the compile cache there, tests/conftest.py)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def test_compile_cache_is_a_session_temporary_folder(tmp_path_factory):
    from optimal_control.compiled import cache_dir, write_dir

    base = _run_temp(tmp_path_factory)
    d = cache_dir()
    assert d.is_relative_to(base), f"compile cache {d} is outside the test session's {base}"
    assert not d.is_relative_to(Path.home() / ".cache"), d
    assert write_dir() == d


def test_subprocesses_inherit_the_temporary_caches(tmp_path_factory):
    code = "from optimal_control.compiled import cache_dir; import os; print(cache_dir()); print(os.environ['MPLCONFIGDIR'])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    base = _run_temp(tmp_path_factory)
    lines = out.stdout.split()
    assert len(lines) == 2 and all(Path(x).is_relative_to(base) for x in lines), out.stdout
