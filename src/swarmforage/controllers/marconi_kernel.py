"""The paper's controller (``marconi.Marconi2019``) as a numba kernel: the same decisions
and the same wheel speeds, bit for bit.

``decide`` does everything per robot: eq. 3's sums in numpy's order, Table I's states,
the random draws of ``rng.TrialRandom`` re-done with the same SplitMix64 arithmetic, eq. 4
with ``portable_math.atan`` (the numpy path's ``arctan``, bit for bit) and eq. 2 with the
clamp. ``decide_robot`` is one robot of it, for kernels that run whole trials.
"""

from __future__ import annotations

import numpy as np

from ..accel import load_numba
from ..portable_math import atan

nb = load_numba()

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_INDEX_BITS = np.uint64(24)
_COLOUR_GREEN = 2
#: ``opt`` array: foraging (0/1), stop threshold, max speed, random-turn scale
#: (gain * no-blob angle), no-detection reading, aggregation rebound "paper" (0/1),
#: e-puck memory "paper" (0/1), sample period, wheel distance, wheel radius, speed limit,
#: left wheel gets +omega L (0/1).
(O_FORAGING, O_STOP, O_SPEED, O_RANDOM, O_NO_DETECTION, O_AGG_REBOUND, O_MEMORY_PAPER,
 O_PERIOD, O_WHEEL_L, O_WHEEL_R, O_LIMIT, O_LEFT_PLUS) = range(12)
N_OPTIONS = 12

_jit = nb.njit(cache=True, error_model="numpy")
_atan = _jit(atan)


@_jit
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@_jit
def _choice3(key, stream, step, index):
    """``TrialRandom.choice3`` for one draw: the trial's ``key``, ``stream``, ``step`` and
    the draw's ``index`` within the step."""
    k = _mix(key ^ (np.uint64(stream + 1) * _M2))
    counter = (np.uint64(step) << _INDEX_BITS) + np.uint64(index)
    bits = _mix(_mix(k + (counter + np.uint64(1)) * _GAMMA))
    u = float(bits >> np.uint64(11)) * (1.0 / (1 << 53))
    return np.floor(u * 3.0) - 1.0


@_jit
def _biggest(b, i, valid, size, x, y, mask_kind, orient, colour):
    """``marconi.biggest`` for robot (b, i): (found, x, y) of the first largest blob of
    the kind asked (0: e-puck blobs, orientation != 0; 1: green blobs)."""
    best, best_size = 0, -np.inf
    found = False
    for k in range(valid.shape[2]):
        ok = valid[b, i, k] and (orient[b, i, k] != 0 if mask_kind == 0
                                 else colour[b, i, k] == _COLOUR_GREEN)
        if ok:
            found = True
            if size[b, i, k] > best_size:
                best, best_size = k, size[b, i, k]
    return found, x[b, i, best], y[b, i, best]


@_jit
def decide_robot(b, i, prox, valid, size, orient, xs, ys, colour, weights, key, step,
                 w_stream, front_stream, opt, flag, state, wheels):
    """Table I for robot (b, i): its state into ``state[b, i]``, its wheel commands (eq. 2
    with the clamp, ``epuck.wheel_speeds``) into ``wheels[b, i]``; updates the e-puck
    memory ``flag[b, i]``. ``key``: the trial's random key."""
    num, den, obstacle = 0.0, 0.0, False
    for s in range(6):
        d = prox[b, i, s]
        num = d * weights[s] if s == 0 else num + d * weights[s]
        den = d if s == 0 else den + d
        obstacle = obstacle or d != opt[O_NO_DETECTION]
    alpha_r = num / den
    front = False
    for s in range(1, 5):
        front = front or prox[b, i, s] < opt[O_STOP]
    vx = 0.0 if front else opt[O_SPEED]
    random_alpha = opt[O_RANDOM] * _choice3(key, w_stream, step, i)
    seen, ex, ey = _biggest(b, i, valid, size, xs, ys, 0, orient, colour)
    flag[b, i] = flag[b, i] or seen
    if opt[O_FORAGING] > 0:
        if front and alpha_r == 0:
            alpha_r = np.pi * _choice3(key, front_stream, step, i)
        green, gx, gy = _biggest(b, i, valid, size, xs, ys, 1, orient, colour)
        if obstacle:
            state[b, i], alpha = 2, alpha_r
        elif green:
            state[b, i], alpha = 1, _atan((gx - 0.5) / (gy - 0.0))
        else:
            state[b, i], alpha = 4, random_alpha
    else:
        lost = random_alpha if opt[O_MEMORY_PAPER] > 0 or flag[b, i] else 0.0
        if obstacle and opt[O_AGG_REBOUND] > 0:
            state[b, i], alpha = 2, alpha_r
        elif seen:
            state[b, i], alpha = 3, _atan((ex - 0.5) / (ey - 0.0))
        else:
            state[b, i], alpha = 4, lost
    omega = alpha / opt[O_PERIOD]
    plus = (2.0 * vx + omega * opt[O_WHEEL_L]) / (2.0 * opt[O_WHEEL_R])
    minus = (2.0 * vx - omega * opt[O_WHEEL_L]) / (2.0 * opt[O_WHEEL_R])
    left, right = (plus, minus) if opt[O_LEFT_PLUS] > 0 else (minus, plus)
    limit = opt[O_LIMIT]
    wheels[b, i, 0] = min(max(left, -limit), limit)
    wheels[b, i, 1] = min(max(right, -limit), limit)


@_jit
def decide(prox, valid, size, orient, xs, ys, colour, weights, keys, step, w_stream,
           front_stream, opt, flag, state, wheels):
    """:func:`decide_robot` for every robot of every trial."""
    for b in range(prox.shape[0]):
        for i in range(prox.shape[1]):
            decide_robot(b, i, prox, valid, size, orient, xs, ys, colour, weights, keys[b],
                         step, w_stream, front_stream, opt, flag, state, wheels)
