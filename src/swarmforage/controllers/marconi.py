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

import numpy as np

from .. import epuck
from ..accel import numba_enabled
from ..sense.camera.spec import COLOUR_GREEN, BlobObservation
from ..portable_math import arctan
from ..schema import option
from . import register
from .base import Action, Controller, Observation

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


def rebound_angle(distances: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 3: ``sum(alpha_i D_i) / sum(D_i)`` over sensors 1..6. ``distances``: ``(..., 6)``."""
    return (distances * weights).sum(axis=-1) / distances.sum(axis=-1)


def search_angle(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Eq. 4: ``atan((x - x0) / (y - y0))`` with p0 = (0.5, 0) (appendix line 75), by
    ``portable_math.arctan``: the same bits on every CPU and in the compiled kernel."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return arctan((x - 0.5) / (y - 0.0))


def biggest(blobs: BlobObservation, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """The biggest blob among ``mask`` ``(B, N, K)``: (found, x, y), each ``(B, N)``
    (appendix ``bigBlob``, lines 45-53)."""
    size = np.where(mask, blobs.size, -np.inf)
    k = size.argmax(axis=-1)[..., None]
    found = mask.any(axis=-1)
    x = np.take_along_axis(blobs.x, k, axis=-1)[..., 0]
    y = np.take_along_axis(blobs.y, k, axis=-1)[..., 0]
    return found, x, y


@register
class Marconi2019(Controller):
    """Loma Marconi (2019): Rebound avoider/follower + blob/e-puck search + random moves;
    foraging until 60 s, random aggregation after."""

    name = "marconi2019"
    Options = MarconiOptions
    state_names = ("B", "F", "R", "A", "Ra")

    def __init__(self, options: MarconiOptions, context) -> None:
        super().__init__(options, context)
        self.epuck_flag = np.zeros((context.batch, context.robots), dtype=bool)
        #: ``marconi_kernel``'s option arrays, per (foraging, no-detection reading).
        self._options_table: dict[tuple[bool, float], np.ndarray] = {}

    def act(self, obs: Observation) -> Action:
        """Table I for every robot; the compiled kernels (``marconi_kernel``) when numba
        is enabled, else numpy: the same numbers."""
        if numba_enabled():
            return self._act_compiled(obs)
        o = self.options
        rng, step = self.context.rng, obs.step
        per_trial = obs.proximity.shape[1:2]  # random draws are (B, *per_trial)
        foraging = obs.time <= o.switch_time  # Behaviour state (lines 127-129)
        sensors = obs.proximity[..., :_N_REBOUND]
        weights = _AVOIDER_WEIGHTS if foraging else -_AVOIDER_WEIGHTS  # lines 132-136
        alpha_r = rebound_angle(sensors, weights)
        obstacle = (sensors != obs.no_detection).any(axis=-1)  # lines 190-194
        front = (obs.proximity[..., 1:5] < o.stop_threshold).any(axis=-1)  # lines 175, 184
        vx = np.where(front, 0.0, o.max_speed)
        w = rng.choice3(_W_STREAM, step, per_trial)
        gain = 1.0 if o.random_turn == "paper" else 2.0
        random_alpha = gain * _NO_BLOB_ALPHA * w

        epuck_blobs = obs.blobs.valid & (obs.blobs.orientation != 0)  # line 105
        seen_epuck, ex, ey = biggest(obs.blobs, epuck_blobs)
        self.epuck_flag |= seen_epuck  # flagEPuck is set during foraging too (line 109)

        if foraging:
            # Symmetric obstacle ahead: alpha_R = pi * w (line 178), avoider only.
            front_fix = front & (alpha_r == 0)
            alpha_r = np.where(front_fix, np.pi * rng.choice3(_FRONT_STREAM, step, per_trial),
                               alpha_r)
            green, gx, gy = biggest(obs.blobs, obs.blobs.valid &
                                    (obs.blobs.colour == COLOUR_GREEN))
            state = np.where(obstacle, REBOUND, np.where(green, FORAGING, RANDOM))
            alpha = np.where(obstacle, alpha_r,
                             np.where(green, search_angle(gx, gy), random_alpha))
        else:
            if o.epuck_memory == "paper":
                lost = random_alpha
            else:
                lost = np.where(self.epuck_flag, random_alpha, 0.0)
            state = np.where(seen_epuck, AGGREGATION, RANDOM)
            alpha = np.where(seen_epuck, search_angle(ex, ey), lost)
            if o.aggregation_rebound == "paper":
                state = np.where(obstacle, REBOUND, state)
                alpha = np.where(obstacle, alpha_r, alpha)
        omega = alpha / o.sample_period  # omega = alpha_n / T (section II-A)
        wheels = epuck.wheel_speeds(vx, omega, left_gets_plus=o.wheel_equations == "code")
        return Action(wheels=wheels, state=state.astype(np.int8))

    def _act_compiled(self, obs: Observation) -> Action:
        from . import marconi_kernel as mk
        foraging = obs.time <= self.options.switch_time
        shape = obs.proximity.shape[:2]
        state, wheels = np.empty(shape, dtype=np.int8), np.empty((*shape, 2))
        b = obs.blobs
        mk.decide(obs.proximity, b.valid, b.size, b.orientation, b.x, b.y, b.colour,
                  _AVOIDER_WEIGHTS if foraging else -_AVOIDER_WEIGHTS,
                  self.context.rng.keys, obs.step, _W_STREAM, _FRONT_STREAM,
                  self.kernel_options(foraging, obs.no_detection), self.epuck_flag, state,
                  wheels)
        return Action(wheels=wheels, state=state)

    def kernel_options(self, foraging: bool, no_detection: float) -> np.ndarray:
        """``marconi_kernel``'s option array (cached per phase and no-detection reading)."""
        key = (foraging, no_detection)
        if key not in self._options_table:
            self._options_table[key] = self._kernel_options(*key)
        return self._options_table[key]

    def run_kernel_inputs(self, no_detection: float) -> tuple:
        """What ``run_kernel`` needs to decide for this controller inside its loop: the
        trials' random keys, the e-puck memory (updated in place), the switch time, the
        option arrays and eq. 3's weights of both phases (foraging first), the streams."""
        phases = np.stack([self.kernel_options(True, no_detection),
                           self.kernel_options(False, no_detection)])
        weights = np.stack([_AVOIDER_WEIGHTS, -_AVOIDER_WEIGHTS])
        return (self.context.rng.keys, self.epuck_flag, self.options.switch_time, phases,
                weights, _W_STREAM, _FRONT_STREAM)

    def _kernel_options(self, foraging: bool, no_detection: float) -> np.ndarray:
        """``marconi_kernel``'s option array (``O_*``), each value as the numpy path has it."""
        from . import marconi_kernel as mk
        o = self.options
        opt = np.zeros(mk.N_OPTIONS)
        opt[mk.O_FORAGING], opt[mk.O_STOP], opt[mk.O_SPEED] = (foraging, o.stop_threshold,
                                                               o.max_speed)
        opt[mk.O_RANDOM] = (1.0 if o.random_turn == "paper" else 2.0) * _NO_BLOB_ALPHA
        opt[mk.O_NO_DETECTION] = no_detection
        opt[mk.O_AGG_REBOUND] = o.aggregation_rebound == "paper"
        opt[mk.O_MEMORY_PAPER] = o.epuck_memory == "paper"
        opt[mk.O_PERIOD] = o.sample_period
        opt[mk.O_WHEEL_L], opt[mk.O_WHEEL_R] = epuck.WHEEL_DISTANCE, epuck.WHEEL_RADIUS
        opt[mk.O_LIMIT] = epuck.MAX_WHEEL_SPEED
        opt[mk.O_LEFT_PLUS] = o.wheel_equations == "code"
        return opt
