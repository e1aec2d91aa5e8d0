"""Which pairs of robots (or of robots and disks) are close enough to interact: the numpy
path's neighbour search (proximity, contacts, collection). The compiled kernels search with
``cells_kernel``'s cell lists, which give the same pairs in the same order, and
``metrics.aggregated_robots`` tests all pairs of its end-of-trial poses itself.

Sensing, contacts and collection only need pairs within a short reach (proximity: 0.11 m,
contacts: one body diameter, collection: 5 cm), so they ask for those pairs instead of
computing all N^2 geometry. Small swarms use the dense all-pairs test (fastest there);
larger ones a cell list: points are binned into square cells of side >= ``reach`` and only
the 3 x 3 cells around each point are searched, so the work grows as N, not N^2. Both
return the same pairs in the same (lexicographic) order, which callers rely on to
accumulate floating-point sums in a fixed order.
"""

from __future__ import annotations

import numpy as np

#: Below this many points per trial the dense test is faster than binning.
DENSE_LIMIT = 64


def pairs_within(xy: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ordered pairs ``(b, i, j)``, ``i != j``, of robots of the same trial whose centres are
    at most ``reach`` apart, sorted by (b, i, j). ``xy``: ``(B, N, 2)``. Each unordered pair
    appears twice."""
    n = xy.shape[1]
    if n < 2:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty, empty
    if n <= DENSE_LIMIT:
        delta = xy[:, :, None, :] - xy[:, None, :, :]
        close = (delta[..., 0] ** 2 + delta[..., 1] ** 2) <= reach * reach
        close[:, np.arange(n), np.arange(n)] = False
        return np.nonzero(close)
    b, i, j = pairs_between(xy, xy, reach)
    keep = i != j
    return b[keep], i[keep], j[keep]


def pairs_between(a: np.ndarray, b: np.ndarray, reach: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs ``(t, i, j)``: point ``i`` of ``a`` ``(B, N, 2)`` and point ``j`` of ``b``
    ``(B, M, 2)`` of the same trial ``t`` at most ``reach`` apart (squared distances
    compared, as the dense test does), sorted by (t, i, j)."""
    batch, n = a.shape[:2]
    m = b.shape[1]
    if n == 0 or m == 0:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty, empty
    lo = np.minimum(a.reshape(-1, 2).min(axis=0), b.reshape(-1, 2).min(axis=0))
    span = np.maximum(a.reshape(-1, 2).max(axis=0), b.reshape(-1, 2).max(axis=0)) - lo
    side = int(min(np.ceil(max(span.max(), reach) / max(reach, 1e-12)),
                   2 * np.sqrt(max(n, m)) + 1))
    size = max(span.max() / side, reach) * (1 + 1e-9)

    def cell_of(p: np.ndarray) -> np.ndarray:
        return np.minimum(((p - lo) / size).astype(np.int64), side - 1)

    ca, cb = cell_of(a), cell_of(b)
    key_b = (np.arange(batch)[:, None] * side + cb[..., 1]) * side + cb[..., 0]
    order = np.argsort(key_b.ravel(), kind="stable")
    sorted_keys = key_b.ravel()[order]
    ts, i_s, js = [], [], []
    trial = np.repeat(np.arange(batch), n)
    point = np.tile(np.arange(n), batch)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            gx, gy = ca[..., 0].ravel() + dx, ca[..., 1].ravel() + dy
            inside = (gx >= 0) & (gx < side) & (gy >= 0) & (gy < side)
            key = (trial * side + gy) * side + gx
            first = np.searchsorted(sorted_keys, key, side="left")
            count = np.where(inside, np.searchsorted(sorted_keys, key, side="right") - first, 0)
            owner = np.repeat(np.arange(trial.size), count)
            pos = first[owner] + (np.arange(owner.size) - (np.cumsum(count) - count)[owner])
            ts.append(trial[owner])
            i_s.append(point[owner])
            js.append(order[pos] % m)
    t, i, j = np.concatenate(ts), np.concatenate(i_s), np.concatenate(js)
    delta = a[t, i] - b[t, j]
    close = (delta[:, 0] ** 2 + delta[:, 1] ** 2) <= reach * reach
    t, i, j = t[close], i[close], j[close]
    sort = np.lexsort((j, i, t))
    return t[sort], i[sort], j[sort]
