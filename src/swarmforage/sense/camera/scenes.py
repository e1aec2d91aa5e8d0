"""Seeded random camera scenes, for the agreement tests and the benchmark.

:func:`random_scene` (the paper's world): each trial puts ``robots`` e-pucks
(non-overlapping bodies) around a random point of the arena, headings either random or
roughly towards another robot (so that robots see each other often), and ``disks``
non-overlapping disks within ``disk_spread`` of that point, a random share of them
collected. Dimensions default to the reference notes' values.

:func:`world_scene` (issue #15's worlds): a small arena of a given shape with coloured
walls, a few boxes, cylinders and wall segments (saturated and white), floor regions, two
item groups with their own colours (some items collected, some not drawn: carried or gone)
and robots carrying items; robots and items lie on the free floor.
"""

from __future__ import annotations

import numpy as np

from ...arena import ArenaSpec, ObstacleSpec, RegionSpec
from .appearance import item_palette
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


#: Colours of the world scenes' obstacles and walls: saturated ones pass the filter.
_OBSTACLE_COLOURS = ((1.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 1.0), (0.6, 0.6, 0.6),
                     (1.0, 0.0, 1.0))

#: The world scenes' arenas (small, so that walls are in view).
WORLD_ARENAS = {
    "square": ArenaSpec(shape="square", side=2.0),
    "rectangle": ArenaSpec(shape="rectangle", size=(2.4, 1.4), wall_colour=(0.0, 0.0, 1.0)),
    # a low red kerb: obstacles stand out above it (a tall saturated wall would merge with
    # every blob in front of it) and the camera sees its top
    "circle": ArenaSpec(shape="circle", radius=1.0, wall_colour=(1.0, 0.0, 0.0),
                        wall_height=0.015),
    "polygon": ArenaSpec(shape="polygon",
                         vertices=((-1.0, -0.8), (1.1, -0.9), (1.2, 0.3), (0.2, 0.1),
                                   (0.3, 1.0), (-1.1, 0.9))),
}


def _on_floor(arena: ArenaSpec, x: float, y: float, clearance: float) -> bool:
    """Whether a disc of radius ``clearance`` at ``(x, y)`` lies inside the arena."""
    if arena.shape == "circle":
        return np.hypot(x, y) <= arena.radius - clearance
    if arena.shape != "polygon":
        return abs(x) <= arena.half_x - clearance and abs(y) <= arena.half_y - clearance
    v = np.asarray(arena.vertices, dtype=np.float64)
    inside = False
    for i in range(len(v)):
        (x0, y0), (x1, y1) = v[i], v[(i + 1) % len(v)]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
        e = np.array([x1 - x0, y1 - y0])
        s = np.clip(((x - x0) * e[0] + (y - y0) * e[1]) / (e @ e), 0.0, 1.0)
        if np.hypot(x - x0 - s * e[0], y - y0 - s * e[1]) < clearance:
            return False
    return inside


def _clear_of(ob: ObstacleSpec, x: float, y: float, clearance: float) -> bool:
    """Whether a disc of radius ``clearance`` at ``(x, y)`` stays out of obstacle ``ob``
    (boxes and walls by their rotated bounding rectangle grown by ``clearance``)."""
    if ob.kind == "cylinder":
        return np.hypot(x - ob.centre[0], y - ob.centre[1]) > ob.radius + clearance
    c = np.asarray(ob.corners())
    centre = c.mean(axis=0)
    u, v = c[1] - c[0], c[3] - c[0]
    d = np.array([x, y]) - centre
    return (abs(d @ u) / np.linalg.norm(u) > np.linalg.norm(u) / 2 + clearance
            or abs(d @ v) / np.linalg.norm(v) > np.linalg.norm(v) / 2 + clearance)


def _free_point(rng: np.random.Generator, arena: ArenaSpec, obstacles, clearance: float,
                taken: list[tuple[float, float, float]]) -> np.ndarray:
    """A uniform point of the free floor keeping ``clearance`` from walls and obstacles
    and ``r + clearance`` from every ``(x, y, r)`` in ``taken``."""
    xmin, xmax, ymin, ymax = arena.bounds
    for _ in range(10_000):
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if (_on_floor(arena, x, y, clearance)
                and all(_clear_of(ob, x, y, clearance) for ob in obstacles)
                and all(np.hypot(x - tx, y - ty) >= tr + clearance for tx, ty, tr in taken)):
            return np.array([x, y])
    raise RuntimeError("no free floor left for the world scene")


def world_scene(seed: int, arena: str = "square", batch: int = 8, robots: int = 5,
                disks: int = 12, obstacles: int = 5, carry_share: float = 0.4,
                aim_share: float = 0.6) -> CameraScene:
    """A seeded random :class:`CameraScene` in one of :data:`WORLD_ARENAS` (module doc).

    The obstacles and regions are the same in every trial (they are the scene's); robots,
    items, item colours and cargo are drawn per trial. Headings aim at another robot or an
    obstacle with probability ``aim_share``, so that views see them often.
    """
    rng = np.random.default_rng(seed)
    spec = WORLD_ARENAS[arena]
    placed: list[tuple[float, float, float]] = []
    obs: list[ObstacleSpec] = []
    for i in range(obstacles):
        colour = _OBSTACLE_COLOURS[i % len(_OBSTACLE_COLOURS)]
        height = float(rng.choice([0.02, 0.04, 0.1]))
        kind = ("box", "cylinder", "wall")[i % 3]
        xy = _free_point(rng, spec, obs, 0.25, placed)
        if kind == "box":
            ob = ObstacleSpec(kind="box", centre=tuple(xy), size=tuple(rng.uniform(0.08, 0.25, 2)),
                              angle_deg=float(rng.uniform(-180, 180)), height=height,
                              colour=colour)
        elif kind == "cylinder":
            ob = ObstacleSpec(kind="cylinder", centre=tuple(xy), radius=float(rng.uniform(0.03, 0.1)),
                              height=height, colour=colour)
        else:
            a = rng.uniform(-np.pi, np.pi)
            half = 0.12 * np.array([np.cos(a), np.sin(a)])
            ob = ObstacleSpec(kind="wall", start=tuple(xy - half), end=tuple(xy + half),
                              thickness=0.02, height=height, colour=colour)
        obs.append(ob)
        placed.append((xy[0], xy[1], 0.2))
    regions = (RegionSpec(name="nest", shape="circle", centre=tuple(
                   _free_point(rng, spec, (), 0.3, [])), radius=0.25, colour=(0.0, 0.0, 1.0)),
               RegionSpec(name="pad", shape="rectangle", centre=tuple(
                   _free_point(rng, spec, (), 0.3, [])), size=(0.4, 0.3),
                   colour=(0.0, 1.0, 0.0), nest=False))
    from ...scenario import ItemGroupSpec
    groups = (ItemGroupSpec(name="green"),
              ItemGroupSpec(name="blue", colour=(0.0, 0.0, 1.0), collected_colour=(1.0, 0.0, 1.0)))
    palette = item_palette(groups)
    poses = np.zeros((batch, robots, 3))
    disks_xy = np.zeros((batch, disks, 2))
    item_colour = np.zeros((batch, disks), dtype=np.int8)
    carried = np.zeros((batch, robots), dtype=np.int8)
    for b in range(batch):
        taken: list[tuple[float, float, float]] = []
        for n in range(robots):
            xy = _free_point(rng, spec, obs, ROBOT_RADIUS + 0.002, taken)
            poses[b, n, :2] = xy
            taken.append((xy[0], xy[1], ROBOT_RADIUS))
        for d in range(disks):
            xy = _free_point(rng, spec, obs, DISK_RADIUS + 0.005, taken)
            disks_xy[b, d] = xy
            taken.append((xy[0], xy[1], DISK_RADIUS))
        for n in range(robots):
            targets = [poses[b, k, :2] for k in range(robots) if k != n] + [
                np.asarray(o.centre if o.kind != "wall" else o.start) for o in obs]
            if rng.uniform() < aim_share:
                d = targets[rng.integers(len(targets))] - poses[b, n, :2]
                poses[b, n, 2] = np.arctan2(d[1], d[0]) + rng.normal(0, 0.3)
            else:
                poses[b, n, 2] = rng.uniform(-np.pi, np.pi)
        group = rng.integers(0, 2, size=disks)
        state = rng.choice(3, size=disks, p=[0.6, 0.25, 0.15])  # floor, collected, not drawn
        item_colour[b] = np.where(state == 2, 0, 1 + 2 * group + (state == 1))
        carried[b] = np.where(rng.uniform(size=robots) < carry_share,
                              1 + 2 * rng.integers(0, 2, size=robots), 0)
    return CameraScene(poses=poses, disks_xy=disks_xy, collected=item_colour % 2 == 0,
                       disk_radius=DISK_RADIUS, disk_height=DISK_HEIGHT,
                       robot_radius=ROBOT_RADIUS, item_colour=item_colour, palette=palette,
                       carried=carried, obstacles=tuple(obs), regions=regions, arena=spec)
