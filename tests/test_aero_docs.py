"""The example of docs/aerodynamics.md runs and says something true."""
from __future__ import annotations

import re
from pathlib import Path

from doc_examples import run_single_example

DOC = Path(__file__).resolve().parents[1] / "docs" / "aerodynamics.md"


def test_aerodynamics_doc_example_runs():
    printed = run_single_example(DOC)
    m = re.fullmatch(r"wing lift (\S+) N, vertical acceleration (\S+) m/s²\n", printed)
    assert m, printed
    lift, az = float(m.group(1)), float(m.group(2))
    assert lift > 1.0  # 15 m/s against a 3 m/s headwind: the wings lift
    assert az > -9.81  # ...and carry part of the weight (rotors are idle)


def test_doc_names_existing_modules():
    text = DOC.read_text(encoding="utf-8")
    root = DOC.parents[1]
    for path in re.findall(r"`(mavpin/[\w/]+\.(?:py|csv))`", text):
        assert (root / path).is_file(), path
