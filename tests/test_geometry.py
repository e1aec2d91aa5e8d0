"""The static scene (geometry): segments, circles, boxes and the static grid; is_free for
every arena shape and obstacle; the polygon and containment checks; Floor.sample."""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage.arena import ArenaSpec, ObstacleSpec, RegionSpec
from swarmforage.geometry import (
    CIRCLE,
    POLYGON,
    crossing_edges,
    inside_arena,
    is_free,
    static_scene,
)
from swarmforage.layout import Floor, random_disks, random_poses, room

L_SHAPE = ArenaSpec(shape="polygon", vertices=((-1.0, -1.0), (1.0, -1.0), (1.0, 0.0),
                                               (0.0, 0.0), (0.0, 1.0), (-1.0, 1.0)))
BOX = ObstacleSpec(kind="box", centre=(0.5, -0.5), size=(0.4, 0.2), angle_deg=45.0)
CYLINDER = ObstacleSpec(kind="cylinder", centre=(-0.5, 0.5), radius=0.1)
WALL = ObstacleSpec(kind="wall", start=(-0.8, -0.5), end=(-0.2, -0.5), thickness=0.02)


def test_static_scene_lists_polygon_walls_then_obstacle_sides_and_cylinders():
    s = static_scene(L_SHAPE, (BOX, CYLINDER, WALL))
    assert s.shape == POLYGON and s.walls == 6 and s.solid
    assert s.segments.shape == (6 + 8, 4) and s.boxes.shape == (2, 4, 2)
    assert s.circles.tolist() == [[-0.5, 0.5, 0.1]]
    assert s.segments[6].tolist() == [*s.boxes[0, 0], *s.boxes[0, 1]]


def test_the_paper_square_is_not_solid():
    assert not static_scene(ArenaSpec()).solid
    assert static_scene(ArenaSpec(shape="rectangle", size=(2.0, 1.0))).solid


@pytest.mark.parametrize("point, clearance, free", [
    ((-0.5, -0.8), 0.05, True),     # open floor
    ((0.5, 0.5), 0.0, False),       # the L's missing quarter
    ((-0.05, 0.5), 0.04, True),     # 5 cm from the L's inner wall
    ((-0.05, 0.5), 0.06, False),
    ((0.5, -0.5), 0.0, False),      # inside the rotated box, far from its sides
    ((-0.5, 0.65), 0.04, True),     # 5 cm from the cylinder
    ((-0.5, 0.65), 0.06, False),
    ((-0.5, -0.45), 0.03, True),    # 4 cm from the wall's face
    ((-0.5, -0.45), 0.05, False),
    ((-0.5, -0.5), 0.0, False),     # inside the thin wall
])
def test_is_free_is_exact_for_polygon_box_cylinder_and_wall(point, clearance, free):
    assert is_free(static_scene(L_SHAPE, (BOX, CYLINDER, WALL)), *point, clearance) is free


def test_is_free_in_a_circle_arena_and_a_large_clearance_scans_every_shape():
    s = static_scene(ArenaSpec(shape="circle", radius=1.0), (CYLINDER,))
    assert s.shape == CIRCLE
    assert is_free(s, 0.95, 0.0, 0.05) and not is_free(s, 0.95, 0.0, 0.06)
    assert not is_free(s, 0.6, 0.0, 0.61)       # beyond the grid's margin: all shapes
    assert is_free(s, 0.2, -0.5, 0.3)


def test_crossing_edges_and_inside_arena():
    assert crossing_edges(L_SHAPE.vertices) is None
    bow = ((0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0))
    assert crossing_edges(bow) == (0, 2)
    # a box across the L's inner corner has its corners on the floor but crosses a wall
    assert inside_arena(L_SHAPE, [(-0.5, -0.5), (-0.1, -0.5), (-0.1, -0.1)])
    assert not inside_arena(L_SHAPE, [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)])


def test_floor_sample_is_exact_and_keeps_its_spacing():
    nest = RegionSpec(name="nest", centre=(-0.5, -0.5), radius=0.3)
    floor = Floor(L_SHAPE, (BOX, CYLINDER, WALL), (nest,))
    rng = np.random.default_rng(3)
    pts = floor.sample(60, 0.04, 0.09, rng, "robots.count", avoid=(nest,))
    assert floor.free(pts, 0.04).all()
    assert not any(nest.contains(x, y, -0.04) for x, y in pts)
    gaps = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    assert gaps[~np.eye(len(pts), dtype=bool)].min() >= 0.09
    inside = floor.sample(5, 0.04, 0.09, rng, "robots.count", inside=nest)
    assert all(nest.contains(x, y, 0.04) for x, y in inside)


def test_floor_sample_refuses_what_does_not_fit():
    floor = Floor(ArenaSpec(shape="circle", radius=0.2))
    with pytest.raises(Exception, match="could not place"):
        floor.sample(50, 0.04, 0.09, np.random.default_rng(0), "robots.count")


def test_room_keeps_the_square_numbers_and_shrinks_with_obstacles():
    square = ArenaSpec(side=2.0)
    assert room(0.1, 0.05, square) == 203   # most_that_fit's (2 * 0.95 + 0.1)^2 square
    boxes = tuple(ObstacleSpec(kind="box", centre=(x, 0.0), size=(0.3, 0.3))
                  for x in (-0.6, 0.0, 0.6))
    assert room(0.1, 0.05, square, boxes) < room(0.1, 0.05, square)
    circle = ArenaSpec(shape="circle", radius=1.0)
    # spacing / 2 = clearance: no boundary term, 40 % of pi m^2 in discs of 5 cm radius
    assert room(0.1, 0.05, circle) == 160


def test_random_layouts_of_the_square_are_unchanged():
    # the numbers existing result folders were drawn with (seed 0, before #15)
    assert random_disks(3, 0.05, 1.475, 0).tolist() == [
        [-1.4123112089569714, -0.7172454808276911], [-1.3961917671756063, 0.36114338140323654],
        [-0.5878454088071086, 0.0695870039350972]]
    assert random_poses(2, 0.037, 1.475, 0, 0).tolist() == [
        [0.2652034872672844, -1.0522403978269725, -1.710466961363664],
        [1.3325152961478068, -1.2025760533289347, -3.0621477384267974]]


# -- config errors: through the CLI, exit status 2, the key named, nothing written -------
def _toml(arena='side = 2.0', disks='positions = [[0.5, 0.5], [-0.5, 0.5]]',
          robots='count = 2\nrounds = [[[0.0, 0.0, 0.0], [0.3, 0.0, 90.0]]]', extra=''):
    return (f'name = "small"\n[arena]\n{arena}\n[disks]\n{disks}\n[robots]\n{robots}\n'
            f'[run]\nduration = 1.0\ntrials = 2\n{extra}')


BOX_AT = '[[obstacles]]\nkind = "box"\ncentre = [{}, {}]\nsize = [0.2, 0.2]\n'
CONFIG_CASES = {
    "obstacle across the wall": (_toml(extra=BOX_AT.format(0.95, 0.0)), "obstacles[0]",
                                 "wholly on the free floor"),
    "cylinder outside a circle": (_toml(arena='shape = "circle"\nradius = 1.0', extra=(
        '[[obstacles]]\nkind = "cylinder"\ncentre = [0.95, 0.0]\nradius = 0.1\n')),
        "obstacles[0]", "x^2 + y^2 <= 1^2"),
    "region over a wall": (_toml(extra='[[regions]]\ncentre = [0.9, 0.0]\nradius = 0.3\n'),
                           "regions[0]", "wholly on the free floor"),
    "robot in an obstacle": (_toml(extra=BOX_AT.format(0.3, 0.1)), "robots.rounds[0][1]",
                             "off every obstacle"),
    "robot outside a circle": (_toml(arena='shape = "circle"\nradius = 0.5', robots=(
        'count = 2\nrounds = [[[0.0, 0.0, 0.0], [0.48, 0.0, 0.0]]]'),
        disks='positions = [[0.1, 0.1]]'),
        "robots.rounds[0][1]", "x^2 + y^2 <= 0.463^2"),
    "disk in an obstacle": (_toml(extra=BOX_AT.format(0.5, 0.5)), "disks.positions[0]",
                            "in no obstacle"),
    "item outside a polygon": (_toml(
        arena='shape = "polygon"\nvertices = [[-1, -1], [1, -1], [1, 1], [-1, 1]]',
        disks='radius = 0.05',
        extra='[[items]]\nname = "food"\npositions = [[0.2, 0.2], [1.2, 0.0]]\n'),
        "items[0].positions[1]", "inside arena.vertices"),
    "self-intersecting polygon": (_toml(
        arena='shape = "polygon"\nvertices = [[-1, -1], [1, 1], [1, -1], [-1, 0.5]]'),
        "arena.vertices", "edges meet only their neighbours"),
    "no such start region": (_toml(robots='count = 2\nstart_region = "home"'),
                             "robots.start_region", "no regions defined"),
    "robots do not fit their region": (_toml(
        robots='count = 30\nstart_region = "home"',
        extra='[[regions]]\nname = "home"\ncentre = [0.0, 0.0]\nradius = 0.2\n'),
        "robots.count", "% of the free floor"),
    "disks do not fit a small circle": (_toml(arena='shape = "circle"\nradius = 0.3',
                                              disks='count = 40', robots='count = 1'),
                                        "disks.count", "% of the free floor"),
    "rigid contacts among obstacles": (_toml(extra=BOX_AT.format(-0.5, -0.5)
                                             + '[physics]\ncontacts = "rigid"\n'),
                                       "physics.contacts", "kinematic"),
}


@pytest.mark.parametrize("case", CONFIG_CASES)
def test_geometry_config_errors_exit_2_naming_the_key_and_write_nothing(case, tmp_path):
    from click.testing import CliRunner

    from swarmforage.cli import main
    text, key, allowed = CONFIG_CASES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    result = CliRunner().invoke(main, ["run", str(path), "--out", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: {path}: {key}:"), lines[0]
    assert allowed in lines[0], lines[0]
    assert list(out.iterdir()) == []


def test_a_valid_scene_with_obstacles_and_regions_loads():
    import tomllib

    from swarmforage.scenario import scenario_from_dict
    text = _toml(extra=BOX_AT.format(-0.5, -0.5)
                 + '[[regions]]\nname = "home"\ncentre = [0.5, -0.5]\nradius = 0.3\n')
    sc = scenario_from_dict(tomllib.loads(text))
    assert len(sc.obstacles) == 1 and sc.regions[0].name == "home"
