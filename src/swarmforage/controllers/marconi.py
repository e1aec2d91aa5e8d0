"""The paper's controller: the Mealy DFSM of Loma Marconi (2019), Table I and eqs. 2-5.

States (Table I): Behaviour (B) picks avoider for t <= 60 s, follower after; Foraging (F)
steers to the biggest green blob (eq. 4); Rebound (R) steers by the proximity sensors
(eq. 3); Aggregation (A) steers to the biggest e-puck blob (eq. 4); Random (Ra) turns at
random when nothing is seen (eq. 5). B is left within the same step, so the state reported
per step is the one whose output drove the wheels: F, R, A or Ra.

Where the paper's text and its appendix code differ, an option chooses (reference notes):

========================  ===============================  ================================
option                    "paper" (text)                   "code" (appendix)
========================  ===============================  ================================
aggregation_rebound       Table I: an obstacle seen while   lines 203-211: only the e-puck
                          aggregating drives alpha_R        search angle drives
random_turn               eq. 5: alpha * w                  lines 158-159, 205-206:
                                                            2 * alpha * w
epuck_memory              Table I: "eP not seen" means      lines 105-109, 208-209:
                          not seen this step                ``flagEPuck`` set at the first
                                                            sighting, never cleared; before
                                                            it, alpha_e = 0 (straight on)
wheel_equations           eq. 2: the right wheel gets       lines 215-216: the left wheel
                          +omega L                          gets +omega L
========================  ===============================  ================================

Defaults are the paper's text, except ``wheel_equations = "code"``: with the decoded sensor
layout (sensor 1 on the left) and image x growing to the right, the text's eq. 2 steers the
avoider into obstacles and away from blobs, which contradicts the paper's own results; the
code's equations turn right for positive alpha, toward a blob right of the image centre and
away from an obstacle on the left. With no blob seen, alpha_C is atan((0 - 0.5)/(0 - 0)) =
-pi/2 from the code's placeholder arrays (lines 76-81, 155), which eq. 5 then scales.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import epuck
from ..accel import jit, jit_inline
from ..portable_math import atan
from ..sense.camera.spec import COLOUR_GREEN
from ..schema import option
from . import register
from .compiled import CompiledController, choice3

FORAGING, REBOUND, AGGREGATION, RANDOM = 1, 2, 3, 4

#: Random streams (see swarmforage.rng): w of eq. 5 and the symmetric-obstacle fix (line 178).
_W_STREAM, _FRONT_STREAM = 101, 102
#: Rebound: N = 6 sensors (1..6), alpha0 = pi / N (appendix line 18, eq. 3).
_N_REBOUND = 6
_ALPHA0 = np.pi / _N_REBOUND
_AVOIDER_WEIGHTS = _ALPHA0 * np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])  # line 133
#: No-blob placeholder angle: atan((0 - 0.5) / (0 - 0)) (appendix lines 76-81, 155).
_NO_BLOB_ALPHA = -np.pi / 2
_VARIANT = ("paper", "code")
_atan = jit(atan)


@dataclass(frozen=True)
class MarconiOptions:
    switch_time: float = option(60.0, low=0.0, unit="s",
                                help="avoider/foraging until this time, then follower/"
                                     "aggregation", source="appendix line 32 (timeSimul)")
    sample_period: float = option(0.2, low=0.0, low_open=True, high=10.0, unit="s",
                                  help="T in omega = alpha / T",
                                  source="appendix line 14; paper section II-A")
    max_speed: float = option(epuck.MAX_LINEAR_SPEED, low=0.0, high=1.0, unit="m/s",
                              help="forward speed Vx", source="appendix line 27")
    stop_threshold: float = option(0.015, low=0.0, high=1.0, unit="m",
                                   help="a front sensor (2-5) closer than this stops the "
                                        "robot", source="appendix lines 171-187")
    aggregation_rebound: str = option("paper", choices=_VARIANT,
                                      help="paper: Rebound (follower) also drives while "
                                           "aggregating; code: only the e-puck search")
    random_turn: str = option("paper", choices=_VARIANT,
                              help="paper: alpha * w (eq. 5); code: 2 * alpha * w")
    epuck_memory: str = option("paper", choices=_VARIANT,
                               help="paper: an e-puck counts as seen only while seen; code: "
                                    "the never-cleared flagEPuck")
    wheel_equations: str = option("code", choices=_VARIANT,
                                  help="code: left wheel gets +omega L (positive alpha turns "
                                       "right); paper: eq. 2 as printed")


class MarconiParams(NamedTuple):
    """The options as the compiled decision reads them (each as its option, or as noted)."""

    switch_time: float      # [s]
    stop_threshold: float   # [m]
    max_speed: float        # [m/s]
    random_turn: float      # eq. 5's gain times the no-blob angle [rad]
    no_detection: float     # the proximity sensors' no-detection reading [m]
    rebound_aggregating: bool  # aggregation_rebound == "paper"
    memory_this_step: bool  # epuck_memory == "paper"
    sample_period: float    # [s]
    left_gets_plus: bool    # wheel_equations == "code"
    avoider: np.ndarray     # eq. 3's weights alpha_i while foraging (line 133)
    follower: np.ndarray    # ... and after the switch (lines 132-136: the negated ones)


@jit_inline
def _biggest(valid, size, x, y, orientation, colour, b, i, epucks):
    """The first largest blob of robot (b, i) of the kind asked (appendix ``bigBlob``,
    lines 45-53): e-puck blobs (orientation != 0, line 105) or green ones: (found, x, y).
    Takes the observation's arrays, not the record: an array taken out of a record in a
    loop costs numba a reference count each time."""
    best, best_size, found = 0, -np.inf, False
    for k in range(valid.shape[2]):
        ok = valid[b, i, k] and (orientation[b, i, k] != 0 if epucks
                                 else colour[b, i, k] == COLOUR_GREEN)
        if ok:
            found = True
            if size[b, i, k] > best_size:
                best, best_size = k, size[b, i, k]
    return found, x[b, i, best], y[b, i, best]


@jit
def decide(p, obs, b, i, step, time, memory, key, command):
    """Table I for robot (b, i): eq. 3's sums in order, the states, eq. 4 (by
    ``portable_math.atan``, the same bits on every CPU) and eq. 2 with the e-puck's clamp.
    ``memory[b, i, 0]`` is the appendix's ``flagEPuck`` (1 once an e-puck was seen)."""
    foraging = time <= p.switch_time  # Behaviour state (lines 127-129)
    weights = p.avoider if foraging else p.follower
    prox, valid, size = obs.proximity, obs.blob_valid, obs.blob_size
    xs, ys, orient, colour = obs.blob_x, obs.blob_y, obs.blob_orientation, obs.blob_colour
    num, den, obstacle = 0.0, 0.0, False
    for s in range(_N_REBOUND):
        d = prox[b, i, s]
        num = d * weights[s] if s == 0 else num + d * weights[s]
        den = d if s == 0 else den + d
        obstacle = obstacle or d != p.no_detection  # lines 190-194
    alpha_r = num / den
    front = False
    for s in range(1, 5):  # lines 175, 184
        front = front or prox[b, i, s] < p.stop_threshold
    vx = 0.0 if front else p.max_speed
    random_alpha = p.random_turn * choice3(key, _W_STREAM, step, i)
    seen, ex, ey = _biggest(valid, size, xs, ys, orient, colour, b, i, True)
    if seen:
        memory[b, i, 0] = 1.0  # flagEPuck is set during foraging too (line 109)
    if foraging:
        if front and alpha_r == 0:  # symmetric obstacle ahead: alpha_R = pi * w (line 178)
            alpha_r = np.pi * choice3(key, _FRONT_STREAM, step, i)
        green, gx, gy = _biggest(valid, size, xs, ys, orient, colour, b, i,
                                 False)
        if obstacle:
            state, alpha = REBOUND, alpha_r
        elif green:
            state, alpha = FORAGING, _atan((gx - 0.5) / (gy - 0.0))
        else:
            state, alpha = RANDOM, random_alpha
    else:
        lost = random_alpha if p.memory_this_step or memory[b, i, 0] > 0 else 0.0
        if obstacle and p.rebound_aggregating:
            state, alpha = REBOUND, alpha_r
        elif seen:
            state, alpha = AGGREGATION, _atan((ex - 0.5) / (ey - 0.0))
        else:
            state, alpha = RANDOM, lost
    omega = alpha / p.sample_period  # omega = alpha_n / T (section II-A)
    plus = (2.0 * vx + omega * epuck.WHEEL_DISTANCE) / (2.0 * epuck.WHEEL_RADIUS)
    minus = (2.0 * vx - omega * epuck.WHEEL_DISTANCE) / (2.0 * epuck.WHEEL_RADIUS)
    left, right = (plus, minus) if p.left_gets_plus else (minus, plus)
    limit = epuck.MAX_WHEEL_SPEED
    command[b, i, 0] = min(max(left, -limit), limit)
    command[b, i, 1] = min(max(right, -limit), limit)
    return state


@register
class Marconi2019(CompiledController):
    """Loma Marconi (2019): Rebound avoider/follower + blob/e-puck search + random moves;
    foraging until 60 s, random aggregation after."""

    name = "marconi2019"
    Options = MarconiOptions
    Params = MarconiParams
    decide = decide
    state_names = ("B", "F", "R", "A", "Ra")
    memory_size = 1

    def make_params(self) -> MarconiParams:
        o = self.options
        return MarconiParams(
            switch_time=o.switch_time, stop_threshold=o.stop_threshold,
            max_speed=o.max_speed,
            random_turn=(1.0 if o.random_turn == "paper" else 2.0) * _NO_BLOB_ALPHA,
            no_detection=self.context.no_detection,
            rebound_aggregating=o.aggregation_rebound == "paper",
            memory_this_step=o.epuck_memory == "paper", sample_period=o.sample_period,
            left_gets_plus=o.wheel_equations == "code", avoider=_AVOIDER_WEIGHTS,
            follower=-_AVOIDER_WEIGHTS)
