"""Scenes of the benchmark suite: the paper's, and the paper's scaled at constant density."""

from __future__ import annotations

import math

from swarmforage import load_scenario
from swarmforage.scenario import Scenario, scenario_from_dict

#: The paper's arena side [m], robots and disks (scenario 2).
PAPER_SIDE, PAPER_ROBOTS, PAPER_DISKS = 2.95, 5, 40


def paper(name: str = "paper-5robots") -> Scenario:
    return load_scenario(name)


def scaled(robots: int = PAPER_ROBOTS, disks: int | None = None) -> Scenario:
    """The 5-robot paper scene grown to ``robots`` robots and ``disks`` disks (default: 40
    per 5 robots) at the paper's density: the arena side grows as the square root of the
    larger of the two ratios. Robots and disks get seeded random layouts."""
    disks = PAPER_DISKS * robots // PAPER_ROBOTS if disks is None else disks
    ratio = max(robots / PAPER_ROBOTS, disks / PAPER_DISKS)
    base = load_scenario("paper-5robots").to_dict()
    base.update(name=f"scaled-{robots}r-{disks}d",
                arena={**base["arena"], "side": PAPER_SIDE * math.sqrt(ratio)},
                disks={k: v for k, v in base["disks"].items() if k != "positions"}
                | {"count": disks, "seed": 1},
                robots={k: v for k, v in base["robots"].items() if k != "rounds"}
                | {"count": robots, "seed": 1, "random_rounds": 1})
    return scenario_from_dict(base)
