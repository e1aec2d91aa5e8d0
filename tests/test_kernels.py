"""The compiled kernels (numba) compute exactly what the numpy path computes, bit for bit.

Both paths stay in the package: numpy is the reference and the fallback without numba
(``SWARMFORAGE_NO_NUMBA=1``), numba the fast path. These tests run each case both ways in
one process (``accel.use_numba``) and compare every output array exactly. The camera has
one implementation only (``sense.camera.fast``, compiled): both paths share it.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage import accel

from conftest import require_numba

require_numba()

def both_paths(run):
    """``run()`` with numpy, then with numba; the setting is restored afterwards."""
    previous = accel.use_numba(False)
    try:
        reference = run()
        accel.use_numba(True)
        return reference, run()
    finally:
        accel.use_numba(previous)


def test_numba_sin_cos_are_numpys():
    """The kernels rely on numba's math.sin / math.cos giving numpy's float64 bits."""
    import numba

    @numba.njit
    def sin_cos(x):
        out = np.empty((2, x.size))
        for i in range(x.size):
            out[0, i], out[1, i] = np.sin(x[i]), np.cos(x[i])
        return out

    x = np.random.default_rng(0).uniform(-50.0, 50.0, 200_000)
    got = sin_cos(x)
    assert np.array_equal(got[0], np.sin(x)) and np.array_equal(got[1], np.cos(x))


def _simulate(scenario, round_number, seeds, duration):
    from swarmforage import Simulation
    return Simulation(scenario, round_number, seeds).run(duration=duration)


@pytest.mark.parametrize("name, round_number, duration", [
    ("paper-5robots", 2, 12.0), ("paper-1robot", 1, 8.0), ("paper-5robots", 4, 64.0)])
def test_simulation_is_bit_identical_on_both_paths(name, round_number, duration):
    """Whole trials (camera, physics, contacts, collection, the switch to aggregation at
    60 s) give the same arrays with and without the kernels."""
    from swarmforage import load_scenario
    from swarmforage.checks import same_results
    scenario = load_scenario(name)
    ref, fast = both_paths(lambda: _simulate(scenario, round_number, [3, 4], duration))
    assert same_results(ref, fast) == []
    assert ref.counts[:, -1].sum() > 0


@pytest.mark.parametrize("motor", ["lag", "limited"])
def test_motor_models_and_substeps_are_bit_identical(motor):
    from swarmforage import load_scenario
    from swarmforage.checks import same_results
    from swarmforage.scenario import PhysicsSpec
    scenario = load_scenario("paper-5robots").replace(
        physics=PhysicsSpec(motor=motor, substeps=3))
    ref, fast = both_paths(lambda: _simulate(scenario, 1, [5], 6.0))
    assert same_results(ref, fast) == []


def test_large_swarm_contacts_and_collection_are_bit_identical():
    """Cell lists on both paths (over 64 robots, over 4096 robot x disk pairs), crowded."""
    from swarmforage.checks import same_results
    from swarmforage.scenario import scenario_from_dict
    scenario = scenario_from_dict({
        "name": "crowd", "arena": {"side": 3.0},
        "disks": {"count": 300, "seed": 2, "radius": 0.03},
        "robots": {"count": 150, "seed": 3, "random_rounds": 1},
        "controller": {"name": "braitenberg"}})
    ref, fast = both_paths(lambda: _simulate(scenario, 1, [1], 1.0))
    assert same_results(ref, fast) == []
    assert ref.counts[0, -1] > 0


def test_controller_variants_are_bit_identical():
    """The appendix-code variants of every marconi2019 option, across the 60 s switch."""
    from swarmforage import load_scenario
    from swarmforage.checks import same_results
    base = load_scenario("paper-5robots")
    options = {"random_turn": "code", "aggregation_rebound": "code", "epuck_memory": "code",
               "wheel_equations": "paper", "switch_time": 2.0}
    scenario = base.replace(controller=type(base.controller)("marconi2019", options))
    ref, fast = both_paths(lambda: _simulate(scenario, 1, [7, 8], 5.0))
    assert same_results(ref, fast) == []


@pytest.mark.parametrize("noise, layout, robots", [(0.0, "vrep", 30), (0.002, "epuck", 100)])
def test_proximity_kernel_is_bit_identical(noise, layout, robots):
    """Crowded random poses near walls and each other (dense and cell-list pairs)."""
    from swarmforage.sense.proximity import read_proximity
    from swarmforage.rng import TrialRandom
    from swarmforage.scenario import ProximitySpec
    rng = np.random.default_rng(robots)
    poses = np.concatenate([rng.uniform(-0.6, 0.6, (3, robots, 2)),
                            rng.uniform(-np.pi, np.pi, (3, robots, 1))], axis=-1)
    spec = ProximitySpec(noise_std=noise, layout=layout)
    ref, fast = both_paths(lambda: read_proximity(poses, spec, 0.64, 0.037,
                                                  TrialRandom(np.arange(3)), 9))
    assert np.array_equal(ref, fast)
    assert (ref < spec.range).sum() > 50
