"""The whole step loop: invariants over random scenes, determinism, and sign conventions."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmforage import Simulation, load_scenario
from swarmforage.checks import check_determinism
from swarmforage.controllers.marconi import FORAGING, REBOUND
from swarmforage.physics import OVERLAP_TOLERANCE

from conftest import make_scenario


@st.composite
def scenes(draw):
    """Random robots (non-overlapping), random disks, random controller variant."""
    n = draw(st.integers(1, 6))
    side = draw(st.floats(0.6, 1.5))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    half = side / 2 - 0.04
    poses = []
    while len(poses) < n:
        p = rng.uniform(-half, half, 2)
        if all(np.hypot(*(p - q[:2])) > 0.08 for q in poses):
            poses.append([*p, rng.uniform(-180, 180)])
    disks = rng.uniform(-side / 2 + 0.05, side / 2 - 0.05, (draw(st.integers(0, 15)), 2))
    variant = draw(st.sampled_from(["paper", "code"]))
    controller = draw(st.sampled_from(["marconi2019", "braitenberg"]))
    options = ({"random_turn": variant, "aggregation_rebound": variant,
                "epuck_memory": variant} if controller == "marconi2019" else {})
    motor = draw(st.sampled_from(["instant", "lag", "limited"]))
    sc = make_scenario([tuple(p) for p in poses], disks.tolist(), side=side,
                       controller={"name": controller, "options": options},
                       physics={"motor": motor})
    switch = draw(st.sampled_from([0.0, 1.0, 60.0]))
    if controller == "marconi2019":
        sc = sc.replace(controller=type(sc.controller)(name=controller,
                                                       options={**options,
                                                                "switch_time": switch}))
    return sc, draw(st.lists(st.integers(0, 2**40), min_size=1, max_size=3))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_invariants_over_random_scenes(case):
    sc, seeds = case
    sim = Simulation(sc, 1, seeds)
    half, r = sc.arena.half, sc.robots.radius
    previous_by = sim.state.collected_by.copy()
    previous_count = sim.state.collected_count
    for _ in range(60):
        sim.step()
        s = sim.state
        xy = s.poses[..., :2]
        assert np.all(np.abs(xy) <= half - r + 1e-12)
        if xy.shape[1] > 1:
            d = np.hypot(*(xy[:, :, None] - xy[:, None]).transpose(3, 0, 1, 2))
            d[:, np.arange(xy.shape[1]), np.arange(xy.shape[1])] = np.inf
            assert d.min() >= 2 * r - OVERLAP_TOLERANCE
        assert np.all(np.abs(s.wheels) <= 6.24)
        count = s.collected_count
        assert np.all(count >= previous_count) and np.all(count <= s.disks_xy.shape[1])
        # a disk, once collected, keeps its collector: collected at most once
        was = previous_by >= 0
        assert np.array_equal(s.collected_by[was], previous_by[was])
        previous_by, previous_count = s.collected_by.copy(), count


def test_same_seed_bit_identical_and_batch_independent():
    sc = load_scenario("paper-5robots")
    seeds = list(range(100, 140))
    check_determinism(sc, 2, seeds[:3], duration=3.0)
    # a trial alone equals the same trial inside a batch of 40
    batch = Simulation(sc, 2, seeds).run(duration=8.0)
    alone = Simulation(sc, 2, [seeds[17]]).run(duration=8.0)
    assert np.array_equal(batch.final_poses[17], alone.final_poses[0])
    assert np.array_equal(batch.counts[17], alone.counts[0])
    other = Simulation(sc, 2, [seeds[18]]).run(duration=8.0)
    assert not np.array_equal(other.final_poses[0], alone.final_poses[0])


def test_disk_slightly_right_turns_right_and_collects_it():
    # Robot at the origin facing +x; disk 0.3 m ahead, 0.04 m to the right (-y).
    sc = make_scenario([(0.0, 0.0, 0.0)], [(0.3, -0.04)], duration=5.0)
    sim = Simulation(sc, 1, [7])
    obs = sim.step()
    assert sim.state.controller_state[0, 0] == FORAGING
    seen = obs.blobs.valid[0, 0] & (obs.blobs.source[0, 0] == 0)
    assert seen.any() and obs.blobs.x[0, 0][seen][0] > 0.5
    assert sim.state.poses[0, 0, 2] < 0  # turned clockwise, toward the disk
    result = sim.run()
    assert result.collected_by[0, 0] == 0
    assert result.counts[0, -1] == 1


def test_avoider_turns_away_from_a_wall_and_never_touches_it():
    # Facing the east wall from 0.15 m, slightly angled, nothing else in the arena.
    for heading in (-20.0, 0.0, 20.0):
        sc = make_scenario([(1.3, 0.0, heading)], [], duration=20.0)
        sim = Simulation(sc, 1, [1, 2, 3])
        rebounds = 0
        for _ in range(400):
            sim.step()
            rebounds += int((sim.state.controller_state == REBOUND).sum())
            assert np.all(sim.state.poses[..., 0] < sc.arena.half - sc.robots.radius - 1e-4)
        assert rebounds > 0


def test_braitenberg_example_controller_avoids_walls_and_robots():
    poses = [(0.0, 0.0, 0.0), (0.3, 0.3, 90.0), (-0.3, 0.2, 200.0)]
    sc = make_scenario(poses, [], side=1.0, duration=30.0,
                       controller={"name": "braitenberg"})
    sim = Simulation(sc, 1, [4, 5])
    limit = sc.arena.half - sc.robots.radius
    avoiding = 0
    for _ in range(600):
        sim.step()
        avoiding += int(sim.state.controller_state.sum())
        assert np.all(np.abs(sim.state.poses[..., :2]) < limit - 1e-4)  # never at a wall
    assert avoiding > 0
    moved = np.hypot(*(sim.state.poses[..., :2] - np.array(poses)[None, :, :2]).T)
    assert moved.min() > 0.05


def test_a_batch_mixing_rounds_gives_each_trial_its_own_rounds_result():
    sc = load_scenario("paper-5robots")
    mixed = Simulation(sc, [1, 3, 3, 2], [11, 12, 13, 14]).run(duration=4.0)
    for b, (r, seed) in enumerate(zip([1, 3, 3, 2], [11, 12, 13, 14])):
        alone = Simulation(sc, r, [seed]).run(duration=4.0)
        assert np.array_equal(mixed.final_poses[b], alone.final_poses[0])
        assert np.array_equal(mixed.counts[b], alone.counts[0])


def test_non_finite_wheel_speeds_are_an_error_not_a_crash():
    """A controller's NaN would reach the cell lists as NaN positions."""
    import pickle

    import pytest

    from swarmforage.controllers.base import Action, Controller
    from swarmforage.errors import ControllerError

    class Broken(Controller):
        name = "broken"

        def act(self, obs):
            wheels = np.full((*obs.proximity.shape[:2], 2), np.nan)
            return Action(wheels=wheels, state=np.zeros(obs.proximity.shape[:2], np.int8))

    sim = Simulation(load_scenario("paper-5robots"), 1, [0, 1],
                     controller_factory=lambda context: Broken(None, context))
    with pytest.raises(ControllerError, match="non-finite wheel speeds at t = 0 s") as err:
        sim.run(1.0)
    assert err.value.trial == 0 and pickle.loads(pickle.dumps(err.value)).trial == 0
