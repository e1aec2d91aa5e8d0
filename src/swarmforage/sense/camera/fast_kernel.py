"""The fast camera as one numba kernel: every view's blobs, the same numbers as the numpy path.

``fast.FastCamera.observe`` runs this kernel when numba is available (``swarmforage.accel``).
It is the numpy pipeline (``scanline`` -> ``runs`` -> ``vrep_blob``) re-written view by
view, operation by operation, so that every float comes out bit for bit the same:

- each arithmetic expression keeps numpy's evaluation order; 3-vector dot products use the
  order numpy's ``einsum`` sums them in, ``(a0 b0 + a2 b2) + a1 b1`` (``geometry.dot3``);
- sin, cos and sqrt are the same functions in numba and numpy (checked by the tests);
  the rectangle search's sines come from a table numpy computes (``angle_table``); the
  numpy path's arc-function occlusion pre-test is replaced by a looser one
  (``_may_hide``) that decides no pixel;
- ties are broken as numpy breaks them: segments are generated in numpy's order (disks
  by index, then robots by index, their parts by index, rows upwards), runs are sorted
  stably by (row, first column), blobs are numbered in the raster order of their first
  run and listed largest first.

What makes it fast, besides running compiled and in parallel over views: culling before
any row is expanded. A view only looks at the disks and robots whose bounding circles meet
its horizontal field of view (a wedge) within the farthest distance anything can still
cover a pixel centre (floor disks: the farthest image row that meets the floor before the
far plane; robot parts: the far plane). Both lists come from a per-trial uniform grid, so
a view's work does not grow with the number of robots or disks in the arena. The numpy
path applies the same tests later (per disk, per part, per pixel), so culling changes no
result.

And keeping numba's overheads out of the inner loops: the per-view functions are compiled
without reference counting (``_borrow``), and per-item work (parts, disks, rectangle
stages, occluder pre-tests) runs in loops inside one call rather than in a call per item,
as a call passes every array argument as a struct of several words.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir

from ...accel import load_numba
from ...neighbours import sort_ascending

nb = load_numba()
cgutils, types = nb.core.cgutils, nb.types

#: Layout of the ``prm`` float array the kernel reads its scalars from.
(P_RES, P_FOCAL, P_NEAR, P_FAR, P_HALF, P_TAN_HALF, P_HEIGHT, P_OFFSET, P_CT, P_ST,
 P_DISK_R, P_DISK_H, P_ROBOT_R, P_REACH, P_FLOOR_RANGE, P_ROBOT_RANGE, P_TAN_WEDGE,
 P_PAPER_RULE, P_DISK_CELL, P_ROBOT_CELL, P_DISK_R2) = range(21)
N_PARAMS = 21
#: Columns of the ``parts`` float array: azimuth, centre_t, centre_z, cos and sin of the
#: angle, half length, half width, colour code.
N_PART_COLS = 8
#: Points per trial up to which the culling scans them all (no grid).
GRID_MIN = 128
#: Views in a call from which they are processed on several threads.
PARALLEL_VIEWS = 1000

_INF = np.inf
_SEG_F = 10  # lam0, lam1, x0, xw, y0, yw, q0x, q0y, qwx, qwy
_SEG_I = 4   # row, item, owner, colour
_RUN_I = 5   # row, c0, c1, item, colour

_jit = nb.njit(cache=True, error_model="numpy", fastmath=False)
#: The per-view functions only borrow arrays from their callers; they are compiled
#: without numba's reference counting (``_nrt=False``). With it, numba increments and
#: decrements every array argument and view and relies on a pruning pass to remove the
#: pairs, which fails in functions of this size and shape: dozens of atomic calls per
#: view were left in ``one_view``, ``_blobs``, ``_runs``, ``_candidates`` and
#: ``_rectangle_search``, about a quarter of a view's cost. They must allocate nothing
#: (numba refuses to compile an allocation without it, e.g. a slice copy between two
#: rows of one array, which may overlap).
_borrow = nb.njit(cache=True, error_model="numpy", fastmath=False, _nrt=False)


@_jit
def _dot3(a0, a1, a2, b0, b1, b2):
    return (a0 * b0 + a2 * b2) + a1 * b1


@_jit
def _max(a, b):
    return a if a >= b else b


@_jit
def _min(a, b):
    return a if a <= b else b


@_jit
def _lower(acc, x):
    """``_min(acc, x)`` for numbers that are not NaN, written as x86's ``minsd`` reads
    (``x < acc ? x : acc``) so that it compiles to one instruction, not a compare and a
    blend; ``_rectangle_search``'s points and projections are never NaN."""
    return x if x < acc else acc


@_jit
def _upper(acc, x):
    """``_max(acc, x)`` for numbers that are not NaN, as ``maxsd`` (see ``_lower``)."""
    return x if x > acc else acc


@_jit
def _pixel_span(lo, hi, res):
    """geometry.pixel_span for one interval: (first, last), empty when first > last."""
    if math.isnan(lo) or math.isnan(hi):
        return 1, 0
    first = _max(np.ceil(lo - 0.5), 0.0)
    last = _min(np.floor(hi - 0.5), res - 1.0)
    if first > last:  # also keeps the int conversions below finite
        return 1, 0
    return int(first), int(last)


@_jit
def _linear_window(g0, g1, lo, hi):
    """scanline._linear_window for one line."""
    flat = abs(g1) < 1e-15
    safe = 1.0 if flat else g1
    a = (lo - g0) / safe
    b = (hi - g0) / safe
    if flat:
        if g0 >= lo and g0 <= hi:
            return -_INF, _INF
        return _INF, -_INF
    if g1 > 0:
        return a, b
    return b, a


@_jit
def _outline_window(q0x, q0y, qwx, qwy, cx, cy, radius):
    """scanline._outline_window for one trace."""
    dist = math.sqrt(cx * cx + cy * cy)
    sin_b = _min(_max(radius / dist, 0.0), 1.0)
    cos_b = math.sqrt(1.0 - sin_b * sin_b)
    chx, chy = cx / dist, cy / dist
    px, py = chx * cos_b - chy * sin_b, chx * sin_b + chy * cos_b
    mx, my = chx * cos_b + chy * sin_b, -chx * sin_b + chy * cos_b
    lo1, hi1 = _linear_window(mx * q0y - my * q0x, mx * qwy - my * qwx, 0.0, _INF)
    lo2, hi2 = _linear_window(q0x * py - q0y * px, qwx * py - qwy * px, 0.0, _INF)
    return _max(lo1, lo2), _min(hi1, hi2)


@_jit
def _in_shadow(px, py, cx, cy, radius, cos_b):
    """scanline._in_shadow for one point."""
    pcx, pcy = px - cx, py - cy
    if pcx * pcx + pcy * pcy <= radius * radius:
        return True
    dist_p = math.sqrt(px * px + py * py)
    dist_c = math.sqrt(cx * cx + cy * cy)
    in_cone = px * cx + py * cy >= dist_p * dist_c * cos_b
    return in_cone and (px * pcx + py * pcy >= 0)


@_jit
def _shadow_interval(q0x, q0y, qwx, qwy, cx, cy, radius):
    """scanline.shadow_intervals for one trace line and one active body: (lo, hi)."""
    dist2 = cx * cx + cy * cy
    if not dist2 > radius * radius * (1 + 1e-9):
        return _INF, -_INF
    dist = math.sqrt(dist2)
    sin_b = radius / dist
    cos_b = math.sqrt(1.0 - sin_b * sin_b)
    chx, chy = cx / dist, cy / dist
    tangent_len = dist * cos_b
    lo, hi, found = _INF, -_INF, 0
    for sign in (1.0, -1.0):
        tx = chx * cos_b - sign * chy * sin_b
        ty = sign * chx * sin_b + chy * cos_b
        cr = qwx * ty - qwy * tx
        ok = abs(cr) > 1e-15
        lam = -(q0x * ty - q0y * tx) / (cr if ok else 1.0)
        along = (q0x + lam * qwx) * tx + (q0y + lam * qwy) * ty
        if ok and along >= tangent_len * (1 - 1e-12):
            lo, hi, found = _min(lo, lam), _max(hi, lam), found + 1
    wx, wy = q0x - cx, q0y - cy
    a2 = qwx * qwx + qwy * qwy
    b2 = 2.0 * (qwx * wx + qwy * wy)
    c2 = (wx * wx + wy * wy) - radius * radius
    disc = b2 * b2 - 4.0 * a2 * c2
    root = math.sqrt(_max(disc, 0.0))
    for sign in (1.0, -1.0):
        lam = (-b2 + sign * root) / (2.0 * a2)
        px, py = q0x + lam * qwx, q0y + lam * qwy
        if disc >= 0 and px * (px - cx) + py * (py - cy) <= 1e-12:
            lo, hi, found = _min(lo, lam), _max(hi, lam), found + 1
    if found == 1:
        probe = lo + 1e3
        if _in_shadow(q0x + probe * qwx, q0y + probe * qwy, cx, cy, radius, cos_b):
            hi = _INF
        else:
            lo = -_INF
    if found == 0:
        return _INF, -_INF
    return lo, hi


@_jit
def _body_bounds(cx, cy, radius, fx, fy, rx, ry):
    """The body half of ``_may_hide``, once per view and body at ``(cx, cy)`` (relative
    to the camera): its nearest distance, its forward distance and the slopes
    ``lateral / forward`` of its two tangent rays."""
    d2 = cx * cx + cy * cy
    ac, lc = cx * fx + cy * fy, cx * rx + cy * ry
    root = radius * math.sqrt(_max(d2 - radius * radius, 0.0))
    den = ac * ac - radius * radius
    return math.sqrt(d2) - radius, ac, (ac * lc - root) / den, (ac * lc + root) / den


@_jit
def _may_hide(near_c, ac, u0, u1, radius, far, ahead, s0, s1):
    """Can a body (``_body_bounds``: nearest distance, forward distance, tangent slopes)
    hide part of a segment (its ends' farthest distance, whether both are ahead of the
    camera, their slopes)?

    A conservative test, looser than ``fast._may_occlude`` (never false where that is
    true), without its arc functions: the body must be nearer than the segment's farther
    end, and (when the body and both ends lie ahead of the camera) the slopes ``lateral /
    forward`` of the body's tangent rays must overlap those of the ends. A body it keeps
    needlessly gets an exact shadow interval that misses the segment: no piece changes.
    """
    if near_c >= far * (1 + 1e-9) + 1e-12:
        return False
    if not (ahead and ac > 1.001 * radius):
        return True
    margin = 1e-7 * (1.0 + u0 * u0 + u1 * u1 + s0 * s0 + s1 * s1)
    return not (u1 < _min(s0, s1) - margin or u0 > _max(s0, s1) + margin)


@_jit
def _extent(poses, disks):
    """Half side of a square around the origin holding every robot and disk."""
    half = 1e-9
    for b in range(poses.shape[0]):
        for i in range(poses.shape[1]):
            half = max(half, abs(poses[b, i, 0]), abs(poses[b, i, 1]))
        for i in range(disks.shape[1]):
            half = max(half, abs(disks[b, i, 0]), abs(disks[b, i, 1]))
    return half * (1 + 1e-12)


@_jit
def _grid_cells(half, cell, count):
    """Cells per side of a grid of ``count`` points per trial: one (a plain scan in index
    order) up to ``GRID_MIN`` points, else about ``cell`` metres each."""
    if count <= GRID_MIN:
        return 1
    return max(1, min(int(2.0 * half / cell), 1024))


@_jit
def _build_grid(xy, half, cells):
    """Counting sort of every trial's points ``xy`` ``(B, M, 2)`` into ``cells x cells``
    cells over the square ``|x|, |y| <= half``: (start ``(B * cells^2 + 1,)``, indices),
    indices ascending within a cell."""
    batch, m = xy.shape[0], xy.shape[1]
    size = 2.0 * half / cells
    cell_of = np.empty(batch * m, np.int64)
    count = np.zeros(batch * cells * cells + 1, np.int64)
    for b in range(batch):
        for i in range(m):
            gx = min(max(int((xy[b, i, 0] + half) / size), 0), cells - 1)
            gy = min(max(int((xy[b, i, 1] + half) / size), 0), cells - 1)
            c = (b * cells + gy) * cells + gx
            cell_of[b * m + i] = c
            count[c + 1] += 1
    for c in range(batch * cells * cells):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    index = np.empty(batch * m, np.int64)
    for j in range(batch * m):
        c = cell_of[j]
        index[fill[c]] = j % m
        fill[c] += 1
    return count, index


@_borrow
def _candidates(out, b, xy, start, index, cells, half, ox, oy, fx, fy, rx, ry, extent,
                rng, tan_w):
    """Fill ``out`` with the (ascending) indices of the points of trial ``b`` whose circles
    of radius ``extent`` may meet the view's field-of-view wedge within ``rng``; return
    their number (``-1`` if ``out`` may be too small: it needs room for every point of a
    visited cell, as every point is written before it is tested)."""
    size = 2.0 * half / cells
    reach = rng + extent
    if tan_w < _INF:  # bounding box of the sector: apex, arc ends, arc's axis extremes
        cos_w = 1.0 / math.sqrt(1.0 + tan_w * tan_w)
        ax, bx = rng * cos_w * (fx + tan_w * rx), rng * cos_w * (fx - tan_w * rx)
        ay, by = rng * cos_w * (fy + tan_w * ry), rng * cos_w * (fy - tan_w * ry)
        x0 = min(0.0, ax, bx, -rng if -fx >= cos_w else 0.0)
        x1 = max(0.0, ax, bx, rng if fx >= cos_w else 0.0)
        y0 = min(0.0, ay, by, -rng if -fy >= cos_w else 0.0)
        y1 = max(0.0, ay, by, rng if fy >= cos_w else 0.0)
        x0, x1, y0, y1 = ox + x0 - extent, ox + x1 + extent, oy + y0 - extent, oy + y1 + extent
    else:
        x0, x1, y0, y1 = ox - reach, ox + reach, oy - reach, oy + reach
    gx0 = min(max(int((x0 + half) / size), 0), cells - 1)
    gx1 = min(max(int((x1 + half) / size), 0), cells - 1)
    gy0 = min(max(int((y0 + half) / size), 0), cells - 1)
    gy1 = min(max(int((y1 + half) / size), 0), cells - 1)
    slack = extent * math.sqrt(1.0 + tan_w * tan_w)
    narrow = tan_w < _INF
    n = 0
    for gy in range(gy0, gy1 + 1):
        for gx in range(gx0, gx1 + 1):
            c = (b * cells + gy) * cells + gx
            if n + start[c + 1] - start[c] > out.shape[0]:
                return -1
            for j in range(start[c], start[c + 1]):
                # without branches: about half the points fail, unpredictably
                i = index[j]
                dx, dy = xy[b, i, 0] - ox, xy[b, i, 1] - oy
                along = dx * fx + dy * fy
                drop = ((dx * dx + dy * dy > reach * reach) | (along < -extent)
                        | (narrow & (abs(dx * rx + dy * ry) - tan_w * along > slack)))
                out[n] = i
                n += not drop
    if gx1 > gx0 or gy1 > gy0:  # several cells: restore index order
        sort_ascending(out, n)
    return n


@_jit
def _disk_rows(prm, dx, dy, ox, oy, fx, fy, rx, ry):
    """The image rows a floor disk at ``(dx, dy)`` may cover in one view, ``(first, last)``
    (empty when first > last), and its forward and lateral distance from the camera."""
    res, focal, half = prm[P_RES], prm[P_FOCAL], prm[P_HALF]
    ct, st = prm[P_CT], prm[P_ST]
    radius = prm[P_DISK_R]
    dz = prm[P_DISK_H] - prm[P_HEIGHT]
    relx, rely = dx - ox, dy - oy
    s0 = relx * fx + rely * fy
    lat0 = relx * rx + rely * ry
    s_lo = _max(s0 - radius, (prm[P_NEAR] + dz * st) / ct)
    s_hi = _min(s0 + radius, (prm[P_FAR] + dz * st) / ct)
    if not (s_lo < s_hi and dz < 0):
        return 1, 0, s0, lat0
    dep_lo = s_lo * ct - dz * st
    dep_hi = s_hi * ct - dz * st
    first, last = _pixel_span(half + focal * (s_lo * st + dz * ct) / dep_lo,
                              half + focal * (s_hi * st + dz * ct) / dep_hi, res)
    if first > last or not abs(lat0) - radius <= prm[P_TAN_HALF] * dep_hi:
        return 1, 0, s0, lat0
    return first, last, s0, lat0


@_borrow
def _disk_segments(sf, si, prm, rows, cand, n_cand, disks, collected, b, ox, oy, fx, fy,
                   rx, ry):
    """scanline.floor_disk_rows for the candidate disks ``cand[:n_cand]`` of trial ``b``
    in one view: their row segments into ``sf``/``si``; return their number (-1: out of
    room). One call for all disks: a call per disk, with its array arguments, cost as
    much as the disk."""
    m = 0
    for a in range(n_cand):
        d = cand[a]
        colour = 1 if collected[b, d] else 2  # COLOUR_RED, COLOUR_GREEN
        first, last, s0, lat0 = _disk_rows(prm, disks[b, d, 0], disks[b, d, 1], ox, oy, fx,
                                           fy, rx, ry)
        for j in range(first, last + 1):
            t, s_row = rows[1, j], rows[2, j]
            half_chord2 = prm[P_DISK_R2] - (s_row - s0) * (s_row - s0)
            if not (half_chord2 > 0 and t > 0):
                continue
            if m == sf.shape[0]:
                return -1
            half_chord = math.sqrt(half_chord2)
            sf[m, 0], sf[m, 1] = lat0 - half_chord, lat0 + half_chord
            sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = 0.0, 1.0, t, 0.0
            sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = s_row * fx, s_row * fy, rx, ry
            si[m, 0], si[m, 1], si[m, 2], si[m, 3] = j, d, -1, colour
            m += 1
    return m


@_jit
def _part_misses(xc, yc, zc, radius, near, far, focal, half, res):
    """Does a part of centre ``(xc, yc, zc)`` (camera coordinates) and half diagonal
    ``radius`` provably cover no pixel centre? Then ``_part_segments`` would find no row
    or no column of pixel centres between its projected corners, or every corner beyond
    the far plane: it can skip projecting them.

    Every corner lies within ``radius`` of the centre (a slightly larger ``r``, for the
    rounding of the corners' coordinates): its depth ``y >= yc - r``, and when that is in
    front of the near plane (the corners' projections are then the ones used),
    ``|x / y - xc / yc| <= r (yc + |xc|) / (yc (yc - r))``, likewise for ``z``. The
    projections of the corners lie within these bounds, widened by 1e-6 px for rounding
    (their errors are ~1e-12 px); a span of pixel centres empty for the wider interval
    is empty for the narrower one."""
    r = radius * (1.0 + 1e-9) + 1e-12
    nearest = yc - r
    if nearest > far * (1.0 + 1e-9):
        return True
    if not nearest > near * (1.0 + 1e-9) + 1e-12:
        return False
    inv = focal / yc
    scale = inv * r / nearest * (1.0 + 1e-9)
    du = scale * (yc + abs(xc)) + 1e-6
    dw = scale * (yc + abs(zc)) + 1e-6
    u = half + inv * xc
    w = half + inv * zc
    first, last = _pixel_span(w - dw, w + dw, res)
    c_first, c_last = _pixel_span(u - du, u + du, res)
    return first > last or c_first > c_last


@_borrow
def _robot_segments(sf, si, m, prm, rows, parts, b, k, poses, normals, frame):
    """scanline.part_rows for every part of robot ``k`` of trial ``b`` in one view
    (``frame``: origin, right, axis, up as 12 floats; ``normals``: cos and sin of every
    part's azimuth in the world): append their row segments from row ``m``; return the
    new count (-1: out of room). Parts facing away or covering no pixel centre
    (``_part_misses``) are dropped here, before the call that projects the others: a
    call with this many array arguments costs more than the tests."""
    body_radius = prm[P_ROBOT_R]
    ox, oy, oz = frame[0], frame[1], frame[2]
    rx_, ry_ = poses[b, k, 0], poses[b, k, 1]
    for p in range(parts.shape[0]):
        nx, ny = normals[b, k, p, 0], normals[b, k, p, 1]
        tx, ty = rx_ + body_radius * nx, ry_ + body_radius * ny
        if not (ox - tx) * nx + (oy - ty) * ny > 0:
            continue
        m1 = parts[p, 1]  # the part's centre, relative to the camera
        cx, cy, cz = (tx - ox) + m1 * -ny, (ty - oy) + m1 * nx, (0.0 - oz) + parts[p, 2]
        hl, hw = parts[p, 5], parts[p, 6]
        if _part_misses(_dot3(cx, cy, cz, frame[3], frame[4], frame[5]),
                        _dot3(cx, cy, cz, frame[6], frame[7], frame[8]),
                        _dot3(cx, cy, cz, frame[9], frame[10], frame[11]),
                        math.sqrt(hl * hl + hw * hw), prm[P_NEAR], prm[P_FAR], prm[P_FOCAL],
                        prm[P_HALF], prm[P_RES]):
            continue
        m = _part_segments(sf, si, m, prm, rows, parts, p, b, k, poses, normals, frame)
        if m < 0:
            return -1
    return m


@_borrow
def _part_segments(sf, si, m, prm, rows, parts, p, b, k, poses, normals, frame):
    """scanline.part_rows for part ``p`` of robot ``k`` (facing the camera) of trial ``b``
    in one view: append its row segments."""
    res, focal, half, near, far = (prm[P_RES], prm[P_FOCAL], prm[P_HALF], prm[P_NEAR],
                                   prm[P_FAR])
    body_radius = prm[P_ROBOT_R]
    ox, oy, oz = frame[0], frame[1], frame[2]
    rtx, rty, rtz = frame[3], frame[4], frame[5]
    axx, axy, axz = frame[6], frame[7], frame[8]
    upx, upy, upz = frame[9], frame[10], frame[11]
    nx, ny = normals[b, k, p, 0], normals[b, k, p, 1]
    rx_, ry_ = poses[b, k, 0], poses[b, k, 1]
    tx, ty = rx_ + body_radius * nx, ry_ + body_radius * ny
    tgx, tgy, tgz = -ny, nx, 0.0
    relx, rely, relz = tx - ox, ty - oy, 0.0 - oz
    m1, m2, ca, sa, hl, hw = parts[p, 1], parts[p, 2], parts[p, 3], parts[p, 4], parts[p, 5], parts[p, 6]
    ymin = _INF
    xpmin, xpmax, ypmin, ypmax = _INF, -_INF, _INF, -_INF
    any_front, all_front = False, True
    for corner in range(4):
        s0 = 1.0 if corner < 2 else -1.0
        s1 = 1.0 if corner % 2 == 0 else -1.0
        c1 = (m1 + s0 * hl * ca) - s1 * hw * sa
        c2 = (m2 + s0 * hl * sa) + s1 * hw * ca
        px_, py_, pz_ = relx + c1 * tgx, rely + c1 * tgy, (relz + c1 * tgz) + c2
        yc = _dot3(px_, py_, pz_, axx, axy, axz)
        xc = _dot3(px_, py_, pz_, rtx, rty, rtz)
        zc = _dot3(px_, py_, pz_, upx, upy, upz)
        ymin = _min(ymin, yc)
        if yc > near:
            any_front = True
        else:
            all_front = False
        u = half + focal * xc / yc
        w = half + focal * zc / yc
        xpmin, xpmax = _min(xpmin, u), _max(xpmax, u)
        ypmin, ypmax = _min(ypmin, w), _max(ypmax, w)
    if not (any_front and ymin <= far):
        return m
    if not all_front:
        xpmin, xpmax, ypmin, ypmax = -_INF, _INF, -_INF, _INF
    first, last = _pixel_span(ypmin, ypmax, res)
    c_first, c_last = _pixel_span(xpmin, xpmax, res)
    if first > last or c_first > c_last:
        return m
    big_a = _dot3(relx, rely, relz, upx, upy, upz)
    big_b = _dot3(relx, rely, relz, axx, axy, axz)
    e1u = _dot3(tgx, tgy, tgz, upx, upy, upz)
    e1a = _dot3(tgx, tgy, tgz, axx, axy, axz)
    x0 = _dot3(relx, rely, relz, rtx, rty, rtz)
    xw = _dot3(tgx, tgy, tgz, rtx, rty, rtz)
    lo4, hi4 = _outline_window(relx, rely, tgx, tgy, rx_ - ox, ry_ - oy,
                               body_radius)
    for j in range(first, last + 1):
        q = rows[0, j]
        gamma = big_a - q * big_b
        alpha = e1u - q * e1a
        beta = upz - q * axz
        good = abs(beta) > 1e-12
        if not good:
            continue
        k0, k1 = -gamma / beta, -alpha / beta
        lo1, hi1 = _linear_window(-m1 * ca + (k0 - m2) * sa, ca + k1 * sa, -hl, hl)
        lo2, hi2 = _linear_window(m1 * sa + (k0 - m2) * ca, -sa + k1 * ca, -hw, hw)
        y0 = big_b + k0 * axz
        yw = e1a + k1 * axz
        lo3, hi3 = _linear_window(y0, yw, near, far)
        lam0 = _max(_max(lo1, lo2), _max(lo3, lo4))
        lam1 = _min(_min(hi1, hi2), _min(hi3, hi4))
        if not lam0 < lam1:
            continue
        if m == sf.shape[0]:
            return -1
        sf[m, 0], sf[m, 1], sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = lam0, lam1, x0, xw, y0, yw
        sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = relx, rely, tgx, tgy
        si[m, 0], si[m, 1], si[m, 2], si[m, 3] = j, -(k + 1), k, int(parts[p, 7])
        m += 1
    return m


@_borrow
def _runs(sf, si, n_seg, ri, prm, own, occ, n_occ, trial_xy, frame, lo, hi, bodies):
    """Occlusion and columns (fast.runs, scanline.visible_pieces / piece_columns) of the
    view's segments: append the visible runs to ``ri``; return their number (-1: full).
    ``bodies`` ``(N, 6)`` takes each possible occluder's ``_body_bounds``, computed once
    for all segments."""
    res, focal, half, radius = prm[P_RES], prm[P_FOCAL], prm[P_HALF], prm[P_ROBOT_R]
    ox, oy, rx, ry = frame[0], frame[1], frame[3], frame[4]
    fx, fy = -ry, rx
    for t in range(n_occ):
        cx, cy = trial_xy[occ[t], 0] - ox, trial_xy[occ[t], 1] - oy
        bodies[t, 0], bodies[t, 1] = cx, cy
        bodies[t, 2], bodies[t, 3], bodies[t, 4], bodies[t, 5] = _body_bounds(
            cx, cy, radius, fx, fy, rx, ry)
    r = 0
    for s in range(n_seg):
        owner = si[s, 2]
        q0x, q0y, qwx, qwy = sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9]
        e0x, e0y = q0x + sf[s, 0] * qwx, q0y + sf[s, 0] * qwy
        e1x, e1y = q0x + sf[s, 1] * qwx, q0y + sf[s, 1] * qwy
        far = math.sqrt(_max(e0x * e0x + e0y * e0y, e1x * e1x + e1y * e1y))
        a0, a1 = e0x * fx + e0y * fy, e1x * fx + e1y * fy
        ahead = a0 > 0 and a1 > 0
        s0 = (e0x * rx + e0y * ry) / a0 if ahead else 0.0
        s1 = (e1x * rx + e1y * ry) / a1 if ahead else 0.0
        a = 0
        for t in range(n_occ):
            k = occ[t]
            if k == own or k == owner or not _may_hide(
                    bodies[t, 2], bodies[t, 3], bodies[t, 4], bodies[t, 5], radius, far, ahead,
                    s0, s1):
                continue
            cx, cy = bodies[t, 0], bodies[t, 1]
            l_, h_ = _shadow_interval(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], cx, cy, radius)
            # insert by lo, after equal ones (numpy's argsort is stable on short rows)
            i = a
            while i > 0 and lo[i - 1] > l_:
                lo[i], hi[i] = lo[i - 1], hi[i - 1]
                i -= 1
            lo[i], hi[i] = l_, h_
            a += 1
        lam0, lam1 = sf[s, 0], sf[s, 1]
        x0, xw, y0, yw = sf[s, 2], sf[s, 3], sf[s, 4], sf[s, 5]
        reach = -_INF
        for piece in range(a + 1):
            start = lam0 if piece == 0 else reach
            if piece < a:
                end = -_INF if math.isinf(lo[piece]) else lo[piece]
                reach = _max(reach, hi[piece])
            else:
                end = lam1
            start, end = _max(start, lam0), _min(end, lam1)
            if not start < end:
                continue
            pa = half + focal * (x0 + start * xw) / (y0 + start * yw)
            pb = half + focal * (x0 + end * xw) / (y0 + end * yw)
            if math.isnan(pa) or math.isnan(pb):
                continue
            first, last = _pixel_span(_min(pa, pb), _max(pa, pb), res)
            if first > last:
                continue
            if r == ri.shape[0]:
                return -1
            ri[r, 0], ri[r, 1], ri[r, 2], ri[r, 3], ri[r, 4] = si[s, 0], first, last, si[s, 1], si[s, 3]
            r += 1
    return r


@_borrow
def _stable_order(key, order):
    """``order`` = the stable argsort of ``key`` (insertion sort: runs come mostly in
    order already, and there are few of them)."""
    for i in range(key.shape[0]):
        v = key[i]
        k = i - 1
        while k >= 0 and key[order[k]] > v:
            order[k + 1] = order[k]
            k -= 1
        order[k + 1] = i


@_borrow
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@_borrow
def _union(parent, a, b):
    ra, rb = _find(parent, a), _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@nb.extending.intrinsic
def _boxes(typingctx, px, py, m, c, s):
    """The bounding boxes of the points ``px, py[:m]`` rotated by 4 angles (cos ``c``,
    sin ``s``, 4-tuples): per angle its x min, x max, y min, y max, as 16 floats.

    The 4 angles are the lanes of one ``<4 x double>`` vector: LLVM does not vectorise
    the scalar form. Each lane computes ``x * c - y * s``, ``x * s + y * c`` and keeps
    ``_lower`` / ``_upper`` of them, the same IEEE operations in the same order (no
    fused multiply-add: the function has no fast-math flags), so the same bits."""
    sig = types.UniTuple(types.float64, 16)(px, py, m, c, s)

    def codegen(context, builder, sig, args):
        vec = ir.VectorType(ir.DoubleType(), 4)
        lane = [ir.Constant(ir.IntType(32), j) for j in range(4)]

        def from_tuple(tup):
            v = ir.Constant(vec, ir.Undefined)
            for j in range(4):
                v = builder.insert_element(v, builder.extract_value(tup, j), lane[j])
            return v

        def splat(x):
            v = builder.insert_element(ir.Constant(vec, ir.Undefined), x, lane[0])
            return builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(ir.IntType(32), 4),
                                                            [0] * 4))

        def point(k, q):
            ary = context.make_array(sig.args[k])(context, builder, args[k])
            return splat(builder.load(cgutils.get_item_pointer(context, builder, sig.args[k],
                                                               ary, [q])))

        vc, vs = from_tuple(args[3]), from_tuple(args[4])
        inf, ninf = ir.Constant(vec, [np.inf] * 4), ir.Constant(vec, [-np.inf] * 4)
        acc = [cgutils.alloca_once_value(builder, v) for v in (inf, ninf, inf, ninf)]
        with cgutils.for_range(builder, args[2]) as loop:
            vx, vy = point(0, loop.index), point(1, loop.index)
            x = builder.fsub(builder.fmul(vx, vc), builder.fmul(vy, vs))
            y = builder.fadd(builder.fmul(vx, vs), builder.fmul(vy, vc))
            for a, val, op in zip(acc, (x, x, y, y), ("<", ">", "<", ">")):
                old = builder.load(a)  # _lower / _upper: val if val < old else old
                builder.store(builder.select(builder.fcmp_ordered(op, val, old), val, old), a)
        ends = [builder.load(a) for a in acc]
        return context.make_tuple(builder, sig.return_type,
                                  [builder.extract_element(ends[k], lane[j])
                                   for j in range(4) for k in range(4)])
    return sig, codegen


@_borrow
def _rectangle_search(px, py, m, table):
    """vrep_blob.rectangle_search for one blob's run end points ``px, py[:m]``:
    orientation, cx, cy, w, h [px].

    ``table`` ``(500, 5)``: every angle the search can try, row ``((k * 5 + o1) * 5 + o2)
    * 5 + o3`` for coarse angle ``k`` and refinements ``o`` (0 = stayed, 1-4 = offset -2,
    -1, +1, +2), as ``(cos, sin, cos(-a), sin(-a), a)`` computed by numpy with the search's
    own arithmetic (``angle_table``), so no sine is evaluated here. The 4 candidates of a
    stage (the coarse angles, then the best so far plus 1-4 offsets) are measured in one
    pass over the points, side by side (``_boxes``); the first strictly smaller area
    wins, as in V-REP; the winner's box is kept, as the final re-measurement would give
    the same numbers."""
    x0, x1, y0, y1 = _INF, -_INF, _INF, -_INF
    for q in range(m):
        x0, x1 = _lower(x0, px[q]), _upper(x1, px[q])
        y0, y1 = _lower(y0, py[q]), _upper(y1, py[q])
    w, h = x1 - x0, y1 - y0
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    angle = 0.0
    if w > 0 and h > 0:
        best, best_s = 0, _INF
        bx0, bx1, by0, by1 = 0.0, 0.0, 0.0, 0.0
        scale = 125
        for stage in range(4):
            r0 = best if stage == 0 else best + scale
            r1, r2, r3 = r0 + scale, r0 + 2 * scale, r0 + 3 * scale
            boxes = _boxes(px, py, m, (table[r0, 0], table[r1, 0], table[r2, 0], table[r3, 0]),
                           (table[r0, 1], table[r1, 1], table[r2, 1], table[r3, 1]))
            moved = best
            for lane in range(4):  # the candidates in order: the first smaller area wins
                a, e, b, f = (boxes[4 * lane], boxes[4 * lane + 1], boxes[4 * lane + 2],
                              boxes[4 * lane + 3])
                area = (e - a) * (f - b)
                if area < best_s:
                    moved, best_s, bx0, bx1, by0, by1 = r0 + lane * scale, area, a, e, b, f
            best = moved
            scale //= 5
        mx, my = (bx0 + bx1) / 2, (by0 + by1) / 2
        cb, sb = table[best, 2], table[best, 3]
        angle, w, h = table[best, 4], bx1 - bx0, by1 - by0
        cx, cy = mx * cb - my * sb, mx * sb + my * cb
    return -angle, cx + 0.5, cy + 0.5, w, h


def angle_table(coarse: float) -> np.ndarray:
    """The ``angles`` table of :func:`_rectangle_search`, built with exactly the float
    operations of ``vrep_blob.rectangle_search`` (so the kernel's angles are its angles)."""
    offsets = np.array([-2.0, -1.0, 1.0, 2.0])
    out = np.zeros((4, 5, 5, 5, 5))
    base = coarse * np.arange(4.0) * 1.0
    steps = [coarse / 3.0]
    steps += [steps[0] / 3.0, steps[0] / 3.0 / 3.0]
    angle = np.empty((4, 5, 5, 5))
    angle[:] = base[:, None, None, None]
    for stage, step in enumerate(steps):
        index = [slice(None)] * 4
        for o in range(1, 5):
            index[stage + 1] = o
            prev = list(index)
            prev[stage + 1] = 0
            # every later stage starts from this stage's result
            angle[tuple(index)] = angle[tuple(prev)] + step * offsets[o - 1]
    out[..., 0], out[..., 1] = np.cos(angle), np.sin(angle)
    out[..., 2], out[..., 3] = np.cos(-angle), np.sin(-angle)
    out[..., 4] = angle
    return out.reshape(500, 5)


@_borrow
def _dominant(ri, order, nxt, first, n_disks, weights):
    """The source of a blob of several items (its runs: ``first``, then ``nxt``): the
    one of most pixels, ties to the lowest index (disks before robots). Pixel counts are
    summed per object in ``weights``, zero again afterwards."""
    i = first
    while i >= 0:
        run = order[i]
        item = ri[run, 3]
        weights[item if item >= 0 else n_disks + (-item - 1)] += float(ri[run, 2]
                                                                       - ri[run, 1] + 1)
        i = nxt[i]
    best_index, best_weight = -1, -1.0
    i = first
    while i >= 0:
        item = ri[order[i], 3]
        index = item if item >= 0 else n_disks + (-item - 1)
        weight = weights[index]
        if weight > best_weight or (weight == best_weight and index < best_index):
            best_index, best_weight = index, weight
        i = nxt[i]
    i = first
    while i >= 0:
        item = ri[order[i], 3]
        weights[item if item >= 0 else n_disks + (-item - 1)] = 0.0
        i = nxt[i]
    return best_index if best_index < n_disks else -(best_index - n_disks + 1)


@_borrow
def _blobs(ri, n_runs, prm, angles, n_disks, b, n, out, work, fwork, row_runs, weights):
    """runs.blobs_from_runs + vrep_blob.pack_blobs for one view's runs ``ri[:n_runs]``:
    write its blobs, largest first, into the output slots of view (b, n)."""
    out_f, out_colour, out_source, out_valid, out_count = out
    res = prm[P_RES]
    ires = int(res)
    slots = out_valid.shape[2]
    if n_runs == 0:
        return
    key, order, parent, label, nxt = (work[0, :n_runs], work[1, :n_runs], work[2, :n_runs],
                                      work[3, :n_runs], work[4, :n_runs])
    head, rank, count = work[5], work[6], work[7]
    size, px, py = fwork[0], fwork[1], fwork[2]
    for i in range(n_runs):
        key[i] = ri[i, 0] * (ires + 2) + ri[i, 1]
        parent[i] = i
    _stable_order(key, order)
    # one sweep in (row, c0) order: each run joins the touching runs left of it in its row
    # and in the row below, which is complete by then (8-connected)
    row_start, row_end = row_runs[0], row_runs[1]
    row_start[:] = -1
    reach = 0
    for i in range(n_runs):
        run = order[i]
        row, c0, c1 = ri[run, 0], ri[run, 1], ri[run, 2]
        if row_start[row] < 0:
            row_start[row] = i
            reach = c1
        else:
            if c0 <= reach + 1:
                _union(parent, i - 1, i)
            reach = max(reach, c1)
        row_end[row] = i + 1
        if row > 0 and row_start[row - 1] >= 0:
            for j in range(row_start[row - 1], row_end[row - 1]):
                below = order[j]
                if ri[below, 1] > c1 + 1:
                    break
                if ri[below, 2] >= c0 - 1:
                    _union(parent, i, j)
    # blobs numbered in the order of their first run, with their sizes
    label[:] = -1
    n_blobs = 0
    for i in range(n_runs):
        root = _find(parent, i)
        if label[root] < 0:
            label[root] = n_blobs
            size[n_blobs], count[n_blobs] = 0.0, 0
            n_blobs += 1
        k = label[root]
        label[i] = k
        run = order[i]
        size[k] += float(ri[run, 2] - ri[run, 1] + 1)
        count[k] += 1
    # each blob's runs as a list in sorted order: ``head[k]``, then ``nxt[i]`` (-1 ends)
    head[:n_blobs] = -1
    for i in range(n_runs - 1, -1, -1):
        nxt[i] = head[label[i]]
        head[label[i]] = i
    for k in range(n_blobs):
        px[k] = -size[k]
    _stable_order(px[:n_blobs], rank)
    out_count[b, n] = n_blobs
    for slot in range(min(n_blobs, slots)):
        k = rank[slot]
        m = count[k]
        item = ri[order[head[k]], 3]
        mixed = has_robot = False
        a, i = 0, head[k]
        while i >= 0:
            run = order[i]
            px[a], px[m + a] = float(ri[run, 1]), float(ri[run, 2])
            py[a] = py[m + a] = float(ri[run, 0])
            mixed = mixed or ri[run, 3] != item
            has_robot = has_robot or ri[run, 3] < 0
            a += 1
            i = nxt[i]
        orient, cx, cy, w, h = _rectangle_search(px, py, 2 * m, angles)
        # colour of the pixel the script reads: the last run at or left of it in its row
        pi = int(_min(_max(np.trunc(cx), 0.0), res - 1.0))
        pj = int(_min(_max(np.trunc(cy), 0.0), res - 1.0))
        colour = 0
        if row_start[pj] >= 0:
            pos = -1
            for j in range(row_start[pj], row_end[pj]):
                if ri[order[j], 1] <= pi:
                    pos = j
            if pos >= 0 and ri[order[pos], 2] >= pi:
                colour = ri[order[pos], 4]
        # dominant source: the blob's one item, or that of most pixels (``_dominant``)
        source = _dominant(ri, order, nxt, head[k], n_disks, weights) if mixed else item
        if prm[P_PAPER_RULE] > 0 and not has_robot:
            orient = 0.0
        out_valid[b, n, slot] = True
        out_f[0, b, n, slot] = size[k] / (res * res)
        out_f[1, b, n, slot] = orient
        out_f[2, b, n, slot] = cx / res
        out_f[3, b, n, slot] = cy / res
        out_f[4, b, n, slot] = w / res
        out_f[5, b, n, slot] = h / res
        out_colour[b, n, slot] = colour
        out_source[b, n, slot] = source


@_borrow
def one_view(v, poses, disks, collected, prm, parts, normals, rows, angles, grids, bufs,
             out):
    """One view's blobs; returns False when a buffer was too small (caller grows them)."""
    sf, si, ri, cand_d, cand_r, lo, hi, work, fwork, row_runs, weights, bodies = bufs
    d_start, d_index, r_start, r_index, half, d_cells, r_cells = grids
    robots = poses.shape[1]
    b, n = v // robots, v % robots
    x, y, th = poses[b, n, 0], poses[b, n, 1], poses[b, n, 2]
    c, s = math.cos(th), math.sin(th)
    ct, st = prm[P_CT], prm[P_ST]
    ox, oy = x + prm[P_OFFSET] * c, y + prm[P_OFFSET] * s
    frame = (ox, oy, prm[P_HEIGHT], s, -c, 0.0,  # origin, right (camera_frames)
             ct * c - st * 0.0, ct * s - st * 0.0, ct * 0.0 - st * 1.0,  # axis
             st * c + ct * 0.0, st * s + ct * 0.0, st * 0.0 + ct * 1.0)  # up
    tan_w = prm[P_TAN_WEDGE]
    n_d = _candidates(cand_d, b, disks, d_start, d_index, d_cells, half, ox,
                      oy, c, s, s, -c, prm[P_DISK_R], prm[P_FLOOR_RANGE], tan_w)
    if n_d < 0:
        return False
    m = _disk_segments(sf, si, prm, rows, cand_d, n_d, disks, collected, b, ox, oy, c, s, s,
                       -c)
    if m < 0:
        return False
    n_r = 0
    if robots > 1:
        n_r = _candidates(cand_r, b, poses, r_start, r_index, r_cells, half,
                          ox, oy, c, s, s, -c, prm[P_REACH], prm[P_ROBOT_RANGE], tan_w)
        if n_r < 0:
            return False
        for a in range(n_r):
            k = cand_r[a]
            if k == n:
                continue
            m = _robot_segments(sf, si, m, prm, rows, parts, b, k, poses, normals, frame)
            if m < 0:
                return False
    r = _runs(sf, si, m, ri, prm, n, cand_r, n_r, poses[b], frame, lo, hi, bodies)
    if r < 0:
        return False
    _blobs(ri, r, prm, angles, disks.shape[1], b, n, out, work, fwork, row_runs, weights)
    return True


@_jit
def buffers(segments, runs, disks, robots, res):
    """A view's scratch arrays (:func:`one_view`'s ``bufs``) for up to ``segments`` row
    segments and ``runs`` runs; one set per thread, grown when a view needs more."""
    return (np.empty((segments, _SEG_F)), np.empty((segments, _SEG_I), np.int64),
            np.empty((runs, _RUN_I), np.int64), np.empty(disks, np.int64),
            np.empty(robots, np.int64), np.empty(robots + 1), np.empty(robots + 1),
            np.empty((8, runs + 1), np.int64), np.empty((3, 2 * runs)),
            np.empty((2, res + 1), np.int64), np.zeros(disks + robots), np.empty((robots, 6)))



@_jit
def _chunk(chunk, chunks, poses, disks, collected, prm, parts, normals, rows, angles, grids,
           out):
    """Views ``[chunk * V / chunks, (chunk + 1) * V / chunks)``, with their own buffers
    (grown and the view redone when one is too small)."""
    robots = poses.shape[1]
    n_views = poses.shape[0] * robots
    segments, runs = 256, 512
    bufs = buffers(segments, runs, disks.shape[1], robots, int(prm[P_RES]))
    v = chunk * n_views // chunks
    stop = (chunk + 1) * n_views // chunks
    while v < stop:
        if one_view(v, poses, disks, collected, prm, parts, normals, rows, angles, grids,
                    bufs, out):
            v += 1
        else:
            segments, runs = 2 * segments, 2 * runs
            bufs = buffers(segments, runs, disks.shape[1], robots, int(prm[P_RES]))


@_jit
def _prepare(poses, disks, prm, parts):
    """What every view shares: the grids of disks and robots, the world directions of
    every robot part and the image rows' geometry."""
    return grids_of(poses, disks, prm), normals_of(poses, parts), rows_of(prm)


@_jit
def grids_of(poses, disks, prm):
    """The per-trial grids of disks and robots the culling reads (``_candidates``). With
    at most ``GRID_MIN`` of each they hold one cell, whatever the positions: such grids
    can be kept for as long as the counts stay."""
    half = _extent(poses, disks)
    d_cells = _grid_cells(half, prm[P_DISK_CELL], disks.shape[1])
    r_cells = _grid_cells(half, prm[P_ROBOT_CELL], poses.shape[1])
    return (*_build_grid(disks, half, d_cells), *_build_grid(poses, half, r_cells), half,
            d_cells, r_cells)


@_jit
def with_robots(grids, poses, prm):
    """``grids`` (:func:`grids_of`) with the robots' grid rebuilt for new ``poses`` and
    the disks' kept (disks do not move). The square keeps its size: a robot outside it
    lands in a border cell, which the culling's clamped cell ranges still visit."""
    d_start, d_index, _, _, half, d_cells, r_cells = grids
    r_start, r_index = _build_grid(poses, half, r_cells)
    return d_start, d_index, r_start, r_index, half, d_cells, r_cells


@_jit
def normals_of(poses, parts):
    """``(B, N, P, 2)`` cos and sin of every robot part's azimuth in the world."""
    batch, robots = poses.shape[0], poses.shape[1]
    normals = np.empty((batch, robots, parts.shape[0], 2))
    for b in range(batch):
        for k in range(robots):
            robot_normals(normals, poses, parts, b, k)
    return normals


@_jit
def robot_normals(normals, poses, parts, b, k):
    """Robot ``k`` of trial ``b``'s rows of :func:`normals_of`, in place."""
    for p in range(parts.shape[0]):
        az = poses[b, k, 2] + parts[p, 0]
        normals[b, k, p, 0], normals[b, k, p, 1] = math.cos(az), math.sin(az)


@_jit
def rows_of(prm):
    """``(3, res)`` per image row: q, the floor line's depth t and its forward distance
    (the camera's constants only)."""
    res = int(prm[P_RES])
    rows = np.empty((3, res))
    ct, st = prm[P_CT], prm[P_ST]
    dz = prm[P_DISK_H] - prm[P_HEIGHT]
    for j in range(res):
        q = ((j + 0.5) - prm[P_HALF]) / prm[P_FOCAL]
        t = dz / (q * ct - st)
        rows[0, j], rows[1, j], rows[2, j] = q, t, t * (ct + q * st)
    return rows


@_jit
def _observe_serial(poses, disks, collected, prm, parts, angles, out):
    grids, normals, rows = _prepare(poses, disks, prm, parts)
    _chunk(0, 1, poses, disks, collected, prm, parts, normals, rows, angles, grids, out)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def _observe_parallel(poses, disks, collected, prm, parts, angles, out, chunks):
    grids, normals, rows = _prepare(poses, disks, prm, parts)
    for chunk in nb.prange(chunks):
        _chunk(chunk, chunks, poses, disks, collected, prm, parts, normals, rows, angles,
               grids, out)


def observe(poses, disks, collected, prm, parts, angles, out, threads):
    """Every view's blobs into the output arrays ``out``: ``(6, B, N, K)`` floats (size,
    orientation, x, y, width, height), ``(B, N, K)`` colour (int8), source (int32) and
    valid, and ``(B, N)`` count; they start as ``BlobObservation.empty``. Views are split
    over ``threads`` numba threads when there are enough of them (``PARALLEL_VIEWS``): on
    a busy machine a parallel region waits for every thread to be scheduled."""
    views = poses.shape[0] * poses.shape[1]
    if threads > 1 and views >= PARALLEL_VIEWS:
        _observe_parallel(poses, disks, collected, prm, parts, angles, out,
                          min(views, 4 * threads))
    else:
        _observe_serial(poses, disks, collected, prm, parts, angles, out)
