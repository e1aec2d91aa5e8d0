"""A compiled controller: steer to the biggest green blob, away from what the proximity
sensors see, and wander when there is nothing to see.

Run it with ``controller.name = "homing.py:Homing"`` in a scenario file beside it. It is a
``CompiledController``: its ``decide`` is compiled by numba and runs inside the simulator's
many-steps kernel, one robot at a time (see docs/controllers.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from swarmforage.accel import jit
from swarmforage.controllers.compiled import CompiledController, uniform
from swarmforage.schema import option

GREEN = 2                 # swarmforage.sense.camera.COLOUR_GREEN
HOMING, AVOIDING, WANDERING = 0, 1, 2
WANDER_STREAM = 7         # this controller's own random stream


@dataclass(frozen=True)
class HomingOptions:
    speed: float = option(5.0, low=0.0, high=6.24, unit="rad/s",
                          help="wheel speed when the way is clear")
    gain: float = option(8.0, low=0.0, high=50.0, unit="rad/s",
                         help="wheel speed difference per unit of image offset")
    wander: float = option(2.0, low=0.0, high=6.24, unit="rad/s",
                           help="largest random wheel speed difference when nothing is seen")


class HomingParams(NamedTuple):
    speed: float
    gain: float
    wander: float
    no_detection: float   # the proximity sensors' reading for "nothing" [m]


@jit
def decide(p, obs, b, i, step, time, memory, key, command):
    """Robot ``i`` of trial ``b``: its wheel commands into ``command[b, i]``; its state."""
    prox, valid, colour, size = obs.proximity, obs.blob_valid, obs.blob_colour, obs.blob_size
    # an obstacle on the left (sensors 1-3) or the right (4-6): turn away from it
    left = min(prox[b, i, 0], prox[b, i, 1], prox[b, i, 2])
    right = min(prox[b, i, 3], prox[b, i, 4], prox[b, i, 5])
    if min(left, right) < p.no_detection:
        turn = p.speed if left < right else -p.speed
        command[b, i, 0], command[b, i, 1] = turn, -turn
        return AVOIDING
    best, best_size = -1, 0.0
    for k in range(valid.shape[2]):  # the fields taken out of obs once, before the loop
        if valid[b, i, k] and colour[b, i, k] == GREEN and size[b, i, k] > best_size:
            best, best_size = k, size[b, i, k]
    if best >= 0:  # image x grows to the right: a blob right of centre turns right
        offset = obs.blob_x[b, i, best] - 0.5
        command[b, i, 0] = min(p.speed + p.gain * offset, 6.24)
        command[b, i, 1] = min(p.speed - p.gain * offset, 6.24)
        return HOMING
    # a random turn, drawn from the trial's own stream: the same in any batch
    turn = p.wander * (2.0 * uniform(key, WANDER_STREAM, step, i) - 1.0)
    command[b, i, 0], command[b, i, 1] = p.speed + turn, p.speed - turn
    return WANDERING


class Homing(CompiledController):
    """Steers to the biggest green blob, avoids obstacles, wanders otherwise (compiled)."""

    name = "homing"
    Options = HomingOptions
    Params = HomingParams
    decide = decide
    state_names = ("homing", "avoiding", "wandering")

    def make_params(self) -> HomingParams:
        o = self.options
        return HomingParams(o.speed, o.gain, o.wander, self.context.no_detection)
