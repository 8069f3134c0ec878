"""Running the Python example of a documentation page (tests of the docs)."""
from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path


def python_blocks(text: str) -> list[str]:
    """The fenced ```python blocks of a Markdown text, in order."""
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def run_single_example(doc: Path) -> str:
    """Execute the one ```python block of ``doc`` (asserted to be the only one) in a fresh
    namespace and return what it printed."""
    blocks = python_blocks(doc.read_text(encoding="utf-8"))
    assert len(blocks) == 1, f"{doc.name}: expected one python example, found {len(blocks)}"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], str(doc), "exec"), {})
    return out.getvalue()
