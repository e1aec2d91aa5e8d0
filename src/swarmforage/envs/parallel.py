"""A PettingZoo ``ParallelEnv``: one trial of a scenario round, one agent per robot
(``"robot_0"``, ``"robot_1"``, ...), each with its own observation (its feature vector) and
action (two numbers in [-1, 1]); :mod:`.core` says how seeds, rewards and the end work."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from . import require, spaces
from .core import EnvCore, no_rendering

_pz = require("pettingzoo")


class SwarmParallelEnv(_pz.ParallelEnv):
    """One trial of ``scenario`` as a PettingZoo ``ParallelEnv``; ``options`` are
    :class:`~swarmforage.envs.core.EnvCore`'s keywords (round_number, blobs, action,
    reward, reward_options, duration, terminate). Every agent ends at the same step (the
    trial's end), after which ``agents`` is empty until ``reset``."""

    metadata: ClassVar[dict] = {"name": "swarmforage_parallel_v0", "render_modes": []}

    def __init__(self, scenario, *, render_mode: None = None, **options) -> None:
        self.render_mode = no_rendering(render_mode)
        self.core = EnvCore(scenario, 1, **options)
        self.possible_agents = [f"robot_{i}" for i in range(self.core.robots)]
        self.agents: list[str] = []
        self._observation_space = spaces.observation_space(self.core.spec)
        self._action_space = spaces.action_space()

    def observation_space(self, agent: str):
        return self._observation_space

    def action_space(self, agent: str):
        return self._action_space

    def _observations(self, obs: np.ndarray) -> dict:
        return {a: obs[0, i] for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None):
        """A new trial (``seed``: :mod:`.core`'s seeding); observations and infos."""
        obs = self.core.reset(seed)
        self.agents = list(self.possible_agents)
        return self._observations(obs), {a: {} for a in self.agents}

    def step(self, actions: dict):
        """One step on every agent's action (an agent left out drives nothing: (0, 0))."""
        a = np.zeros((1, self.core.robots, 2))
        for i, agent in enumerate(self.possible_agents):
            if agent in actions:
                a[0, i] = actions[agent]
        obs, rewards, terminated, truncated = self.core.step(a)
        agents = self.possible_agents
        out = (self._observations(obs),
               {x: float(rewards[0, i]) for i, x in enumerate(agents)},
               {x: bool(terminated[0]) for x in agents},
               {x: bool(truncated[0]) for x in agents},
               {x: {} for x in agents})
        if terminated[0] or truncated[0]:
            self.agents = []
        return out

    def state(self) -> np.ndarray:
        """Every robot's observation, concatenated (float32)."""
        return self.core.observe().reshape(-1)
