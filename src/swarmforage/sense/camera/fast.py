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
are over the 2 tangent rays / 2 circle roots in the shadow test and the 4 stages of
V-REP's rectangle search). With numba installed, ``observe`` runs the same computation as
one compiled kernel instead (``fast_kernel``: same numbers, bit for bit, about 20 times
faster; ``python -m benchmarks --only camera`` measures both).

Where it is not pixel-exact (measured against ``ReferenceCamera``, see the tests: 100 %
of 1467 reference blobs agree on the test scenes): only robot *bodies* occlude here, so the
non-saturated wheel faces (tyre, white disc), which stand up to 5 mm proud of the body's
side, do not hide the few floor-disk pixels lying in that gap under a neighbour's side
(they do in the reference; 2 of ~8300 blobs checked differed by a few pixels); and with the
camera above the bodies' tops (not the e-puck's case) the 2-D shadow rule over-occludes.
"""

from __future__ import annotations

import numpy as np

from ...accel import parallel_enabled
from .appearance import BODY_HEIGHT, WHEEL_RADIUS, saturated_parts
from .geometry import CameraFrames, Intrinsics, camera_frames, row_offsets
from .runs import Runs, blobs_from_runs
from .scanline import (RowSegments, floor_disk_rows, part_rows, piece_columns,
                       shadow_intervals, visible_pieces)
from .spec import COLOUR_GREEN, COLOUR_RED, BlobObservation, CameraScene, CameraSpec
from .vrep_blob import COARSE_STEP, colour_code, pack_blobs

#: Grid cells [m] of the compiled kernel's culling (``fast_kernel``): about a third of how
#: far a disk (a robot) can still be seen, so that a view visits a few dozen cells.
_DISK_CELL = 0.75
_ROBOT_CELL = 1.5


class FastCamera:
    """Analytic, batched camera: ``observe(scene)`` for all ``B x N`` robots in one go."""

    def __init__(self, spec: CameraSpec | None = None) -> None:
        self.spec = spec if spec is not None else CameraSpec()
        self.intr = Intrinsics.from_spec(self.spec)
        self.parts = saturated_parts(self.spec.robot_appearance)
        self.part_colours = colour_code(self.parts.rgb)
        self._kernel_params: dict[tuple[float, float, float], np.ndarray] = {}
        #: The kernel's part table and rectangle-search angle table, built on first use.
        self._kernel_tables: tuple[np.ndarray, np.ndarray] | None = None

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
            v, k = np.nonzero(self._robots_in_view(fr, poses, scene.robot_radius))
            v = np.repeat(v, n_parts)
            k = np.repeat(k, n_parts)
            p = np.tile(np.arange(n_parts), v.shape[0] // n_parts)
            parts.append(part_rows(fr.origin[v], fr.right[v], fr.axis[v], fr.up[v],
                                   poses.reshape(n_views, 3)[trials[v] * robots + k],
                                   v, trials[v], k, p, self.parts, self.part_colours,
                                   scene.robot_radius, intr))
        return RowSegments.concat(parts)

    def _robots_in_view(self, fr: CameraFrames, poses: np.ndarray, radius: float
                        ) -> np.ndarray:
        """``(V, N)``: may robot ``k`` appear in view ``v`` at all? (Its bounding prism,
        reach ``radius + WHEEL_RADIUS`` around the axis, height ``BODY_HEIGHT``, projects
        into the image and is not wholly nearer than the near plane; never itself.)"""
        intr = self.intr
        batch, robots = poses.shape[:2]
        n_views = batch * robots
        reach = radius + WHEEL_RADIUS
        corner = np.array([[sx * reach, sy * reach, z] for sx in (-1, 1) for sy in (-1, 1)
                           for z in (0.0, BODY_HEIGHT)])
        centres = np.zeros((batch, robots, 3))
        centres[..., :2] = poses[..., :2]
        pts = centres[:, None, :, None, :] + corner  # (B, N viewer, N robot, 8, 3)
        pts = np.broadcast_to(pts, (batch, robots, robots, 8, 3)).reshape(n_views, robots, 8, 3)
        d = pts - fr.origin[:, None, None, :]
        yc = np.einsum("vnck,vk->vnc", d, fr.axis)
        xc = np.einsum("vnck,vk->vnc", d, fr.right)
        zc = np.einsum("vnck,vk->vnc", d, fr.up)
        front = yc > intr.near
        any_front, all_front = front.any(-1), front.all(-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = xc / yc
            w = zc / yc
        lim = (intr.half + 0.5) / intr.focal_px  # beyond the outermost pixel centres
        off = (((u.max(-1) < -lim) | (u.min(-1) > lim) | (w.max(-1) < -lim) | (w.min(-1) > lim))
               & all_front)
        ok = any_front & ~off & (yc.min(-1) <= intr.far)
        ok[np.arange(n_views), np.arange(n_views) % robots] = False
        return ok

    def runs(self, scene: CameraScene, occlude: bool = True) -> Runs:
        """The filtered images of all views as runs, occlusion by robot bodies applied
        (``occlude=False``: without it, e.g. to tell which disks are partly hidden)."""
        intr = self.intr
        poses = np.asarray(scene.poses, dtype=np.float64)
        robots = poses.shape[1]
        seg = self.segments(scene)
        m = len(seg)
        if occlude and robots > 1 and m > 0:
            origin = camera_frames(poses.reshape(-1, 3), self.spec).origin
            centres = poses[seg.trial, :, :2] - origin[seg.view, None, :2]
            active = np.ones((m, robots), dtype=bool)
            rows = np.arange(m)
            active[rows, seg.view % robots] = False
            owned = seg.owner >= 0
            active[rows[owned], seg.owner[owned]] = False
            active &= _may_occlude(seg, centres, scene.robot_radius)
            lo = np.full((m, robots), np.inf)
            hi = np.full((m, robots), -np.inf)
            pm, pk = np.nonzero(active)
            if pm.size:
                plo, phi = shadow_intervals(seg.q0[pm], seg.qw[pm], centres[pm, pk][:, None],
                                            scene.robot_radius, np.ones((pm.size, 1), bool))
                lo[pm, pk], hi[pm, pk] = plo[:, 0], phi[:, 0]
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
        """Blobs seen by every robot of every trial, largest first (``BlobObservation``).

        Runs the compiled kernel (``fast_kernel``) when numba is enabled, else numpy: the
        same numbers either way."""
        if True:
            return self._observe_compiled(scene)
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

    def _observe_compiled(self, scene: CameraScene) -> BlobObservation:
        import numba

        from . import fast_kernel
        poses = np.ascontiguousarray(scene.poses, dtype=np.float64)
        shape = (*poses.shape[:2], self.spec.max_blobs)
        floats = np.zeros((6, *shape))
        colour, valid = np.zeros(shape, dtype=np.int8), np.zeros(shape, dtype=bool)
        source = np.full(shape, np.iinfo(np.int32).min, dtype=np.int32)  # as .empty
        count = np.zeros(shape[:2], dtype=np.int32)
        fast_kernel.observe(poses, np.ascontiguousarray(scene.disks_xy, dtype=np.float64),
                            np.ascontiguousarray(scene.collected, dtype=np.bool_),
                            *self.kernel_inputs(scene.disk_radius, scene.disk_height,
                                                scene.robot_radius),
                            (floats, colour, source, valid, count),
                            numba.get_num_threads() if parallel_enabled() else 1)
        return BlobObservation(valid, *floats, colour=colour, source=source, count=count)

    def kernel_inputs(self, disk_radius: float, disk_height: float, robot_radius: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What ``fast_kernel`` needs besides the scene's arrays: its scalars (``P_*``) for
        these dimensions, the part table and the rectangle-search angle table (cached)."""
        from . import fast_kernel
        if self._kernel_tables is None:
            self._kernel_tables = (self._part_table(), fast_kernel.angle_table(COARSE_STEP))
        key = (float(disk_radius), float(disk_height), float(robot_radius))
        if key not in self._kernel_params:
            self._kernel_params[key] = self._compute_params(*key)
        return (self._kernel_params[key], *self._kernel_tables)

    def _part_table(self) -> np.ndarray:
        """The robot parts as the kernel's ``(P, 8)`` table (``fast_kernel.N_PART_COLS``)."""
        p = self.parts
        return np.column_stack([p.azimuth, p.centre_t, p.centre_z, np.cos(p.angle),
                                np.sin(p.angle), p.half_length, p.half_width,
                                self.part_colours.astype(np.float64)]).reshape(-1, 8)

    def _compute_params(self, disk_radius: float, disk_height: float,
                        robot_radius: float) -> np.ndarray:
        """Scalars of the kernel, with the culling distances: how far (horizontally, from
        the camera) a floor point on some image row before the far plane can be, and how
        far anything at all inside the image's rays before the far plane can be."""
        from . import fast_kernel as fk
        spec, intr = self.spec, self.intr
        tilt = np.radians(spec.tilt_deg)
        ct, st = np.cos(tilt), np.sin(tilt)
        lim = (intr.half + 0.5) / intr.focal_px  # beyond the outermost pixel centres
        dz = disk_height - spec.height
        q = row_offsets(np.arange(intr.resolution), intr)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = dz / (q * ct - st)  # depth of each row's floor line
        rows = (t > 0) & (t >= intr.near) & (t <= intr.far)
        s_row = t[rows] * (ct + q[rows] * st)
        floor_range = float(np.max(np.hypot(s_row, lim * t[rows]), initial=0.0))
        robot_range = intr.far * float(np.hypot(ct + lim * abs(st), lim))
        sides = ct + np.array([-lim, lim]) * st
        tan_wedge = float(np.max(lim / sides)) if np.all(sides > 0) else np.inf
        prm = np.zeros(fk.N_PARAMS)
        prm[[fk.P_RES, fk.P_FOCAL, fk.P_NEAR, fk.P_FAR, fk.P_HALF, fk.P_TAN_HALF]] = (
            intr.resolution, intr.focal_px, intr.near, intr.far, intr.half, intr.tan_half)
        prm[[fk.P_HEIGHT, fk.P_OFFSET, fk.P_CT, fk.P_ST]] = (spec.height, spec.forward_offset,
                                                             ct, st)
        prm[[fk.P_DISK_R, fk.P_DISK_H, fk.P_ROBOT_R, fk.P_REACH]] = (
            disk_radius, disk_height, robot_radius, robot_radius + WHEEL_RADIUS)
        prm[[fk.P_FLOOR_RANGE, fk.P_ROBOT_RANGE, fk.P_TAN_WEDGE]] = (floor_range, robot_range,
                                                                     tan_wedge)
        prm[fk.P_PAPER_RULE] = float(spec.orientation_rule == "paper")
        prm[[fk.P_DISK_CELL, fk.P_ROBOT_CELL]] = (_DISK_CELL, _ROBOT_CELL)
        prm[fk.P_DISK_R2] = disk_radius ** 2  # Python's power, as the numpy path squares it
        return prm


def _may_occlude(seg: RowSegments, centres: np.ndarray, radius: float) -> np.ndarray:
    """``(M, N)``: can body ``k`` (centre relative to the camera) hide part of segment ``m``?

    A cheap, conservative test before the exact shadow: the body's bearing interval
    (centre bearing +- asin(R/d)) must overlap the segment's (between its end points'
    bearings; segments lie in front of the camera), and its nearest point must be nearer
    than the segment's farthest end.
    """
    e0 = seg.q0 + seg.lam0[:, None] * seg.qw
    e1 = seg.q0 + seg.lam1[:, None] * seg.qw
    n0 = np.maximum(np.hypot(e0[:, 0], e0[:, 1]), 1e-12)
    n1 = np.maximum(np.hypot(e1[:, 0], e1[:, 1]), 1e-12)
    mid = e0 / n0[:, None] + e1 / n1[:, None]  # bisector of the two end bearings
    seg_half = np.arctan2(np.abs(e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]),
                          e0[:, 0] * e1[:, 0] + e0[:, 1] * e1[:, 1]) / 2
    reach = np.maximum(n0, n1)[:, None]
    dist = np.hypot(centres[..., 0], centres[..., 1])
    body_half = np.arcsin(np.clip(radius / np.maximum(dist, 1e-12), 0.0, 1.0))
    # angle between the body's bearing and the segment's mid bearing, in [0, pi]
    gap = np.arctan2(np.abs(mid[:, None, 0] * centres[..., 1] - mid[:, None, 1] * centres[..., 0]),
                     mid[:, None, 0] * centres[..., 0] + mid[:, None, 1] * centres[..., 1])
    overlap = gap <= seg_half[:, None] + body_half + 1e-9
    return overlap & (dist - radius < reach)
