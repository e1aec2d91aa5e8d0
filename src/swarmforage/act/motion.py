"""Unicycle motion: a differential-drive robot driving its wheels' exact arc."""

from __future__ import annotations

import math

import numpy as np

from ..accel import jit



@jit
def arc(x, y, theta, left, right, h, wheel_radius, wheel_distance):
    """The pose (x [m], y [m], heading [rad] in [-pi, pi)) after driving the wheel speeds
    ``left``, ``right`` [rad/s] for ``h`` [s] from ``(x, y, theta)``: along a circle, or a
    straight line when the turn is below 1e-9 rad (``epuck.body_velocity``'s v and w)."""
    v = wheel_radius * (left + right) / 2.0
    w = wheel_radius * (right - left) / wheel_distance
    turn = w * h
    if abs(turn) < 1e-9:
        dx = v * h * math.cos(theta + turn / 2)
        dy = v * h * math.sin(theta + turn / 2)
    else:
        dx = v / w * (math.sin(theta + turn) - math.sin(theta))
        dy = -v / w * (math.cos(theta + turn) - math.cos(theta))
    return x + dx, y + dy, (theta + turn + np.pi) % (2 * np.pi) - np.pi
