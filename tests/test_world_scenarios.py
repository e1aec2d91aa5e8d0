"""The built-in world scenarios do what docs/worlds.md says, statistically: each documented
mean (tools/world_numbers.py, on the scenario's own seeds) agrees with a fresh run on other
seeds, and the nest-foraging controller delivers at least half of its 20 items on average."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("world_numbers",
                                               ROOT / "tools" / "world_numbers.py")
world_numbers = importlib.util.module_from_spec(_spec)
sys.modules["world_numbers"] = world_numbers  # its dataclass looks its module up
_spec.loader.exec_module(world_numbers)

#: Master seed of the fresh runs: not the shipped scenarios' 2019, so their trials differ.
FRESH_SEED = 7
DOCUMENTED = world_numbers.parse((ROOT / "docs" / "worlds.md").read_text())


def test_every_example_scenario_has_its_documented_number():
    assert set(DOCUMENTED) == set(world_numbers.EXAMPLES)


@pytest.mark.parametrize("name", sorted(world_numbers.EXAMPLES))
def test_the_documented_mean_agrees_with_fresh_trials(name):
    """Two independent samples of the same scenario: their means differ by less than 4
    standard errors of the difference (a false alarm about once in 16,000 runs)."""
    documented = DOCUMENTED[name]
    fresh = world_numbers.measure(name, seed=FRESH_SEED)
    se = np.hypot(documented.std / np.sqrt(documented.n),
                  fresh.std(ddof=1) / np.sqrt(fresh.size))
    assert abs(fresh.mean() - documented.mean) <= 4 * max(se, 1e-9), \
        (name, documented, fresh.mean(), fresh.std(ddof=1))


def test_nest_foraging_delivers_at_least_half_of_its_items():
    """The issue's bar: 5 robots, 20 items, 120 s, 50 trials: at least 10 delivered on
    average, and more than 10 with 95 % confidence on fresh trials."""
    assert DOCUMENTED["nest-foraging"].low >= 10
    fresh = world_numbers.Number.of(world_numbers.measure("nest-foraging", seed=FRESH_SEED))
    assert fresh.n == 50 and fresh.low >= 10, fresh
