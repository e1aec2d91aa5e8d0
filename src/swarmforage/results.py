"""Results of a batch of trials: arrays first, data frames on request."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_atomic
from .recording import Recording


#: Event kinds (``Events.kind`` 1, 2, ...): a touch item collected, a carry item picked
#: up, a carried item delivered into a nest, an item back on the floor after its delay.
EVENT_KINDS = ("collected", "picked_up", "delivered", "respawned")
COLLECTED, PICKED_UP, DELIVERED, RESPAWNED = 1, 2, 3, 4


@dataclass(frozen=True)
class Events:
    """``(E,)`` arrays, one entry per item event: ``trial`` (index in the batch), ``item``,
    ``group`` (its item group), ``robot`` (-1: none, a respawn), ``step`` (the event
    happened during it) and ``kind`` (1.. :data:`EVENT_KINDS`)."""

    trial: np.ndarray
    item: np.ndarray
    group: np.ndarray
    robot: np.ndarray
    step: np.ndarray
    kind: np.ndarray

    def trials_part(self, start: int, stop: int) -> "Events":
        """The events of trials ``start .. stop - 1``, their trial index from 0."""
        keep = (self.trial >= start) & (self.trial < stop)
        parts = {k: v[keep] for k, v in dataclasses.asdict(self).items()}
        return Events(**{**parts, "trial": parts["trial"] - start})


@dataclass
class BatchResult:
    """What a batch of ``B`` trials of one scenario round produced.

    - ``seeds``: ``(B,)`` trial seeds; ``trial_ids``: ``(B,)`` trial numbers within the round
    - ``counts``: ``(B, T + 1)`` disks collected by time ``k * dt`` (k = 0 .. T)
    - ``collected_by`` / ``collected_step``: ``(B, D)`` robot and step of each collection
      (-1 if never); the disk turned red at time ``(collected_step + 1) * dt``
    - ``final_poses``: ``(B, N, 3)``; ``final_state``: ``(B, N)`` controller state at the end
    - ``state_names``: the controller's state labels
    - ``delivered``: ``(B, T + 1)`` items delivered into a nest by time ``k * dt``
    - ``events``: the per-item events (:class:`Events`), in trial, step, item order
    - ``item_group``: ``(D,)`` the item group (index into ``Scenario.item_groups``) of
      each item

    The last three default to what ``collected_by`` / ``collected_step`` say (no carrying:
    no deliveries, every item of group 0, one event per collection) until the items
    stages fill them.
    """

    scenario: str
    round_number: int
    seeds: np.ndarray
    trial_ids: np.ndarray
    dt: float
    counts: np.ndarray
    disks_xy: np.ndarray
    collected_by: np.ndarray
    collected_step: np.ndarray
    final_poses: np.ndarray
    final_state: np.ndarray
    state_names: tuple[str, ...]
    recording: Recording | None = None
    delivered: np.ndarray | None = None
    events: "Events | None" = None
    item_group: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.delivered is None:
            self.delivered = np.zeros(self.counts.shape, dtype=np.int32)
        if self.item_group is None:
            self.item_group = np.zeros(self.collected_by.shape[1], dtype=np.int32)
        if self.events is None:
            b, d = np.nonzero(self.collected_by >= 0)
            step = self.collected_step[b, d]
            order = np.lexsort((d, step, b))
            self.events = Events(b[order], d[order], self.item_group[d[order]],
                                 self.collected_by[b, d][order], step[order],
                                 np.full(b.size, COLLECTED, dtype=np.int8))

    def trials_part(self, part: slice, round_number: int) -> "BatchResult":
        """The result of trials ``part`` alone (of round ``round_number``), as if they had
        been simulated as a batch of their own: per-trial arrays sliced, events re-indexed."""
        per_trial = {f.name: getattr(self, f.name)[part] for f in dataclasses.fields(self)
                     if f.name in _PER_TRIAL}
        start, stop, _ = part.indices(len(self.seeds))
        return dataclasses.replace(self, round_number=round_number,
                                   events=self.events.trials_part(start, stop), **per_trial)
    @property
    def times(self) -> np.ndarray:
        """``(T + 1,)`` the simulation's time grid [s]."""
        return np.arange(self.counts.shape[1]) * self.dt

    def grid_index(self, time: float) -> int:
        """The index of the last grid point not after ``time`` [s] (at most the end)."""
        return min(int(np.floor(time / self.dt + 1e-9)), self.counts.shape[1] - 1)

    def count_at(self, time: float) -> np.ndarray:
        """``(B,)`` disks collected by ``time`` [s] (the last grid point not after it)."""
        return self.counts[:, self.grid_index(time)]

    def events_frame(self, group_names: tuple[str, ...] | None = None):
        """One row per item event: scenario, round, trial, seed, item, group (its name in
        ``group_names``, else its index), robot, time [s] (the end of the event's step),
        kind (:data:`EVENT_KINDS`)."""
        import pandas as pd
        e = self.events
        group = (e.group if group_names is None
                 else np.asarray(group_names, dtype=object)[e.group])
        return pd.DataFrame({
            "scenario": self.scenario, "round": self.round_number,
            "trial": self.trial_ids[e.trial], "seed": self.seeds[e.trial],
            "item": e.item.astype(np.int64), "group": group,
            "robot": e.robot.astype(np.int64), "time": (e.step + 1) * self.dt,
            "kind": np.asarray(EVENT_KINDS, dtype=object)[e.kind - 1],
        })

    def save(self, path: Path) -> Path:
        """Write every array (and the scalars, as JSON ``meta``) to a compressed ``.npz``,
        atomically: the raw result kept when its metrics could not be computed."""
        arrays = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        arrays.update({f"events_{k}": v for k, v in dataclasses.asdict(self.events).items()})
        meta = {"scenario": self.scenario, "round_number": self.round_number, "dt": self.dt,
                "state_names": list(self.state_names)}
        return write_atomic(path, lambda tmp: np.savez_compressed(
            tmp, meta=np.array(json.dumps(meta)), **arrays), ".npz")


#: The fields of :class:`BatchResult` with one entry per trial (first axis).
_PER_TRIAL = ("seeds", "trial_ids", "counts", "disks_xy", "collected_by", "collected_step",
              "final_poses", "final_state", "delivered")
