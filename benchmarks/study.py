"""The paper's study as the targets state it: simulation alone on a pool of workers, and
``swarmforage reproduce`` end to end (a fresh process: import, kernels, figures)."""

from __future__ import annotations

import multiprocessing
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

from swarmforage.accel import use_parallel
from swarmforage.experiment import PAPER_SCENARIOS, group_batches, plan, simulate_group
from swarmforage.scenario import load_scenario


def _study_batches():
    return plan([load_scenario(name) for name in PAPER_SCENARIOS])


def robot_steps() -> int:
    """Robot-steps of the whole study (both scenarios, 4 rounds x 10 trials)."""
    return sum(len(b.trials) * b.scenario.robots.count
               * round(b.scenario.run.duration / b.scenario.physics.dt)
               for b in _study_batches())


def simulated_trial_seconds() -> float:
    """Simulated seconds summed over the study's trials."""
    return sum(len(b.trials) * b.scenario.run.duration for b in _study_batches())


def simulate(workers: int = 2) -> float:
    """Wall seconds to simulate the study on ``workers`` processes, batches grouped as
    ``reproduce`` groups them (forked after a warm-up here, so that workers inherit the
    loaded kernels; what ``reproduce`` does, without writing results). ``workers=1``: in
    this process, where the compiled loop spreads each group's trials over numba's threads."""
    groups = group_batches(_study_batches(), workers)
    simulate_group(groups[-1][:1])  # warm-up in the parent: kernels load before the fork
    if workers == 1:
        start = time.perf_counter()
        for group in groups:
            simulate_group(group)
        return time.perf_counter() - start
    context = multiprocessing.get_context("fork" if sys.platform == "linux" else "spawn")
    start = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=context, initializer=use_parallel,
                             initargs=(False,)) as pool:  # as the runner's workers
        list(pool.map(simulate_group, groups))
    return time.perf_counter() - start


def reproduce_end_to_end() -> float:
    """Wall seconds of ``swarmforage reproduce`` in a fresh interpreter, figures included."""
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "swarmforage.cli", "reproduce", "--out",
                        f"{out}/paper"], check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start
