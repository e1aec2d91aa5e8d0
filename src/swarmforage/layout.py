"""Seeded random layouts of disks and robots, for scenarios that do not list positions."""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError

#: Most of the floor a random layout may cover, each item with half its spacing around it:
#: sequential rejection sampling then places every item in under 10 draws on average (its
#: jamming limit is 54.7 %).
MAX_COVER = 0.4
#: Draws a layout may take per item (plus 1000): a bound on the time it takes.
TRIES = 50
#: Least gap between two robots of a random layout, and between a robot and a wall [m].
ROBOT_GAP = 0.01


def most_that_fit(spacing: float, clearance: float, half: float) -> int:
    """Most items at least ``spacing`` apart, centres in ``|x|, |y| <= half - clearance``,
    that :data:`MAX_COVER` admits (at least one when there is room for one)."""
    reach = half - clearance
    if reach < 0:
        return 0
    room = (2 * reach + spacing) ** 2  # the square the items' spacing disks lie in
    return max(1, math.floor(MAX_COVER * room / (math.pi * spacing ** 2 / 4) + 1e-9))


def _scatter(count: int, clearance: float, spacing: float, half: float,
             rng: np.random.Generator, what: str) -> np.ndarray:
    """``(count, 2)`` points uniform in the square ``|x|, |y| <= half - clearance``, at least
    ``spacing`` apart (sequential rejection sampling: setup code, not the hot path), in at
    most ``TRIES * count + 1000`` draws."""
    reach = half - clearance
    if reach <= 0:
        raise ConfigError(what, "does not fit in the arena")
    cell = max(spacing, 1e-9)
    grid: dict[tuple[int, int], list[int]] = {}
    points = np.empty((count, 2))
    placed, attempts = 0, 0
    while placed < count:
        attempts += 1
        if attempts > TRIES * count + 1000:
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


def disk_room(radius: float, half: float) -> int:
    """Most disks of ``radius`` a random layout admits (:func:`most_that_fit`)."""
    return most_that_fit(2 * radius, radius, half)


def robot_room(radius: float, half: float) -> int:
    """Most robots of ``radius`` a random layout admits (:func:`most_that_fit`)."""
    return most_that_fit(2 * radius + ROBOT_GAP, radius + ROBOT_GAP, half)


def random_disks(count: int, radius: float, half: float, seed: int) -> np.ndarray:
    """``(count, 2)`` disk centres inside the arena, disks not overlapping each other."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0xD15C,)))
    return _scatter(count, radius, 2 * radius, half, rng, "disks.count")


def random_poses(count: int, radius: float, half: float, seed: int, round_index: int,
                 gap: float = ROBOT_GAP) -> np.ndarray:
    """``(count, 3)`` non-overlapping initial poses (x, y [m], heading [rad]) for one round."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x20B0, round_index)))
    xy = _scatter(count, radius + gap, 2 * radius + gap, half, rng, "robots.count")
    heading = rng.uniform(-np.pi, np.pi, size=count)
    return np.column_stack([xy, heading])


class Floor:
    """Where random layouts may put things: the free floor of ``arena``, away from
    ``obstacles``, optionally inside one region or outside some (``geometry.is_free`` and
    ``RegionSpec.contains`` decide; uniform rejection sampling in the floor's bounds)."""

    def __init__(self, arena, obstacles=(), regions=()) -> None:
        from .geometry import static_scene
        self.arena, self.regions = arena, tuple(regions)
        self.static = static_scene(arena, tuple(obstacles))

    def region(self, name: str):
        """The region called ``name`` (a ConfigError naming the regions if none is)."""
        for r in self.regions:
            if r.name == name:
                return r
        raise ConfigError("robots.start_region", f"names no region: {name!r}",
                          allowed=", ".join(r.name for r in self.regions) or "no regions "
                          "defined ([[regions]])")

    def sample(self, count: int, clearance: float, spacing: float, rng: np.random.Generator,
               what: str, inside=None, avoid=()) -> np.ndarray:
        """``(count, 2)`` points at least ``spacing`` apart, each a disc of ``clearance``
        on the free floor; inside region ``inside`` (a ``RegionSpec``) if given, outside
        every region of ``avoid`` (by ``clearance``)."""
        from .geometry import is_free
        xmin, xmax, ymin, ymax = inside.bounds if inside is not None else self.arena.bounds

        def ok(p):
            x, y = float(p[0]), float(p[1])
            if not is_free(self.static, x, y, clearance):
                return False
            if inside is not None and not inside.contains(x, y, clearance):
                return False
            return not any(r.contains(x, y, -clearance) for r in avoid)
        return _rejection(count, spacing, (xmin, xmax, ymin, ymax), ok, rng, what)


def _rejection(count, spacing, bounds, ok, rng, what) -> np.ndarray:
    """``count`` points uniform in ``bounds`` where ``ok``, at least ``spacing`` apart (a
    grid of cells ``spacing`` wide finds the near ones), in at most
    ``TRIES * count + 1000`` draws."""
    xmin, xmax, ymin, ymax = bounds
    cell = max(spacing, 1e-9)
    grid: dict[tuple[int, int], list[int]] = {}
    points = np.empty((count, 2))
    placed, attempts = 0, 0
    while placed < count:
        attempts += 1
        if attempts > TRIES * count + 1000:
            raise ConfigError(what, f"could not place {count} without overlap",
                              allowed="fewer items, a larger arena or fewer obstacles")
        p = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)])
        if not ok(p):
            continue
        gx, gy = int(np.floor(p[0] / cell)), int(np.floor(p[1] / cell))
        near = [k for dx in (-1, 0, 1) for dy in (-1, 0, 1) for k in grid.get((gx + dx, gy + dy), ())]
        if near and np.min(np.hypot(*(points[near] - p).T)) < spacing:
            continue
        points[placed] = p
        grid.setdefault((gx, gy), []).append(placed)
        placed += 1
    return points
