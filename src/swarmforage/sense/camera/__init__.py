"""The e-puck camera: a V-REP perspective vision sensor with colour filter and blob detection.

Two implementations of one :class:`Camera` protocol (``observe(scene) -> BlobObservation``):

- :class:`FastCamera`: analytic and batched over trials and robots (experiments);
- :class:`ReferenceCamera`: renders every robot's image and runs blob detection on it (the
  slow, exact oracle; also gives the raw and filtered images).

Modules: ``spec`` (parameters, results), ``geometry`` (projection), ``appearance`` (what a
robot looks like), ``vrep_blob`` (V-REP's filter and blob rules), ``reference``,
``fast`` (the fast camera, a package of numba kernels).
"""

from __future__ import annotations

from .fast import FastCamera
from .reference import ReferenceCamera
from .spec import (COLOUR_BLUE, COLOUR_GREEN, COLOUR_NONE, COLOUR_RED, BlobObservation,
                   Camera, CameraScene, CameraSpec)

__all__ = ["CameraSpec", "BlobObservation", "CameraScene", "Camera", "FastCamera",
           "ReferenceCamera", "make_camera", "COLOUR_NONE", "COLOUR_RED", "COLOUR_GREEN",
           "COLOUR_BLUE"]


def make_camera(spec: CameraSpec) -> Camera:
    """The camera ``spec.model`` names: ``"fast"`` or ``"reference"``."""
    if spec.model == "fast":
        return FastCamera(spec)
    if spec.model == "reference":
        return ReferenceCamera(spec)
    raise ValueError(f"unknown camera model {spec.model!r}; one of 'fast', 'reference'")
