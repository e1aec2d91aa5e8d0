"""Item groups by hand and by invariant: carry, capacity, delivery in a nest, respawn, the
paper's touch; layouts drawn fixed, per round and per trial, each trial the same alone or
in a batch.

Hand cases use ``Simulation.act`` (the act stage alone) with still or straight-driving
robots, so every number is worked out from the documented rules: an item is taken by the
nearest robot whose centre is closer than ``collect_radius`` (0.05 m); a carried item lies
at its carrier's centre; a carrier whose centre is in a nest delivers everything it
carries; a gone item reappears ``round(respawn_delay / dt)`` steps after it went.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from swarmforage import Simulation
from swarmforage.scenario import scenario_from_dict
from swarmforage.task.items import CARRIED, COLLECTED, FLOOR, GONE

#: Linear speed [m/s] at 6.24 rad/s with the 0.041 m wheels.
V = 6.24 * 0.041 / 2
NEST = {"name": "nest", "shape": "circle", "centre": [-1.0, -1.0], "radius": 0.3}


def scene(poses, groups, *, capacity=1, regions=(NEST,), duration=5.0, trials=2, **over):
    """Robots at ``poses`` [(x, y, heading_deg)], item groups ``groups`` (``[[items]]``)."""
    data = {"name": "items-test", "regions": list(regions), "items": list(groups),
            "robots": {"count": len(poses), "rounds": [[list(p) for p in poses]],
                       "capacity": capacity},
            "run": {"duration": duration, "trials": trials}}
    data.update(over)
    return scenario_from_dict(data)


def still(sim):
    return np.zeros(sim.state.wheels.shape)


def test_a_robot_driving_over_a_carry_item_picks_it_up_and_carries_it():
    """The robot drives +x at V from the origin; the item at 0.1 m is picked up at the
    first step after which the centre is closer than 0.05 m: x = 8 V dt = 0.0512 m."""
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.1, 0.0]],
                                                 "mode": "carry"}]), 1, [1])
    forward = np.full((1, 1, 2), 6.24)
    for _ in range(7):
        assert sim.act(forward)[0, 0] == -1
        assert sim.state.item_state[0, 0] == FLOOR
        sim.state.step += 1
    assert sim.act(forward)[0, 0] == 0
    s = sim.state
    assert s.poses[0, 0, 0] == pytest.approx(8 * V * 0.05, abs=1e-12)
    assert (s.item_state[0, 0], s.carried_by[0, 0], s.carrying[0, 0]) == (CARRIED, 0, 1)
    assert s.item_colour[0, 0] == 0 and s.carried[0, 0] == 1  # drawn as cargo, group 0
    assert s.collected_by[0, 0] == -1 and s.collected_count[0] == 0  # not a touch
    for _ in range(5):
        sim.state.step += 1
        sim.act(forward)
        np.testing.assert_array_equal(s.disks_xy[0, 0], s.poses[0, 0, :2])
    assert sim.observation.carrying.tolist() == [[1]]
    assert sim.result().events_frame()["kind"].tolist() == ["picked_up"]


@pytest.mark.parametrize("capacity, taken", [(1, [0, -1]), (2, [0, 0])])
def test_capacity_is_respected(capacity, taken):
    """Two carry items under a still robot (1 cm and 2 cm away): with capacity 1 only the
    first goes (items are taken in index order), with 2 both."""
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.01, 0.0], [0.0, 0.02]],
                                                 "mode": "carry"}], capacity=capacity),
                     1, [1])
    assert sim.act(still(sim))[0].tolist() == taken
    assert sim.state.carrying[0, 0] == capacity
    sim.state.step += 1
    assert sim.act(still(sim))[0].tolist() == [-1, -1]  # nothing new, nothing dropped
    assert sim.state.carrying[0, 0] == capacity


def test_a_nearer_robot_without_room_leaves_the_item_to_one_with_room():
    """Robot 0 (full) is nearer than robot 1; robot 1 takes the second item."""
    sim = Simulation(scene([(0.0, 0.0, 0.0), (0.09, 0.0, 0.0)],
                           [{"positions": [[0.0, 0.01], [0.04, 0.0]], "mode": "carry"}]),
                     1, [1])
    assert sim.act(still(sim))[0].tolist() == [0, 1]


def test_an_item_carried_into_a_nest_is_delivered_once():
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.0, 0.0]], "mode": "carry"}]),
                     1, [1])
    sim.act(still(sim))
    s = sim.state
    assert s.item_state[0, 0] == CARRIED
    s.poses[0, 0, :2] = (-0.75, -1.0)  # 0.25 m from the nest's centre: inside
    for k in range(1, 4):
        s.step = k
        sim.act(still(sim))
        assert s.item_state[0, 0] == GONE and s.delivered_count[0] == 1
        assert s.carrying[0, 0] == 0 and s.carried[0, 0] == 0 and s.carried_by[0, 0] == -1
    assert s.respawn_step[0, 0] == -1  # no respawn: gone for good
    kinds = sim.result().events_frame()[["kind", "time"]].values.tolist()
    assert kinds == [["picked_up", 0.05], ["delivered", 0.1]]


def test_carrying_outside_a_nest_delivers_nothing():
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.0, 0.0]], "mode": "carry"}]),
                     1, [1])
    sim.act(still(sim))
    sim.state.poses[0, 0, :2] = (-0.7, -0.7)  # 0.3 m off in x and y: 0.42 m from its centre
    sim.state.step = 1
    sim.act(still(sim))
    assert sim.state.item_state[0, 0] == CARRIED and sim.state.delivered_count[0] == 0


def test_a_touch_item_without_respawn_stays_in_its_collected_colour():
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.02, 0.0]]}], regions=()),
                     1, [1])
    sim.act(still(sim))
    s = sim.state
    assert (s.item_state[0, 0], s.item_colour[0, 0]) == (COLLECTED, 2)  # red row
    assert s.disks_xy[0, 0].tolist() == [0.02, 0.0]
    s.poses[0, 0, :2] = (0.5, 0.5)
    for k in range(1, 30):
        s.step = k
        sim.act(still(sim))
    assert (s.item_state[0, 0], s.item_colour[0, 0]) == (COLLECTED, 2)
    assert s.collected_count[0] == 1 and s.collected_step[0, 0] == 0


@pytest.mark.parametrize("mode", ["touch", "carry"])
def test_respawn_after_the_delay_at_a_free_position(mode):
    """Collected (touch) or delivered (carry) at step 0 (the robot sits in the nest on
    the item); with respawn_delay 0.5 s = 10 steps it reappears during step 10, outside
    the nest (by its radius) and inside the walls, green again; the robot is moved away."""
    nest = {"name": "nest", "shape": "circle", "centre": [0.0, 0.0], "radius": 0.3}
    sim = Simulation(scene([(0.0, 0.0, 0.0)], [{"positions": [[0.0, 0.0]], "mode": mode,
                                                 "respawn_delay": 0.5}], regions=(nest,)),
                     1, [1])
    sim.act(still(sim))
    s = sim.state
    assert s.item_state[0, 0] == GONE and s.item_colour[0, 0] == 0
    assert s.respawn_step[0, 0] == 10
    s.poses[0, 0, :2] = (1.3, 1.3)
    for k in range(1, 10):
        s.step = k
        sim.act(still(sim))
        assert s.item_state[0, 0] == GONE
    s.step = 10
    sim.act(still(sim))
    x, y = s.disks_xy[0, 0]
    assert s.item_state[0, 0] == FLOOR and s.item_colour[0, 0] == 1
    assert np.hypot(x, y) > 0.3 + 0.05 and max(abs(x), abs(y)) <= 2.95 / 2 - 0.05
    assert s.respawn_step[0, 0] == -1
    events = sim.result().events
    assert events.kind.tolist()[-1] == 4 and events.robot.tolist()[-1] == -1
    assert events.step.tolist()[-1] == 10
    assert (s.collected_count[0], s.delivered_count[0]) == ((1, 0) if mode == "touch"
                                                            else (0, 1))


LAYOUT_GROUPS = [{"name": "a", "count": 6, "layout": "fixed", "seed": 4, "mode": "carry"},
                 {"name": "b", "count": 6, "layout": "round", "respawn_delay": 1.0},
                 {"name": "c", "count": 6, "layout": "trial", "mode": "carry",
                  "respawn_delay": 0.5}]


def layout_scene(robot_layout="trial", **over):
    nest = {"name": "nest", "shape": "rectangle", "centre": [0.0, 0.0], "size": [0.8, 0.8]}
    data = {"name": "layouts", "regions": [nest], "items": LAYOUT_GROUPS,
            "robots": {"count": 4, "layout": robot_layout, "start_region": "nest",
                       "capacity": 2},
            "run": {"duration": 2.0, "trials": 7}}
    data.update(over)
    return scenario_from_dict(data)


@pytest.mark.parametrize("robot_layout", ["fixed", "round", "trial"])
def test_layouts_fixed_round_trial(robot_layout):
    sc = layout_scene(robot_layout)
    a1, a2, b1 = (sc.item_positions(1, 11), sc.item_positions(1, 12),
                  sc.item_positions(2, 11))
    np.testing.assert_array_equal(a1[:6], a2[:6])  # fixed: the same everywhere
    np.testing.assert_array_equal(a1[:6], b1[:6])
    np.testing.assert_array_equal(a1[6:12], a2[6:12])  # round: per round
    assert not np.array_equal(a1[6:12], b1[6:12])
    assert not np.array_equal(a1[12:], a2[12:])  # trial: per trial seed
    np.testing.assert_array_equal(a1, sc.item_positions(1, 11))
    gaps = np.hypot(*(a1[:, None] - a1[None]).transpose(2, 0, 1))
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 2 * sc.disks.radius  # no two items overlap, any groups
    assert (np.abs(a1).max(axis=1) > 0.4 + sc.disks.radius).all()  # none in the nest
    poses = sc.robot_poses(1, 11)
    assert (np.abs(poses[:, :2]) <= 0.4 - sc.robots.radius).all()  # in the start region
    same = np.array_equal(poses, sc.robot_poses(1, 12))
    assert same == (robot_layout != "trial")
    # per round: differs with the round; per trial: the seed alone decides (a study's
    # trial seeds differ per round already)
    assert np.array_equal(poses, sc.robot_poses(2, 11)) == (robot_layout != "round")


@pytest.mark.parametrize("robot_layout", ["fixed", "round", "trial"])
def test_each_trial_is_the_same_alone_or_in_a_batch(robot_layout):
    sc = layout_scene(robot_layout)
    seeds = [101, 102, 103, 104, 105, 106, 107]
    batch = Simulation(sc, 1, seeds).run()
    for k in (0, 4):
        alone = Simulation(sc, 1, seeds[k:k + 1]).run()
        for name in ("counts", "delivered", "disks_xy", "final_poses", "collected_by"):
            np.testing.assert_array_equal(getattr(alone, name)[0], getattr(batch, name)[k])
        mine = batch.events.trial == k
        for name in ("item", "robot", "step", "kind"):
            np.testing.assert_array_equal(getattr(alone.events, name),
                                          getattr(batch.events, name)[mine])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots=st.integers(1, 6), items=st.integers(1, 12), capacity=st.integers(1, 3),
       respawn=st.sampled_from([None, 0.0, 0.3]), seed=st.integers(0, 2 ** 20))
def test_carry_invariants(robots, items, capacity, respawn, seed):
    """Every step: an item in state carried is its carrier's, at its centre; a robot's
    count of carried items matches and stays within capacity; without respawn each item
    is delivered at most once; the delivered count is the delivery events'."""
    nest = {"name": "nest", "shape": "circle", "centre": [0.0, 0.0], "radius": 0.5}
    sc = scenario_from_dict({
        "name": "invariants", "regions": [nest], "arena": {"side": 1.6},
        "items": [{"count": items, "mode": "carry", "layout": "trial",
                   "respawn_delay": respawn}],
        "robots": {"count": robots, "layout": "trial", "capacity": capacity},
        "run": {"duration": 3.0, "trials": 2}})
    sim = Simulation(sc, 1, [seed, seed + 1])
    for _ in range(60):
        sim.step()
        s = sim.state
        held = s.item_state == CARRIED
        assert ((s.carried_by >= 0) == held).all()
        for b in range(2):
            counts = np.bincount(s.carried_by[b][held[b]], minlength=robots)
            np.testing.assert_array_equal(counts, s.carrying[b])
            carriers = s.carried_by[b][held[b]]
            np.testing.assert_array_equal(s.disks_xy[b][held[b]], s.poses[b, carriers, :2])
        assert (s.carrying <= capacity).all()
        assert ((s.carried > 0) == (s.carrying > 0)).all()
    result = sim.result()
    e = result.events
    for b in range(2):
        delivered = e.item[(e.trial == b) & (e.kind == 3)]
        assert delivered.size == result.delivered[b, -1]
        if respawn is None:
            assert np.unique(delivered).size == delivered.size
    assert (np.diff(result.delivered, axis=1) >= 0).all()
