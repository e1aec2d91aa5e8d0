"""The fast camera in the worlds of issue #15, on hand-built scenes whose answers follow from
the pinhole model: obstacles (blobs when saturated, opaque always), saturated arena walls,
floor regions, item colours from the palette and carried cargo."""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage.arena import ArenaSpec, ObstacleSpec, RegionSpec
from swarmforage.sense.camera import CameraScene, CameraSpec, FastCamera
from swarmforage.sense.camera.appearance import REGION_HEIGHT
from swarmforage.sense.camera.spec import (COLOUR_BLUE, COLOUR_RED,
                                           OBSTACLE_SOURCE, REGION_SOURCE, WALL_SOURCE)

SPEC = CameraSpec()
DISK_R, DISK_H, ROBOT_R = 0.05, 0.002, 0.037
RED, WHITE, BLUE = (1.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.0, 0.0, 1.0)
#: Palette rows: 0 unused, 1 green, 2 red, 3 blue, 4 white (``appearance.item_palette``).
PALETTE = np.array([(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), RED, BLUE, WHITE])


@pytest.fixture(scope="module")
def camera():
    return FastCamera(SPEC)


def scene(disks=(), poses=((0.0, 0.0, 0.0),), items=None, carried=None, **world):
    """One trial: robots at ``poses`` (the first one looks along +x), disks at ``disks``
    showing palette rows ``items`` (default green)."""
    disks = np.asarray(disks, dtype=np.float64).reshape(1, -1, 2)
    items = (np.ones(disks.shape[:2], np.int8) if items is None
             else np.asarray(items, np.int8).reshape(1, -1))
    poses = np.asarray(poses, dtype=np.float64).reshape(1, -1, 3)
    carried = None if carried is None else np.asarray(carried, np.int8).reshape(1, -1)
    return CameraScene(poses=poses, disks_xy=disks, collected=np.zeros(disks.shape[:2], bool),
                       disk_radius=DISK_R, disk_height=DISK_H, robot_radius=ROBOT_R,
                       item_colour=items, palette=PALETTE, carried=carried, **world)


def blobs_of(obs, n=0):
    """Robot ``n``'s blobs as (source, colour, size) tuples."""
    valid = obs.valid[0, n]
    return list(zip(obs.source[0, n][valid].tolist(), obs.colour[0, n][valid].tolist(),
                    obs.size[0, n][valid].tolist()))


def focal() -> float:
    """The focal length [px] of the pinhole model: half the image over tan(half the view)."""
    return SPEC.resolution / 2 / np.tan(np.radians(SPEC.view_angle_deg) / 2)


def test_red_box_ahead_covers_the_pinhole_columns(camera):
    """A tall red box straight ahead: its front face (depth ``d`` from the camera, half
    width ``w``) covers the columns whose centres lie within ``res/2 +- F w / d``, in every
    row from the floor to above the camera."""
    depth_x, half_w = 0.5, 0.05
    box = ObstacleSpec(kind="box", centre=(depth_x + 0.01, 0.0), size=(0.02, 2 * half_w),
                       height=0.1, colour=RED)
    obs = camera.observe(scene(obstacles=(box,)))
    assert blobs_of(obs)[0][:2] == (OBSTACLE_SOURCE, COLOUR_RED)
    runs = camera.runs(scene(obstacles=(box,)))
    d = depth_x - SPEC.forward_offset
    half = SPEC.resolution / 2
    first = np.ceil(half - focal() * half_w / d - 0.5)
    last = np.floor(half + focal() * half_w / d - 0.5)
    assert set(runs.c0.tolist()) == {first} and set(runs.c1.tolist()) == {last}
    bottom = np.ceil(half + focal() * (0.0 - SPEC.height) / d - 0.5)
    top = np.floor(half + focal() * (box.height - SPEC.height) / d - 0.5)
    assert runs.row.min() == bottom and runs.row.max() == top


def test_white_box_hides_a_disk_and_adds_no_blob(camera):
    """A white box is no blob, but the disk straight behind it is hidden; without it the
    disk is seen."""
    box = ObstacleSpec(kind="box", centre=(0.4, 0.0), size=(0.05, 0.2), height=0.1,
                       colour=WHITE)
    assert [s for s, _, _ in blobs_of(camera.observe(scene([(0.8, 0.0)])))] == [0]
    assert blobs_of(camera.observe(scene([(0.8, 0.0)], obstacles=(box,)))) == []


def test_low_box_hides_exactly_the_rays_it_meets(camera):
    """A box lower than the camera hides a disk behind it only where the pixel's ray meets
    the box: the disk's pixels seen over it are the unoccluded ones whose ray passes above
    the box top (each pixel's ray cast by hand)."""
    box = ObstacleSpec(kind="box", centre=(0.1, 0.01), size=(0.01, 0.3), height=0.015,
                       colour=WHITE)
    seen = camera.runs(scene([(0.2, 0.0)], obstacles=(box,)))
    bare = camera.runs(scene([(0.2, 0.0)]))
    pixels = lambda r: {(j, i) for j, a, b in zip(r.row, r.c0, r.c1) for i in range(a, b + 1)}
    half, f = SPEC.resolution / 2, focal()
    expect = set()
    for j, i in pixels(bare):
        # ray from the camera (forward_offset, 0, height): +x forward, right = -y, up = +z
        u, w = (i + 0.5 - half) / f, (j + 0.5 - half) / f
        t = (DISK_H - SPEC.height) / w
        blocked = False
        for k in np.linspace(0.0, 1.0, 4001)[1:]:
            x, y, z = SPEC.forward_offset + k * t, -u * k * t, SPEC.height + w * k * t
            if abs(x - 0.1) <= 0.005 and abs(y - 0.01) <= 0.15 and z <= 0.015:
                blocked = True
                break
        if not blocked:
            expect.add((j, i))
    got = pixels(seen)
    assert 0 < len(got) < len(pixels(bare))  # partly hidden, partly seen over the box
    assert len(got ^ expect) <= 2  # the hand ray march steps ~0.1 mm


def test_saturated_arena_walls_are_blobs(camera):
    """Red walls of a 1 m arena: the wall ahead is a blob; white walls (the paper's) add
    nothing."""
    red = ArenaSpec(shape="square", side=1.0, wall_colour=RED)
    assert blobs_of(camera.observe(scene(arena=red)))[0][:2] == (WALL_SOURCE, COLOUR_RED)
    assert blobs_of(camera.observe(scene(arena=ArenaSpec(shape="square", side=1.0)))) == []


def test_blue_nest_is_one_blob_a_disk_on_it_hides_it(camera):
    """A blue circular nest ahead is one blue blob; a green disk lying on it merges with it
    (touching pixels) and hides the nest's pixels under it."""
    nest = RegionSpec(name="nest", shape="circle", centre=(0.4, 0.0), radius=0.1, colour=BLUE)
    alone = blobs_of(camera.observe(scene(regions=(nest,))))
    assert [(s, c) for s, c, _ in alone] == [(REGION_SOURCE, COLOUR_BLUE)]
    runs = camera.runs(scene([(0.4, 0.0)], regions=(nest,)))
    disk = {(j, i) for j, a, b, s in zip(runs.row, runs.c0, runs.c1, runs.item) if s == 0
            for i in range(a, b + 1)}
    region = [(j, i) for j, a, b, s in zip(runs.row, runs.c0, runs.c1, runs.item)
              if s == REGION_SOURCE for i in range(a, b + 1)]
    assert disk and len(region) == len(set(region)) and not disk & set(region)
    assert REGION_HEIGHT < DISK_H


def test_rectangle_region_and_grey_region(camera):
    """A red rectangular start area is a blob; a grey one is not."""
    area = RegionSpec(name="start", shape="rectangle", centre=(0.5, 0.0), size=(0.2, 0.4),
                      colour=RED, nest=False)
    grey = RegionSpec(name="start", shape="rectangle", centre=(0.5, 0.0), size=(0.2, 0.4),
                      colour=(0.5, 0.5, 0.5), nest=False)
    assert [(s, c) for s, c, _ in blobs_of(camera.observe(scene(regions=(area,))))] == [
        (REGION_SOURCE, COLOUR_RED)]
    assert blobs_of(camera.observe(scene(regions=(grey,)))) == []


def test_item_colours_come_from_the_palette(camera):
    """Disks show their palette row's colour; a white row (filtered out) and row 0 (not
    drawn) give no blob."""
    disks = [(0.5, 0.15), (0.5, -0.15)]
    got = blobs_of(camera.observe(scene(disks, items=[3, 2])))
    assert sorted((s, c) for s, c, _ in got) == [(0, COLOUR_BLUE), (1, COLOUR_RED)]
    assert [s for s, _, _ in blobs_of(camera.observe(scene(disks, items=[4, 0])))] == []


def test_a_carrier_shows_its_cargo_colour(camera):
    """A robot ahead carrying a blue item shows blue cargo (its source: the robot); with
    nothing carried no pixel of it is blue, and its other parts are unchanged."""
    poses = [(0.0, 0.0, 0.0), (0.25, 0.0, np.pi / 2)]
    plain = blobs_of(camera.observe(scene(poses=poses, carried=[0, 0])))
    laden = blobs_of(camera.observe(scene(poses=poses, carried=[0, 3])))
    assert all(c != COLOUR_BLUE for _, c, _ in plain) and plain
    assert any(c == COLOUR_BLUE and s == -2 for s, c, _ in laden)
    assert sum(z for _, _, z in laden) > sum(z for _, _, z in plain)


def test_an_obstacle_hides_a_robot_behind_it(camera):
    """A tall white wall obstacle between two robots hides the far one's parts."""
    poses = [(0.0, 0.0, 0.0), (0.4, 0.0, np.pi / 2)]
    wall = ObstacleSpec(kind="wall", start=(0.2, -0.2), end=(0.2, 0.2), thickness=0.02,
                        height=0.1, colour=WHITE)
    assert blobs_of(camera.observe(scene(poses=poses)))
    assert blobs_of(camera.observe(scene(poses=poses, obstacles=(wall,)))) == []


def test_red_cylinder_is_a_blob_of_its_width(camera):
    """A tall red cylinder ahead spans about the columns of its tangent rays (its side is
    drawn as a 32-gon: within a pixel)."""
    radius, x = 0.05, 0.5
    cyl = ObstacleSpec(kind="cylinder", centre=(x, 0.0), radius=radius, height=0.1, colour=RED)
    runs = camera.runs(scene(obstacles=(cyl,)))
    dist = x - SPEC.forward_offset
    half_angle = np.arcsin(radius / dist)
    span = 2 * focal() * np.tan(half_angle)
    middle = runs.row == SPEC.resolution // 2
    width = runs.c1[middle].max() - runs.c0[middle].min() + 1
    assert abs(width - span) <= 1.5


def test_overlapping_regions_the_first_listed_shows(camera):
    """Where two regions overlap the first listed one is drawn: no pixel is both."""
    first = RegionSpec(name="a", shape="circle", centre=(0.4, 0.05), radius=0.1, colour=RED)
    second = RegionSpec(name="b", shape="rectangle", centre=(0.4, -0.05), size=(0.2, 0.2),
                        colour=BLUE)
    runs = camera.runs(scene(regions=(first, second)))
    pix = {s: {(j, i) for j, a, b, t in zip(runs.row, runs.c0, runs.c1, runs.item) if t == s
               for i in range(a, b + 1)} for s in (REGION_SOURCE, REGION_SOURCE - 1)}
    alone = camera.runs(scene(regions=(second,)))
    assert pix[REGION_SOURCE] and pix[REGION_SOURCE - 1]
    assert not pix[REGION_SOURCE] & pix[REGION_SOURCE - 1]
    assert sum(alone.c1 - alone.c0 + 1) > len(pix[REGION_SOURCE - 1])


def test_paper_rule_zeroes_floor_blobs_only(camera):
    """Under the paper's orientation rule a low red box seen at an angle keeps its
    (non-zero) angle and a floor region's blob reports 0 where V-REP's rule gives one."""
    paper = FastCamera(CameraSpec(orientation_rule="paper"))
    box = ObstacleSpec(kind="box", centre=(0.15, 0.0), size=(0.06, 0.06), angle_deg=20.0,
                       height=0.01, colour=RED)
    nest = RegionSpec(name="nest", shape="rectangle", centre=(0.15, 0.0), size=(0.08, 0.08),
                      colour=BLUE)
    turned = scene(poses=((0.0, 0.0, 0.3),), regions=(nest,))
    assert paper.observe(scene(obstacles=(box,))).orientation[0, 0, 0] != 0.0
    assert camera.observe(turned).orientation[0, 0, 0] != 0.0
    assert paper.observe(turned).orientation[0, 0, 0] == 0.0


def test_a_robot_overtops_a_low_box(camera):
    """A 3 cm box hides a neighbour's wheels but not its LEDs (4.6 cm) above the box's top
    as the camera (2.8 cm) sees it: the sight lines rise over the box."""
    poses = [(0.0, 0.0, 0.0), (0.3, 0.0, np.pi / 2)]
    box = ObstacleSpec(kind="box", centre=(0.15, 0.0), size=(0.02, 0.3), height=0.03,
                       colour=WHITE)
    tall = ObstacleSpec(kind="box", centre=(0.15, 0.0), size=(0.02, 0.3), height=0.1,
                        colour=WHITE)
    runs = lambda obstacles: camera.runs(scene(poses=poses, obstacles=obstacles))
    bare, low = runs(()), runs((box,))
    assert 0 < len(low.row) < len(bare.row)
    assert low.row.min() > bare.row.min()  # the low rows (wheels) hidden
    assert len(runs((tall,)).row) == 0
