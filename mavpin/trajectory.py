"""One trajectory type for :func:`mavpin.simulate` and the optimal-control plans.

A :class:`Trajectory` is a vehicle's motion on a time grid, in Pinocchio's ordering of the
vehicle's model (``docs/conventions.md``):

* ``t`` (K,) [s], strictly increasing;
* ``q`` (K, nq): free flyer ``(p_sb [m], quaternion x, y, z, w)`` of ``{b}`` in ``{s}``, then the
  joints in ``Vehicle.joints`` order (one entry [rad or m], or ``(cos θ, sin θ)`` of a
  continuous joint);
* ``v`` (K, nv): body velocity in ``{b}`` (Pinocchio's LOCAL frame), linear [m/s] then angular
  [rad/s], then the joint rates [rad/s or m/s];
* ``inputs``: named groups, each (K, n) with the names of its columns and the rule that holds it
  between samples (:data:`INPUT_UNITS`): ``rotor_speeds`` [rad/s] by rotor name,
  ``joint_torques`` [N·m or N] or ``joint_accelerations`` [rad/s² or m/s²] by joint name,
  ``voltages`` [V] by motor name;
* ``meta``: ``vehicle`` (name), ``vehicle_file``, ``rotor_model`` (the rotor mode the model was
  loaded with), ``source`` (``"simulate"`` or ``"plan"``) and whatever the producer adds.

Thesis-ordered states (``V_b = (ω, v)``) are converted only through :mod:`mavpin.state`
(:class:`~mavpin.state.VehicleState`).

Hold rules of the inputs between samples (:meth:`Trajectory.sample`):

* ``"linear"``: piecewise linear between samples (the rotor speeds of a multiple-shooting plan,
  whose rotor accelerations are piecewise constant; a simulation's inputs given as samples
  with ``interpolation="linear"``);
* ``"hold"``: zero-order hold, the value of the last sample at or before ``t`` (a plan's joint
  torques or accelerations, constant over each interval: the last row repeats the last
  interval's value; ``interpolation="hold"`` in :func:`mavpin.simulate`);
* ``"hermite"``: cubic Hermite between samples with the slopes ``input_slopes[group]`` [unit/s]
  (the rotor speeds of the thesis spline transcription).

A simulation records its inputs at its output times: between them the rule is the one the run
was given, which reproduces the applied input exactly only when the inputs were constants or
samples on the output grid.

The state between samples: position, joint positions and velocities linear; the attitude along
the geodesic of SO(3), ``R(s) = R_k exp(s log(R_kᵀ R_{k+1}))`` (:func:`mavpin.lie.exp3`,
:func:`mavpin.lie.log3`), so the quaternion stays unit; a continuous joint along its circle.
At a sample time the sample itself is returned, bit for bit.

Files (``docs/trajectory-format.md``: the versioned schema, column names, units, frames): one
schema, :data:`SCHEMA` ``"mavpin.trajectory"`` at :data:`FORMAT_VERSION` ``"1.1"`` (MAJOR.MINOR),
in four containers, each with a reader that validates what it reads and raises
:class:`TrajectoryFileError` naming the file and the field, never echoing file content:

* :meth:`Trajectory.to_npz` / :meth:`Trajectory.from_npz`: NumPy ``.npz`` (exact, no pickle);
* :meth:`Trajectory.to_json` / :meth:`Trajectory.from_json`: JSON (exact: floats in ``repr``
  precision), the document of :meth:`Trajectory.to_dict` / :meth:`Trajectory.from_dict`;
* :meth:`Trajectory.to_csv` / :meth:`Trajectory.from_csv`: a ``# {json header}`` line, one row
  of column names with units (``t [s]``, ``x [m]``, ``qx``, ``vx_b [m/s]``, ``wx_b [rad/s]``,
  ``omega_rotor1 [rad/s]``, ``tau_arm [N·m]``, ...), one row per sample (exact: ``repr``);
* :meth:`Trajectory.to_parquet` / :meth:`Trajectory.from_parquet`: Apache Parquet, the CSV's
  columns and header (needs the optional ``pyarrow``: ``pip install 'mavpin[parquet]'``).

Every file carries ``schema`` and ``format_version``; a reader takes any ``1.x`` (fields it does
not know are ignored) and refuses another major version. Files of version 1.0 (before the
``schema`` field: ``format = "mavpin.trajectory/1"`` only) are read as 1.0. No file larger than
:data:`MAX_FILE_BYTES` is read.
"""
from __future__ import annotations

import csv
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import lie
from .description.errors import printable as _printable
from .state import quaternion_to_rotation, rotation_to_quaternion

__all__ = ["Trajectory", "TrajectorySample", "TrajectoryFileError", "INPUT_UNITS", "HOLD_RULES",
           "FORMAT", "SCHEMA", "FORMAT_VERSION", "MAX_FILE_BYTES"]

SCHEMA = "mavpin.trajectory"
"""The ``schema`` field of every trajectory file and dictionary."""
FORMAT_VERSION = "1.1"
"""The ``format_version`` (``MAJOR.MINOR``) written; readers take every ``1.x`` and refuse other
majors. 1.0: the ``format`` tag alone (npz, dictionaries); 1.1: ``schema`` and ``format_version``
in every file, JSON, the CSV header line and slope columns, CSV and Parquet readers."""
FORMAT = "mavpin.trajectory/1"
"""The version-1.0 format tag, still written (``format``) so that 1.0 readers read 1.1 files."""
MAX_FILE_BYTES = 1 << 30
"""Largest size [bytes] of a trajectory file a reader reads (for ``.npz``: its arrays unpacked)."""
MAX_NPZ_BYTES = MAX_FILE_BYTES
_MAJOR = 1
_MAX_HEADER_LINE = 1 << 20  # the CSV's '# {json}' line [characters]

HOLD_RULES = ("linear", "hold", "hermite")

INPUT_UNITS = {"rotor_speeds": "rad/s", "joint_torques": "N·m or N",
               "joint_accelerations": "rad/s² or m/s²", "voltages": "V",
               "servo_command": "rad or m"}
"""The input groups a trajectory may hold and their units (per joint: rotational or linear)."""

_CSV_PREFIX = {"rotor_speeds": "omega_", "joint_torques": "tau_", "joint_accelerations": "qdd_",
               "voltages": "u_", "servo_command": "qcmd_"}
_UNIT_QUATERNION_TOL = 1e-6
QUATERNION_TOLERANCE = _UNIT_QUATERNION_TOL
"""Largest ``|‖quaternion‖ − 1|`` (and ``|cos² + sin² − 1|`` of a continuous joint) accepted."""


class TrajectoryFileError(ValueError):
    """A trajectory file or dictionary that cannot be read; the message names the file and field."""


@dataclass(frozen=True, slots=True)
class TrajectorySample:
    """:meth:`Trajectory.sample` at ``t``: ``q``, ``v`` and ``inputs`` (group → values), shaped
    (nq,), (nv,), (n,) for a scalar ``t`` and (M, nq), (M, nv), (M, n) for M times."""

    t: np.ndarray | float
    q: np.ndarray
    v: np.ndarray
    inputs: dict


def _joint_unit(kind: str, rate: int) -> str:
    """Unit of a joint's position (rate 0), rate (1) or acceleration (2)."""
    base = "m" if kind == "prismatic" else "rad"
    return base + ("", "/s", "/s²")[rate]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A vehicle's motion and inputs on a time grid (see the module docstring).

    t (K,) [s]; q (K, nq); v (K, nv) (Pinocchio order, ``{b}`` LOCAL velocities);
    joint_names, joint_nq, joint_kinds: the joints after the free flyer (``Vehicle.joints``
    order), their ``nq`` (1, or 2 for continuous) and kind (``"revolute"``, ``"prismatic"``,
    ``"continuous"``); inputs: group → (K, n) array; input_names: group → column names;
    input_rules: group → hold rule (:data:`HOLD_RULES`); input_slopes: group → (K, n) slopes
    for the ``"hermite"`` rule; meta: ``vehicle``, ``vehicle_file``, ``rotor_model``, ``source``.
    Validated on construction (:class:`TrajectoryFileError`, a ``ValueError``).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    joint_names: tuple[str, ...] = ()
    joint_nq: tuple[int, ...] = ()
    joint_kinds: tuple[str, ...] = ()
    inputs: dict = field(default_factory=dict)
    input_names: dict = field(default_factory=dict)
    input_rules: dict = field(default_factory=dict)
    input_slopes: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        _validate(self, "Trajectory")

    # -- construction -----------------------------------------------------------------------
    @classmethod
    def from_vehicle(cls, vehicle, t, q, v, inputs=None, input_names=None, input_rules=None,
                     input_slopes=None, source: str = "", **meta) -> "Trajectory":
        """A trajectory of ``vehicle`` (:class:`~mavpin.description.vehicle.Vehicle`): joint
        names, layout and ``meta`` (vehicle, file, rotor model) taken from it."""
        joints = tuple(vehicle.joints)
        m = vehicle.model
        kinds = tuple(_kind_of(m.joints[j.joint_id], j.nq) for j in joints)
        info = {"vehicle": vehicle.name, "vehicle_file": str(vehicle.source),
                "rotor_model": str(vehicle.rotor_mode), "drag": bool(vehicle.drag), "source": source}
        info.update(meta)
        return cls(np.asarray(t, float), np.asarray(q, float), np.asarray(v, float),
                   tuple(j.name for j in joints), tuple(int(j.nq) for j in joints), kinds,
                   dict(inputs or {}), dict(input_names or {}), dict(input_rules or {}),
                   dict(input_slopes or {}), info)

    # -- sizes and names --------------------------------------------------------------------
    @property
    def K(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """``t[-1] − t[0]`` [s]."""
        return float(self.t[-1] - self.t[0])

    def state_names(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """Labels of the entries of ``q`` and ``v``, with units (the CSV headers)."""
        return _state_columns(self.joint_names, self.joint_nq, self.joint_kinds)

    def input_headers(self, group: str) -> list[str]:
        """CSV headers of an input group, e.g. ``omega_rotor1 [rad/s]``, ``tau_tilt [N·m]``."""
        return _input_columns(group, self.input_names[group], dict(zip(self.joint_names, self.joint_kinds)))

    def slope_headers(self, group: str) -> list[str]:
        """CSV headers of a group's Hermite slopes, e.g. ``omega_rotor1_slope [rad/s²]``."""
        return [_slope_column(h) for h in self.input_headers(group)]

    def input(self, group: str, name: str) -> np.ndarray:
        """The column (K,) of input ``name`` in ``group`` (e.g. ``("rotor_speeds", "rotor1")``)."""
        if group not in self.inputs:
            raise KeyError(f"trajectory has no input group {group!r}; it has {list(self.inputs)}")
        names = self.input_names[group]
        if name not in names:
            raise KeyError(f"input group {group!r} has no {name!r}; it has {list(names)}")
        return self.inputs[group][:, names.index(name)]

    # -- interpolation ----------------------------------------------------------------------
    def sample(self, t) -> TrajectorySample:
        """State and inputs at ``t`` [s] (a scalar or an array), by the rules of the module
        docstring; outside ``[t[0], t[-1]]`` the end samples are held. At a sample time the
        sample itself is returned exactly."""
        scalar = np.ndim(t) == 0
        ts = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        if not np.all(np.isfinite(ts)):
            raise ValueError(f"sample: times must be finite, got {t!r}")
        qs = np.empty((ts.size, self.q.shape[1]))
        vs = np.empty((ts.size, self.v.shape[1]))
        ins = {g: np.empty((ts.size, a.shape[1])) for g, a in self.inputs.items()}
        for i, tq in enumerate(ts):
            k, s = self._locate(tq)
            qs[i], vs[i] = self._state_at(k, s)
            hk = self._hold_index(tq)
            for g, a in self.inputs.items():
                ins[g][i] = self._input_at(g, a, k, s, hk)
        if scalar:
            return TrajectorySample(float(ts[0]), qs[0], vs[0], {g: x[0] for g, x in ins.items()})
        return TrajectorySample(ts, qs, vs, ins)

    def resample(self, times) -> "Trajectory":
        """This trajectory sampled at ``times`` (:meth:`sample`); Hermite slopes are kept
        only where ``times`` hit samples, so a Hermite group becomes ``"linear"`` otherwise."""
        s = self.sample(np.asarray(times, dtype=float).ravel())
        rules = dict(self.input_rules)
        slopes = {}
        for g in self.input_slopes:
            idx = np.searchsorted(self.t, s.t)
            hit = (idx < self.K) & (self.t[np.minimum(idx, self.K - 1)] == s.t)
            if hit.all():
                slopes[g] = self.input_slopes[g][idx]
            else:
                rules[g] = "linear"
        return Trajectory(s.t, s.q, s.v, self.joint_names, self.joint_nq, self.joint_kinds,
                          s.inputs, dict(self.input_names), rules, slopes, dict(self.meta))

    def _locate(self, tq: float) -> tuple[int, float]:
        """Interval ``k`` and local coordinate ``s ∈ [0, 1)`` of ``tq`` (``s = 0`` on a sample)."""
        t = self.t
        if tq <= t[0] or self.K == 1:
            return 0, 0.0
        if tq >= t[-1]:
            return self.K - 1, 0.0
        k = int(np.searchsorted(t, tq, side="right")) - 1
        return k, float((tq - t[k]) / (t[k + 1] - t[k]))

    def _hold_index(self, tq: float) -> int:
        """Index of the last sample at or before ``tq`` (the first before ``t[0]``)."""
        return min(max(int(np.searchsorted(self.t, tq, side="right")) - 1, 0), self.K - 1)

    def _state_at(self, k: int, s: float) -> tuple[np.ndarray, np.ndarray]:
        if s == 0.0:
            return self.q[k].copy(), self.v[k].copy()
        qa, qb = self.q[k], self.q[k + 1]
        q = (1.0 - s) * qa + s * qb
        Ra, Rb = quaternion_to_rotation(qa[3:7]), quaternion_to_rotation(qb[3:7])
        quat = rotation_to_quaternion(Ra @ lie.exp3(s * lie.log3(Ra.T @ Rb)))
        q[3:7] = quat if float(quat @ qa[3:7]) >= 0.0 else -quat  # the hemisphere of the samples
        i = 7
        for nq in self.joint_nq:
            if nq == 2:  # continuous joint: along its circle
                a0 = np.arctan2(qa[i + 1], qa[i])
                d = np.arctan2(qb[i + 1], qb[i]) - a0
                d = (d + np.pi) % (2 * np.pi) - np.pi
                q[i:i + 2] = np.cos(a0 + s * d), np.sin(a0 + s * d)
            i += nq
        return q, (1.0 - s) * self.v[k] + s * self.v[k + 1]

    def _input_at(self, g: str, a: np.ndarray, k: int, s: float, hk: int) -> np.ndarray:
        rule = self.input_rules[g]
        if rule == "hold":
            return a[hk].copy()
        if s == 0.0:
            return a[k].copy()
        if rule == "linear":
            return (1.0 - s) * a[k] + s * a[k + 1]
        h = self.t[k + 1] - self.t[k]  # cubic Hermite
        m = self.input_slopes[g]
        w = (2 * s**3 - 3 * s**2 + 1, h * (s**3 - 2 * s**2 + s), -2 * s**3 + 3 * s**2, h * (s**3 - s**2))
        return w[0] * a[k] + w[1] * m[k] + w[2] * a[k + 1] + w[3] * m[k + 1]

    def input_function(self, group: str, t0: float = 0.0):
        """``f(τ) -> (n,)``: input ``group`` at time ``t0 + τ`` by its hold rule."""
        if group not in self.inputs:
            raise KeyError(f"trajectory has no input group {group!r}; it has {list(self.inputs)}")
        a = self.inputs[group]

        def f(tau: float) -> np.ndarray:
            tq = t0 + tau
            k, s = self._locate(tq)
            return self._input_at(group, a, k, s, self._hold_index(tq))

        return f

    # -- dictionaries and files -------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain Python (lists, strings, numbers): JSON-serialisable; :meth:`from_dict` inverts it
        exactly (floats are written with ``repr`` precision by ``json``)."""
        return {"schema": SCHEMA, "format_version": FORMAT_VERSION, "format": FORMAT,
                "t": self.t.tolist(), "q": self.q.tolist(), "v": self.v.tolist(),
                "joint_names": list(self.joint_names), "joint_nq": list(self.joint_nq),
                "joint_kinds": list(self.joint_kinds),
                "inputs": {g: {"names": list(self.input_names[g]), "rule": self.input_rules[g],
                               "unit": INPUT_UNITS.get(g, ""), "values": a.tolist(),
                               **({"slopes": self.input_slopes[g].tolist()} if g in self.input_slopes else {})}
                           for g, a in self.inputs.items()},
                "meta": dict(self.meta)}

    @classmethod
    def from_dict(cls, d, where: str = "trajectory dictionary", require_version: bool = False) -> "Trajectory":
        """Inverse of :meth:`to_dict`; ``where`` names the origin in error messages. Its
        ``schema``/``format_version`` are checked when present (required with
        ``require_version``, as for a file: :meth:`from_json`)."""
        if not isinstance(d, dict):
            raise TrajectoryFileError(f"{where}: expected a dictionary, got {type(d).__name__}")
        if require_version or any(k in d for k in ("schema", "format_version", "format")):
            _check_version(d, where)
        for key in ("t", "q", "v"):
            if key not in d:
                raise TrajectoryFileError(f"{where}: field {key!r} is missing")
        ins = d.get("inputs", {}) or {}
        try:
            groups = {g: (np.asarray(x["values"], dtype=float), tuple(x["names"]), str(x["rule"]),
                          None if x.get("slopes") is None else np.asarray(x["slopes"], dtype=float))
                      for g, x in ins.items()}
        except (KeyError, TypeError, ValueError):
            raise TrajectoryFileError(f"{where}: field 'inputs' is malformed (each group needs 'values': an "
                                      "array of numbers, 'names', 'rule')") from None
        arrays = {}
        for key in ("t", "q", "v"):
            try:
                arrays[key] = np.asarray(d[key], dtype=float)
            except (TypeError, ValueError):
                raise TrajectoryFileError(f"{where}: field {key!r} is not an array of numbers") from None
        return _build(arrays, d.get("joint_names", ()), d.get("joint_nq", ()), d.get("joint_kinds", ()),
                      groups, d.get("meta", {}), where)

    def npz_arrays(self) -> dict[str, np.ndarray]:
        """The arrays :meth:`to_npz` writes (no object arrays: names are unicode arrays, the
        header is a JSON string)."""
        header = {"schema": SCHEMA, "format_version": FORMAT_VERSION, "format": FORMAT,
                  "joint_names": list(self.joint_names), "joint_nq": list(self.joint_nq),
                  "joint_kinds": list(self.joint_kinds), "meta": dict(self.meta),
                  "inputs": {g: {"names": list(self.input_names[g]), "rule": self.input_rules[g],
                                 "unit": INPUT_UNITS.get(g, ""), "slopes": g in self.input_slopes}
                             for g in self.inputs}}
        out = {"format": np.array(FORMAT), "header": np.array(json.dumps(header)),
               "t": self.t, "q": self.q, "v": self.v}
        for g, a in self.inputs.items():
            out[f"input.{g}"] = a
            if g in self.input_slopes:
                out[f"slope.{g}"] = self.input_slopes[g]
        return out

    def to_npz(self, path, extra: dict | None = None) -> Path:
        """Write to a NumPy ``.npz`` archive (``.npz`` appended when missing, as ``numpy.savez``
        does); ``extra``: more arrays stored beside (a producer's own results, ignored by
        :meth:`from_npz`). Returns the path written."""
        arrays = self.npz_arrays()
        for k, x in (extra or {}).items():
            if k in arrays:
                raise ValueError(f"to_npz: extra array {k!r} would overwrite a trajectory field")
            arrays[k] = np.asarray(x)
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        np.savez(path, **arrays)
        return path

    @classmethod
    def from_npz(cls, path) -> "Trajectory":
        """Read a file written by :meth:`to_npz`, with ``allow_pickle=False``, and validate it:
        shapes, finite values, unit quaternions, known hold rules. Raises
        :class:`TrajectoryFileError` naming the file and the field."""
        where = _printable(str(path))
        try:
            z = np.load(path, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):  # a bare .npy array, not an archive
                raise TrajectoryFileError(f"{where}: cannot read the trajectory: it is a single NumPy "
                                          "array, not the .npz archive Trajectory.to_npz writes")
            with z:
                size = sum(info.file_size for info in z.zip.infolist())
                if size > MAX_NPZ_BYTES:
                    raise TrajectoryFileError(
                        f"{where}: cannot read the trajectory: its arrays take {size / 2**20:.0f} MiB "
                        f"unpacked, more than the {MAX_NPZ_BYTES / 2**20:.0f} MiB a trajectory file may hold")
                files = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise TrajectoryFileError(f"{where}: no such file") from None
        except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
            if isinstance(exc, TrajectoryFileError):
                raise
            why = ("it holds pickled Python objects, which are not read (allow_pickle=False)"
                   if _looks_pickled(path, exc) else
                   "it is not a NumPy .npz archive (the zip file Trajectory.to_npz writes)")
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: {why}") from None
        if not isinstance(files, dict) or "header" not in files:
            raise TrajectoryFileError(f"{where}: field 'header' is missing (not a file written by "
                                      "Trajectory.to_npz)")
        try:
            header = json.loads(str(files["header"][()]))
        except (ValueError, TypeError):
            raise TrajectoryFileError(f"{where}: field 'header' is not valid JSON") from None
        if not isinstance(header, dict):
            raise TrajectoryFileError(f"{where}: field 'header' is not a JSON object")
        _check_version(header, where)
        arrays = {}
        for key in ("t", "q", "v"):
            if key not in files:
                raise TrajectoryFileError(f"{where}: field {key!r} is missing")
            arrays[key] = files[key]
        groups = {}
        for g, info in (header.get("inputs") or {}).items():
            key = f"input.{g}"
            if key not in files:
                raise TrajectoryFileError(f"{where}: field {key!r} is missing")
            slope = None
            if info.get("slopes"):
                if f"slope.{g}" not in files:
                    raise TrajectoryFileError(f"{where}: field 'slope.{g}' is missing")
                slope = files[f"slope.{g}"]
            groups[g] = (files[key], tuple(info.get("names", ())), str(info.get("rule")), slope)
        return _build(arrays, header.get("joint_names", ()), header.get("joint_nq", ()),
                      header.get("joint_kinds", ()), groups, header.get("meta", {}), where)

    def csv_columns(self, extra=()) -> tuple[list[str], np.ndarray]:
        """Headers (with units) and the (K, m) table of :meth:`to_csv`: ``t [s]``, ``q``, ``v``,
        every input group (and its Hermite slopes, ``<column>_slope [unit/s]``); then ``extra``, a
        sequence of ``(header, (K,) values)`` (a producer's own columns, ignored by :meth:`from_csv`)."""
        qn, vn = self.state_names()
        names = ["t [s]", *qn, *vn]
        cols = [self.t[:, None], self.q, self.v]
        for g, a in self.inputs.items():
            names += self.input_headers(g)
            cols.append(a)
            if g in self.input_slopes:
                names += self.slope_headers(g)
                cols.append(self.input_slopes[g])
        for name, x in extra:
            names.append(name)
            cols.append(np.asarray(x, dtype=float).reshape(self.K, 1))
        return names, np.concatenate(cols, axis=1)

    def file_header(self, columns: int | None = None) -> dict:
        """The header of a CSV or Parquet file: ``schema``, ``format_version``, the joints, each
        input group's ``names``, ``rule``, ``unit`` and whether it has ``slopes``, ``meta``, and
        ``columns``: how many leading columns are the trajectory's (the rest are extras)."""
        return {"schema": SCHEMA, "format_version": FORMAT_VERSION,
                "joint_names": list(self.joint_names), "joint_nq": list(self.joint_nq),
                "joint_kinds": list(self.joint_kinds),
                "inputs": {g: {"names": list(self.input_names[g]), "rule": self.input_rules[g],
                               "unit": INPUT_UNITS.get(g, ""), "slopes": g in self.input_slopes}
                           for g in self.inputs},
                "meta": dict(self.meta),
                "columns": len(self.csv_columns()[0]) if columns is None else int(columns)}

    def to_csv(self, path, extra=()) -> Path:
        """Write :meth:`csv_columns` as CSV (UTF-8): line 1 ``# `` and :meth:`file_header` as
        one-line JSON, line 2 the column names, then one row per sample (``repr`` precision, an
        exact round trip). Returns the path."""
        names, data = self.csv_columns(extra)
        path = Path(path)
        with open(path, "w", newline="", encoding="utf-8") as fh:
            fh.write("# " + _json_line(self.file_header(), "to_csv") + "\n")
            w = csv.writer(fh)
            w.writerow(names)
            for row in data:
                w.writerow([repr(float(x)) for x in row])
        return path

    @classmethod
    def from_csv(cls, path) -> "Trajectory":
        """Read a file written by :meth:`to_csv` (its header line, the column names it implies —
        checked —, one row per sample; columns after the trajectory's are ignored) and validate
        it as :meth:`from_npz` does."""
        where = _printable(str(path))
        _check_size(path, where)
        try:
            with open(path, encoding="utf-8", newline="") as fh:
                first = fh.readline(_MAX_HEADER_LINE + 1)
                header = _csv_header(first, where)
                rows = list(csv.reader(fh))
        except FileNotFoundError:
            raise TrajectoryFileError(f"{where}: no such file") from None
        except UnicodeDecodeError:
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: it is not UTF-8 text") from None
        except (OSError, csv.Error) as exc:
            if isinstance(exc, TrajectoryFileError):
                raise
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: not a CSV file "
                                      "Trajectory.to_csv writes") from None
        if not rows:
            raise TrajectoryFileError(f"{where}: line 2: the row of column names is missing")
        names, data = rows[0], rows[1:]
        return _from_table(header, names, _csv_numbers(data, len(names), where), where, "line 2")

    def to_parquet(self, path, extra=()) -> Path:
        """Write :meth:`csv_columns` as an Apache Parquet table (one float64 column per CSV
        column, the same names with units), :meth:`file_header` as the JSON of the schema
        metadata key ``mavpin.trajectory``. Needs ``pyarrow`` (``pip install 'mavpin[parquet]'``).
        Returns the path."""
        pa, pq = _pyarrow("to_parquet")
        names, data = self.csv_columns(extra)
        if len(set(names)) != len(names):
            raise ValueError("to_parquet: two columns have the same name")
        table = pa.table({n: pa.array(data[:, i], type=pa.float64()) for i, n in enumerate(names)})
        header = _json_line(self.file_header(), "to_parquet")
        table = table.replace_schema_metadata({SCHEMA: header})
        path = Path(path)
        pq.write_table(table, path)
        return path

    @classmethod
    def from_parquet(cls, path) -> "Trajectory":
        """Read a file written by :meth:`to_parquet` and validate it as :meth:`from_npz` does."""
        where = _printable(str(path))
        try:
            pa, pq = _pyarrow("from_parquet")
        except ModuleNotFoundError as exc:
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: {exc}") from None
        _check_size(path, where)
        try:
            pf = pq.ParquetFile(path)
            meta = pf.schema_arrow.metadata or {}
            if pf.metadata.num_rows * max(pf.metadata.num_columns, 1) * 8 > MAX_FILE_BYTES:
                raise TrajectoryFileError(f"{where}: cannot read the trajectory: its columns take more than "
                                          f"the {MAX_FILE_BYTES / 2**20:.0f} MiB a trajectory file may hold")
            raw = meta.get(SCHEMA.encode())
            if raw is None:
                raise TrajectoryFileError(f"{where}: the schema metadata key {SCHEMA!r} is missing (not a "
                                          "file written by Trajectory.to_parquet)")
            try:
                header = json.loads(raw.decode("utf-8"))
            except (ValueError, UnicodeDecodeError):
                raise TrajectoryFileError(f"{where}: the schema metadata {SCHEMA!r} is not valid JSON") from None
            table = pf.read()
        except FileNotFoundError:
            raise TrajectoryFileError(f"{where}: no such file") from None
        except (OSError, pa.ArrowException) as exc:
            if isinstance(exc, TrajectoryFileError):
                raise
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: it is not an Apache Parquet "
                                      "file (Trajectory.to_parquet)") from None
        names = list(table.column_names)
        cols = []
        for i, n in enumerate(names):
            col = table.column(i)
            if not (pa.types.is_floating(col.type) or pa.types.is_integer(col.type)) or col.null_count:
                raise TrajectoryFileError(f"{where}: column {i + 1} is not a column of numbers without gaps")
            cols.append(col.to_numpy().astype(float))
        data = np.column_stack(cols) if cols else np.zeros((0, 0))
        return _from_table(header, names, data, where, "the column names")

    @classmethod
    def from_file(cls, path) -> "Trajectory":
        """Read a trajectory file by its suffix: ``.npz`` (:meth:`from_npz`), ``.json``
        (:meth:`from_json`), ``.csv`` (:meth:`from_csv`), ``.parquet`` or ``.pq``
        (:meth:`from_parquet`)."""
        readers = {".npz": cls.from_npz, ".json": cls.from_json, ".csv": cls.from_csv,
                   ".parquet": cls.from_parquet, ".pq": cls.from_parquet}
        suffix = Path(path).suffix.lower()
        if suffix not in readers:
            raise TrajectoryFileError(f"{_printable(str(path))}: unknown trajectory file type "
                                      f"{_printable(suffix or '(none)')!r}; use .npz, .json, .csv or .parquet")
        return readers[suffix](path)

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON (UTF-8; floats in ``repr`` precision, an exact round
        trip), with the column names of :meth:`csv_columns` beside (``columns``). Returns the path."""
        d = self.to_dict()
        qn, vn = self.state_names()
        d["columns"] = {"t": "t [s]", "q": list(qn), "v": list(vn),
                        **{f"input.{g}": self.input_headers(g) for g in self.inputs}}
        path = Path(path)
        path.write_text(_json_line(d, "to_json") + "\n", encoding="utf-8")
        return path

    @classmethod
    def from_json(cls, path) -> "Trajectory":
        """Read a file written by :meth:`to_json` (``schema``/``format_version`` required) and
        validate it as :meth:`from_npz` does."""
        where = _printable(str(path))
        _check_size(path, where)
        try:
            with open(path, "rb") as fh:
                raw = fh.read()
        except FileNotFoundError:
            raise TrajectoryFileError(f"{where}: no such file") from None
        except OSError:
            raise TrajectoryFileError(f"{where}: cannot read the file") from None
        try:
            d = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
        except UnicodeDecodeError:
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: it is not UTF-8 text") from None
        except json.JSONDecodeError as exc:
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: not valid JSON (line {exc.lineno}, "
                                      f"column {exc.colno})") from None
        except ValueError:  # NaN / Infinity
            raise TrajectoryFileError(f"{where}: cannot read the trajectory: it holds NaN or Infinity, "
                                      "which JSON does not allow and a trajectory may not hold") from None
        if not isinstance(d, dict):
            raise TrajectoryFileError(f"{where}: expected a JSON object with the fields of Trajectory.to_json")
        return cls.from_dict(d, where, require_version=True)

    def same_layout(self, other: "Trajectory") -> bool:
        """Whether ``other`` has the same fields, joints, input groups and column names."""
        return (self.q.shape[1] == other.q.shape[1] and self.v.shape[1] == other.v.shape[1]
                and self.joint_names == other.joint_names and self.joint_nq == other.joint_nq
                and self.input_names == other.input_names)


def _looks_pickled(path, exc) -> bool:
    """Whether a file ``np.load`` refused holds pickled data: an object array in an archive,
    or a pickle (protocol 2 or later starts with byte 0x80); numpy calls any other file a pickle."""
    if "Object arrays" in str(exc):
        return True
    try:
        with open(path, "rb") as fh:
            return fh.read(1) == b"\x80"
    except OSError:
        return False


def _state_columns(joint_names, joint_nq, joint_kinds) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Column names with units of ``q`` and ``v`` for these joints."""
    qn = ["x [m]", "y [m]", "z [m]", "qx", "qy", "qz", "qw"]
    vn = ["vx_b [m/s]", "vy_b [m/s]", "vz_b [m/s]", "wx_b [rad/s]", "wy_b [rad/s]", "wz_b [rad/s]"]
    for name, nq, kind in zip(joint_names, joint_nq, joint_kinds):
        qn += [f"{name} [{_joint_unit(kind, 0)}]"] if nq == 1 else [f"{name}.cos", f"{name}.sin"]
        vn.append(f"{name}_rate [{_joint_unit(kind, 1)}]")
    return tuple(qn), tuple(vn)


def _input_columns(group: str, names, kind: dict) -> list[str]:
    """Column names with units of an input group (``kind``: joint name → kind)."""
    prefix = _CSV_PREFIX.get(group, group + "_")
    out = []
    for name in names:
        if group == "joint_torques":
            unit = "N" if kind.get(name) == "prismatic" else "N·m"
        elif group == "joint_accelerations":
            unit = _joint_unit(kind.get(name, "revolute"), 2)
        elif group == "servo_command":
            unit = _joint_unit(kind.get(name, "revolute"), 0)
        else:
            unit = INPUT_UNITS.get(group, "")
        out.append(f"{prefix}{name} [{unit}]" if unit else f"{prefix}{name}")
    return out


def _slope_column(header: str) -> str:
    """``omega_r1 [rad/s]`` → ``omega_r1_slope [rad/s²]``: the column of a Hermite slope."""
    name, _, unit = header.partition(" [")
    unit = unit.rstrip("]")
    if unit.endswith("/s²"):
        unit = unit[:-3] + "/s³"
    elif unit.endswith("/s"):
        unit += "²"
    else:
        unit = (unit + "/s") if unit else "1/s"
    return f"{name}_slope [{unit}]"


def _json_line(d: dict, who: str) -> str:
    try:
        return json.dumps(d, ensure_ascii=False, allow_nan=False)
    except ValueError:
        raise ValueError(f"{who}: the trajectory's meta holds NaN or infinity, which JSON cannot hold") from None
    except TypeError as exc:
        raise ValueError(f"{who}: the trajectory's meta holds a value JSON cannot hold ({exc})") from None


def _no_constant(name):
    raise ValueError(name)


def _check_size(path, where: str) -> None:
    try:
        size = Path(path).stat().st_size
    except FileNotFoundError:
        raise TrajectoryFileError(f"{where}: no such file") from None
    except OSError:
        raise TrajectoryFileError(f"{where}: cannot read the file") from None
    if size > MAX_FILE_BYTES:
        raise TrajectoryFileError(f"{where}: cannot read the trajectory: the file has {size / 2**20:.0f} MiB, "
                                  f"more than the {MAX_FILE_BYTES / 2**20:.0f} MiB a trajectory file may hold")


def _check_version(header: dict, where: str) -> tuple[int, int]:
    """``(major, minor)`` of a file's header; raises for another schema or major version, or a
    header without them. Values read from the file are not echoed."""
    legacy = header.get("format")
    if legacy is not None and legacy != FORMAT:
        raise TrajectoryFileError(f"{where}: field 'format' does not carry the format tag {FORMAT!r} "
                                  "(not a file written by mavpin.trajectory, or another version)")
    if "schema" not in header and "format_version" not in header:
        if legacy == FORMAT:
            return 1, 0
        raise TrajectoryFileError(f"{where}: fields 'schema' and 'format_version' are missing (not a file "
                                  f"written by mavpin.trajectory: it writes schema {SCHEMA!r}, format_version "
                                  f"{FORMAT_VERSION!r})")
    if header.get("schema") != SCHEMA:
        raise TrajectoryFileError(f"{where}: field 'schema' is not {SCHEMA!r} (not a trajectory file of mavpin)")
    version = header.get("format_version")
    parts = version.split(".") if isinstance(version, str) else []
    if len(parts) != 2 or not all(p.isdigit() and len(p) <= 6 for p in parts):
        raise TrajectoryFileError(f"{where}: field 'format_version' must be a string MAJOR.MINOR such as "
                                  f"{FORMAT_VERSION!r}")
    major, minor = int(parts[0]), int(parts[1])
    if major > _MAJOR:
        raise TrajectoryFileError(f"{where}: field 'format_version' is {major}.{minor}, a newer major version "
                                  f"than this mavpin reads ({_MAJOR}.x); upgrade mavpin to read it")
    if major < _MAJOR:
        raise TrajectoryFileError(f"{where}: field 'format_version' is {major}.{minor}; this mavpin reads "
                                  f"{_MAJOR}.x only")
    return major, minor


def _csv_header(first: str, where: str) -> dict:
    if len(first) > _MAX_HEADER_LINE:
        raise TrajectoryFileError(f"{where}: line 1: the header line is longer than {_MAX_HEADER_LINE} characters")
    if not first.startswith("# "):
        raise TrajectoryFileError(f"{where}: line 1: expected the header line '# {{\"schema\": \"{SCHEMA}\", "
                                  "\"format_version\": ...}' (not a file written by Trajectory.to_csv)")
    try:
        header = json.loads(first[2:], parse_constant=_no_constant)
    except ValueError:
        raise TrajectoryFileError(f"{where}: line 1: the header after '# ' is not valid JSON") from None
    if not isinstance(header, dict):
        raise TrajectoryFileError(f"{where}: line 1: the header after '# ' is not a JSON object")
    _check_version(header, where)
    return header


def _csv_numbers(rows, width: int, where: str) -> np.ndarray:
    out = np.empty((len(rows), width))
    for r, row in enumerate(rows):
        if len(row) != width:
            raise TrajectoryFileError(f"{where}: line {r + 3}: {len(row)} values; the row of column names "
                                      f"has {width}")
        try:
            out[r] = [float(x) for x in row]
        except ValueError:
            c = next(i for i, x in enumerate(row) if not _is_number(x))
            raise TrajectoryFileError(f"{where}: line {r + 3}, column {c + 1}: not a number") from None
    return out


def _is_number(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _from_table(header: dict, names, data: np.ndarray, where: str, names_at: str) -> Trajectory:
    """A trajectory from the columns of a CSV or Parquet file and its header (the column names
    the header implies are checked; columns after them are ignored)."""
    try:
        jn = [str(x) for x in header.get("joint_names", ())]
        jq = [int(x) for x in header.get("joint_nq", ())]
        jk = [str(x) for x in header.get("joint_kinds", ())]
        ins = {str(g): (tuple(str(n) for n in x["names"]), str(x["rule"]), bool(x.get("slopes")))
               for g, x in (header.get("inputs") or {}).items()}
    except (TypeError, ValueError, KeyError, AttributeError):
        raise TrajectoryFileError(f"{where}: the header's fields 'joint_names'/'joint_nq'/'joint_kinds'/"
                                  "'inputs' are malformed (each input group needs 'names' and 'rule')") from None
    if not (len(jn) == len(jq) == len(jk)):
        raise TrajectoryFileError(f"{where}: the header's 'joint_names', 'joint_nq' and 'joint_kinds' must "
                                  "have one entry per joint")
    qn, vn = _state_columns(jn, jq, jk)
    kind = dict(zip(jn, jk))
    expected = ["t [s]", *qn, *vn]
    spans = {"t": (0, 1), "q": (1, 1 + len(qn)), "v": (1 + len(qn), len(expected))}
    for g, (gnames, _, has_slopes) in ins.items():
        cols = _input_columns(g, gnames, kind)
        spans[f"input.{g}"] = (len(expected), len(expected) + len(cols))
        expected += cols
        if has_slopes:
            spans[f"slope.{g}"] = (len(expected), len(expected) + len(cols))
            expected += [_slope_column(c) for c in cols]
    if len(names) < len(expected):
        raise TrajectoryFileError(f"{where}: {names_at}: {len(names)} columns; the header's joints and inputs "
                                  f"need {len(expected)} ({', '.join(expected[:3])}, ...)")
    for i, want in enumerate(expected):
        if names[i] != want:
            raise TrajectoryFileError(f"{where}: {names_at}: column {i + 1} should be named {want!r} "
                                      "(the schema's name with its unit), as the header's joints and inputs imply")
    if data.shape[0] == 0:
        raise TrajectoryFileError(f"{where}: field 't' is empty (no rows of samples)")
    cut = {k: data[:, a:b] for k, (a, b) in spans.items()}
    arrays = {"t": cut["t"][:, 0], "q": cut["q"], "v": cut["v"]}
    groups = {g: (cut[f"input.{g}"], gnames, rule, cut.get(f"slope.{g}") if has else None)
              for g, (gnames, rule, has) in ins.items()}
    return _build(arrays, jn, jq, jk, groups, header.get("meta", {}), where)


def _pyarrow(who: str):
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError:
        raise ModuleNotFoundError(f"{who}: Parquet files need pyarrow, which is not installed "
                                  "(pip install 'mavpin[parquet]')") from None
    return pa, pq


def _kind_of(jmodel, nq: int) -> str:
    """``"revolute"``, ``"prismatic"`` or ``"continuous"`` of a Pinocchio joint model."""
    if nq == 2:
        return "continuous"
    return "prismatic" if "P" in jmodel.shortname().replace("JointModel", "")[:1] else "revolute"


def _build(arrays, joint_names, joint_nq, joint_kinds, groups, meta, where) -> Trajectory:
    inputs, names, rules, slopes = {}, {}, {}, {}
    for g, (a, n, r, s) in groups.items():
        inputs[g], names[g], rules[g] = a, tuple(str(x) for x in n), r
        if s is not None:
            slopes[g] = s
    try:
        jn = tuple(str(x) for x in joint_names)
        jq = tuple(int(x) for x in joint_nq)
        jk = tuple(str(x) for x in joint_kinds)
    except (TypeError, ValueError):
        raise TrajectoryFileError(f"{where}: fields 'joint_names'/'joint_nq'/'joint_kinds' are malformed") from None
    if not isinstance(meta, dict):
        raise TrajectoryFileError(f"{where}: field 'meta' must be a dictionary")
    traj = object.__new__(Trajectory)
    for k, x in (("t", arrays["t"]), ("q", arrays["q"]), ("v", arrays["v"]), ("joint_names", jn),
                 ("joint_nq", jq), ("joint_kinds", jk), ("inputs", inputs), ("input_names", names),
                 ("input_rules", rules), ("input_slopes", slopes), ("meta", dict(meta))):
        object.__setattr__(traj, k, x)
    _validate(traj, where)
    return traj


def _float_array(where, name, x, ndim):
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryFileError(f"{where}: field {name!r} is not an array of numbers") from None
    if a.ndim != ndim:
        raise TrajectoryFileError(f"{where}: field {name!r} has shape {a.shape}; expected {ndim} dimensions")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise TrajectoryFileError(f"{where}: field {name!r} holds a non-finite value "
                                  f"{float(a[tuple(bad)])!r} at index {tuple(int(i) for i in bad)}")
    a.setflags(write=False)
    return a


def _validate(tr: Trajectory, where: str) -> None:
    """Check and freeze every field of ``tr`` (``where`` names the origin in errors)."""
    set_ = object.__setattr__
    t = _float_array(where, "t", tr.t, 1)
    K = t.size
    if K < 1:
        raise TrajectoryFileError(f"{where}: field 't' is empty")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise TrajectoryFileError(f"{where}: field 't' is not strictly increasing (t[{k}] = {t[k]!r}, "
                                  f"t[{k + 1}] = {t[k + 1]!r})")
    jn, jq = tuple(tr.joint_names), tuple(tr.joint_nq)
    jk = tuple(tr.joint_kinds) or tuple("continuous" if n == 2 else "revolute" for n in jq)
    if not (len(jn) == len(jq) == len(jk)) or any(n not in (1, 2) for n in jq):
        raise TrajectoryFileError(f"{where}: fields 'joint_names' {list(jn)}, 'joint_nq' {list(jq)} and "
                                  f"'joint_kinds' {list(jk)} must have one entry per joint, nq 1 or 2")
    if any(k not in ("revolute", "prismatic", "continuous") for k in jk):
        raise TrajectoryFileError(f"{where}: field 'joint_kinds' {list(jk)}: each must be 'revolute', "
                                  "'prismatic' or 'continuous'")
    nq, nv = 7 + sum(jq), 6 + len(jq)
    q = _float_array(where, "q", tr.q, 2)
    v = _float_array(where, "v", tr.v, 2)
    if q.shape != (K, nq):
        raise TrajectoryFileError(f"{where}: field 'q' has shape {q.shape}; {K} times and a free flyer "
                                  f"with joints {list(jn)} need ({K}, {nq})")
    if v.shape != (K, nv):
        raise TrajectoryFileError(f"{where}: field 'v' has shape {v.shape}; expected ({K}, {nv})")
    norm = np.linalg.norm(q[:, 3:7], axis=1)
    if np.any(np.abs(norm - 1.0) > _UNIT_QUATERNION_TOL):
        k = int(np.argmax(np.abs(norm - 1.0)))
        raise TrajectoryFileError(f"{where}: field 'q': the quaternion q[{k}, 3:7] has norm {norm[k]:.9g}, "
                                  f"not 1 (tolerance {_UNIT_QUATERNION_TOL:g})")
    i = 7
    for name, n in zip(jn, jq):
        if n == 2:
            c = np.hypot(q[:, i], q[:, i + 1])
            if np.any(np.abs(c - 1.0) > _UNIT_QUATERNION_TOL):
                raise TrajectoryFileError(f"{where}: field 'q': continuous joint {name!r} has "
                                          f"(cos, sin) of norm {c[np.argmax(np.abs(c - 1))]:.9g}, not 1")
        i += n
    inputs, names, rules, slopes = {}, {}, {}, {}
    for g, a in dict(tr.inputs).items():
        label = f"input.{g}"
        a = _float_array(where, label, a, 2)
        n = tuple(str(x) for x in tr.input_names.get(g, ()))
        if a.shape != (K, len(n)):
            raise TrajectoryFileError(f"{where}: field {label!r} has shape {a.shape}; {K} times and the "
                                      f"names {list(n)} need ({K}, {len(n)})")
        rule = tr.input_rules.get(g)
        if rule not in HOLD_RULES:
            raise TrajectoryFileError(f"{where}: input {g!r} has hold rule {rule!r}; use one of {HOLD_RULES}")
        if rule == "hermite":
            if g not in tr.input_slopes:
                raise TrajectoryFileError(f"{where}: input {g!r} has the 'hermite' rule but no slopes "
                                          f"(field 'slope.{g}')")
        if g in tr.input_slopes:
            s = _float_array(where, f"slope.{g}", tr.input_slopes[g], 2)
            if s.shape != a.shape:
                raise TrajectoryFileError(f"{where}: field 'slope.{g}' has shape {s.shape}; expected {a.shape}")
            slopes[g] = s
        inputs[g], names[g], rules[g] = a, n, rule
    extra = set(tr.input_names) - set(inputs)
    if extra:
        raise TrajectoryFileError(f"{where}: input names given for groups {sorted(extra)} without values")
    for k, x in (("t", t), ("q", q), ("v", v), ("joint_names", jn), ("joint_nq", jq), ("joint_kinds", jk),
                 ("inputs", inputs), ("input_names", names), ("input_rules", rules),
                 ("input_slopes", slopes), ("meta", dict(tr.meta))):
        set_(tr, k, x)
