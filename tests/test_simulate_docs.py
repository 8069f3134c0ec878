"""Every command and the Python example of docs/simulation.md run (examples are tests)."""
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "simulation.md"


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", DOC.read_text(), flags=re.S)


COMMANDS = [line for b in _blocks("sh") for line in b.splitlines() if line.startswith("mavpin ")]


def test_doc_has_examples():
    assert len(COMMANDS) >= 5 and _blocks("python")


@pytest.mark.parametrize("cmd", COMMANDS)
def test_doc_command_runs(cmd, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    args = shlex.split(cmd)[1:]
    out = subprocess.run([sys.executable, "-m", "mavpin.cli", *args], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip()
    for flag in ("--csv", "--plot"):
        if flag in args:
            assert (tmp_path / args[args.index(flag) + 1]).stat().st_size > 0


def test_doc_python_example_runs():
    ns = {}
    exec(compile(_blocks("python")[0], str(DOC), "exec"), ns)
    assert ns["res"].success and ns["tr"].feasible
    assert ns["res"].path_error(ns["tr"].velocity_world()).max() < 1e-7
