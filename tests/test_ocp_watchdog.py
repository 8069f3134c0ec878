"""A solver that never returns is stopped and reported, not waited on forever (fatrop guard)."""
from __future__ import annotations

import os
import time

import numpy as np

from optimal_control.plant import phantom2_table_4_1
from optimal_control.problem import OCProblem
from optimal_control.replay import replay
from optimal_control.solve import Planner, SolverWorker


class _Hangs:
    def __call__(self, **kwargs):
        time.sleep(60)

    def stats(self):
        return {}


class _SleepsWhenAsked:
    """Returns its own process id; sleeps ``sleep`` seconds first when given."""

    def __call__(self, sleep=0.0):
        time.sleep(sleep)
        return {"x": np.array([float(os.getpid())])}

    def stats(self):
        return {"return_status": "ok", "success": True, "iter_count": 1}


class _Returns:
    def __call__(self, **kwargs):
        return {"x": np.arange(3.0)}

    def stats(self):
        return {"return_status": "ok", "success": True, "iter_count": 4}


def _one_solve(nlpsol, timeout):
    worker = SolverWorker(nlpsol)
    try:
        return worker.solve({}, timeout)
    finally:
        worker.stop()


def test_watchdog_stops_a_hanging_solver():
    t0 = time.perf_counter()
    assert _one_solve(_Hangs(), timeout=1.0) is None
    assert time.perf_counter() - t0 < 10.0


def test_watchdog_passes_a_result_through():
    x, st, dt = _one_solve(_Returns(), timeout=30.0)
    np.testing.assert_array_equal(x, [0.0, 1.0, 2.0])
    assert st["iter_count"] == 4 and st["success"] is True and dt >= 0.0


def test_worker_is_reused_and_replaced_after_a_hang():
    """One child serves consecutive solves (warm memory); a hang kills it, the next solve forks anew."""
    w = SolverWorker(_SleepsWhenAsked())
    try:
        a = w.solve({}, timeout=30.0)
        b = w.solve({}, timeout=30.0)
        assert a is not None and b is not None
        pid = a[0][0]
        assert b[0][0] == pid and pid != os.getpid()
        t0 = time.perf_counter()
        assert w.solve({"sleep": 60.0}, timeout=1.0) is None
        assert time.perf_counter() - t0 < 10.0
        c = w.solve({}, timeout=30.0)
        assert c is not None and c[0][0] not in (pid, os.getpid())
    finally:
        w.stop()


def test_fatrop_on_a_small_problem_returns_a_truthful_result():
    """(2, −1, 1) m at 45° with N = 20 hangs fatrop 1.1.8's first iteration (docs/optimal-control.md).

    Whatever fatrop does, the result must say so: either a timeout/failure that is not a success,
    or a success whose plan really meets the target when replayed through Pinocchio.
    """
    plant = phantom2_table_4_1()
    planner = Planner(plant, 20, "shooting", "fatrop", compiled=False, fatrop_timeout=5.0)  # solves take < 1 s
    problem = OCProblem.point_to_point(plant, (2.0, -1.0, 1.0), 45.0, duration=5.0)
    r = planner.solve(problem)
    if r.success:
        rep = replay(r)
        assert rep.position_error < 1e-2
    else:
        assert r.status in ("fatrop_timeout",) or r.status.startswith("fatrop_failure")
        assert r.message


def test_a_hung_solver_child_dies_with_its_parent(tmp_path):
    """A planner killed while its fatrop child hangs (a test timeout, Ctrl-C then kill) must not
    leave the child spinning on a CPU: the child dies with its parent."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(
        "import sys, time\n"
        "from optimal_control.solve import SolverWorker\n"
        "def hang(**args):\n"
        "    while True:\n"
        "        pass\n"
        "w = SolverWorker(hang)\n"
        "w._start()\n"
        "w._conn.send({})\n"
        "print(w._proc.pid, flush=True)\n"
        "time.sleep(120)\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        os.kill(child, 0)  # alive and spinning
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 10:
            try:
                os.kill(child, 0)
            except ProcessLookupError:
                break
            try:  # a zombie is gone too (reaped by init later)
                with open(f"/proc/{child}/stat") as f:
                    if f.read().split()[2] == "Z":
                        break
            except OSError:
                break
            time.sleep(0.1)
        else:
            os.kill(child, signal.SIGKILL)
            raise AssertionError("the solver child outlived its parent")
    finally:
        parent.kill()
