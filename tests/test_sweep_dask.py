"""mavpin sweep and mavpin plan --starts on a real Dask cluster: a ``dask scheduler`` and two
``dask worker`` processes started here on 127.0.0.1 — the commands of docs/sweep.md, on a free
port, stopped in a finalizer — and the embedded LocalCluster of the documentation's commands.

* a sweep against the cluster;
* one worker killed by its process id mid-sweep: every Parquet row exactly once, none lost;
* a task that kills every worker it runs on: recorded as ``killed``, the sweep completes;
* the CLI interrupted by SIGINT mid-sweep, then resumed: every row exactly once;
* every command of docs/sweep.md (``mavpin plan --starts`` at a small size on the cluster: the one
  tiny plan of these tests) and its Python example.

The scheduler gives a task up after it was running on 2 workers that died
(``allowed-failures = 1``), so that the crashing task costs two worker restarts, not four, and
sends a worker only the task it runs (``worker-saturation = 1.0``, as the embedded cluster does), so
that a death counts against that task alone.
"""
import json
import os
import re
import shlex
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
DOC = TESTS.parent / "docs" / "sweep.md"
DOC_ADDRESS = "tcp://127.0.0.1:8786"


def doc_blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def doc_commands(prefix):
    return [line.split("  #")[0].strip() for b in doc_blocks("bash") for line in b.splitlines()
            if line.startswith(prefix)]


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
    (scheduler,) = doc_commands("dask scheduler")  # the documentation's commands, on a free port
    args = shlex.split(scheduler)[2:]
    args[args.index("--port") + 1] = str(port)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", *args], env=env,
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
    workers = doc_commands("dask worker")
    assert len(workers) == 2
    for line in workers:
        args = [address if a == DOC_ADDRESS else a for a in shlex.split(line)[2:]]
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", *args],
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
    rows = exactly_once(tmp_path / "s.sweep", 10)
    assert r.written == 10 and r.counts["ok"] == 10, (r.counts, [{k: v for k, v in x.items() if "error" in k or "status" in k} for x in rows if x["status"] != "ok"])
    assert all(x["slow.status"] == "ok" and x["slow.value"] == 19.0 for x in rows)
    assert any(x["pid"] == victim for x in rows)  # it did finish rows before it died
    wait_for_workers(cluster, 2)  # its nanny restarted it


def test_a_worker_holds_only_the_task_it_runs(cluster, tmp_path):
    """A worker's death counts against every task assigned to it, so none may wait on a worker
    behind another: with 4 variants on 2 one-thread workers, Dask would queue none on the
    scheduler (a group of ≤ 2 × threads) and send two to each worker."""
    from sweep_tasks import held

    run_sweep(spec_file(tmp_path, 4), scheduler=cluster, progress=False, custom=[("held", held)], figure=False)
    rows = exactly_once(tmp_path / "s.sweep", 4)
    assert [x["held.value"] for x in rows] == [1.0] * 4, [x["held.value"] for x in rows]


def test_task_that_keeps_killing_workers_is_recorded_as_failed(cluster, tmp_path):
    from sweep_tasks import crash_on_1, slow

    # every task takes 0.25 s, so that the bystanders are still running (or waiting) when the
    # crashing task kills their worker: they must not be blamed for its deaths
    r = run_sweep(spec_file(tmp_path, 4), scheduler=cluster, progress=False,
                  custom=[("slow", slow), ("crash", crash_on_1)], figure=False)
    rows = {x["index"]: x for x in exactly_once(tmp_path / "s.sweep", 4)}
    assert rows[1]["status"] == "killed" and rows[1]["crash.status"] == "killed"
    assert "worker" in rows[1]["error"] and "died" in rows[1]["error"]
    assert all(rows[i]["status"] == "ok" for i in (0, 2, 3)), \
        [{k: v for k, v in rows[i].items() if "error" in k or "status" in k} for i in (0, 2, 3)]
    assert r.counts == {"ok": 3, "not_achieved": 0, "error": 0, "skipped": 0, "killed": 1}
    wait_for_workers(cluster, 2)


def test_cli_interrupted_then_resumed(cluster, tmp_path):
    spec = spec_file(tmp_path, 8, "trim = [2.0, 5.0, 8.0]\n")
    cmd = [sys.executable, "-m", "mavpin.cli", "sweep", str(spec), "--scheduler", cluster, "--no-figure"]
    # the child gets the default SIGINT disposition whatever this process inherited (a shell runs a
    # background job with SIGINT ignored, and Python then installs no KeyboardInterrupt handler)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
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


# mavpin plan --starts at a small size (the thesis case takes a minute: benchmarks/bench_sweep.py)
SMALL = {"mavpin plan": ["--to", "2", "1", "1", "--duration", "3", "--intervals", "20", "--starts", "2", "--json",
                         "--csv", "best.csv"]}


def run_cli(args):
    """``mavpin ARGS`` in this process: its exit code, stdout and stderr."""
    import contextlib
    import io

    from mavpin.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def test_doc_commands_and_example_run(cluster, tmp_path):
    from optimal_control.sweep import load_spec

    files = [b for b in doc_blocks("toml") if b.startswith("# file: ")]
    assert len(files) >= 2
    for block in files:
        name = block.splitlines()[0].split(":", 1)[1].strip()
        (tmp_path / name).write_text(block, encoding="utf-8")
        load_spec(tmp_path / name)  # every spec of the page is valid
    commands = doc_commands("mavpin ")
    assert len(commands) >= 4
    outputs = []
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:  # in this process (mavpin.cli.main): the commands themselves, without a new interpreter each
        for cmd in commands:
            args = [cluster if a == DOC_ADDRESS else a for a in shlex.split(cmd)[1:]]
            args += next((extra for prefix, extra in SMALL.items() if cmd.startswith(prefix)), [])
            if cmd.startswith("mavpin plan"):
                args += ["--scheduler", cluster]
            outputs.append((cmd, run_cli(args)))
            assert outputs[-1][1].returncode == 0, f"{cmd}\n{outputs[-1][1].stderr}"
            assert outputs[-1][1].stdout.strip(), cmd
        (code,) = doc_blocks("python")  # the Python example, in the same folder
        exec(compile(code, str(DOC), "exec"), {})
    finally:
        os.chdir(cwd)
    (first, p1), (_, p2) = outputs[:2]
    assert "9 new: 9 ok" in p1.stdout and "local cluster, 2 workers" in p1.stdout and "done" in p1.stderr
    assert "(9 already there, 0 new" in p2.stdout
    assert (tmp_path / "hexa_arm_tilt.sweep" / "summary.png").stat().st_size > 10_000
    on_cluster = next(p for c, p in outputs if "--scheduler" in c)
    assert "9 new: 9 ok" in on_cluster.stdout and "scheduler tcp://" in on_cluster.stdout
    # the multi-start plan: every start in the document, the best verified one written
    plan = next(p for c, p in outputs if c.startswith("mavpin plan"))
    doc = json.loads(plan.stdout)
    assert [s["index"] for s in doc["starts"]] == [0, 1] and doc["success"]
    assert doc["best_start"] in (0, 1) and doc["spread_percent"] >= 0
    ok = [s for s in doc["starts"] if s["success"]]
    assert doc["objective"] == pytest.approx(min(s["objective"] for s in ok), rel=1e-9)
    assert "spread of the verified objectives" in plan.stderr and (tmp_path / "best.csv").is_file()
