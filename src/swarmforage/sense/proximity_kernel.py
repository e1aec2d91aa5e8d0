"""The eight proximity sensors (``proximity.read_proximity``) as a numba kernel, bit for bit.

Per robot (``read_robot``): the walls if it is near one, the other robots within sensing
reach (found densely for small swarms, by cell list for large ones, in increasing index
order as the numpy path pairs them), then the no-detection value and the noise, with
numpy's expressions in numpy's order.
"""

from __future__ import annotations

import math

import numpy as np

from ..accel import load_numba
from ..cells_kernel import DENSE_LIMIT, maybe_grid, neighbours

nb = load_numba()

#: ``prm`` layout: ring radius, range, half opening, arena half side, body radius,
#: pair reach, no-detection reading, noise (0/1).
(Q_RING, Q_RANGE, Q_HALF_OPEN, Q_ARENA, Q_RADIUS, Q_REACH, Q_NO_DETECTION, Q_NOISE) = range(8)
N_PARAMS = 8

_jit = nb.njit(cache=True, error_model="numpy")


@_jit
def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@_jit
def trial_grid(b, poses, prm):
    """What :func:`read_robot` shares across the robots of trial ``b``: their positions and
    their cell list (a stand-in for small swarms, which pair densely)."""
    xy = poses[b, :, :2].copy()
    return xy, maybe_grid(xy, prm[Q_REACH], xy.shape[0] <= DENSE_LIMIT)


@_jit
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


@_jit
def read_robot(b, i, poses, angles, prm, noise, out, near, xy, grid, trig):
    """Every sensor reading of robot ``i`` of trial ``b`` into ``out[b, i]``: nearest wall
    or robot point in the cone, ``noise[b, i]`` (already scaled; unused unless
    ``prm[Q_NOISE]``) added to detections. ``near``: scratch of at least N indices,
    ``trig``: of ``(S, 6)`` floats; ``xy``, ``grid``: :func:`trial_grid`.

    A wall farther from the sensor than its range is skipped: its distance within the
    cone, ``d / cos(delta) >= d``, would read as no detection anyway."""
    n, sensors = poses.shape[1], angles.shape[0]
    ring, rng, half_open, half = prm[Q_RING], prm[Q_RANGE], prm[Q_HALF_OPEN], prm[Q_ARENA]
    radius = prm[Q_RADIUS]
    wall_reach = ring + rng
    cos_half = math.cos(half_open)
    x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
    near_wall = (abs(x) > half - wall_reach) or (abs(y) > half - wall_reach)
    count = neighbours(near, xy, i, grid, prm[Q_REACH] * prm[Q_REACH],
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
    noisy = prm[Q_NOISE] > 0
    for s in range(sensors):
        dist = out[b, i, s]
        if dist <= rng:
            if noisy:
                dist = min(max(dist + noise[b, i, s], 0.0), rng)
            out[b, i, s] = dist
        else:
            out[b, i, s] = prm[Q_NO_DETECTION]


@_jit
def read_trial(b, poses, angles, prm, noise, out, near):
    """:func:`read_robot` for every robot of trial ``b``."""
    xy, grid = trial_grid(b, poses, prm)
    trig = np.empty((angles.shape[0], 6))
    for i in range(poses.shape[1]):
        read_robot(b, i, poses, angles, prm, noise, out, near, xy, grid, trig)


@_jit
def read(poses, angles, prm, noise, out):
    """:func:`read_trial` for every trial."""
    near = np.empty(max(poses.shape[1], 1), np.int64)
    for b in range(poses.shape[0]):
        read_trial(b, poses, angles, prm, noise, out, near)
