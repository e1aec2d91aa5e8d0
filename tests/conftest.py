"""Shared test helpers: small scenarios built in Python, and skips that CI refuses."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np
import pytest

from swarmforage.scenario import Scenario, scenario_from_dict


def make_scenario(poses, disks=(), *, side: float = 2.95, duration: float = 5.0,
                  controller: dict | None = None, **sections) -> Scenario:
    """A one-round scenario with robots at ``poses`` [(x, y, heading_deg)] and disks."""
    data = {
        "name": "test",
        "arena": {"side": side},
        "disks": {"positions": [list(d) for d in disks]},
        "robots": {"count": len(poses), "rounds": [[list(p) for p in poses]]},
        "run": {"duration": duration, "trials": 2},
        "controller": controller or {"name": "marconi2019"},
    }
    data.update(sections)
    return scenario_from_dict(data)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


#: In CI (the ``CI`` variable set, as CI services do) a test that would skip because numba's
#: threads or an optional extra (pymunk) are missing fails instead: a skip there hides a
#: broken install.
IN_CI = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def skip_or_fail(reason: str) -> None:
    """Skip, except in CI, where the test fails with ``reason``."""
    if IN_CI:
        pytest.fail(f"{reason} (CI: this must not skip)", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def run_and_kill(args: Sequence[str], saved: Callable[[], int], after: int,
                 deadline: float, what: str) -> str:
    """Run ``python -m swarmforage.cli ARGS`` in a new session and SIGKILL it once
    ``saved()`` (finished batches or tasks, counted by their records) reaches ``after``,
    then whatever of its process group is left (a pool, a local cluster). Returns "killed",
    or "finished" when it ended first; fails the test when ``deadline`` [s] passes."""
    proc = subprocess.Popen([sys.executable, "-m", "swarmforage.cli", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True, env=os.environ.copy())
    end = time.monotonic() + deadline
    try:
        while proc.poll() is None and time.monotonic() < end and saved() < after:
            time.sleep(0.005)
        late = proc.poll() is None and time.monotonic() >= end
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)  # the command itself, mid-run
    finally:
        proc.wait(timeout=deadline)
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # its workers
        except ProcessLookupError:
            pass  # none left
        stderr = proc.stderr.read().decode()
        proc.stderr.close()
    assert not late, f"no {after} {what} within {deadline:.0f} s: {stderr}"
    if proc.returncode == 0:
        return "finished"
    assert proc.returncode == -signal.SIGKILL, f"it failed by itself: {stderr}"
    return "killed"
