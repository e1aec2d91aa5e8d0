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


def perimeter(arena) -> float:
    """Length [m] of the free floor's boundary."""
    if arena.shape == "circle":
        return 2 * math.pi * arena.radius
    if arena.shape == "polygon":
        v = arena.vertices
        return sum(math.dist(v[i], v[(i + 1) % len(v)]) for i in range(len(v)))
    xmin, xmax, ymin, ymax = arena.bounds
    return 2 * ((xmax - xmin) + (ymax - ymin))


def obstacle_area(o) -> tuple[float, float]:
    """``(area [m^2], perimeter [m])`` of an obstacle's footprint."""
    if o.kind == "cylinder":
        return math.pi * o.radius ** 2, 2 * math.pi * o.radius
    length = o.size[0] if o.kind == "box" else math.dist(o.start, o.end)
    width = o.size[1] if o.kind == "box" else o.thickness
    return length * width, 2 * (length + width)


def region_area(r) -> tuple[float, float]:
    """``(area [m^2], perimeter [m])`` of a floor region."""
    if r.shape == "circle":
        return math.pi * r.radius ** 2, 2 * math.pi * r.radius
    return r.size[0] * r.size[1], 2 * (r.size[0] + r.size[1])


def room(spacing: float, clearance: float, arena, obstacles=(), inside=None) -> int:
    """Most items at least ``spacing`` apart, each ``clearance`` from the walls and the
    obstacles (inside region ``inside`` if given), that :data:`MAX_COVER` admits.

    The bare square arena: :func:`most_that_fit` (the numbers layouts always had).
    Otherwise the free floor's area (the arena's, or the region's, less every obstacle's
    footprint; overlapping obstacles count twice, which errs towards refusing), where
    the items' spacing discs may lie: grown by ``spacing / 2 - clearance`` along the
    boundary's length (Steiner's formula, first order). At least one when that area is
    positive."""
    if inside is None and not obstacles and arena.shape == "square":
        return most_that_fit(spacing, clearance, arena.half)
    area, edge = region_area(inside) if inside is not None else (arena.floor_area,
                                                                  perimeter(arena))
    for o in obstacles:
        a, e = obstacle_area(o)
        area, edge = area - a, edge + e
    area += edge * (spacing / 2 - clearance)
    if area <= 0:
        return 0
    return max(1, math.floor(MAX_COVER * area / (math.pi * spacing ** 2 / 4) + 1e-9))


def _in_region(r, points: np.ndarray, margin: float) -> np.ndarray:
    """``RegionSpec.contains`` of every row of ``points`` ``(K, 2)`` (or ``r.covers``, for
    what is not a region: items placed before)."""
    if hasattr(r, "covers"):
        return r.covers(points, margin)
    cx, cy = r.centre
    dx, dy = points[:, 0] - cx, points[:, 1] - cy
    if r.shape == "circle":
        return np.hypot(dx, dy) <= r.radius - margin
    return (np.abs(dx) <= r.size[0] / 2.0 - margin) & (np.abs(dy) <= r.size[1] / 2.0 - margin)


class Floor:
    """Where random layouts may put things: the free floor of ``arena``, away from
    ``obstacles``, optionally inside one region or outside some (``geometry.is_free`` and
    ``RegionSpec.contains`` decide, exactly; candidates drawn uniform in the floor's
    bounds, in batches tested by one compiled call)."""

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

    def free(self, points: np.ndarray, clearance: float, inside=None, avoid=()
             ) -> np.ndarray:
        """``(K,)`` whether each point of ``points`` ``(K, 2)`` is the centre of a disc of
        ``clearance`` on the free floor, inside ``inside`` and outside ``avoid``."""
        from .geometry import free_points
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        ok = np.empty(len(points), np.bool_)
        free_points(self.static, points, float(clearance), ok)
        if inside is not None:
            ok &= _in_region(inside, points, clearance)
        for r in avoid:
            ok &= ~_in_region(r, points, -clearance)
        return ok

    def sample(self, count: int, clearance: float, spacing: float, rng: np.random.Generator,
               what: str, inside=None, avoid=()) -> np.ndarray:
        """``(count, 2)`` points at least ``spacing`` apart, each a disc of ``clearance``
        on the free floor; inside region ``inside`` (a ``RegionSpec``) if given, outside
        every region of ``avoid`` (by ``clearance``). Candidates come in batches (twice
        the points still missing, at least 64), in at most ``TRIES * count + 1000``
        draws."""
        xmin, xmax, ymin, ymax = inside.bounds if inside is not None else self.arena.bounds
        cell = max(spacing, 1e-9)
        grid: dict[tuple[int, int], list[int]] = {}
        points = np.empty((count, 2))
        placed, drawn, limit = 0, 0, TRIES * count + 1000
        while placed < count:
            if drawn >= limit:
                raise ConfigError(what, f"could not place {count} without overlap",
                                  allowed="fewer items, a larger arena or fewer obstacles")
            k = min(max(64, 2 * (count - placed)), limit - drawn)
            drawn += k
            batch = np.column_stack([rng.uniform(xmin, xmax, k), rng.uniform(ymin, ymax, k)])
            for p in batch[self.free(batch, clearance, inside, avoid)]:
                gx, gy = int(np.floor(p[0] / cell)), int(np.floor(p[1] / cell))
                near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                        for j in grid.get((gx + dx, gy + dy), ())]
                if near and np.min(np.hypot(*(points[near] - p).T)) < spacing:
                    continue
                points[placed] = p
                grid.setdefault((gx, gy), []).append(placed)
                placed += 1
                if placed == count:
                    break
        return points
