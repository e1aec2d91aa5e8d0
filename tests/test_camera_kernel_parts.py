"""The fast camera's compiled stages against each other and against plain Python: grid
culling drops nothing visible, the runs it reports are the pixels its blobs count, and
with numba's JIT switched off (``NUMBA_DISABLE_JIT=1``: every kernel runs as Python) it
gives the same blobs. Agreement with V-REP's rules is ``test_camera_agreement`` and
``test_camera_vrep_rules``."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from swarmforage.sense.camera import CameraScene, CameraSpec, FastCamera
from swarmforage.sense.camera.fast import CameraInputs, driver
from swarmforage.sense.camera.scenes import random_scene

BLOB_FIELDS = ("valid", "size", "orientation", "x", "y", "width", "height", "colour",
               "source", "count")


def _observe(scene: CameraScene, cam: CameraInputs, slots: int) -> tuple[np.ndarray, ...]:
    """``driver.observe`` on one thread with the inputs ``cam``: the blob arrays."""
    poses = np.ascontiguousarray(scene.poses, dtype=np.float64)
    shape = (*poses.shape[:2], slots)
    out = (np.zeros((6, *shape)), np.zeros(shape, np.int8),
           np.full(shape, np.iinfo(np.int32).min, np.int32), np.zeros(shape, np.bool_),
           np.zeros(shape[:2], np.int32))
    items = np.where(scene.collected, 2, 1).astype(np.int8)  # the paper's palette rows
    driver.observe(poses, np.ascontiguousarray(scene.disks_xy, dtype=np.float64), items,
                   np.zeros(poses.shape[:2], np.int8), np.zeros((*poses.shape[:2], 3)), cam,
                   out, 1)
    return out


def test_grid_culling_drops_only_what_no_view_sees():
    """Hundreds of robots and thousands of disks over 20 m: the culling grids (many
    cells) give exactly the blobs of a single cell, where every view scans every disk
    and robot (cells far larger than the arena)."""
    rng = np.random.default_rng(11)
    grid = np.stack(np.meshgrid(np.arange(20), np.arange(15)), -1).reshape(-1, 2)
    xy = (grid - [9.5, 7]) * 1.0 + rng.uniform(-0.4, 0.4, grid.shape)
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, len(xy))])[None]
    disks = rng.uniform(-10.0, 10.0, (1, 2500, 2))
    scene = CameraScene(poses=poses, disks_xy=disks, collected=rng.uniform(size=(1, 2500)) < 0.3,
                        disk_radius=0.05, disk_height=0.002, robot_radius=0.037)
    cam = FastCamera(CameraSpec()).kernel_inputs(0.05, 0.002, 0.037)
    assert 2 * 10.0 / cam.params.disk_cell[0] > 20  # the grids have many cells
    one_cell = cam._replace(params=cam.params.copy())
    one_cell.params.disk_cell[0] = one_cell.params.robot_cell[0] = 1e9
    grids, whole = _observe(scene, cam, 16), _observe(scene, one_cell, 16)
    for got, want in zip(grids, whole):
        assert np.array_equal(got, want)
    _, _, source, _, count = grids
    assert (source < 0).any() and count.sum() > 1000


def test_runs_are_the_pixels_of_the_blobs():
    """Every view's run lengths add up to its blobs' pixel counts (all slots kept), and
    without occlusion there are at least as many pixels of every disk."""
    camera = FastCamera(CameraSpec(max_blobs=256))
    scene = random_scene(5, batch=4, robots=12, disks=60, robot_spread=0.4, disk_spread=0.8)
    obs = camera.observe(scene)
    runs = camera.runs(scene)
    views = scene.poses.shape[0] * scene.poses.shape[1]
    pixels = np.bincount(runs.view, weights=runs.c1 - runs.c0 + 1, minlength=views)
    assert (obs.count < 256).all() and pixels.sum() > 1000
    res = camera.spec.resolution
    assert np.array_equal(pixels, np.rint(obs.size.sum(-1) * res * res).reshape(-1))
    open_runs = camera.runs(scene, occlude=False)
    for r in (runs, open_runs):
        assert ((0 <= r.c0) & (r.c0 <= r.c1) & (r.c1 < res) & (0 <= r.row) & (r.row < res)).all()
    disk = runs.item >= 0
    hidden = np.zeros((views, 60))
    np.add.at(hidden, (open_runs.view[open_runs.item >= 0], open_runs.item[open_runs.item >= 0]),
              (open_runs.c1 - open_runs.c0 + 1)[open_runs.item >= 0])
    np.subtract.at(hidden, (runs.view[disk], runs.item[disk]), (runs.c1 - runs.c0 + 1)[disk])
    assert (hidden >= 0).all() and (hidden > 0).any()


_PYTHON_RUN = """
import sys
import numpy as np
from swarmforage.sense.camera import CameraSpec, FastCamera
from swarmforage.sense.camera.scenes import random_scene
obs = FastCamera(CameraSpec(max_blobs=32)).observe(random_scene(3, batch=1, robots=3, disks=8,
                                                                robot_spread=0.3, disk_spread=0.5))
np.savez(sys.argv[1], **{f: getattr(obs, f) for f in sys.argv[2:]})
"""


def test_kernels_run_as_python(tmp_path):
    """With ``NUMBA_DISABLE_JIT=1`` (numba runs every kernel as Python, e.g. to debug
    one) the camera gives the compiled camera's blobs, bit for bit."""
    path = tmp_path / "python.npz"
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    subprocess.run([sys.executable, "-c", _PYTHON_RUN, str(path), *BLOB_FIELDS], env=env,
                   check=True, timeout=600)
    python = np.load(path)
    scene = random_scene(3, batch=1, robots=3, disks=8, robot_spread=0.3, disk_spread=0.5)
    obs = FastCamera(CameraSpec(max_blobs=32)).observe(scene)
    assert obs.count.sum() > 5 and (obs.source < 0).any()
    for field in BLOB_FIELDS:
        assert np.array_equal(python[field], getattr(obs, field)), field


def test_culling_visits_every_cell_a_kept_point_can_be_in():
    """The culling visits only the grid cells under its wedge's bounding box: it keeps
    exactly the points that testing every point keeps, over random views, cell sizes and
    points beyond the grid's square (robots that left it since it was built land in its
    border cells)."""
    from swarmforage.sense.camera.fast import culling
    rng = np.random.default_rng(5)
    for trial in range(300):
        xy = rng.uniform(-12.0, 12.0, (1, 400, 2))
        half = rng.choice([4.0, 9.0, 12.0])  # points outside |x|, |y| <= half: border cells
        cells = int(rng.integers(1, 40))
        start, index = culling._build_grid(xy, half, cells)
        ox, oy = rng.uniform(-11.0, 11.0, 2)
        th = rng.uniform(-np.pi, np.pi)
        fx, fy, rx, ry = np.cos(th), np.sin(th), np.sin(th), -np.cos(th)
        extent, reach_to, tan_w = rng.uniform(0.0, 0.3), rng.uniform(0.5, 6.0), 0.4142
        out = np.empty(400, np.int64)
        n = culling.candidates(out, 0, xy, start, index, cells, half, ox, oy, fx, fy, rx,
                               ry, extent, reach_to, tan_w)
        all_out = np.empty(400, np.int64)  # one cell: every point tested
        m = culling.candidates(all_out, 0, xy, np.array([0, 400]), np.arange(400), 1, 1e9,
                               ox, oy, fx, fy, rx, ry, extent, reach_to, tan_w)
        assert n == m and np.array_equal(out[:n], all_out[:m]), trial
    assert m > 0
