"""The eight IR proximity sensors, modelled as V-REP cone sensors in the floor plane.

A reading is the distance from the sensor to the nearest point of a wall, an obstacle or
another robot inside the sensor's cone (opening ``opening_deg``, range ``range``), or ``no_detection`` when
there is none (appendix lines 116-123). Walls, obstacles and robot bodies are vertical, so the nearest point of the 3-D cone lies
in the sensor's horizontal plane and a 2-D sector is exact.

Compiled (numba). Per robot (:func:`read_robot`): the walls if it is near one, the
obstacles and polygon walls of its cell of the static grid (``geometry``), the other
robots within sensing reach (found densely for small swarms, by cell list for large ones,
in increasing index order: ``neighbours``), then the no-detection value and the noise.
:func:`read_proximity` is the Python face.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..accel import jit, jit_inline
from ..geometry import (CIRCLE, POLYGON, SQUARE, cell_range, nearest_on_segment, shape_count,
                        square_scene, static_fields, static_of, static_scene,
                        with_static_scene)
from ..neighbours import DENSE_LIMIT, maybe_grid, neighbours
from ..rng import TrialRandom

if TYPE_CHECKING:
    from ..arena import ArenaSpec, ObstacleSpec
    from ..scenario import ProximitySpec

#: Sensor directions [deg], ePuck_proxSensor1..8, 0 = forward, positive = left (scene decode).
VREP_ANGLES_DEG = (90.0, 45.0, 15.0, -15.0, -45.0, -90.0, -145.0, 145.0)
#: The real e-puck's IR layout in the same order (e-puck datasheet: about 17, 49, 90, 150 deg).
EPUCK_ANGLES_DEG = (90.0, 49.0, 17.0, -17.0, -49.0, -90.0, -150.0, 150.0)
#: Random stream of the sensor noise (see :class:`~swarmforage.rng.TrialRandom`).
NOISE_STREAM = 1



class _ProximityFields(NamedTuple):
    """What the kernels read of the sensors and the scene (from ``ProximitySpec``, the
    decoded V-REP scene, and the arena and body sizes); :func:`proximity_params`; then the
    arena's walls and the obstacles as ``static_*`` fields (``geometry.with_static_scene``)."""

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


ProximityParams = with_static_scene(_ProximityFields, "ProximityParams")


def sensor_angles(spec: ProximitySpec) -> np.ndarray:
    """``(8,)`` sensor directions [rad] relative to the heading."""
    return np.deg2rad(VREP_ANGLES_DEG if spec.layout == "vrep" else EPUCK_ANGLES_DEG)


@functools.lru_cache(maxsize=64)
def proximity_params(spec: ProximitySpec, arena_half: float, robot_radius: float,
                     arena: ArenaSpec | None = None, obstacles: tuple[ObstacleSpec, ...] = ()
                     ) -> ProximityParams:
    """The kernels' :class:`ProximityParams` for ``spec``, noisy when
    ``spec.noise_std > 0``, in the static scene of ``arena`` and ``obstacles`` (default:
    the bare square arena ``|x|, |y| <= arena_half``); cached, as they change only with
    the scene."""
    wall_reach = spec.ring_radius + spec.range
    return ProximityParams(
        angles=sensor_angles(spec), ring=float(spec.ring_radius), range=float(spec.range),
        half_open=float(np.deg2rad(spec.opening_deg) / 2.0), arena_half=float(arena_half),
        radius=float(robot_radius), reach=float(wall_reach + robot_radius),
        no_detection=float(spec.no_detection), noisy=bool(spec.noise_std > 0),
        **static_fields(square_scene(arena_half) if arena is None
                        else static_scene(arena, tuple(obstacles))))


def sensor_noise(spec: ProximitySpec, rng: TrialRandom, step: int, robots: int
                 ) -> np.ndarray:
    """``(B, N, 8)`` the noise added to step ``step``'s detections (already scaled)."""
    return spec.noise_std * rng.normal(NOISE_STREAM, step, (robots, len(sensor_angles(spec))))


def read_proximity(poses: np.ndarray, spec: ProximitySpec, arena_half: float,
                   robot_radius: float, rng: TrialRandom | None = None,
                   step: int = 0, arena: ArenaSpec | None = None,
                   obstacles: tuple[ObstacleSpec, ...] = ()) -> np.ndarray:
    """Readings ``(B, N, 8)`` [m] of every robot's sensors.

    ``poses``: ``(B, N, 3)``. A reading is in [0, range] for a detection and exactly
    ``spec.no_detection`` otherwise. Only robots near a wall and pairs of robots near each
    other are computed (everything else reads nothing). With ``spec.noise_std > 0`` and
    ``rng`` given, detections get Gaussian noise from the trial's random stream, clipped
    to [0, range]. ``arena`` and ``obstacles``: the static scene (default: the bare
    square arena of ``arena_half``).
    """
    prm = proximity_params(spec, arena_half, robot_radius, arena, tuple(obstacles))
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
def _segment_in_cone(ox, oy, ax, ay, bx, by, trig, s):
    """Distance [m] from a sensor at ``(ox, oy)`` to the nearest point of segment ``(ax,
    ay)-(bx, by)`` inside sensor ``s``'s cone (``trig``: :func:`_sensor_directions`), inf
    when none of it is: the segment is clipped to the wedge (left of one edge, right of
    the other: a convex wedge, the opening being below 180 deg), then the nearest point of
    what is left is the projection clamped to it."""
    dx, dy = bx - ax, by - ay
    t0, t1 = 0.0, 1.0
    for edge in range(2):
        ux, uy = trig[s, 2 + 2 * edge], trig[s, 3 + 2 * edge]
        sign = 1.0 if edge == 0 else -1.0
        f0 = sign * (ux * (ay - oy) - uy * (ax - ox))  # inside where f0 + t df >= 0
        df = sign * (ux * dy - uy * dx)
        if df == 0.0:
            if f0 < 0.0:
                return np.inf
        elif df > 0.0:
            t0 = max(t0, -f0 / df)
        else:
            t1 = min(t1, -f0 / df)
    if t0 > t1:
        return np.inf
    length2 = dx * dx + dy * dy
    t = ((ox - ax) * dx + (oy - ay) * dy) / length2 if length2 > 0.0 else 0.0
    t = min(max(t, t0), t1)
    return math.hypot(ax + t * dx - ox, ay + t * dy - oy)


@jit
def _disc_in_cone(dx, dy, radius, trig, s, cos_half):
    """Distance [m] from a sensor to the nearest point inside sensor ``s``'s cone of a
    disc of ``radius`` centred ``(dx, dy)`` from it, inf when the cone misses it (as for
    robots in :func:`read_robot`)."""
    cos_psi, sin_psi = trig[s, 0], trig[s, 1]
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
    return best


@jit
def _circle_wall_in_cone(ox, oy, radius, trig, s, cos_half):
    """Distance [m] from a sensor at ``(ox, oy)`` inside a circle arena of ``radius`` to
    the nearest wall point inside sensor ``s``'s cone: ``radius - |o|`` when the outward
    direction lies in the cone, else along the cone's edge nearer to it (the distance to
    the circle grows with the angle from the outward direction)."""
    rho = math.hypot(ox, oy)
    if rho <= 1e-12 or ox * trig[s, 0] + oy * trig[s, 1] >= rho * cos_half:
        return max(radius - rho, 0.0)
    best = np.inf
    for edge in range(2):
        ux, uy = trig[s, 2 + 2 * edge], trig[s, 3 + 2 * edge]
        along = ox * ux + oy * uy
        best = min(best, -along + math.sqrt(max(along * along - rho * rho
                                                + radius * radius, 0.0)))
    return max(best, 0.0)


@jit
def _static_in_cone(static, first, count, x, y, ox, oy, reach, trig, s, cos_half):
    """The nearest of the polygon walls' and obstacles' points inside sensor ``s``'s cone
    (sensor at ``(ox, oy)``), among the static grid's shapes of robot ``(x, y)``'s cell
    (``first``, ``count``: ``geometry.cell_range``); a shape farther than ``reach`` from
    the robot's centre is skipped (a box is seen by its sides)."""
    n_seg, n_cir = static.segments.shape[0], static.circles.shape[0]
    seg, cir = static.segments, static.circles
    best = np.inf
    for a in range(count):
        k = a if first < 0 else static.items[first + a]
        if k < n_seg:
            px, py = nearest_on_segment(x, y, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3])
            if (x - px) ** 2 + (y - py) ** 2 > reach * reach:
                continue
            best = min(best, _segment_in_cone(ox, oy, seg[k, 0], seg[k, 1], seg[k, 2],
                                              seg[k, 3], trig, s))
        elif k < n_seg + n_cir:
            q = k - n_seg
            if math.hypot(cir[q, 0] - x, cir[q, 1] - y) - cir[q, 2] > reach:
                continue
            best = min(best, _disc_in_cone(cir[q, 0] - ox, cir[q, 1] - oy, cir[q, 2], trig,
                                           s, cos_half))
    return best


@jit
def read_robot(b, i, poses, prm, noise, out, near, xy, grid, trig):
    """Every sensor reading of robot ``i`` of trial ``b`` into ``out[b, i]``: nearest wall
    or robot point in the cone, ``noise[b, i]`` (already scaled; unused unless
    ``prm.noisy``) added to detections. ``near``: scratch of at least N indices,
    ``trig``: of ``(S, 6)`` floats; ``xy``, ``grid``: :func:`trial_grid`.

    A square or rectangle arena's walls are the half-planes x >= half_x, x <= -half_x,
    y >= half_y, y <= -half_y (the square's: ``prm.arena_half``). For a wall at
    perpendicular distance d with inward normal angle nu, the nearest point inside the
    cone is at d / cos(delta), delta the angle from nu to the cone's nearest direction (0
    when nu lies inside it). A wall farther from the sensor than its range is skipped: its
    distance, ``d / cos(delta) >= d``, would read as no detection anyway.

    A robot is a disc; disc and cone are both convex, so the nearest point is the disc's
    nearest point when its bearing lies in the cone, else where a cone edge first enters
    the disc. The bearing test is a dot product, ``d . u(psi) >= |d| cos(half_open)``, not
    an arctangent: the same cone, the same bits on every CPU. A circle arena's wall:
    :func:`_circle_wall_in_cone`; a polygon arena's walls and the obstacles (segments and
    cylinders): :func:`_static_in_cone`, for the shapes of the robot's static cell."""
    n, sensors = poses.shape[1], prm.angles.shape[0]
    angles = prm.angles
    ring, rng, half_open, half = prm.ring, prm.range, prm.half_open, prm.arena_half
    radius = prm.radius
    wall_reach = ring + rng
    cos_half = math.cos(half_open)
    x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
    static = static_of(prm)
    shape = static.shape
    hx, hy = (half, half) if shape == SQUARE else (static.half_x, static.half_y)
    if shape == CIRCLE:
        near_wall = math.hypot(x, y) > static.radius - wall_reach
    elif shape == POLYGON:
        near_wall = False  # its walls are segments of the static scene
    else:
        near_wall = (abs(x) > hx - wall_reach) or (abs(y) > hy - wall_reach)
    first, n_static = -1, 0
    if static.solid:
        first, last = cell_range(static, x, y, wall_reach)
        n_static = shape_count(static) if first < 0 else last - first
    count = neighbours(near, xy, i, grid, prm.reach * prm.reach,
                       n <= DENSE_LIMIT) if n > 1 else 0
    if near_wall or count > 0 or n_static > 0:
        _sensor_directions(th, angles, half_open, trig)
    for s in range(sensors):
        best = np.inf
        if n_static > 0:
            best = _static_in_cone(static, first, n_static, x, y, x + ring * trig[s, 0],
                                   y + ring * trig[s, 1], wall_reach, trig, s, cos_half)
        if near_wall and shape == CIRCLE:
            best = min(best, _circle_wall_in_cone(x + ring * trig[s, 0],
                                                  y + ring * trig[s, 1], static.radius,
                                                  trig, s, cos_half))
        elif near_wall:
            psi = th + angles[s]
            ox, oy = x + ring * trig[s, 0], y + ring * trig[s, 1]
            for wall in range(4):
                if wall == 0:
                    nu, d = 0.0, hx - ox
                elif wall == 1:
                    nu, d = np.pi, hx + ox
                elif wall == 2:
                    nu, d = np.pi / 2, hy - oy
                else:
                    nu, d = -np.pi / 2, hy + oy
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
            dx = poses[b, j, 0] - (x + ring * trig[s, 0])
            dy = poses[b, j, 1] - (y + ring * trig[s, 1])
            out[b, i, s] = min(out[b, i, s], _disc_in_cone(dx, dy, radius, trig, s,
                                                           cos_half))
    noisy = prm.noisy
    for s in range(sensors):
        dist = out[b, i, s]
        if dist <= rng:
            if noisy:
                dist = min(max(dist + noise[b, i, s], 0.0), rng)
            out[b, i, s] = dist
        else:
            out[b, i, s] = prm.no_detection


@jit_inline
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
