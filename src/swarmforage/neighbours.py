"""Which robots (or robots and disks) are close enough to interact, for the compiled
stages (proximity, contacts, collection, the camera's culling): cell lists.

Sensing, contacts and collection only need pairs within a short reach (proximity: 0.11 m,
contacts: one body diameter, collection: 5 cm), so they ask for those instead of computing
all N^2 geometry. Small swarms (up to ``DENSE_LIMIT``) test every pair (fastest there);
larger ones bin one trial's points into square cells of side >= the reach and search only
the 3 x 3 cells around a point, so the work grows as N, not N^2. Both give neighbours in
increasing index order, which callers rely on to accumulate floating-point sums in a fixed
order. ``metrics.aggregated_robots`` tests all pairs of its end-of-trial poses itself.
"""

from __future__ import annotations

import math

import numpy as np

from .accel import jit

#: Swarms up to this size search pairs densely; larger ones use a cell list.
DENSE_LIMIT = 64



@jit
def grid(xy, cell):
    """Cell list of one trial's points ``(N, 2)``: (origin x, origin y, size, cells per
    side, start, index); ``index`` lists the points cell by cell, in increasing order."""
    n = xy.shape[0]
    x0, y0, x1, y1 = np.inf, np.inf, -np.inf, -np.inf
    for i in range(n):
        x0, x1 = min(x0, xy[i, 0]), max(x1, xy[i, 0])
        y0, y1 = min(y0, xy[i, 1]), max(y1, xy[i, 1])
    span = max(x1 - x0, y1 - y0, cell)
    side = max(1, min(int(span / cell), int(2 * math.sqrt(n)) + 1))
    size = max(span / side, cell) * (1 + 1e-9)
    start = np.zeros(side * side + 1, np.int64)
    where = np.empty(n, np.int64)
    for i in range(n):
        c = (min(int((xy[i, 1] - y0) / size), side - 1) * side
             + min(int((xy[i, 0] - x0) / size), side - 1))
        where[i] = c
        start[c + 1] += 1
    for c in range(side * side):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    index = np.empty(n, np.int64)
    for i in range(n):
        index[fill[where[i]]] = i
        fill[where[i]] += 1
    return x0, y0, size, side, start, index


@jit
def maybe_grid(xy, cell, dense):
    """``grid`` of the points, or a one-cell stand-in where the dense test is used."""
    if dense:
        return 0.0, 0.0, 1.0, 1, np.zeros(2, np.int64), np.zeros(0, np.int64)
    return grid(xy, cell)


@jit
def sort_ascending(out, n):
    """Insertion sort of ``out[:n]`` in place (short lists, mostly in order already)."""
    for a in range(1, n):
        v = out[a]
        k = a - 1
        while k >= 0 and out[k] > v:
            out[k + 1] = out[k]
            k -= 1
        out[k + 1] = v


@jit
def near(out, xy, px, py, skip, grid, reach2, dense):
    """Fill ``out`` with the points of ``xy`` (other than index ``skip``) within
    sqrt(``reach2``) of ``(px, py)``, in increasing order; return their number. The
    squared distance is computed as ``(px - x)^2 + (py - y)^2``."""
    count = 0
    if dense:
        for j in range(xy.shape[0]):
            dx, dy = px - xy[j, 0], py - xy[j, 1]
            if j != skip and dx * dx + dy * dy <= reach2:
                out[count] = j
                count += 1
        return count
    x0, y0, size, side, start, index = grid
    gx = min(max(int((px - x0) / size), 0), side - 1)
    gy = min(max(int((py - y0) / size), 0), side - 1)
    for cy in range(max(gy - 1, 0), min(gy + 2, side)):
        for cx in range(max(gx - 1, 0), min(gx + 2, side)):
            c = cy * side + cx
            for k in range(start[c], start[c + 1]):
                j = index[k]
                dx, dy = px - xy[j, 0], py - xy[j, 1]
                if j != skip and dx * dx + dy * dy <= reach2:
                    out[count] = j
                    count += 1
    sort_ascending(out, count)
    return count


@jit
def neighbours(out, xy, i, grid, reach2, dense):
    """:func:`near` for robot ``i`` itself: the other robots within reach."""
    return near(out, xy, xy[i, 0], xy[i, 1], i, grid, reach2, dense)
