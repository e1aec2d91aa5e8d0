"""Checkers users and tests call, in the spirit of Gymnasium's env checker."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .engine import Simulation
from .results import BatchResult
from .scenario import Scenario

_ARRAYS = ("counts", "collected_by", "collected_step", "final_poses", "final_state",
           "delivered", "disks_xy")


def same_results(a: BatchResult, b: BatchResult) -> list[str]:
    """Names of the result arrays that differ bit for bit between ``a`` and ``b`` (and
    ``events`` if any of the item events' arrays does)."""
    names = [name for name in _ARRAYS
             if not np.array_equal(getattr(a, name), getattr(b, name))]
    fields = ("trial", "item", "group", "robot", "step", "kind")
    if any(not np.array_equal(getattr(a.events, f), getattr(b.events, f)) for f in fields):
        names.append("events")
    return names


def check_determinism(scenario: Scenario, round_number: int, seeds: Sequence[int], *,
                      duration: float | None = None) -> None:
    """Raise AssertionError unless the batch reproduces bit for bit, and every trial gives
    the same result alone as inside the batch."""
    seeds = list(seeds)
    first = Simulation(scenario, round_number, seeds).run(duration)
    second = Simulation(scenario, round_number, seeds).run(duration)
    if diff := same_results(first, second):
        raise AssertionError(f"same seeds, different results in {diff}")
    for i, seed in enumerate(seeds):
        alone = Simulation(scenario, round_number, [seed]).run(duration)
        for name in _ARRAYS:
            if not np.array_equal(getattr(alone, name)[0], getattr(first, name)[i]):
                raise AssertionError(f"trial seed {seed}: {name} differs alone vs in a batch")
