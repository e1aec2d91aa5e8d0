"""Metrics of the study, computed outside the controller (like ARGoS loop functions).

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
import pandas as pd
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .results import BatchResult
from .scenario import Scenario


def aggregated_robots(poses: np.ndarray, radius: float, gap: float,
                      min_group: int) -> np.ndarray:
    """``(B,)`` number of robots in a group of at least ``min_group`` robots.

    ``poses``: ``(B, N, 2+)`` x, y [m] (heading ignored); two robots are neighbours when
    their body gap, centre distance - 2 * ``radius`` [m], is at most ``gap`` [m]. All trials
    go through one ``connected_components`` call on a block-diagonal graph (no Python loop).

    >>> p = np.array([[[0, 0], [0.08, 0], [1, 1]]], dtype=float)
    >>> aggregated_robots(p, radius=0.037, gap=0.05, min_group=2)
    array([2])
    """
    xy = np.asarray(poses, dtype=np.float64)[..., :2]
    batch, n = xy.shape[:2]
    centre = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
    near = np.triu(centre - 2.0 * radius <= gap, k=1)
    b, i, j = np.nonzero(near)
    graph = coo_matrix((np.ones(b.size), (b * n + i, b * n + j)), shape=(batch * n,) * 2)
    _, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels)[labels].reshape(batch, n)
    return (sizes >= min_group).sum(axis=1)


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


def trial_frame(result: BatchResult, scenario: Scenario) -> pd.DataFrame:
    """One row per trial of a batch: scenario, round, trial, seed, collected (disks by
    ``run.foraging_time``, or by the end if the trial is shorter), collected_final (by the
    end) and aggregated (robots in groups at the end, as floats: NaN, no value, when the
    scenario has too few robots to form a group, since a lone robot is not "0 aggregated";
    one dtype whatever the scenarios, so that tables of runs and sweeps compare equal)."""
    m = scenario.metrics
    aggregated = aggregated_robots(result.final_poses, scenario.robots.radius,
                                   m.aggregation_gap, m.min_group)
    return pd.DataFrame({
        "scenario": result.scenario, "round": result.round_number,
        "trial": result.trial_ids, "seed": result.seeds,
        "collected": result.count_at(scenario.run.foraging_time),
        "collected_final": result.counts[:, -1],
        "aggregated": np.where(measures_aggregation(scenario), aggregated, np.nan),
    })


def foraging_read_time(scenario: Scenario) -> float:
    """The time [s] at which :func:`trial_frame`'s ``collected`` is read."""
    return min(scenario.run.foraging_time, scenario.run.duration)


def measures_aggregation(scenario: Scenario) -> bool:
    """Whether the aggregation metric means anything (enough robots to form a group)."""
    return scenario.robots.count >= scenario.metrics.min_group
