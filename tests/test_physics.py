"""Physics invariants: exact kinematics, contacts never leave overlaps or cross walls."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import touch_world

from swarmforage import epuck
from swarmforage.act import act_params
from swarmforage.act.contacts import OVERLAP_TOLERANCE, PUSH_ITERATIONS, resolve
from swarmforage.act.motion import arc
from swarmforage.act.motors import wheel_speed
from swarmforage.scenario import PhysicsSpec
from swarmforage.task.items import update_items
from swarmforage.geometry import square_scene

R = 0.037


def integrate(poses: np.ndarray, wheels: np.ndarray, dt: float) -> np.ndarray:
    """``motion.arc`` of every robot of ``poses`` ``(B, N, 3)``."""
    out = np.empty_like(poses)
    for b, i in np.ndindex(poses.shape[:2]):
        out[b, i] = arc(*poses[b, i], *wheels[b, i], dt, epuck.WHEEL_RADIUS,
                        epuck.WHEEL_DISTANCE)
    return out


def motor_response(now: np.ndarray, command: np.ndarray, dt: float,
                   spec: PhysicsSpec) -> np.ndarray:
    """``motors.wheel_speed`` of every wheel, one sub-step of ``dt`` of ``spec``."""
    prm = act_params(dataclasses.replace(spec, dt=dt, substeps=1), R, 1.0, 0.05)
    return np.vectorize(lambda n, c: wheel_speed(n, c, prm.motor, prm.lag, prm.accel,
                                                 prm.max_wheel))(now, command)


def resolve_contacts(previous: np.ndarray, xy: np.ndarray, radius: float,
                     half: float) -> np.ndarray:
    """``contacts.resolve`` of every trial of ``xy`` ``(B, N, 2)``, on a copy."""
    out = np.array(xy, dtype=np.float64)
    n = xy.shape[1]
    for b in range(xy.shape[0]):
        resolve(np.ascontiguousarray(previous[b], dtype=np.float64), out[b], radius, half,
                OVERLAP_TOLERANCE, PUSH_ITERATIONS, np.empty(n, np.int64), np.empty((n, 2)),
                np.empty(n, np.bool_), square_scene(half))
    return out


def collect_disks(poses: np.ndarray, disks_xy: np.ndarray, collected_by: np.ndarray,
                  collect_radius: float) -> np.ndarray:
    """``task.items.update_items`` (touch disks, the paper's rule) of every trial: ``(B, D)``
    the robot newly collecting each disk, -1 for none; a disk with ``collected_by >= 0`` is
    collected already (it lies red)."""
    world, prm = touch_world(poses, disks_xy, collected_by)
    b, n = world.poses.shape[:2]
    d = world.disks_xy.shape[1]
    newly = np.empty((b, d), np.int64)
    events, count = np.empty((b, 2 * d + 1, 4), np.int32), np.zeros(b, np.int64)
    for t in range(b):
        update_items(t, world.poses[t, :, :2].copy(), 0, np.uint64(0), world, prm,
                     collect_radius ** 2, newly, np.empty(max(n, 1), np.int64), events,
                     count)
    return newly


def test_straight_line():
    poses = np.array([[[0.0, 0.0, np.pi / 2]]])
    out = integrate(poses, np.full((1, 1, 2), 2.0), 0.5)
    assert out[0, 0].tolist() == pytest.approx([0.0, 2.0 * epuck.WHEEL_RADIUS * 0.5, np.pi / 2])


def test_spin_in_place():
    poses = np.zeros((1, 1, 3))
    out = integrate(poses, np.array([[[-1.0, 1.0]]]), 0.1)
    w = epuck.WHEEL_RADIUS * 2.0 / epuck.WHEEL_DISTANCE
    assert out[0, 0].tolist() == pytest.approx([0.0, 0.0, w * 0.1])


def test_arc_is_exact_circle():
    poses = np.zeros((1, 1, 3))
    wheels = np.array([[[1.0, 3.0]]])
    v, w = epuck.body_velocity(wheels)
    out = integrate(poses, wheels, np.pi / w[0, 0])  # half a turn
    assert out[0, 0, 0] == pytest.approx(0.0, abs=1e-12)
    assert out[0, 0, 1] == pytest.approx(2 * v[0, 0] / w[0, 0])


def test_motor_models():
    cmd, now = np.full((1, 1, 2), 6.0), np.zeros((1, 1, 2))
    assert np.all(motor_response(now, cmd, 0.05, PhysicsSpec()) == 6.0)
    lag = motor_response(now, cmd, 0.05, PhysicsSpec(motor="lag", motor_time_constant=0.05))
    assert lag[0, 0, 0] == pytest.approx(6.0 * (1 - np.exp(-1)))
    lim = motor_response(now, cmd, 0.05, PhysicsSpec(motor="limited",
                                                      max_wheel_acceleration=40.0))
    assert lim[0, 0, 0] == pytest.approx(2.0)


def test_commands_are_clamped_to_the_wheel_speed_limit():
    cmd, now = np.full((1, 1, 2), 100.0), np.zeros((1, 1, 2))
    assert np.all(motor_response(now, cmd, 0.05, PhysicsSpec()) == epuck.MAX_WHEEL_SPEED)
    assert np.all(motor_response(now, -cmd, 0.05, PhysicsSpec()) == -epuck.MAX_WHEEL_SPEED)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=2, max_value=12), st.integers(min_value=0, max_value=2**32 - 1),
       st.floats(min_value=0.3, max_value=1.0))
def test_contacts_leave_no_overlap_and_stay_inside(n, seed, half):
    rng = np.random.default_rng(seed)
    # a valid previous state (spread on a grid), then random moves that may collide
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(3)), -1).reshape(-1, 2)[:n]
    prev = ((grid - 1.5) * 0.08)[None] * np.array([1.0, 1.0])
    new = prev + rng.normal(0.0, 0.05, size=prev.shape)
    out = resolve_contacts(prev, new, R, half)
    d = np.hypot(*(out[0, :, None] - out[0, None, :]).transpose(2, 0, 1))
    d[np.diag_indices(n)] = np.inf
    assert d.min() >= 2 * R - OVERLAP_TOLERANCE
    assert np.all(np.abs(out) <= half - R + 1e-12)


def test_collect_nearest_robot_once():
    poses = np.array([[[0.0, 0.0, 0.0], [0.03, 0.0, 0.0]]])
    disks = np.array([[[0.04, 0.0], [1.0, 1.0]]])
    got = collect_disks(poses, disks, np.full((1, 2), -1), 0.05)
    assert got.tolist() == [[1, -1]]
    again = collect_disks(poses, disks, np.array([[1, -1]]), 0.05)
    assert again.tolist() == [[-1, -1]]
