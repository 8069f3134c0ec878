"""Running tasks on Dask: an embedded ``LocalCluster`` by default, or an existing cluster.

:class:`Cluster` opens the compute: by default a ``distributed.LocalCluster`` of worker
*processes*, one per core, one thread each (CasADi and IPOPT hold the GIL; a process per core is
what runs them in parallel), on 127.0.0.1 with no dashboard; ``scheduler="tcp://HOST:PORT"``
connects to a running ``dask scheduler`` and its workers instead (they must have mavpin
installed, the same version). The embedded workers import mavpin, Pinocchio and CasADi while the
cluster starts. ``serial=True`` runs every task in this process, one after the
other (the reference of the benchmark, and a debugging aid).

:meth:`Cluster.run` keeps as many tasks submitted as the cluster has threads (re-read from the
scheduler as workers die and come back; ``window`` fixes the number instead), hands every result
to a callback as it arrives (``distributed.as_completed``) and shows :class:`Progress`. Memory
stays bounded for 10⁵ variants, and no task waits on a worker behind another one: see below.

Fault tolerance is Dask's: a worker that dies takes its running tasks back to the scheduler,
which gives them to other workers; a task that was running on ``allowed_failures + 1`` workers
that died is given up (``distributed.KilledWorker``) and reported to the callback as killed —
it is not retried forever. With an embedded cluster ``allowed_failures`` sets
``distributed.scheduler.allowed-failures``; an existing scheduler uses its own setting (default 3).
A worker's death counts against *every* task the scheduler had
assigned to it, running or waiting behind the running one (``Scheduler.remove_worker`` marks all
of ``WorkerState.processing`` suspicious), so a task that waited behind a crashing one could be
given up with it. Two things keep a worker to the tasks it runs: the embedded scheduler sets
``distributed.scheduler.worker-saturation = 1.0`` (start an existing scheduler with
``DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION=1.0`` for the same), which queues a large group
of tasks on the scheduler; and the submission window is the number of threads, which covers what
that queue does not: a group no larger than twice the threads (a small sweep, the tail of a large
one) is not queued but sent to the workers at once (measured with Dask 2026.11: four tasks on two
one-thread workers, two assigned to each). The embedded workers run
without Dask's statistical profiler (``distributed.worker.profile.enabled = False``;
``worker_profile=True`` keeps it): it samples the task thread's stack every 10 ms and needs the
GIL each time, which a CasADi/IPOPT task holds — measured side by side on this 2-core machine, 24
plan variants took 26.6-32.3 s without it and 35.7-45.3 s with it (the machine was shared). Start
the workers of an existing cluster with ``DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False`` for
the same.
"""
from __future__ import annotations

import logging
import os
import re
import signal
import sys
import threading
import time
from typing import Callable, Iterable

KILLED = "killed"
SCHEDULER_RE = re.compile(r"^(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")


class ClusterError(RuntimeError):
    """The cluster cannot be started or reached (one line)."""


class Progress:
    """Tasks done, failed, rate and ETA, on one line of ``stream`` (redrawn in place on a
    terminal, else printed every ``every`` seconds and at the end)."""

    def __init__(self, total: int, label: str = "sweep", stream=None, every: float = 5.0, skipped: int = 0):
        self.total, self.label, self.skipped = total, label, skipped
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every = 0.5 if self.tty else every
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._final_shown = False

    def add(self, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        self.show()

    def line(self) -> str:
        dt = time.perf_counter() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        skip = f", {self.skipped} already done" if self.skipped else ""
        return (f"{self.label}: {self.done}/{self.total} done, {self.failed} failed{skip}, {rate:.2f}/s, "
                f"ETA {eta if left else '0 s'}, {dt:.0f} s elapsed")

    def show(self, force: bool = False) -> None:
        if self.stream is None:
            return
        now = time.perf_counter()
        final = self.done >= self.total
        if (final and self._final_shown) or (not force and not final and now - self._last < self.every):
            return
        self._final_shown = final
        self._last = now
        if self.tty:
            end = "\n" if force or self.done >= self.total else ""
            print("\r" + self.line() + "\033[K", end=end, file=self.stream, flush=True)
        else:
            print(self.line(), file=self.stream, flush=True)


class Cluster:
    """The compute of a sweep (see module docstring); a context manager."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None, *, serial: bool = False,
                 allowed_failures: int = 2, quiet: bool = True, worker_profile: bool = False):
        self.scheduler, self.serial, self.allowed_failures, self.quiet = scheduler, serial, allowed_failures, quiet
        self.worker_profile = bool(worker_profile)
        self.workers = workers
        self.client = self.cluster = None
        self._config = None

    def __enter__(self) -> "Cluster":
        if self.serial:
            return self
        if self.scheduler is not None and not SCHEDULER_RE.match(str(self.scheduler)):
            from mavpin.description.errors import printable

            raise ClusterError(f"--scheduler {printable(str(self.scheduler))[:200]!r} is not a scheduler address; "
                               "give tcp://HOST:PORT (or tls://HOST:PORT), e.g. tcp://127.0.0.1:8786")
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:
            raise ClusterError("Dask is not installed: pip install 'dask[distributed]' (or the mavpin[sweep] "
                               "extra)") from None
        if self.quiet:
            for name in ("distributed", "distributed.scheduler", "distributed.worker", "distributed.nanny",
                         "distributed.core", "distributed.client"):
                logging.getLogger(name).setLevel(logging.CRITICAL)
        try:
            if self.scheduler:
                self.client = Client(self.scheduler, timeout="10s")
            else:
                n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
                self._config = dask.config.set({"distributed.scheduler.allowed-failures": int(self.allowed_failures),
                                                "distributed.scheduler.worker-saturation": 1.0,
                                                "distributed.worker.daemon": False,
                                                "distributed.worker.profile.enabled": self.worker_profile})
                self._config.__enter__()
                self.cluster = LocalCluster(n_workers=int(self.workers or n), threads_per_worker=1, processes=True,
                                            host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                            silence_logs=logging.CRITICAL if self.quiet else logging.WARNING)
                self.client = Client(self.cluster)
                self.client.run(_warm_worker)  # imports (seconds) at start-up, not in the first tasks
        except (OSError, TimeoutError, ValueError, RuntimeError) as exc:  # RuntimeError: a worker that did not start
            self.__exit__(None, None, None)
            where = f"the scheduler {self.scheduler}" if self.scheduler else "a local Dask cluster"
            raise ClusterError(f"cannot reach {where}: {' '.join(str(exc).split()) or type(exc).__name__}") from None
        return self

    def __exit__(self, *exc):
        for thing in (self.client, self.cluster):
            if thing is not None:
                try:
                    thing.close()
                except Exception:  # noqa: BLE001 - closing a broken connection
                    pass
        self.client = self.cluster = None
        if self._config is not None:
            self._config.__exit__(None, None, None)
            self._config = None

    @property
    def threads(self) -> int:
        """Tasks that run at once (1 in serial mode)."""
        if self.client is None:
            return 1
        return max(1, sum(self.client.nthreads().values()))

    def describe(self) -> str:
        if self.client is None:
            return "serial (this process)"
        n = len(self.client.nthreads())
        kind = f"scheduler {self.scheduler}" if self.scheduler else "local cluster"
        return f"{kind}, {n} worker{'s' if n != 1 else ''}, {self.threads} thread{'s' if self.threads != 1 else ''}"

    def run(self, fn: Callable, items: Iterable, on_result: Callable, *, window: int | None = None,
            progress: Progress | None = None, ok: Callable = lambda r: True) -> None:
        """Run ``fn(payload)`` for every ``(key, payload)`` of ``items`` and call
        ``on_result(key, result, error)`` as each finishes: ``error`` is ``None``, ``"killed"``
        (the task killed ``allowed_failures + 1`` workers) or the one-line text of an exception
        that escaped ``fn``. ``KeyboardInterrupt`` cancels what is still running and propagates
        (the results already handed over stay handed over)."""
        items = iter(items)
        if self.client is None:
            for key, payload in items:
                try:
                    result, error = fn(payload), None
                except Exception as exc:  # noqa: BLE001
                    result, error = None, _one_line(exc)
                on_result(key, result, error)
                if progress:
                    progress.add(error is None and ok(result))
            return
        from distributed import as_completed

        keys, live = {}, {}
        ac = as_completed([], with_results=False)
        exhausted: list = []

        def capacity() -> int:
            if window:
                return int(window)
            try:  # one small request to the scheduler (totals only, no per-worker records)
                return max(1, int(self.client.scheduler_info(n_workers=0).get("total_threads") or 1))
            except (OSError, TimeoutError):
                return max(1, len(live))

        def top_up() -> None:
            """Submit until as many tasks are live as the cluster has threads now."""
            if exhausted:
                return
            n = capacity()
            while not exhausted and len(live) < n:
                try:
                    key, payload = next(items)
                except StopIteration:
                    exhausted.append(True)
                    return
                fut = self.client.submit(fn, payload, key=f"mavpin-{key}-{time.time_ns()}", pure=False, retries=0)
                keys[fut.key] = key
                live[fut.key] = fut
                ac.add(fut)

        # Ctrl-C (SIGINT) sets a flag that the loop turns into KeyboardInterrupt at its own safe
        # point: raised inside Dask's or pyarrow's code it can be swallowed there (seen under load);
        # a second Ctrl-C raises at once
        interrupted: list = []

        def on_sigint(signum, frame):
            if interrupted:
                raise KeyboardInterrupt
            interrupted.append(signum)

        old_handler = None
        if threading.current_thread() is threading.main_thread() and \
                signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            old_handler = signal.signal(signal.SIGINT, on_sigint)
        try:
            top_up()
            while not ac.is_empty():
                if interrupted:
                    raise KeyboardInterrupt
                batch = ac.next_batch(block=False)
                if not batch:
                    with ac.thread_condition:  # notified when a future completes
                        ac.thread_condition.wait(timeout=0.05)
                    if progress:
                        progress.show()
                    top_up()  # a worker that came back
                    continue
                for fut in batch:
                    key = keys.pop(fut.key)
                    live.pop(fut.key, None)
                    result = error = None
                    if fut.status == "finished":
                        result = fut.result()
                    else:
                        exc = fut.exception()
                        error = KILLED if type(exc).__name__ == "KilledWorker" else _one_line(exc)
                    fut.release()
                    on_result(key, result, error)
                    if progress:
                        progress.add(error is None and ok(result))
                top_up()
        except BaseException:
            for fut in list(live.values()):
                fut.cancel()
            raise
        finally:
            if old_handler is not None:
                signal.signal(signal.SIGINT, old_handler)


def _warm_worker() -> None:
    """Import what every task needs (mavpin, Pinocchio, CasADi, the planner): done on each
    embedded worker while the cluster starts, so its first task runs as fast as the others."""
    import casadi  # noqa: F401
    import pinocchio  # noqa: F401

    import mavpin  # noqa: F401
    from optimal_control import solve  # noqa: F401
    from optimal_control.sweep import tasks  # noqa: F401


def _one_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:600]
