"""The eight proximity sensors (``proximity.read_proximity``) as numba kernels, bit for bit.

Two compiled passes around one numpy call: ``pairs`` finds the pairs of robots within
sensing reach (densely for small swarms, by cell list for large ones) and the offsets
from each sensor to the other robot; numpy's ``arctan2`` gives their bearings (libm's
differs from numpy's in the last bit for some arguments); ``readings`` does the walls,
the other robots' circles and the no-detection value, with numpy's expressions in
numpy's order.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .cells_kernel import DENSE_LIMIT, maybe_grid, neighbours

#: ``prm`` layout: ring radius, range, half opening, arena half side, body radius,
#: pair reach, no-detection reading, noise (0/1).
(Q_RING, Q_RANGE, Q_HALF_OPEN, Q_ARENA, Q_RADIUS, Q_REACH, Q_NO_DETECTION, Q_NOISE) = range(8)
N_PARAMS = 8

_jit = nb.njit(cache=True, error_model="numpy")


@_jit
def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


@_jit
def pairs(poses, angles, prm):
    """Ordered pairs ``(P, 3)`` (trial, viewer, other) within reach, sorted, and the
    offsets ``(P, S, 2)`` from each of the viewer's sensors to the other's centre."""
    batch, n = poses.shape[0], poses.shape[1]
    reach2 = prm[Q_REACH] * prm[Q_REACH]
    dense = n <= DENSE_LIMIT
    near = np.empty(max(n, 1), np.int64)
    count = np.zeros(batch + 1, np.int64)
    found = np.empty((0, 3), np.int64)
    for sweep in range(2):  # count, then fill
        for b in range(batch):
            xy = poses[b, :, :2].copy()
            grid = maybe_grid(xy, prm[Q_REACH], dense)
            k = count[b]
            for i in range(n):
                m = neighbours(near, xy, i, grid, reach2, dense)
                if sweep == 1:
                    for a in range(m):
                        found[k + a, 0], found[k + a, 1], found[k + a, 2] = b, i, near[a]
                k += m
            if sweep == 0:
                count[b + 1] = k
        if sweep == 0:
            found = np.empty((count[batch], 3), np.int64)
    offsets = np.empty((found.shape[0], angles.shape[0], 2))
    ring = prm[Q_RING]
    for p in range(found.shape[0]):
        b, i, j = found[p, 0], found[p, 1], found[p, 2]
        for s in range(angles.shape[0]):
            psi = poses[b, i, 2] + angles[s]
            ox = poses[b, i, 0] + ring * math.cos(psi)
            oy = poses[b, i, 1] + ring * math.sin(psi)
            offsets[p, s, 0], offsets[p, s, 1] = poses[b, j, 0] - ox, poses[b, j, 1] - oy
    return found, offsets


@_jit
def readings(poses, angles, prm, found, offsets, bearings, noise, out):
    """Every sensor's reading into ``out`` ``(B, N, S)``: nearest wall or robot point in
    the cone, ``noise`` (``(B, N, S)`` already scaled, or empty) added to detections."""
    batch, n, sensors = poses.shape[0], poses.shape[1], angles.shape[0]
    ring, rng, half_open, half = prm[Q_RING], prm[Q_RANGE], prm[Q_HALF_OPEN], prm[Q_ARENA]
    radius = prm[Q_RADIUS]
    wall_reach = ring + rng
    for b in range(batch):
        for i in range(n):
            x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
            near_wall = (abs(x) > half - wall_reach) or (abs(y) > half - wall_reach)
            for s in range(sensors):
                best = np.inf
                if near_wall:
                    psi = th + angles[s]
                    ox, oy = x + ring * math.cos(psi), y + ring * math.sin(psi)
                    for wall in range(4):
                        if wall == 0:
                            nu, d = 0.0, half - ox
                        elif wall == 1:
                            nu, d = np.pi, half + ox
                        elif wall == 2:
                            nu, d = np.pi / 2, half - oy
                        else:
                            nu, d = -np.pi / 2, half + oy
                        delta = max(abs(_wrap(psi - nu)) - half_open, 0.0)
                        cos = math.cos(delta)
                        dist = max(d, 0.0) / max(cos, 1e-12) if cos > 1e-12 else np.inf
                        best = min(best, dist)
                out[b, i, s] = best
    for p in range(found.shape[0]):
        b, i = found[p, 0], found[p, 1]
        for s in range(sensors):
            psi = poses[b, i, 2] + angles[s]
            dx, dy = offsets[p, s, 0], offsets[p, s, 1]
            rho = math.hypot(dx, dy)
            inside = abs(_wrap(bearings[p, s] - psi)) <= half_open
            best = max(rho - radius, 0.0) if inside else np.inf
            for edge in (psi - half_open, psi + half_open):
                ux, uy = math.cos(edge), math.sin(edge)
                along = dx * ux + dy * uy
                cross = dx * uy - dy * ux
                perp2 = cross * cross
                t = along - math.sqrt(max(radius * radius - perp2, 0.0))
                if along > 0 and perp2 <= radius * radius:
                    best = min(best, max(t, 0.0))
            out[b, i, s] = min(out[b, i, s], best)
    noisy = prm[Q_NOISE] > 0
    for b in range(batch):
        for i in range(n):
            for s in range(sensors):
                dist = out[b, i, s]
                if dist <= rng:
                    if noisy:
                        dist = min(max(dist + noise[b, i, s], 0.0), rng)
                    out[b, i, s] = dist
                else:
                    out[b, i, s] = prm[Q_NO_DETECTION]
