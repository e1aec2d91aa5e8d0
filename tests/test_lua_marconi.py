"""The paper's DFSM written as a V-REP child script (lua/examples/marconi2019.lua) against
the Python controller (controllers/marconi.py, default options).

Exact: on the same observation, every branch that draws no random number gives the same
wheel speeds. Statistical: on the paper's scenes with the same trial seeds, the disks
collected agree round by round (the two controllers draw different random numbers).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from swarmforage import Simulation, epuck, load_scenario
from swarmforage.sense.camera.spec import COLOUR_GREEN, COLOUR_RED, BlobObservation
from swarmforage.controllers import ControllerContext, Observation, build_controller
from swarmforage.controllers.marconi import AGGREGATION, FORAGING, RANDOM, REBOUND
from swarmforage.lua import examples_folder
from swarmforage.rng import TrialRandom
from swarmforage.scenario import ControllerSpec

SCRIPT = examples_folder() / "marconi2019.lua"
LUA = ControllerSpec("vrep-lua", {"script": str(SCRIPT)})
NONE = 0.05

# Per robot: proximity readings {sensor (1-based): distance} and blobs
# (size, orientation, x, y, colour). Foraging phase (t <= 60 s), then aggregation.
FORAGING_CASES = [
    ({2: 0.02}, []),                                                    # Rebound
    ({}, [(0.01, 0.0, 0.7, 0.2, COLOUR_GREEN)]),                         # Foraging
    ({2: 0.03, 3: 0.01}, []),                                           # front: Vx = 0
    ({6: 0.035}, [(0.02, 0.0, 0.3, 0.1, COLOUR_GREEN)]),                 # obstacle wins
    ({}, [(0.001, 0.0, 0.2, 0.3, COLOUR_GREEN), (0.02, 0.4, 0.6, 0.25, COLOUR_RED),
          (0.005, 0.0, 0.55, 0.1, COLOUR_GREEN)]),                      # biggest green
]
AGGREGATION_CASES = [
    ({5: 0.02}, []),                                                    # Rebound (paper)
    ({}, [(0.01, 0.3, 0.4, 0.3, COLOUR_RED)]),                           # Aggregation
    ({}, [(0.004, -0.2, 0.8, 0.2, COLOUR_RED), (0.03, 0.0, 0.4, 0.1, COLOUR_GREEN),
          (0.009, 0.5, 0.35, 0.25, COLOUR_RED)]),                        # biggest e-puck
    ({1: 0.01}, [(0.01, 0.3, 0.6, 0.3, COLOUR_RED)]),                    # obstacle wins
    ({4: 0.012}, [(0.02, 0.1, 0.45, 0.3, COLOUR_RED)]),                  # front: Vx = 0
]


def observation(time: float, robots: list) -> Observation:
    """One trial whose robots see exactly ``robots``, plus one robot that sees nothing."""
    n = len(robots) + 1
    proximity = np.full((1, n, 8), NONE)
    blobs = BlobObservation.empty(1, n, 16)
    for i, (readings, seen) in enumerate(robots):
        for sensor, distance in readings.items():
            proximity[0, i, sensor - 1] = distance
        for k, (size, orientation, x, y, colour) in enumerate(seen):
            blobs.valid[0, i, k] = True
            blobs.size[0, i, k], blobs.orientation[0, i, k] = size, orientation
            blobs.x[0, i, k], blobs.y[0, i, k] = x, y
            blobs.width[0, i, k] = blobs.height[0, i, k] = 0.02
            blobs.colour[0, i, k] = colour
        blobs.count[0, i] = len(seen)
    step = round(time / 0.05)
    return Observation(time=time, step=step, proximity=proximity, no_detection=NONE,
                       blobs=blobs, wheels=np.zeros((1, n, 2)))


def test_same_observation_same_wheels_in_every_deterministic_branch():
    context = ControllerContext(batch=1, robots=len(FORAGING_CASES) + 1, dt=0.05,
                                rng=TrialRandom(np.array([7], dtype=np.uint64)),
                                no_detection=NONE)
    python = build_controller(ControllerSpec(), context)
    lua = build_controller(LUA, context)
    random_turns = epuck.wheel_speeds(np.full(3, epuck.MAX_LINEAR_SPEED),
                                      -np.pi / 2 * np.array([-1.0, 0.0, 1.0]) / 0.2)
    for time, robots in ((1.0, FORAGING_CASES), (61.0, AGGREGATION_CASES)):
        obs = observation(time, robots)
        expected, got = python.act(obs).wheels[0], lua.act(obs).wheels[0]
        np.testing.assert_allclose(got[:-1], expected[:-1], rtol=1e-12, atol=1e-12)
        # The robot that sees nothing turns at random: one of eq. 5's three moves.
        assert np.isclose(random_turns, got[-1]).all(axis=1).any(), (time, got[-1])


def decisions_agree(scenario, round_number: int, trials: int, start: float,
                    duration: float) -> np.ndarray:
    """Drive a run with the Lua script and give the Python controller the same observation
    at every step; assert they command the same wheels whenever the Python controller draws
    no random number (not Random, no front stop). Returns how many decisions were compared
    in each of the Python controller's states."""
    sim = Simulation(scenario.replace(controller=LUA), round_number, list(range(trials)))
    python = build_controller(ControllerSpec(), sim.controller.context)
    sim.state.step = round(start / sim.dt)  # e.g. start in the aggregation phase
    compared = np.zeros(len(python.state_names), dtype=int)
    for _ in range(round(duration / sim.dt)):
        obs = sim.sense()
        expected, got = python.act(obs), sim.controller.act(obs)
        deterministic = (expected.state != RANDOM) & ~(obs.proximity[..., 1:5] < 0.015).any(-1)
        np.testing.assert_allclose(got.wheels[deterministic], expected.wheels[deterministic],
                                   rtol=1e-12, atol=1e-12)
        compared += np.bincount(expected.state[deterministic], minlength=compared.size)
        sim.act(got.wheels)  # the Lua scripts drive
        sim.state.step += 1
    return compared


@pytest.mark.parametrize("name, round_number, trials, start, duration, states", [
    ("paper-1robot", 1, 10, 0.0, 20.0, (FORAGING,)),
    ("paper-5robots", 2, 4, 0.0, 10.0, (FORAGING, REBOUND)),
    ("paper-5robots", 2, 4, 60.0, 10.0, (AGGREGATION, REBOUND)),  # robots start close
])
def test_every_non_random_decision_matches_on_the_paper_scenes(name, round_number, trials,
                                                                start, duration, states):
    compared = decisions_agree(load_scenario(name), round_number, trials, start, duration)
    assert (compared[list(states)] > 20).all()


@pytest.mark.parametrize("name, duration", [("paper-1robot", 30.0), ("paper-5robots", 15.0)])
def test_lua_dfsm_collects_like_the_python_controller(name, duration):
    """The paper's 4 rounds with 20 trials each, same trial seeds (the two controllers draw
    different random numbers), shortened to keep the test quick: in every round the means
    differ by at most the pooled standard deviation (two identical controllers miss that
    with probability about 0.2 % per round at 20 trials), and a Mann-Whitney test over all
    trials does not reject equality at 1 %."""
    scenario = load_scenario(f"{name}-text")  # marconi2019.lua's switches are the text's
    scenario = scenario.replace(run=dataclasses.replace(scenario.run, trials=20))
    lua = scenario.replace(controller=LUA)
    python_all, lua_all = [], []
    for round_number in scenario.round_numbers:
        a = Simulation(scenario, round_number).run(duration).counts[:, -1].astype(float)
        b = Simulation(lua, round_number).run(duration).counts[:, -1].astype(float)
        pooled_std = np.sqrt((a.var(ddof=1) + b.var(ddof=1)) / 2)
        assert abs(b.mean() - a.mean()) <= pooled_std, (round_number, a, b)
        python_all.extend(a)
        lua_all.extend(b)
    assert stats.mannwhitneyu(python_all, lua_all).pvalue > 0.01
