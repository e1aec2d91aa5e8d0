"""The controller protocol: observations in as arrays, wheel speeds out.

A controller is a class registered under a name with :func:`register`. It is built once per
batch, keeps whatever per-robot memory it needs as ``(B, N, ...)`` arrays, and each step maps
an :class:`Observation` to an :class:`Action`. Writing a new one takes one short file: see
``braitenberg.py``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import sense
from ..sense.camera.appearance import RED_RGB
from ..sense.camera.spec import BlobObservation, CameraSpec
from ..rng import TrialRandom


@dataclass(frozen=True)
class Observation:
    """What every robot senses at one step (on-board sensors only), for vectorised
    controllers: arrays over the whole batch.

    - ``time`` [s] simulation time at the start of the step; ``step`` its index
    - ``proximity``: ``(B, N, 8)`` readings [m] (``no_detection`` when nothing is seen)
    - ``blobs``: the camera's blobs, ``(B, N, K)`` arrays
    - ``wheels``: ``(B, N, 2)`` current wheel speeds [rad/s] (left, right), proprioception
    - ``carrying``: ``(B, N)`` int32 items of carry groups each robot carries (0: none;
      None when built by hand: read as none)
    - ``leds``: ``(B, N, 3)`` each robot's own LED colour (proprioception)
    - ``ground``: ``(B, N, G)`` ground sensors' grey levels, ``ground_rgb`` ``(B, N, G, 3)``
      the floor colours under them (G = 0 without ground sensors)
    - ``messages``: the range-and-bearing messages received (:class:`Messages`)

    Devices not given when built by hand read as not carried.

    :attr:`record` is the same as the compiled stages' record
    (:class:`swarmforage.sense.Observation`, one field per sensor).
    """

    time: float
    step: int
    proximity: np.ndarray
    no_detection: float
    blobs: BlobObservation
    wheels: np.ndarray
    carrying: np.ndarray | None = None
    leds: np.ndarray | None = None
    ground: np.ndarray | None = None
    ground_rgb: np.ndarray | None = None
    messages: "Messages | None" = None
    _record: sense.Observation | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, record: sense.Observation, time: float, step: int, no_detection: float
           ) -> "Observation":
        """A copy of ``record`` (the stages reuse theirs) as an observation."""
        record = record.copy()
        return cls(time=time, step=step, proximity=record.proximity,
                   no_detection=no_detection, blobs=record.blobs(), wheels=record.wheels,
                   carrying=record.carrying, leds=record.leds, ground=record.ground,
                   ground_rgb=record.ground_rgb,
                   messages=Messages(record.rab_count, record.rab_range, record.rab_bearing,
                                     record.rab_payload, record.rab_sender),
                   _record=record)

    @property
    def record(self) -> sense.Observation:
        """The observation as the compiled stages' record (made from the fields when the
        observation was built by hand)."""
        if self._record is not None:
            return self._record
        b = self.blobs
        c = np.ascontiguousarray
        shape = self.wheels.shape[:2]
        ground = np.zeros((*shape, 0)) if self.ground is None else c(self.ground, np.float64)
        rgb = (np.zeros((*ground.shape, 3)) if self.ground_rgb is None
               else c(self.ground_rgb, np.float64))
        m = Messages.none(*shape) if self.messages is None else self.messages
        leds = (np.broadcast_to(RED_RGB, (*shape, 3)).copy() if self.leds is None
                else c(self.leds, np.float64))
        return sense.Observation(
            c(self.proximity, np.float64), c(b.valid, np.bool_), c(b.size, np.float64),
            c(b.orientation, np.float64), c(b.x, np.float64), c(b.y, np.float64),
            c(b.width, np.float64), c(b.height, np.float64), c(b.colour, np.int8),
            c(b.source, np.int32), c(b.count, np.int32), c(self.wheels, np.float64),
            np.zeros(self.wheels.shape[:2], np.int32) if self.carrying is None
            else c(self.carrying, np.int32), leds, ground, rgb, c(m.count, np.int32),
            c(m.range, np.float64), c(m.bearing, np.float64), c(m.payload, np.float64),
            c(m.sender, np.int32))


@dataclass(frozen=True)
class Messages:
    """Range-and-bearing messages each robot received this step, nearest first
    (``sense.range_bearing``): ``count`` ``(B, N)`` how many arrived (may exceed M);
    ``range`` [m] and ``bearing`` [rad, robot frame] ``(B, N, M)``; ``payload``
    ``(B, N, M, P)``; ``sender`` ``(B, N, M)`` the sender's index, -1 for an empty slot
    (ground truth, for records: a real board does not name the sender)."""

    count: np.ndarray
    range: np.ndarray
    bearing: np.ndarray
    payload: np.ndarray
    sender: np.ndarray

    @classmethod
    def none(cls, batch: int, robots: int) -> "Messages":
        """No board: zero slots."""
        empty = np.zeros((batch, robots, 0))
        return cls(np.zeros((batch, robots), np.int32), empty, empty.copy(),
                   np.zeros((batch, robots, 0, 0)), np.zeros((batch, robots, 0), np.int32))


@dataclass(frozen=True)
class Action:
    """Wheel speed commands ``(B, N, 2)`` [rad/s] and each robot's controller state ``(B, N)``
    (an index into the controller's ``state_names``, for logs, plots and viewers); the
    actuators a scenario enables: ``leds`` ``(B, N, 3)`` RGB in [0, 1] (``robots.leds``)
    and ``payload`` ``(B, N, P)`` the range-and-bearing broadcast; None keeps their
    current values."""

    wheels: np.ndarray
    state: np.ndarray
    leds: np.ndarray | None = None
    payload: np.ndarray | None = None


@dataclass(frozen=True)
class ControllerContext:
    """Fixed facts about the batch a controller drives. ``camera`` is the robots' camera
    (its resolution, for controllers that work in pixels, such as V-REP scripts)."""

    batch: int
    robots: int
    dt: float
    rng: TrialRandom
    #: The proximity sensors' reading when they detect nothing [m] (``proximity.no_detection``).
    no_detection: float
    camera: CameraSpec = CameraSpec()
    #: The range-and-bearing board's range [m] (``robots.range_and_bearing.range``).
    rab_range: float = 0.8


class Controller(ABC):
    """Base class of every controller. Subclasses set ``name``, ``Options`` (a frozen dataclass
    of :func:`~swarmforage.schema.option` fields, validated from ``controller.options``) and
    ``state_names``, and implement :meth:`act`. The class docstring is its help text."""

    name: ClassVar[str]
    Options: ClassVar[type]
    state_names: ClassVar[tuple[str, ...]] = ("run",)
    #: Options that name files: a scenario file's relative paths are relative to it.
    path_options: ClassVar[tuple[str, ...]] = ()

    def __init__(self, options: Any, context: ControllerContext) -> None:
        self.options = options
        self.context = context

    @classmethod
    def check_scenario(cls, options: Any, scenario: Any, key: str) -> None:
        """Refuse ``options`` (validated, at ``key``) that do not fit ``scenario`` (an mlp
        genome wanting more blobs than its camera keeps), before any result is written;
        most controllers' options fit every scenario."""

    @abstractmethod
    def act(self, obs: Observation) -> Action:
        """Decide every robot's wheel speeds for this step."""

    def finish(self) -> None:
        """Called once when a run ends, after its last step (V-REP scripts' cleanup); most
        controllers hold nothing to release."""
