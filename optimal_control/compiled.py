"""Compile CasADi functions to C once, and keep the results in a disk cache.

The fast planners need two kinds of compiled code:

* **stage functions** (a shooting step, its Jacobian, the Hessian of its Lagrangian): large, but
  their code does not depend on the number of intervals ``N``. :func:`compile_object` compiles
  them once into an object file (and a shared library, so that they can be called as
  ``casadi.external`` functions while the NLP is being built);
* **the NLP oracle** (every function the solver calls: objective, constraints, gradient,
  Jacobian, Hessian of the Lagrangian): small C that loops over the stages and calls the stage
  functions. :func:`link_library` generates it for one ``N`` and links it with the stage object
  into one shared library in well under a second; the solver is then created from that library
  (``casadi.nlpsol(name, solver, library)``) and never enters CasADi's virtual machine.

Each file is named by the SHA-256 of its source and compiler flags (with ``-march=native``, also
of the CPU model) and written atomically into the cache directory (``$MAVPIN_CACHE`` or
``~/.cache/mavpin/ocp``). The compiler is ``$CC`` or ``gcc``/``cc``; when none works,
:class:`CompilerUnavailable` is raised and the caller falls back to interpreted functions.
Code that takes minutes to compile (the stage code of vehicles with joints or wings) can be
compiled by a detached background process instead (``compile_object(..., background=True)``,
:class:`CompilePending`): the first plans run interpreted, the later ones load the cached code.

A cache that cannot be written (read-only, or a path that cannot be created) is still read:
files already in it are used. What must be compiled goes, instead, into a temporary directory
of this process (removed at exit), with one note on stderr; this is decided **before**
compiling, so no compile is lost. If not even a temporary directory can be written,
:class:`CompilerUnavailable` is raised (the interpreted fallback).
"""
from __future__ import annotations

import atexit
import contextlib
import functools
import hashlib
import inspect
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import casadi as ca

DEFAULT_FLAGS = ("-O1",)  # quick to compile (≈ 35 s for the default stage code); see docs/optimal-control.md


class CompilerUnavailable(RuntimeError):
    """No working C compiler (or compilation failed); the message says which and why."""


class CompilePending(CompilerUnavailable):
    """The code is being compiled by a background process (started now or by an earlier run);
    the caller uses interpreted functions meanwhile. ``log`` is the compiler's log file."""

    def __init__(self, message: str, log: Path | None = None):
        super().__init__(message)
        self.log = log


MAX_BACKGROUND_INSTRUCTIONS = 1_200_000
"""Largest stage code (CasADi instructions of all its functions) compiled in the background:
gcc ``-O1`` compiled the tiltrotor's 0.9 M instructions in 32 min (other work on the machine);
on the tilt-wing's transition code (3 steps per interval) its ``cc1`` grew to 23 GB and was killed
by the kernel's out-of-memory killer on this 24 GiB machine after 33 min. Larger code stays
interpreted (say so) rather than start a compile that cannot finish."""


def background_allowed() -> bool:
    """Whether large stage code may be compiled by a background process
    (``$MAVPIN_OCP_BACKGROUND``: ``0``/``no``/``false`` turns it off; on by default)."""
    return os.environ.get("MAVPIN_OCP_BACKGROUND", "1").strip().lower() not in ("0", "no", "false", "off")


def cache_dir() -> Path:
    """Directory of compiled files (``$MAVPIN_CACHE`` or ``~/.cache/mavpin/ocp``), created if
    possible (it may be missing or read-only; see :func:`write_dir`)."""
    d = os.environ.get("MAVPIN_CACHE")
    path = Path(d) if d else Path.home() / ".cache" / "mavpin" / "ocp"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass  # reported by write_dir when something has to be written
    return path


def _unwritable(path: Path) -> str | None:
    """Why no file can be created in ``path`` (``None`` if one can): probed by creating one."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=path, prefix=".probe-")
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    os.unlink(name)
    return None


@functools.cache
def _fallback_dir(cache: Path) -> Path:
    """The temporary directory used for this process when ``cache`` cannot be written."""
    reason = _unwritable(cache)
    if reason is None:
        return cache
    try:
        tmp = Path(tempfile.mkdtemp(prefix="mavpin-ocp-"))
    except OSError as exc:
        raise CompilerUnavailable(f"the compile cache {cache} cannot be written ({reason}) and no "
                                  f"temporary directory can be made ({exc.strerror or exc})") from None
    atexit.register(_remove_if_owner, tmp, os.getpid())
    print(f"mavpin: note: the compile cache {cache} cannot be written ({reason}); compiling into "
          f"the temporary directory {tmp} for this process only (set MAVPIN_CACHE to a writable "
          "directory to keep compiled code)", file=sys.stderr, flush=True)
    return tmp


def _remove_if_owner(path: Path, pid: int) -> None:
    """Remove the fallback directory at exit of the process that made it (not of a forked child)."""
    if os.getpid() == pid:
        shutil.rmtree(path, ignore_errors=True)


def write_dir() -> Path:
    """Where new compiled files go: :func:`cache_dir` if it can be written, else a temporary
    directory of this process (one stderr note; :class:`CompilerUnavailable` if none can)."""
    return _fallback_dir(cache_dir())


_SAID_UNWRITABLE: set[Path] = set()


def _unwritable_note(cache: Path, reason: str, label: str) -> str:
    """Why the stage code ``label`` is not compiled in the background; said once per cache on stderr."""
    msg = (f"the compile cache {cache} cannot be written ({reason}), so the stage code {label} is not "
           "compiled in the background: planning with interpreted functions (slower; set MAVPIN_CACHE to "
           "a writable directory)")
    if cache not in _SAID_UNWRITABLE:
        _SAID_UNWRITABLE.add(cache)
        print(f"mavpin: note: {msg}", file=sys.stderr, flush=True)
    return msg


def _not_cached(label: str) -> CompilerUnavailable:
    return CompilerUnavailable(f"the stage code {label} is not in the compile cache {cache_dir()} "
                               "(MAVPIN_OCP_BACKGROUND=0: not compiled in the background)")


def _locate(name: str) -> Path:
    """``name`` in the cache if it is there (a read-only cache is still read), else where it
    is to be written (:func:`write_dir`)."""
    cached = cache_dir() / name
    return cached if cached.exists() else write_dir() / name


def default_flags() -> tuple[str, ...]:
    """Compiler flags of the stage code: ``$MAVPIN_OCP_CFLAGS`` (split on spaces) or ``-O1``."""
    env = os.environ.get("MAVPIN_OCP_CFLAGS", "").split()
    return tuple(env) if env else DEFAULT_FLAGS


def _compiler() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise CompilerUnavailable("no C compiler found ($CC, gcc, cc)")
    return cc


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``, else :func:`platform.processor`)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_tag(flags) -> bytes:
    """CPU model when the flags tune for this machine (such code must not be shared)."""
    if not any(f.startswith("-march=native") or f.startswith("-mtune=native") for f in flags):
        return b""
    return cpu_model().encode()


def _generate(functions, name: str, tmp: str) -> Path:
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for f in functions:
        cg.add(f)
    cg.generate(tmp + os.sep)
    return Path(tmp, f"{name}.c")


def _run(cmd: list[str], target: Path) -> None:
    part = target.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")  # unique per writer
    proc = subprocess.run([*cmd, "-o", str(part)], capture_output=True, text=True)
    if proc.returncode != 0:
        part.unlink(missing_ok=True)
        raise CompilerUnavailable(f"compilation failed: {' '.join(cmd[:3])} …: {proc.stderr.strip()[:300]}")
    try:
        os.replace(part, target)  # atomic: concurrent processes never load a partial file
    except OSError as exc:
        part.unlink(missing_ok=True)
        raise CompilerUnavailable(f"cannot write {target}: {exc.strerror or exc}") from None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _lowest_priority() -> None:
    try:
        os.nice(19)
    except OSError:
        pass


def _compile_in_background(cc: str, flags, src: Path, obj: Path, label: str) -> CompilePending:
    """Start (unless one is running) a detached process that compiles ``src`` into ``obj`` and
    its shared library, each written atomically; it outlives this process. A lock file beside
    the object holds its process id, so concurrent planners start one compile, not several."""
    lock, log = obj.with_suffix(".lock"), obj.with_suffix(".log")
    try:
        pid = int(lock.read_text().strip() or 0)
    except (OSError, ValueError):
        pid = 0
    if pid and _alive(pid):
        return CompilePending(f"the stage code {label} is being compiled in the background (process {pid}, "
                              f"log {log}); this plan uses interpreted functions", log)
    keep = obj.with_suffix(".c")
    shutil.copyfile(src, keep)
    part_o, part_so = obj.with_suffix(".o.part"), obj.with_suffix(".so.part")
    q = " ".join
    script = (f"{q(map(shlex.quote, [cc, *flags, '-fPIC', '-c', str(keep), '-o', str(part_o)]))} && "
              f"mv {shlex.quote(str(part_o))} {shlex.quote(str(obj))} && "
              f"{q(map(shlex.quote, [cc, '-shared', str(obj), '-o', str(part_so), '-lm']))} && "
              f"mv {shlex.quote(str(part_so))} {shlex.quote(str(obj.with_suffix('.so')))}; "
              f"rm -f {shlex.quote(str(keep))} {shlex.quote(str(lock))}")
    with open(log, "w") as out:
        # lowest CPU priority: the compile must not slow what the user runs meanwhile
        proc = subprocess.Popen(["sh", "-c", script], stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True, preexec_fn=_lowest_priority)
    lock.write_text(str(proc.pid))
    print(f"mavpin: compiling the stage code {label} with {' '.join(flags)} in the background "
          f"(process {proc.pid}, once; cached in {obj.parent}; log {log}); this plan uses "
          "interpreted functions, later plans the compiled code", file=sys.stderr, flush=True)
    return CompilePending(f"the stage code {label} is being compiled in the background (process "
                          f"{proc.pid}, log {log}); this plan uses interpreted functions", log)


@contextlib.contextmanager
def _file_lock(target: Path):
    """Exclusive lock (``flock``) on ``target`` + ``.flock`` while a process compiles ``target``:
    planners started at the same time compile each file once, the others wait and load it.
    Without ``fcntl`` (not POSIX) or a lockable file, no lock (writes stay atomic)."""
    try:
        import fcntl

        fd = os.open(str(target) + ".flock", os.O_CREAT | os.O_RDWR, 0o644)
    except (ImportError, OSError):
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def code_key(parts, flags) -> str:
    """A cache key (16 hex digits) of code that ``parts`` (strings or bytes: e.g. serialized
    CasADi functions, the source of the function that derives the code) determine, compiled with
    ``flags``: the key of :func:`compile_object` that lets a cached object be found without
    deriving and generating its code first."""
    h = hashlib.sha256()
    for part in (*parts, ca.__version__, inspect.getsource(_generate), " ".join(flags)):
        h.update(part if isinstance(part, bytes) else str(part).encode())
        h.update(b"\0")
    h.update(_cpu_tag(flags))
    return h.hexdigest()[:16]


def compile_object(functions, label: str, flags=None, background: bool | None = False,
                   key: str | None = None, names=None) -> tuple[Path, dict[str, ca.Function]]:
    """Object file of ``functions`` and the same functions loaded as ``casadi.external``.

    The object is what :func:`link_library` links into NLP libraries; the externals (from a
    shared library made of the same object) let the caller build MX expressions that *call* the
    compiled code instead of inlining it.

    ``functions``: a list of CasADi functions, or a callable that returns it (called only when the
    code has to be generated). Files are named by ``key`` (:func:`code_key`, with ``names`` the
    function names), else by the SHA-256 of the generated source.

    ``background``: if the object is not in the cache yet, compile it in a detached process
    (:func:`_compile_in_background`) and raise :class:`CompilePending` instead of waiting;
    ``None``: use the cached object only (:class:`CompilerUnavailable` if there is none).
    """
    flags = tuple(default_flags() if flags is None else flags)
    cc = _compiler()
    if key is not None and background and not (cache_dir() / f"{label}_{key}.o").exists():
        reason = _unwritable(cache_dir())
        if reason is not None:  # a background compile into a temporary directory would be lost
            raise CompilerUnavailable(_unwritable_note(cache_dir(), reason, label))
    obj = _locate(f"{label}_{key}.o") if key is not None else None
    if obj is None or not obj.exists() or names is None:
        if obj is not None and background is None:
            raise _not_cached(label)
        fns = functions() if callable(functions) else functions
        names = [f.name() for f in fns]
        with tempfile.TemporaryDirectory() as tmp:
            src = _generate(fns, label, tmp)
            if obj is None:
                digest = hashlib.sha256(src.read_bytes() + " ".join(flags).encode() + _cpu_tag(flags)).hexdigest()[:16]
                obj = _locate(f"{label}_{digest}.o")
            if not obj.exists() and background is None:
                raise _not_cached(label)
            if not obj.exists() and background and obj.parent != cache_dir():
                # the object would go to this process's temporary directory, removed at exit
                raise CompilerUnavailable(_unwritable_note(cache_dir(), "not writable", label))
            if not obj.exists() and background:
                size = sum(f.n_instructions() for f in fns)
                if size > MAX_BACKGROUND_INSTRUCTIONS:
                    raise CompilerUnavailable(
                        f"the stage code {label} ({size / 1e6:.1f} M instructions) is too large to compile "
                        f"in the background (above {MAX_BACKGROUND_INSTRUCTIONS / 1e6:.1f} M gcc -O1 needs more "
                        "memory and time than a background job should take; MAVPIN_OCP_COMPILE=1 compiles it "
                        "anyway)")
                raise _compile_in_background(cc, flags, src, obj, label)
            if not obj.exists():
                with _file_lock(obj):  # a concurrent process compiling the same code: wait for it
                    if not obj.exists():
                        print(f"mavpin: compiling the stage code {label} with {' '.join(flags)} (once; "
                              f"cached in {obj.parent}) ...", file=sys.stderr, flush=True)
                        _run([cc, *flags, "-fPIC", "-c", str(src)], obj)
    lib = _locate(obj.with_suffix(".so").name)
    if not lib.exists():
        with _file_lock(lib):
            if not lib.exists():
                _run([cc, "-shared", str(obj), "-lm"], lib)
    return obj, {name: ca.external(name, str(lib)) for name in names}


def link_library(functions: list[ca.Function], label: str, objects: list[Path],
                 flags=("-O1",)) -> Path:
    """Shared library of ``functions`` (which may call functions of ``objects``) linked with
    those objects. Symbols bind inside the library (``-Bsymbolic``), so libraries built from
    stage code of other vehicles never mix."""
    cc = _compiler()
    with tempfile.TemporaryDirectory() as tmp:
        src = _generate(functions, label, tmp)
        key = src.read_bytes() + " ".join(flags).encode() + b"".join(o.name.encode() for o in objects)
        lib = _locate(f"{label}_{hashlib.sha256(key).hexdigest()[:16]}.so")
        if not lib.exists():
            with _file_lock(lib):
                if not lib.exists():
                    _run([cc, *flags, "-fPIC", "-shared", "-Wl,-Bsymbolic", str(src), *map(str, objects), "-lm"], lib)
    return lib
