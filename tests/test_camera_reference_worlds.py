"""The reference camera draws issue #15's worlds: hand-computed cases.

Geometry (as in test_camera_cases): the viewing robot at the origin heading +x, its camera at
(0.034, 0, 0.028) looking along +x, image right = world -y, focal length
F = 64 / tan(22.5 deg) px. A point at depth s (along +x from the camera), lateral y and
height z projects to px = 64 - F y / s, py = 64 + F (z - 0.028) / s; a pixel (i, j) is
covered when its centre (i + 0.5, j + 0.5) lies inside the projection. V-REP's blob position
is the centre of the blob's bounding box plus half a pixel, its width and height the
bounding box's extents between pixel indices (a blob over columns 38..89 is 51 px wide).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmforage.arena import ArenaSpec, ObstacleSpec, RegionSpec
from swarmforage.sense.camera import (COLOUR_BLUE, COLOUR_GREEN, COLOUR_RED, CameraScene,
                                      CameraSpec, ReferenceCamera)
from swarmforage.sense.camera.appearance import PAPER_PALETTE, REGION_HEIGHT
from swarmforage.sense.camera.scenes import random_scene
from swarmforage.sense.camera.spec import OBSTACLE_SOURCE, REGION_SOURCE, WALL_SOURCE

RES = 128
F = 64 / math.tan(math.radians(22.5))
CAM_X, CAM_Z = 0.034, 0.028
RED, WHITE, BLUE = (1.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 1.0)
#: Palette: row 1 green (paper disk), 2 red, 3 blue.
PALETTE = np.array([(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), RED, BLUE])


def scene(disks=(), robots=(), item_colour=None, carried=None, **world):
    """One trial: robot 0 at the origin heading +x, extra robots ``(x, y, heading)``."""
    disks = np.asarray(disks, dtype=float).reshape(1, -1, 2)
    poses = np.array([[[0.0, 0.0, 0.0], *robots]], dtype=float)
    extra = {}
    if item_colour is not None:
        extra.update(item_colour=np.asarray(item_colour, dtype=np.int8).reshape(1, -1),
                     palette=PALETTE)
    if carried is not None:
        extra.update(carried=np.asarray(carried, dtype=np.int8).reshape(1, -1),
                     palette=PALETTE)
        extra.setdefault("item_colour", np.ones(disks.shape[:2], dtype=np.int8))
    return CameraScene(poses=poses, disks_xy=disks, collected=np.zeros(disks.shape[:2], bool),
                       disk_radius=0.05, disk_height=0.002, robot_radius=0.037,
                       **extra, **world)


def blobs(sc, n=0, spec=None):
    """Blobs of robot ``n`` (V-REP's order) as a dict of arrays."""
    return ReferenceCamera(spec).view_blobs(sc, 0, n)


def covered(lo: float, hi: float) -> list[int]:
    """Pixel indices whose centre lies in ``[lo, hi]`` [px]."""
    return [i for i in range(RES) if lo <= i + 0.5 <= hi]


def box_ahead(depth: float, y0: float, y1: float, colour, height: float = 0.1,
              length: float = 0.1) -> ObstacleSpec:
    """An axis-aligned box whose near face is ``depth`` ahead of the camera, over y0..y1."""
    return ObstacleSpec(kind="box", centre=(CAM_X + depth + length / 2, (y0 + y1) / 2),
                        size=(length, y1 - y0), height=height, colour=colour)


def test_red_box_face_ahead_spans_the_predicted_pixels():
    """Near face 0.3 m ahead, 0.1 m wide, 0.1 m tall: columns 64 -+ F 0.05 / 0.3 (38..89),
    rows from z = 0 to 0.1 (py 49.6..101.1: rows 50..100); the top and the side faces are
    out of sight (the camera is below the top and between the sides)."""
    d = 0.3
    b = blobs(scene(obstacles=(box_ahead(d, -0.05, 0.05, RED),)))
    cols = covered(64 - F * 0.05 / d, 64 + F * 0.05 / d)
    rows = covered(64 - F * CAM_Z / d, 64 + F * (0.1 - CAM_Z) / d)
    assert cols == list(range(38, 90)) and rows == list(range(50, 101))
    assert b["source"].tolist() == [OBSTACLE_SOURCE]
    assert b["colour"].tolist() == [COLOUR_RED]
    assert b["size"][0] * RES ** 2 == pytest.approx(len(cols) * len(rows))
    assert b["width"][0] * RES == pytest.approx(len(cols) - 1)
    assert b["height"][0] * RES == pytest.approx(len(rows) - 1)
    assert b["x"][0] == pytest.approx(0.5)
    assert b["y"][0] * RES == pytest.approx((rows[0] + rows[-1]) / 2 + 0.5)
    assert b["orientation"][0] == 0.0


def test_red_cylinder_ahead_spans_its_silhouette():
    """Radius 0.05 m, centre 0.3 m ahead: the tangent rays reach px = 64 -+ F r / sqrt(D^2 -
    r^2) (38..89); its foot, nearest point 0.25 m ahead, starts at py = 64 - F 0.028 / 0.25
    in the middle column."""
    D, r = 0.3, 0.05
    cyl = ObstacleSpec(kind="cylinder", centre=(CAM_X + D, 0.0), radius=r, height=0.1,
                       colour=RED)
    sc = scene(obstacles=(cyl,))
    b = blobs(sc)
    half = F * r / math.sqrt(D * D - r * r)
    cols = covered(64 - half, 64 + half)
    assert b["source"].tolist() == [OBSTACLE_SOURCE]
    assert b["width"][0] * RES == pytest.approx(len(cols) - 1)
    red = ReferenceCamera().filtered(sc, 0, 0)[..., 0] > 0
    assert np.nonzero(red.any(axis=0))[0].tolist() == cols
    foot = np.nonzero(red[:, 64])[0][0]
    assert foot == covered(64 - F * CAM_Z / (D - r), RES)[0]


def test_white_box_hides_a_disk_behind_it():
    disk = [[CAM_X + 0.35, 0.0]]
    assert blobs(scene(disk))["colour"].tolist() == [COLOUR_GREEN]
    assert blobs(scene(disk, obstacles=(box_ahead(0.15, -0.15, 0.15, WHITE),))) == {}


def test_white_box_over_one_side_hides_half_a_disk():
    """The box covers world y >= 0 (image left of the centre line px = 64): the disk's
    columns <= 63 are hidden, 64 and right stay (the image is symmetric about px = 64)."""
    disk = [[CAM_X + 0.35, 0.0]]
    full = blobs(scene(disk))
    half = blobs(scene(disk, obstacles=(box_ahead(0.15, 0.0, 0.3, WHITE),)))
    assert half["source"].tolist() == [0]
    assert half["size"][0] == pytest.approx(full["size"][0] / 2)
    green = ReferenceCamera().filtered(
        scene(disk, obstacles=(box_ahead(0.15, 0.0, 0.3, WHITE),)), 0, 0)[..., 1] > 0
    assert np.nonzero(green.any(axis=0))[0].min() == 64


def test_obstacle_hides_a_robot_and_a_robot_hides_an_obstacle():
    robot = (CAM_X + 0.4, 0.0, math.pi)  # facing the viewer: its LEDs are red blobs
    assert (blobs(scene(robots=[robot]))["source"] == -2).any()
    hidden = blobs(scene(robots=[robot], obstacles=(box_ahead(0.15, -0.2, 0.2, WHITE),)))
    assert hidden == {}
    behind = blobs(scene(robots=[(CAM_X + 0.15, 0.0, math.pi)],
                         obstacles=(box_ahead(0.4, -0.02, 0.02, RED, height=0.04),)))
    assert OBSTACLE_SOURCE not in behind["source"]


def test_blue_nest_region_is_one_blue_blob():
    """A blue disc of floor, radius 0.1 m, centre 0.4 m ahead, lying at REGION_HEIGHT: its
    near and far edges at py = 64 - F (0.028 - REGION_HEIGHT) / s for s = 0.3, 0.5."""
    nest = RegionSpec(name="nest", shape="circle", centre=(CAM_X + 0.4, 0.0), radius=0.1,
                      colour=BLUE)
    b = blobs(scene(regions=(nest,)))
    drop = CAM_Z - REGION_HEIGHT
    rows = covered(64 - F * drop / 0.3, 64 - F * drop / 0.5)
    assert b["colour"].tolist() == [COLOUR_BLUE]
    assert b["source"].tolist() == [REGION_SOURCE]
    assert b["height"][0] * RES == pytest.approx(len(rows) - 1)
    assert b["x"][0] == pytest.approx(0.5)
    # a disk lying on the nest covers it where it lies (the disk is higher): one blob of
    # both (V-REP's blobs do not split by colour), the region's outline, named by the nest
    on = blobs(scene([[CAM_X + 0.4, 0.0]], regions=(nest,)))
    assert on["source"].tolist() == [REGION_SOURCE] and on["n_sources"].tolist() == [2]
    assert on["size"][0] == pytest.approx(b["size"][0])


def test_rectangle_region_and_overlap_first_listed_shows():
    """Two regions lie in one plane: where they overlap, the one listed first shows."""
    rect = RegionSpec(shape="rectangle", centre=(CAM_X + 0.4, 0.0), size=(0.2, 0.4),
                      colour=BLUE)
    spot = RegionSpec(shape="circle", centre=(CAM_X + 0.4, 0.0), radius=0.05, colour=RED)
    alone = blobs(scene(regions=(rect,)))
    assert alone["colour"].tolist() == [COLOUR_BLUE] and alone["x"][0] == pytest.approx(0.5)
    under = blobs(scene(regions=(rect, spot)))  # the spot is hidden under the rectangle
    assert under["n_sources"].tolist() == [1] and under["source"].tolist() == [REGION_SOURCE]
    over = blobs(scene(regions=(spot, rect)))  # the spot shows, inside the rectangle's blob
    assert over["n_sources"].tolist() == [2] and over["source"].tolist() == [REGION_SOURCE - 1]
    for b in (under, over):
        assert b["size"][0] == pytest.approx(alone["size"][0])


def test_item_colours_come_from_the_palette():
    disk = [[CAM_X + 0.3, 0.0]]
    assert blobs(scene(disk, item_colour=[3]))["colour"].tolist() == [COLOUR_BLUE]
    assert blobs(scene(disk, item_colour=[2]))["colour"].tolist() == [COLOUR_RED]
    assert blobs(scene(disk, item_colour=[0])) == {}  # row 0: not drawn (carried, gone)
    # a hidden item does not hide the floor region under it
    nest = RegionSpec(centre=(CAM_X + 0.3, 0.0), radius=0.2, colour=BLUE)
    assert blobs(scene(disk, item_colour=[0], regions=(nest,)))["source"].tolist() == [
        REGION_SOURCE]


def test_robot_carrying_a_blue_item_shows_blue_facets():
    """Robot 1 0.3 m ahead, turned so that its cargo facet k = 0 (azimuth 22.5 deg) faces the
    camera: the facet's plane is 0.3 - 0.037 m ahead, the facet 0.02 m wide and from 0.028 to
    0.038 m high: columns 64 -+ F 0.01 / s, rows from py 64 to 64 + F 0.01 / s."""
    pose = (CAM_X + 0.3, 0.0, math.pi - math.radians(22.5))
    plain = blobs(scene(robots=[pose]))
    assert COLOUR_BLUE not in plain["colour"]
    b = blobs(scene(robots=[pose], carried=[0, 3]))
    blue = np.nonzero(b["colour"] == COLOUR_BLUE)[0]
    assert blue.size >= 1 and (b["source"][blue] == -2).all()
    k = blue[np.argmax(b["size"][blue])]
    s = 0.3 - 0.037
    cols = covered(64 - F * 0.01 / s, 64 + F * 0.01 / s)
    rows = covered(64.0, 64 + F * 0.01 / s)
    assert b["width"][k] * RES == pytest.approx(len(cols) - 1)
    assert b["height"][k] * RES == pytest.approx(len(rows) - 1)
    assert b["size"][k] * RES ** 2 == pytest.approx(len(cols) * len(rows))
    assert b["x"][k] == pytest.approx(0.5)
    assert b["y"][k] * RES == pytest.approx((rows[0] + rows[-1]) / 2 + 0.5)
    # the robot's red parts are unchanged by the cargo
    red = b["colour"] == COLOUR_RED
    assert sorted(b["size"][red]) == pytest.approx(sorted(plain["size"]))


def wall_rows(s: float, height: float = 0.2) -> list[int]:
    """Rows of a wall face ``s`` ahead, from the floor to ``height``."""
    return covered(64 - F * CAM_Z / s, 64 + F * (height - CAM_Z) / s)


@pytest.mark.parametrize("arena", [
    ArenaSpec(shape="square", side=1.0, wall_colour=RED),
    ArenaSpec(shape="rectangle", size=(1.0, 3.0), wall_colour=RED),
    ArenaSpec(shape="polygon", vertices=((0.5, -0.5), (0.5, 0.5), (-0.5, 0.8), (-0.7, -0.4)),
              wall_colour=RED),
])
def test_red_flat_wall_ahead(arena):
    """A wall face at x = 0.5: 0.466 m ahead of the camera in every column."""
    sc = scene(arena=arena)
    b = blobs(sc)
    assert b["source"].tolist() == [WALL_SOURCE] and b["colour"].tolist() == [COLOUR_RED]
    assert b["width"][0] * RES == pytest.approx(RES - 1)  # every column
    red = ReferenceCamera().filtered(sc, 0, 0)[..., 0] > 0
    assert np.nonzero(red[:, 64])[0].tolist() == wall_rows(0.5 - CAM_X)
    assert np.nonzero(red[:, 0])[0].tolist() == wall_rows(0.5 - CAM_X)


def test_red_circle_arena_wall_is_seen():
    """Radius 0.5 m: the middle column's ray (direction (1, -0.5 / F) per unit depth) meets
    the circle at depth s with |(0.034 + s, -0.5 s / F)| = 0.5."""
    sc = scene(arena=ArenaSpec(shape="circle", radius=0.5, wall_colour=RED))
    b = blobs(sc)
    assert b["source"].tolist() == [WALL_SOURCE] and b["colour"].tolist() == [COLOUR_RED]
    assert b["width"][0] * RES == pytest.approx(RES - 1)  # every column
    u = 0.5 / F  # column 64's lateral slope
    a, bq, c = 1 + u * u, 2 * CAM_X, CAM_X ** 2 - 0.25
    s = (-bq + math.sqrt(bq * bq - 4 * a * c)) / (2 * a)
    red = ReferenceCamera().filtered(sc, 0, 0)[..., 0] > 0
    assert np.nonzero(red[:, 64])[0].tolist() == wall_rows(s)


def test_wall_top_seen_from_above():
    """A camera 0.3 m high sees a 0.2 m wall's 0.05 m thick top ring beyond the face."""
    spec = CameraSpec(model="reference", height=0.3, tilt_deg=30.0)
    arena = ArenaSpec(shape="circle", radius=0.5, wall_colour=RED, wall_thickness=0.05)
    thin = ArenaSpec(shape="circle", radius=0.5, wall_colour=RED, wall_thickness=0.0)
    cam = ReferenceCamera(spec)
    thick_px = (cam.filtered(scene(arena=arena), 0, 0)[..., 0] > 0).sum()
    thin_px = (cam.filtered(scene(arena=thin), 0, 0)[..., 0] > 0).sum()
    assert thick_px > thin_px > 0


def test_paper_scenes_unchanged_by_white_walls_and_explicit_palette():
    """The paper's arena (white walls) and its palette given explicitly change no blob."""
    base = random_scene(seed=5, batch=3)
    walled = CameraScene(**{**base.__dict__, "arena": ArenaSpec()})
    rows = np.where(base.collected, 2, 1).astype(np.int8)
    coloured = CameraScene(**{**base.__dict__, "item_colour": rows, "palette": PAPER_PALETTE,
                              "carried": np.zeros(base.poses.shape[:2], np.int8)})
    cam = ReferenceCamera(CameraSpec(model="reference", max_blobs=64))
    ref = cam.observe(base)
    assert ref.valid.sum() > 20
    for other in (walled, coloured):
        obs = cam.observe(other)
        for field in ("valid", "size", "orientation", "x", "y", "width", "height", "colour",
                      "source", "count"):
            np.testing.assert_array_equal(getattr(obs, field), getattr(ref, field), field)


HIGH = CameraSpec(model="reference", height=0.3, tilt_deg=30.0)


def high_py(depth: float, z: float) -> float:
    """py of a point ``depth`` ahead of the camera (along +x) at height ``z``, seen by
    :data:`HIGH` (axis (cos t, 0, -sin t), up (sin t, 0, cos t))."""
    t = math.radians(HIGH.tilt_deg)
    dx, dz = depth, z - HIGH.height
    yc = dx * math.cos(t) - dz * math.sin(t)
    zc = dx * math.sin(t) + dz * math.cos(t)
    return 64 + F * zc / yc


def test_box_top_seen_from_above():
    """From 0.3 m up, tilted 30 deg down: a 0.05 m tall box's near face and top; its edges
    along y project to image rows, so the middle column is red from the near face's foot
    (0.3 m ahead, z = 0) to the top's far edge (0.4 m ahead, z = 0.05)."""
    sc = scene(obstacles=(box_ahead(0.3, -0.05, 0.05, RED, height=0.05, length=0.1),))
    red = ReferenceCamera(HIGH).filtered(sc, 0, 0)[..., 0] > 0
    rows = covered(high_py(0.3, 0.0), high_py(0.4, 0.05))
    assert np.nonzero(red[:, 64])[0].tolist() == rows
    assert high_py(0.4, 0.05) - high_py(0.3, 0.05) > 5  # the top is several rows deep


def test_cylinder_cap_seen_from_above():
    """As above for a cylinder of radius 0.05 m centred 0.35 m ahead: column 64's ray plane
    is 0.5 / F off the axis, which moves the cap's far edge by a fraction of a pixel."""
    cyl = ObstacleSpec(kind="cylinder", centre=(CAM_X + 0.35, 0.0), radius=0.05, height=0.05,
                       colour=RED)
    red = ReferenceCamera(HIGH).filtered(scene(obstacles=(cyl,)), 0, 0)[..., 0] > 0
    col = np.nonzero(red[:, 64])[0]
    assert col[0] == covered(high_py(0.3, 0.0), RES)[0]
    assert abs(col[-1] + 0.5 - high_py(0.4, 0.05)) <= 1.0
    assert high_py(0.4, 0.05) - high_py(0.3, 0.05) > 5
