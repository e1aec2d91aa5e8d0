"""The study's measures, which the metrics (:mod:`swarmforage.metrics`) report.

- foraging total: disks collected by ``run.foraging_time`` (:meth:`BatchResult.count_at`);
- aggregation: robots that end a trial in a group of at least ``metrics.min_group``, where a
  group is a connected set of robots whose body gaps are at most ``metrics.aggregation_gap``
  (the author's analysis script counts "robots in a group of at least two");
- per-round statistics: mean, sample standard deviation and two readings of the paper's
  "68 % of the time" interval (see :class:`RoundStats`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..scenario import Scenario


def aggregated_robots(poses: np.ndarray, radius: float, gap: float,
                      min_group: int) -> np.ndarray:
    """``(B,)`` number of robots in a group of at least ``min_group`` robots
    (:func:`grouped_robots` counted per trial).

    >>> p = np.array([[[0, 0], [0.08, 0], [1, 1]]], dtype=float)
    >>> aggregated_robots(p, radius=0.037, gap=0.05, min_group=2)
    array([2])
    """
    return grouped_robots(poses, radius, gap, min_group).sum(axis=1)


def grouped_robots(poses: np.ndarray, radius: float, gap: float,
                   min_group: int) -> np.ndarray:
    """``(B, N)`` whether each robot is in a group of at least ``min_group`` robots.

    ``poses``: ``(B, N, 2+)`` x, y [m] (heading ignored); two robots are neighbours when
    their body gap, centre distance - 2 * ``radius`` [m], is at most ``gap`` [m]. Candidate
    pairs come from a k-d tree per trial (memory grows with the pairs, not N^2: a million
    robots fit), each is then tested exactly as the definition says, and all trials go
    through one ``connected_components`` call on a block-diagonal graph.

    >>> p = np.array([[[0, 0], [0.08, 0], [1, 1]]], dtype=float)
    >>> grouped_robots(p, radius=0.037, gap=0.05, min_group=2)
    array([[ True,  True, False]])
    """
    xy = np.asarray(poses, dtype=np.float64)[..., :2]
    batch, n = xy.shape[:2]
    b, i, j = _close_pairs(xy, radius, gap)
    graph = coo_matrix((np.ones(b.size), (b * n + i, b * n + j)), shape=(batch * n,) * 2)
    _, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels)[labels].reshape(batch, n)
    return sizes >= min_group


def _close_pairs(xy: np.ndarray, radius: float, gap: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs ``(b, i, j)``, ``i < j``, of trial ``b`` with ``|p_i - p_j| - 2 radius <= gap``.
    The tree's search radius is padded a little so that rounding in its own distance
    never drops a pair the exact test keeps."""
    reach = max(gap + 2.0 * radius, 0.0)
    reach = reach * (1.0 + 1e-9) + 1e-12
    found = [cKDTree(trial).query_pairs(reach, output_type="ndarray") for trial in xy]
    b = np.concatenate([np.full(len(p), t, dtype=np.intp) for t, p in enumerate(found)]
                       + [np.empty(0, dtype=np.intp)])
    ij = np.concatenate([p.reshape(-1, 2).astype(np.intp) for p in found]
                        + [np.empty((0, 2), dtype=np.intp)])
    i, j = ij[:, 0], ij[:, 1]
    near = np.linalg.norm(xy[b, i] - xy[b, j], axis=-1) - 2.0 * radius <= gap
    return b[near], i[near], j[near]


@dataclass(frozen=True)
class RoundStats:
    """Statistics of one metric over the ``n`` trials of one round.

    ``std`` is the sample standard deviation (``ddof=1``, as MATLAB's ``std``; 0 for a single
    trial). The paper's "68 % of the time between a and b" is read two ways: ``mean ± std``
    (``low``/``high``, exact for a normal distribution) and the empirical 16th and 84th
    percentiles (``p16``/``p84``, numpy's linear interpolation between order statistics).
    """

    n: int
    mean: float
    std: float
    low: float
    high: float
    p16: float
    p84: float

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)


def mean_std(values: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and sample standard deviation (``ddof=1``; 0 for one trial) along ``axis``."""
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[axis]
    std = values.std(axis=axis, ddof=1) if n > 1 else np.zeros_like(values.mean(axis=axis))
    return values.mean(axis=axis), std


def round_stats(values: np.ndarray) -> RoundStats:
    """:class:`RoundStats` of ``values`` ``(T,)``, one value per trial (T >= 1)."""
    values = np.asarray(values, dtype=np.float64)
    mean, std = (float(v) for v in mean_std(values))
    p16, p84 = (float(v) for v in np.percentile(values, [16.0, 84.0]))
    return RoundStats(n=int(values.size), mean=mean, std=std, low=mean - std,
                      high=mean + std, p16=p16, p84=p84)


def foraging_read_time(scenario: Scenario) -> float:
    """The time [s] at which the ``collected`` metric is read."""
    return min(scenario.run.foraging_time, scenario.run.duration)


def measures_aggregation(scenario: Scenario) -> bool:
    """Whether the aggregation metric means anything (enough robots to form a group)."""
    return scenario.robots.count >= scenario.metrics.min_group
