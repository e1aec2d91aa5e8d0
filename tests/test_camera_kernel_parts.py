"""The compiled camera kernel against the numpy path on many more views than
``test_kernels``: crowds of 5-20 robots close together (robot parts, occlusion, merged
blobs), tilted and raised cameras, distant and border-cut blobs. Rare ties (in the
rectangle search, in the culling) only show on many views; every output array must be
bit-identical."""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage import accel
from swarmforage.sense.camera import CameraSpec, FastCamera
from swarmforage.sense.camera.scenes import random_scene

from conftest import require_numba

require_numba()

BLOB_FIELDS = ("valid", "size", "orientation", "x", "y", "width", "height", "colour",
               "source", "count")


def _assert_same_on_seeds(camera: FastCamera, seeds, **scene) -> int:
    """:func:`_assert_same` on ``random_scene(seed, **scene)`` for every seed; blobs seen."""
    return sum(_assert_same(camera, random_scene(seed, **scene)) for seed in seeds)


def _assert_same(camera: FastCamera, scene) -> int:
    """Both paths on ``scene``; returns the number of blobs seen."""
    previous = accel.use_numba(False)
    try:
        ref = camera.observe(scene)
        accel.use_numba(True)
        fast = camera.observe(scene)
    finally:
        accel.use_numba(previous)
    for field in BLOB_FIELDS:
        assert np.array_equal(getattr(ref, field), getattr(fast, field)), field
    return int(ref.count.sum())


@pytest.mark.parametrize("robots, robot_spread, disk_spread", [
    (5, 1.0, 1.45), (5, 0.3, 0.6), (10, 0.4, 1.0), (20, 0.5, 0.8)])
def test_crowds_are_bit_identical(robots, robot_spread, disk_spread):
    """About 3,500 views: robots close together see many parts of each other."""
    camera = FastCamera(CameraSpec(max_blobs=64))
    blobs = _assert_same_on_seeds(camera, range(100, 104), batch=220 // robots,
                                  robots=robots, disks=60, robot_spread=robot_spread,
                                  disk_spread=disk_spread)
    assert blobs > 1000


@pytest.mark.parametrize("spec", [
    CameraSpec(tilt_deg=25.0, height=0.06),
    CameraSpec(tilt_deg=-15.0),
    CameraSpec(tilt_deg=45.0, height=0.2, max_blobs=64),
    CameraSpec(resolution=40),
], ids=["tilted-down", "tilted-up", "steep", "low-res"])
def test_other_cameras_are_bit_identical(spec):
    """Tilted, raised and coarse cameras: other row geometry, more border-cut blobs."""
    camera = FastCamera(spec)
    blobs = _assert_same_on_seeds(camera, range(200, 203), batch=30, robots=8, disks=50,
                                  robot_spread=0.4, disk_spread=0.7)
    assert blobs > 300


def test_paper_rule_crowds_are_bit_identical():
    """The paper's orientation rule keeps the orientation of every blob with robot pixels,
    also where a disk is its dominant source (a robot in front of a disk): the kernel
    tracks robot pixels apart from the source (``_blobs``), which this checks."""
    camera = FastCamera(CameraSpec(max_blobs=64, orientation_rule="paper"))
    blobs = _assert_same_on_seeds(camera, range(300, 302), batch=22, robots=10, disks=60,
                                  robot_spread=0.4, disk_spread=1.0)
    assert blobs > 300
