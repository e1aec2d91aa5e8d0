"""Projection maths shared by both cameras: intrinsics, camera frames, pixel rays.

Conventions (the V-REP blob filter's, see ``spec.BlobObservation``):

- continuous image coordinates ``px, py`` in *pixels*, ``px`` to the right as the robot sees
  it, ``py`` upwards, origin at the bottom-left corner of the image; pixel ``(i, j)`` (column
  ``i``, row ``j`` counted from the bottom, i.e. V-REP's image-buffer order) covers
  ``[i, i+1] x [j, j+1]`` and its centre is ``(i + 0.5, j + 0.5)``;
- normalised coordinates are ``px / res``, ``py / res`` (both in [0, 1]);
- a shape covers pixel ``(i, j)`` when the pixel's centre is inside its projection (OpenGL's
  rasterisation rule), so everything below decides coverage on pixel centres.

Camera frame: ``right`` (image +x), ``up`` (image +y) and ``axis`` (optical axis, depth) form a
right-handed orthonormal basis with ``right x axis = up``. A point ``P`` has camera
coordinates ``Xc = (P-o).right``, ``Yc = (P-o).axis`` (depth, what the near/far planes clip)
and ``Zc = (P-o).up``, and projects to ``px = res/2 + F Xc/Yc``, ``py = res/2 + F Zc/Yc`` with
``F = (res/2) / tan(view_angle/2)`` (a V-REP perspective sensor's view angle spans the whole
width of a square image).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import CameraSpec


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole parameters of the sensor: resolution [px], focal length [px], clip planes [m]."""

    resolution: int
    focal_px: float
    near: float
    far: float

    @classmethod
    def from_spec(cls, spec: CameraSpec) -> "Intrinsics":
        res = int(spec.resolution)
        focal = (res / 2.0) / np.tan(np.radians(spec.view_angle_deg) / 2.0)
        return cls(res, float(focal), float(spec.near), float(spec.far))

    @property
    def half(self) -> float:
        """Image centre [px] (both axes: the image is square)."""
        return self.resolution / 2.0

    @property
    def tan_half(self) -> float:
        """tan(view_angle / 2): |Xc| / Yc of the image's left/right edges."""
        return self.half / self.focal_px


@dataclass(frozen=True)
class CameraFrames:
    """Camera position and basis of every view; all arrays ``(..., 3)`` world [m]/unit."""

    origin: np.ndarray
    right: np.ndarray
    axis: np.ndarray
    up: np.ndarray
    forward: np.ndarray  # horizontal heading of the robot (unit, z = 0)


def camera_frames(poses: np.ndarray, spec: CameraSpec) -> CameraFrames:
    """Frames of cameras mounted on robots at ``poses`` ``(..., 3)`` = (x [m], y [m], heading [rad]).

    The camera sits ``spec.forward_offset`` ahead of the body centre at ``spec.height`` above
    the floor, looking along the heading, tilted down by ``spec.tilt_deg``, with no roll.
    """
    poses = np.asarray(poses, dtype=np.float64)
    cos_h, sin_h = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    zeros = np.zeros_like(cos_h)
    forward = np.stack([cos_h, sin_h, zeros], axis=-1)
    right = np.stack([sin_h, -cos_h, zeros], axis=-1)
    vertical = np.array([0.0, 0.0, 1.0])
    tilt = np.radians(spec.tilt_deg)
    axis = np.cos(tilt) * forward - np.sin(tilt) * vertical
    up = np.sin(tilt) * forward + np.cos(tilt) * vertical
    origin = np.stack([poses[..., 0] + spec.forward_offset * cos_h,
                       poses[..., 1] + spec.forward_offset * sin_h,
                       np.full_like(cos_h, spec.height)], axis=-1)
    return CameraFrames(origin=origin, right=right, axis=axis, up=up, forward=forward)


def project(frames: CameraFrames, points: np.ndarray, intr: Intrinsics
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project world ``points`` ``(..., 3)`` (broadcast against the frames) to pixels.

    Returns ``px, py`` [px] and the depth ``Yc`` [m]; points with ``Yc <= 0`` get ``nan``.
    """
    d = points - frames.origin
    xc = np.einsum("...k,...k->...", d, frames.right)
    yc = np.einsum("...k,...k->...", d, frames.axis)
    zc = np.einsum("...k,...k->...", d, frames.up)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(yc > 0, intr.focal_px / np.where(yc > 0, yc, 1.0), np.nan)
    return intr.half + xc * inv, intr.half + zc * inv, yc


def pixel_rays(frames: CameraFrames, intr: Intrinsics) -> np.ndarray:
    """World directions through every pixel centre of one view: ``(res, res, 3)``, ``[j, i]``.

    Row ``j`` counts from the bottom of the image (V-REP's buffer order). The rays are scaled
    so that their component along the optical axis is 1: a ray parameter ``t`` *is* the
    depth ``Yc`` that V-REP's near and far planes clip.
    """
    res = intr.resolution
    off = (np.arange(res) + 0.5 - intr.half) / intr.focal_px  # (res,)
    right, up, axis = (np.asarray(v, dtype=np.float64) for v in
                       (frames.right, frames.up, frames.axis))
    return (axis[None, None, :] + off[None, :, None] * right[None, None, :]
            + off[:, None, None] * up[None, None, :])


def row_offsets(rows: np.ndarray, intr: Intrinsics) -> np.ndarray:
    """``q = (j + 0.5 - res/2) / F`` of image rows ``j``: the slope of the row's ray plane."""
    return (np.asarray(rows, dtype=np.float64) + 0.5 - intr.half) / intr.focal_px


def pixel_span(lo: np.ndarray, hi: np.ndarray, res: int) -> tuple[np.ndarray, np.ndarray]:
    """First and last pixel index whose centre lies in ``[lo, hi]`` [px], clipped to the image.

    Works on rows (``py``) and columns (``px``) alike. The span is empty where
    ``first > last`` (also for ``nan`` bounds); infinite bounds clip to the image.
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        first = np.maximum(np.ceil(lo - 0.5), 0.0)
        last = np.minimum(np.floor(hi - 0.5), res - 1.0)
    bad = np.isnan(first) | np.isnan(last)
    first = np.where(bad, 1.0, first)
    last = np.where(bad, 0.0, last)
    return first.astype(np.int64), last.astype(np.int64)
