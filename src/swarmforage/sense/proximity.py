"""The eight IR proximity sensors, modelled as V-REP cone sensors in the floor plane.

A reading is the distance from the sensor to the nearest point of a wall or another robot
inside the sensor's cone (opening ``opening_deg``, range ``range``), or ``no_detection`` when
there is none (appendix lines 116-123). Walls and robot bodies are vertical, so the nearest
point of the 3-D cone lies in the sensor's horizontal plane and a 2-D sector is exact.
"""

from __future__ import annotations

import functools

import numpy as np

from ..angles import wrap_angle
from ..neighbours import pairs_within
from ..rng import TrialRandom
from ..scenario import ProximitySpec

#: Sensor directions [deg], ePuck_proxSensor1..8, 0 = forward, positive = left (scene decode).
VREP_ANGLES_DEG = (90.0, 45.0, 15.0, -15.0, -45.0, -90.0, -145.0, 145.0)
#: The real e-puck's IR layout in the same order (e-puck datasheet: about 17, 49, 90, 150 deg).
EPUCK_ANGLES_DEG = (90.0, 49.0, 17.0, -17.0, -49.0, -90.0, -150.0, 150.0)
#: Random stream of the sensor noise (see :class:`~swarmforage.rng.TrialRandom`).
NOISE_STREAM = 1


def sensor_angles(spec: ProximitySpec) -> np.ndarray:
    """``(8,)`` sensor directions [rad] relative to the heading."""
    return np.deg2rad(VREP_ANGLES_DEG if spec.layout == "vrep" else EPUCK_ANGLES_DEG)


def _sector_to_halfplanes(ox: np.ndarray, oy: np.ndarray, psi: np.ndarray, half_open: float,
                          half: float) -> np.ndarray:
    """Distance from sensor origins to the nearest wall point inside each sector.

    The arena walls are the half-planes x >= half, x <= -half, y >= half, y <= -half. For a
    wall at perpendicular distance d with inward normal angle nu, the nearest point reachable
    inside the sector is at d / cos(delta), delta being the angle from nu to the nearest
    direction of the sector (0 when nu lies inside it). Returns ``inf`` where no wall is
    reachable. Shapes broadcast; result has the shape of ``ox``.
    """
    best = np.full(np.broadcast(ox, psi).shape, np.inf)
    for nu, d in ((0.0, half - ox), (np.pi, half + ox), (np.pi / 2, half - oy),
                  (-np.pi / 2, half + oy)):
        off = np.abs(wrap_angle(psi - nu))
        delta = np.maximum(off - half_open, 0.0)
        cos = np.cos(delta)
        dist = np.where(cos > 1e-12, np.maximum(d, 0.0) / np.maximum(cos, 1e-12), np.inf)
        best = np.minimum(best, dist)
    return best


def _sector_to_circles(ox: np.ndarray, oy: np.ndarray, psi: np.ndarray, half_open: float,
                       cx: np.ndarray, cy: np.ndarray, radius: float) -> np.ndarray:
    """Distance from each sensor origin to the nearest point of each circle inside its sector.

    ``ox, oy, psi``: ``(P, S)`` sensor origins and directions; ``cx, cy``: ``(P, 1)`` the
    circle each row looks at. Disk and sector are both
    convex, so the nearest point is the circle's nearest point when the circle's bearing lies
    in the sector, and otherwise where a sector edge first enters the circle. The bearing
    test is a dot product, ``d . u(psi) >= |d| cos(half_open)``, not an arctangent: the
    same cone, and the same bits in numpy and in the compiled kernel on every CPU.
    """
    dx, dy = cx - ox, cy - oy
    rho = np.hypot(dx, dy)
    inside = dx * np.cos(psi) + dy * np.sin(psi) >= rho * np.cos(half_open)
    best = np.where(inside, np.maximum(rho - radius, 0.0), np.inf)
    for edge in (psi - half_open, psi + half_open):
        ux, uy = np.cos(edge), np.sin(edge)
        along = dx * ux + dy * uy
        perp2 = (dx * uy - dy * ux) ** 2
        hit = (along > 0) & (perp2 <= radius * radius)
        t = along - np.sqrt(np.maximum(radius * radius - perp2, 0.0))
        best = np.minimum(best, np.where(hit, np.maximum(t, 0.0), np.inf))
    return best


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
    other are computed (everything else reads nothing). With ``spec.noise_std > 0``
    detections get Gaussian noise from the trial's random stream, clipped to [0, range].
    Runs ``proximity_kernel`` when numba is enabled, else numpy: the same numbers.
    """
    batch, robots, _ = poses.shape
    if True:
        noisy = spec.noise_std > 0 and rng is not None
        noise = sensor_noise(spec, rng, step, robots) if noisy else _NO_NOISE
        return _read_compiled(np.ascontiguousarray(poses, dtype=np.float64),
                              *kernel_params(spec, arena_half, robot_radius, noisy), noise)
    angles = sensor_angles(spec)
    half_open = np.deg2rad(spec.opening_deg) / 2.0
    wall_reach = spec.ring_radius + spec.range
    dist = np.full((batch, robots, len(angles)), np.inf)

    near_wall = np.nonzero((np.abs(poses[..., :2]) > arena_half - wall_reach).any(axis=-1))
    if near_wall[0].size:
        p = poses[near_wall]  # (M, 3)
        psi = p[:, 2:3] + angles
        ox = p[:, 0:1] + spec.ring_radius * np.cos(psi)
        oy = p[:, 1:2] + spec.ring_radius * np.sin(psi)
        dist[near_wall] = _sector_to_halfplanes(ox, oy, psi, half_open, arena_half)

    b, i, j = pairs_within(poses[..., :2], wall_reach + robot_radius)
    if b.size:
        p, q = poses[b, i], poses[b, j]  # (P, 3) viewer, other
        psi = p[:, 2:3] + angles
        ox = p[:, 0:1] + spec.ring_radius * np.cos(psi)
        oy = p[:, 1:2] + spec.ring_radius * np.sin(psi)
        to_robot = _sector_to_circles(ox, oy, psi, half_open, q[:, 0:1], q[:, 1:2],
                                      robot_radius)  # (P, S)
        np.minimum.at(dist, (b, i), to_robot)

    detected = dist <= spec.range
    if spec.noise_std > 0 and rng is not None:
        noisy = dist + sensor_noise(spec, rng, step, robots)
        dist = np.clip(noisy, 0.0, spec.range)
    return np.where(detected, dist, spec.no_detection)


_NO_NOISE = np.zeros((0, 0, 0))


@functools.lru_cache(maxsize=64)
def kernel_params(spec: ProximitySpec, arena_half: float, robot_radius: float,
                   noisy: bool) -> tuple[np.ndarray, np.ndarray]:
    """``proximity_kernel``'s sensor angles and scalars (``Q_*``), as the numpy path
    computes them; cached, as they change only with the scene."""
    wall_reach = spec.ring_radius + spec.range
    prm = np.array([spec.ring_radius, spec.range, np.deg2rad(spec.opening_deg) / 2.0,
                    arena_half, robot_radius, wall_reach + robot_radius, spec.no_detection,
                    float(noisy)])
    return sensor_angles(spec), prm


def _read_compiled(poses: np.ndarray, angles: np.ndarray, prm: np.ndarray,
                   noise: np.ndarray) -> np.ndarray:
    """:func:`read_proximity` by the kernel."""
    from . import proximity_kernel as pk
    out = np.empty((*poses.shape[:2], angles.size))
    pk.read(poses, angles, prm, noise, out)
    return out
