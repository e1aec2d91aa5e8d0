"""World state: plain arrays over (trials, robots, ...) for one batch of one scenario round."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .scenario import Scenario


class World(NamedTuple):
    """The world's arrays as the compiled stages take them (see :class:`WorldState`)."""

    poses: np.ndarray
    wheels: np.ndarray
    disks_xy: np.ndarray
    collected_by: np.ndarray
    collected_step: np.ndarray


@dataclass
class WorldState:
    """The mutable state of a batch of ``B`` trials with ``N`` robots and ``D`` disks.

    - ``step``: steps taken; time = step * dt
    - ``poses``: ``(B, N, 3)`` x [m], y [m], heading [rad] (0 = +x, counter-clockwise)
    - ``wheels``: ``(B, N, 2)`` actual wheel speeds [rad/s] (left, right)
    - ``disks_xy``: ``(B, D, 2)`` disk centres [m]
    - ``collected_by``: ``(B, D)`` int32 robot that collected each disk, -1 if none yet
    - ``collected_step``: ``(B, D)`` int32 step after which it was collected, -1 if none
    - ``controller_state``: ``(B, N)`` int8 state of each robot's controller at the last step
    """

    step: int
    poses: np.ndarray
    wheels: np.ndarray
    disks_xy: np.ndarray
    collected_by: np.ndarray
    collected_step: np.ndarray
    controller_state: np.ndarray

    @property
    def collected(self) -> np.ndarray:
        """``(B, D)`` bool: disk collected (it shows red from then on)."""
        return self.collected_by >= 0

    @property
    def collected_count(self) -> np.ndarray:
        """``(B,)`` number of disks collected so far."""
        return self.collected.sum(axis=1)

    def arrays(self) -> World:
        """The arrays as :class:`World`, made contiguous float64 / int32 in place first (the
        compiled stages write into them)."""
        for name in ("poses", "wheels", "disks_xy"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.float64))
        for name in ("collected_by", "collected_step"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=np.int32))
        return World(self.poses, self.wheels, self.disks_xy, self.collected_by,
                     self.collected_step)

    def copy(self) -> "WorldState":
        return WorldState(self.step, self.poses.copy(), self.wheels.copy(),
                          self.disks_xy.copy(), self.collected_by.copy(),
                          self.collected_step.copy(), self.controller_state.copy())


def initial_state(scenario: Scenario, round_number: int | Sequence[int], batch: int
                  ) -> WorldState:
    """The state at t = 0 of ``batch`` trials of round ``round_number`` (1-based), or of
    the rounds ``round_number[b]`` of each trial ``b`` (a batch mixing rounds)."""
    rounds = np.broadcast_to(np.asarray(round_number, dtype=np.int64), (batch,))
    starts = {r: scenario.initial_poses(r - 1) for r in np.unique(rounds).tolist()}
    disks = scenario.disk_positions()
    n, d = scenario.robots.count, len(disks)
    poses = np.empty((batch, n, 3))
    for r, start in starts.items():
        poses[rounds == r] = start
    return WorldState(
        step=0,
        poses=poses,
        wheels=np.zeros((batch, n, 2)),
        disks_xy=np.broadcast_to(disks, (batch, d, 2)).copy(),
        collected_by=np.full((batch, d), -1, dtype=np.int32),
        collected_step=np.full((batch, d), -1, dtype=np.int32),
        controller_state=np.zeros((batch, n), dtype=np.int8),
    )
