"""The environments' rewards by hand: a robot driving onto a disk earns exactly one
``collected`` at the step it takes it, a carrier one ``delivered`` at the step it enters
the nest, touching robots ``aggregated`` every step; ``shared`` gives every robot the sum;
``metric`` equals the metric on ``sim.result()`` at the last step; a reward from a
FILE.py; the configuration errors."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import make_scenario, skip_or_fail

try:
    import gymnasium  # noqa: F401
except ImportError:
    skip_or_fail("gymnasium is missing: pip install swarmforage[learn]")

from swarmforage.envs import BatchedSwarmEnv
from swarmforage.errors import ConfigError
from swarmforage.metrics import get_metric
from swarmforage.results import DELIVERED
from swarmforage.scenario import scenario_from_dict

FORWARD = np.array([1.0, 1.0])  # both wheels at +6.24 rad/s


def episode(env, actions):
    """Rewards ``(T, B, N)`` of a whole episode on ``actions(step)`` ``(N, 2)``."""
    env.reset(seed=1)
    out = []
    while not env.ended.all():
        a = np.broadcast_to(actions(env.simulation.state.step),
                            (env.num_trials, env.num_robots, 2))
        out.append(env.step(a)[1])
    return np.array(out)


def onto_disk(**options):
    """Robot 0 heads for a disk 7 cm ahead, robot 1 stands far off; 1 s, two trials."""
    sc = make_scenario([(0.0, 0.0, 0.0), (1.0, 1.0, 0.0)], [(0.07, 0.0), (-1.0, -1.0)],
                       duration=1.0)
    env = BatchedSwarmEnv(sc, trials=2, terminate=False, **options)
    drive = np.array([FORWARD, [0.0, 0.0]])
    return env, episode(env, lambda step: drive)


def test_collected_is_one_at_the_step_of_collection():
    env, rewards = onto_disk(reward="collected")
    s = env.simulation.state
    assert (s.collected_by[:, 0] == 0).all() and (s.collected_by[:, 1] == -1).all()
    taken = int(s.collected_step[0, 0])  # the step during which the disk was taken
    expected = np.zeros_like(rewards)
    expected[taken, :, 0] = 1.0
    np.testing.assert_array_equal(rewards, expected)


def test_shared_gives_every_robot_the_trials_sum():
    own = onto_disk(reward="collected")[1]
    shared = onto_disk(reward="collected", reward_options={"shared": True})[1]
    np.testing.assert_array_equal(shared, np.repeat(own.sum(axis=2, keepdims=True), 2, 2))
    assert shared.sum() == 4.0  # two robots x two trials x one disk


def test_delivered_is_one_at_the_step_the_carrier_enters_the_nest():
    sc = scenario_from_dict({
        "name": "deliver", "run": {"duration": 1.5, "trials": 1},
        "regions": [{"name": "nest", "shape": "circle", "centre": [-1.0, -1.0],
                     "radius": 0.3}],
        "items": [{"name": "food", "mode": "carry", "positions": [[-1.36, -1.0]]}],
        "robots": {"count": 1, "rounds": [[[-1.4, -1.0, 0.0]]]}})
    env = BatchedSwarmEnv(sc, trials=1, reward="delivered")
    rewards = episode(env, lambda step: np.array([FORWARD]))
    events = env.simulation.result().events
    step = int(events.step[events.kind == DELIVERED][0])
    assert rewards.sum() == 1.0 and rewards[step, 0, 0] == 1.0
    assert env.ended.all() and len(rewards) == step + 1  # every item done: terminated


def test_aggregated_counts_the_robots_in_a_group_every_step():
    sc = make_scenario([(0.0, 0.0, 0.0), (0.08, 0.0, 0.0), (1.0, 1.0, 0.0)], duration=0.5)
    env = BatchedSwarmEnv(sc, trials=1, reward="aggregated")
    rewards = episode(env, lambda step: np.zeros((3, 2)))
    assert rewards.shape == (10, 1, 3)
    np.testing.assert_array_equal(rewards[:, 0], np.tile([1.0, 1.0, 0.0], (10, 1)))


@pytest.mark.parametrize("name, values", [("nearest_neighbour", "robots"),
                                          ("collected", "trial")])
def test_metric_reward_is_the_metric_at_the_last_step(name, values):
    sc = make_scenario([(0.0, 0.0, 0.0), (0.5, 0.0, 90.0)], [(0.07, 0.0)], duration=1.0)
    env = BatchedSwarmEnv(sc, trials=2, terminate=False, reward="metric",
                          reward_options={"name": name, "values": values})
    rewards = episode(env, lambda step: np.array([FORWARD, 0.5 * FORWARD]))
    metric = get_metric(name)(get_metric(name).Options(), sc)
    result = env.simulation.result()
    expected = (metric.robots(result) if values == "robots"
                else np.repeat(metric.trial(result)[:, None], 2, axis=1))
    assert not rewards[:-1].any()
    np.testing.assert_array_equal(rewards[-1], expected)
    assert rewards[-1].any()


def test_a_reward_from_a_file(tmp_path, monkeypatch):
    (tmp_path / "mine.py").write_text(
        "from swarmforage.envs import Reward\n"
        "class East(Reward):\n"
        "    '''Each robot's x [m] after the step.'''\n"
        "    name = 'east'\n"
        "    def step(self, sim, events, ending):\n"
        "        return sim.state.poses[..., 0]\n")
    monkeypatch.chdir(tmp_path)
    sc = make_scenario([(0.0, 0.0, 0.0), (0.5, 0.0, 180.0)], duration=0.5)
    env = BatchedSwarmEnv(sc, trials=1, reward="mine.py:East",
                          reward_options={"shared": True})
    env.reset(seed=1)
    rewards = env.step(np.ones((1, 2, 2)))[1]
    assert rewards[0, 0] == rewards[0, 1] == env.simulation.state.poses[0, :, 0].sum()


def test_reward_configuration_errors():
    sc = make_scenario([(0.0, 0.0, 0.0)], duration=0.5)
    with pytest.raises(ConfigError, match=r"reward: 'colected' is not a registered "
                       r"reward \(allowed: collected, delivered, aggregated, metric"):
        BatchedSwarmEnv(sc, trials=1, reward="colected")
    with pytest.raises(ConfigError, match=r"reward.options.shared: expected true or false"):
        BatchedSwarmEnv(sc, trials=1, reward_options={"shared": "yes"})
    with pytest.raises(ConfigError, match=r"reward.options.name: is required"):
        BatchedSwarmEnv(sc, trials=1, reward="metric")
    with pytest.raises(ConfigError, match=r"reward.options.values: .* has no per-robot"):
        BatchedSwarmEnv(sc, trials=1, reward="metric",
                        reward_options={"name": "time_to_collect_all"})
    with pytest.raises(ConfigError, match=r"reward: 'nothere.py:X': file .* does not exist"):
        BatchedSwarmEnv(sc, trials=1, reward="nothere.py:X")
