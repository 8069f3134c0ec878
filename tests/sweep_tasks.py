"""Custom sweep tasks for the distributed tests (imported by the Dask workers: the tests put this
folder on their PYTHONPATH)."""
import os
import signal
import time


def index_of(path) -> int:
    """The variant's index, from its file's folder name ``NNNNNN-HASH``."""
    return int(path.parent.name.split("-")[0])


def slow(vehicle, path):
    """A task of 0.25 s (long enough to kill a worker while it runs)."""
    time.sleep(0.25)
    return float(vehicle.model.nq)


def crash_on_1(vehicle, path):
    """Kills its worker process for the variant of index 1 (every time it runs)."""
    if index_of(path) == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return 0.0


def held(vehicle, path):
    """How many tasks the worker that runs this one holds (running, ready or waiting)."""
    from distributed import get_worker

    state = get_worker().state
    time.sleep(0.25)  # the others are submitted meanwhile
    return float(sum(1 for ts in state.tasks.values() if ts.state in ("executing", "ready", "waiting",
                                                                         "constrained", "fetch")))
