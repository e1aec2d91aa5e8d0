"""Act: wheel motors, unicycle integration, contacts with walls and robots, disk collection.

Robots are discs of one radius in a square arena. Disks on the floor never collide with
anything; they are collected when a robot centre comes within the collection radius.
How robots move in contact is ``physics.contacts``: kinematic (exact arcs, then overlaps
pushed apart; the default, here) or rigid (discs with mass, ``contacts_rigid``), both
behind :func:`make_contacts`.
"""

from __future__ import annotations

import numpy as np

from .. import epuck
from ..errors import ConfigError
from ..neighbours import pairs_between, pairs_within
from ..scenario import PhysicsSpec

#: Largest overlap [m] tolerated after contact resolution (then moves are undone).
OVERLAP_TOLERANCE = 1e-9
#: Jacobi iterations of pushing overlapping robots apart.
PUSH_ITERATIONS = 8
#: Robot x disk counts up to which collection tests all pairs (above: a cell list).
_DENSE_COLLECT = 4096


def motor_response(actual: np.ndarray, command: np.ndarray, dt: float,
                   spec: PhysicsSpec) -> np.ndarray:
    """Wheel speeds ``(B, N, 2)`` [rad/s] after ``dt`` under the chosen motor model.

    instant: the command at once (V-REP velocity-mode joints with ample torque; default).
    lag: first-order lag with ``motor_time_constant`` (exact discretisation).
    limited: the change bounded by ``max_wheel_acceleration * dt``.
    """
    if spec.motor == "instant":
        return command.copy()
    if spec.motor == "lag":
        return command + (actual - command) * np.exp(-dt / spec.motor_time_constant)
    step = spec.max_wheel_acceleration * dt
    return actual + np.clip(command - actual, -step, step)


def integrate(poses: np.ndarray, wheels: np.ndarray, dt: float) -> np.ndarray:
    """Poses ``(B, N, 3)`` after driving ``wheels`` [rad/s] for ``dt`` [s] (exact arcs)."""
    v, w = epuck.body_velocity(wheels)
    theta = poses[..., 2]
    turn = w * dt
    straight = np.abs(turn) < 1e-9
    safe_w = np.where(straight, 1.0, w)
    dx = np.where(straight, v * dt * np.cos(theta + turn / 2),
                  v / safe_w * (np.sin(theta + turn) - np.sin(theta)))
    dy = np.where(straight, v * dt * np.sin(theta + turn / 2),
                  -v / safe_w * (np.cos(theta + turn) - np.cos(theta)))
    out = np.empty_like(poses)
    out[..., 0] = poses[..., 0] + dx
    out[..., 1] = poses[..., 1] + dy
    out[..., 2] = (theta + turn + np.pi) % (2 * np.pi) - np.pi
    return out


def _clamp_to_arena(xy: np.ndarray, radius: float, half: float) -> np.ndarray:
    return np.clip(xy, -half + radius, half - radius)


def _touching(xy: np.ndarray, radius: float, tolerance: float = 0.0):
    """Ordered pairs ``(b, i, j)`` overlapping by more than ``tolerance``, their unit
    separation vectors ``(P, 2)`` (from j to i) and overlap depths ``(P,)``."""
    b, i, j = pairs_within(xy, 2 * radius - tolerance)
    delta = xy[b, i] - xy[b, j]
    dist = np.hypot(delta[:, 0], delta[:, 1])
    # Coincident centres get a fixed direction: +x for the higher index.
    unit = np.where(dist[:, None] > 1e-12, delta / np.maximum(dist, 1e-12)[:, None],
                    np.stack([np.sign(i - j).astype(float), np.zeros(i.size)], axis=-1))
    return (b, i, j), unit, 2 * radius - dist


def resolve_contacts(previous_xy: np.ndarray, xy: np.ndarray, radius: float,
                     half: float) -> np.ndarray:
    """Positions ``(B, N, 2)`` with no robot overlapping another or crossing a wall.

    Overlapping pairs are pushed apart along their centre line, each by half the overlap,
    for a few Jacobi iterations; robots still overlapping after that get their move undone
    (their previous positions, non-overlapping by induction, are restored), which always
    terminates with a valid state.
    """
    xy = _clamp_to_arena(xy, radius, half)
    for _ in range(PUSH_ITERATIONS):
        (b, i, _), unit, depth = _touching(xy, radius)
        if not b.size:
            return xy
        push = np.zeros_like(xy)
        np.add.at(push, (b, i), unit * (0.5 * depth)[:, None])
        xy = _clamp_to_arena(xy + push, radius, half)
    stuck = np.zeros(xy.shape[:2], dtype=bool)
    while True:
        (b, i, _), _, _ = _touching(xy, radius, OVERLAP_TOLERANCE)
        bad = np.zeros_like(stuck)
        bad[b, i] = True
        bad &= ~stuck
        if not bad.any():
            return xy
        stuck |= bad
        xy = np.where(stuck[..., None], previous_xy, xy)


class KinematicContacts:
    """``physics.contacts = "kinematic"``: each robot drives its exact arc, then overlaps
    are pushed apart (:func:`resolve_contacts`); robots have no mass."""

    def __init__(self, radius: float, half: float) -> None:
        self.radius, self.half = radius, half

    def move(self, poses: np.ndarray, wheels: np.ndarray, h: float) -> np.ndarray:
        """Poses ``(B, N, 3)`` after driving ``wheels`` [rad/s] for ``h`` [s] in contact."""
        moved = integrate(poses, wheels, h)
        moved[..., :2] = resolve_contacts(poses[..., :2], moved[..., :2], self.radius,
                                          self.half)
        return moved


def rigid_contacts_class(key: str = "physics.contacts") -> type:
    """``contacts_rigid.RigidContacts``, or a ConfigError at ``key`` when pymunk (the
    optional ``rigid`` extra) is not installed."""
    try:
        from .rigid import RigidContacts
    except ModuleNotFoundError as err:
        if err.name != "pymunk":
            raise
        raise ConfigError(key, "'rigid' needs pymunk, which is not installed",
                          allowed="kinematic; or rigid after `pip install swarmforage[rigid]`",
                          value="rigid") from None
    return RigidContacts


def make_contacts(spec: PhysicsSpec, poses: np.ndarray, radius: float, half: float):
    """The contacts stage ``spec.contacts`` names for a batch starting at ``poses``
    ``(B, N, 3)``: an object whose ``move(poses, wheels, h)`` gives the poses after ``h``."""
    if spec.contacts == "rigid":
        return rigid_contacts_class()(poses, radius, half)
    return KinematicContacts(radius, half)


def collect_disks(poses: np.ndarray, disks_xy: np.ndarray, collected_by: np.ndarray,
                  collect_radius: float) -> np.ndarray:
    """Which robot newly collects each disk: ``(B, D)`` int, -1 for none.

    A disk not yet collected is collected by the nearest robot whose centre is within
    ``collect_radius`` of the disk centre (assignment; the scene's disk scripts).
    """
    robots, disks = poses.shape[1], disks_xy.shape[1]
    limit = collect_radius ** 2
    if robots * disks <= _DENSE_COLLECT:
        d = poses[:, :, None, :2] - disks_xy[:, None, :, :]
        dist2 = d[..., 0] ** 2 + d[..., 1] ** 2  # (B, N, D)
        nearest = dist2.argmin(axis=1)
        close = np.take_along_axis(dist2, nearest[:, None, :], axis=1)[:, 0] < limit
        return np.where(close & (collected_by < 0), nearest, -1)
    # the same rule over the few robot-disk pairs a cell list finds (nearest, then lowest index)
    t, d, r = pairs_between(disks_xy, poses[..., :2], collect_radius * (1 + 1e-9))
    delta = poses[t, r, :2] - disks_xy[t, d]
    dist2 = delta[:, 0] ** 2 + delta[:, 1] ** 2
    t, d, r, dist2 = t[dist2 < limit], d[dist2 < limit], r[dist2 < limit], dist2[dist2 < limit]
    order = np.lexsort((r, dist2, d, t))
    first = np.r_[True, (t[order][1:] != t[order][:-1]) | (d[order][1:] != d[order][:-1])]
    pick = order[first]
    newly = np.full(collected_by.shape, -1, dtype=np.int64)
    newly[t[pick], d[pick]] = r[pick]
    return np.where(collected_by < 0, newly, -1)
