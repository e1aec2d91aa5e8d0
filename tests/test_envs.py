"""The learning environments: Gymnasium's check_env and PettingZoo's parallel_api_test;
the batched env equals stepping the simulation by hand (observations, poses, rewards bit
for bit); seeding as documented (reset(seed=s) is trial 0 of ``swarmforage run`` with
run.seed = s, a seedless reset the next trial); termination; the docs' random-policy loop;
errors; the learn extra stays optional."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import make_scenario, skip_or_fail

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError:
    skip_or_fail("gymnasium or pettingzoo is missing: pip install swarmforage[learn]")

from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from swarmforage import Simulation
from swarmforage.envs import BatchedSwarmEnv, SwarmEnv, SwarmParallelEnv, require
from swarmforage.errors import ConfigError
from swarmforage.learn.actions import wheel_speeds
from swarmforage.learn.features import features, scenario_spec
from swarmforage.rng import trial_seeds
from swarmforage.scenario import load_scenario

ROOT = Path(__file__).parents[1]


def open_foraging(duration: float, **run):
    """open-foraging (per-trial random disk and robot layouts, respawns), short."""
    sc = load_scenario("open-foraging")
    return sc.replace(run=dataclasses.replace(sc.run, duration=duration,
                                              foraging_time=duration, **run))


def test_check_env_passes():
    check_env(SwarmEnv("paper-5robots", duration=1.0), skip_render_check=True)


def test_parallel_api_test_passes():
    parallel_api_test(SwarmParallelEnv(open_foraging(1.0), blobs=3), num_cycles=30)


@pytest.mark.parametrize("action", ["wheels", "vw"])
def test_batched_env_equals_stepping_the_simulation(action):
    sc = open_foraging(2.0)
    env = BatchedSwarmEnv(sc, trials=3, action=action, reward="collected")
    obs = env.reset(seed=7)
    sim = Simulation(sc, 1, trial_seeds(7, sc.seed_name, 1, 3))
    spec = scenario_spec(sc)

    def by_hand():
        return features(sim.readings.observation, spec, sc.proximity.no_detection,
                        sc.robots.range_and_bearing.range).astype(np.float32)

    rng = np.random.default_rng(3)
    total = np.zeros((3, 5))
    steps = 0
    while not env.ended.all():
        np.testing.assert_array_equal(obs, by_hand())
        a = rng.uniform(-1.2, 1.2, (3, 5, 2))  # beyond [-1, 1]: clamped alike
        obs, rewards, terminated, truncated, _ = env.step(a)
        sim.step(wheel_speeds(a, action))
        np.testing.assert_array_equal(env.simulation.state.poses, sim.state.poses)
        total += rewards
        steps += 1
        assert not terminated.any()  # respawning disks never run out
    np.testing.assert_array_equal(obs, by_hand())
    assert steps == 40 and truncated.all() and obs.dtype == np.float32
    assert obs.shape == (3, 5, env.observation_space.shape[0])
    np.testing.assert_array_equal(total.sum(axis=1), sim.result().counts[:, -1])
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros((3, 5, 2)))


def test_reset_seed_is_the_runs_trial_and_a_seedless_reset_the_next():
    sc = open_foraging(1.0, seed=11, trials=2)
    env = SwarmParallelEnv(sc)
    first = env.reset(seed=11)[0]
    run = Simulation(sc, 1)  # what `swarmforage run` builds: run.seed = 11, trials 0, 1
    np.testing.assert_array_equal(env.core.sim.state.poses[0], run.state.poses[0])
    np.testing.assert_array_equal(env.core.sim.state.disks_xy[0], run.state.disks_xy[0])
    second = env.reset()[0]
    np.testing.assert_array_equal(env.core.sim.state.poses[0], run.state.poses[1])
    again = env.reset(seed=11)[0]
    assert all(np.array_equal(first[a], again[a]) for a in first)
    assert not all(np.array_equal(first[a], second[a]) for a in first)
    disks = env.core.sim.state.disks_xy.copy()
    env.reset(seed=12)
    assert not np.array_equal(disks, env.core.sim.state.disks_xy)  # another random layout


def test_a_trial_terminates_when_every_item_is_done():
    sc = make_scenario([(0.0, 0.0, 0.0), (1.0, 1.0, 0.0)], [(0.07, 0.0)], duration=2.0)
    env = SwarmParallelEnv(sc)
    env.reset(seed=1)
    go = {"robot_0": np.ones(2), "robot_1": np.zeros(2)}
    steps = 0
    while env.agents:
        _, rewards, terminations, truncations, _ = env.step(go)
        steps += 1
    assert terminations == {"robot_0": True, "robot_1": True}
    assert not any(truncations.values()) and rewards["robot_0"] == 1.0
    assert steps == env.core.sim.state.collected_step[0, 0] + 1 < 40
    assert env.agents == []
    single = SwarmEnv(sc, terminate=False)  # reward: the robots' sum
    single.reset(seed=1)
    total = 0.0
    for _ in range(39):
        _, reward, *ends, _ = single.step(np.array([1.0, 1.0, 0.0, 0.0]))
        total += reward
        assert ends == [False, False]
    assert single.step(np.zeros(4))[2:4] == (False, True) and total == 1.0


def test_the_random_policy_loop_of_the_docs_runs():
    """docs/learning.md shows the example's loop: every line of it is the file's."""
    doc = (ROOT / "docs" / "learning.md").read_text().split("### A minimal training loop")[1]
    shown = doc.split("```python\n")[1].split("```")[0].splitlines()
    example = (ROOT / "examples/learning/random_policy.py").read_text().splitlines()
    assert len(shown) > 5 and all(line in example for line in shown)
    done = subprocess.run([sys.executable, str(ROOT / "examples/learning/random_policy.py"),
                           "2"], capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("2 s: ") and "collected by the random policy" in done.stdout


def test_environment_argument_errors():
    with pytest.raises(ConfigError, match=r"blobs: wants 17 blobs but camera.max_blobs is 16"):
        BatchedSwarmEnv("paper-1robot", trials=1, blobs=17)
    with pytest.raises(ConfigError, match=r"action: 'speed' .* \(allowed: wheels, vw\)"):
        SwarmEnv("paper-1robot", action="speed")
    with pytest.raises(ConfigError, match=r"round_number: 5 is not a round .* 1 \.\. 4"):
        SwarmParallelEnv("paper-5robots", round_number=5)
    with pytest.raises(ConfigError, match=r"duration: -1"):
        SwarmParallelEnv("paper-1robot", duration=-1)
    env = BatchedSwarmEnv("paper-1robot", trials=2, duration=1.0)
    env.reset()
    with pytest.raises(ValueError, match=r"actions of shape \(1, 1, 2\)"):
        env.step(np.zeros((1, 1, 2)))
    with pytest.raises(ConfigError, match=r"seed: -3 is not a seed"):
        env.reset(seed=-3)


def test_missing_extra_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pettingzoo", None)
    with pytest.raises(ImportError, match=r"pip install swarmforage\[learn\]"):
        require("pettingzoo")
    code = ("import sys, swarmforage, swarmforage.engine, swarmforage.envs; "
            "assert not {'gymnasium', 'pettingzoo'} & set(sys.modules), sys.modules")
    done = subprocess.run([sys.executable, "-c", code], timeout=120, check=False)
    assert done.returncode == 0
