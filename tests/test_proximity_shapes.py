"""Proximity against every arena shape and obstacle, by hand-built cases whose readings
follow from the geometry (the sensors' ring, cones and range of the paper's model)."""

from __future__ import annotations

import math

import numpy as np

from swarmforage import epuck
from swarmforage.arena import ArenaSpec, ObstacleSpec
from swarmforage.scenario import ProximitySpec
from swarmforage.sense.proximity import read_proximity

SPEC = ProximitySpec()
R = epuck.BODY_RADIUS
RING = SPEC.ring_radius
NOTHING = SPEC.no_detection


PAPER = ArenaSpec()


def read(pose, arena=PAPER, obstacles=()):
    """The 8 readings of one robot at ``pose`` (x, y, heading [rad])."""
    poses = np.asarray([[pose]], dtype=float)
    return read_proximity(poses, SPEC, arena.half, R, arena=arena, obstacles=obstacles)[0, 0]


def test_a_box_face_straight_ahead_reads_its_distance_on_both_front_sensors():
    box = ObstacleSpec(kind="box", centre=(0.5, 0.0), size=(0.2, 0.2))
    out = read((0.34, 0.0, 0.0), obstacles=(box,))
    expected = 0.4 - (0.34 + RING * math.cos(math.radians(15.0)))  # the cones hold 0 deg
    np.testing.assert_allclose(out[2:4], expected, rtol=0, atol=1e-12)
    assert (out[[0, 1, 4, 5, 6, 7]] == NOTHING).all()


def test_a_rotated_box_seen_by_its_nearest_corner():
    # a box turned 45 deg, its corner on sensor 2's axis 2 cm from the sensor
    psi = math.radians(15.0)
    ox, oy = RING * math.cos(psi), RING * math.sin(psi)
    half_diag = 0.1 * math.sqrt(2)
    cx, cy = ox + (0.02 + half_diag) * math.cos(psi), oy + (0.02 + half_diag) * math.sin(psi)
    box = ObstacleSpec(kind="box", centre=(cx, cy), size=(0.2, 0.2), angle_deg=45.0 + 15.0)
    out = read((0.0, 0.0, 0.0), obstacles=(box,))
    assert abs(out[2] - 0.02) < 1e-12


def test_a_cylinder_on_a_sensor_axis_reads_its_gap():
    psi = math.radians(45.0)  # sensor 1
    d = RING + 0.02 + 0.05
    cyl = ObstacleSpec(kind="cylinder", centre=(d * math.cos(psi), d * math.sin(psi)),
                       radius=0.05)
    out = read((0.0, 0.0, 0.0), obstacles=(cyl,))
    assert abs(out[1] - 0.02) < 1e-12
    assert out[5] == NOTHING and out[6] == NOTHING


def test_the_inside_of_a_circle_arena():
    arena = ArenaSpec(shape="circle", radius=1.0)
    out = read((0.93, 0.0, 0.0), arena)
    ox, oy = 0.93 + RING * math.cos(math.radians(15.0)), RING * math.sin(math.radians(15.0))
    # the outward direction (0.5 deg) lies in sensor 2's cone: the radial gap
    assert abs(out[2] - (1.0 - math.hypot(ox, oy))) < 1e-12
    assert out[3] == out[2]
    assert (read((0.0, 0.0, 0.0), arena) == NOTHING).all()
    # facing along the wall: the sensor pointing outwards sees it, the inward one not
    side = read((0.0, -0.93, 0.0), arena)
    assert side[5] < NOTHING and side[0] == NOTHING


def test_a_polygon_corner_on_a_sensor_axis():
    arena = ArenaSpec(shape="polygon", vertices=((-1.0, -1.0), (1.0, -1.0), (1.0, 0.0),
                                                 (0.0, 0.0), (0.0, 1.0), (-1.0, 1.0)))
    d = 0.02  # sensor 2 looks at the L's inner corner from 2 cm along the diagonal
    axis = math.radians(45.0)
    ox, oy = -d * math.cos(axis), -d * math.sin(axis)
    x, y = ox - RING * math.cos(axis), oy - RING * math.sin(axis)
    out = read((x, y, axis - math.radians(15.0)), arena)
    assert abs(out[2] - d) < 1e-12


def test_a_rectangle_arena_wall_and_a_far_obstacle():
    arena = ArenaSpec(shape="rectangle", size=(3.0, 1.0))
    out = read((0.0, 0.44, math.pi / 2), arena)   # facing the near long wall
    expected = 0.5 - (0.44 + RING * math.cos(math.radians(15.0)))
    np.testing.assert_allclose(out[2:4], expected, rtol=0, atol=1e-12)
    far = ObstacleSpec(kind="box", centre=(1.0, 0.0), size=(0.2, 0.2))
    assert (read((0.7, 0.0, 0.0), arena, (far,)) == NOTHING).all()


def test_the_paper_square_reads_the_same_bits_through_the_static_scene():
    rng = np.random.default_rng(5)
    poses = np.column_stack([rng.uniform(-0.95, 0.95, (40, 2)), rng.uniform(-4, 4, 40)])
    poses = poses.reshape(4, 10, 3)
    plain = read_proximity(poses, SPEC, 1.0, R)
    scene = read_proximity(poses, SPEC, 1.0, R, arena=ArenaSpec(side=2.0))
    assert plain.tobytes() == scene.tobytes()
    assert (plain < NOTHING).any()
