"""The Python examples of docs/optimal-control.md and the package docstring run and hold."""
import doctest
import re
from pathlib import Path

import optimal_control

DOC = (Path(__file__).resolve().parents[1] / "docs" / "optimal-control.md").read_text(encoding="utf-8")


def test_optimal_control_doc_examples_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOC, flags=re.S)
    assert len(blocks) >= 2
    for code in blocks:
        exec(compile(code, "docs/optimal-control.md", "exec"), {})
    out = capsys.readouterr().out
    assert "SUCCESS" in out and "allocation rank" in out


def test_package_docstring_example():
    failures, tried = doctest.testmod(optimal_control, verbose=False)
    assert tried >= 4 and failures == 0
