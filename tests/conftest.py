"""Shared test helpers: small scenarios built in Python, and skips that CI refuses."""

from __future__ import annotations

import importlib
import importlib.util
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from types import ModuleType

import numpy as np
import pytest

from swarmforage.scenario import (ArenaSpec, DisksSpec, RobotsSpec, RunSpec, Scenario,
                                  scenario_from_dict)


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


#: In CI (the ``CI`` variable set, as CI services do) a test that would skip because the
#: compiled path or its threads are missing fails instead: a skip there hides a broken
#: install. ``SWARMFORAGE_TEST_WITHOUT_NUMBA=1`` declares a deliberately numpy-only job.
IN_CI = os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")
NUMPY_ONLY = os.environ.get("SWARMFORAGE_TEST_WITHOUT_NUMBA", "") not in ("", "0")


def skip_or_fail(reason: str) -> None:
    """Skip, except in CI (not declared numpy-only), where the test fails with ``reason``."""
    if IN_CI and not NUMPY_ONLY:
        pytest.fail(f"{reason} (CI: this must not skip; set SWARMFORAGE_TEST_WITHOUT_NUMBA=1 "
                    "for a numpy-only job)", pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require_numba() -> ModuleType:
    """numba, or a skip (a failure in CI) when it is not installed."""
    try:
        return importlib.import_module("numba")
    except ImportError:
        skip_or_fail("numba is not installed: the compiled kernels are not tested")
        raise  # not reached: skip_or_fail raises


def numba_expected() -> bool:
    """Whether the compiled path must be tested here: numba installed, or CI."""
    if importlib.util.find_spec("numba") is not None:
        return True
    if IN_CI and not NUMPY_ONLY:
        pytest.fail("numba is not installed in CI: the compiled path would go untested",
                    pytrace=False)
    return False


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
