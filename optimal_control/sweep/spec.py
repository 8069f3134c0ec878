"""Sweep specs: the TOML file of ``mavpin sweep SPEC.toml``, read and checked.

::

    vehicle = "hexarotor"            # bundled name, or a URDF/TOML file relative to the spec
    out = "hexa.sweep"               # optional: the results folder (default SPEC-STEM.sweep beside the spec)

    [design]
    kind = "grid"                    # grid (every combination) | random | lhs (Latin hypercube)
    samples = 16                     # random and lhs: number of variants
    seed = 0                         # random and lhs

    [[parameter]]
    name = "arm"                     # column param.arm of the results
    unit = "m"
    values = [0.18, 0.215, 0.25]     # grid: the values, or low/high/count; random, lhs: low/high
    set = [ { path = "rotor.rotor1.xyz[0]", value = "arm * cos(radians(30))" } ]
    # or path = "link.base_link.inertial.mass": the parameter's value itself at that path

    [tasks]                          # load and validate always runs
    hover = true                     # hover feasibility, power, speed and thrust margins
    allocation = true                # allocation rank, smallest singular value, condition number
    trim = [5.0, 10.0]               # trimmed level flight at these airspeeds [m/s]
    [[tasks.plan]]                   # one plan per table: options of mavpin plan, by name
    to = [2, 1, 1]
    yaw = 90
    intervals = 20

Every error is one line naming the file, the key, the value and what would be right
(:class:`SpecError`); the file's content is never echoed beyond the offending value.
Sizes are bounded (:data:`MAX_SPEC_BYTES`, :data:`MAX_VARIANTS`, ...).
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import expressions
from .address import AddressError, BaseVehicle, parse_path

MAX_SPEC_BYTES = 256 * 1024
"""Largest spec file [bytes]."""
MAX_VARIANTS = 100_000
"""Most variants of one sweep."""
MAX_PARAMETERS = 16
MAX_SETS = 256
"""Most ``set`` entries of one parameter."""
MAX_VALUES = 10_000
"""Most values of one grid parameter."""
MAX_PLANS = 32
"""Most ``[[tasks.plan]]`` tables."""
MAX_TRIMS = 32
DESIGNS = ("grid", "random", "lhs")
TOP_KEYS = ("vehicle", "out", "design", "parameter", "tasks", "figure")
PLAN_FORBIDDEN = ("plot", "html", "csv", "npz", "json", "starts", "seed", "scheduler", "workers", "vehicle")
FLY_FORBIDDEN = ("plan", "plot", "npz", "json", "quiet", "vehicle")
MAX_FLIGHTS = 32
MAX_FLY_SECONDS = 120.0  # a flight task's duration [s]: a sweep row stays minutes, not hours


class SpecError(ValueError):
    """A spec that cannot be run: ``file: key = value: what is wrong; what would be right``."""

    def __init__(self, file, key: str | None, value, message: str):
        from mavpin.description.errors import printable

        self.file, self.key, self.value = file, key, value
        where = f"{Path(file).name}" if file else "spec"
        if key:
            where += f": {key}"
        if value is not None:
            text = printable(repr(value) if not isinstance(value, str) else repr(value))
            where += f" = {text[:120]}{'...' if len(text) > 120 else ''}"
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    values: tuple | None  # grid values (None for random/lhs)
    low: float | None
    high: float | None
    sets: tuple  # ((Address, parsed expression or float), ...)


@dataclass(frozen=True)
class PlanTask:
    name: str
    options: dict  # the TOML table
    argv: tuple  # the equivalent mavpin plan arguments after the vehicle
    compiled: object  # False, True or "cached"


@dataclass(frozen=True)
class FlyTask:
    name: str
    options: dict  # the TOML table
    argv: tuple  # the equivalent mavpin fly arguments after the vehicle


@dataclass(frozen=True)
class Tasks:
    hover: bool = True
    allocation: bool = True
    trim: tuple = ()
    plans: tuple = ()
    flights: tuple = ()

    def names(self) -> list[str]:
        out = ["load"] + (["hover"] if self.hover else []) + (["allocation"] if self.allocation else [])
        out += [trim_name(v) for v in self.trim]
        return out + [p.name for p in self.plans] + [f.name for f in self.flights]


def trim_name(speed: float) -> str:
    return f"trim@{speed:g}"


@dataclass
class Spec:
    """A checked spec: the base vehicle, the parameters and design, the tasks."""

    file: Path
    text: str
    vehicle: str
    base: BaseVehicle
    design: str
    samples: int | None
    seed: int
    parameters: tuple
    tasks: Tasks
    out: Path
    figure: dict = field(default_factory=dict)

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    def points(self) -> list[dict]:
        """The variants' parameter values ``{name: value}``, in design order (seeded)."""
        return design_points(self)

    def assignments(self, point: dict) -> list:
        """``[(Address, value), ...]`` of one variant (expressions evaluated; may raise
        :class:`expressions.ExpressionError` for a value it cannot give)."""
        out = []
        for p in self.parameters:
            for address, expr in p.sets:
                value = point[p.name] if expr is None else (
                    float(expr) if isinstance(expr, (int, float)) else expressions.evaluate(expr, point))
                out.append((address, value))
        return out


def _type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array",
            dict: "a table"}.get(type(v), type(v).__name__)


def _number(file, key, v, *, positive=False, integer=False, low=None, high=None):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or (not integer and not math.isfinite(v)):
        raise SpecError(file, key, v, f"must be {'an integer' if integer else 'a finite number'}, not {_type_name(v)}")
    if positive and not v > 0:
        raise SpecError(file, key, v, "must be positive")
    if low is not None and v < low or high is not None and v > high:
        raise SpecError(file, key, v, f"must be between {low} and {high}")
    return v


def _unknown(file, table: dict, allowed, where: str):
    for k in table:
        if k not in allowed:
            raise SpecError(file, f"{where}{k}", None, f"unknown key; {'the keys of ' + where.rstrip('.') if where else 'top-level keys'} "
                                                       f"are {', '.join(allowed)}")


EXAMPLES = Path(__file__).resolve().parent / "examples"
"""Bundled example specs (``mavpin sweep hexa_arm_tilt`` runs ``examples/hexa_arm_tilt.toml``)."""


def examples() -> list[str]:
    """Names of the bundled example specs."""
    return sorted(p.stem for p in EXAMPLES.glob("*.toml"))


def find_spec(path) -> tuple[Path, bool]:
    """``(file, bundled)``: ``path`` itself, or the bundled example of that name (a name without
    a suffix or a slash that is not a file here)."""
    file = Path(path)
    name = str(path)
    if not file.exists() and "/" not in name and not file.suffix and name in examples():
        return EXAMPLES / f"{name}.toml", True
    return file, False


def load_spec(path, *, out=None) -> Spec:
    """Read and check the spec file ``path`` (its base vehicle is loaded and every path resolved
    on it). ``out`` overrides the spec's results folder. Raises :class:`SpecError` (or the
    loader's :class:`~mavpin.description.errors.VehicleFormatError` for a base vehicle that does not load)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python < 3.11
        import tomli as tomllib  # type: ignore[no-redef]

    file, bundled = find_spec(path)
    if not file.is_file():
        raise SpecError(file, None, None, f"no such spec file ({file}); give the path of a .toml sweep spec "
                                          f"or a bundled example ({', '.join(examples())})")
    size = file.stat().st_size
    if size > MAX_SPEC_BYTES:
        raise SpecError(file, None, None, f"the spec is {size} bytes; a sweep spec is at most {MAX_SPEC_BYTES} bytes")
    try:
        text = file.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(file, None, None, f"not UTF-8 text (byte {exc.start}); save the spec as UTF-8") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(file, None, None, f"not valid TOML: {exc}") from None
    _unknown(file, doc, TOP_KEYS, "")
    vehicle = doc.get("vehicle")
    if not isinstance(vehicle, str) or not vehicle:
        raise SpecError(file, "vehicle", vehicle, "give the base vehicle: a bundled name (mavpin list) "
                                                  "or a URDF/TOML file relative to the spec")
    ref = vehicle
    if vehicle.endswith((".urdf", ".toml", ".xml")) or "/" in vehicle:
        if not vehicle.startswith("erd:"):
            ref = str((file.parent / vehicle).resolve())
    base = BaseVehicle.load(ref)

    design = doc.get("design", {})
    if not isinstance(design, dict):
        raise SpecError(file, "design", design, "must be a table [design] with kind, samples, seed")
    _unknown(file, design, ("kind", "samples", "seed"), "design.")
    kind = design.get("kind", "grid")
    if kind not in DESIGNS:
        raise SpecError(file, "design.kind", kind, f"choose one of {', '.join(DESIGNS)}")
    seed = _number(file, "design.seed", design.get("seed", 0), integer=True, low=0, high=2**32 - 1)
    samples = None
    if kind != "grid":
        if "samples" not in design:
            raise SpecError(file, "design.samples", None, f"a {kind} design needs samples = N (1-{MAX_VARIANTS})")
        samples = _number(file, "design.samples", design["samples"], integer=True, low=1, high=MAX_VARIANTS)
    elif "samples" in design:
        raise SpecError(file, "design.samples", design["samples"], "a grid has every combination of the "
                                                                    "values; samples is for random and lhs designs")

    params_doc = doc.get("parameter", [])
    if not isinstance(params_doc, list) or not all(isinstance(p, dict) for p in params_doc):
        raise SpecError(file, "parameter", None, "write each parameter as a [[parameter]] table")
    if len(params_doc) > MAX_PARAMETERS:
        raise SpecError(file, "parameter", None, f"{len(params_doc)} parameters; at most {MAX_PARAMETERS}")
    names = [p.get("name") for p in params_doc]
    parameters = []
    for i, p in enumerate(params_doc):
        parameters.append(_parameter(file, i, p, kind, names, base))
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise SpecError(file, "parameter.name", dup, "each parameter has its own name")
    if kind != "grid" and not parameters:
        raise SpecError(file, "parameter", None, f"a {kind} design needs at least one [[parameter]]")
    n = math.prod(len(p.values) for p in parameters) if kind == "grid" else samples
    if n > MAX_VARIANTS:
        raise SpecError(file, "parameter", None, f"the grid has {n} variants; a sweep has at most {MAX_VARIANTS} "
                                                 "(fewer values, or a random or lhs design)")

    tasks = _tasks(file, doc.get("tasks", {}))
    figure = doc.get("figure", {})
    if not isinstance(figure, dict):
        raise SpecError(file, "figure", figure, "must be a table [figure] with x, y and value")
    _unknown(file, figure, ("x", "y", "value"), "figure.")
    for k in ("x", "y"):
        if k in figure and figure[k] not in names:
            raise SpecError(file, f"figure.{k}", figure[k], f"name a parameter ({', '.join(map(str, names)) or 'none'})")
    home = Path.cwd() if bundled else file.parent  # a bundled example writes into the current folder
    out_dir = Path(out) if out is not None else (
        home / doc["out"] if isinstance(doc.get("out"), str) and doc["out"] else home / f"{file.stem}.sweep")
    if "out" in doc and not (isinstance(doc["out"], str) and doc["out"]):
        raise SpecError(file, "out", doc["out"], "must be a folder name (relative to the spec)")
    spec = Spec(file, text, vehicle, base, kind, samples, int(seed), tuple(parameters), tasks, out_dir, figure)
    if parameters:  # every path and expression resolves on the first variant
        point = spec.points()[0]
        try:
            base.variant(spec.assignments(point), dry=True)
        except expressions.ExpressionError as exc:
            raise SpecError(file, "parameter.set.value", None, f"at the first variant {point}: {exc}") from None
    return spec


def _parameter(file, i, p, kind, names, base) -> Parameter:
    where = f"parameter[{i}]."
    _unknown(file, p, ("name", "unit", "values", "low", "high", "count", "path", "set"), where)
    name = p.get("name")
    if not isinstance(name, str) or not expressions_name(name):
        raise SpecError(file, where + "name", name, "give a name of letters, digits and _ (starting with a letter)")
    unit = p.get("unit", "")
    if not isinstance(unit, str) or len(unit) > 40:
        raise SpecError(file, where + "unit", unit, "must be a short string such as \"m\" or \"rad\"")
    values = low = high = None
    if kind == "grid":
        if "values" in p:
            vals = p["values"]
            if not isinstance(vals, list) or not vals:
                raise SpecError(file, where + "values", vals, "must be a non-empty array of numbers")
            if len(vals) > MAX_VALUES:
                raise SpecError(file, where + "values", None, f"{len(vals)} values; at most {MAX_VALUES}")
            values = tuple(float(_number(file, where + "values", v)) for v in vals)
            if any(k in p for k in ("low", "high", "count")):
                raise SpecError(file, where + "values", None, "give either values or low/high/count, not both")
        elif all(k in p for k in ("low", "high", "count")):
            lo, hi = _number(file, where + "low", p["low"]), _number(file, where + "high", p["high"])
            cnt = _number(file, where + "count", p["count"], integer=True, low=1, high=MAX_VALUES)
            if hi < lo:
                raise SpecError(file, where + "high", hi, f"must be at least low = {lo}")
            values = tuple(float(x) for x in np.linspace(lo, hi, cnt))
        else:
            raise SpecError(file, where + "values", None, "a grid parameter needs values = [...] or low, high and count")
    else:
        for k in ("values", "count"):
            if k in p:
                raise SpecError(file, where + k, p[k], f"a {kind} design draws values between low and high; "
                                                       "values and count are for grids")
        if "low" not in p or "high" not in p:
            raise SpecError(file, where + "low", None, f"a {kind} parameter needs low and high")
        low, high = float(_number(file, where + "low", p["low"])), float(_number(file, where + "high", p["high"]))
        if not high > low:
            raise SpecError(file, where + "high", high, f"must be above low = {low}")
    sets_doc = p.get("set")
    if "path" in p:
        if sets_doc is not None:
            raise SpecError(file, where + "path", p["path"], "give path (the value itself) or set = [...], not both")
        sets_doc = [{"path": p["path"]}]
    if not isinstance(sets_doc, list) or not sets_doc:
        raise SpecError(file, where + "set", None, "say where the value goes: path = \"...\" or "
                                                    "set = [{ path = \"...\", value = \"EXPRESSION\" }, ...]")
    if len(sets_doc) > MAX_SETS:
        raise SpecError(file, where + "set", None, f"{len(sets_doc)} entries; at most {MAX_SETS}")
    sets = []
    for j, s in enumerate(sets_doc):
        key = f"{where}set[{j}]"
        if not isinstance(s, dict):
            raise SpecError(file, key, None, "each entry is a table { path = \"...\", value = ... }")
        _unknown(file, s, ("path", "value"), key + ".")
        try:
            address = parse_path(s.get("path"))
            base.check(address)
        except AddressError as exc:
            raise SpecError(file, key + ".path", s.get("path"), str(exc)) from None
        v = s.get("value")
        if v is None:
            expr = None
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            expr = float(_number(file, key + ".value", v))
        elif isinstance(v, str):
            try:
                expr = expressions.parse(v, [n for n in names if isinstance(n, str)])
            except expressions.ExpressionError as exc:
                raise SpecError(file, key + ".value", v, str(exc)) from None
        else:
            raise SpecError(file, key + ".value", v, "must be a number or an expression string")
        sets.append((address, expr))
    return Parameter(name, unit, values, low, high, tuple(sets))


def expressions_name(name: str) -> bool:
    return name.isidentifier() and name.isascii() and name not in expressions.FUNCTIONS \
        and name not in expressions.CONSTANTS and not name.startswith("_")


def _tasks(file, t) -> Tasks:
    if not isinstance(t, dict):
        raise SpecError(file, "tasks", t, "must be a table [tasks] with hover, allocation, trim and [[tasks.plan]]")
    _unknown(file, t, ("hover", "allocation", "trim", "plan", "fly"), "tasks.")
    for k in ("hover", "allocation"):
        if k in t and not isinstance(t[k], bool):
            raise SpecError(file, f"tasks.{k}", t[k], "must be true or false")
    trim = t.get("trim", [])
    if not isinstance(trim, list) or len(trim) > MAX_TRIMS:
        raise SpecError(file, "tasks.trim", trim if not isinstance(trim, list) else None,
                        f"must be an array of at most {MAX_TRIMS} airspeeds [m/s]")
    trim = tuple(float(_number(file, "tasks.trim", v, low=0, high=100)) for v in trim)
    if len(set(trim)) != len(trim):
        raise SpecError(file, "tasks.trim", None, "each airspeed once")
    plans_doc = t.get("plan", [])
    if not isinstance(plans_doc, list) or not all(isinstance(p, dict) for p in plans_doc):
        raise SpecError(file, "tasks.plan", None, "write each plan as a [[tasks.plan]] table")
    if len(plans_doc) > MAX_PLANS:
        raise SpecError(file, "tasks.plan", None, f"{len(plans_doc)} plans; at most {MAX_PLANS}")
    plans, seen = [], set()
    for i, p in enumerate(plans_doc):
        plans.append(_plan(file, i, p))
        if plans[-1].name in seen:
            raise SpecError(file, f"tasks.plan[{i}].name", plans[-1].name, "each plan has its own name")
        seen.add(plans[-1].name)
    fly_doc = t.get("fly", [])
    if not isinstance(fly_doc, list) or not all(isinstance(f, dict) for f in fly_doc):
        raise SpecError(file, "tasks.fly", None, "write each closed-loop flight as a [[tasks.fly]] table")
    if len(fly_doc) > MAX_FLIGHTS:
        raise SpecError(file, "tasks.fly", None, f"{len(fly_doc)} flights; at most {MAX_FLIGHTS}")
    flights = []
    for i, f in enumerate(fly_doc):
        flights.append(_fly(file, i, f))
        if flights[-1].name in seen:
            raise SpecError(file, f"tasks.fly[{i}].name", flights[-1].name, "each plan and flight has its own name")
        seen.add(flights[-1].name)
    return Tasks(t.get("hover", True), t.get("allocation", True), trim, tuple(plans), tuple(flights))


class _RaisingParser(argparse.ArgumentParser):
    """An argument parser that raises ``ValueError`` instead of printing and exiting."""

    def error(self, message):
        raise ValueError(message)


def _command_parser(prog: str, add_arguments) -> argparse.ArgumentParser:
    parser = _RaisingParser(prog=prog, add_help=False)
    add_arguments(parser)
    return parser


def plan_parser() -> argparse.ArgumentParser:
    """The argument parser of ``mavpin plan`` (the options a plan task may set), raising
    ``ValueError`` instead of exiting."""
    from ..cli import plan as plan_cli

    return _command_parser("mavpin plan", plan_cli.add_arguments)


def _argv(file, where: str, p: dict, skip: tuple, forbidden: tuple, why: str) -> list[str]:
    """The command-line arguments a task table ``p`` stands for (``key = value`` is
    ``--key value``; booleans are flags; arrays are several values)."""
    argv = []
    for k, v in p.items():
        if k in skip:
            continue
        if k in forbidden:
            raise SpecError(file, f"{where}.{k}", None, why)
        opt = "--" + k.replace("_", "-")
        if isinstance(v, bool):
            if v:
                argv.append(opt)
        elif isinstance(v, list):
            if k == "bound":
                for b in v:
                    argv += [opt] + [str(x) for x in (b if isinstance(b, list) else [b])]
            elif k == "fail_rotor":
                for x in v:
                    argv += [opt, str(x)]
            else:
                argv += [opt] + [repr(x) if isinstance(x, float) else str(x) for x in v]
        elif isinstance(v, (int, float, str)):
            argv += [opt, repr(v) if isinstance(v, float) else str(v)]
        else:
            raise SpecError(file, f"{where}.{k}", None, "must be a number, string, boolean or array")
    return argv


def _task_name(file, where: str, p: dict, default: str) -> str:
    name = p.get("name", default)
    if not isinstance(name, str) or not expressions_name(name) or name in ("load", "hover", "allocation"):
        raise SpecError(file, where + ".name", name, "give a name of letters, digits and _ (not load, hover, allocation)")
    return name


def _plan(file, i, p) -> PlanTask:
    where = f"tasks.plan[{i}]"
    name = _task_name(file, where, p, f"plan{i + 1}")
    compiled = p.get("compiled", False)
    if compiled not in (False, True, "cached"):
        raise SpecError(file, where + ".compiled", compiled, "false (interpreted, the default), true (compile "
                                                             "the stage code once per variant) or \"cached\"")
    argv = _argv(file, where, p, ("name", "compiled"), PLAN_FORBIDDEN,
                 "not a plan task option (the sweep writes trajectories itself and plans the variant's vehicle)")
    try:
        ns = plan_parser().parse_args(["VEHICLE", *argv])
    except ValueError as exc:
        raise SpecError(file, where, None, f"not a valid mavpin plan option set: {exc}") from None
    if not 2 <= ns.intervals <= 2000:
        raise SpecError(file, where + ".intervals", ns.intervals, "must be between 2 and 2000")
    return PlanTask(name, dict(p), tuple(argv), compiled)


def fly_parser() -> argparse.ArgumentParser:
    """The argument parser of ``mavpin fly`` (the options a flight task may set), raising
    ``ValueError`` instead of exiting."""
    from mavpin.cli import fly as fly_cli

    return _command_parser("mavpin fly", fly_cli.add_arguments)


def _fly(file, i, p) -> FlyTask:
    """A ``[[tasks.fly]]`` table: ``mavpin fly``'s options (``to``, ``yaw``, ``duration``,
    ``controller``, ``rate``, ``dt``, ``wind``, ``gust``, ``mass_error``, …) for the variant's vehicle."""
    where = f"tasks.fly[{i}]"
    name = _task_name(file, where, p, f"fly{i + 1}")
    argv = _argv(file, where, p, ("name",), FLY_FORBIDDEN,
                 "not a flight task option (the sweep flies the variant's vehicle to a target and records the figures)")
    if "to" not in p:
        raise SpecError(file, where + ".to", None, "give the target: to = [X, Y, Z] [m] in the world frame {s}")
    try:
        ns = fly_parser().parse_args(["VEHICLE", *argv])
    except ValueError as exc:
        raise SpecError(file, where, None, f"not a valid mavpin fly option set: {exc}") from None
    from mavpin.cli.fly import DEFAULT_TARGET_DURATION, _argument_error

    duration = ns.duration or DEFAULT_TARGET_DURATION
    if duration > MAX_FLY_SECONDS:
        raise SpecError(file, where + ".duration", duration, f"at most {MAX_FLY_SECONDS:g} s of flight per task")
    err = _argument_error(ns)
    if err:
        raise SpecError(file, where, None, err)
    return FlyTask(name, dict(p), tuple(argv))


def design_points(spec: Spec) -> list[dict]:
    """Grid: every combination (the first parameter varies slowest). Random: uniform in
    ``[low, high]``. LHS: one sample in each of ``samples`` equal strata of every parameter,
    the strata paired by independent seeded permutations. Seeded by ``design.seed``."""
    params = spec.parameters
    if not params:
        return [{}]
    if spec.design == "grid":
        return [dict(zip([p.name for p in params], combo)) for combo in itertools.product(*[p.values for p in params])]
    rng = np.random.default_rng(spec.seed)
    n, d = spec.samples, len(params)
    if spec.design == "random":
        u = rng.random((n, d))
    else:
        u = (np.stack([rng.permutation(n) for _ in range(d)], axis=1) + rng.random((n, d))) / n
    lo = np.array([p.low for p in params])
    hi = np.array([p.high for p in params])
    x = lo + u * (hi - lo)
    return [{p.name: float(x[i, j]) for j, p in enumerate(params)} for i in range(n)]
