"""The example of docs/aerodynamics.md runs and says something true."""
from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "aerodynamics.md"


def test_aerodynamics_doc_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 1
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], str(DOC), "exec"), {})
    m = re.fullmatch(r"wing lift (\S+) N, vertical acceleration (\S+) m/s²\n", out.getvalue())
    assert m, out.getvalue()
    lift, az = float(m.group(1)), float(m.group(2))
    assert lift > 1.0  # 15 m/s against a 3 m/s headwind: the wings lift
    assert az > -9.81  # ...and carry part of the weight (rotors are idle)


def test_doc_names_existing_modules():
    text = DOC.read_text(encoding="utf-8")
    root = DOC.parents[1]
    for path in re.findall(r"`(mavpin/[\w/]+\.(?:py|csv))`", text):
        assert (root / path).is_file(), path
