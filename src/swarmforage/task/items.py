"""Items on the floor: touched (collected), picked up and carried, delivered in a nest,
respawned after a delay. One compiled function (:func:`update_items`) runs it for one trial
after the contacts of a step, in both loops (``step.py``), so they give the same bits.

The rule of who takes an item is the scene's disk scripts' (the paper's collection): a
floor item goes to the nearest robot whose centre is closer than the collection radius
(strictly; lowest robot index on ties). A carry item goes only to robots with room
(``carrying < capacity``). Items never collide with anything.

Item states (``World.item_state``): :data:`FLOOR`, :data:`COLLECTED` (touch, no respawn: it
stays where it lies in its collected colour, the paper), :data:`CARRIED`, :data:`GONE`
(delivered, or waiting to respawn). Events (codes ``*_EVENT``, named by ``results.EVENT_KINDS``) go into a per-trial
buffer the loops drain between compiled calls (:func:`event_bound` sizes it).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..accel import jit, jit_inline
from ..controllers.compiled import uniform
from ..geometry import is_free, static_fields, static_of, static_scene, with_static_scene
from ..neighbours import maybe_grid, near
from ..rng import RESPAWN_STREAM

#: Robot x item counts up to which collection tests all pairs (above: a cell list).
DENSE_COLLECT = 4096

FLOOR, COLLECTED, CARRIED, GONE = 0, 1, 2, 3
#: Event kind codes (``World`` event buffer, ``BatchResult.events``) and their names.
COLLECT_EVENT, PICKUP_EVENT, DELIVER_EVENT, RESPAWN_EVENT = 1, 2, 3, 4
#: Item modes (``ItemParams.mode``): ``scenario.ITEM_MODES`` indices.
TOUCH, CARRY = 0, 1
#: Region shape codes of ``ItemParams.nests``.
NEST_RECTANGLE, NEST_CIRCLE = 0, 1
#: Draws a respawn makes for a free position before it tries again at the next step.
RESPAWN_TRIES = 64
#: Events held per trial per compiled call at most (16 bytes each): longer calls are cut.
MAX_EVENTS = 1 << 20


class _ItemFields(NamedTuple):
    """The items' static data for the act stage (:func:`item_params`): per item ``(D,)``
    its group, mode (:data:`TOUCH`/:data:`CARRY`), respawn delay in steps (-1 never),
    palette rows of its colour and collected colour (``appearance.item_palette``); then the
    free floor respawns draw on as ``static_*`` fields (``geometry.with_static_scene``)."""

    group: np.ndarray
    mode: np.ndarray
    respawn: np.ndarray
    colour: np.ndarray
    collected_colour: np.ndarray
    #: Items of carry groups a robot carries at once (``robots.capacity``).
    capacity: int
    #: ``(R, 5)`` nest regions: shape code, centre x, y [m], half width / radius, half
    #: depth [m] (``RegionSpec`` with ``nest = true``).
    nests: np.ndarray
    #: Sampling box of respawns [m]: ``arena.bounds``.
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    #: Item radius [m] (``disks.radius``): a respawned item lies wholly on the free floor,
    #: outside every nest.
    radius: float
    #: Whether any group carries, whether any respawns (the paper's scenes do neither).
    carries: bool
    respawns: bool


ItemParams = with_static_scene(_ItemFields, "ItemParams")


def item_params(scenario) -> ItemParams:
    """The :class:`ItemParams` of ``scenario``'s item groups (built once per scene)."""
    from ..scenario import ITEM_MODES
    groups = scenario.item_groups
    sizes = [g.n for g in groups]
    group = np.repeat(np.arange(len(groups), dtype=np.int32), sizes)
    mode = np.array([ITEM_MODES.index(g.mode) for g in groups], np.int8)[group]
    dt = scenario.physics.dt
    delay = np.array([-1 if g.respawn_delay is None else int(round(g.respawn_delay / dt))
                      for g in groups], np.int32)[group]
    rows = np.arange(len(groups), dtype=np.int8)
    static = static_scene(scenario.arena, tuple(scenario.obstacles))
    xmin, xmax, ymin, ymax = (float(v) for v in scenario.arena.bounds)
    nests = np.array([(NEST_CIRCLE if r.shape == "circle" else NEST_RECTANGLE, *r.centre,
                       *((r.radius, r.radius) if r.shape == "circle"
                         else (r.size[0] / 2.0, r.size[1] / 2.0)))
                      for r in scenario.regions if r.nest], np.float64).reshape(-1, 5)
    return ItemParams(
        group=group, mode=mode, respawn=delay, colour=(1 + 2 * rows)[group],
        collected_colour=(2 + 2 * rows)[group], capacity=int(scenario.robots.capacity),
        nests=nests, **static_fields(static), xmin=xmin, xmax=xmax, ymin=ymin, ymax=ymax,
        radius=float(scenario.disks.radius),
        carries=bool((mode == CARRY).any()), respawns=bool((delay >= 0).any()))


def event_bound(prm: ItemParams, steps: int) -> int:
    """Most events one trial can make in ``steps`` steps: an item without respawn makes at
    most one (touch) or two (carry) in all; with a delay of ``r`` steps at most
    ``steps // max(r, 1) + 2`` cycles (respawn, pick up, deliver) of three."""
    once = np.where(prm.mode == CARRY, 2, 1)
    cycles = steps // np.maximum(prm.respawn, 1) + 2
    return int(np.where(prm.respawn >= 0, 3 * cycles, once).sum())


@jit
def in_nest(nests, x, y):
    """Whether ``(x, y)`` lies in a nest region (border included)."""
    for r in range(nests.shape[0]):
        dx, dy = x - nests[r, 1], y - nests[r, 2]
        if nests[r, 0] == NEST_CIRCLE:
            if dx * dx + dy * dy <= nests[r, 3] * nests[r, 3]:
                return True
        elif abs(dx) <= nests[r, 3] and abs(dy) <= nests[r, 4]:
            return True
    return False


@jit
def _clear_of_nests(nests, x, y, margin):
    """Whether a disc of radius ``margin`` at ``(x, y)`` overlaps no nest region."""
    for r in range(nests.shape[0]):
        dx, dy = x - nests[r, 1], y - nests[r, 2]
        if nests[r, 0] == NEST_CIRCLE:
            reach = nests[r, 3] + margin
            if dx * dx + dy * dy <= reach * reach:
                return False
        elif abs(dx) <= nests[r, 3] + margin and abs(dy) <= nests[r, 4] + margin:
            return False
    return True


@jit
def _event(events, count, b, item, robot, step, kind):
    """Append one event to trial ``b``'s buffer (sized by :func:`event_bound`)."""
    e = count[b]
    events[b, e, 0] = item
    events[b, e, 1] = robot
    events[b, e, 2] = step
    events[b, e, 3] = kind
    count[b] = e + 1


@jit
def _respawn(b, d, key, step, disks, prm):
    """Draw a free position for item ``d`` of trial ``b`` (at most :data:`RESPAWN_TRIES`
    draws from ``rng.RESPAWN_STREAM`` at ``step``); whether one was found."""
    xmin, xmax, ymin, ymax = prm.xmin, prm.xmax, prm.ymin, prm.ymax
    static = static_of(prm)
    for t in range(RESPAWN_TRIES):
        index = 2 * (d * RESPAWN_TRIES + t)
        x = xmin + (xmax - xmin) * uniform(key, RESPAWN_STREAM, step, index)
        y = ymin + (ymax - ymin) * uniform(key, RESPAWN_STREAM, step, index + 1)
        if is_free(static, x, y, prm.radius) and _clear_of_nests(prm.nests, x, y,
                                                                   prm.radius):
            disks[b, d, 0], disks[b, d, 1] = x, y
            return True
    return False


@jit
def _nearest_with_room(xy, px, py, close, found, dense, carrying, capacity):
    """The robot of ``xy`` nearest ``(px, py)`` among the ``found`` candidates (all
    robots when ``dense``, else ``close[:found]``) carrying fewer than ``capacity``
    items, and its squared distance (-1 and inf for none)."""
    best, best_d2 = -1, np.inf
    for a in range(found):
        i = a if dense else close[a]
        if carrying[i] >= capacity:
            continue
        dx, dy = xy[i, 0] - px, xy[i, 1] - py
        d2 = dx * dx + dy * dy
        if d2 < best_d2:  # increasing index: the first of equals wins
            best, best_d2 = i, d2
    return best, best_d2


@jit_inline
def update_items(b, xy, step, key, world, prm, limit, newly, close, events, count):
    """Trial ``b``'s items at the end of step ``step``, robots at ``xy`` ``(N, 2)``,
    ``limit`` the squared collection radius [m^2], ``key`` the trial's world stream key:
    respawns due, then collections and pick-ups (``newly[b, d]``: the robot taking item
    ``d`` now, -1), carried items to their carriers, deliveries in nests; ``world.tally``
    counts collections and deliveries. ``close``: scratch of at least N indices."""
    disks, state, colour = world.disks_xy, world.item_state, world.item_colour
    carried_by, carrying = world.carried_by, world.carrying
    n, d_count = xy.shape[0], disks.shape[1]
    if prm.respawns:
        for d in range(d_count):
            due = world.respawn_step[b, d]
            if state[b, d] == GONE and due >= 0 and due <= step:
                if _respawn(b, d, key, step, disks, prm):
                    state[b, d] = FLOOR
                    colour[b, d] = prm.colour[d]
                    world.respawn_step[b, d] = -1
                    _event(events, count, b, d, -1, step, RESPAWN_EVENT)
                else:
                    world.respawn_step[b, d] = step + 1
    dense = n * d_count <= DENSE_COLLECT
    grid = maybe_grid(xy, math.sqrt(limit), dense)
    for d in range(d_count):
        newly[b, d] = -1
        if state[b, d] != FLOOR:
            continue
        carry = prm.mode[d] == CARRY
        best, best_d2 = -1, np.inf
        # every robot (small swarms), or the few a cell list finds around the item
        found = n if dense else near(close, xy, disks[b, d, 0], disks[b, d, 1], -1, grid,
                                     limit, False)
        px, py = disks[b, d, 0], disks[b, d, 1]
        if carry:  # apart: the capacity test in the touch items' loop doubled its time
            best, best_d2 = _nearest_with_room(xy, px, py, close, found, dense,
                                               carrying[b], prm.capacity)
        else:
            for a in range(found):
                i = a if dense else close[a]
                dx, dy = xy[i, 0] - px, xy[i, 1] - py
                d2 = dx * dx + dy * dy
                if d2 < best_d2:  # increasing index: the first of equals wins
                    best, best_d2 = i, d2
        if best < 0 or best_d2 >= limit:
            continue
        newly[b, d] = best
        if carry:
            state[b, d] = CARRIED
            colour[b, d] = 0
            carried_by[b, d] = best
            carrying[b, best] += 1
            _event(events, count, b, d, best, step, PICKUP_EVENT)
            continue
        world.collected_by[b, d] = best
        world.collected_step[b, d] = step
        world.tally[b, 0] += 1
        _event(events, count, b, d, best, step, COLLECT_EVENT)
        if prm.respawn[d] >= 0:
            state[b, d] = GONE
            colour[b, d] = 0
            world.respawn_step[b, d] = step + prm.respawn[d]
        else:
            state[b, d] = COLLECTED
            colour[b, d] = prm.collected_colour[d]
    if prm.carries:
        _carry(b, xy, step, world, prm, events, count)


@jit
def _carry(b, xy, step, world, prm, events, count):
    """Carried items onto their carriers; those whose carrier is in a nest delivered;
    ``world.carried`` the palette row of each robot's first carried item."""
    disks, state, carried_by = world.disks_xy, world.item_state, world.carried_by
    for i in range(xy.shape[0]):
        world.carried[b, i] = 0
    for d in range(disks.shape[1]):
        if state[b, d] != CARRIED:
            continue
        i = carried_by[b, d]
        disks[b, d, 0], disks[b, d, 1] = xy[i, 0], xy[i, 1]
        if in_nest(prm.nests, xy[i, 0], xy[i, 1]):
            state[b, d] = GONE
            carried_by[b, d] = -1
            world.carrying[b, i] -= 1
            world.tally[b, 1] += 1
            world.respawn_step[b, d] = step + prm.respawn[d] if prm.respawn[d] >= 0 else -1
            _event(events, count, b, d, i, step, DELIVER_EVENT)
        elif world.carried[b, i] == 0:
            world.carried[b, i] = prm.colour[d]
