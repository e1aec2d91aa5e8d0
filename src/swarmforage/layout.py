"""Seeded random layouts of disks and robots, for scenarios that do not list positions."""

from __future__ import annotations

import numpy as np

from .errors import ConfigError


def _scatter(count: int, clearance: float, spacing: float, half: float,
             rng: np.random.Generator, what: str, tries: int) -> np.ndarray:
    """``(count, 2)`` points uniform in the square ``|x|, |y| <= half - clearance``, at least
    ``spacing`` apart (sequential rejection sampling: setup code, not the hot path), in at
    most ``tries * count + 1000`` draws."""
    reach = half - clearance
    if reach <= 0:
        raise ConfigError(what, "does not fit in the arena")
    cell = max(spacing, 1e-9)
    grid: dict[tuple[int, int], list[int]] = {}
    points = np.empty((count, 2))
    placed, attempts = 0, 0
    while placed < count:
        attempts += 1
        if attempts > tries * count + 1000:
            raise ConfigError(what, f"could not place {count} without overlap",
                              allowed="fewer items or a larger arena")
        p = rng.uniform(-reach, reach, size=2)
        gx, gy = int(np.floor(p[0] / cell)), int(np.floor(p[1] / cell))
        near = [k for dx in (-1, 0, 1) for dy in (-1, 0, 1) for k in grid.get((gx + dx, gy + dy), ())]
        if near and np.min(np.hypot(*(points[near] - p).T)) < spacing:
            continue
        points[placed] = p
        grid.setdefault((gx, gy), []).append(placed)
        placed += 1
    return points


def random_disks(count: int, radius: float, half: float, seed: int) -> np.ndarray:
    """``(count, 2)`` disk centres inside the arena, disks not overlapping each other.
    ``Scenario.check`` admits disks covering up to 40 % of the floor, which take about 6
    draws a disk: 50 bound the time a layout can take."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0xD15C,)))
    return _scatter(count, radius, 2 * radius, half, rng, "disks.count", tries=50)


def random_poses(count: int, radius: float, half: float, seed: int, round_index: int,
                 gap: float = 0.01) -> np.ndarray:
    """``(count, 3)`` non-overlapping initial poses (x, y [m], heading [rad]) for one round."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x20B0, round_index)))
    xy = _scatter(count, radius + gap, 2 * radius + gap, half, rng, "robots.count",
                  tries=200)
    heading = rng.uniform(-np.pi, np.pi, size=count)
    return np.column_stack([xy, heading])
