"""The range-and-bearing board: local messages with the sender's distance and bearing.

Each robot that carries the board broadcasts a payload of a few floats every step (its
controller writes them into ``command[b, i, PAYLOAD_FIRST:...]`` or ``Action.payload``;
the act stage copies them into ``WorldState.payload``). After the step, every carrier
receives the messages of the carriers within ``range`` of its centre: for each, the
sender's range [m] (centre to centre), bearing [rad] in the receiver's frame (0 ahead,
counter-clockwise positive, in (-pi, pi]) and payload, nearest first, at most
``max_messages`` of them (``rab_count`` says how many arrived in all).

Options: with ``line_of_sight`` a message arrives only if the segment between the two
centres crosses no wall of a polygon arena, no obstacle and no third robot's body (a disc
of ``robots.radius``); ``loss`` drops each message with that probability; ``range_noise``
multiplies the range by ``1 + range_noise * z`` (clamped at >= 0) and ``bearing_noise_deg``
adds ``z`` times that std to the bearing (wrapped to (-pi, pi]), ``z`` standard normal.
The kept messages are sorted by the *noisy* range (what the robot perceives), ties by
sender index; ``rab_count`` counts every message that arrived (after loss).

Random draws are counter-based (``swarmforage.draws``) on the world's streams
``rng.RAB_LOSS_STREAM``, ``RAB_RANGE_STREAM``, ``RAB_BEARING_STREAM``, one per (trial,
step, receiver, sender): the counter's index is the receiver (24 bits: fewer than 2^23
robots, as a normal draw uses two indices), the sender is mixed into the trial's key
(:func:`pair_key`), so a trial's messages do not depend on its batch, the order robots are
visited in or the thread count, and large swarms cannot overflow the index. The step is
that of the sensed state (0 at reset, ``s`` after step ``s - 1``).

Cost: small swarms (up to ``neighbours.DENSE_LIMIT``) test every pair; larger ones use a
cell list of cell ``range + radius`` (``neighbours``), so the work grows like N; both visit
senders in increasing index order and give the same bits.

Hardware: the e-puck range & bearing board (Gutierrez et al., ICRA 2009: 12 IR
emitter/receiver pairs, up to 80 cm, 16-bit messages); ARGoS's range_and_bearing sensor
is the same abstraction (its noise: a Gaussian on range and bearing, and a packet drop
probability).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..accel import jit, jit_inline
from ..draws import _M1, _mix, normal, uniform
from ..geometry import nearest_on_segment, static_fields, static_scene, with_static_scene
from ..neighbours import DENSE_LIMIT, maybe_grid, near
from ..rng import RAB_BEARING_STREAM, RAB_LOSS_STREAM, RAB_RANGE_STREAM
from ..schema import option

#: Most payload floats and kept messages per robot (bounds of the options).
MAX_PAYLOAD, MAX_MESSAGES = 16, 64


@dataclass(frozen=True)
class RangeBearingSpec:
    """The range-and-bearing board (``robots.range_and_bearing``)."""

    enabled: bool = option(False, help="whether the robots carry the range-and-bearing "
                           "board")
    range: float = option(0.8, low=0.0, low_open=True, high=100.0, unit="m",
                          help="largest centre distance at which a message arrives",
                          source="Gutierrez et al. 2009: up to 80 cm")
    payload: int = option(2, low=0, high=MAX_PAYLOAD, unit="floats",
                          help="numbers each robot broadcasts per step")
    max_messages: int = option(8, low=1, high=MAX_MESSAGES,
                               help="messages kept per robot and step, nearest first")
    line_of_sight: bool = option(False, help="a message arrives only if the segment "
                                 "between the centres crosses no wall, obstacle or third "
                                 "robot", source="the board is infrared: light is blocked "
                                 "(Gutierrez et al. 2009)")
    range_noise: float = option(0.0, low=0.0, high=1.0, unit="fraction of the range",
                                help="relative std of the Gaussian range noise (0 = off)",
                                source="our choice; ARGoS models a Gaussian range noise")
    bearing_noise_deg: float = option(0.0, low=0.0, high=180.0, unit="deg",
                                      help="std of the Gaussian bearing noise (0 = off)",
                                      source="our choice; ARGoS models a Gaussian bearing "
                                             "noise")
    loss: float = option(0.0, low=0.0, high=1.0, unit="probability",
                         help="probability that a message is dropped (0 = none)",
                         source="our choice; ARGoS's packet_drop_prob")


class _RangeBearingFields(NamedTuple):
    """What the range-and-bearing kernels read; then the static scene as ``static_*``
    fields (``geometry.with_static_scene``), for line of sight."""

    #: ``(N,)`` bool, robot ``i`` carries the board.
    carried: np.ndarray
    #: Range [m].
    range: float
    #: Robot body radius [m]: a third robot blocks the line of sight as a disc this wide.
    radius: float
    #: Whether messages need a free line of sight.
    line_of_sight: bool
    #: Relative std of the range noise.
    range_noise: float
    #: Std of the bearing noise [rad].
    bearing_noise: float
    #: Probability that a message is dropped.
    loss: float
    #: ``(B,)`` uint64 the world's stream keys of the batch's trials (``Simulation.rng``;
    #: unused, and may be empty, when there is neither noise nor loss).
    keys: np.ndarray


RangeBearingParams = with_static_scene(_RangeBearingFields, "RangeBearingParams")


def range_bearing_params(scenario, keys: np.ndarray | None = None) -> RangeBearingParams:
    """The kernels' inputs for ``scenario``; ``keys``: the world's stream keys of the
    batch (``Simulation.rng.keys``), needed when the board is noisy or lossy."""
    spec = scenario.robots.range_and_bearing
    noisy = spec.range_noise > 0 or spec.bearing_noise_deg > 0 or spec.loss > 0
    if keys is None:
        if noisy and spec.enabled:
            raise ValueError("a noisy or lossy board needs the trials' keys")
        keys = np.zeros(0, np.uint64)
    return RangeBearingParams(
        carried=scenario.carries("range_and_bearing"), range=float(spec.range),
        radius=float(scenario.robots.radius), line_of_sight=bool(spec.line_of_sight),
        range_noise=float(spec.range_noise),
        bearing_noise=float(np.deg2rad(spec.bearing_noise_deg)), loss=float(spec.loss),
        keys=np.ascontiguousarray(keys, np.uint64),
        **static_fields(static_scene(scenario.arena, tuple(scenario.obstacles))))


def sizes(scenario) -> tuple[int, int]:
    """(kept messages K, payload floats P) of the observation: (0, 0) when no robot
    carries the board."""
    rab = scenario.robots.range_and_bearing
    return (rab.max_messages, rab.payload) if rab.enabled else (0, 0)


@jit
def pair_key(key, sender):
    """The key of the draws of messages from ``sender`` (mixed into the trial's ``key``,
    so the counter's 24 index bits hold only the receiver)."""
    return _mix(key + np.uint64(sender + 1) * _M1)


@jit
def trial_grid(b, poses, prm, dense):
    """What :func:`read_robot` shares across the robots of trial ``b``: their positions
    and their cell list of cell ``range + radius`` (a stand-in when ``dense``)."""
    xy = poses[b, :, :2].copy()
    return xy, maybe_grid(xy, prm.range + prm.radius, dense)


@jit
def _segments_cross(ax, ay, bx, by, cx, cy, dx, dy):
    """Whether segments a-b and c-d share a point (parallel ones: never, a grazing
    line of sight along a wall passes)."""
    rx, ry, sx, sy = bx - ax, by - ay, dx - cx, dy - cy
    den = rx * sy - ry * sx
    if den == 0.0:
        return False
    qx, qy = cx - ax, cy - ay
    t = (qx * sy - qy * sx) / den
    u = (qx * ry - qy * rx) / den
    return 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0


@jit
def _disc_blocks(ax, ay, bx, by, cx, cy, r):
    """Whether the disc of radius ``r`` at ``(cx, cy)`` cuts segment a-b."""
    px, py = nearest_on_segment(cx, cy, ax, ay, bx, by)
    return (cx - px) ** 2 + (cy - py) ** 2 < r * r


@jit
def _static_blocks(prm, ax, ay, bx, by):
    """Whether a polygon arena's wall or an obstacle (box sides, cylinders) cuts a-b."""
    if not prm.static_solid:
        return False
    seg, cir = prm.static_segments, prm.static_circles
    for k in range(seg.shape[0]):
        if _segments_cross(ax, ay, bx, by, seg[k, 0], seg[k, 1], seg[k, 2], seg[k, 3]):
            return True
    for q in range(cir.shape[0]):
        if _disc_blocks(ax, ay, bx, by, cir[q, 0], cir[q, 1], cir[q, 2]):
            return True
    return False


@jit
def read_robot(b, i, step, poses, payload, prm, count, rng, bearing, pay, sender, near_,
               xy, grid, dense):
    """Robot ``i`` of trial ``b``'s received messages into the ``rab_*`` arrays (senders
    visited in increasing index order; nearest first by the noisy range, ties by sender
    index). ``near_``: scratch of at least N indices; ``xy``, ``grid``:
    :func:`trial_grid`; ``dense``: test every pair instead of the cell list."""
    kept = rng.shape[2]
    for k in range(kept):
        rng[b, i, k] = 0.0
        bearing[b, i, k] = 0.0
        sender[b, i, k] = -1
        for c in range(pay.shape[3]):
            pay[b, i, k, c] = 0.0
    count[b, i] = 0
    if not prm.carried[i]:
        return
    robots = poses.shape[1]
    x, y, th = poses[b, i, 0], poses[b, i, 1], poses[b, i, 2]
    reach2 = prm.range * prm.range
    blockers = prm.range + prm.radius  # a third robot this near can cut a line of sight
    found = near(near_, xy, x, y, i, grid, blockers * blockers, dense) if robots > 1 else 0
    noisy = prm.range_noise > 0.0 or prm.bearing_noise > 0.0
    n = 0
    for a in range(found):
        j = near_[a]
        if not prm.carried[j]:
            continue
        dx, dy = poses[b, j, 0] - x, poses[b, j, 1] - y
        d2 = dx * dx + dy * dy
        if d2 > reach2:
            continue
        key = pair_key(prm.keys[b], j) if (noisy or prm.loss > 0.0) else np.uint64(0)
        if prm.loss > 0.0 and uniform(key, RAB_LOSS_STREAM, step, i) < prm.loss:
            continue
        if prm.line_of_sight:
            xj, yj = poses[b, j, 0], poses[b, j, 1]
            blocked = _static_blocks(prm, x, y, xj, yj)
            for c in range(found):
                m = near_[c]
                if blocked:
                    break
                if m != j:
                    blocked = _disc_blocks(x, y, xj, yj, poses[b, m, 0], poses[b, m, 1],
                                           prm.radius)
            if blocked:
                continue
        n += 1
        d = math.sqrt(d2)
        a_ = math.atan2(dy, dx) - th
        if prm.range_noise > 0.0:
            d = max(d * (1.0 + prm.range_noise
                         * normal(key, RAB_RANGE_STREAM, step, i, robots)), 0.0)
        if prm.bearing_noise > 0.0:
            a_ += prm.bearing_noise * normal(key, RAB_BEARING_STREAM, step, i, robots)
        a_ = math.atan2(math.sin(a_), math.cos(a_))
        if a_ <= -math.pi:
            a_ += 2.0 * math.pi
        # insertion into the kept slots, nearest first (a later sender loses ties)
        slot = min(n - 1, kept)
        while slot > 0 and rng[b, i, slot - 1] > d:
            if slot < kept:
                rng[b, i, slot] = rng[b, i, slot - 1]
                bearing[b, i, slot] = bearing[b, i, slot - 1]
                sender[b, i, slot] = sender[b, i, slot - 1]
                for c in range(pay.shape[3]):
                    pay[b, i, slot, c] = pay[b, i, slot - 1, c]
            slot -= 1
        if slot < kept:
            rng[b, i, slot] = d
            bearing[b, i, slot] = a_
            sender[b, i, slot] = j
            for c in range(pay.shape[3]):
                pay[b, i, slot, c] = payload[b, j, c]
    count[b, i] = n


@jit_inline
def read_trial(b, step, poses, payload, prm, count, rng, bearing, pay, sender, near_,
               dense):
    """:func:`read_robot` for every robot of trial ``b`` (nothing without the board).
    Inlined, so a scene without the board makes no call: the call alone, passing every
    array, cost the paper's scene about 0.2 us a trial-step."""
    if rng.shape[2] > 0:
        _read_robots(b, step, poses, payload, prm, count, rng, bearing, pay, sender,
                     near_, dense)


@jit
def _read_robots(b, step, poses, payload, prm, count, rng, bearing, pay, sender, near_,
                 dense):
    xy, grid = trial_grid(b, poses, prm, dense)
    for i in range(poses.shape[1]):
        read_robot(b, i, step, poses, payload, prm, count, rng, bearing, pay, sender,
                   near_, xy, grid, dense)


@jit
def read(step, poses, payload, prm, count, rng, bearing, pay, sender, dense):
    """:func:`read_trial` for every trial (the step-by-step path)."""
    near_ = np.empty(max(poses.shape[1], 1), np.int64)
    for b in range(poses.shape[0]):
        read_trial(b, step, poses, payload, prm, count, rng, bearing, pay, sender, near_,
                   dense)


class Messages(NamedTuple):
    """What :func:`receive` returns: the ``rab_*`` fields of the observation."""

    count: np.ndarray
    range: np.ndarray
    bearing: np.ndarray
    payload: np.ndarray
    sender: np.ndarray


def receive(poses: np.ndarray, payload: np.ndarray, prm: RangeBearingParams, kept: int,
            step: int = 0, dense: bool | None = None) -> Messages:
    """Every robot's messages for ``poses`` ``(B, N, 3)`` and broadcasts ``payload``
    ``(B, N, P)``, ``kept`` slots each (``dense``: force the all-pairs test or the cell
    list; default by swarm size): the Python face of :func:`read`."""
    poses = np.ascontiguousarray(poses, np.float64)
    payload = np.ascontiguousarray(payload, np.float64)
    b, n = poses.shape[:2]
    out = Messages(np.zeros((b, n), np.int32), np.zeros((b, n, kept)),
                   np.zeros((b, n, kept)), np.zeros((b, n, kept, payload.shape[2])),
                   np.full((b, n, kept), -1, np.int32))
    read(step, poses, payload, prm, out.count, out.range, out.bearing, out.payload,
         out.sender, n <= DENSE_LIMIT if dense is None else bool(dense))
    return out
