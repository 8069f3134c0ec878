"""``run_sweep``: a spec's variants through their tasks on Dask, rows into Parquet, resumable.

The client (this process) reads the spec, makes each variant's files (written to
``OUT/variants/`` and sent to the worker with the task), submits the tasks through
:class:`~optimal_control.sweep.runner.Cluster`, and appends the rows to
:class:`~optimal_control.sweep.store.RowStore` as they come back (buffered for at most
:data:`FLUSH_SECONDS` or :data:`FLUSH_ROWS` rows). Only the client writes the results folder, so
remote workers need no shared filesystem.

**Resume**: a variant whose row is already in the dataset is not submitted again; rows that
were computed but not yet written when the client stopped are computed again. **Exactly
once**: a row is written by the client when its future finishes, each future once, and a
retried task (its worker died) returns one result; so no row is written twice.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from .address import AddressError
from .expressions import ExpressionError
from .runner import KILLED, Cluster, Progress
from .spec import Spec, load_spec
from .store import RowStore, read_rows
from .tasks import STATUSES, run_variant

FLUSH_SECONDS = 1.0
FLUSH_ROWS = 64


class SweepInterrupted(RuntimeError):
    """The sweep was interrupted (``KeyboardInterrupt``); the rows written so far are kept."""

    def __init__(self, result: "SweepResult"):
        self.result = result
        super().__init__(f"interrupted: {result.written} rows written this run, {result.done} of "
                         f"{result.total} in {result.out}; run the same spec again to resume")


@dataclass
class SweepResult:
    """What a run did: ``total`` variants, ``skipped`` (already in the dataset), ``written``
    this run, ``counts`` of the written rows by status, the folder, the compute, the wall time."""

    out: Path
    total: int
    skipped: int = 0
    written: int = 0
    counts: dict = field(default_factory=lambda: {s: 0 for s in STATUSES})
    compute: str = ""
    wall_s: float = 0.0
    figure: Path | None = None

    @property
    def done(self) -> int:
        return self.skipped + self.written

    @property
    def failed(self) -> int:
        return self.written - self.counts.get("ok", 0)

    def rows(self):
        """Every row of the folder (:func:`optimal_control.sweep.store.read_rows`)."""
        return read_rows(self.out)

    def summary(self) -> str:
        c = ", ".join(f"{n} {s}" for s, n in self.counts.items() if n)
        rate = self.written / self.wall_s if self.wall_s > 0 else 0.0
        return (f"sweep: {self.done}/{self.total} rows in {self.out / 'rows'} ({self.skipped} already there, "
                f"{self.written} new: {c or 'none'}); {self.wall_s:.1f} s, {rate:.2f} rows/s on {self.compute}")


def variant_id(spec: Spec, index: int, point: dict) -> str:
    """``NNNNNN-HASH``: the variant's index in the design and a hash of its parameter values, the
    base vehicle and the tasks (a different spec gives different ids)."""
    h = hashlib.sha256(json.dumps({"base": spec.base.urdf_file.name, "vehicle": spec.vehicle, "point": point,
                                   "tasks": repr(spec.tasks)}, sort_keys=True).encode()).hexdigest()
    return f"{index:06d}-{h[:10]}"


def _killed_row(spec: Spec, custom, base: dict, error: str, allowed: int | None) -> dict:
    msg = (f"the task was running on every worker that died while running it ({'more than ' + str(allowed) if allowed is not None else 'too many'}); "
           "recorded as failed, not retried again" if error == KILLED else f"the task failed on the worker: {error}")
    row = dict(base, status="killed" if error == KILLED else "error", error=msg)
    for name in spec.tasks.names() + [n for n, _ in custom]:
        row[f"{name}.status"], row[f"{name}.error"] = ("killed" if error == KILLED else "error"), msg
    return row


def run_sweep(spec, *, out=None, scheduler: str | None = None, workers: int | None = None, serial: bool = False,
              fresh: bool = False, progress=True, custom=(), allowed_failures: int = 2, figure: bool = True,
              limit: int | None = None, cluster: Cluster | None = None) -> SweepResult:
    """Run a sweep; returns :class:`SweepResult` (raises :class:`SweepInterrupted` on Ctrl-C,
    :class:`~optimal_control.sweep.spec.SpecError` for a bad spec,
    :class:`~optimal_control.sweep.store.StoreError` for an unusable results folder and
    :class:`~optimal_control.sweep.runner.ClusterError` for a cluster it cannot start or reach).

    ``spec``: a :class:`Spec` or the path of a spec file; ``out`` the results folder (default the
    spec's); ``scheduler`` ``"tcp://HOST:PORT"`` of a running cluster (default: an embedded
    ``LocalCluster``, ``workers`` processes, default one per core); ``serial``: in this process;
    ``fresh``: discard the rows already in ``out``; ``progress``: a line on stderr (or a
    :class:`~optimal_control.sweep.runner.Progress`-like stream, or ``False``); ``custom``:
    ``[(name, function(vehicle, path) -> number or dict)]`` extra tasks (Python API only; the
    function must be importable on the workers); ``allowed_failures``: worker deaths a task may
    cause before it is recorded as ``killed`` (embedded cluster); ``figure``: write
    ``OUT/summary.png``; ``limit``: run at most this many of the missing variants (a quick look);
    ``cluster``: an open :class:`~optimal_control.sweep.runner.Cluster` to run on (kept open: several
    sweeps on one cluster; ``scheduler``, ``workers``, ``serial`` are then ignored).
    """
    t0 = time.perf_counter()
    if not isinstance(spec, Spec):
        spec = load_spec(spec, out=out)
    elif out is not None:
        spec.out = Path(out)
    custom = tuple(custom)
    for name, fn in custom:
        if name in spec.tasks.names() or not name.isidentifier():
            raise ValueError(f"custom task name {name!r} must be an identifier and differ from the spec's tasks")
    store = RowStore(spec.out, spec, [n for n, _ in custom], fresh=fresh)
    try:
        return _run(spec, store, scheduler, workers, serial, progress, custom, allowed_failures, figure, limit, t0,
                    cluster)
    finally:
        store.release()


def _run(spec, store, scheduler, workers, serial, progress, custom, allowed_failures, figure, limit, t0, open_cluster):
    points = spec.points()
    ids = [variant_id(spec, i, p) for i, p in enumerate(points)]
    finished = store.finished() & set(ids)
    todo = [i for i, v in enumerate(ids) if v not in finished]
    if limit is not None:
        todo = todo[:max(0, int(limit))]
    result = SweepResult(spec.out, len(points), skipped=len(finished))
    variants = spec.out / "variants"
    buffer: list = []
    last_flush = [time.perf_counter()]

    def flush():
        store.append(buffer)
        result.written += len(buffer)
        buffer.clear()
        last_flush[0] = time.perf_counter()

    def base_row(i):
        row = {"variant": ids[i], "index": i, "spec_sha256": spec.sha256}
        row.update({f"param.{k}": v for k, v in points[i].items()})
        return row

    def items():
        for i in todo:
            try:
                assignments = spec.assignments(points[i])
                files = spec.base.texts(ids[i], assignments)
            except (ExpressionError, AddressError) as exc:  # a value it cannot give: a row, not a dead sweep
                on_result(i, None, f"the variant cannot be made: {exc}")
                if bar is not None:
                    bar.add(False)
                continue
            variants.mkdir(parents=True, exist_ok=True)
            for name, text in files.items():
                (variants / name).write_text(text, encoding="utf-8")
            load = next(n for n in files if n.endswith(".toml")) if len(files) > 1 else next(iter(files))
            yield i, {"variant": ids[i], "index": i, "files": files, "load": load, "tasks": spec.tasks,
                      "custom": custom}

    def on_result(i, row, error):
        base = base_row(i)
        load = f"variants/{ids[i]}.toml" if spec.base.sidecar is not None else f"variants/{ids[i]}.urdf"
        base["vehicle_file"] = load
        if row is None:
            row = _killed_row(spec, custom, base, error, allowed_failures if not scheduler else None)
            if str(error).startswith("the variant cannot be made"):
                row["error"] = error
                for name in spec.tasks.names() + [n for n, _ in custom]:
                    row[f"{name}.status"], row[f"{name}.error"] = ("error", error) if name == "load" else (
                        "skipped", "not run: the variant does not load")
        else:
            trajectories = row.pop("_trajectories", {})
            for plan, traj in trajectories.items():
                from mavpin.trajectory import Trajectory

                rel = Path("trajectories") / ids[i] / f"{plan}.parquet"
                (spec.out / rel).parent.mkdir(parents=True, exist_ok=True)
                Trajectory.from_dict(traj).to_parquet(spec.out / rel)
                row[f"{plan}.trajectory"] = str(rel)
            row = {**base, **row}
        row["finished_unix_s"] = time.time()
        result.counts[row["status"]] = result.counts.get(row["status"], 0) + 1
        buffer.append(row)
        if len(buffer) >= FLUSH_ROWS or time.perf_counter() - last_flush[0] >= FLUSH_SECONDS:
            flush()

    bar = None
    if progress is True:
        bar = Progress(len(todo), skipped=len(finished))
    elif progress not in (False, None):
        bar = progress if isinstance(progress, Progress) else Progress(len(todo), stream=progress,
                                                                        skipped=len(finished))
    try:
        if todo:
            with (contextlib.nullcontext(open_cluster) if open_cluster is not None else
                  Cluster(scheduler, workers, serial=serial, allowed_failures=allowed_failures)) as cluster:
                result.compute = cluster.describe()
                cluster.run(run_variant, items(), on_result, progress=bar,
                            ok=lambda r: r is not None and r.get("status") == "ok")
        else:
            result.compute = "nothing to run"
    except KeyboardInterrupt:
        flush()
        result.wall_s = time.perf_counter() - t0
        raise SweepInterrupted(result) from None
    finally:
        if buffer:
            flush()
    if bar is not None:
        bar.show(force=True)
    result.wall_s = time.perf_counter() - t0
    if figure and result.done == result.total and result.total:
        try:
            from .figure import summary_figure

            result.figure = summary_figure(spec, store.read(), spec.out / "summary.png")
        except ImportError:
            result.figure = None
    return result
