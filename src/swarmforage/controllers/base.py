"""The controller protocol: observations in as arrays, wheel speeds out.

A controller is a class registered under a name with :func:`register`. It is built once per
batch, keeps whatever per-robot memory it needs as ``(B, N, ...)`` arrays, and each step maps
an :class:`Observation` to an :class:`Action`. Writing a new one takes one short file: see
``braitenberg.py``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..sense.camera.spec import BlobObservation, CameraSpec
from ..rng import TrialRandom


@dataclass(frozen=True)
class Observation:
    """What every robot senses at one step (on-board sensors only).

    - ``time`` [s] simulation time at the start of the step; ``step`` its index
    - ``proximity``: ``(B, N, 8)`` readings [m] (``no_detection`` when nothing is seen)
    - ``blobs``: the camera's blobs, ``(B, N, K)`` arrays
    - ``wheels``: ``(B, N, 2)`` current wheel speeds [rad/s] (left, right), proprioception
    """

    time: float
    step: int
    proximity: np.ndarray
    no_detection: float
    blobs: BlobObservation
    wheels: np.ndarray


@dataclass(frozen=True)
class Action:
    """Wheel speed commands ``(B, N, 2)`` [rad/s] and each robot's controller state ``(B, N)``
    (an index into the controller's ``state_names``, for logs, plots and viewers)."""

    wheels: np.ndarray
    state: np.ndarray


@dataclass(frozen=True)
class ControllerContext:
    """Fixed facts about the batch a controller drives. ``camera`` is the robots' camera
    (its resolution, for controllers that work in pixels, such as V-REP scripts)."""

    batch: int
    robots: int
    dt: float
    rng: TrialRandom
    camera: CameraSpec = CameraSpec()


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

    @abstractmethod
    def act(self, obs: Observation) -> Action:
        """Decide every robot's wheel speeds for this step."""

    def finish(self) -> None:
        """Called once when a run ends, after its last step (V-REP scripts' cleanup); most
        controllers hold nothing to release."""
