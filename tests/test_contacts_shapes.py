"""Kinematic contacts against every arena shape and obstacle: a robot driven into one
stops outside it; on random scenes no robot ever ends inside an obstacle or outside the
arena, nor overlaps another (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from conftest import touch_world

from swarmforage import epuck
from swarmforage.act import act_batch, act_params
from swarmforage.act.contacts import OVERLAP_TOLERANCE, KinematicContacts
from swarmforage.arena import ArenaSpec, ObstacleSpec
from swarmforage.errors import ConfigError
from swarmforage.geometry import inside_arena, is_free, static_scene
from swarmforage.layout import Floor
from swarmforage.scenario import PhysicsSpec

R = epuck.BODY_RADIUS
PHYSICS = PhysicsSpec()


def drive(poses, arena, obstacles, steps, seed=None, physics=PHYSICS):
    """Poses ``(N, 3)`` after ``steps`` act stages at full speed ahead (or random wheel
    commands from ``seed``), checking every step's invariants."""
    poses = np.array(poses, dtype=float)[None]
    n = poses.shape[1]
    world, items = touch_world(poses, np.full((1, 1, 2), 50.0))  # one disk, out of reach
    poses = world.poses
    prm = act_params(physics, R, arena.half, 0.05, arena, tuple(obstacles))
    static = static_scene(arena, tuple(obstacles))
    rng = np.random.default_rng(seed)
    newly = np.empty((1, 1), np.int64)
    events, count = np.empty((1, 4, 4), np.int32), np.zeros(1, np.int64)
    for step in range(steps):
        wheels = (np.full((1, n, 2), epuck.MAX_WHEEL_SPEED) if seed is None else
                  rng.uniform(-1, 1, (1, n, 2)) * epuck.MAX_WHEEL_SPEED)
        act_batch(world, wheels, step, prm, items, np.zeros(1, np.uint64), newly, events,
                  count, KinematicContacts(R, arena.half))
        xy = poses[0, :, :2]
        for x, y in xy:
            assert is_free(static, x, y, R - OVERLAP_TOLERANCE), (step, x, y)
        gaps = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1))
        assert (gaps[~np.eye(n, dtype=bool)] >= 2 * R - OVERLAP_TOLERANCE).all()
    return poses[0]


SQUARE = ArenaSpec(side=2.0)


@pytest.mark.parametrize("obstacle, stop_x", [
    (ObstacleSpec(kind="box", centre=(0.5, 0.0), size=(0.2, 0.6)), 0.4 - R),
    (ObstacleSpec(kind="cylinder", centre=(0.5, 0.0), radius=0.1), 0.4 - R),
    (ObstacleSpec(kind="wall", start=(0.5, -0.5), end=(0.5, 0.5), thickness=0.001),
     0.4995 - R),
])
def test_a_robot_driven_into_an_obstacle_stops_at_its_face(obstacle, stop_x):
    end = drive([(0.2, 0.0, 0.0)], SQUARE, (obstacle,), 150)
    assert abs(end[0, 0] - stop_x) < 1e-9 and abs(end[0, 1]) < 1e-9


def test_a_robot_slides_along_a_tilted_box_and_stays_outside():
    box = ObstacleSpec(kind="box", centre=(0.5, 0.0), size=(0.2, 0.8), angle_deg=20.0)
    end = drive([(0.1, 0.0, 0.0)], SQUARE, (box,), 200)
    assert end[0, 0] < 0.5


@pytest.mark.parametrize("arena, stop", [
    (ArenaSpec(shape="circle", radius=0.8), (0.8 - R, 0.0)),
    (ArenaSpec(shape="rectangle", size=(1.2, 2.0)), (0.6 - R, 0.0)),
    (ArenaSpec(shape="polygon", vertices=((-1.0, -1.0), (0.6, -1.0), (0.6, 1.0),
                                          (-1.0, 1.0))), (0.6 - R, 0.0)),
])
def test_a_robot_driven_at_the_wall_of_any_arena_stops_inside(arena, stop):
    end = drive([(0.0, 0.0, 0.0)], arena, (), 150)
    np.testing.assert_allclose(end[0, :2], stop, rtol=0, atol=1e-9)


def test_a_robot_pushed_into_a_cylinder_by_another_keeps_a_valid_state():
    cyl = ObstacleSpec(kind="cylinder", centre=(0.5, 0.0), radius=0.1)
    drive([(0.2, 0.0, 0.0), (0.1, 0.01, 0.0), (0.0, -0.01, 0.0)], SQUARE, (cyl,), 150)


def _scene(data):
    """A random arena and the obstacles of ``data`` that fit inside it."""
    kind = data.draw(st.sampled_from(["circle", "polygon", "rectangle", "square"]))
    size = data.draw(st.floats(0.6, 1.2))
    if kind == "circle":
        arena = ArenaSpec(shape="circle", radius=size)
    elif kind == "polygon":
        k = data.draw(st.integers(3, 8))
        arena = ArenaSpec(shape="polygon", vertices=tuple(
            (size * math.cos(2 * math.pi * j / k), size * math.sin(2 * math.pi * j / k))
            for j in range(k)))
    elif kind == "rectangle":
        arena = ArenaSpec(shape="rectangle", size=(2 * size, size))
    else:
        arena = ArenaSpec(side=2 * size)
    obstacles = []
    for _ in range(data.draw(st.integers(0, 5))):
        centre = (data.draw(st.floats(-size, size)), data.draw(st.floats(-size, size)))
        o = data.draw(st.sampled_from([
            ObstacleSpec(kind="box", centre=centre, size=(0.2, 0.05),
                         angle_deg=data.draw(st.floats(-180, 180))),
            ObstacleSpec(kind="cylinder", centre=centre, radius=data.draw(st.floats(0.02, 0.2))),
            ObstacleSpec(kind="wall", start=centre, end=(centre[0] + 0.3, centre[1] + 0.1),
                         thickness=0.002)]))
        if (inside_arena(arena, [o.centre], o.radius) if o.kind == "cylinder"
                else inside_arena(arena, o.corners())):
            obstacles.append(o)
    return arena, tuple(obstacles)


@settings(max_examples=25, deadline=None)
@given(st.data(), st.integers(2, 10), st.integers(0, 2**32 - 1), st.floats(0.05, 0.5))
def test_robots_never_end_inside_an_obstacle_nor_outside_the_arena(data, n, seed, dt):
    arena, obstacles = _scene(data)
    rng = np.random.default_rng(seed)
    try:
        xy = Floor(arena, obstacles).sample(n, R + 0.001, 2 * R + 0.001, rng, "robots")
    except ConfigError:
        assume(False)
    poses = np.column_stack([xy, rng.uniform(-np.pi, np.pi, n)])
    drive(poses, arena, obstacles, 40, seed=seed, physics=PhysicsSpec(dt=dt))
