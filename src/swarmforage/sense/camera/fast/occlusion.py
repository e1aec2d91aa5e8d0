"""Occlusion in the compiled camera: which stretches of a view's row segments robot bodies
hide, and the runs of pixels that remain.

A body is an opaque vertical cylinder (radius ``R``, height ``appearance.BODY_HEIGHT``).
When the camera and the target point are both between the floor and the body's top (true
for the e-puck camera at 0.028 m and every disk and robot part), the segment camera ->
point stays in that height range, so it is blocked exactly when its *horizontal*
projection crosses the body's footprint circle. The points blocked by one circle form a
convex region of the floor plane (the circle plus its "shadow" between the two tangent
rays); a row's trace line meets it in one interval of ``lam``, whose ends lie on the
tangent rays (beyond the tangent points) or on the circle's near arc. Subtracting those
intervals leaves the visible pieces of the segment, whose pixel centres are its runs
(``RUN_I`` integers: row, first and last column, source item, colour). With the camera
above the bodies' tops this 2-D rule over-occludes; the reference camera handles that case
exactly.

Obstacles occlude as opaque prisms, exactly (``statics.prism_shadow``). Of the robots only
their *bodies* occlude, and a carrier's wheel faces its own cargo (``_wheel_cover``): the
non-saturated wheel faces (tyre, white disc), which stand up to 5 mm proud of the body's
side, do not hide the few floor-disk pixels lying in that gap under a neighbour's side, nor
other robots' parts behind them (they do in the reference camera). Robot bodies hide
everything behind them by the 2-D rule, also the upper part of a taller obstacle or wall
behind (over-occlusion: the reference shows it above the body's top).
"""

from __future__ import annotations

import math

from ..appearance import WHEEL_RADIUS
from ..spec import OBSTACLE_SOURCE, REGION_SOURCE
from .scalar import INF, borrow, jit, maxf, minf, pixel_span
from .segments import KIND_CARGO, KIND_FACE, KIND_REGION, _linear_window
from .statics import (PRISM_COUNT, PRISM_FIRST, PRISM_HEIGHT, body_shadow, disk_cover,
                      prism_shadow, region_cover)

RUN_I = 5   # row, c0, c1, item, colour


@jit
def _in_shadow(px, py, cx, cy, radius, cos_b):
    """Is floor point ``(px, py)`` (relative to the camera) hidden by the circle at
    ``(cx, cy)`` (``cos_b``: cos of the half angle it subtends)?"""
    pcx, pcy = px - cx, py - cy
    if pcx * pcx + pcy * pcy <= radius * radius:
        return True
    dist_p = math.sqrt(px * px + py * py)
    dist_c = math.sqrt(cx * cx + cy * cy)
    in_cone = px * cx + py * cy >= dist_p * dist_c * cos_b
    return in_cone and (px * pcx + py * pcy >= 0)


@jit
def _shadow_interval(q0x, q0y, qwx, qwy, cx, cy, radius):
    """The ``lam`` interval ``(lo, hi)`` of trace line ``q0 + lam qw`` hidden by the body
    at ``(cx, cy)`` (relative to the camera); no occlusion is ``(inf, -inf)``. A body
    containing the camera does not occlude."""
    dist2 = cx * cx + cy * cy
    if not dist2 > radius * radius * (1 + 1e-9):
        return INF, -INF
    dist = math.sqrt(dist2)
    sin_b = radius / dist
    cos_b = math.sqrt(1.0 - sin_b * sin_b)
    chx, chy = cx / dist, cy / dist
    tangent_len = dist * cos_b
    lo, hi, found = INF, -INF, 0
    for sign in (1.0, -1.0):
        tx = chx * cos_b - sign * chy * sin_b
        ty = sign * chx * sin_b + chy * cos_b
        cr = qwx * ty - qwy * tx
        ok = abs(cr) > 1e-15
        lam = -(q0x * ty - q0y * tx) / (cr if ok else 1.0)
        along = (q0x + lam * qwx) * tx + (q0y + lam * qwy) * ty
        if ok and along >= tangent_len * (1 - 1e-12):
            lo, hi, found = minf(lo, lam), maxf(hi, lam), found + 1
    wx, wy = q0x - cx, q0y - cy
    a2 = qwx * qwx + qwy * qwy
    b2 = 2.0 * (qwx * wx + qwy * wy)
    c2 = (wx * wx + wy * wy) - radius * radius
    disc = b2 * b2 - 4.0 * a2 * c2
    root = math.sqrt(maxf(disc, 0.0))
    for sign in (1.0, -1.0):
        lam = (-b2 + sign * root) / (2.0 * a2)
        px, py = q0x + lam * qwx, q0y + lam * qwy
        if disc >= 0 and px * (px - cx) + py * (py - cy) <= 1e-12:
            lo, hi, found = minf(lo, lam), maxf(hi, lam), found + 1
    if found == 1:
        probe = lo + 1e3
        if _in_shadow(q0x + probe * qwx, q0y + probe * qwy, cx, cy, radius, cos_b):
            hi = INF
        else:
            lo = -INF
    if found == 0:
        return INF, -INF
    return lo, hi


@jit
def _body_bounds(cx, cy, radius, fx, fy, rx, ry):
    """The body half of ``_may_hide``, once per view and body at ``(cx, cy)`` (relative
    to the camera): its nearest distance, its forward distance and the slopes
    ``lateral / forward`` of its two tangent rays."""
    d2 = cx * cx + cy * cy
    ac, lc = cx * fx + cy * fy, cx * rx + cy * ry
    root = radius * math.sqrt(maxf(d2 - radius * radius, 0.0))
    den = ac * ac - radius * radius
    return math.sqrt(d2) - radius, ac, (ac * lc - root) / den, (ac * lc + root) / den


@jit
def _may_hide(near_c, ac, u0, u1, radius, far, ahead, s0, s1):
    """Can a body (``_body_bounds``: nearest distance, forward distance, tangent slopes)
    hide part of a segment (its ends' farthest distance, whether both are ahead of the
    camera, their slopes)?

    A conservative test (never false where the body hides a point of the segment),
    without arc functions: the body must be nearer than the segment's farther
    end, and (when the body and both ends lie ahead of the camera) the slopes ``lateral /
    forward`` of the body's tangent rays must overlap those of the ends. A body it keeps
    needlessly gets an exact shadow interval that misses the segment: no piece changes.
    """
    if near_c >= far * (1 + 1e-9) + 1e-12:
        return False
    if not (ahead and ac > 1.001 * radius):
        return True
    margin = 1e-7 * (1.0 + u0 * u0 + u1 * u1 + s0 * s0 + s1 * s1)
    return not (u1 < minf(s0, s1) - margin or u0 > maxf(s0, s1) + margin)


@borrow
def _insert(lo, hi, a, l_, h_):
    """Interval ``(l_, h_)`` into the ``a`` intervals ``lo``/``hi``, by ``lo``, after
    equal ones (a stable sort); returns the new count."""
    i = a
    while i > 0 and lo[i - 1] > l_:
        lo[i], hi[i] = lo[i - 1], hi[i - 1]
        i -= 1
    lo[i], hi[i] = l_, h_
    return a + 1


@borrow
def _wheel_cover(q0x, q0y, qwx, qwy, cx, cy, heading, side, radius, slope, cam_h, fx, fy):
    """The ``lam`` interval of a cargo segment's trace ``q0 + lam qw`` hidden by its own
    robot's wheel face on ``side`` (+1 left, -1 right): the face (a disc of
    ``WHEEL_RADIUS`` on the body's tangent plane, ``appearance``) stands proud of the body
    and hides the cargo decals behind it, as in the reference camera. In the row's plane
    (height ``cam_h + slope P . f``) the face is a chord of the disc; its 2-D shadow is
    exact. ``(cx, cy)``: the robot's centre relative to the camera. None: ``(inf, -inf)``."""
    nx, ny = math.cos(heading + side * 0.5 * math.pi), math.sin(heading + side * 0.5 * math.pi)
    tx, ty = cx + radius * nx, cy + radius * ny  # the face's centre line, relative
    if not -(tx * nx + ty * ny) > 0:  # the camera sees the face's back
        return INF, -INF
    gx, gy = -ny, nx
    z0 = cam_h + slope * (tx * fx + ty * fy) - WHEEL_RADIUS  # height over the centre
    z1 = slope * (gx * fx + gy * fy)
    # u^2 + (z0 + z1 u)^2 <= R^2
    a2 = 1.0 + z1 * z1
    b2 = 2.0 * z0 * z1
    c2 = z0 * z0 - WHEEL_RADIUS * WHEEL_RADIUS
    disc = b2 * b2 - 4.0 * a2 * c2
    if not disc > 0:
        return INF, -INF
    root = math.sqrt(disc)
    u0, u1 = (-b2 - root) / (2.0 * a2), (-b2 + root) / (2.0 * a2)
    ax, ay = tx + u0 * gx, ty + u0 * gy
    bx, by = tx + u1 * gx, ty + u1 * gy
    turn = ax * by - ay * bx
    if turn < 0:
        ax, ay, bx, by, turn = bx, by, ax, ay, -turn
    lo, hi = _linear_window(ax * q0y - ay * q0x, ax * qwy - ay * qwx, 0.0, INF)
    a, b = _linear_window(q0x * by - q0y * bx, qwx * by - qwy * bx, 0.0, INF)
    lo, hi = maxf(lo, a), minf(hi, b)
    # beyond the chord: on the far side of its line (n . X >= n . A, n away from the camera)
    a, b = _linear_window(-nx * (q0x - tx) - ny * (q0y - ty), -nx * qwx - ny * qwy, 0.0, INF)
    lo, hi = maxf(lo, a), minf(hi, b)
    if not lo < hi:
        return INF, -INF
    return lo, hi


@borrow
def visible_runs(sf, si, n_seg, ri, prm, own, occ, n_occ, trial_xy, frame, lo, hi, bodies,
                 prisms, vertices, occlude, cand_d, n_d, disk_xy, items, regions, rows, poly,
                 ring):
    """Occlusion and columns of the view's segments ``sf``/``si[:n_seg]`` (hidden by the
    bodies of robots ``occ[:n_occ]``, but for the viewer ``own`` and a part's owner, and
    when ``occlude`` by the obstacles' prisms, but for a face's own, and a floor
    region's by the disks ``cand_d[:n_d]`` (``disk_xy``, ``items``: the trial's) lying on
    it and the ``regions`` listed before it: ``statics``; ``rows``: the image rows'
    geometry, ``poly``, ``ring``: room for a clipped footprint and a body's polygon):
    append the visible runs to ``ri``; return their number (-1: full).
    ``bodies`` ``(N, 6)`` takes each possible occluder's ``_body_bounds``, computed once
    for all segments."""
    res, focal, half, radius = prm.res, prm.focal, prm.half, prm.robot_r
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
        far = math.sqrt(maxf(e0x * e0x + e0y * e0y, e1x * e1x + e1y * e1y))
        a0, a1 = e0x * fx + e0y * fy, e1x * fx + e1y * fy
        ahead = a0 > 0 and a1 > 0
        s0 = (e0x * rx + e0y * ry) / a0 if ahead else 0.0
        s1 = (e1x * rx + e1y * ry) / a1 if ahead else 0.0
        a = 0
        item, kind = si[s, 1], si[s, 4]
        q = rows[0, si[s, 0]]
        slope = (q * prm.ct - prm.st) / (prm.ct + q * prm.st)  # height gain per forward m
        for t in range(n_occ):
            k = occ[t]
            if k == own or k == owner or not _may_hide(
                    bodies[t, 2], bodies[t, 3], bodies[t, 4], bodies[t, 5], radius, far, ahead,
                    s0, s1):
                continue
            cx, cy = bodies[t, 0], bodies[t, 1]
            if kind == KIND_FACE:  # obstacles and walls rise above bodies: see body_shadow
                l_, h_ = body_shadow(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], cx, cy, radius,
                                     fx, fy, slope, prm.height, ring, poly)
            else:
                l_, h_ = _shadow_interval(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], cx, cy,
                                          radius)
            a = _insert(lo, hi, a, l_, h_)
        for o in range(prisms.shape[0] if occlude else 0):
            if item == OBSTACLE_SOURCE - o:
                continue
            l_, h_ = prism_shadow(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], vertices,
                                  int(prisms[o, PRISM_FIRST]), int(prisms[o, PRISM_COUNT]),
                                  prisms[o, PRISM_HEIGHT], ox, oy, fx, fy, slope, prm.height,
                                  poly)
            if not l_ < h_:
                continue
            a = _insert(lo, hi, a, l_, h_)
        for t in range(n_d if occlude and kind == KIND_REGION else 0):
            d = cand_d[t]
            if items[d] == 0:
                continue
            l_, h_ = disk_cover(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], disk_xy[d, 0] - ox,
                                disk_xy[d, 1] - oy, prm)
            if not l_ < h_:
                continue
            a = _insert(lo, hi, a, l_, h_)
        for side in range(2 if kind == KIND_CARGO else 0):
            k = owner
            l_, h_ = _wheel_cover(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], trial_xy[k, 0] - ox,
                                  trial_xy[k, 1] - oy, trial_xy[k, 2], 1.0 - 2.0 * side,
                                  radius, slope, prm.height, fx, fy)
            if l_ < h_:
                a = _insert(lo, hi, a, l_, h_)
        for g in range(REGION_SOURCE - item if kind == KIND_REGION else 0):
            l_, h_ = region_cover(sf[s, 6], sf[s, 7], sf[s, 8], sf[s, 9], regions, g, ox, oy)
            if not l_ < h_:
                continue
            a = _insert(lo, hi, a, l_, h_)
        lam0, lam1 = sf[s, 0], sf[s, 1]
        x0, xw, y0, yw = sf[s, 2], sf[s, 3], sf[s, 4], sf[s, 5]
        reach = -INF
        for piece in range(a + 1):
            start = lam0 if piece == 0 else reach
            if piece < a:
                end = -INF if math.isinf(lo[piece]) else lo[piece]
                reach = maxf(reach, hi[piece])
            else:
                end = lam1
            start, end = maxf(start, lam0), minf(end, lam1)
            if not start < end:
                continue
            pa = half + focal * (x0 + start * xw) / (y0 + start * yw)
            pb = half + focal * (x0 + end * xw) / (y0 + end * yw)
            if math.isnan(pa) or math.isnan(pb):
                continue
            first, last = pixel_span(minf(pa, pb), maxf(pa, pb), res)
            if first > last:
                continue
            if r == ri.shape[0]:
                return -1
            ri[r, 0], ri[r, 1], ri[r, 2] = si[s, 0], first, last
            ri[r, 3], ri[r, 4] = si[s, 1], si[s, 3]
            r += 1
    return r
