"""Culling in the compiled camera: which disks and robots a view looks at at all.

A view only looks at the disks and robots whose bounding circles meet its horizontal field
of view (a wedge) within the farthest distance anything can still cover a pixel centre
(floor disks: the farthest image row that meets the floor before the far plane; robot
parts: the far plane; ``params.camera_params``). Both lists come from a per-trial uniform
grid, so a view's work does not grow with the number of robots or disks in the arena. The
later stages apply the exact tests (per disk, per part, per pixel), so culling changes no
result; candidates are listed in index order, the order ties downstream are broken in.
"""

from __future__ import annotations

import math

import numpy as np

from ....neighbours import sort_ascending
from .scalar import INF, borrow, jit

#: Points per trial up to which the culling scans them all (no grid).
GRID_MIN = 128


@jit
def _extent(poses, disks):
    """Half side of a square around the origin holding every robot and disk."""
    half = 1e-9
    for b in range(poses.shape[0]):
        for i in range(poses.shape[1]):
            half = max(half, abs(poses[b, i, 0]), abs(poses[b, i, 1]))
        for i in range(disks.shape[1]):
            half = max(half, abs(disks[b, i, 0]), abs(disks[b, i, 1]))
    return half * (1 + 1e-12)


@jit
def _grid_cells(half, cell, count):
    """Cells per side of a grid of ``count`` points per trial: one (a plain scan in index
    order) up to ``GRID_MIN`` points, else about ``cell`` metres each."""
    if count <= GRID_MIN:
        return 1
    return max(1, min(int(2.0 * half / cell), 1024))


@jit
def _build_grid(xy, half, cells):
    """Counting sort of every trial's points ``xy`` ``(B, M, 2)`` into ``cells x cells``
    cells over the square ``|x|, |y| <= half``: (start ``(B * cells^2 + 1,)``, indices),
    indices ascending within a cell."""
    batch, m = xy.shape[0], xy.shape[1]
    size = 2.0 * half / cells
    cell_of = np.empty(batch * m, np.int64)
    count = np.zeros(batch * cells * cells + 1, np.int64)
    for b in range(batch):
        for i in range(m):
            gx = min(max(int((xy[b, i, 0] + half) / size), 0), cells - 1)
            gy = min(max(int((xy[b, i, 1] + half) / size), 0), cells - 1)
            c = (b * cells + gy) * cells + gx
            cell_of[b * m + i] = c
            count[c + 1] += 1
    for c in range(batch * cells * cells):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    index = np.empty(batch * m, np.int64)
    for j in range(batch * m):
        c = cell_of[j]
        index[fill[c]] = j % m
        fill[c] += 1
    return count, index


@borrow
def candidates(out, b, xy, start, index, cells, half, ox, oy, fx, fy, rx, ry, extent,
               rng, tan_w):
    """Fill ``out`` with the (ascending) indices of the points of trial ``b`` whose circles
    of radius ``extent`` may meet the view's field-of-view wedge within ``rng``; return
    their number (``-1`` if ``out`` may be too small: it needs room for every point of a
    visited cell, as every point is written before it is tested)."""
    size = 2.0 * half / cells
    reach = rng + extent
    if tan_w < INF:  # bounding box of the sector: apex, arc ends, arc's axis extremes
        cos_w = 1.0 / math.sqrt(1.0 + tan_w * tan_w)
        ax, bx = rng * cos_w * (fx + tan_w * rx), rng * cos_w * (fx - tan_w * rx)
        ay, by = rng * cos_w * (fy + tan_w * ry), rng * cos_w * (fy - tan_w * ry)
        x0 = min(0.0, ax, bx, -rng if -fx >= cos_w else 0.0)
        x1 = max(0.0, ax, bx, rng if fx >= cos_w else 0.0)
        y0 = min(0.0, ay, by, -rng if -fy >= cos_w else 0.0)
        y1 = max(0.0, ay, by, rng if fy >= cos_w else 0.0)
        x0, x1, y0, y1 = ox + x0 - extent, ox + x1 + extent, oy + y0 - extent, oy + y1 + extent
    else:
        x0, x1, y0, y1 = ox - reach, ox + reach, oy - reach, oy + reach
    gx0 = min(max(int((x0 + half) / size), 0), cells - 1)
    gx1 = min(max(int((x1 + half) / size), 0), cells - 1)
    gy0 = min(max(int((y0 + half) / size), 0), cells - 1)
    gy1 = min(max(int((y1 + half) / size), 0), cells - 1)
    slack = extent * math.sqrt(1.0 + tan_w * tan_w)
    narrow = tan_w < INF
    n = 0
    for gy in range(gy0, gy1 + 1):
        for gx in range(gx0, gx1 + 1):
            c = (b * cells + gy) * cells + gx
            if n + start[c + 1] - start[c] > out.shape[0]:
                return -1
            for j in range(start[c], start[c + 1]):
                # without branches: about half the points fail, unpredictably
                i = index[j]
                dx, dy = xy[b, i, 0] - ox, xy[b, i, 1] - oy
                along = dx * fx + dy * fy
                drop = ((dx * dx + dy * dy > reach * reach) | (along < -extent)
                        | (narrow & (abs(dx * rx + dy * ry) - tan_w * along > slack)))
                out[n] = i
                n += not drop
    if gx1 > gx0 or gy1 > gy0:  # several cells: restore index order
        sort_ascending(out, n)
    return n


@jit
def grids_of(poses, disks, prm):
    """The per-trial grids of disks and robots the culling reads (``candidates``). With
    at most ``GRID_MIN`` of each they hold one cell, whatever the positions: such grids
    can be kept for as long as the counts stay."""
    half = _extent(poses, disks)
    d_cells = _grid_cells(half, prm.disk_cell, disks.shape[1])
    r_cells = _grid_cells(half, prm.robot_cell, poses.shape[1])
    return (*_build_grid(disks, half, d_cells), *_build_grid(poses, half, r_cells), half,
            d_cells, r_cells)


@jit
def with_robots(grids, poses, prm):
    """``grids`` (:func:`grids_of`) with the robots' grid rebuilt for new ``poses`` and
    the disks' kept (disks do not move). The square keeps its size: a robot outside it
    lands in a border cell, which the culling's clamped cell ranges still visit."""
    d_start, d_index, _, _, half, d_cells, r_cells = grids
    r_start, r_index = _build_grid(poses, half, r_cells)
    return d_start, d_index, r_start, r_index, half, d_cells, r_cells
