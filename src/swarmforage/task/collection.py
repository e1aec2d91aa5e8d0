"""Disk collection: a disk not yet collected goes to the nearest robot whose centre is
closer than the collection radius (strictly; lowest robot index on ties), the scene's
disk scripts' assignment. Disks never collide with anything."""

from __future__ import annotations

import math

import numpy as np

from ..accel import jit
from ..neighbours import maybe_grid, near

#: Robot x disk counts up to which collection tests all pairs (above: a cell list).
DENSE_COLLECT = 4096



@jit
def collect(xy, disks, collected_by, collected_step, step, limit, newly, close):
    """One trial's collection at step ``step``: robots at ``xy`` ``(N, 2)``, disks at
    ``disks`` ``(D, 2)``, ``limit`` the squared collection radius [m^2]. Writes
    ``newly[k]`` (the robot collecting disk ``k`` now, -1 for none) and, for those disks,
    ``collected_by`` and ``collected_step``; ``close``: scratch of at least N indices."""
    n, d = xy.shape[0], disks.shape[0]
    dense = n * d <= DENSE_COLLECT
    grid = maybe_grid(xy, math.sqrt(limit), dense)
    for k in range(d):
        newly[k] = -1
        if collected_by[k] >= 0:
            continue
        best, best_d2 = -1, np.inf
        # every robot (small swarms), or the few a cell list finds around the disk
        count = n if dense else near(close, xy, disks[k, 0], disks[k, 1], -1, grid, limit,
                                     False)
        for a in range(count):
            i = a if dense else close[a]
            dx, dy = xy[i, 0] - disks[k, 0], xy[i, 1] - disks[k, 1]
            d2 = dx * dx + dy * dy
            if d2 < best_d2:  # increasing index: the first of equals wins
                best, best_d2 = i, d2
        if best >= 0 and best_d2 < limit:
            newly[k] = best
            collected_by[k] = best
            collected_step[k] = step
