"""The eight IR proximity sensors, modelled as V-REP cone sensors in the floor plane.

A reading is the distance from the sensor to the nearest point of a wall or another robot
inside the sensor's cone (opening ``opening_deg``, range ``range``), or ``no_detection`` when
there is none (appendix lines 116-123). Walls and robot bodies are vertical, so the nearest
point of the 3-D cone lies in the sensor's horizontal plane and a 2-D sector is exact.

Compiled (numba). Per robot (:func:`read_robot`): the walls if it is near one, the other
robots within sensing reach (found densely for small swarms, by cell list for large ones,
in increasing index order: ``neighbours``), then the no-detection value and the noise.
:func:`read_proximity` is the Python face.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..accel import jit
from ..neighbours import DENSE_LIMIT, maybe_grid, neighbours
from ..rng import TrialRandom

if TYPE_CHECKING:
    from ..scenario import ProximitySpec

#: Sensor directions [deg], ePuck_proxSensor1..8, 0 = forward, positive = left (scene decode).
VREP_ANGLES_DEG = (90.0, 45.0, 15.0, -15.0, -45.0, -90.0, -145.0, 145.0)
#: The real e-puck's IR layout in the same order (e-puck datasheet: about 17, 49, 90, 150 deg).
EPUCK_ANGLES_DEG = (90.0, 49.0, 17.0, -17.0, -49.0, -90.0, -150.0, 150.0)
#: Random stream of the sensor noise (see :class:`~swarmforage.rng.TrialRandom`).
NOISE_STREAM = 1



class ProximityParams(NamedTuple):
    """What the kernels read of the sensors and the scene (from ``ProximitySpec``, the
    decoded V-REP scene, and the arena and body sizes); :func:`proximity_params`."""

    #: ``(S,)`` sensor directions [rad] relative to the heading (:func:`sensor_angles`).
    angles: np.ndarray
    #: Radius [m] of the ring the sensors sit on (``ProximitySpec.ring_radius``).
    ring: float
    #: Detection range [m] of each cone, from its sensor (``ProximitySpec.range``).
    range: float
    #: Half the cone's opening [rad] (``ProximitySpec.opening_deg`` / 2).
    half_open: float
    #: Half the arena's side [m]: the walls are at x, y = +-arena_half.
    arena_half: float
    #: Robot body radius [m] (``RobotSpec.radius``): other robots are discs this wide.
    radius: float
    #: Centre distance [m] within which another robot can be seen: ring + range + radius.
    reach: float
    #: Reading [m] of a sensor that sees nothing (``ProximitySpec.no_detection``).
    no_detection: float
    #: Whether detections get the noise array added (noise_std > 0 and a random source).
    noisy: bool


def sensor_angles(spec: ProximitySpec) -> np.ndarray:
    """``(8,)`` sensor directions [rad] relative to the heading."""
    return np.deg2rad(VREP_ANGLES_DEG if spec.layout == "vrep" else EPUCK_ANGLES_DEG)


@functools.lru_cache(maxsize=64)
def proximity_params(spec: ProximitySpec, arena_half: float, robot_radius: float
                     ) -> ProximityParams:
    """The kernels' :class:`ProximityParams` for ``spec``, noisy when
    ``spec.noise_std > 0``; cached, as they change only with the scene."""
    wall_reach = spec.ring_radius + spec.range
    return ProximityParams(
        angles=sensor_angles(spec), ring=float(spec.ring_radius), range=float(spec.range),
        half_open=float(np.deg2rad(spec.opening_deg) / 2.0), arena_half=float(arena_half),
        radius=float(robot_radius), reach=float(wall_reach + robot_radius),
        no_detection=float(spec.no_detection), noisy=bool(spec.noise_std > 0))


def sensor_noise(spec: ProximitySpec, rng: TrialRandom, step: int, robots: int
                 ) -> np.ndarray:
    """``(B, N, 8)`` the noise added to step ``step``'s detections (already scaled)."""
    return spec.noise_std * rng.normal(NOISE_STREAM, step, (robots, len(sensor_angles(spec))))


def read_proximity(poses: np.ndarray, spec: ProximitySpec, arena_half: float,
                   robot_radius: float, rng: TrialRandom | None = None,
                   step: int = 0) -> np.ndarray:
    """Readings ``(B, N, 8)`` [m] of every robot's sensors.

    ``poses``: ``(B, N, 3)``. A reading is in [0, range] for a detection and exactly
    ``spec.no_detection`` otherwise. Only robots near a wall and pairs of robots near each
    other are computed (everything else reads nothing). With ``spec.noise_std > 0`` and
    ``rng`` given, detections get Gaussian noise from the trial's random stream, clipped
    to [0, range].
    """
    prm = proximity_params(spec, arena_half, robot_radius)
    robots = poses.shape[1]
    if prm.noisy and rng is not None:
        noise = sensor_noise(spec, rng, step, robots)
    else:
        prm, noise = prm._replace(noisy=False), _NO_NOISE
    poses = np.ascontiguousarray(poses, dtype=np.float64)
    out = np.empty((*poses.shape[:2], prm.angles.size))
    read(poses, prm, noise, out)
    return out


_NO_NOISE = np.zeros((0, 0, 0))


@jit
def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@jit
def trial_grid(b, poses, prm):
    """What :func:`read_robot` shares across the robots of trial ``b``: their positions and
    their cell list (a stand-in for small swarms, which pair densely)."""
    xy = poses[b, :, :2].copy()
    return xy, maybe_grid(xy, prm.reach, xy.shape[0] <= DENSE_LIMIT)


@jit
def _sensor_directions(th, angles, half_open, trig):
    """``trig[s]``: cos and sin of sensor ``s``'s direction and of its cone's two edges,
    for a robot heading ``th`` (shared by the walls and every neighbour)."""
    for s in range(angles.shape[0]):
        psi = th + angles[s]
        trig[s, 0], trig[s, 1] = math.cos(psi), math.sin(psi)
        edge = psi - half_open
        trig[s, 2], trig[s, 3] = math.cos(edge), math.sin(edge)
        edge = psi + half_open
        trig[s, 4], trig[s, 5] = math.cos(edge), math.sin(edge)


@jit
def read_robot(b, i, poses, prm, noise, out, near, xy, grid, trig):
    """Every sensor reading of robot ``i`` of trial ``b`` into ``out[b, i]``: nearest wall
    or robot point in the cone, ``noise[b, i]`` (already scaled; unused unless
    ``prm.noisy``) added to detections. ``near``: scratch of at least N indices,
    ``trig``: of ``(S, 6)`` floats; ``xy``, ``grid``: :func:`trial_grid`.

    Walls are the half-planes x >= half, x <= -half, y >= half, y <= -half. For a wall at
    perpendicular distance d with inward normal angle nu, the nearest point inside the
    cone is at d / cos(delta), delta the angle from nu to the cone's nearest direction (0
    when nu lies inside it). A wall farther from the sensor than its range is skipped: its
    distance, ``d / cos(delta) >= d``, would read as no detection anyway.

    A robot is a disc; disc and cone are both convex, so the nearest point is the disc's
    nearest point when its bearing lies in the cone, else where a cone edge first enters
    the disc. The bearing test is a dot product, ``d . u(psi) >= |d| cos(half_open)``, not
    an arctangent: the same cone, the same bits on every CPU."""
    n, sensors = poses.shape[1], prm.angles.shape[0]
    angles = prm.angles
    ring, rng, half_open, half = prm.ring, prm.range, prm.half_open, prm.arena_half
    radius = prm.radius
    wall_reach = ring + rng
    cos_half = math.cos(half_open)
    x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
    near_wall = (abs(x) > half - wall_reach) or (abs(y) > half - wall_reach)
    count = neighbours(near, xy, i, grid, prm.reach * prm.reach,
                       n <= DENSE_LIMIT) if n > 1 else 0
    if near_wall or count > 0:
        _sensor_directions(th, angles, half_open, trig)
    for s in range(sensors):
        best = np.inf
        if near_wall:
            psi = th + angles[s]
            ox, oy = x + ring * trig[s, 0], y + ring * trig[s, 1]
            for wall in range(4):
                if wall == 0:
                    nu, d = 0.0, half - ox
                elif wall == 1:
                    nu, d = np.pi, half + ox
                elif wall == 2:
                    nu, d = np.pi / 2, half - oy
                else:
                    nu, d = -np.pi / 2, half + oy
                if d > rng:
                    continue
                delta = max(abs(_wrap(psi - nu)) - half_open, 0.0)
                cos = math.cos(delta)
                dist = max(d, 0.0) / max(cos, 1e-12) if cos > 1e-12 else np.inf
                best = min(best, dist)
        out[b, i, s] = best
    for a in range(count):
        j = near[a]
        for s in range(sensors):
            cos_psi, sin_psi = trig[s, 0], trig[s, 1]
            dx = poses[b, j, 0] - (x + ring * cos_psi)
            dy = poses[b, j, 1] - (y + ring * sin_psi)
            rho = math.hypot(dx, dy)
            inside = dx * cos_psi + dy * sin_psi >= rho * cos_half
            best = max(rho - radius, 0.0) if inside else np.inf
            for edge in range(2):
                ux, uy = trig[s, 2 + 2 * edge], trig[s, 3 + 2 * edge]
                along = dx * ux + dy * uy
                cross = dx * uy - dy * ux
                perp2 = cross * cross
                t = along - math.sqrt(max(radius * radius - perp2, 0.0))
                if along > 0 and perp2 <= radius * radius:
                    best = min(best, max(t, 0.0))
            out[b, i, s] = min(out[b, i, s], best)
    noisy = prm.noisy
    for s in range(sensors):
        dist = out[b, i, s]
        if dist <= rng:
            if noisy:
                dist = min(max(dist + noise[b, i, s], 0.0), rng)
            out[b, i, s] = dist
        else:
            out[b, i, s] = prm.no_detection


@jit
def read_trial(b, poses, prm, noise, out, near):
    """:func:`read_robot` for every robot of trial ``b``."""
    xy, grid = trial_grid(b, poses, prm)
    trig = np.empty((prm.angles.shape[0], 6))
    for i in range(poses.shape[1]):
        read_robot(b, i, poses, prm, noise, out, near, xy, grid, trig)


@jit
def read(poses, prm, noise, out):
    """:func:`read_trial` for every trial."""
    near = np.empty(max(poses.shape[1], 1), np.int64)
    for b in range(poses.shape[0]):
        read_trial(b, poses, prm, noise, out, near)
