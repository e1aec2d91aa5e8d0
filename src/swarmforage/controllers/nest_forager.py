"""Central-place foraging: the paper's DFSM with a return-to-nest state (``marconi-nest``).

The paper's controller (``marconi``: Table I, eqs. 2-5) forages by steering to the biggest
green blob and avoids by Rebound (eq. 3). For a nest task a robot that carries an item
must bring it home, so this controller adds one state, Return (Rt): while the robot
carries something (``obs.carrying``, from the world's carry rule), it steers to the biggest
blob of the nest's beacon colour (blue by default: the nest floor and its beacon in the
built-in ``nest-foraging`` scene, docs/worlds.md) by eq. 4, and when it sees no beacon it
turns on the spot to look for one (``search_turn``) rather than wander (eq. 5's random
turn would take it away from home as often as towards it). Rebound keeps priority over
both searches, as in Table I. There is no aggregation phase: the task is foraging all
along. Everything else is the paper's: eq. 3's avoider weights, the stop threshold, eq. 2
with the appendix code's wheel equations, eq. 5 while searching for items.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import epuck
from ..accel import jit, jit_inline
from ..portable_math import atan
from ..schema import option
from ..sense.camera.spec import COLOUR_BLUE, COLOUR_GREEN
from . import register
from .compiled import CompiledController, choice3
from .marconi import _AVOIDER_WEIGHTS, _N_REBOUND, _NO_BLOB_ALPHA

FORAGING, REBOUND, RANDOM, RETURN = 1, 2, 3, 4

#: Random streams (see swarmforage.rng): eq. 5's w and the symmetric-obstacle fix.
_W_STREAM, _FRONT_STREAM = 111, 112
_atan = jit(atan)
_COLOURS = {"red": 1, "green": COLOUR_GREEN, "blue": COLOUR_BLUE}


@dataclass(frozen=True)
class NestForagerOptions:
    item_colour: str = option("green", choices=tuple(_COLOURS),
                              help="blob colour of the items to forage",
                              source="paper: green disks")
    nest_colour: str = option("blue", choices=tuple(_COLOURS),
                              help="blob colour of the nest's beacon to return to",
                              source="our choice: the built-in nest is blue")
    sample_period: float = option(0.2, low=0.0, low_open=True, high=10.0, unit="s",
                                  help="T in omega = alpha / T",
                                  source="appendix line 14; paper section II-A")
    max_speed: float = option(epuck.MAX_LINEAR_SPEED, low=0.0, high=1.0, unit="m/s",
                              help="forward speed Vx", source="appendix line 27")
    stop_threshold: float = option(0.015, low=0.0, high=1.0, unit="m",
                                   help="a front sensor (2-5) closer than this stops the "
                                        "robot", source="appendix lines 171-187")
    search_turn: float = option(0.5, low=-np.pi, high=np.pi, unit="rad",
                                help="alpha while carrying and no beacon is seen: a turn "
                                     "on the spot's worth of steering (our choice)")


class NestForagerParams(NamedTuple):
    item_colour: int        # blob colour code of items
    nest_colour: int        # blob colour code of the nest beacon
    sample_period: float    # [s]
    max_speed: float        # [m/s]
    stop_threshold: float   # [m]
    search_turn: float      # [rad]
    no_detection: float     # the proximity sensors' no-detection reading [m]
    weights: np.ndarray     # eq. 3's avoider weights (appendix line 133)


@jit_inline
def _biggest_of(valid, size, x, y, colour, b, i, code):
    """The first largest blob of colour ``code`` seen by robot (b, i): (found, x, y)."""
    best, best_size, found = 0, -np.inf, False
    for k in range(valid.shape[2]):
        if valid[b, i, k] and colour[b, i, k] == code:
            found = True
            if size[b, i, k] > best_size:
                best, best_size = k, size[b, i, k]
    return found, x[b, i, best], y[b, i, best]


@jit
def decide(p, obs, b, i, step, time, memory, key, command):
    """Robot (b, i): Rebound first (eq. 3), then Return while carrying, else Foraging or
    Random (Table I's foraging half); wheel speeds by eq. 2 (appendix code's form)."""
    prox = obs.proximity
    valid, size, xs, ys, colour = (obs.blob_valid, obs.blob_size, obs.blob_x, obs.blob_y,
                                   obs.blob_colour)
    num, den, obstacle = 0.0, 0.0, False
    for s in range(_N_REBOUND):
        d = prox[b, i, s]
        num += d * p.weights[s]
        den += d
        obstacle = obstacle or d != p.no_detection
    alpha_r = num / den
    front = False
    for s in range(1, 5):
        front = front or prox[b, i, s] < p.stop_threshold
    vx = 0.0 if front else p.max_speed
    if front and alpha_r == 0:
        alpha_r = np.pi * choice3(key, _FRONT_STREAM, step, i)
    carrying = obs.carrying[b, i] > 0
    code = p.nest_colour if carrying else p.item_colour
    seen, bx, by = _biggest_of(valid, size, xs, ys, colour, b, i, code)
    if obstacle:
        state, alpha = REBOUND, alpha_r
    elif seen:
        state, alpha = (RETURN if carrying else FORAGING), _atan((bx - 0.5) / (by - 0.0))
    elif carrying:
        state, alpha = RETURN, p.search_turn
    else:
        state, alpha = RANDOM, _NO_BLOB_ALPHA * choice3(key, _W_STREAM, step, i)
    omega = alpha / p.sample_period
    left = (2.0 * vx + omega * epuck.WHEEL_DISTANCE) / (2.0 * epuck.WHEEL_RADIUS)
    right = (2.0 * vx - omega * epuck.WHEEL_DISTANCE) / (2.0 * epuck.WHEEL_RADIUS)
    limit = epuck.MAX_WHEEL_SPEED
    command[b, i, 0] = min(max(left, -limit), limit)
    command[b, i, 1] = min(max(right, -limit), limit)
    return state


@register
class NestForager(CompiledController):
    """The paper's foraging DFSM with a return-to-nest state: forage green, carry home to
    the blue nest beacon, Rebound avoidance throughout (central-place foraging)."""

    name = "marconi-nest"
    Options = NestForagerOptions
    Params = NestForagerParams
    decide = decide
    state_names = ("B", "F", "R", "Ra", "Rt")

    def make_params(self) -> NestForagerParams:
        o = self.options
        return NestForagerParams(
            item_colour=_COLOURS[o.item_colour], nest_colour=_COLOURS[o.nest_colour],
            sample_period=o.sample_period, max_speed=o.max_speed,
            stop_threshold=o.stop_threshold, search_turn=o.search_turn,
            no_detection=self.context.no_detection, weights=_AVOIDER_WEIGHTS)
