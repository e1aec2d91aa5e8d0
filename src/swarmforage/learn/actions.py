"""A learned controller's two outputs in [-1, 1] as wheel speeds: one rule for the ``mlp``
controller's compiled decision and the environments' actions (:mod:`swarmforage.envs`).

- ``"wheels"``: left and right wheel speeds, times the motors' limit (6.24 rad/s,
  ``epuck.MAX_WHEEL_SPEED``);
- ``"vw"``: forward speed times the e-puck's top speed (0.127 m/s,
  ``epuck.MAX_LINEAR_SPEED``) and counter-clockwise turn rate times its top turn rate on
  the spot (:data:`MAX_TURN_RATE`), as wheel speeds (``epuck.body_velocity`` inverted),
  clamped to the motors' limit.
"""

from __future__ import annotations

import numpy as np

from .. import epuck
from ..accel import jit, jit_inline

ACTIONS = ("wheels", "vw")
#: Top turn rate on the spot [rad/s]: both wheels at top speed, opposite ways.
MAX_TURN_RATE = 2.0 * epuck.MAX_LINEAR_SPEED / epuck.WHEEL_DISTANCE


@jit_inline
def to_wheels(a0, a1, vw):
    """Outputs ``(a0, a1)`` in [-1, 1] as (left, right) wheel speeds [rad/s] (module
    docstring); outputs beyond [-1, 1] are clamped."""
    limit = epuck.MAX_WHEEL_SPEED
    a0, a1 = min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
    if not vw:
        return a0 * limit, a1 * limit
    v, w = a0 * epuck.MAX_LINEAR_SPEED, a1 * MAX_TURN_RATE
    left = (v - 0.5 * w * epuck.WHEEL_DISTANCE) / epuck.WHEEL_RADIUS
    right = (v + 0.5 * w * epuck.WHEEL_DISTANCE) / epuck.WHEEL_RADIUS
    return min(max(left, -limit), limit), min(max(right, -limit), limit)


@jit
def _batch_wheels(actions, vw, out):
    for b in range(actions.shape[0]):
        for i in range(actions.shape[1]):
            out[b, i, 0], out[b, i, 1] = to_wheels(actions[b, i, 0], actions[b, i, 1], vw)


def wheel_speeds(actions: np.ndarray, action: str = "wheels") -> np.ndarray:
    """``(B, N, 2)`` wheel speeds [rad/s] of actions ``(B, N, 2)`` in [-1, 1]."""
    if action not in ACTIONS:
        raise ValueError(f"action {action!r}: one of {', '.join(ACTIONS)}")
    a = np.ascontiguousarray(actions, dtype=np.float64)
    out = np.empty(a.shape)
    _batch_wheels(a, action == "vw", out)
    return out
