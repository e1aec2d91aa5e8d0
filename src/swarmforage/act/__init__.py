"""Act: wheel motors, unicycle motion, contacts with walls and robots, then the items.

Robots are discs of one radius in a square arena. Items on the floor never collide with
anything; they are collected, picked up, carried, delivered and respawned from the robots'
positions after the contacts (``task.items``). Each concern has its module: ``motors`` (the motor models),
``motion`` (exact arcs), ``contacts`` (kinematic contacts; how the stage is chosen),
``rigid`` (the pymunk stage). :func:`act_batch` is the one dispatch point: kinematic
batches run :func:`act_trial` compiled, rigid ones the Python stage.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, NamedTuple

import numba
import numpy as np

from .. import epuck
from ..geometry import (square_scene, static_fields, static_of, static_scene,
                        with_static_scene)
from ..accel import jit, jit_inline, jit_parallel, parallel_enabled
from ..controllers.compiled import LED_FIRST, PAYLOAD_FIRST, command_width
from ..task.items import update_items
from .contacts import (OVERLAP_TOLERANCE, PUSH_ITERATIONS, KinematicContacts, make_contacts,
                       resolve)
from .motion import arc
from .motors import MOTOR_MODELS, wheel_speed

if TYPE_CHECKING:
    from ..arena import ArenaSpec, ObstacleSpec
    from ..scenario import PhysicsSpec
    from ..world import World

__all__ = ["ActParams", "act_params", "act_trial", "act_batch", "make_contacts",
           "LED_FIRST", "PAYLOAD_FIRST", "command_width",
           "KinematicContacts", "OVERLAP_TOLERANCE", "PUSH_ITERATIONS", "PARALLEL_ROBOTS"]

#: Robots in a batch from which the kinematic stage runs trials in parallel: on a busy
#: machine a parallel region waits for every thread, so small batches stay on one.
PARALLEL_ROBOTS = 2000



class _ActFields(NamedTuple):
    """The act stage's scalars (:func:`act_params`), then the walls and obstacles robots
    stay out of as ``static_*`` fields (``geometry.with_static_scene``)."""

    #: Sub-step [s]: ``physics.dt / physics.substeps``.
    h: float
    #: Sub-steps per control step (``physics.substeps``).
    substeps: int
    #: Motor model code (``motors.MOTOR_MODELS`` index of ``physics.motor``).
    motor: int
    #: Lag motor's factor per sub-step, ``exp(-h / physics.motor_time_constant)``.
    lag: float
    #: Limited motor's bound [rad/s] per sub-step: ``physics.max_wheel_acceleration * h``.
    accel: float
    #: Robot body radius [m] (``robots.radius``).
    radius: float
    #: Half the arena side [m] (``arena.half``).
    half: float
    #: Squared collection radius [m^2] (``disks.collect_radius ** 2``).
    collect2: float
    #: Wheel speed limit [rad/s] (``epuck.MAX_WHEEL_SPEED``).
    max_wheel: float
    #: Wheel radius [m] (``epuck.WHEEL_RADIUS``).
    wheel_radius: float
    #: Distance between the wheels [m] (``epuck.WHEEL_DISTANCE``).
    wheel_distance: float
    #: Overlap [m] tolerated after contact resolution (``contacts.OVERLAP_TOLERANCE``).
    tolerance: float
    #: Push iterations of contact resolution (``contacts.PUSH_ITERATIONS``).
    iterations: int
    #: ``(N,)`` bool: robot ``i`` carries the LED actuator (size 0: none does), whose
    #: colour the stage copies from ``command[b, i, LED_FIRST:LED_FIRST + 3]``.
    led_robots: np.ndarray


ActParams = with_static_scene(_ActFields, "ActParams")



@functools.lru_cache(maxsize=32)
def act_params(ph: PhysicsSpec, radius: float, half: float, collect_radius: float,
               arena: ArenaSpec | None = None, obstacles: tuple[ObstacleSpec, ...] = (),
               led_robots: bytes = b"") -> ActParams:
    """The :class:`ActParams` of physics ``ph``, body ``radius`` [m], arena ``half`` side
    [m], ``collect_radius`` [m], the static scene of ``arena`` and ``obstacles``
    (default: the bare square arena of side ``2 half``) and the robots carrying LEDs
    (``led_robots``: a bool per robot as bytes, ``Scenario.carries("leds").tobytes()``;
    empty: none); cached (they change only with the scene)."""
    h = ph.dt / ph.substeps
    return ActParams(
        h=h, substeps=int(ph.substeps), motor=MOTOR_MODELS.index(ph.motor),
        lag=float(np.exp(-h / ph.motor_time_constant)),
        accel=float(ph.max_wheel_acceleration * h), radius=float(radius), half=float(half),
        collect2=float(collect_radius ** 2), max_wheel=float(epuck.MAX_WHEEL_SPEED),
        wheel_radius=float(epuck.WHEEL_RADIUS), wheel_distance=float(epuck.WHEEL_DISTANCE),
        tolerance=OVERLAP_TOLERANCE, iterations=PUSH_ITERATIONS,
        led_robots=np.frombuffer(led_robots, np.bool_).copy(),
        **static_fields(square_scene(half) if arena is None
                        else static_scene(arena, obstacles)))


@jit
def _motors(b, wheels, command, prm):
    """Trial ``b``'s wheel speeds one sub-step on, in place."""
    for i in range(wheels.shape[1]):
        for side in range(2):
            wheels[b, i, side] = wheel_speed(wheels[b, i, side], command[b, i, side],
                                             prm.motor, prm.lag, prm.accel, prm.max_wheel)


@jit
def _actuators(b, world, command, prm):
    """Trial ``b``'s LED colours and broadcast payloads from its commands."""
    leds, payload = world.leds, world.payload
    for i in range(prm.led_robots.shape[0]):
        if prm.led_robots[i]:
            for c in range(3):
                leds[b, i, c] = min(max(command[b, i, LED_FIRST + c], 0.0), 1.0)
    for i in range(payload.shape[1]):
        for c in range(payload.shape[2]):
            payload[b, i, c] = command[b, i, PAYLOAD_FIRST + c]


@jit_inline
def act_trial(b, world, command, step, prm, items, keys, newly, events, count):
    """The kinematic act stage of trial ``b`` of ``world`` (a :class:`~swarmforage.world.
    World`), in place: per sub-step the motors, every robot's arc, contacts; then the
    items (``items``: ``task.items.ItemParams``; ``keys``: the trials' world stream keys)
    at ``step`` (``newly[b]``: the robot taking each item, -1), events appended to
    ``events[b]`` (``count[b]`` of them)."""
    poses, wheels = world.poses, world.wheels
    n = poses.shape[1]
    previous = np.empty((n, 2))
    xy = np.empty((n, 2))
    near = np.empty(max(n, 1), np.int64)
    push, stuck = np.empty((n, 2)), np.empty(n, np.bool_)
    _actuators(b, world, command, prm)
    for _ in range(prm.substeps):
        _motors(b, wheels, command, prm)
        for i in range(n):
            x, y, th = arc(poses[b, i, 0], poses[b, i, 1], poses[b, i, 2], wheels[b, i, 0],
                           wheels[b, i, 1], prm.h, prm.wheel_radius, prm.wheel_distance)
            previous[i, 0], previous[i, 1] = poses[b, i, 0], poses[b, i, 1]
            xy[i, 0], xy[i, 1] = x, y
            poses[b, i, 2] = th
        resolve(previous, xy, prm.radius, prm.half, prm.tolerance, prm.iterations, near,
                push, stuck, static_of(prm))
        for i in range(n):
            poses[b, i, 0], poses[b, i, 1] = xy[i, 0], xy[i, 1]
    update_items(b, xy, step, keys[b], world, items, prm.collect2, newly, near, events,
                 count)


@jit
def _act_serial(world, command, step, prm, items, keys, newly, events, count):
    for b in range(world.poses.shape[0]):
        act_trial(b, world, command, step, prm, items, keys, newly, events, count)


@jit_parallel
def _act_parallel(world, command, step, prm, items, keys, newly, events, count):
    for b in numba.prange(world.poses.shape[0]):
        act_trial(b, world, command, step, prm, items, keys, newly, events, count)


@jit
def _motors_batch(wheels, command, prm):
    for b in range(wheels.shape[0]):
        _motors(b, wheels, command, prm)


@jit
def _collect_batch(world, step, prm, items, keys, newly, events, count):
    near = np.empty(max(world.poses.shape[1], 1), np.int64)
    for b in range(world.poses.shape[0]):
        update_items(b, world.poses[b, :, :2].copy(), step, keys[b], world, items,
                     prm.collect2, newly, near, events, count)


def act_batch(world: World, command: np.ndarray, step: int, prm: ActParams, items,
              keys: np.ndarray, newly: np.ndarray, events: np.ndarray, count: np.ndarray,
              contacts) -> None:
    """One act stage (control step ``step``) for every trial of ``world``, in place:
    wheels, poses, the items (``items``: ``task.items.ItemParams``; ``keys`` ``(B,)``: the
    trials' world stream keys); ``newly`` ``(B, D)`` int64 gets the robot taking each item
    (-1), ``events`` ``(B, E, 4)`` the events (``count`` ``(B,)`` each trial's so far).
    ``command``: ``(B, N, W)`` float64 rows (:data:`LED_FIRST`); ``contacts``: :func:`make_contacts`'s
    stage. Kinematic: compiled, trials on numba's threads from ``PARALLEL_ROBOTS`` robots;
    rigid: per sub-step the motors, then ``contacts.move``; then the items."""
    poses = world.poses
    if isinstance(contacts, KinematicContacts):
        big = poses.shape[0] * poses.shape[1] >= PARALLEL_ROBOTS
        run = _act_parallel if big and parallel_enabled() else _act_serial
        run(world, command, step, prm, items, keys, newly, events, count)
        return
    for b in range(poses.shape[0]):
        _actuators(b, world, command, prm)
    for _ in range(prm.substeps):
        _motors_batch(world.wheels, command, prm)
        poses[...] = contacts.move(poses, world.wheels, prm.h)
    _collect_batch(world, step, prm, items, keys, newly, events, count)
