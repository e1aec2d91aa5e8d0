"""The built-in metrics: the paper study's (collected, collected_final, aggregated) and
those of issue #15's worlds (delivered, time_to_collect_all). Per-robot values of the
counting metrics sum, over a trial's robots, to its trial value."""

from __future__ import annotations

import numpy as np

from ..results import COLLECTED, DELIVERED, BatchResult, ItemEvents
from ..task.metrics import foraging_read_time, grouped_robots, measures_aggregation
from .base import Metric


def events_by_robot(events: ItemEvents, kind: int, shape: tuple[int, int],
                    until: int | None = None) -> np.ndarray:
    """``(B, N)`` how many ``events`` of ``kind`` each robot made (``shape``: trials,
    robots), those that end by grid point ``until`` (an event of step s ends at point
    s + 1; None: all)."""
    keep = (events.kind == kind) & (events.robot >= 0)
    if until is not None:
        keep &= events.step + 1 <= until
    flat = events.trial[keep].astype(np.int64) * shape[1] + events.robot[keep]
    return np.bincount(flat, minlength=shape[0] * shape[1]).reshape(shape)


def per_robot(result: BatchResult, kind: int, until: int | None = None) -> np.ndarray:
    """``(B, N)`` events of ``kind`` by each robot of ``result`` (:func:`events_by_robot`)."""
    return events_by_robot(result.events, kind, result.final_poses.shape[:2], until)


def _items_word(metric: Metric) -> str:
    """The paper's scenes say disks; worlds with item groups say items."""
    return "items" if metric.scenario.items else "disks"


def _touch_total(metric: Metric) -> float:
    """How many touch collections a trial can count (unbounded when items respawn)."""
    groups = [g for g in metric.scenario.item_groups if g.mode == "touch"]
    if any(g.respawn_delay is not None for g in groups):
        return np.inf
    return float(sum(g.n for g in groups))


class Collected(Metric):
    """Items collected (touch groups) by run.foraging_time, or by the end if the trial
    is shorter: the paper's foraging metric."""

    name = "collected"
    source = "paper: disks collected in the first 60 s"

    def trial(self, result: BatchResult) -> np.ndarray:
        return result.count_at(self.scenario.run.foraging_time)

    def robots(self, result: BatchResult) -> np.ndarray:
        return per_robot(result, COLLECTED,
                         result.grid_index(self.scenario.run.foraging_time))

    def series(self, result: BatchResult) -> np.ndarray:
        return result.counts

    def label(self) -> tuple[str, float]:
        return f"{_items_word(self)} collected by", foraging_read_time(self.scenario)

    def bounds(self) -> tuple[float, float]:
        return 0.0, _touch_total(self)


class CollectedFinal(Metric):
    """Items collected (touch groups) by the end of the trial."""

    name = "collected_final"
    source = "the counts series' last point"

    def trial(self, result: BatchResult) -> np.ndarray:
        return result.counts[:, -1]

    def robots(self, result: BatchResult) -> np.ndarray:
        return per_robot(result, COLLECTED)

    def label(self) -> tuple[str, float]:
        return f"{_items_word(self)} collected by", self.scenario.run.duration

    def bounds(self) -> tuple[float, float]:
        return 0.0, _touch_total(self)

    def summarised(self) -> bool:
        return False  # collected's statistics at the end of the trial: the trials table has it


class Aggregated(Metric):
    """Robots in a group of at least metrics.min_group at the end of the trial (a group:
    robots connected by body gaps of at most metrics.aggregation_gap); NaN when the
    scenario has fewer robots than a group needs. Per robot: 1 in a group, else 0. It has
    no time series: the results keep only the final poses."""

    name = "aggregated"
    unit = "robots"
    source = "author's analysis script: robots in a group of at least two"

    def _grouped(self, result: BatchResult) -> np.ndarray:
        m = self.scenario.metrics
        return grouped_robots(result.final_poses, self.scenario.robots.radius,
                              m.aggregation_gap, m.min_group)

    def trial(self, result: BatchResult) -> np.ndarray:
        return np.where(measures_aggregation(self.scenario),
                        self._grouped(result).sum(axis=1), np.nan)

    def robots(self, result: BatchResult) -> np.ndarray:
        return np.where(measures_aggregation(self.scenario), self._grouped(result), np.nan)

    def label(self) -> tuple[str, float]:
        return (f"robots in a group of ≥ {self.scenario.metrics.min_group} at",
                self.scenario.run.duration)

    def bounds(self) -> tuple[float, float]:
        return 0.0, float(self.scenario.robots.count)

    def summarised(self) -> bool:
        return measures_aggregation(self.scenario)  # a lone robot is not "0 aggregated"


class Delivered(Metric):
    """Items (carry groups) delivered into a nest by the end of the trial."""

    name = "delivered"
    source = "issue #15: central-place foraging"

    def trial(self, result: BatchResult) -> np.ndarray:
        return result.delivered[:, -1]

    def robots(self, result: BatchResult) -> np.ndarray:
        return per_robot(result, DELIVERED)

    def series(self, result: BatchResult) -> np.ndarray:
        return result.delivered

    def label(self) -> tuple[str, float]:
        return "items delivered by", self.scenario.run.duration


class TimeToCollectAll(Metric):
    """The first time every item of the touch groups had been collected at least once;
    NaN if that never happened in the trial (or there are no touch items)."""

    name = "time_to_collect_all"
    unit = "s"
    source = "issue #15"

    def trial(self, result: BatchResult) -> np.ndarray:
        touch = np.array([g.mode == "touch" for g in self.scenario.item_groups])
        items = np.flatnonzero(touch[result.item_group])
        b = len(result.seeds)
        first = np.full((b, result.item_group.size), np.iinfo(np.int64).max)
        e = result.events
        keep = e.kind == COLLECTED
        np.minimum.at(first, (e.trial[keep], e.item[keep]), e.step[keep].astype(np.int64))
        first = first[:, items]
        done = (first < np.iinfo(np.int64).max).all(axis=1) & (items.size > 0)
        last = first.max(axis=1, initial=-1)
        return np.where(done, (last + 1) * result.dt, np.nan)

    def label(self) -> tuple[str, None]:
        return "time [s] until every touch item was collected", None

    def bounds(self) -> tuple[float, float]:
        return 0.0, self.scenario.run.duration


def nearest_distances(poses: np.ndarray) -> np.ndarray:
    """``(B, N)`` each robot's centre distance [m] to the nearest other robot of its
    trial (``poses`` ``(B, N, >=2)``; NaN for a lone robot)."""
    xy = poses[..., :2]
    d = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
    n = d.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    nearest = d.min(axis=2, initial=np.inf)
    return np.where(np.isfinite(nearest), nearest, np.nan)


class NearestNeighbour(Metric):
    """Mean over robots of the centre distance to the nearest other robot at the end of
    the trial (dispersion: larger is more spread); per robot: its own. NaN for one robot."""

    name = "nearest_neighbour"
    unit = "m"
    source = "issue #16: the dispersion example (mean nearest-neighbour distance)"

    def trial(self, result: BatchResult) -> np.ndarray:
        d = nearest_distances(result.final_poses)
        return d.mean(axis=1) if d.shape[1] > 1 else np.full(d.shape[0], np.nan)

    def robots(self, result: BatchResult) -> np.ndarray:
        return nearest_distances(result.final_poses)

    def label(self) -> tuple[str, float]:
        return "mean nearest-neighbour distance [m] at", self.scenario.run.duration

    def bounds(self) -> tuple[float, float]:
        xmin, xmax, ymin, ymax = self.scenario.arena.bounds
        return 0.0, float(np.hypot(xmax - xmin, ymax - ymin))  # the floor's diagonal


BUILTIN = (Collected, CollectedFinal, Aggregated, Delivered, TimeToCollectAll,
           NearestNeighbour)
