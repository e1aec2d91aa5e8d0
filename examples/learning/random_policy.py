"""The minimal training loop of docs/learning.md: a random policy over the PettingZoo
environment of the paper's five-robot arena, one trial, rewarded for every disk a robot
collects. Run: python examples/learning/random_policy.py [SECONDS]"""

import sys

import numpy as np

from swarmforage.envs import SwarmParallelEnv

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
env = SwarmParallelEnv("paper-5robots", reward="collected", duration=seconds)
rng = np.random.default_rng(0)
observations, infos = env.reset(seed=2019)
total = 0.0
while env.agents:
    actions = {agent: rng.uniform(-1.0, 1.0, 2) for agent in env.agents}  # your policy
    observations, rewards, terminations, truncations, infos = env.step(actions)
    total += sum(rewards.values())
print(f"{seconds:g} s: {total:g} disks collected by the random policy")
