"""Many trials at once, batch first (VMAS's shapes): observations ``(B, N, F)`` float32,
actions ``(B, N, 2)``, rewards ``(B, N)``, terminated and truncated ``(B,)``, every trial a
row of one :class:`~swarmforage.engine.Simulation` batch, stepped in one call.

Why not Gymnasium's ``VectorEnv``: it has no agent axis (each sub-environment is one
agent), and its autoreset restarts each sub-environment on its own, while a batch of
trials here is one simulation whose trials all reach ``duration`` at the same step. So
there is no autoreset: when every trial has ended (``ended``) the caller resets.
"""

from __future__ import annotations

import numpy as np

from . import spaces
from .core import EnvCore


class BatchedSwarmEnv:
    """``trials`` trials of ``scenario`` stepped together; ``options`` are
    :class:`~swarmforage.envs.core.EnvCore`'s keywords. ``observation_space`` and
    ``action_space`` are one robot's."""

    def __init__(self, scenario, trials: int = 16, **options) -> None:
        self.core = EnvCore(scenario, trials, **options)
        self.num_trials, self.num_robots = trials, self.core.robots
        self.observation_space = spaces.observation_space(self.core.spec)
        self.action_space = spaces.action_space()

    @property
    def simulation(self):
        """The :class:`~swarmforage.engine.Simulation` stepped (its state, its result)."""
        return self.core.sim

    @property
    def ended(self) -> np.ndarray:
        """``(B,)`` which trials have terminated or been truncated this episode."""
        return self.core.ended.copy()

    def reset(self, seed: int | None = None) -> np.ndarray:
        """A new episode of ``B`` trials (:mod:`.core`'s seeding); observations."""
        return self.core.reset(seed)

    def step(self, actions: np.ndarray):
        """One step of every trial: observations, rewards, terminated, truncated, info."""
        obs, rewards, terminated, truncated = self.core.step(actions)
        return obs, rewards, terminated, truncated, {"time": self.core.sim.time}
