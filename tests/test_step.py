"""One step order, two loops: the compiled many-steps loop gives exactly what the Python
step gives, and ``step(action)`` with the controller's own action is the controller-driven
step.

``Simulation.run`` takes many steps per compiled call for a compiled controller
(``step.run_trial``); these tests drive the same trials one ``step(action)`` at a time
with the controller's decision (``step.Stepper.step``, every stage over the batch) and
compare every array of the results bit for bit, across the options the kernels read.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from swarmforage import Simulation, accel, load_scenario, step
from swarmforage.checks import same_results
from swarmforage.recording import RecordSpec
from swarmforage.scenario import PhysicsSpec, ProximitySpec, scenario_from_dict
from swarmforage.timing import StageTimer

from conftest import skip_or_fail


def by_actions(scenario, rounds, seeds, duration, record=None):
    """The trials driven one ``step(action)`` at a time with the controller's actions."""
    sim = Simulation(scenario, rounds, seeds, record=record)
    for _ in range(round(duration / scenario.physics.dt)):
        sim.step(sim.controller.act(sim.observation))
    return sim.result()


def stepwise_and_compiled(scenario, rounds, seeds, duration, record=None):
    """The same trials by actions and by the compiled loop."""
    stepwise = by_actions(scenario, rounds, seeds, duration, record)
    sim = Simulation(scenario, rounds, seeds, record=record)
    steps = []
    compiled = sim.run(duration, progress=steps.append)
    assert sum(steps) == round(duration / scenario.physics.dt)
    return stepwise, compiled


def test_paper_scene_across_the_switch_to_aggregation():
    scenario = load_scenario("paper-5robots")
    ref, got = stepwise_and_compiled(scenario, [1, 3, 4], [11, 12, 13], 64.0)
    assert same_results(ref, got) == []
    assert set(np.unique(got.final_state)) <= {2, 3, 4}  # aggregating by then
    assert got.counts[:, -1].min() > 5


def test_noise_motor_lag_and_controller_variants(monkeypatch):
    base = load_scenario("paper-5robots")
    options = {"random_turn": "code", "aggregation_rebound": "code", "epuck_memory": "code",
               "wheel_equations": "paper", "switch_time": 3.0}
    scenario = base.replace(
        physics=PhysicsSpec(motor="lag", substeps=2),
        proximity=ProximitySpec(noise_std=0.003),
        controller=type(base.controller)("marconi2019", options))
    monkeypatch.setattr(step, "NOISE_FLOATS", 2 * 5 * 8 * 7)  # calls of 7 steps
    ref, got = stepwise_and_compiled(scenario, 2, [5, 6], 6.0)
    assert same_results(ref, got) == []


def test_crowd_uses_cell_lists_and_camera_grids():
    """150 robots and 300 disks: cell lists in proximity and contacts, grids in the camera."""
    scenario = scenario_from_dict({
        "name": "crowd", "arena": {"side": 3.0},
        "disks": {"count": 300, "seed": 2, "radius": 0.03},
        "robots": {"count": 150, "seed": 3, "random_rounds": 1}})
    ref, got = stepwise_and_compiled(scenario, 1, [1, 2], 2.0)
    assert same_results(ref, got) == []
    assert got.counts[:, -1].min() > 0


def test_one_large_trial_with_its_robots_on_threads(monkeypatch):
    """The loop that spreads each step's robots over threads (lowered threshold)."""
    import numba
    if numba.get_num_threads() < 2:
        skip_or_fail("needs two numba threads (NUMBA_NUM_THREADS >= 2)")
    from swarmforage.sense.camera.fast import driver
    monkeypatch.setattr(driver, "PARALLEL_VIEWS", 100)
    assert step._pick_loop(1, 150).func is step.run_robots_parallel
    scenario = scenario_from_dict({
        "name": "crowd", "arena": {"side": 3.0},
        "disks": {"count": 300, "seed": 2, "radius": 0.03},
        "robots": {"count": 150, "seed": 3, "random_rounds": 1},
        "proximity": {"noise_std": 0.002}})
    ref, got = stepwise_and_compiled(scenario, 1, [4], 2.0)
    assert same_results(ref, got) == []


def test_threads_do_not_change_a_trial(monkeypatch):
    scenario = load_scenario("paper-5robots")
    seeds = list(range(6))
    accel.use_parallel(False)
    try:
        serial = Simulation(scenario, 1, seeds).run(8.0)
    finally:
        accel.use_parallel(True)
    alone = Simulation(scenario, 1, seeds[4:5]).run(8.0)
    together = Simulation(scenario, 1, seeds).run(8.0)
    assert same_results(serial, together) == []
    assert np.array_equal(alone.final_poses[0], together.final_poses[4])


def test_recordings_are_the_step_paths(monkeypatch):
    """Recorded trials and steps (every 3rd, chunks not multiples of 3), field by field."""
    scenario = load_scenario("paper-5robots")
    spec = RecordSpec(trials=(0, 2), every=3)
    monkeypatch.setattr(step, "CHUNK_STEPS", 50)
    ref, got = stepwise_and_compiled(scenario, 1, [1, 2, 3], 12.0, record=spec)
    assert same_results(ref, got) == []
    a, b = ref.recording, got.recording
    assert np.array_equal(a.times, b.times) and a.times.size == 80
    for name in ("poses", "wheels", "state", "proximity", "seeds", "collected_step"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.blobs.keys() == b.blobs.keys()
    for name in a.blobs:
        assert a.blobs[name].dtype == b.blobs[name].dtype, name
        assert np.array_equal(a.blobs[name], b.blobs[name]), name
    assert a.meta == b.meta and b.blobs["valid"].any()


def test_controller_driven_step_is_the_compiled_step_and_the_timed_one():
    """``step()`` of a compiled controller runs the compiled loop one step at a time; with a
    stage timer every stage runs from Python: the same bits either way."""
    scenario = load_scenario("paper-5robots")
    plain, timed = Simulation(scenario, 2, [7, 8]), Simulation(scenario, 2, [7, 8])
    timed.timer = StageTimer()
    for _ in range(30):
        a, b = plain.step(), timed.step()
    assert np.array_equal(a.proximity, b.proximity)
    assert same_results(plain.result(), timed.result()) == []
    assert all(seconds > 0 for seconds in timed.timer.per_step().values())


def test_what_is_not_compiled_takes_the_python_step():
    scenario = load_scenario("paper-5robots")
    assert step.runs_compiled(scenario)
    other = scenario.replace(controller=type(scenario.controller)("braitenberg", {}))
    assert not step.runs_compiled(other)
    assert not step.runs_compiled(scenario.replace(physics=PhysicsSpec(contacts="rigid")))


def test_truncated_at_the_trials_duration():
    base = load_scenario("paper-1robot")
    scenario = base.replace(run=dataclasses.replace(base.run, duration=0.2))
    sim = Simulation(scenario, 1, [1])
    seen = []
    while not sim.truncated:
        seen.append(sim.step().proximity.copy())
    assert len(seen) == 4 and sim.time == pytest.approx(0.2)


def test_kernel_cache_is_keyed_by_every_kernel_source(tmp_path):
    """A change to any kernel file (not only the caller's) gives a new cache directory."""
    from swarmforage.accel import kernel_sources_digest
    (tmp_path / "sense" / "camera").mkdir(parents=True)
    (tmp_path / "sense" / "camera" / "segments.py").write_text("A = 1\n")
    (tmp_path / "step.py").write_text("B = 1\n")
    (tmp_path / "cli.py").write_text("C = 1\n")
    first = kernel_sources_digest(tmp_path)
    (tmp_path / "cli.py").write_text("C = 2\n")
    assert kernel_sources_digest(tmp_path) == first
    (tmp_path / "sense" / "camera" / "segments.py").write_text("A = 2\n")
    assert kernel_sources_digest(tmp_path) != first
    import numba
    package = Path(step.__file__).parent
    assert numba.config.CACHE_DIR.endswith(kernel_sources_digest(package))


def test_reset_gives_the_first_observation_and_a_seed_makes_the_trials():
    """``reset(seed=int)`` derives the batch's seeds as a study does (the same int, the
    same trials); ``reset(seed=[...])`` takes them; either returns t = 0's observation."""
    scenario = load_scenario("paper-5robots")
    sim = Simulation(scenario, 1, [1, 2])
    first = sim.reset(seed=7)
    assert sim.time == 0.0 and first.step == 0 and first.proximity.shape == (2, 5, 8)
    seeds = sim.seeds.copy()
    for _ in range(5):
        sim.step()
    again = sim.reset(seed=7)
    assert np.array_equal(sim.seeds, seeds) and not np.array_equal(seeds, [1, 2])
    assert np.array_equal(again.proximity, first.proximity) and sim.time == 0.0
    sim.reset(seed=[1, 2])
    assert sim.seeds.tolist() == [1, 2]
    a = Simulation(scenario, 1, seeds).run(3.0)
    sim.reset(seed=7)
    assert same_results(a, sim.run(3.0)) == []


def test_carry_respawn_and_nests_agree_with_the_python_step():
    """Carried items, deliveries in two nests, touch and carry respawns, layouts per trial:
    every array and every item event bit for bit."""
    scenario = scenario_from_dict({
        "name": "items-agreement", "arena": {"side": 1.8},
        "regions": [{"name": "nest", "shape": "circle", "centre": [0.0, 0.0], "radius": 0.4},
                    {"name": "corner", "shape": "rectangle", "centre": [-0.6, 0.6],
                     "size": [0.5, 0.5]}],
        "items": [{"name": "food", "count": 12, "mode": "carry", "layout": "trial",
                   "respawn_delay": 1.0},
                  {"name": "crumbs", "count": 8, "layout": "round", "respawn_delay": 0.5,
                   "colour": [0.0, 0.0, 1.0]}],
        "robots": {"count": 5, "layout": "trial", "capacity": 2},
        "run": {"duration": 20.0, "trials": 3}})
    ref, got = stepwise_and_compiled(scenario, [1, 2, 1], [21, 22, 23], 20.0,
                                     record=RecordSpec(trials=(0, 2), every=3))
    assert same_results(ref, got) == []
    assert got.delivered[:, -1].sum() > 0 and got.counts[:, -1].sum() > 0
    assert (got.events.kind == 4).any()  # some respawned
    for name in ("item_xy", "item_colour", "poses"):
        np.testing.assert_array_equal(getattr(ref.recording, name),
                                      getattr(got.recording, name))



def test_reset_senses_by_the_loops_kernels_as_the_python_step_senses():
    """A batch the compiled loop runs is sensed at reset by the loop's own sensing
    (``step.sense_trials``); sensing it again on the step-by-step path gives the same bits,
    with proximity noise too."""
    base = load_scenario("paper-5robots")
    for scenario in (base, base.replace(proximity=ProximitySpec(noise_std=0.003))):
        sim = Simulation(scenario, 2, [3, 4])
        assert sim._compiled_run()
        first = sim.observation.record
        again = sim.sense().record
        for field in first._fields:
            assert np.array_equal(getattr(first, field), getattr(again, field)), field
