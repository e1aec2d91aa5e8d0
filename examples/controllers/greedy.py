"""A greedy forager: every robot steers to the biggest green blob its camera sees.

Run it from a scenario file next to this one: ``[controller] name = "greedy.py:Greedy"``
(docs/controllers.md). Vectorised: one step is a few array operations over all trials and
robots at once, no Python loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from swarmforage import epuck
from swarmforage.controllers import Action, Controller, Observation
from swarmforage.schema import option
from swarmforage.sense.camera.spec import COLOUR_GREEN


@dataclass(frozen=True)
class GreedyOptions:
    cruise: float = option(4.0, low=0.0, high=epuck.MAX_WHEEL_SPEED, unit="rad/s",
                           help="wheel speed when heading straight for a disk")
    gain: float = option(8.0, low=0.0, high=100.0, unit="rad/s",
                         help="wheel speed difference per image width the disk is off centre")
    search: float = option(2.0, low=0.0, high=epuck.MAX_WHEEL_SPEED, unit="rad/s",
                           help="turn-on-the-spot wheel speed while no disk is in sight")


class Greedy(Controller):
    """Steers to the biggest green blob in view; turns on the spot while none is seen."""

    name = "greedy"
    Options = GreedyOptions
    state_names = ("search", "chase")

    def act(self, obs: Observation) -> Action:
        blobs = obs.blobs
        green = blobs.valid & (blobs.colour == COLOUR_GREEN)  # (B, N, K)
        seen = green.any(axis=-1)  # (B, N)
        biggest = np.where(green, blobs.size, -1.0).argmax(axis=-1)[..., None]
        offset = np.take_along_axis(blobs.x, biggest, axis=-1)[..., 0] - 0.5  # > 0: right
        turn = np.where(seen, self.options.gain * offset, -self.options.search)
        forward = np.where(seen, self.options.cruise, 0.0)
        wheels = np.stack([forward + turn, forward - turn], axis=-1)
        wheels = np.clip(wheels, -epuck.MAX_WHEEL_SPEED, epuck.MAX_WHEEL_SPEED)
        return Action(wheels=wheels, state=seen.astype(np.int8))
