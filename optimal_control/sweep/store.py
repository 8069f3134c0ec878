"""The results of a sweep: a Parquet dataset of rows, appended as tasks finish.

Layout of the results folder ``OUT``::

    OUT/spec.toml                      the spec the rows belong to (copied at the first run)
    OUT/rows/part-*.parquet            the rows: one file per flush, written atomically
    OUT/trajectories/VARIANT/TASK.parquet   each plan's and flight's trajectory (docs/trajectory-format.md)
    OUT/variants/VARIANT.urdf (.toml)  the variant's vehicle files, as loaded
    OUT/summary.png                    the summary figure (optimal_control.sweep.figure)

Every part file is written to a temporary name in ``rows/`` and renamed into place
(``os.replace``, atomic on one filesystem), so a reader never sees half a file, and a row is
either in exactly one part or in none: a resumed run (:meth:`RowStore.finished`) skips the rows
that are in, and computes the others again. One client writes a folder at a time (an
exclusive ``flock`` on ``OUT/.lock``). Each part carries the spec's text and SHA-256 in its
Parquet key-value metadata (``mavpin.sweep.spec``, ``mavpin.sweep.spec_sha256``).
"""
from __future__ import annotations

import fcntl
import math
import os
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from .spec import Spec


class StoreError(ValueError):
    """A results folder that cannot be used (another spec's rows, another writer, ...)."""


# figure columns of each task kind: (name, arrow type)
LOAD_COLUMNS = (("mass_kg", pa.float64()), ("rotors", pa.int64()), ("joints", pa.int64()))
HOVER_COLUMNS = (("feasible", pa.bool_()), ("power_W", pa.float64()), ("speed_margin", pa.float64()),
                 ("thrust_to_weight", pa.float64()))
ALLOCATION_COLUMNS = (("rank", pa.int64()), ("sigma_min", pa.float64()), ("condition", pa.float64()))
TRIM_COLUMNS = (("success", pa.bool_()), ("power_W", pa.float64()), ("pitch_rad", pa.float64()))
PLAN_COLUMNS = (("success", pa.bool_()), ("objective", pa.float64()), ("objective_over_hover", pa.float64()),
                ("iterations", pa.int64()), ("solve_time_s", pa.float64()), ("build_time_s", pa.float64()),
                ("replay_position_error_m", pa.float64()), ("failures", pa.string()),
                ("stage_code", pa.string()), ("trajectory", pa.string()))
FLY_COLUMNS = (("success", pa.bool_()), ("final_position_error_m", pa.float64()),
               ("rms_position_error_m", pa.float64()), ("max_position_error_m", pa.float64()),
               ("saturation_fraction", pa.float64()), ("electrical_energy_J", pa.float64()),
               ("controller", pa.string()), ("trajectory", pa.string()))
CUSTOM_COLUMNS = (("value", pa.float64()), ("figures", pa.string()))


def schema(spec: Spec, custom=()) -> pa.Schema:
    """The columns of a spec's rows (the same in every part file): identity, parameters
    ``param.NAME`` [their unit], the row's ``status`` and first ``error``, the worker, and per
    task ``TASK.status``, ``TASK.error``, ``TASK.time_s`` [s] and its figures."""
    from .spec import trim_name

    fields = [("variant", pa.string()), ("index", pa.int64()), ("spec_sha256", pa.string()),
              ("vehicle_file", pa.string())]
    fields += [(f"param.{p.name}", pa.float64()) for p in spec.parameters]
    fields += [("status", pa.string()), ("error", pa.string()), ("worker", pa.string()), ("pid", pa.int64()),
               ("time_s", pa.float64()), ("cpu_s", pa.float64()), ("finished_unix_s", pa.float64())]
    tasks = [("load", LOAD_COLUMNS)]
    if spec.tasks.hover:
        tasks.append(("hover", HOVER_COLUMNS))
    if spec.tasks.allocation:
        tasks.append(("allocation", ALLOCATION_COLUMNS))
    tasks += [(trim_name(v), TRIM_COLUMNS) for v in spec.tasks.trim]
    tasks += [(p.name, PLAN_COLUMNS) for p in spec.tasks.plans]
    tasks += [(f.name, FLY_COLUMNS) for f in getattr(spec.tasks, "flights", ())]
    tasks += [(name, CUSTOM_COLUMNS) for name in custom]
    for name, cols in tasks:
        fields += [(f"{name}.status", pa.string()), (f"{name}.error", pa.string()), (f"{name}.time_s", pa.float64())]
        fields += [(f"{name}.{c}", t) for c, t in cols]
    units = {f"param.{p.name}": p.unit for p in spec.parameters if p.unit}
    return pa.schema([pa.field(n, t, metadata={"unit": units[n]} if n in units else None) for n, t in fields])


class RowStore:
    """The row dataset of one results folder (see module docstring)."""

    def __init__(self, out: Path, spec: Spec, custom=(), fresh: bool = False):
        self.out = Path(out)
        self.spec = spec
        self.schema = schema(spec, custom)
        self.rows_dir = self.out / "rows"
        self._seq = 0
        self._lock = None
        self.out.mkdir(parents=True, exist_ok=True)
        self._take_lock()
        saved = self.out / "spec.toml"
        if saved.exists() and not fresh:
            old = saved.read_text(encoding="utf-8")
            if old != spec.text:
                self.release()
                raise StoreError(f"{self.out} holds the rows of another spec (its spec.toml differs from "
                                 f"{spec.file.name}); give another --out folder, or --fresh to discard those rows")
        if fresh and self.rows_dir.exists():
            for f in self.rows_dir.glob("*.parquet"):
                f.unlink()
        self.rows_dir.mkdir(exist_ok=True)
        for f in self.rows_dir.glob(".tmp-*"):  # a write interrupted by a killed client
            f.unlink(missing_ok=True)
        saved.write_text(spec.text, encoding="utf-8")

    def _take_lock(self):
        self._lock = open(self.out / ".lock", "a+")
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            self._lock = None
            raise StoreError(f"another sweep is writing to {self.out} (its .lock is held); wait for it or "
                             "give another --out folder") from None

    def release(self):
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    def parts(self) -> list[Path]:
        return sorted(self.rows_dir.glob("part-*.parquet"))

    def finished(self) -> set:
        """The variant ids of the rows already written."""
        done = set()
        for f in self.parts():
            done.update(pq.read_table(f, columns=["variant"]).column("variant").to_pylist())
        return done

    def append(self, rows: list[dict]) -> Path | None:
        """Write ``rows`` as one new part file (atomically); returns it."""
        if not rows:
            return None
        cols = {}
        for field in self.schema:
            vals = [r.get(field.name) for r in rows]
            if pa.types.is_floating(field.type):
                vals = [None if v is None else float(v) for v in vals]
            cols[field.name] = pa.array(vals, type=field.type)
        table = pa.Table.from_pydict(cols, schema=self.schema).replace_schema_metadata(
            {"mavpin.sweep.spec": self.spec.text, "mavpin.sweep.spec_sha256": self.spec.sha256,
             "mavpin.sweep.format": "1"})
        self._seq += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._seq:06d}.parquet"
        tmp = self.rows_dir / f".tmp-{name}"
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, self.rows_dir / name)
        return self.rows_dir / name

    def read(self) -> pa.Table:
        """Every row written so far (one table, rows in the order written)."""
        return read_rows(self.out)


def read_rows(out) -> pa.Table:
    """The rows of the results folder ``out`` as one :class:`pyarrow.Table`."""
    parts = sorted((Path(out) / "rows").glob("part-*.parquet"))
    if not parts:
        raise StoreError(f"{out} has no rows yet (no rows/part-*.parquet)")
    return pa.concat_tables([pq.read_table(f) for f in parts])


def clean(value):
    """A value as a column takes it (NaN stays NaN; numpy scalars become Python numbers)."""
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and math.isinf(value):
        return value
    return value
