"""The paper's controller against hand-computed values of eqs. 2-5 and Table I."""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage.sense.camera.spec import COLOUR_GREEN, COLOUR_RED, BlobObservation
from swarmforage.controllers import ControllerContext, Observation, get_controller
from swarmforage.controllers.marconi import (AGGREGATION, FORAGING, RANDOM, REBOUND,
                                             MarconiOptions)
from swarmforage.rng import TrialRandom

A0 = np.pi / 6
NO = 0.05


def controller(batch=1, robots=1, seeds=None, **options):
    cls = get_controller("marconi2019")
    seeds = np.arange(batch) if seeds is None else np.asarray(seeds)
    ctx = ControllerContext(batch=batch, robots=robots, dt=0.05, rng=TrialRandom(seeds),
                           no_detection=NO)
    return cls(MarconiOptions(**options), ctx)


def observe(time=1.0, prox=None, blobs=(), batch=1, robots=1, step=0):
    """blobs: list of (size, orientation, x, y, colour) for robot (0, 0)."""
    prox = np.full((batch, robots, 8), NO) if prox is None else np.asarray(prox, float)
    b = BlobObservation.empty(batch, robots, 4)
    for k, (size, orient, x, y, colour) in enumerate(blobs):
        b.valid[0, 0, k] = True
        b.size[0, 0, k], b.orientation[0, 0, k] = size, orient
        b.x[0, 0, k], b.y[0, 0, k], b.colour[0, 0, k] = x, y, colour
    return Observation(time=time, step=step, proximity=prox, no_detection=NO, blobs=b,
                       wheels=np.zeros((batch, robots, 2)))


def turn_rate(wheels):
    """Clockwise turn of the code's convention: left - right."""
    return wheels[..., 0] - wheels[..., 1]


def wheels_of(alpha, vx=0.127, period=0.2):
    """Eq. 2 with the code's wheel equations (left gets +omega L) and the clamp."""
    omega = alpha / period
    left = (2 * vx + omega * 0.051) / 0.041
    right = (2 * vx - omega * 0.051) / 0.041
    return np.clip([left, right], -6.24, 6.24)


def test_eq3_rebound_hand_value():
    """Sensor 1 (left, not a front sensor) at 1 cm: Rebound steers by eq. 3's weighted mean
    of the six readings, at full speed."""
    prox = np.full((1, 1, 8), NO)
    prox[0, 0, 0] = 0.01
    expected = A0 * (-3 * 0.01 + (-2 - 1 + 1 + 2 + 3) * NO) / (0.01 + 5 * NO)
    act = controller().act(observe(prox=prox))
    assert act.state[0, 0] == REBOUND
    np.testing.assert_allclose(act.wheels[0, 0], wheels_of(expected), rtol=1e-12)


def test_eq4_search_hand_value():
    """A green blob dead ahead (x = 0.5) gives alpha = 0: straight on at full speed."""
    act = controller().act(observe(blobs=[(0.01, 0.0, 0.5, 0.3, COLOUR_GREEN)]))
    assert act.state[0, 0] == FORAGING
    np.testing.assert_allclose(act.wheels[0, 0], wheels_of(0.0), rtol=1e-12)


def test_foraging_blob_right_turns_right_eq2_values():
    c = controller()
    act = c.act(observe(blobs=[(0.01, 0.0, 0.6, 0.2, COLOUR_GREEN)]))
    assert act.state[0, 0] == FORAGING
    omega = np.arctan(0.5) / 0.2
    left = min((2 * 0.127 + omega * 0.051) / 0.041, 6.24)
    right = (2 * 0.127 - omega * 0.051) / 0.041
    assert act.wheels[0, 0].tolist() == pytest.approx([left, right])
    assert turn_rate(act.wheels)[0, 0] > 0  # clockwise: toward the blob on the right


def test_biggest_green_blob_wins_and_red_is_ignored():
    c = controller()
    blobs = [(0.001, 0.0, 0.9, 0.2, COLOUR_GREEN), (0.02, 0.0, 0.3, 0.2, COLOUR_GREEN),
             (0.05, 0.0, 0.8, 0.2, COLOUR_RED)]
    act = c.act(observe(blobs=blobs))
    assert act.state[0, 0] == FORAGING
    assert turn_rate(act.wheels)[0, 0] < 0  # toward x = 0.3, left


def test_obstacle_on_left_rebounds_right():
    prox = np.full((1, 1, 8), NO)
    prox[0, 0, 0] = 0.01  # sensor 1 = left
    act = controller().act(observe(prox=prox, blobs=[(0.01, 0, 0.2, 0.2, COLOUR_GREEN)]))
    assert act.state[0, 0] == REBOUND
    assert turn_rate(act.wheels)[0, 0] > 0


def test_front_stop_rule_and_symmetric_fix():
    prox = np.full((1, 1, 8), NO)
    prox[0, 0, 2] = prox[0, 0, 3] = 0.01  # sensors 3 and 4, symmetric
    c = controller(batch=60, seeds=np.arange(60))
    acts = c.act(observe(prox=np.repeat(prox, 60, axis=0), batch=60))
    # Vx = 0 and alpha_R = pi * w, w in {-1, 0, 1}: spin either way or stand still.
    w = turn_rate(acts.wheels)[:, 0]
    assert np.all(np.isclose(acts.wheels[:, 0, 0], -acts.wheels[:, 0, 1]))
    assert set(np.sign(w.round(9)).tolist()) == {-1.0, 0.0, 1.0}


def test_random_state_when_no_blob_paper_and_code():
    seeds = np.arange(300)
    obs = observe(batch=300)
    for variant, gain in (("paper", 1.0), ("code", 2.0)):
        act = controller(batch=300, seeds=seeds, random_turn=variant).act(obs)
        assert np.all(act.state == RANDOM)
        alpha = gain * (-np.pi / 2) * np.array([-1, 0, 1])
        expected = {round(float(x), 6) for x in
                    np.clip((2 * 0.127 + alpha / 0.2 * 0.051) / 0.041, -6.24, 6.24)}
        assert {round(float(x), 6) for x in act.wheels[:, 0, 0]} == expected
        # P(w) = 1/3 each (eq. 5)
        counts = np.unique(act.wheels[:, 0, 0].round(6), return_counts=True)[1]
        assert counts.min() > 60


def test_aggregation_follows_epuck_blob():
    c = controller()
    act = c.act(observe(time=61.0, blobs=[(0.003, 0.7, 0.2, 0.4, COLOUR_RED)]))
    assert act.state[0, 0] == AGGREGATION
    assert turn_rate(act.wheels)[0, 0] < 0  # neighbour on the left: turn left


def test_behaviour_switch_at_60s():
    blob = [(0.003, 0.7, 0.8, 0.4, COLOUR_RED)]
    assert controller().act(observe(time=60.0, blobs=blob)).state[0, 0] == RANDOM
    assert controller().act(observe(time=60.05, blobs=blob)).state[0, 0] == AGGREGATION


def test_aggregation_rebound_variants():
    prox = np.full((1, 1, 8), NO)
    prox[0, 0, 0] = 0.01  # something on the left
    paper = controller().act(observe(time=70.0, prox=prox))
    assert paper.state[0, 0] == REBOUND
    assert turn_rate(paper.wheels)[0, 0] < 0  # follower turns toward it
    code = controller(aggregation_rebound="code").act(observe(time=70.0, prox=prox))
    assert code.state[0, 0] == RANDOM


def test_epuck_memory_code_goes_straight_until_first_sighting():
    c = controller(epuck_memory="code", batch=30, seeds=np.arange(30))
    lost = c.act(observe(time=70.0, batch=30))
    assert np.allclose(turn_rate(lost.wheels), 0.0)  # flagEPuck unset: alpha_e = 0
    seen = observe(time=70.0, batch=30, blobs=[(0.003, 0.7, 0.5, 0.4, COLOUR_RED)])
    c.act(seen)
    again = c.act(observe(time=70.05, batch=30, step=1))
    # Only trial 0 saw a neighbour: the others still go straight, trial 0 turns at random.
    assert np.allclose(turn_rate(again.wheels)[1:], 0.0)
    flag = c.memory[..., 0]  # flagEPuck
    assert flag[0, 0] == 1 and not flag[1:].any()


def test_paper_text_wheel_equations_mirror_the_turn():
    blob = [(0.01, 0.0, 0.6, 0.2, COLOUR_GREEN)]
    code = controller().act(observe(blobs=blob))
    text = controller(wheel_equations="paper").act(observe(blobs=blob))
    assert turn_rate(code.wheels)[0, 0] == pytest.approx(-turn_rate(text.wheels)[0, 0])
