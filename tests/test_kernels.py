"""The compiled kernels (numba) compute exactly what the numpy path computes, bit for bit.

The camera and the controller keep both paths: numpy is the reference and the fallback
(``SWARMFORAGE_NO_NUMBA=1``), numba the fast path; proximity, act and the neighbour search
are compiled only (their cases: test_proximity, test_physics, test_act_by_hand). These
tests run each case both ways in one process (``accel.use_numba``) and compare every
output array exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage import accel
from swarmforage.sense.camera import CameraScene, CameraSpec, FastCamera
from swarmforage.sense.camera.scenes import random_scene

from conftest import require_numba

require_numba()

BLOB_FIELDS = ("valid", "size", "orientation", "x", "y", "width", "height", "colour",
               "source", "count")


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


@pytest.mark.parametrize("spec", [
    CameraSpec(),
    CameraSpec(max_blobs=64),
    CameraSpec(robot_appearance="green", orientation_rule="paper"),
    CameraSpec(robot_appearance="invisible"),
    CameraSpec(tilt_deg=12.0, height=0.035),
], ids=["default", "64-slots", "green-paper", "invisible", "tilted"])
def test_fast_camera_kernel_is_bit_identical(spec):
    camera = FastCamera(spec)
    for seed in range(3):
        scene = random_scene(seed, batch=12, robots=5, disks=40, robot_spread=1.0,
                             disk_spread=1.45)
        ref, fast = both_paths(lambda: camera.observe(scene))
        for field in BLOB_FIELDS:
            assert np.array_equal(getattr(ref, field), getattr(fast, field)), field
        assert ref.count.sum() > 50  # the scenes are not empty


def test_fast_camera_kernel_crowded_and_single_robot_scenes():
    camera = FastCamera(CameraSpec())
    crowded = random_scene(5, batch=4, robots=12, disks=60, robot_spread=0.4,
                           disk_spread=0.8)
    lone = random_scene(6, batch=6, robots=1, disks=40, disk_spread=1.45)
    empty = CameraScene(poses=lone.poses, disks_xy=lone.disks_xy[:, :0],
                        collected=lone.collected[:, :0], disk_radius=0.05,
                        disk_height=0.002, robot_radius=0.037)
    for scene in (crowded, lone, empty):
        ref, fast = both_paths(lambda s=scene: camera.observe(s))
        for field in BLOB_FIELDS:
            assert np.array_equal(getattr(ref, field), getattr(fast, field)), field


def test_fast_camera_kernel_culls_exactly_in_a_large_arena():
    """Hundreds of robots and thousands of disks over 20 m: the kernel's grid culling
    (many cells) must drop only what the numpy path finds invisible."""
    rng = np.random.default_rng(11)
    grid = np.stack(np.meshgrid(np.arange(20), np.arange(15)), -1).reshape(-1, 2)
    xy = (grid - [9.5, 7]) * 1.0 + rng.uniform(-0.4, 0.4, grid.shape)
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))])[None]
    disks = rng.uniform(-10.0, 10.0, (1, 2500, 2))
    scene = CameraScene(poses=poses, disks_xy=disks, collected=rng.uniform(size=(1, 2500)) < 0.3,
                        disk_radius=0.05, disk_height=0.002, robot_radius=0.037)
    camera = FastCamera(CameraSpec())
    ref, fast = both_paths(lambda: camera.observe(scene))
    for field in BLOB_FIELDS:
        assert np.array_equal(getattr(ref, field), getattr(fast, field)), field
    assert (ref.source < 0).any() and ref.count.sum() > 1000


def _simulate(scenario, round_number, seeds, duration):
    from swarmforage import Simulation
    return Simulation(scenario, round_number, seeds).run(duration=duration)


@pytest.mark.parametrize("name, round_number, duration", [
    ("paper-5robots", 2, 12.0), ("paper-1robot", 1, 8.0), ("paper-5robots", 4, 64.0)])
def test_simulation_is_bit_identical_on_both_paths(name, round_number, duration):
    """Whole trials (camera, controller, the switch to aggregation at 60 s) give the same
    arrays with and without the camera's and the controller's kernels."""
    from swarmforage import load_scenario
    from swarmforage.checks import same_results
    scenario = load_scenario(name)
    ref, fast = both_paths(lambda: _simulate(scenario, round_number, [3, 4], duration))
    assert same_results(ref, fast) == []
    assert ref.counts[:, -1].sum() > 0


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
