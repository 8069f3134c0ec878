"""Compile small CasADi functions to C once, and keep the shared library in a disk cache.

The fast planners evaluate per-stage functions (a shooting step, its Jacobian, the Hessian of
its Lagrangian) ``N`` times per iteration. CasADi's SX virtual machine runs them about ten
times slower than compiled C, and compiling a whole NLP is far too slow (its C file grows with
``N``), so only the stage functions are compiled: their code does not depend on ``N``.

:func:`compile_functions` generates one C file for a list of functions, names the library by
the SHA-256 of that source, compiles it with the system C compiler (``$CC`` or ``gcc``,
``-O1``) into the cache directory (``$MAVPIN_CACHE`` or ``~/.cache/mavpin/ocp``) unless it is
already there, and returns the loaded ``casadi.external`` functions. When no compiler works
it returns the original (interpreted) functions and says so in :data:`last_status`.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

last_status = ""  # human-readable outcome of the latest compile_functions call


def cache_dir() -> Path:
    """Directory of compiled libraries (``$MAVPIN_CACHE`` or ``~/.cache/mavpin/ocp``)."""
    d = os.environ.get("MAVPIN_CACHE")
    path = Path(d) if d else Path.home() / ".cache" / "mavpin" / "ocp"
    path.mkdir(parents=True, exist_ok=True)
    return path


def compile_functions(functions: list[ca.Function], label: str, flags=("-O1",)) -> dict[str, ca.Function]:
    """Compiled versions of ``functions`` (keyed by function name); see module docstring."""
    global last_status
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{label}.c"
        cg = ca.CodeGenerator(cname, {"with_header": False})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        source = Path(tmp, cname).read_bytes()
        digest = hashlib.sha256(source + " ".join(flags).encode()).hexdigest()[:16]
        lib = cache_dir() / f"{label}_{digest}.so"
        if not lib.exists():
            cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
            if cc is None:
                last_status = "no C compiler found: stage functions run interpreted"
                return {f.name(): f for f in functions}
            part = lib.with_suffix(f".{os.getpid()}.tmp")
            cmd = [cc, *flags, "-fPIC", "-shared", str(Path(tmp, cname)), "-o", str(part)]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                last_status = f"compilation failed ({proc.stderr.strip()[:200]}): stage functions run interpreted"
                return {f.name(): f for f in functions}
            os.replace(part, lib)  # atomic: concurrent processes never load a partial file
            last_status = f"compiled {lib.name}"
        else:
            last_status = f"loaded cached {lib.name}"
    return {f.name(): ca.external(f.name(), str(lib)) for f in functions}
