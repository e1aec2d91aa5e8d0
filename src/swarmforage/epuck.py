"""The e-puck robot model: physical constants and the unicycle wheel equations (paper eq. 2).

Every constant names its source. "appendix" means the Lua listing in the paper's appendix
(Loma Marconi 2019); "scene" means the author's V-REP 3.6 scene files as decoded in the
project's reference notes; "datasheet" means the e-puck specification (gctronic).
"""

from __future__ import annotations

import numpy as np

#: Distance between the wheels [m] (appendix line 28; datasheet 51 mm).
WHEEL_DISTANCE = 0.051
#: Wheel radius [m]: diameter 0.041 m (appendix lines 29-30; datasheet 41 mm).
WHEEL_RADIUS = 0.041 / 2
#: Maximum wheel angular speed [rad/s] (appendix line 26; the assignment's limit).
MAX_WHEEL_SPEED = 6.24
#: Maximum forward speed [m/s] (appendix line 27): 6.24 rad/s x 0.0205 m = 0.128 m/s.
MAX_LINEAR_SPEED = 0.127
#: Body radius [m]: the V-REP model's body is about 7.4 cm across (scene).
BODY_RADIUS = 0.037
#: Body height [m]: the V-REP e-puck shell is about 5 cm tall (scene; datasheet 5 cm).
BODY_HEIGHT = 0.05


def wheel_speeds(vx: np.ndarray, omega: np.ndarray, *, left_gets_plus: bool = True,
                 limit: float = MAX_WHEEL_SPEED) -> np.ndarray:
    """Wheel angular speeds [rad/s] from forward speed ``vx`` [m/s] and turn rate ``omega``.

    Paper eq. 2: ``(2 Vx ± ω L) / (2 R)``. The appendix code (lines 215-216) gives the *left*
    wheel the ``+ω L`` term (``left_gets_plus=True``), so a positive ω turns the robot
    clockwise (to the right); the paper's text gives it to the right wheel. The result is
    clamped to ``±limit`` (appendix lines 218-222). Returns ``(..., 2)``: [left, right].

    >>> wheel_speeds(np.array(0.0), np.array(1.0)).round(3).tolist()
    [1.244, -1.244]
    """
    plus = (2.0 * vx + omega * WHEEL_DISTANCE) / (2.0 * WHEEL_RADIUS)
    minus = (2.0 * vx - omega * WHEEL_DISTANCE) / (2.0 * WHEEL_RADIUS)
    left, right = (plus, minus) if left_gets_plus else (minus, plus)
    return np.clip(np.stack([left, right], axis=-1), -limit, limit)


def body_velocity(wheels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward speed [m/s] and counter-clockwise turn rate [rad/s] of a differential drive.

    ``wheels``: ``(..., 2)`` [left, right] wheel angular speeds [rad/s].
    """
    left, right = wheels[..., 0], wheels[..., 1]
    v = WHEEL_RADIUS * (left + right) / 2.0
    w = WHEEL_RADIUS * (right - left) / WHEEL_DISTANCE
    return v, w
