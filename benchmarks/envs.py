"""The learning environments' speed: ``python -m benchmarks.envs [--duration 10]``.

Steps the batched environment (B = 1, 16, 64) and the PettingZoo ParallelEnv on the
paper's 5-robot scene with random actions (the "collected" reward, 2 blobs) and prints env
steps per second (one step of the whole batch) and robot-steps per second. The first
episode warms numba's kernels up and is not timed. Numbers, not assertions: the machine
may be shared.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from swarmforage.envs import BatchedSwarmEnv, SwarmParallelEnv

SCENE = "paper-5robots"
BATCHES = (1, 16, 64)


def seconds_per_step(env, step, actions: np.ndarray) -> float:
    """Wall seconds per ``step(env, action)`` over an episode of ``actions``, after an
    untimed one (compilation, caches)."""
    for _ in range(2):  # the second episode is the one timed
        env.reset(seed=1)
        start = time.perf_counter()
        for a in actions:
            step(env, a)
    return (time.perf_counter() - start) / len(actions)


def batched(batch: int, duration: float) -> float:
    """Seconds per step of a batched env of ``batch`` trials."""
    env = BatchedSwarmEnv(SCENE, trials=batch, duration=duration)
    shape = (env.core.steps, batch, env.num_robots, 2)
    return seconds_per_step(env, BatchedSwarmEnv.step,
                            np.random.default_rng(0).uniform(-1.0, 1.0, shape))


def parallel(duration: float) -> float:
    """Seconds per step of the ParallelEnv (a dict in, dicts out)."""
    env = SwarmParallelEnv(SCENE, duration=duration)
    shape = (env.core.steps, env.core.robots, 2)
    return seconds_per_step(env, lambda e, a: e.step(dict(zip(e.possible_agents, a))),
                            np.random.default_rng(0).uniform(-1.0, 1.0, shape))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args()
    robots = 5
    print(f"{SCENE}, {args.duration:g} s episodes, load average "
          f"{os.getloadavg()[0]:.2f}")
    print(f"{'environment':<14} {'batch':>5} {'ms/step':>9} {'env steps/s':>12} "
          f"{'robot-steps/s':>14}")
    rows = [("batched", b, batched(b, args.duration)) for b in BATCHES]
    rows.append(("parallel", 1, parallel(args.duration)))
    for name, batch, seconds in rows:
        print(f"{name:<14} {batch:>5} {1e3 * seconds:>9.3f} {1 / seconds:>12,.0f} "
              f"{batch * robots / seconds:>14,.0f}")


if __name__ == "__main__":
    main()
