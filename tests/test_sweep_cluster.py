"""A sweep on a running Dask cluster (scheduler and two workers on loopback, started as
processes), one worker killed while it runs a task: the other worker reruns that task,
and every trial is still there, exactly once, with the values of an uninterrupted sweep."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest

import pandas as pd

from swarmforage.sweep import load_sweep, read_trials, run_sweep
from swarmforage.sweep.tasks import plan_tasks

from test_sweep_spec import write_sweep

#: Nine tasks of a second or more: the sweep is still going when a worker dies, and the
#: task it runs is still running when the kill lands (a few milliseconds after we ask).
SWEEP = """\
base = "base.toml"
trials = 3
[set]
run.duration = 5.0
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

    # nested, so that Dask ships them by value (workers cannot import this test module)
    def executing(dask_worker) -> list[str]:
        """Keys of the tasks this worker is running (not merely assigned)."""
        return [ts.key for ts in dask_worker.state.executing]

    def finished(dask_worker) -> list[str]:
        """Keys of the tasks this worker ran to completion (its transition log)."""
        return [entry[0] for entry in dask_worker.state.log
                if len(entry) > 2 and entry[1:3] == ("executing", "memory")]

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
            running: dict[str, list[str]] = {}

            def a_worker_runs_a_task() -> bool:
                running.clear()
                running.update({a: k for a, k in client.run(executing).items() if k})
                return bool(running) or sweep.poll() is not None
            _wait_for(a_worker_runs_a_task, "a worker to run a task")
            assert sweep.poll() is None, "the sweep ended before a worker was killed"
            victim, lost = next(iter(running.items()))
            workers[names[victim]].send_signal(signal.SIGKILL)
            workers[names[victim]].wait(timeout=START_TIMEOUT)
            stdout, stderr = sweep.communicate(timeout=300)
        finally:
            sweep.kill()
        assert sweep.returncode == 0, stderr
        assert list(client.scheduler_info()["workers"]) == [a for a in names if a != victim]
        survivor_ran = set(next(iter(client.run(finished).values())))
    assert lost and set(lost) <= survivor_ran, (lost, sorted(survivor_ran))
    assert "Dask dashboard: " in stderr and "3/3 cells" in stderr
    tasks = plan_tasks(load_sweep(path))
    trials = read_trials(out)
    assert not trials.duplicated(["cell", "round", "trial"]).any()
    assert len(trials) == 3 * 3 * 3 == sum(len(t.batch.seeds) for t in tasks)
    whole = run_sweep(path, tmp_path / "whole", workers=1, figures=False)
    pd.testing.assert_frame_equal(trials, read_trials(whole.path), check_exact=True)
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"
    assert not list(out.rglob(".*"))  # no temporary file left
