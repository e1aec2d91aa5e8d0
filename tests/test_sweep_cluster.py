"""A sweep on a running Dask cluster (scheduler and two workers on loopback, started as
processes), one worker killed mid-sweep: every trial is still there, exactly once."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest

from swarmforage.sweep import load_sweep, read_trials
from swarmforage.sweep.tasks import plan_tasks

from test_sweep_spec import write_sweep

#: Nine tasks of a few tenths of a second: the sweep is still going when a worker dies.
SWEEP = """\
base = "base.toml"
trials = 3
[set]
run.duration = 3.0
robots.random_rounds = 3
[axes]
robots.count = [4, 6, 8]
"""
WORKERS = ("w0", "w1")
START_TIMEOUT = 60.0


def _wait_for(condition, what: str, timeout: float = START_TIMEOUT) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise TimeoutError(f"waited {timeout:g} s for {what}")
        time.sleep(0.01)


@pytest.fixture
def cluster(tmp_path) -> Iterator[tuple[str, dict[str, subprocess.Popen]]]:
    """A `dask scheduler` and two `dask worker` processes (no nanny: a killed worker stays
    dead) on 127.0.0.1; yields the scheduler's address and the workers by name."""
    dask = [sys.executable, "-m", "dask"]
    scheduler_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                              cwd=tmp_path, stderr=subprocess.DEVNULL)]
    try:
        _wait_for(scheduler_file.exists, "the scheduler file")
        _wait_for(lambda: scheduler_file.stat().st_size > 0, "the scheduler file")
        address = json.loads(scheduler_file.read_text())["address"]
        workers = {name: subprocess.Popen(
            [*dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-nanny",
             "--no-dashboard", "--name", name], cwd=tmp_path, stderr=subprocess.DEVNULL)
            for name in WORKERS}
        procs += workers.values()
        yield address, workers
    finally:
        for proc in reversed(procs):
            proc.kill()
            proc.wait()


def test_a_worker_killed_mid_sweep_costs_no_trial(cluster, tmp_path):
    from distributed import Client
    address, workers = cluster
    path = write_sweep(tmp_path, SWEEP)
    out = tmp_path / "out"
    with Client(address, timeout=START_TIMEOUT) as client:
        client.wait_for_workers(len(WORKERS), timeout=START_TIMEOUT)
        names = {addr: info["name"] for addr, info in client.scheduler_info()["workers"].items()}
        sweep = subprocess.Popen([sys.executable, "-m", "swarmforage.cli", "sweep", str(path),
                                  "--scheduler", address, "--out", str(out), "--no-figures"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            busy: list[str] = []

            def a_worker_is_busy() -> bool:
                busy[:] = [names[a] for a, keys in client.processing().items() if keys]
                return bool(busy) or sweep.poll() is not None
            _wait_for(a_worker_is_busy, "a worker to start a task")
            assert sweep.poll() is None, "the sweep ended before a worker was killed"
            saved_at_kill = len(list(out.glob("trials/*/*.parquet")))
            workers[busy[0]].send_signal(signal.SIGKILL)
            stdout, stderr = sweep.communicate(timeout=300)
        finally:
            sweep.kill()
        assert sweep.returncode == 0, stderr
        assert len(client.scheduler_info()["workers"]) == 1  # the killed one stayed dead
    tasks = plan_tasks(load_sweep(path))
    assert saved_at_kill < len(tasks)
    assert "Dask dashboard: " in stderr and "3/3 cells" in stderr
    trials = read_trials(out)
    assert not trials.duplicated(["cell", "round", "trial"]).any()
    expected = sorted(int(s) for t in tasks for s in t.batch.seeds)
    assert sorted(trials["seed"]) == expected and len(expected) == 3 * 3 * 3
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
