"""The static world as outlines to draw: the free floor, the walls around it, obstacles and
floor regions, for every arena shape. Shared by the video, the live view and the HTML
replay, so that all three draw the same world.

Built from a recording's ``meta["world"]`` (``recording.scene_meta``): the scenario's own
``arena``, ``obstacles`` and ``regions`` tables, read back through their schema classes,
so that an outline is computed by the same ``corners()``/``bounds`` the simulation uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..arena import ArenaSpec, ObstacleSpec, RegionSpec
from ..schema import from_mapping

#: Corners of a drawn circle (a cylinder, a circular region or arena).
CIRCLE_CORNERS = 96


@dataclass(frozen=True)
class Outline:
    """One filled shape: ``xy`` ``(K, 2)`` corners [m], in order; ``rgb`` in [0, 1]."""

    xy: np.ndarray
    rgb: tuple[float, float, float]


@dataclass(frozen=True)
class WorldShapes:
    """Everything static to draw, bottom first: the walls (``walls``: quads along the
    boundary), the free ``floor``, the ``regions`` on it, the ``obstacles`` standing on it;
    ``extent``: (xmin, xmax, ymin, ymax) [m] of the drawing, walls included."""

    floor: np.ndarray
    walls: list[Outline]
    regions: list[Outline]
    obstacles: list[Outline]
    extent: tuple[float, float, float, float]

    @classmethod
    def from_meta(cls, world: dict | None, arena_half: float, wall_thickness: float
                  ) -> "WorldShapes":
        """The shapes of a recording's ``meta["world"]``; recordings made before worlds
        had shapes (no ``world``) are the paper's square."""
        if world is None:
            arena = ArenaSpec(side=2.0 * arena_half, wall_thickness=wall_thickness)
            return world_shapes(arena, (), ())
        return world_shapes(from_mapping(ArenaSpec, world.get("arena", {}), "arena"),
                            tuple(from_mapping(ObstacleSpec, o, "obstacles")
                                  for o in world.get("obstacles", [])),
                            tuple(from_mapping(RegionSpec, r, "regions")
                                  for r in world.get("regions", [])))


def world_shapes(arena: ArenaSpec, obstacles: tuple[ObstacleSpec, ...],
                 regions: tuple[RegionSpec, ...]) -> WorldShapes:
    """The :class:`WorldShapes` of a scenario's arena, obstacles and regions."""
    floor = floor_outline(arena)
    walls = [Outline(quad, tuple(arena.wall_colour))
             for quad in wall_quads(floor, arena.wall_thickness)]
    t = arena.wall_thickness
    xmin, xmax, ymin, ymax = arena.bounds
    return WorldShapes(
        floor=floor, walls=walls,
        regions=[Outline(region_outline(r), tuple(r.colour)) for r in regions],
        obstacles=[Outline(obstacle_outline(o), tuple(o.colour)) for o in obstacles],
        extent=(xmin - t, xmax + t, ymin - t, ymax + t))


def circle(cx: float, cy: float, r: float) -> np.ndarray:
    """``(CIRCLE_CORNERS, 2)`` corners of a circle, counter-clockwise."""
    a = np.linspace(0.0, 2.0 * math.pi, CIRCLE_CORNERS, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def floor_outline(arena: ArenaSpec) -> np.ndarray:
    """The free floor's boundary, counter-clockwise."""
    if arena.shape == "circle":
        return circle(0.0, 0.0, arena.radius)
    if arena.shape == "polygon":
        xy = np.asarray(arena.vertices, dtype=np.float64)
        return xy if _signed_area(xy) > 0 else xy[::-1].copy()
    xmin, xmax, ymin, ymax = arena.bounds
    return np.array([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)])


def wall_quads(floor: np.ndarray, thickness: float) -> list[np.ndarray]:
    """The walls as one quad per boundary edge, ``thickness`` outwards of a
    counter-clockwise ``floor`` outline; each quad reaches past its corners by the
    thickness, so convex corners close (walls are drawn below the floor, which hides the
    overlap inside)."""
    if thickness <= 0:
        return []
    quads = []
    for a, b in zip(floor, np.roll(floor, -1, axis=0)):
        edge = b - a
        length = float(np.hypot(*edge))
        if length == 0:
            continue
        u = edge / length
        out = np.array([u[1], -u[0]]) * thickness  # right of a counter-clockwise edge
        a0, b0 = a - u * thickness, b + u * thickness
        quads.append(np.array([a0, b0, b0 + out, a0 + out]))
    return quads


def obstacle_outline(obstacle: ObstacleSpec) -> np.ndarray:
    """An obstacle's footprint."""
    if obstacle.kind == "cylinder":
        return circle(*obstacle.centre, obstacle.radius)
    return np.asarray(obstacle.corners(), dtype=np.float64)


def region_outline(region: RegionSpec) -> np.ndarray:
    """A floor region's outline."""
    if region.shape == "circle":
        return circle(*region.centre, region.radius)
    xmin, xmax, ymin, ymax = region.bounds
    return np.array([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax)])


def _signed_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def hex_colour(rgb: tuple[float, float, float]) -> str:
    """``#rrggbb`` of an RGB triple in [0, 1]."""
    return "#" + "".join(f"{round(255 * min(max(c, 0.0), 1.0)):02x}" for c in rgb)
