"""The whole step loop: invariants over random scenes, determinism, and sign conventions."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from swarmforage import Simulation, load_scenario
from swarmforage.checks import check_determinism
from swarmforage.controllers.marconi import FORAGING, REBOUND
from swarmforage.act.contacts import OVERLAP_TOLERANCE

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


def check_collection(s, previous_by, previous_step, radius: float) -> None:
    """Collection after one step, from the poses alone: a disk collected before keeps
    its collector and step; a disk collected now went to the nearest robot (lowest index
    on ties) strictly within ``radius``, at the step just taken; a disk left alone has no
    robot within ``radius``."""
    xy = s.poses[..., :2]
    d2 = ((xy[:, :, None, :] - s.disks_xy[:, None, :, :]) ** 2).sum(-1)  # (B, N, D)
    nearest = d2.argmin(axis=1)
    nearest_d2 = d2.min(axis=1)
    was = previous_by >= 0
    now = (s.collected_by >= 0) & ~was
    assert np.array_equal(s.collected_by[was], previous_by[was])
    assert np.array_equal(s.collected_step[was], previous_step[was])
    assert np.array_equal(s.collected_by[now], nearest[now])
    assert np.all(nearest_d2[now] < radius ** 2)
    assert np.all(s.collected_step[now] == s.step - 1)
    assert np.all(nearest_d2[~was & ~now] >= radius ** 2)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_invariants_over_random_scenes(case):
    sc, seeds = case
    sim = Simulation(sc, 1, seeds)
    half, r = sc.arena.half, sc.robots.radius
    previous_by = sim.state.collected_by.copy()
    previous_step = sim.state.collected_step.copy()
    previous_count = sim.state.collected_count
    for _ in range(60):
        sim.step()
        s = sim.state
        check_collection(s, previous_by, previous_step, sc.disks.collect_radius)
        previous_step = s.collected_step.copy()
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


def crowd(n: int, seed: int, extra_disks: int, density: float):
    """``n`` robots covering ``density`` of a square arena's floor, four of them touching a
    wall and facing it, more disks than 4,096 robot-disk pairs, a fifth of them right under
    a robot."""
    side = np.sqrt(n * np.pi * 0.037 ** 2 / density)
    rng = np.random.default_rng(seed)
    half = side / 2 - 0.038
    touch = side / 2 - 0.037
    poses: list[list[float]] = [[touch, 0.0, 0.0], [-touch, 0.0, 180.0], [0.0, touch, 90.0],
                                [0.0, -touch, -90.0]]
    while len(poses) < n:
        p = rng.uniform(-half, half, 2)
        if all(np.hypot(p[0] - q[0], p[1] - q[1]) > 0.076 for q in poses):
            poses.append([*p, rng.uniform(-180, 180)])
    d = 4096 // n + 1 + extra_disks
    under = np.array([q[:2] for q in poses[: max(1, d // 5)]])
    disks = np.vstack([under + rng.uniform(-0.02, 0.02, under.shape),
                       rng.uniform(-side / 2 + 0.05, side / 2 - 0.05, (d - len(under), 2))])
    return make_scenario([tuple(p) for p in poses], disks.tolist(), side=side, duration=6.0)


@st.composite
def crowds(draw):
    """65-200 robots packed together (cell lists: more than 64 robots), see :func:`crowd`."""
    sc = crowd(draw(st.integers(65, CROWD_MAX)), draw(st.integers(0, 2**31 - 1)),
               draw(st.integers(0, 30)), draw(st.floats(0.25, 0.4)))
    return sc, draw(st.lists(st.integers(0, 2**40), min_size=1, max_size=2))


CROWD_MAX, CROWD_STEPS = 200, 80


@settings(max_examples=4, deadline=None, derandomize=True,
          phases=(Phase.explicit, Phase.reuse, Phase.generate),  # no shrinking: slow
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(crowds())
def test_crowded_invariants_and_collected_step(case):
    """The cell-list paths (contacts, proximity and collection beyond 64 robots or 4,096
    robot-disk pairs) over 80 steps: no overlap, inside the walls (robots touch them),
    collection exactly as the poses say, with its step. About 4 s an example with numba
    (4 examples: the slowest property test)."""
    sc, seeds = case
    sim = Simulation(sc, 1, seeds)
    half, r = sc.arena.half, sc.robots.radius
    n, d = sim.state.poses.shape[1], sim.state.disks_xy.shape[1]
    assert n > 64 and n * d > 4096
    previous_by = sim.state.collected_by.copy()
    previous_step = sim.state.collected_step.copy()
    at_wall = 0
    for _ in range(CROWD_STEPS):
        sim.step()
        s = sim.state
        xy = s.poses[..., :2]
        assert np.all(np.abs(xy) <= half - r + 1e-12)
        at_wall += int((np.abs(xy) >= half - r - 0.005).any(axis=-1).sum())
        gap = np.hypot(*(xy[:, :, None] - xy[:, None]).transpose(3, 0, 1, 2))
        gap[:, np.arange(n), np.arange(n)] = np.inf
        assert gap.min() >= 2 * r - OVERLAP_TOLERANCE
        check_collection(s, previous_by, previous_step, sc.disks.collect_radius)
        previous_by, previous_step = s.collected_by.copy(), s.collected_step.copy()
    assert at_wall > 0  # robots within 5 mm of a wall
    assert (sim.state.collected_step[sim.state.collected_by >= 0] == 0).any()  # under a robot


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
    obs = sim.observation
    sim.step()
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
