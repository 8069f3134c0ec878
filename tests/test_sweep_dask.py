"""mavpin sweep and mavpin plan --starts on a real Dask cluster: a ``dask scheduler`` and two
``dask worker`` processes started here on 127.0.0.1 (free ports; killed in a finalizer), and the
embedded LocalCluster of the documentation's commands (tests/test_sweep_docs.py).

* a sweep against the cluster;
* one worker killed by its process id mid-sweep: every Parquet row exactly once, none lost;
* a task that kills every worker it runs on: recorded as ``killed``, the sweep completes;
* the CLI interrupted by SIGINT mid-sweep, then resumed: every row exactly once;
* ``mavpin plan --starts 2`` on the cluster (the one tiny plan of these tests).

The scheduler gives a task up after it was running on 2 workers that died
(``allowed-failures = 1``), so that the crashing task costs two worker restarts, not four, and
sends a worker only the task it runs (``worker-saturation = 1.0``, as the embedded cluster does), so
that a death counts against that task alone.
"""
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from optimal_control.sweep import Progress, read_rows, run_sweep

pytestmark = pytest.mark.xdist_group("dask")
TESTS = Path(__file__).resolve().parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_workers(address: str, n: int, timeout: float = 60.0) -> dict:
    """``{worker address: pid}`` once ``n`` workers are connected."""
    from distributed import Client

    with Client(address, timeout="20s") as c:
        c.wait_for_workers(n, timeout=timeout)
        return c.run(os.getpid)


@pytest.fixture(scope="module")
def cluster(request):
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="1",
               DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0",
               PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]

    def stop():  # the scheduler closes itself and its workers; whatever is left is killed
        from distributed import Client

        try:
            with Client(address, timeout="5s") as c:
                c.shutdown()
        except (OSError, TimeoutError):
            pass
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
    request.addfinalizer(stop)
    for i in range(2):
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                                       "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard", "--name", f"w{i}"],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    wait_for_workers(address, 2)
    return address


SPEC = """vehicle = "hexarotor"
[[parameter]]
name = "mass"
unit = "kg"
low = 1.0
high = 2.0
count = {n}
path = "link.base_link.inertial.mass"
[tasks]
hover = true
allocation = true
{extra}"""


def spec_file(tmp_path, n, extra=""):
    p = tmp_path / "s.toml"
    p.write_text(SPEC.format(n=n, extra=extra), encoding="utf-8")
    return p


def exactly_once(out, n):
    rows = read_rows(out).to_pylist()
    assert sorted(r["index"] for r in rows) == list(range(n)), "every row exactly once"
    assert len({r["variant"] for r in rows}) == n
    return rows


def test_sweep_on_a_running_cluster(cluster, tmp_path):
    r = run_sweep(spec_file(tmp_path, 6), scheduler=cluster, progress=False, figure=False)
    assert r.written == 6 and r.counts["ok"] == 6 and "scheduler" in r.compute
    rows = exactly_once(tmp_path / "s.sweep", 6)
    assert {r["worker"] for r in rows} <= set(wait_for_workers(cluster, 2))
    power = [r["hover.power_W"] for r in sorted(rows, key=lambda r: r["index"])]
    assert power == sorted(power) and power[0] < power[-1]  # heavier body, more power


class KillAfter(Progress):
    """Progress that kills one worker process (by its pid) when ``after`` rows are done."""

    def __init__(self, total, pid, after):
        super().__init__(total, stream=open(os.devnull, "w"))
        self.pid, self.after, self.killed = pid, after, False

    def add(self, ok):
        super().add(ok)
        if self.done == self.after and not self.killed:
            os.kill(self.pid, signal.SIGKILL)
            self.killed = True


def test_worker_killed_mid_sweep_loses_and_duplicates_no_row(cluster, tmp_path):
    from sweep_tasks import slow

    pids = wait_for_workers(cluster, 2)
    victim = sorted(pids.values())[0]
    bar = KillAfter(10, victim, after=3)
    r = run_sweep(spec_file(tmp_path, 10), scheduler=cluster, progress=bar, custom=[("slow", slow)], figure=False)
    assert bar.killed
    with pytest.raises(ProcessLookupError):
        os.kill(victim, 0)  # that process is gone
    assert r.written == 10 and r.counts["ok"] == 10
    rows = exactly_once(tmp_path / "s.sweep", 10)
    assert all(x["slow.status"] == "ok" and x["slow.value"] == 19.0 for x in rows)
    assert any(x["pid"] == victim for x in rows)  # it did finish rows before it died
    wait_for_workers(cluster, 2)  # its nanny restarted it


def test_task_that_keeps_killing_workers_is_recorded_as_failed(cluster, tmp_path):
    from sweep_tasks import crash_on_1

    r = run_sweep(spec_file(tmp_path, 4), scheduler=cluster, progress=False, custom=[("crash", crash_on_1)],
                  figure=False)
    rows = {x["index"]: x for x in exactly_once(tmp_path / "s.sweep", 4)}
    assert rows[1]["status"] == "killed" and rows[1]["crash.status"] == "killed"
    assert "worker" in rows[1]["error"] and "died" in rows[1]["error"]
    assert all(rows[i]["status"] == "ok" for i in (0, 2, 3))
    assert r.counts == {"ok": 3, "not_achieved": 0, "error": 0, "skipped": 0, "killed": 1}
    wait_for_workers(cluster, 2)


def test_cli_interrupted_then_resumed(cluster, tmp_path):
    spec = spec_file(tmp_path, 8, "trim = [2.0, 4.0, 6.0, 8.0]\n")
    cmd = [sys.executable, "-m", "mavpin.cli", "sweep", str(spec), "--scheduler", cluster, "--no-figure"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows_dir = tmp_path / "s.sweep" / "rows"
    t0 = time.time()
    while not list(rows_dir.glob("part-*.parquet")) and time.time() - t0 < 120 and p.poll() is None:
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 1, (out, err)
    assert "interrupted:" in err and "run the same spec again to resume" in err and "Traceback" not in err
    first = read_rows(tmp_path / "s.sweep").to_pylist()
    assert 1 <= len(first) < 8 and len({x["variant"] for x in first}) == len(first)
    again = run_sweep(spec, scheduler=cluster, progress=False, figure=False)  # the same spec: resumes
    assert again.skipped == len(first) and again.written == 8 - len(first)
    rows = exactly_once(tmp_path / "s.sweep", 8)
    assert all(x["trim@8.status"] == "ok" for x in rows)


def test_plan_starts_on_the_cluster(cluster, tmp_path):
    p = subprocess.run([sys.executable, "-m", "mavpin.cli", "plan", "phantom2", "--to", "2", "1", "1", "--duration", "3",
                        "--intervals", "20", "--starts", "2", "--scheduler", cluster, "--json",
                        "--csv", str(tmp_path / "best.csv")], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MAVPIN_OCP_INTERPRETED="1"))
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert [s["index"] for s in doc["starts"]] == [0, 1] and doc["success"]
    assert doc["best_start"] in (0, 1) and doc["spread_percent"] >= 0
    ok = [s for s in doc["starts"] if s["success"]]
    assert doc["objective"] == pytest.approx(min(s["objective"] for s in ok), rel=1e-9)
    assert "spread of the verified objectives" in p.stderr and (tmp_path / "best.csv").is_file()
