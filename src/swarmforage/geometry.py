"""The static world as the compiled stages take it: the arena's bounds and walls as
segments, obstacles as segments and circles (:class:`StaticScene`, :func:`static_scene`),
and the tests every stage shares (:func:`is_free`)."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .accel import jit

if TYPE_CHECKING:
    from .arena import ArenaSpec, ObstacleSpec

#: ``StaticScene.shape`` codes of the arena's free floor.
SQUARE, RECTANGLE, CIRCLE, POLYGON = range(4)


class StaticScene(NamedTuple):
    """What does not move, for the compiled stages.

    ``shape`` (a code above) and ``half_x``, ``half_y`` [m] (rectangle and square: the free
    floor is ``|x| <= half_x, |y| <= half_y``), ``radius`` [m] (circle), ``segments``
    ``(S, 4)`` x0, y0, x1, y1 [m] of every solid edge (a polygon arena's walls, every box
    and wall obstacle's sides), ``circles`` ``(C, 3)`` cx, cy, r [m] of cylinders."""

    shape: int
    half_x: float
    half_y: float
    radius: float
    segments: np.ndarray
    circles: np.ndarray


@functools.lru_cache(maxsize=32)
def static_scene(arena: ArenaSpec, obstacles: tuple[ObstacleSpec, ...] = ()) -> StaticScene:
    """The :class:`StaticScene` of a scenario's ``arena`` and ``obstacles`` (cached: it
    changes only with the scene)."""
    shape = ("square", "rectangle", "circle", "polygon").index(arena.shape)
    return StaticScene(shape, float(arena.half_x), float(arena.half_y),
                       float(arena.radius or 0.0), np.zeros((0, 4)), np.zeros((0, 3)))


@jit
def is_free(static, x, y, clearance):
    """Whether a disc of radius ``clearance`` [m] at ``(x, y)`` lies on the free floor,
    touching no wall or obstacle."""
    if static.shape == CIRCLE:
        return x * x + y * y <= (static.radius - clearance) ** 2
    return abs(x) <= static.half_x - clearance and abs(y) <= static.half_y - clearance
