"""The three ground sensors: downward IR sensors at the front of the body reading the
floor's grey level and colour under them (floor regions, painted lines, nests).

A sensor reads the colour of the floor at its point: the first listed floor region
containing it (where regions overlap the first listed shows, as both cameras draw them:
``camera.reference``, ``camera.fast.statics.region_cover``; edges count as inside, as
there), else the arena's floor colour (``arena.floor_colour``). ``ground`` is that
colour's grey level (Rec. 709 luma, in [0, 1]: 1 white, 0 black), plus Gaussian noise of
``noise_std`` clamped to [0, 1]; ``ground_rgb`` the colour itself, noiseless. A real IR
sensor reads reflectance, not luma; luma is our reconstruction of a grey-level reading.

The noise is counter-based (``draws.normal`` on ``rng.GROUND_NOISE_STREAM``): the draws
of the state sensed at step ``t`` are ``TrialRandom.normal(GROUND_NOISE_STREAM, t,
(N * G,))``, robot ``i``'s sensor ``s`` at ``i * G + s``, the same in any batch, order
or thread count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..accel import jit, jit_inline
from ..draws import normal
from ..rng import GROUND_NOISE_STREAM
from ..schema import option

#: Sensors of the module (GCtronic e-puck ground sensor module: three, across the front).
GROUND_SENSORS = 3
#: Sensor positions in the robot frame [m] (x forward, y left), gs0, gs1, gs2. Webots'
#: e-puck model (cyberbotics/webots, projects/robots/gctronic/e-puck/protos): E-puck.proto
#: mounts the module 3 cm ahead of the centre (``GROUND_SENSOR_SLOT`` translation 0.03 0
#: 0.0003), E-puckGroundSensors.proto puts gs0..gs2 1 cm apart across it (translations
#: -0.01, 0, 0.01 along the board). Not taken from it: the board's 3 mm offset of the
#: sensors (its direction depends on the board's rotation, which differs between the
#: proto's versions) and which side gs0 is on: gs0 left, gs2 right is our reading.
SENSOR_XY = ((0.03, 0.01), (0.03, 0.0), (0.03, -0.01))
#: Rec. 709 luma weights: the grey level of a linear RGB colour.
LUMA = (0.2126, 0.7152, 0.0722)


@dataclass(frozen=True)
class GroundSpec:
    """The ground sensor module (``robots.ground``)."""

    enabled: bool = option(False, help="whether the robots carry the three ground sensors")
    noise_std: float = option(0.0, low=0.0, high=1.0, unit="grey level",
                              help="std of Gaussian noise added to each grey reading "
                                   "(0 = off)")


class GroundParams(NamedTuple):
    """What the ground kernels read: the sensors' positions and the floor's colours."""

    #: ``(G, 2)`` sensor positions in the robot frame [m] (G = 0: no robot carries them).
    sensors: np.ndarray
    #: ``(N,)`` bool, robot ``i`` carries the module (groups may differ).
    carried: np.ndarray
    #: ``(R, 5)`` floor regions: kind (0 rectangle, 1 circle), centre x, y, half x or
    #: radius, half y [m].
    regions: np.ndarray
    #: ``(R + 1, 3)`` colours: the floor's (row 0), then each region's.
    colours: np.ndarray
    #: Std of the grey level's Gaussian noise (0: none drawn).
    noise_std: float


def ground_params(scenario) -> GroundParams:
    """The ground kernels' inputs for ``scenario`` (zero sensors when none carry them)."""
    carried = scenario.carries("ground")
    sensors = np.asarray(SENSOR_XY if carried.any() else np.zeros((0, 2)), np.float64)
    rows = [(0.0 if r.shape == "rectangle" else 1.0, r.centre[0], r.centre[1],
             r.size[0] / 2 if r.shape == "rectangle" else r.radius,
             r.size[1] / 2 if r.shape == "rectangle" else r.radius)
            for r in scenario.regions]
    colours = [tuple(scenario.arena.floor_colour)] + [tuple(r.colour)
                                                       for r in scenario.regions]
    return GroundParams(sensors.reshape(-1, 2), carried,
                        np.asarray(rows, np.float64).reshape(-1, 5),
                        np.asarray(colours, np.float64),
                        float(scenario.robots.ground.noise_std))


@jit
def _floor_row(prm, x, y):
    """The row of ``prm.colours`` of the floor at (x, y): the first region holding it."""
    regions = prm.regions
    for r in range(regions.shape[0]):
        dx, dy = x - regions[r, 1], y - regions[r, 2]
        if regions[r, 0] == 0.0:
            if abs(dx) <= regions[r, 3] and abs(dy) <= regions[r, 4]:
                return r + 1
        elif dx * dx + dy * dy <= regions[r, 3] * regions[r, 3]:
            return r + 1
    return 0


@jit
def read_robot(b, i, poses, prm, out, rgb, step, wkeys):
    """Robot ``i`` of trial ``b``'s readings of the state sensed at ``step`` into
    ``out[b, i]`` (grey) and ``rgb[b, i]`` (``wkeys``: the world's stream keys)."""
    sensors = out.shape[2]
    if not prm.carried[i]:
        for s in range(sensors):
            out[b, i, s] = 0.0
            for c in range(3):
                rgb[b, i, s, c] = 0.0
        return
    x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
    cs, sn = math.cos(th), math.sin(th)
    for s in range(sensors):
        sx, sy = prm.sensors[s, 0], prm.sensors[s, 1]
        row = _floor_row(prm, x + cs * sx - sn * sy, y + sn * sx + cs * sy)
        grey = 0.0
        for c in range(3):
            rgb[b, i, s, c] = prm.colours[row, c]
            grey += LUMA[c] * prm.colours[row, c]
        if prm.noise_std > 0.0:
            grey += prm.noise_std * normal(wkeys[b], GROUND_NOISE_STREAM, step,
                                           i * sensors + s, poses.shape[1] * sensors)
            grey = min(max(grey, 0.0), 1.0)
        out[b, i, s] = grey


@jit_inline
def read_trial(b, poses, prm, out, rgb, step, wkeys):
    """:func:`read_robot` for every robot of trial ``b`` (nothing without sensors).
    Inlined, so a scene without ground sensors makes no call: the call alone, passing
    every array, cost the paper's scene about 0.2 us a trial-step."""
    if out.shape[2] > 0:
        _read_robots(b, poses, prm, out, rgb, step, wkeys)


@jit
def _read_robots(b, poses, prm, out, rgb, step, wkeys):
    for i in range(poses.shape[1]):
        read_robot(b, i, poses, prm, out, rgb, step, wkeys)


@jit
def read(poses, prm, out, rgb, step, wkeys):
    """:func:`read_trial` for every trial (the step-by-step path)."""
    for b in range(poses.shape[0]):
        read_trial(b, poses, prm, out, rgb, step, wkeys)
