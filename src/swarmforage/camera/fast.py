"""The fast camera: every robot's blobs for a whole batch, analytically, with numpy.

Instead of drawing pixels it computes, for every flat object a camera can see (floor disks;
the saturated rectangles of other robots, see ``appearance``), the exact stretch of pixel
centres it covers in every image row it crosses (``scanline``), removes the stretches
hidden by robot bodies (exact 2-D shadow intervals, ``scanline.shadow_intervals``), and runs
V-REP's blob rules on the resulting runs (``runs``): 8-connected merging (touching disks
and robot parts merge, whatever their colours), pixel counts, V-REP's minimum-area
rectangle for orientation / position / box, the colour of the pixel at the reported
position, and the dominant source.

Cheap culling happens before any row is expanded: disks behind the camera, nearer than the
near plane, beyond the far plane, outside the horizontal field of view, or whose vertical
extent in the image contains no row centre (a far disk less than a pixel tall that falls
between two rows is invisible, as under OpenGL's rasterisation), and robot parts facing
away, behind the camera or off-image.

Vectorised over trials, robots and objects: no Python loop over any of them (the only loops
are over the 2 tangent rays / 2 circle roots in the shadow test and the 16 angles of
V-REP's rectangle search).

Where it is not pixel-exact (measured against ``ReferenceCamera``, see the tests):
the non-saturated wheel faces, which stick out of the body's silhouette by up to 5 mm, do
not hide floor disks here (they do in the reference); a body closer to the camera than the
near plane still occludes here; with the camera above the bodies' tops the 2-D shadow rule
over-occludes.
"""

from __future__ import annotations

import numpy as np

from .appearance import saturated_parts
from .geometry import Intrinsics, camera_frames
from .runs import Runs, blobs_from_runs
from .scanline import (RowSegments, floor_disk_rows, part_rows, piece_columns,
                       shadow_intervals, visible_pieces)
from .spec import COLOUR_GREEN, COLOUR_RED, BlobObservation, CameraScene, CameraSpec
from .vrep_blob import colour_code, pack_blobs


class FastCamera:
    """Analytic, batched camera: ``observe(scene)`` for all ``B x N`` robots in one go."""

    def __init__(self, spec: CameraSpec | None = None) -> None:
        self.spec = spec if spec is not None else CameraSpec()
        self.intr = Intrinsics.from_spec(self.spec)
        self.parts = saturated_parts(self.spec.robot_appearance)
        self.part_colours = colour_code(self.parts.rgb)

    def segments(self, scene: CameraScene) -> RowSegments:
        """Row segments of every object in every view, before occlusion."""
        spec, intr = self.spec, self.intr
        poses = np.asarray(scene.poses, dtype=np.float64)
        batch, robots = poses.shape[:2]
        n_views = batch * robots
        views = np.arange(n_views)
        trials = views // robots
        fr = camera_frames(poses.reshape(n_views, 3), spec)
        tilt = np.radians(spec.tilt_deg)
        disks = np.asarray(scene.disks_xy, dtype=np.float64)
        collected = np.asarray(scene.collected, dtype=bool)
        parts = [floor_disk_rows(fr.origin, fr.forward, fr.right, disks[trials],
                                 np.where(collected[trials], COLOUR_RED, COLOUR_GREEN
                                          ).astype(np.int8),
                                 views, trials, scene.disk_radius, scene.disk_height,
                                 spec.height, tilt, intr)]
        n_parts = len(self.parts)
        if robots > 1 and n_parts > 0:
            v, k, p = np.meshgrid(views, np.arange(robots), np.arange(n_parts), indexing="ij")
            keep = k != (v % robots)
            v, k, p = v[keep], k[keep], p[keep]
            parts.append(part_rows(fr.origin[v], fr.right[v], fr.axis[v], fr.up[v],
                                   poses.reshape(n_views, 3)[trials[v] * robots + k],
                                   v, trials[v], k, p, self.parts, self.part_colours,
                                   scene.robot_radius, intr))
        return RowSegments.concat(parts)

    def runs(self, scene: CameraScene) -> Runs:
        """The filtered images of all views as runs, occlusion by robot bodies applied."""
        intr = self.intr
        poses = np.asarray(scene.poses, dtype=np.float64)
        robots = poses.shape[1]
        seg = self.segments(scene)
        m = len(seg)
        if robots > 1 and m > 0:
            origin = camera_frames(poses.reshape(-1, 3), self.spec).origin
            centres = poses[seg.trial, :, :2] - origin[seg.view, None, :2]
            active = np.ones((m, robots), dtype=bool)
            rows = np.arange(m)
            active[rows, seg.view % robots] = False
            owned = seg.owner >= 0
            active[rows[owned], seg.owner[owned]] = False
            lo, hi = shadow_intervals(seg.q0, seg.qw, centres, scene.robot_radius, active)
        else:
            lo = np.full((m, 1), np.inf)
            hi = np.full((m, 1), -np.inf)
        starts, ends = visible_pieces(seg.lam0, seg.lam1, lo, hi)
        first, last = piece_columns(seg, starts, ends, intr)
        ok = first <= last
        which = np.nonzero(ok)[0]
        return Runs(view=seg.view[which], row=seg.row[which], c0=first[ok], c1=last[ok],
                     item=seg.item[which], colour=seg.colour[which])

    def observe(self, scene: CameraScene) -> BlobObservation:
        """Blobs seen by every robot of every trial, largest first (``BlobObservation``)."""
        res = self.intr.resolution
        poses = np.asarray(scene.poses)
        batch, robots = poses.shape[:2]
        n_disks = np.asarray(scene.disks_xy).shape[1]
        blobs = blobs_from_runs(self.runs(scene), res, n_disks, robots)
        orient = blobs.orientation
        if self.spec.orientation_rule == "paper":
            orient = np.where(blobs.has_robot, orient, 0.0)
        return pack_blobs(batch, robots, self.spec.max_blobs, blobs.view, blobs.size / res ** 2,
                          orient, blobs.cx / res, blobs.cy / res, blobs.w / res, blobs.h / res,
                          blobs.colour, blobs.source)
