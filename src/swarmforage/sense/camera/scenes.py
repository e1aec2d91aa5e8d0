"""Seeded random camera scenes, for the agreement tests and the benchmark.

Each trial puts ``robots`` e-pucks (non-overlapping bodies) around a random point of the
arena, headings either random or roughly towards another robot (so that robots see each
other often), and ``disks`` non-overlapping disks within ``disk_spread`` of that point, a
random share of them collected. Dimensions default to the reference notes' values.
"""

from __future__ import annotations

import numpy as np

from .spec import CameraScene

#: Half side of the free arena floor [m] (reference notes: 2.95 m x 2.95 m).
ARENA_HALF = 2.95 / 2
#: Disk radius [m] and height [m] (reference notes: diameter 0.10 m, 2 mm above the floor).
DISK_RADIUS = 0.05
DISK_HEIGHT = 0.002
#: Body radius [m] (reference notes: diameter ~7.4 cm).
ROBOT_RADIUS = 0.037


def _place(rng: np.random.Generator, count: int, centre: np.ndarray, spread: float,
           min_dist: float, tries: int = 200) -> np.ndarray:
    """``count`` points within ``spread`` of ``centre``, at least ``min_dist`` apart."""
    out: list[np.ndarray] = []
    while len(out) < count:
        for _ in range(tries):
            r = spread * np.sqrt(rng.uniform())
            a = rng.uniform(0, 2 * np.pi)
            p = np.clip(centre + r * np.array([np.cos(a), np.sin(a)]),
                        -ARENA_HALF + 0.05, ARENA_HALF - 0.05)
            if all(np.hypot(*(p - q)) >= min_dist for q in out):
                out.append(p)
                break
        else:
            spread *= 1.2  # crowded: widen the area rather than fail
    return np.array(out).reshape(count, 2)


def random_scene(seed: int, batch: int = 8, robots: int = 5, disks: int = 15,
                 robot_spread: float = 0.5, disk_spread: float = 1.0,
                 collected_share: float = 0.3, aim_share: float = 0.5) -> CameraScene:
    """A seeded random :class:`CameraScene` of ``batch`` trials (see module doc)."""
    rng = np.random.default_rng(seed)
    poses = np.zeros((batch, robots, 3))
    disks_xy = np.zeros((batch, disks, 2))
    for b in range(batch):
        centre = rng.uniform(-ARENA_HALF + 0.4, ARENA_HALF - 0.4, size=2)
        xy = _place(rng, robots, centre, robot_spread, 2 * ROBOT_RADIUS + 0.002)
        heading = rng.uniform(-np.pi, np.pi, size=robots)
        for n in range(robots):
            if robots > 1 and rng.uniform() < aim_share:
                other = rng.choice([k for k in range(robots) if k != n])
                d = xy[other] - xy[n]
                heading[n] = np.arctan2(d[1], d[0]) + rng.normal(0, 0.35)
        poses[b, :, :2] = xy
        poses[b, :, 2] = heading
        disks_xy[b] = _place(rng, disks, centre, disk_spread, 2 * DISK_RADIUS + 0.01)
    collected = rng.uniform(size=(batch, disks)) < collected_share
    return CameraScene(poses=poses, disks_xy=disks_xy, collected=collected,
                       disk_radius=DISK_RADIUS, disk_height=DISK_HEIGHT,
                       robot_radius=ROBOT_RADIUS)
