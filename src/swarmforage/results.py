"""Results of a batch of trials: arrays first, data frames on request."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .atomic import write_atomic
from .recording import Recording


@dataclass
class BatchResult:
    """What a batch of ``B`` trials of one scenario round produced.

    - ``seeds``: ``(B,)`` trial seeds; ``trial_ids``: ``(B,)`` trial numbers within the round
    - ``counts``: ``(B, T + 1)`` disks collected by time ``k * dt`` (k = 0 .. T)
    - ``collected_by`` / ``collected_step``: ``(B, D)`` robot and step of each collection
      (-1 if never); the disk turned red at time ``(collected_step + 1) * dt``
    - ``final_poses``: ``(B, N, 3)``; ``final_state``: ``(B, N)`` controller state at the end
    - ``state_names``: the controller's state labels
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

    @property
    def times(self) -> np.ndarray:
        """``(T + 1,)`` the simulation's time grid [s]."""
        return np.arange(self.counts.shape[1]) * self.dt

    def count_at(self, time: float) -> np.ndarray:
        """``(B,)`` disks collected by ``time`` [s] (the last grid point not after it)."""
        k = min(int(np.floor(time / self.dt + 1e-9)), self.counts.shape[1] - 1)
        return self.counts[:, k]

    def events_frame(self):
        """One row per collection: trial, seed, disk, robot, time [s]."""
        import pandas as pd
        b, d = np.nonzero(self.collected_by >= 0)
        return pd.DataFrame({
            "scenario": self.scenario, "round": self.round_number,
            "trial": self.trial_ids[b], "seed": self.seeds[b], "disk": d,
            "robot": self.collected_by[b, d], "time": (self.collected_step[b, d] + 1) * self.dt,
        })

    def save(self, path: Path) -> Path:
        """Write every array (and the scalars, as JSON ``meta``) to a compressed ``.npz``,
        atomically: the raw result kept when its metrics could not be computed."""
        arrays = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        meta = {"scenario": self.scenario, "round_number": self.round_number, "dt": self.dt,
                "state_names": list(self.state_names)}
        return write_atomic(path, lambda tmp: np.savez_compressed(
            tmp, meta=np.array(json.dumps(meta)), **arrays), ".npz")

    def counts_frame(self):
        """Long table of the collected-count series: trial, time [s], collected."""
        import pandas as pd
        b, t = self.counts.shape
        return pd.DataFrame({
            "scenario": self.scenario, "round": self.round_number,
            "trial": np.repeat(self.trial_ids, t), "time": np.tile(self.times, b),
            "collected": self.counts.reshape(-1),
        })
