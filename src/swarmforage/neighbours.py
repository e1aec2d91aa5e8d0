"""Which pairs of robots are close enough to interact: the one place neighbour search lives.

Sensing and contacts only need pairs within a short reach (proximity: 0.11 m, contacts:
one body diameter), so they ask for those pairs instead of computing all N^2 geometry.
"""

from __future__ import annotations

import numpy as np


def pairs_within(xy: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ordered pairs ``(b, i, j)``, ``i != j``, of robots of the same trial whose centres are
    at most ``reach`` apart. ``xy``: ``(B, N, 2)``. Each unordered pair appears twice."""
    n = xy.shape[1]
    if n < 2:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty, empty
    delta = xy[:, :, None, :] - xy[:, None, :, :]
    close = (delta[..., 0] ** 2 + delta[..., 1] ** 2) <= reach * reach
    close[:, np.arange(n), np.arange(n)] = False
    return np.nonzero(close)
