"""Sense: every robot's sensors, read into one observation record per batch.

The record (:class:`Observation`) has one group of fields per sensor of :data:`SENSORS`,
each an array over (trials, robots, ...): a new sensor adds fields here and a reader
below, and every controller, compiled or vectorised, keeps its protocol.

======================  =============  =====  ==================================================
field                   shape          dtype  meaning
======================  =============  =====  ==================================================
``proximity``           (B, N, 8)      f8     IR readings [m]; the no-detection value if none
``blob_valid``          (B, N, K)      bool   slot holds a blob (K = ``camera.max_blobs``)
``blob_size``           (B, N, K)      f8     blob area, fraction of the image, largest first
``blob_orientation``    (B, N, K)      f8     V-REP blob orientation [rad] (0: floor disk)
``blob_x``, ``blob_y``  (B, N, K)      f8     blob position, image-normalised, x right, y up
``blob_width/height``   (B, N, K)      f8     blob extents, fractions of the image
``blob_colour``         (B, N, K)      i1     ``camera.COLOUR_*`` at the blob's position
``blob_source``         (B, N, K)      i4     disk index d >= 0, or robot -(j + 1)
``blob_count``          (B, N)         i4     blobs detected (may exceed K)
``wheels``              (B, N, 2)      f8     actual wheel speeds [rad/s] (left, right)
``carrying``            (B, N)         i4     items of carry groups the robot carries now
======================  =============  =====  ==================================================

``wheels`` and ``carrying`` are the world's own arrays (proprioception: the robot knows its
wheels and whether its gripper holds something), not copies.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..accel import jit_inline, threads
from . import proximity
from .camera.appearance import item_palette
from .camera.fast import driver as camera_driver
from .camera.spec import BlobObservation, CameraScene

#: The sensors every robot carries, in the record's field order.
SENSORS = ("proximity", "camera")
#: The camera's float fields, in the order of its output buffer's first axis.
BLOB_FLOATS = ("size", "orientation", "x", "y", "width", "height")


class Observation(NamedTuple):
    """What every robot of a batch senses at one step (see the module docstring)."""

    proximity: np.ndarray
    blob_valid: np.ndarray
    blob_size: np.ndarray
    blob_orientation: np.ndarray
    blob_x: np.ndarray
    blob_y: np.ndarray
    blob_width: np.ndarray
    blob_height: np.ndarray
    blob_colour: np.ndarray
    blob_source: np.ndarray
    blob_count: np.ndarray
    wheels: np.ndarray
    carrying: np.ndarray

    def blobs(self) -> BlobObservation:
        """The camera's fields as a :class:`BlobObservation` (views, not copies)."""
        return BlobObservation(self.blob_valid, self.blob_size, self.blob_orientation,
                               self.blob_x, self.blob_y, self.blob_width, self.blob_height,
                               colour=self.blob_colour, source=self.blob_source,
                               count=self.blob_count)

    def copy(self) -> "Observation":
        return Observation(*(field.copy() for field in self))


class Readings(NamedTuple):
    """The record and the camera's output buffer whose slices its float fields are."""

    observation: Observation
    blob_floats: np.ndarray

    def camera_out(self) -> tuple:
        """The camera kernel's output tuple (floats, colour, source, valid, count)."""
        o = self.observation
        return (self.blob_floats, o.blob_colour, o.blob_source, o.blob_valid, o.blob_count)


def allocate(batch: int, robots: int, sensors: int, slots: int, wheels: np.ndarray,
             carrying: np.ndarray) -> Readings:
    """An empty record for ``batch`` x ``robots`` robots with ``sensors`` proximity sensors
    and ``slots`` blob slots; ``wheels`` and ``carrying`` are the world's arrays themselves
    (proprioception)."""
    shape = (batch, robots, slots)
    floats = np.zeros((len(BLOB_FLOATS), *shape))
    obs = Observation(np.zeros((batch, robots, sensors)), np.zeros(shape, np.bool_),
                      *floats, np.zeros(shape, np.int8),
                      np.full(shape, np.iinfo(np.int32).min, np.int32),
                      np.zeros((batch, robots), np.int32), wheels, carrying)
    return Readings(obs, floats)


@jit_inline
def sense_trial(b, world, obs, blob_floats, prox, noise, cam, near, bufs, rows, grids,
                steady):
    """Trial ``b``'s proximity readings and camera blobs into ``obs`` (the items as the
    world shows them: ``item_colour``, ``carried``); returns the camera's buffers and
    culling grids, kept between steps."""
    proximity.read_trial(b, world.poses, prox, noise, obs.proximity, near)
    blobs = (blob_floats, obs.blob_colour, obs.blob_source, obs.blob_valid, obs.blob_count)
    return camera_driver.observe_trial(b, world.poses, world.disks_xy, world.item_colour,
                                       world.carried, cam, blobs, bufs, rows, grids, steady)


def sense_batch(readings: Readings, world, scenario, prox, noise, camera, timer=None
                ) -> None:
    """Every trial's readings into ``readings`` (the step-by-step path): the proximity
    kernel, then the camera ``camera`` (the fast kernel, or the reference renderer)."""
    obs = readings.observation
    proximity.read(world.poses, prox, noise, obs.proximity)
    if timer is not None:
        timer.lap("sense: proximity")
    collected = world.collected_by >= 0
    if hasattr(camera, "kernel_inputs"):
        out = readings.camera_out()
        clear(out)
        camera_driver.observe(world.poses, world.disks_xy, world.item_colour, world.carried,
                              camera_inputs(camera, scenario), out, threads())
    else:
        seen = camera.observe(CameraScene(
            poses=world.poses, disks_xy=world.disks_xy, collected=collected,
            disk_radius=scenario.disks.radius, disk_height=scenario.disks.height,
            robot_radius=scenario.robots.radius,
            item_colour=world.item_colour, palette=item_palette(scenario.item_groups),
            carried=world.carried, obstacles=scenario.obstacles,
            regions=scenario.regions, arena=scenario.arena))
        store_blobs(readings, seen)
    if timer is not None:
        timer.lap("sense: camera")


def camera_inputs(camera, scenario) -> tuple:
    """The fast camera's kernel inputs for the scenario's dimensions, item colours and
    static world; items move when a group respawns or is carried."""
    return camera.kernel_inputs(scenario.disks.radius, scenario.disks.height,
                                scenario.robots.radius, item_palette(scenario.item_groups),
                                scenario.obstacles, scenario.arena, scenario.regions,
                                scenario.items_move)


def clear(out: tuple) -> None:
    """Blob slots as ``BlobObservation.empty`` leaves them."""
    floats, colour, source, valid, count = out
    floats[:] = 0.0
    colour[:] = 0
    source[:] = np.iinfo(np.int32).min
    valid[:] = False
    count[:] = 0


def store_blobs(readings: Readings, blobs: BlobObservation) -> None:
    """A camera's :class:`BlobObservation` into the record."""
    obs = readings.observation
    for f, name in enumerate(BLOB_FLOATS):
        readings.blob_floats[f] = getattr(blobs, name)
    obs.blob_valid[:] = blobs.valid
    obs.blob_colour[:] = blobs.colour
    obs.blob_source[:] = blobs.source
    obs.blob_count[:] = blobs.count
