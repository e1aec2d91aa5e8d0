"""Shared test helpers: small scenarios built in Python."""

from __future__ import annotations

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
