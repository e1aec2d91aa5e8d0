"""A Gymnasium ``Env``: one trial of a scenario round, every robot's observation
concatenated in one Box ``(N * F,)`` and every robot's action in one Box ``(N * 2,)``
(robot 0's first); the reward is the sum of the robots' rewards. :mod:`.core` says how
seeds, rewards and the end work."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from . import require, spaces
from .core import EnvCore, no_rendering

_gym = require("gymnasium")


class SwarmEnv(_gym.Env):
    """One trial of ``scenario`` as a Gymnasium ``Env`` (module docstring); ``options``
    are :class:`~swarmforage.envs.core.EnvCore`'s keywords."""

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, scenario, *, render_mode: None = None, **options) -> None:
        self.render_mode = no_rendering(render_mode)
        self.core = EnvCore(scenario, 1, **options)
        n = self.core.robots
        self.observation_space = spaces.observation_space(self.core.spec, n)
        self.action_space = spaces.action_space(n)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return self.core.reset(seed).reshape(-1), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(1, self.core.robots, 2)
        obs, rewards, terminated, truncated = self.core.step(a)
        return (obs.reshape(-1), float(rewards.sum()), bool(terminated[0]),
                bool(truncated[0]), {})
