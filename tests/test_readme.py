"""Every command and code example of the README runs (small sizes), in a scratch folder.

The README's ``xml`` block is written to ``my_quad.urdf``; its ``python`` blocks are executed;
each ``mavpin ...`` line of its ``bash`` blocks is run as a subprocess and must exit 0.
Commands whose full size is long get a small-size option appended (listed in SMALL).
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

# long reproductions run at small sizes here; the README shows the full command
SMALL = {
    "mavpin reproduce": ["--guesses", "2", "--cases", "9", "--intervals", "20"],
}


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def _mavpin_commands():
    cmds = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            for part in line.split("#")[0].split("&&"):
                part = part.strip()
                if part.startswith("mavpin "):
                    cmds.append(part)
    return cmds


def _env():
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    return env


def test_readme_starts_with_install_and_test_commands():
    first = _blocks("bash")[:2]
    assert "pip install" in first[0] and "mavpin plan phantom2" in first[0]
    assert first[1].strip() == "python -m pytest -q"
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install -e ".[test]"' in ci and "mavpin plan phantom2" in ci and "python -m pytest -q" in ci


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    (d / "my_quad.urdf").write_text(_blocks("xml")[0])
    return d


@pytest.mark.parametrize("cmd", _mavpin_commands())
def test_readme_command_runs(cmd, scratch):
    args = cmd.split()
    for prefix, extra in SMALL.items():
        if cmd.startswith(prefix):
            args += extra
    exe = [sys.executable, "-m", "mavpin.cli"] + args[1:]
    p = subprocess.run(exe, cwd=scratch, env=_env(), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"{cmd}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    assert p.stdout.strip(), f"{cmd} printed nothing"


def test_readme_python_examples_run(scratch, monkeypatch):
    monkeypatch.chdir(scratch)
    for code in _blocks("python"):
        ns = {}
        exec(compile(code, "README.md", "exec"), ns)
    # the example's claim: body acceleration is zero at hover
    import numpy as np

    assert np.abs(ns["a"][:6]).max() < 1e-9
