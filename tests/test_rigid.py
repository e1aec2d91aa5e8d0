"""Rigid-body contacts (``physics.contacts = "rigid"``, pymunk): determinism, the arena and
overlap invariants, hand-built contacts (a wall slide, a push) and the missing-extra error."""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmforage import epuck, load_scenario
from swarmforage.cli import main
from swarmforage.engine import Simulation
from swarmforage.layout import random_poses
from swarmforage.act.motion import arc

from conftest import skip_or_fail

try:
    import pymunk  # noqa: F401  (the 'rigid' extra)
except ImportError:
    skip_or_fail("pymunk is not installed (pip install swarmforage[rigid]): rigid contacts "
                 "are not tested")
from swarmforage.act.rigid import MAX_STEP, OVERLAP_BOUND, RigidContacts  # noqa: E402

R = epuck.BODY_RADIUS
HALF = 1.475
FULL = epuck.MAX_WHEEL_SPEED


def _rigid(name: str):
    sc = load_scenario(name)
    return sc.replace(physics=dataclasses.replace(sc.physics, contacts="rigid"))


def _drive(poses, wheels, seconds: float, half: float = HALF, dt: float = 0.05):
    stage = RigidContacts(np.asarray(poses, dtype=float), R, half)
    poses = np.asarray(poses, dtype=float)
    for _ in range(round(seconds / dt)):
        poses = stage.move(poses, np.asarray(wheels, dtype=float), dt)
    return poses


def test_same_seed_gives_the_same_bits():
    sc = _rigid("paper-5robots")
    a = Simulation(sc, 1, seeds=[7, 8]).run(duration=4.0)
    b = Simulation(sc, 1, seeds=[7, 8]).run(duration=4.0)
    assert a.final_poses.tobytes() == b.final_poses.tobytes()
    assert np.array_equal(a.counts, b.counts)


def test_a_trial_is_the_same_alone_or_in_a_batch_of_three():
    sc = _rigid("paper-5robots")
    batch = Simulation(sc, 2, seeds=[11, 12, 13]).run(duration=4.0)
    alone = Simulation(sc, 2, seeds=[12]).run(duration=4.0)
    assert batch.final_poses[1].tobytes() == alone.final_poses[0].tobytes()
    assert np.array_equal(batch.counts[1], alone.counts[0])


def test_rigid_batches_never_take_the_compiled_loop():
    from swarmforage.step import runs_compiled
    assert runs_compiled(load_scenario("paper-5robots"))
    assert not runs_compiled(_rigid("paper-5robots"))


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), robots=st.integers(2, 9))
def test_robots_stay_in_the_arena_and_overlap_at_most_the_bound(seed, robots):
    """A crowded 0.5 m arena, random wheel speeds changing every step: no robot crosses a
    wall and no two overlap by more than ``OVERLAP_BOUND``."""
    half = 0.25
    rng = np.random.default_rng(seed)
    poses = random_poses(robots, R, half, seed, 0, gap=0.002)[None]
    stage = RigidContacts(poses, R, half)
    for _ in range(60):
        wheels = rng.uniform(-FULL, FULL, (1, robots, 2))
        wheels[rng.random((1, robots)) < 0.3] = 0.0  # some robots stand still
        poses = stage.move(poses, wheels, 0.05)
        assert np.abs(poses[0, :, :2]).max() <= half - R + OVERLAP_BOUND
        gaps = np.hypot(*(poses[0, :, None, :2] - poses[0, None, :, :2]).transpose(2, 0, 1))
        gaps[np.diag_indices(robots)] = np.inf
        assert gaps.min() >= 2 * R - OVERLAP_BOUND


def test_a_robot_in_free_space_drives_the_kinematic_arc_one_chipmunk_step_late():
    """Chipmunk moves bodies before it solves their joints, so a robot starting from rest
    stands still for its first Chipmunk step (``MAX_STEP``), then follows the arc: behind
    by ``v MAX_STEP`` along it, and turned ``w MAX_STEP`` less, for the whole second."""
    start = np.array([[[0.0, 0.0, 0.3]]])
    wheels = np.array([[[FULL, 3.0]]])
    exact = start
    for _ in range(20):
        exact = np.array([[arc(*exact[0, 0], *wheels[0, 0], 0.05, epuck.WHEEL_RADIUS,
                               epuck.WHEEL_DISTANCE)]])
    v, w = (abs(float(x)) for x in epuck.body_velocity(wheels[0, 0]))
    error = np.abs(_drive(start, wheels, 1.0) - exact)[0, 0]
    assert error[2] < 1.01 * w * MAX_STEP
    assert np.hypot(*error[:2]) < 1.01 * v * MAX_STEP * (1 + w * 1.0)


def test_a_robot_driven_into_a_wall_at_45_degrees_slides_along_it():
    start = [[[HALF - R - 0.01, 0.0, math.pi / 4]]]
    end = _drive(start, [[[FULL, FULL]]], 2.0)[0, 0]
    speed = epuck.WHEEL_RADIUS * FULL
    assert HALF - R - 1e-6 <= end[0] <= HALF - R + OVERLAP_BOUND  # at the wall, not through
    # along the wall at well over half the tangential part of its speed (the rest: the
    # wall's friction), heading unchanged
    assert end[1] > 0.6 * speed * math.cos(math.pi / 4) * 2.0
    assert abs(end[2] - math.pi / 4) < 0.01


def test_a_driving_robot_pushes_a_stopped_one():
    start = [[[0.0, 0.0, 0.0], [2 * R + 0.002, 0.0, math.pi / 2]]]
    end = _drive(start, [[[FULL, FULL], [0.0, 0.0]]], 2.0)[0]
    assert end[1, 0] - start[0][1][0] > 0.15  # pushed forward most of the driver's 0.25 m
    assert abs(end[1, 1]) < 0.02 and end[0, 0] > 0.15
    assert 2 * R - OVERLAP_BOUND <= end[1, 0] - end[0, 0] < 2 * R + 0.01  # still in contact


def test_a_stopped_robot_nobody_touches_stays_put():
    start = np.array([[[0.3, -0.2, 1.0]]])
    assert np.array_equal(_drive(start, [[[0.0, 0.0]]], 1.0), start)


def test_rigid_without_pymunk_is_a_config_error_naming_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pymunk", None)  # import pymunk now fails
    monkeypatch.delitem(sys.modules, "swarmforage.act.rigid")
    scene = tmp_path / "rigid.toml"
    scene.write_text('name = "rigid"\n[physics]\ncontacts = "rigid"\n')
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["run", str(scene), "--out", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 2
    assert "physics.contacts" in result.stderr and "pip install swarmforage[rigid]" in result.stderr
    assert not out.exists()
