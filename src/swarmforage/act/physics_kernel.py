"""The act stage (motor, integration, contacts, collection) as one numba kernel.

``engine.Simulation.act`` runs it when numba is enabled (``accel``); it computes what
``physics`` computes, bit for bit: the same expressions in the same order (sin, cos,
hypot and ``%`` are the same functions in numba and numpy), contact pushes summed per
robot in increasing order of the other robot (``np.add.at`` over lexicographic pairs),
the motor lag's factor computed by numpy. Each trial is independent, so trials run in
parallel; within a trial, pairs come from a dense test for small swarms and from a cell
list (cells of one body diameter) for large ones.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import epuck
from ..accel import load_numba, parallel_enabled
from ..cells_kernel import DENSE_LIMIT, maybe_grid, near, neighbours
from .physics import OVERLAP_TOLERANCE, PUSH_ITERATIONS

nb = load_numba()

#: Layout of the ``prm`` array: sub-step [s], sub-steps, motor model (0 instant, 1 lag,
#: 2 limited), lag factor, acceleration bound per sub-step, body radius, arena half side,
#: squared collection radius, wheel speed limit, wheel radius, wheel distance, overlap
#: tolerance, push iterations.
(K_H, K_SUBSTEPS, K_MOTOR, K_LAG, K_ACCEL, K_RADIUS, K_HALF, K_COLLECT2, K_MAX_WHEEL,
 K_WHEEL_R, K_WHEEL_L, K_TOLERANCE, K_ITERATIONS) = range(13)
N_PARAMS = 13
#: Robot x disk counts up to which collection tests all pairs (physics._DENSE_COLLECT).
DENSE_COLLECT = 4096
#: Robots in a batch from which the kernel runs trials in parallel.
PARALLEL_ROBOTS = 2000

_jit = nb.njit(cache=True, error_model="numpy")


@_jit
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@_jit
def _clamp(xy, radius, half):
    for i in range(xy.shape[0]):
        xy[i, 0] = _clip(xy[i, 0], -half + radius, half - radius)
        xy[i, 1] = _clip(xy[i, 1], -half + radius, half - radius)


@_jit
def _resolve_contacts(previous, xy, radius, half, tolerance, iterations, near, push, stuck):
    """physics.resolve_contacts for one trial, in place on ``xy`` ``(N, 2)`` (``near``,
    ``push``, ``stuck``: scratch)."""
    n = xy.shape[0]
    dense = n <= DENSE_LIMIT
    _clamp(xy, radius, half)
    reach2 = (2 * radius - 0.0) * (2 * radius - 0.0)
    grid = maybe_grid(xy, 2 * radius, dense)  # a stand-in when dense: built once
    for iteration in range(iterations):
        if iteration > 0 and not dense:
            grid = maybe_grid(xy, 2 * radius, dense)
        any_pair = False
        push[:] = 0.0
        for i in range(n):
            count = neighbours(near, xy, i, grid, reach2, dense)
            for a in range(count):
                j = near[a]
                any_pair = True
                dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
                dist = math.hypot(dx, dy)
                if dist > 1e-12:
                    ux, uy = dx / max(dist, 1e-12), dy / max(dist, 1e-12)
                else:
                    ux, uy = (1.0 if i > j else -1.0), 0.0
                depth = 2 * radius - dist
                push[i, 0] += ux * (0.5 * depth)
                push[i, 1] += uy * (0.5 * depth)
        if not any_pair:
            return
        for i in range(n):
            xy[i, 0] += push[i, 0]
            xy[i, 1] += push[i, 1]
        _clamp(xy, radius, half)
    stuck[:] = False
    reach2 = (2 * radius - tolerance) * (2 * radius - tolerance)
    while True:
        if not dense:
            grid = maybe_grid(xy, 2 * radius, dense)
        bad = False
        for i in range(n):  # marking as we go is safe: the test reads positions only
            if not stuck[i] and neighbours(near, xy, i, grid, reach2, dense) > 0:
                bad = True
                stuck[i] = True
        if not bad:
            return
        for i in range(n):
            if stuck[i]:
                xy[i, 0], xy[i, 1] = previous[i, 0], previous[i, 1]


@_jit
def _integrate(x, y, theta, left, right, h, wheel_r, wheel_l):
    """physics.integrate for one robot: the new (x, y, heading)."""
    v = wheel_r * (left + right) / 2.0
    w = wheel_r * (right - left) / wheel_l
    turn = w * h
    if abs(turn) < 1e-9:
        dx = v * h * math.cos(theta + turn / 2)
        dy = v * h * math.sin(theta + turn / 2)
    else:
        dx = v / w * (math.sin(theta + turn) - math.sin(theta))
        dy = -v / w * (math.cos(theta + turn) - math.cos(theta))
    return x + dx, y + dy, (theta + turn + np.pi) % (2 * np.pi) - np.pi


@_jit
def act_trial(b, poses, wheels, command, disks, collected_by, collected_step, step, prm,
              newly):
    """The act stage of trial ``b`` (see :func:`act`)."""
    n = poses.shape[1]
    limit = prm[K_MAX_WHEEL]
    motor = int(prm[K_MOTOR])
    previous = np.empty((n, 2))
    xy = np.empty((n, 2))
    near = np.empty(max(n, 1), np.int64)
    push, stuck = np.empty((n, 2)), np.empty(n, np.bool_)
    for _ in range(int(prm[K_SUBSTEPS])):
        for i in range(n):
            for side in range(2):
                cmd = _clip(command[b, i, side], -limit, limit)
                now = wheels[b, i, side]
                if motor == 0:
                    new = cmd
                elif motor == 1:
                    new = cmd + (now - cmd) * prm[K_LAG]
                else:
                    new = now + _clip(cmd - now, -prm[K_ACCEL], prm[K_ACCEL])
                wheels[b, i, side] = _clip(new, -limit, limit)
            x, y, th = _integrate(poses[b, i, 0], poses[b, i, 1], poses[b, i, 2],
                                  wheels[b, i, 0], wheels[b, i, 1], prm[K_H], prm[K_WHEEL_R],
                                  prm[K_WHEEL_L])
            previous[i, 0], previous[i, 1] = poses[b, i, 0], poses[b, i, 1]
            xy[i, 0], xy[i, 1] = x, y
            poses[b, i, 2] = th
        _resolve_contacts(previous, xy, prm[K_RADIUS], prm[K_HALF], prm[K_TOLERANCE],
                          int(prm[K_ITERATIONS]), near, push, stuck)
        for i in range(n):
            poses[b, i, 0], poses[b, i, 1] = xy[i, 0], xy[i, 1]
    _collect(xy, disks[b], collected_by[b], collected_step[b], step, prm[K_COLLECT2],
             newly[b], near)


@_jit
def _act_serial(poses, wheels, command, disks, collected_by, collected_step, step, prm,
                newly):
    for b in range(poses.shape[0]):
        act_trial(b, poses, wheels, command, disks, collected_by, collected_step, step,
                  prm, newly)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def _act_parallel(poses, wheels, command, disks, collected_by, collected_step, step, prm,
                  newly):
    for b in nb.prange(poses.shape[0]):
        act_trial(b, poses, wheels, command, disks, collected_by, collected_step, step,
                  prm, newly)


def act(poses, wheels, command, disks, collected_by, collected_step, step, prm, newly):
    """One act stage for every trial, in place: ``wheels``, ``poses``, ``collected_by``,
    ``collected_step``; ``newly`` ``(B, D)`` gets the robot collecting each disk (-1).
    Trials run on numba's threads when there is enough work to pay for waking them
    (``PARALLEL_ROBOTS``): on a busy machine a parallel region waits for every thread."""
    big = poses.shape[0] * poses.shape[1] >= PARALLEL_ROBOTS
    run = _act_parallel if big and parallel_enabled() else _act_serial
    run(poses, wheels, command, disks, collected_by, collected_step, step, prm, newly)


@_jit
def _collect(xy, disks, collected_by, collected_step, step, limit, newly, close):
    """physics.collect_disks + the engine's bookkeeping for one trial (robots at ``xy``
    ``(N, 2)``; ``close``: scratch): a disk not yet collected goes to the nearest robot
    (lowest index on ties) closer than the radius."""
    n, d = xy.shape[0], disks.shape[0]
    dense = n * d <= DENSE_COLLECT
    grid = maybe_grid(xy, math.sqrt(limit), dense)
    for k in range(d):
        newly[k] = -1
        if collected_by[k] >= 0:
            continue
        best, best_d2 = -1, np.inf
        # every robot (small swarms), or the few a cell list finds around the disk
        count = n if dense else near(close, xy, disks[k, 0], disks[k, 1], -1, grid, limit,
                                     False)
        for a in range(count):
            i = a if dense else close[a]
            dx, dy = xy[i, 0] - disks[k, 0], xy[i, 1] - disks[k, 1]
            d2 = dx * dx + dy * dy
            if d2 < best_d2:  # increasing index: the first of equals wins
                best, best_d2 = i, d2
        if best >= 0 and best_d2 < limit:
            newly[k] = best
            collected_by[k] = best
            collected_step[k] = step


def act_on(state, command: np.ndarray, scenario) -> np.ndarray:
    """``engine.Simulation.act`` on the kernel: advances ``state`` (a ``WorldState``) by one
    step under ``command`` ``(B, N, 2)``; returns ``(B, D)`` the robot collecting each disk
    this step (-1 for none). New pose and wheel arrays, as the numpy path makes."""
    s = state
    prm = params(scenario.physics, scenario.robots.radius, scenario.arena.half,
                 scenario.disks.collect_radius)
    poses, wheels = s.poses.copy(), s.wheels.copy()
    newly = np.empty(s.collected_by.shape, dtype=np.int64)
    act(poses, wheels, np.ascontiguousarray(command, dtype=np.float64), s.disks_xy,
        s.collected_by, s.collected_step, s.step, prm, newly)
    s.poses, s.wheels = poses, wheels
    return newly


@functools.lru_cache(maxsize=32)
def params(ph, radius: float, half: float, collect_radius: float) -> np.ndarray:
    """The kernel's scalars (``prm``), each computed as the numpy path computes it."""
    h = ph.dt / ph.substeps
    prm = np.zeros(N_PARAMS)
    prm[K_H], prm[K_SUBSTEPS] = h, ph.substeps
    prm[K_MOTOR] = ("instant", "lag", "limited").index(ph.motor)
    prm[K_LAG] = np.exp(-h / ph.motor_time_constant)
    prm[K_ACCEL] = ph.max_wheel_acceleration * h
    prm[K_RADIUS], prm[K_HALF] = radius, half
    prm[K_COLLECT2] = collect_radius ** 2
    prm[K_MAX_WHEEL] = epuck.MAX_WHEEL_SPEED
    prm[K_WHEEL_R], prm[K_WHEEL_L] = epuck.WHEEL_RADIUS, epuck.WHEEL_DISTANCE
    prm[K_TOLERANCE], prm[K_ITERATIONS] = OVERLAP_TOLERANCE, PUSH_ITERATIONS
    prm.setflags(write=False)  # shared between simulations through the cache
    return prm
