"""Row segments of the compiled camera: the flat shapes a view may see, cut by image rows.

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
along the tangent [m] for parts) and stored as ``SEG_F`` floats (``lam0, lam1``; the
column map ``px(lam) = res/2 + F (x0 + lam xw) / (y0 + lam yw)``, monotone on the segment;
the floor trace ``Q(lam) = q0 + lam qw``, horizontal position relative to the camera [m])
and ``SEG_I`` integers (row, source item: disk ``d``, robot ``-(k+1)`` or a static
source, ``statics``; owning robot ``k`` or -1, colour code, kind ``KIND_*``). Segments
are generated disks by index, then robots by index, their parts by index, then obstacles,
walls and regions, rows upwards: ties downstream are broken in that order.
"""

from __future__ import annotations

import math

import numpy as np

from ..vrep_blob import (BLOB_THRESHOLD, LIGHTNESS_RANGE, SATURATION_RANGE)
from ..spec import COLOUR_BLUE, COLOUR_GREEN, COLOUR_NONE, COLOUR_RED
from .params import (LED_COLOUR, NOT_A_BLOB, PART_AZIMUTH, PART_CENTRE_T, PART_CENTRE_Z,
                     PART_COLOUR, PART_COS, PART_HALF_LENGTH, PART_HALF_WIDTH, PART_SIN)
from .scalar import INF, borrow, dot3, jit, maxf, minf, pixel_span

SEG_F = 10  # lam0, lam1, x0, xw, y0, yw, q0x, q0y, qwx, qwy
SEG_I = 5   # row, item, owner, colour, kind
#: Segment kinds (``SEG_I``'s last column): what a segment shows, for the shadows of
#: obstacles (``statics.prism_shadow``: floor targets lie at a known height).
KIND_DISK, KIND_PART, KIND_FACE, KIND_REGION, KIND_CARGO = range(5)
#: A robot's LED code not computed yet (``robot_segments``).
_LED_UNSET = -3
_LED_ROW = int(LED_COLOUR)


@jit
def _quantised(x):
    """A colour channel as the 8-bit framebuffer holds it (``reference._to_uint8``) / 255."""
    return minf(maxf(np.rint(x * 255.0), 0.0), 255.0) / 255.0


@jit
def led_code(red, green, blue):
    """The colour code of a lit LED of colour ``(red, green, blue)`` as the reference
    camera reads its pixels: quantised to 8 bits, V-REP's keep-saturated filter (HSL
    ``tt::rgbToHsl``), the blob threshold on the mean and the strictly largest channel
    (``vrep_blob``); ``params.NOT_A_BLOB`` when the pixels are no blob pixels (off:
    black, unsaturated, too dark). ``params.led_code_of`` is the same in numpy."""
    r, g, b = _quantised(red), _quantised(green), _quantised(blue)
    cmax = maxf(maxf(r, g), b)
    cmin = minf(minf(r, g), b)
    light = (cmax + cmin) / 2.0
    delta = cmax - cmin
    sat = 0.0
    if delta != 0:
        sat = delta / (cmax + cmin) if light < 0.5 else delta / (2.0 - cmax - cmin)
    if not (SATURATION_RANGE[0] <= sat <= SATURATION_RANGE[1]
            and LIGHTNESS_RANGE[0] <= light <= LIGHTNESS_RANGE[1]):
        return NOT_A_BLOB
    if not (r + g + b) / 3.0 >= BLOB_THRESHOLD:
        return NOT_A_BLOB
    if r > g and r > b:
        return COLOUR_RED
    if g > r and g > b:
        return COLOUR_GREEN
    if b > r and b > g:
        return COLOUR_BLUE
    return COLOUR_NONE


@jit
def _linear_window(g0, g1, lo, hi):
    """The ``lam`` interval where ``lo <= g0 + g1 lam <= hi`` (empty: lower > upper)."""
    flat = abs(g1) < 1e-15
    safe = 1.0 if flat else g1
    a = (lo - g0) / safe
    b = (hi - g0) / safe
    if flat:
        if g0 >= lo and g0 <= hi:
            return -INF, INF
        return INF, -INF
    if g1 > 0:
        return a, b
    return b, a


@jit
def _outline_window(q0x, q0y, qwx, qwy, cx, cy, radius):
    """The ``lam`` interval of trace ``q0 + lam qw`` inside the body's outline as seen from
    the camera: the wedge between the two tangent rays from the camera to the circle at
    ``(cx, cy)`` (relative to the camera). Parts are decals of their body: they are drawn
    only where the pixel's ray, extended, would meet the body's cylinder."""
    dist = math.sqrt(cx * cx + cy * cy)
    sin_b = minf(maxf(radius / dist, 0.0), 1.0)
    cos_b = math.sqrt(1.0 - sin_b * sin_b)
    chx, chy = cx / dist, cy / dist
    px, py = chx * cos_b - chy * sin_b, chx * sin_b + chy * cos_b
    mx, my = chx * cos_b + chy * sin_b, -chx * sin_b + chy * cos_b
    lo1, hi1 = _linear_window(mx * q0y - my * q0x, mx * qwy - my * qwx, 0.0, INF)
    lo2, hi2 = _linear_window(q0x * py - q0y * px, qwx * py - qwy * px, 0.0, INF)
    return maxf(lo1, lo2), minf(hi1, hi2)


@jit
def _disk_rows(prm, dx, dy, ox, oy, fx, fy, rx, ry):
    """The image rows a floor disk at ``(dx, dy)`` may cover in one view, ``(first, last)``
    (empty when first > last), and its forward and lateral distance from the camera."""
    res, focal, half = prm.res, prm.focal, prm.half
    ct, st = prm.ct, prm.st
    radius = prm.disk_r
    dz = prm.disk_h - prm.height
    relx, rely = dx - ox, dy - oy
    s0 = relx * fx + rely * fy
    lat0 = relx * rx + rely * ry
    s_lo = maxf(s0 - radius, (prm.near + dz * st) / ct)
    s_hi = minf(s0 + radius, (prm.far + dz * st) / ct)
    if not (s_lo < s_hi and dz < 0):
        return 1, 0, s0, lat0
    dep_lo = s_lo * ct - dz * st
    dep_hi = s_hi * ct - dz * st
    first, last = pixel_span(half + focal * (s_lo * st + dz * ct) / dep_lo,
                              half + focal * (s_hi * st + dz * ct) / dep_hi, res)
    if first > last or not abs(lat0) - radius <= prm.tan_half * dep_hi:
        return 1, 0, s0, lat0
    return first, last, s0, lat0


@borrow
def disk_segments(sf, si, prm, rows, cand, n_cand, disks, items, codes, b, ox, oy, fx, fy,
                  rx, ry):
    """The candidate disks ``cand[:n_cand]`` of trial ``b`` in one view: their row
    segments into ``sf``/``si``; return their number (-1: out of room). A disk's colour
    is the code of the palette row it shows (``items``); one not drawn or not a blob
    (``params.NOT_A_BLOB``) has none. One call for all disks: a call per disk, with its
    array arguments, cost as much as the disk."""
    m = 0
    for a in range(n_cand):
        d = cand[a]
        colour = codes[items[b, d]]
        if colour < 0:
            continue
        first, last, s0, lat0 = _disk_rows(prm, disks[b, d, 0], disks[b, d, 1], ox, oy, fx,
                                           fy, rx, ry)
        for j in range(first, last + 1):
            t, s_row = rows[1, j], rows[2, j]
            half_chord2 = prm.disk_r2 - (s_row - s0) * (s_row - s0)
            if not (half_chord2 > 0 and t > 0):
                continue
            if m == sf.shape[0]:
                return -1
            half_chord = math.sqrt(half_chord2)
            sf[m, 0], sf[m, 1] = lat0 - half_chord, lat0 + half_chord
            sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = 0.0, 1.0, t, 0.0
            sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = s_row * fx, s_row * fy, rx, ry
            si[m, 0], si[m, 1], si[m, 2], si[m, 3], si[m, 4] = j, d, -1, colour, KIND_DISK
            m += 1
    return m


@jit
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
    first, last = pixel_span(w - dw, w + dw, res)
    c_first, c_last = pixel_span(u - du, u + du, res)
    return first > last or c_first > c_last


@borrow
def robot_segments(sf, si, m, prm, rows, parts, codes, carried, leds, b, k, poses, normals,
                   frame):
    """Every part of robot ``k`` of trial ``b`` in one view (``frame``: origin, right,
    axis, up as 12 floats; ``normals``: cos and sin of every part's azimuth in the
    world): append their row segments from row ``m``; return the
    new count (-1: out of room). The cargo rows (``params.CARGO_COLOUR``) are drawn only
    when the robot carries an item (``carried``: its palette row) whose colour is a blob,
    in that colour; the LED rows (``params.LED_COLOUR``) only when the robot's colour in
    ``leds`` is a blob (:func:`led_code`, computed at its first LED row: a table of
    fixed LED codes never reads ``leds``). Parts facing away or covering no pixel centre
    (``_part_misses``) are dropped here, before the call that projects the others: a
    call with this many array arguments costs more than the tests."""
    if math.isnan(normals[b, k, 0, 0]):  # left for the first view to see it: stale_normals
        robot_normals(normals, poses, parts, b, k)
    body_radius = prm.robot_r
    ox, oy, oz = frame[0], frame[1], frame[2]
    rx_, ry_ = poses[b, k, 0], poses[b, k, 1]
    cargo = codes[carried[b, k]]
    led = _LED_UNSET
    for p in range(parts.shape[0]):
        colour, kind = int(parts[p, PART_COLOUR]), KIND_PART
        if colour < 0:
            if colour == _LED_ROW:
                if led == _LED_UNSET:
                    led = led_code(leds[b, k, 0], leds[b, k, 1], leds[b, k, 2])
                if led < 0:
                    continue
                colour = led
            elif cargo < 0:
                continue
            else:
                colour, kind = cargo, KIND_CARGO
        nx, ny = normals[b, k, p, 0], normals[b, k, p, 1]
        tx, ty = rx_ + body_radius * nx, ry_ + body_radius * ny
        if not (ox - tx) * nx + (oy - ty) * ny > 0:
            continue
        m1 = parts[p, PART_CENTRE_T]  # the part's centre, relative to the camera
        cx, cy, cz = (tx - ox) + m1 * -ny, (ty - oy) + m1 * nx, (0.0 - oz) + parts[p, PART_CENTRE_Z]
        hl, hw = parts[p, PART_HALF_LENGTH], parts[p, PART_HALF_WIDTH]
        if _part_misses(dot3(cx, cy, cz, frame[3], frame[4], frame[5]),
                        dot3(cx, cy, cz, frame[6], frame[7], frame[8]),
                        dot3(cx, cy, cz, frame[9], frame[10], frame[11]),
                        math.sqrt(hl * hl + hw * hw), prm.near, prm.far, prm.focal,
                        prm.half, prm.res):
            continue
        m = _part_segments(sf, si, m, prm, rows, parts, p, colour, kind, b, k, poses,
                           normals, frame)
        if m < 0:
            return -1
    return m


@borrow
def _part_segments(sf, si, m, prm, rows, parts, p, colour, kind, b, k, poses, normals,
                   frame):
    """Part ``p`` of robot ``k`` (facing the camera) of trial ``b`` in one view: append
    its row segments, of colour code ``colour`` and ``kind``."""
    res, focal, half, near, far = (prm.res, prm.focal, prm.half, prm.near,
                                   prm.far)
    body_radius = prm.robot_r
    ox, oy, oz = frame[0], frame[1], frame[2]
    rtx, rty, rtz = frame[3], frame[4], frame[5]
    axx, axy, axz = frame[6], frame[7], frame[8]
    upx, upy, upz = frame[9], frame[10], frame[11]
    nx, ny = normals[b, k, p, 0], normals[b, k, p, 1]
    rx_, ry_ = poses[b, k, 0], poses[b, k, 1]
    tx, ty = rx_ + body_radius * nx, ry_ + body_radius * ny
    tgx, tgy, tgz = -ny, nx, 0.0
    relx, rely, relz = tx - ox, ty - oy, 0.0 - oz
    m1, m2 = parts[p, PART_CENTRE_T], parts[p, PART_CENTRE_Z]
    ca, sa = parts[p, PART_COS], parts[p, PART_SIN]
    hl, hw = parts[p, PART_HALF_LENGTH], parts[p, PART_HALF_WIDTH]
    ymin = INF
    xpmin, xpmax, ypmin, ypmax = INF, -INF, INF, -INF
    any_front, all_front = False, True
    for corner in range(4):
        s0 = 1.0 if corner < 2 else -1.0
        s1 = 1.0 if corner % 2 == 0 else -1.0
        c1 = (m1 + s0 * hl * ca) - s1 * hw * sa
        c2 = (m2 + s0 * hl * sa) + s1 * hw * ca
        px_, py_, pz_ = relx + c1 * tgx, rely + c1 * tgy, (relz + c1 * tgz) + c2
        yc = dot3(px_, py_, pz_, axx, axy, axz)
        xc = dot3(px_, py_, pz_, rtx, rty, rtz)
        zc = dot3(px_, py_, pz_, upx, upy, upz)
        ymin = minf(ymin, yc)
        if yc > near:
            any_front = True
        else:
            all_front = False
        u = half + focal * xc / yc
        w = half + focal * zc / yc
        xpmin, xpmax = minf(xpmin, u), maxf(xpmax, u)
        ypmin, ypmax = minf(ypmin, w), maxf(ypmax, w)
    if not (any_front and ymin <= far):
        return m
    if not all_front:
        xpmin, xpmax, ypmin, ypmax = -INF, INF, -INF, INF
    first, last = pixel_span(ypmin, ypmax, res)
    c_first, c_last = pixel_span(xpmin, xpmax, res)
    if first > last or c_first > c_last:
        return m
    big_a = dot3(relx, rely, relz, upx, upy, upz)
    big_b = dot3(relx, rely, relz, axx, axy, axz)
    e1u = dot3(tgx, tgy, tgz, upx, upy, upz)
    e1a = dot3(tgx, tgy, tgz, axx, axy, axz)
    x0 = dot3(relx, rely, relz, rtx, rty, rtz)
    xw = dot3(tgx, tgy, tgz, rtx, rty, rtz)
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
        lam0 = maxf(maxf(lo1, lo2), maxf(lo3, lo4))
        lam1 = minf(minf(hi1, hi2), minf(hi3, hi4))
        if not lam0 < lam1:
            continue
        if m == sf.shape[0]:
            return -1
        sf[m, 0], sf[m, 1], sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = lam0, lam1, x0, xw, y0, yw
        sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = relx, rely, tgx, tgy
        si[m, 0], si[m, 1], si[m, 2], si[m, 3], si[m, 4] = j, -(k + 1), k, colour, kind
        m += 1
    return m


@jit
def normals_of(poses, parts):
    """``(B, N, P, 2)`` cos and sin of every robot part's azimuth in the world."""
    batch, robots = poses.shape[0], poses.shape[1]
    normals = np.empty((batch, robots, parts.shape[0], 2))
    for b in range(batch):
        for k in range(robots):
            robot_normals(normals, poses, parts, b, k)
    return normals


@jit
def stale_normals(poses, parts):
    """:func:`normals_of`'s array with every robot's rows left to be computed by the
    first view that sees the robot (``robot_segments``): most robots of a small trial are
    in no other robot's field of view, and their parts' cos and sin are a tenth of a
    step. NaN marks a robot not computed yet (a part azimuth's cosine is never NaN)."""
    normals = np.empty((poses.shape[0], poses.shape[1], parts.shape[0], 2))
    normals[:, :, 0, 0] = np.nan
    return normals


@jit
def robot_normals(normals, poses, parts, b, k):
    """Robot ``k`` of trial ``b``'s rows of :func:`normals_of`, in place."""
    for p in range(parts.shape[0]):
        az = poses[b, k, 2] + parts[p, PART_AZIMUTH]
        normals[b, k, p, 0], normals[b, k, p, 1] = math.cos(az), math.sin(az)


@jit
def rows_of(prm):
    """``(3, res)`` per image row: q, the floor line's depth t and its forward distance
    (the camera's constants only)."""
    res = int(prm.res)
    rows = np.empty((3, res))
    ct, st = prm.ct, prm.st
    dz = prm.disk_h - prm.height
    for j in range(res):
        q = ((j + 0.5) - prm.half) / prm.focal
        t = dz / (q * ct - st)
        rows[0, j], rows[1, j], rows[2, j] = q, t, t * (ct + q * st)
    return rows
