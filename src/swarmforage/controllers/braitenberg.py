"""A Braitenberg obstacle avoider: the smallest useful controller, showing the protocol.

Each proximity sensor's activation (1 when touching, 0 at no detection) speeds up the wheel
on its own side and slows the other, so the robot veers away from what it senses; the
front-right weight is a little smaller than the front-left one, so that an obstacle dead
ahead (equal activations) still turns it, and it slows down as the front sensors fire.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import epuck
from ..schema import option
from . import register
from .base import Action, Controller, Observation

#: Per-sensor turn weight, sensors 1..8 (+: obstacle on the left, turn right). Sensor 4's
#: -0.8 breaks the tie of a symmetric obstacle ahead (our choice).
_SIDE = np.array([1.0, 1.0, 1.0, -0.8, -1.0, -1.0, 0.0, 0.0])
#: Sensors 2-5 look ahead: their activation slows the robot down.
_FRONT = slice(1, 5)


@dataclass(frozen=True)
class BraitenbergOptions:
    cruise: float = option(4.0, low=-epuck.MAX_WHEEL_SPEED, high=epuck.MAX_WHEEL_SPEED,
                           unit="rad/s", help="wheel speed with nothing in sight")
    gain: float = option(6.0, low=0.0, high=100.0, unit="rad/s",
                         help="wheel speed change at full activation")


@register
class Braitenberg(Controller):
    """Braitenberg vehicle 3b: avoids walls and robots using only the proximity sensors."""

    name = "braitenberg"
    Options = BraitenbergOptions
    state_names = ("cruise", "avoid")

    def act(self, obs: Observation) -> Action:
        activation = np.clip(1.0 - obs.proximity / obs.no_detection, 0.0, 1.0)
        turn = (activation * _SIDE).sum(axis=-1)  # > 0: obstacle on the left
        forward = self.options.cruise * (1.0 - activation[..., _FRONT].max(axis=-1))
        left = forward + self.options.gain * turn
        right = forward - self.options.gain * turn
        wheels = np.clip(np.stack([left, right], axis=-1), -epuck.MAX_WHEEL_SPEED,
                         epuck.MAX_WHEEL_SPEED)
        return Action(wheels=wheels, state=(activation.max(axis=-1) > 0).astype(np.int8))
