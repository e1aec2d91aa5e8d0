"""How robots move in contact (``physics.contacts``), and which stage a batch uses.

kinematic (the default; compiled, here): every robot drives its exact arc, then
overlapping robots are pushed apart and kept inside the walls and out of the obstacles
(:func:`resolve`); robots have no mass. rigid: discs with mass in a Chipmunk2D world (``act.rigid``, pymunk,
the optional ``rigid`` extra), a Python stage. :func:`make_contacts` gives the stage
object that ``act.act_batch`` dispatches on. This module imports neither the scenario
nor pymunk, so ``scenario`` can check a rigid choice at load time.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..accel import jit
from ..errors import ConfigError
from ..geometry import is_free, push_out
from ..neighbours import DENSE_LIMIT, maybe_grid, neighbours

if TYPE_CHECKING:
    from ..scenario import PhysicsSpec

#: Largest overlap [m] tolerated after contact resolution (then moves are undone); our
#: choice, far below any length the model resolves (1e-9 m against 7.4 cm bodies).
OVERLAP_TOLERANCE = 1e-9
#: Jacobi iterations of pushing overlapping robots apart (our choice; overlaps left after
#: them are undone).
PUSH_ITERATIONS = 8



@jit
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@jit
def _clamp(xy, radius, half):
    for i in range(xy.shape[0]):
        xy[i, 0] = _clip(xy[i, 0], -half + radius, half - radius)
        xy[i, 1] = _clip(xy[i, 1], -half + radius, half - radius)


@jit
def _keep_in(xy, radius, half, static):
    """Every robot of ``xy`` inside the walls: the square arena's clamp (the paper's float
    operations) when the static scene holds nothing more, else ``geometry.push_out``."""
    if static.solid:
        for i in range(xy.shape[0]):
            push_out(static, xy, i, radius)
    else:
        _clamp(xy, radius, half)


@jit
def resolve(previous, xy, radius, half, tolerance, iterations, near, push, stuck, static):
    """Positions ``xy`` ``(N, 2)`` of one trial, in place, made free of overlaps, inside
    the walls and out of the obstacles of ``static`` (a ``geometry.StaticScene``; a bare
    square arena is clamped to ``|x|, |y| <= half - radius``) (``previous``: the
    positions before the move, valid; ``near``, ``push``, ``stuck``: scratch of N
    indices, ``(N, 2)`` floats, N bools).

    Overlapping pairs are pushed apart along their centre line, each by half the overlap
    (pushes summed per robot in increasing order of the other robot; coincident centres
    part along +x for the higher index), for ``iterations`` Jacobi iterations, each
    followed by the walls' and obstacles' push; robots still overlapping another robot
    by more than ``tolerance``, or a wall or obstacle by more than ``tolerance``, after
    that get their move undone (their previous positions are restored), which always
    terminates with a valid state."""
    n = xy.shape[0]
    dense = n <= DENSE_LIMIT
    solid = static.solid
    _keep_in(xy, radius, half, static)
    reach2 = (2 * radius - 0.0) * (2 * radius - 0.0)
    grid = maybe_grid(xy, 2 * radius, dense)  # a stand-in when dense: built once
    for iteration in range(iterations):
        if iteration > 0 and not dense:
            grid = maybe_grid(xy, 2 * radius, dense)
        any_pair = False
        push[:] = 0.0
        for i in range(n):
            count = neighbours(near, xy, i, grid, reach2, dense)
            for a in range(count):
                j = near[a]
                any_pair = True
                dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
                dist = math.hypot(dx, dy)
                if dist > 1e-12:
                    ux, uy = dx / max(dist, 1e-12), dy / max(dist, 1e-12)
                else:
                    ux, uy = (1.0 if i > j else -1.0), 0.0
                depth = 2 * radius - dist
                push[i, 0] += ux * (0.5 * depth)
                push[i, 1] += uy * (0.5 * depth)
        if not any_pair:
            if not solid:
                return
            break  # the obstacles' pushes may conflict: the final check below
        for i in range(n):
            xy[i, 0] += push[i, 0]
            xy[i, 1] += push[i, 1]
        _keep_in(xy, radius, half, static)
    stuck[:] = False
    reach2 = (2 * radius - tolerance) * (2 * radius - tolerance)
    while True:
        if not dense:
            grid = maybe_grid(xy, 2 * radius, dense)
        bad = False
        for i in range(n):  # marking as we go is safe: the test reads positions only
            if stuck[i]:
                continue
            if neighbours(near, xy, i, grid, reach2, dense) > 0 or (
                    solid and not is_free(static, xy[i, 0], xy[i, 1], radius - tolerance)):
                bad = True
                stuck[i] = True
        if not bad:
            return
        for i in range(n):
            if stuck[i]:
                xy[i, 0], xy[i, 1] = previous[i, 0], previous[i, 1]


class KinematicContacts:
    """``physics.contacts = "kinematic"``: the compiled stage (arcs, then :func:`resolve`)
    that ``act.act_batch`` runs; it keeps no state between steps."""

    def __init__(self, radius: float, half: float) -> None:
        self.radius, self.half = radius, half


def rigid_contacts_class(key: str = "physics.contacts") -> type:
    """``act.rigid.RigidContacts``, or a ConfigError at ``key`` when pymunk (the optional
    ``rigid`` extra) is not installed."""
    try:
        from .rigid import RigidContacts
    except ModuleNotFoundError as err:
        if err.name != "pymunk":
            raise
        raise ConfigError(key, "'rigid' needs pymunk, which is not installed",
                          allowed="kinematic; or rigid after `pip install swarmforage[rigid]`",
                          value="rigid") from None
    return RigidContacts


def make_contacts(spec: PhysicsSpec, poses: np.ndarray, radius: float, half: float):
    """The contacts stage ``spec.contacts`` names for a batch starting at ``poses``
    ``(B, N, 3)``: :class:`KinematicContacts`, or a ``RigidContacts`` whose
    ``move(poses, wheels, h)`` gives the poses after ``h``."""
    if spec.contacts == "rigid":
        return rigid_contacts_class()(poses, radius, half)
    return KinematicContacts(radius, half)
