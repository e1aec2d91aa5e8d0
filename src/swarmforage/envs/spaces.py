"""The environments' spaces: one robot's observation is its feature vector
(:mod:`swarmforage.learn.features`: each entry's range from :func:`feature_names`, float32)
and its action two numbers in [-1, 1] that :mod:`swarmforage.learn.actions` turns into
wheel speeds ("wheels": left, right times 6.24 rad/s; "vw": forward speed times 0.127 m/s,
turn rate times ``MAX_TURN_RATE``)."""

from __future__ import annotations

import numpy as np

from ..learn.features import FeatureSpec, feature_names
from . import require


def observation_space(spec: FeatureSpec, robots: int | None = None):
    """One robot's observation Box ``(F,)``, or ``robots`` robots' flattened ``(N * F,)``."""
    spaces = require("gymnasium.spaces")
    names = feature_names(spec)
    low = np.array([f.low for f in names], np.float32)
    high = np.array([f.high for f in names], np.float32)
    if robots is not None:
        low, high = np.tile(low, robots), np.tile(high, robots)
    return spaces.Box(low, high, dtype=np.float32)


def action_space(robots: int | None = None):
    """One robot's action Box ``(2,)`` in [-1, 1], or ``robots`` robots' ``(N * 2,)``."""
    spaces = require("gymnasium.spaces")
    shape = (2,) if robots is None else (2 * robots,)
    return spaces.Box(-1.0, 1.0, shape, dtype=np.float32)
