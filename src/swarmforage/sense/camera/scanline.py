"""Analytic scanline maths of the fast camera: flat shapes cut by image rows, and occlusion.

Every image row ``j`` is the trace of one *row plane*: the plane through the camera centre
that contains the camera's ``right`` vector and the ray through the row's pixel centres
(normal ``up - q axis`` with ``q = (j + 0.5 - res/2) / F``). A flat convex shape meets that
plane in a straight segment; its pixels in row ``j`` are the columns whose centres lie
between the projections of the segment's ends. So a flat shape's image is computed exactly,
row by row, with no pixel loop:

- a floor disk (circle in the horizontal plane ``z = disk_height``): the row plane meets the
  floor plane in a line at constant depth, parallel to ``right``; the chord of the circle on
  it is ``X0 +- sqrt(r^2 - (s_row - s0)^2)`` (lateral offsets). This is the exact
  perspective image of the disk's outline (a conic), rasterised on pixel centres;
- a part of a robot (rectangle on a vertical tangent plane of its body, see
  ``appearance``): the row plane meets the tangent plane in a line; clipping it by the
  rectangle's four sides, the near/far planes and the body's outline (the wedge between
  the camera's two tangent rays to the body: parts are decals) gives the segment.

Each row segment is parametrised by ``lam`` (lateral offset [m] for floor rows, position
along the tangent [m] for parts) with

- columns: ``px(lam) = res/2 + F (X0 + lam Xw) / (Y0 + lam Yw)`` (monotone on the segment);
- floor trace: ``Q(lam) = Q0 + lam Qw``, horizontal position relative to the camera [m].

Occlusion by robot bodies
    A body is an opaque vertical cylinder (radius ``R``, height 0.05 m). When the camera and
    the target point are both between the floor and the body's top (true for the e-puck
    camera at 0.028 m and every disk and robot part), the segment camera -> point stays in
    that height range, so it is blocked exactly when its *horizontal* projection crosses
    the body's footprint circle. The points blocked by one circle form a convex region of
    the floor plane (the circle plus its "shadow" between the two tangent rays); a row's
    trace line meets it in one interval of ``lam``, whose ends lie on the tangent rays
    (beyond the tangent points) or on the circle's near arc. Subtracting those intervals
    leaves the visible pieces of the segment. (With the camera above the bodies' tops this
    2-D rule over-occludes; the reference camera handles that case exactly.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .appearance import PartSet
from .geometry import Intrinsics, pixel_span, row_offsets


@dataclass
class RowSegments:
    """Row segments of flat shapes, ``M`` of them, every array ``(M,)`` unless noted.

    ``view``: ``b * N + n``; ``trial``: ``b``; ``row``: image row ``j`` (from the bottom);
    ``item``: source code (disk ``d`` or robot ``-(k+1)``); ``owner``: robot index ``k``
    whose parts these are (``-1`` for disks; its body never hides its own parts);
    ``colour``: COLOUR_* of the shape; ``lam0 <= lam1``: the segment; ``x0, xw, y0, yw``:
    the column map; ``q0, qw`` ``(M, 2)``: the floor trace relative to the camera.
    """

    view: np.ndarray
    trial: np.ndarray
    row: np.ndarray
    item: np.ndarray
    owner: np.ndarray
    colour: np.ndarray
    lam0: np.ndarray
    lam1: np.ndarray
    x0: np.ndarray
    xw: np.ndarray
    y0: np.ndarray
    yw: np.ndarray
    q0: np.ndarray
    qw: np.ndarray

    @classmethod
    def concat(cls, parts: list["RowSegments"]) -> "RowSegments":
        return cls(**{f: np.concatenate([getattr(p, f) for p in parts])
                      for f in cls.__dataclass_fields__})

    def __len__(self) -> int:
        return int(self.view.shape[0])


def expand_rows(first: np.ndarray, last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For candidates with row spans ``[first, last]``: (candidate index, row) of every row."""
    counts = np.maximum(last - first + 1, 0)
    owner = np.repeat(np.arange(first.shape[0]), counts)
    offsets = np.cumsum(counts) - counts
    rows = first[owner] + (np.arange(owner.shape[0]) - offsets[owner])
    return owner, rows


def _linear_window(g0: np.ndarray, g1: np.ndarray, lo: float | np.ndarray,
                   hi: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ``lam`` interval where ``lo <= g0 + g1 lam <= hi`` (empty: lower > upper)."""
    flat = np.abs(g1) < 1e-15
    safe = np.where(flat, 1.0, g1)
    a = (lo - g0) / safe
    b = (hi - g0) / safe
    lower = np.where(g1 > 0, a, b)
    upper = np.where(g1 > 0, b, a)
    inside = (g0 >= lo) & (g0 <= hi)
    lower = np.where(flat, np.where(inside, -np.inf, np.inf), lower)
    upper = np.where(flat, np.where(inside, np.inf, -np.inf), upper)
    return lower, upper


def floor_disk_rows(origin: np.ndarray, forward: np.ndarray, right: np.ndarray,
                    disks: np.ndarray, colours: np.ndarray, views: np.ndarray,
                    trials: np.ndarray, radius: float, disk_height: float, height: float,
                    tilt: float, intr: Intrinsics) -> RowSegments:
    """Row segments of every floor disk in every view, culling what covers no pixel centre.

    ``origin, forward, right`` ``(V, 3)``: camera frames; ``disks`` ``(V, D, 2)``: centres of
    the disks of each view's trial [m]; ``colours`` ``(V, D)``: COLOUR_*; ``views``,
    ``trials`` ``(V,)``; ``height`` [m] and ``tilt`` [rad]: camera height and downward tilt.
    """
    res, focal = intr.resolution, intr.focal_px
    ct, st = np.cos(tilt), np.sin(tilt)
    dz = disk_height - height  # < 0: disks lie below the camera
    rel = disks - origin[:, None, :2]
    s0 = rel[..., 0] * forward[:, None, 0] + rel[..., 1] * forward[:, None, 1]
    lat0 = rel[..., 0] * right[:, None, 0] + rel[..., 1] * right[:, None, 1]

    def depth(s):  # optical depth of a floor point at horizontal forward distance s
        return s * ct - dz * st

    def py(s):
        return intr.half + focal * (s * st + dz * ct) / depth(s)

    s_lo = np.maximum(s0 - radius, (intr.near + dz * st) / ct)
    s_hi = np.minimum(s0 + radius, (intr.far + dz * st) / ct)
    ok = (s_lo < s_hi) & (dz < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        first, last = pixel_span(np.where(ok, py(s_lo), np.nan),
                                 np.where(ok, py(s_hi), np.nan), res)
        ok &= first <= last
        ok &= np.abs(lat0) - radius <= intr.tan_half * depth(s_hi)  # inside the field of view
    v_idx, d_idx = np.nonzero(ok)
    cand, rows = expand_rows(first[v_idx, d_idx], last[v_idx, d_idx])
    v, d = v_idx[cand], d_idx[cand]
    q = row_offsets(rows, intr)
    t = dz / (q * ct - st)  # depth of the row's floor line (row below the horizon: > 0)
    s_row = t * (ct + q * st)
    half_chord2 = radius ** 2 - (s_row - s0[v, d]) ** 2
    keep = (half_chord2 > 0) & (t > 0)
    v, d, rows, t, s_row = v[keep], d[keep], rows[keep], t[keep], s_row[keep]
    half_chord = np.sqrt(half_chord2[keep])
    lat = lat0[v, d]
    m = v.shape[0]
    return RowSegments(
        view=views[v], trial=trials[v], row=rows, item=d.astype(np.int64),
        owner=np.full(m, -1, dtype=np.int64), colour=colours[v, d],
        lam0=lat - half_chord, lam1=lat + half_chord,
        x0=np.zeros(m), xw=np.ones(m), y0=t, yw=np.zeros(m),
        q0=s_row[:, None] * forward[v, :2], qw=right[v, :2].copy())


def part_rows(origin: np.ndarray, right: np.ndarray, axis: np.ndarray, up: np.ndarray,
              robots: np.ndarray, views: np.ndarray, trials: np.ndarray,
              owners: np.ndarray, part_index: np.ndarray, parts: PartSet,
              part_colours: np.ndarray,
              body_radius: float, intr: Intrinsics) -> RowSegments:
    """Row segments of robots' saturated parts (rectangles on their body's tangent planes).

    Candidates are flat arrays ``(C,)`` (one per view x other robot x part): camera frames
    ``origin, right, axis, up`` ``(C, 3)``, the owning robot's pose ``robots`` ``(C, 3)``,
    ``views``, ``trials``, ``owners`` (robot index), ``part_index`` into ``parts``
    (:class:`appearance.PartSet`) and ``part_colours`` ``(P,)`` COLOUR_*.
    """
    res, focal = intr.resolution, intr.focal_px
    az = robots[:, 2] + parts.azimuth[part_index]
    nx, ny = np.cos(az), np.sin(az)
    tx, ty = robots[:, 0] + body_radius * nx, robots[:, 1] + body_radius * ny
    # camera on the plane's outer side, else the part faces away: drop it right away
    facing = np.nonzero((origin[:, 0] - tx) * nx + (origin[:, 1] - ty) * ny > 0)[0]
    origin, right, axis, up = origin[facing], right[facing], axis[facing], up[facing]
    robots, views, trials = robots[facing], views[facing], trials[facing]
    owners, part_index = owners[facing], part_index[facing]
    nx, ny, tx, ty = nx[facing], ny[facing], tx[facing], ty[facing]
    zeros = np.zeros_like(nx)
    tangent = np.stack([-ny, nx, zeros], axis=-1)
    rel = np.stack([tx, ty, zeros], axis=-1) - origin
    ang = parts.angle[part_index]
    ca, sa = np.cos(ang), np.sin(ang)
    m1, m2 = parts.centre_t[part_index], parts.centre_z[part_index]
    hl, hw = parts.half_length[part_index], parts.half_width[part_index]
    # corners in plane coordinates (s1 along the tangent, s2 = height), then world
    sig = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=np.float64)
    s1 = m1[:, None] + sig[:, 0] * hl[:, None] * ca[:, None] - sig[:, 1] * hw[:, None] * sa[:, None]
    s2 = m2[:, None] + sig[:, 0] * hl[:, None] * sa[:, None] + sig[:, 1] * hw[:, None] * ca[:, None]
    corners = rel[:, None, :] + s1[..., None] * tangent[:, None, :]
    corners[..., 2] += s2
    yc = np.einsum("cak,ck->ca", corners, axis)
    xc = np.einsum("cak,ck->ca", corners, right)
    zc = np.einsum("cak,ck->ca", corners, up)
    in_front = yc > intr.near
    ok = in_front.any(axis=1) & (yc.min(axis=1) <= intr.far)
    all_front = in_front.all(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        pxs = intr.half + focal * xc / yc
        pys = intr.half + focal * zc / yc
    lo_r = np.where(all_front, pys.min(axis=1), -np.inf)
    hi_r = np.where(all_front, pys.max(axis=1), np.inf)
    first, last = pixel_span(lo_r, hi_r, res)
    c_first, c_last = pixel_span(np.where(all_front, pxs.min(axis=1), -np.inf),
                                 np.where(all_front, pxs.max(axis=1), np.inf), res)
    ok &= (first <= last) & (c_first <= c_last)
    idx = np.nonzero(ok)[0]
    cand, rows = expand_rows(first[idx], last[idx])
    c = idx[cand]
    q = row_offsets(rows, intr)
    rel_c, tan_c, ax, upc, rt = rel[c], tangent[c], axis[c], up[c], right[c]
    big_a = np.einsum("mk,mk->m", rel_c, upc)
    big_b = np.einsum("mk,mk->m", rel_c, ax)
    e1u = np.einsum("mk,mk->m", tan_c, upc)
    e1a = np.einsum("mk,mk->m", tan_c, ax)
    zu, za = upc[:, 2], ax[:, 2]
    gamma = big_a - q * big_b
    alpha = e1u - q * e1a
    beta = zu - q * za
    good = np.abs(beta) > 1e-12
    beta = np.where(good, beta, 1.0)
    k0, k1 = -gamma / beta, -alpha / beta  # the row's line in the plane: s2 = k0 + k1 s1
    cac, sac, m1c, m2c = ca[c], sa[c], m1[c], m2[c]
    lo1, hi1 = _linear_window(-m1c * cac + (k0 - m2c) * sac, cac + k1 * sac, -hl[c], hl[c])
    lo2, hi2 = _linear_window(m1c * sac + (k0 - m2c) * cac, -sac + k1 * cac, -hw[c], hw[c])
    y0 = big_b + k0 * za
    yw = e1a + k1 * za
    lo3, hi3 = _linear_window(y0, yw, intr.near, intr.far)
    lo4, hi4 = _outline_window(rel_c[:, :2], tan_c[:, :2],
                               robots[c, :2] - origin[c, :2], body_radius)
    lam0 = np.maximum(np.maximum(lo1, lo2), np.maximum(lo3, lo4))
    lam1 = np.minimum(np.minimum(hi1, hi2), np.minimum(hi3, hi4))
    keep = good & (lam0 < lam1)
    c, rows = c[keep], rows[keep]
    sel = np.nonzero(keep)[0]
    return RowSegments(
        view=views[c], trial=trials[c], row=rows, item=-(owners[c] + 1),
        owner=owners[c], colour=part_colours[part_index[c]],
        lam0=lam0[sel], lam1=lam1[sel],
        x0=np.einsum("mk,mk->m", rel_c, rt)[sel], xw=np.einsum("mk,mk->m", tan_c, rt)[sel],
        y0=y0[sel], yw=yw[sel], q0=rel_c[sel, :2], qw=tan_c[sel, :2])


def _outline_window(q0: np.ndarray, qw: np.ndarray, centre: np.ndarray, radius: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The ``lam`` interval of trace ``q0 + lam qw`` inside the body's outline as seen from
    the camera: the wedge between the two tangent rays from the camera to the circle at
    ``centre`` (all ``(M, 2)``, relative to the camera). Parts are decals of their body:
    they are drawn only where the pixel's ray, extended, would meet the body's cylinder."""
    dist = np.sqrt(_dot(centre, centre))
    sin_b = np.clip(radius / dist, 0.0, 1.0)
    cos_b = np.sqrt(1.0 - sin_b ** 2)
    ch = centre / dist[:, None]
    plus = np.stack([ch[:, 0] * cos_b - ch[:, 1] * sin_b, ch[:, 0] * sin_b + ch[:, 1] * cos_b], -1)
    minus = np.stack([ch[:, 0] * cos_b + ch[:, 1] * sin_b, -ch[:, 0] * sin_b + ch[:, 1] * cos_b], -1)
    # inside the wedge: counter-clockwise of the minus ray and clockwise of the plus ray
    lo1, hi1 = _linear_window(_cross(minus, q0), _cross(minus, qw), 0.0, np.inf)
    lo2, hi2 = _linear_window(_cross(q0, plus), _cross(qw, plus), 0.0, np.inf)
    return np.maximum(lo1, lo2), np.minimum(hi1, hi2)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _in_shadow(p: np.ndarray, c: np.ndarray, radius: float, cos_b: np.ndarray) -> np.ndarray:
    """Is floor point ``p`` (relative to the camera) hidden by the circle at ``c``?"""
    pc = p - c
    inside = _dot(pc, pc) <= radius * radius
    dist_p = np.sqrt(_dot(p, p))
    dist_c = np.sqrt(_dot(c, c))
    in_cone = _dot(p, c) >= dist_p * dist_c * cos_b
    return inside | (in_cone & (_dot(p, pc) >= 0))


def shadow_intervals(q0: np.ndarray, qw: np.ndarray, centres: np.ndarray, radius: float,
                     active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The ``lam`` interval of each trace line ``q0 + lam qw`` hidden by each body.

    ``q0, qw`` ``(M, 2)``; ``centres`` ``(M, K, 2)``: body centres relative to the camera;
    ``active`` ``(M, K)``: which bodies may occlude. Returns ``lo, hi`` ``(M, K)``; no
    occlusion is ``(+inf, -inf)``. Bodies containing the camera do not occlude.
    """
    q0 = q0[:, None, :]
    qw = qw[:, None, :]
    dist2 = _dot(centres, centres)
    active = active & (dist2 > radius * radius * (1 + 1e-9))
    dist = np.sqrt(np.where(active, dist2, 1.0))
    sin_b = np.where(active, radius / dist, 0.0)
    cos_b = np.sqrt(1.0 - sin_b ** 2)
    ch = centres / dist[..., None]
    tangent_len = dist * cos_b
    cands, valid = [], []
    for sign in (+1.0, -1.0):  # the two tangent rays, beyond their tangent points
        tx = ch[..., 0] * cos_b - sign * ch[..., 1] * sin_b
        ty = sign * ch[..., 0] * sin_b + ch[..., 1] * cos_b
        tdir = np.stack([tx, ty], axis=-1)
        cr = _cross(qw, tdir)
        ok = np.abs(cr) > 1e-15
        lam = -_cross(q0, tdir) / np.where(ok, cr, 1.0)
        along = _dot(q0 + lam[..., None] * qw, tdir)
        cands.append(lam)
        valid.append(ok & (along >= tangent_len * (1 - 1e-12)))
    w = q0 - centres  # the circle, on its near arc
    a2 = _dot(qw, qw)
    b2 = 2.0 * _dot(qw, w)
    c2 = _dot(w, w) - radius * radius
    disc = b2 * b2 - 4.0 * a2 * c2
    root = np.sqrt(np.maximum(disc, 0.0))
    for sign in (+1.0, -1.0):
        lam = (-b2 + sign * root) / (2.0 * a2)
        p = q0 + lam[..., None] * qw
        near_arc = _dot(p, p - centres) <= 1e-12
        cands.append(lam)
        valid.append((disc >= 0) & near_arc)
    lam = np.stack(cands, axis=-1)
    ok = np.stack(valid, axis=-1) & active[..., None]
    lo = np.where(ok, lam, np.inf).min(axis=-1)
    hi = np.where(ok, lam, -np.inf).max(axis=-1)
    single = ok.sum(axis=-1) == 1
    if single.any():  # the line leaves the shadow along a ray direction: a half-line
        probe = np.where(single, lo, 0.0) + 1e3
        ahead = _in_shadow(q0 + probe[..., None] * qw, centres, radius, cos_b)
        lo = np.where(single & ~ahead, -np.inf, lo)
        hi = np.where(single & ahead, np.inf, hi)
    none = ~ok.any(axis=-1)
    lo = np.where(none, np.inf, lo)
    hi = np.where(none, -np.inf, hi)
    return lo, hi


def visible_pieces(lam0: np.ndarray, lam1: np.ndarray, lo: np.ndarray, hi: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``[lam0, lam1]`` minus the hidden intervals ``[lo, hi]`` ``(M, K)``.

    Returns piece starts and ends ``(M, K + 1)``; empty pieces have ``start >= end``.
    """
    order = np.argsort(lo, axis=1)
    lo_s = np.take_along_axis(lo, order, axis=1)
    hi_s = np.take_along_axis(hi, order, axis=1)
    reach = np.maximum.accumulate(hi_s, axis=1)
    starts = np.concatenate([lam0[:, None], reach], axis=1)
    ends = np.concatenate([lo_s, lam1[:, None]], axis=1)
    ends[:, :-1] = np.where(np.isinf(lo_s), -np.inf, ends[:, :-1])
    starts = np.maximum(starts, lam0[:, None])
    ends = np.minimum(ends, lam1[:, None])
    return starts, ends


def piece_columns(seg: RowSegments, starts: np.ndarray, ends: np.ndarray, intr: Intrinsics
                  ) -> tuple[np.ndarray, np.ndarray]:
    """First and last column of each piece ``(M, K+1)`` (empty where first > last)."""
    half, focal = intr.half, intr.focal_px

    def px(lam):
        return half + focal * (seg.x0[:, None] + lam * seg.xw[:, None]) / (
            seg.y0[:, None] + lam * seg.yw[:, None])

    with np.errstate(invalid="ignore", divide="ignore"):
        good = starts < ends
        a = px(np.where(good, starts, 0.0))
        b = px(np.where(good, ends, 0.0))
        lo = np.where(good, np.minimum(a, b), np.nan)
        hi = np.where(good, np.maximum(a, b), np.nan)
    return pixel_span(lo, hi, intr.resolution)
