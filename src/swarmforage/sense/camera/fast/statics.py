"""What does not move, for the compiled camera: obstacles as opaque convex prisms, the
arena walls' inner faces and the floor regions, as static tables built once (in Python,
:func:`static_tables`), and their row segments and shadows (compiled).

Obstacles
    Every obstacle is an opaque vertical prism over a convex footprint polygon (counter-
    clockwise), from the floor to its height: a box's or a wall's four corners
    (``ObstacleSpec.corners``); a cylinder's footprint is the regular
    :data:`CYLINDER_SIDES`-gon circumscribing its circle (not exact: its outline lies up to
    ``r (1 / cos(pi / n) - 1)`` = 0.12 % of the radius outside the circle, and its side is
    drawn as flat faces). Its vertical faces facing the camera are flat rectangles on
    vertical planes, cut by the row planes like a robot part (``segments``); its top face
    is a horizontal polygon, seen only from above (a prism lower than the camera), cut like
    a floor disk at its own height. Faces are blobs when the obstacle's colour passes the
    filter (source ``OBSTACLE_SOURCE - o``); a white prism adds no pixels but still hides.

Shadows (:func:`prism_shadow`)
    The floor points hidden by a convex footprint seen from the camera (outside it) form a
    convex region, the footprint plus its shadow: inside the cone of the two silhouette
    vertices and beyond every edge facing the camera. Every sight line of an image row lies
    in that row's plane, where the prism's part below its top is the footprint clipped by
    one line; the shadow of that clipped polygon on a segment's trace is exact, for targets
    at any height (floor disks, regions, robot parts, faces of other obstacles and walls).

Floor regions
    Flat shapes :data:`appearance.REGION_HEIGHT` above the floor (circles, axis-aligned
    rectangles), blobs when their colour passes the filter (source ``REGION_SOURCE - r``),
    hidden by the disks lying on them (exactly: :func:`disk_cover`; a disk not drawn hides
    nothing), by robot bodies and by obstacles.
    Where regions overlap, the one listed first shows (:func:`region_cover`).

Walls
    The arena's walls hide nothing inside it (everything is inside). When their colour
    passes the filter their inner faces are blobs (source ``WALL_SOURCE``): vertical
    rectangles from the floor to ``wall_height`` along every side of the free floor (a
    circular arena as the :data:`WALL_SIDES`-gon inscribed in its circle, not exact).
"""

from __future__ import annotations

import math

import numpy as np

from ..appearance import BODY_HEIGHT, REGION_HEIGHT
from ..spec import OBSTACLE_SOURCE, REGION_SOURCE, WALL_SOURCE
from .scalar import INF, borrow, dot3, maxf, minf, pixel_span
from .segments import KIND_FACE, KIND_REGION, _linear_window

#: Sides of the polygon drawn for a cylinder (circumscribed) and a circular arena's wall
#: (inscribed): a choice of accuracy (see the module).
CYLINDER_SIDES = 64
WALL_SIDES = 256
#: Room for a prism footprint clipped by one line (a cylinder's, the largest, plus one).
CLIP_ROOM = CYLINDER_SIDES + 1
#: Columns of the ``(O, 4)`` prism table: first vertex, vertex count, height [m], colour
#: code (``params.NOT_A_BLOB``: no blob pixels).
PRISM_FIRST, PRISM_COUNT, PRISM_HEIGHT, PRISM_CODE = range(4)
#: Shapes of the region table (:func:`region_table`).
REGION_CIRCLE, REGION_RECTANGLE = 0.0, 1.0


def _ccw(points: np.ndarray) -> np.ndarray:
    """``points`` counter-clockwise (reversed when the signed area is negative)."""
    x, y = points[:, 0], points[:, 1]
    area = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return points if area >= 0 else points[::-1].copy()


def footprint(obstacle) -> np.ndarray:
    """``(V, 2)`` an obstacle's footprint polygon, counter-clockwise (see the module)."""
    if obstacle.kind == "cylinder":
        a = 2.0 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
        r = obstacle.radius / np.cos(np.pi / CYLINDER_SIDES)
        return np.column_stack([obstacle.centre[0] + r * np.cos(a),
                                obstacle.centre[1] + r * np.sin(a)])
    return _ccw(np.asarray(obstacle.corners(), dtype=np.float64))


def arena_outline(arena) -> np.ndarray:
    """``(V, 2)`` the free floor's outline, counter-clockwise."""
    if arena.shape == "circle":
        a = 2.0 * np.pi * np.arange(WALL_SIDES) / WALL_SIDES
        return np.column_stack([arena.radius * np.cos(a), arena.radius * np.sin(a)])
    if arena.shape == "polygon":
        return _ccw(np.asarray(arena.vertices, dtype=np.float64))
    hx, hy = arena.half_x, arena.half_y
    return np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)], dtype=np.float64)


def static_tables(obstacles, arena, code_of) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The static tables of the kernel: prisms ``(O, 4)`` (``PRISM_*``), their vertices
    ``(V, 2)`` and the walls' inner faces ``(W, 6)`` (ax, ay, bx, by, height, code; each
    face runs clockwise around the floor, so that its outer side is the floor's, as the
    prisms' faces, and none when the walls are no blob). ``code_of(rgb)``: a colour's
    code (``params.palette_codes`` of one row)."""
    prisms, vertices = [], []
    for obstacle in obstacles:
        poly = footprint(obstacle)
        prisms.append((sum(len(v) for v in vertices), len(poly), obstacle.height,
                       code_of(obstacle.colour)))
        vertices.append(poly)
    walls = np.zeros((0, 6))
    if arena is not None and code_of(arena.wall_colour) >= 0 and arena.wall_height > 0:
        ring = arena_outline(arena)[::-1]
        nxt = np.roll(ring, -1, axis=0)
        walls = np.column_stack([ring, nxt, np.full(len(ring), arena.wall_height),
                                 np.full(len(ring), code_of(arena.wall_colour))])
    return (np.asarray(prisms, dtype=np.float64).reshape(-1, 4),
            np.concatenate(vertices).reshape(-1, 2) if vertices else np.zeros((0, 2)),
            walls.astype(np.float64))


@borrow
def face_segments(sf, si, m, prm, rows, ax, ay, bx, by, top, frame, item, colour):
    """The vertical rectangle over the floor edge ``A -> B`` (world [m]), from the floor
    to ``top`` [m], seen from its outer side (the right of ``A -> B``; the other side
    faces away): append its row segments from ``m`` (the construction of
    ``segments._part_segments``, without the body's outline); return the new count (-1:
    out of room)."""
    res, focal, half, near, far = prm.res, prm.focal, prm.half, prm.near, prm.far
    ox, oy, oz = frame[0], frame[1], frame[2]
    rtx, rty, rtz = frame[3], frame[4], frame[5]
    axx, axy, axz = frame[6], frame[7], frame[8]
    upx, upy, upz = frame[9], frame[10], frame[11]
    length = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
    tgx, tgy, tgz = (bx - ax) / length, (by - ay) / length, 0.0
    if not (ox - ax) * tgy - (oy - ay) * tgx > 0:  # camera on the inner side
        return m
    relx, rely, relz = ax - ox, ay - oy, 0.0 - oz
    ymin = INF
    xpmin, xpmax, ypmin, ypmax = INF, -INF, INF, -INF
    any_front, all_front = False, True
    for corner in range(4):
        c1 = length if corner < 2 else 0.0
        c2 = top if corner % 2 == 0 else 0.0
        px_, py_, pz_ = relx + c1 * tgx, rely + c1 * tgy, relz + c2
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
    for j in range(first, last + 1):
        q = rows[0, j]
        gamma = big_a - q * big_b
        alpha = e1u - q * e1a
        beta = upz - q * axz
        if not abs(beta) > 1e-12:
            continue
        k0, k1 = -gamma / beta, -alpha / beta  # height on the face: k0 + k1 lam
        lo1, hi1 = _linear_window(0.0, 1.0, 0.0, length)
        lo2, hi2 = _linear_window(k0, k1, 0.0, top)
        y0 = big_b + k0 * axz
        yw = e1a + k1 * axz
        lo3, hi3 = _linear_window(y0, yw, near, far)
        lam0 = maxf(maxf(lo1, lo2), lo3)
        lam1 = minf(minf(hi1, hi2), hi3)
        if not lam0 < lam1:
            continue
        if m == sf.shape[0]:
            return -1
        sf[m, 0], sf[m, 1], sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = lam0, lam1, x0, xw, y0, yw
        sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = relx, rely, tgx, tgy
        si[m, 0], si[m, 1], si[m, 2], si[m, 3], si[m, 4] = j, item, -1, colour, KIND_FACE
        m += 1
    return m


@borrow
def top_segments(sf, si, m, prm, rows, vertices, first_v, n_v, height, frame, item,
                 colour):
    """A prism's top face (the horizontal polygon ``vertices[first_v:first_v + n_v]`` at
    ``height``), seen from above only: its chord on every row's line at that height, as
    ``segments.disk_segments`` cuts a disk; append from ``m``, return the new count."""
    if not height < prm.height:
        return m
    ox, oy = frame[0], frame[1]
    rx, ry = frame[3], frame[4]
    c, s = -ry, rx  # the camera's forward direction on the floor
    ct, st = prm.ct, prm.st
    dz = height - prm.height
    for j in range(int(prm.res)):
        q = rows[0, j]
        t = dz / (q * ct - st)
        if not (t > 0 and t >= prm.near and t <= prm.far):
            continue
        s_row = t * (ct + q * st)
        lo, hi = -INF, INF
        for e in range(n_v):
            v0 = first_v + e
            v1 = first_v + (e + 1) % n_v
            nx, ny = vertices[v1, 1] - vertices[v0, 1], -(vertices[v1, 0] - vertices[v0, 0])
            # inside: n . (O + s_row f + lam r - v0) <= 0
            g0 = nx * (ox + s_row * c - vertices[v0, 0]) + ny * (oy + s_row * s - vertices[v0, 1])
            a, b = _linear_window(g0, nx * rx + ny * ry, -INF, 0.0)
            lo, hi = maxf(lo, a), minf(hi, b)
        if not lo < hi:
            continue
        if m == sf.shape[0]:
            return -1
        sf[m, 0], sf[m, 1] = lo, hi
        sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = 0.0, 1.0, t, 0.0
        sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = s_row * c, s_row * s, rx, ry
        si[m, 0], si[m, 1], si[m, 2], si[m, 3], si[m, 4] = j, item, -1, colour, KIND_FACE
        m += 1
    return m


@borrow
def _clip(poly, vertices, first_v, n_v, ox, oy, fx, fy, bound, below):
    """The footprint ``vertices[first_v:first_v + n_v]`` relative to the camera ``(ox,
    oy)``, clipped to the half-plane ``P . f <= bound`` (``below``) or ``>= bound``, into
    ``poly`` (room for ``n_v + 1`` vertices, counter-clockwise); returns its count."""
    n = 0
    for e in range(n_v):
        v0, v1 = first_v + e, first_v + (e + 1) % n_v
        ax, ay = vertices[v0, 0] - ox, vertices[v0, 1] - oy
        bx, by = vertices[v1, 0] - ox, vertices[v1, 1] - oy
        ga, gb = ax * fx + ay * fy - bound, bx * fx + by * fy - bound
        if not below:
            ga, gb = -ga, -gb
        if ga <= 0:
            poly[n, 0], poly[n, 1] = ax, ay
            n += 1
        if (ga < 0 < gb) or (gb < 0 < ga):
            w = ga / (ga - gb)
            poly[n, 0], poly[n, 1] = ax + w * (bx - ax), ay + w * (by - ay)
            n += 1
    return n


@borrow
def _polygon_shadow(q0x, q0y, qwx, qwy, poly, n_v):
    """The ``lam`` interval of trace ``q0 + lam qw`` hidden by the convex polygon
    ``poly[:n_v]`` (counter-clockwise, relative to the camera): inside the cone of its
    silhouette vertices and beyond every edge facing the camera (see the module); none
    is ``(inf, -inf)``, also when the camera is inside it."""
    if n_v < 3:
        return INF, -INF
    cx, cy = 0.0, 0.0
    for e in range(n_v):
        cx += poly[e, 0]
        cy += poly[e, 1]
    cx, cy = cx / n_v, cy / n_v
    lo, hi = -INF, INF
    prev_front = False
    n_front = 0
    for e in range(n_v + 1):  # edge n_v repeats edge 0, to test the last vertex
        v0, v1 = e % n_v, (e + 1) % n_v
        ax, ay = poly[v0, 0], poly[v0, 1]
        nx, ny = poly[v1, 1] - ay, -(poly[v1, 0] - ax)
        front = -(nx * ax + ny * ay) > 0
        if e < n_v and front:
            n_front += 1
            a, b = _linear_window(nx * (q0x - ax) + ny * (q0y - ay), nx * qwx + ny * qwy,
                                  -INF, 0.0)
            lo, hi = maxf(lo, a), minf(hi, b)
        if e > 0 and front != prev_front:  # a silhouette vertex: a side of the cone
            side = ax * cy - ay * cx
            g0, g1 = ax * q0y - ay * q0x, ax * qwy - ay * qwx
            a, b = (_linear_window(g0, g1, 0.0, INF) if side > 0
                    else _linear_window(g0, g1, -INF, 0.0))
            lo, hi = maxf(lo, a), minf(hi, b)
        prev_front = front
    if n_front == 0 or not lo < hi:
        return INF, -INF
    return lo, hi


@borrow
def prism_shadow(q0x, q0y, qwx, qwy, vertices, first_v, n_v, height, ox, oy, fx, fy,
                 slope, cam_h, poly):
    """The ``lam`` interval of a row segment's trace ``q0 + lam qw`` (relative to the
    camera at ``(ox, oy)``, height ``cam_h``, looking along ``f`` on the floor) that a
    prism hides. Every sight line of the row lies in the row's plane, on which a point
    ``P`` (relative) is at height ``cam_h + slope P . f``: the prism's part below its top
    there is its footprint clipped to ``P . f <= (height - cam_h) / slope`` (rising rows;
    ``>=`` for falling ones), whose 2-D shadow is exact (``poly``: room for the clipped
    polygon)."""
    if abs(slope) < 1e-12:
        if not cam_h <= height:
            return INF, -INF
        n = _clip(poly, vertices, first_v, n_v, ox, oy, fx, fy, INF, True)
    else:
        n = _clip(poly, vertices, first_v, n_v, ox, oy, fx, fy, (height - cam_h) / slope,
                  slope > 0)
    return _polygon_shadow(q0x, q0y, qwx, qwy, poly, n)


@borrow
def body_shadow(q0x, q0y, qwx, qwy, cx, cy, radius, fx, fy, slope, cam_h, ring, poly):
    """:func:`prism_shadow` of a robot body at ``(cx, cy)`` (relative to the camera) for
    an obstacle's or wall's face, which can rise above the body's top: the body as a prism
    of ``appearance.BODY_HEIGHT`` over the :data:`CYLINDER_SIDES`-gon circumscribing its
    circle (``ring``: room for it; up to 0.12 % of the radius wide of the circle)."""
    r = radius / math.cos(math.pi / CYLINDER_SIDES)
    for e in range(CYLINDER_SIDES):
        a = 2.0 * math.pi * e / CYLINDER_SIDES
        ring[e, 0], ring[e, 1] = cx + r * math.cos(a), cy + r * math.sin(a)
    return prism_shadow(q0x, q0y, qwx, qwy, ring, 0, CYLINDER_SIDES, BODY_HEIGHT, 0.0, 0.0,
                        fx, fy, slope, cam_h, poly)


@borrow
def static_segments(sf, si, m, prm, rows, prisms, vertices, walls, frame):
    """Every obstacle's and wall's row segments in one view (``frame``: origin, right,
    axis, up), appended from ``m``: the faces of the prisms that are blobs, then the
    walls' (obstacle ``o`` is source ``OBSTACLE_SOURCE - o``, a wall ``WALL_SOURCE``);
    return the new count (-1: out of room)."""
    for o in range(prisms.shape[0]):
        code = int(prisms[o, PRISM_CODE])
        if code < 0:
            continue
        first_v, n_v = int(prisms[o, PRISM_FIRST]), int(prisms[o, PRISM_COUNT])
        top, item = prisms[o, PRISM_HEIGHT], OBSTACLE_SOURCE - o
        for e in range(n_v):
            v0, v1 = first_v + e, first_v + (e + 1) % n_v
            m = face_segments(sf, si, m, prm, rows, vertices[v0, 0], vertices[v0, 1],
                              vertices[v1, 0], vertices[v1, 1], top, frame, item, code)
            if m < 0:
                return -1
        m = top_segments(sf, si, m, prm, rows, vertices, first_v, n_v, top, frame, item, code)
        if m < 0:
            return -1
    for w in range(walls.shape[0]):
        m = face_segments(sf, si, m, prm, rows, walls[w, 0], walls[w, 1], walls[w, 2],
                          walls[w, 3], walls[w, 4], frame, WALL_SOURCE, int(walls[w, 5]))
        if m < 0:
            return -1
    return m


def region_table(regions, code_of) -> np.ndarray:
    """``(R, 6)`` the floor regions: shape (``REGION_CIRCLE`` or ``REGION_RECTANGLE``),
    centre x, y, then radius, radius (circle) or half width, half depth (rectangle) [m],
    colour code (``params.NOT_A_BLOB``: not drawn)."""
    rows = []
    for region in regions:
        circle = region.shape == "circle"
        half = ((region.radius, region.radius) if circle
                else (region.size[0] / 2.0, region.size[1] / 2.0))
        rows.append((REGION_CIRCLE if circle else REGION_RECTANGLE, *region.centre, *half,
                     code_of(region.colour)))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 6)


@borrow
def region_segments(sf, si, m, prm, rows, regions, frame):
    """Every floor region that is a blob in one view: its chord on every row's line at
    ``appearance.REGION_HEIGHT`` (as ``segments.disk_segments``, a circle of its own
    radius, or a rectangle's two slabs); source ``REGION_SOURCE - r``. Append from ``m``,
    return the new count (-1: out of room)."""
    ox, oy = frame[0], frame[1]
    rx, ry = frame[3], frame[4]
    c, s = -ry, rx
    ct, st = prm.ct, prm.st
    dz = REGION_HEIGHT - prm.height
    for r in range(regions.shape[0]):
        code = int(regions[r, 5])
        if code < 0:
            continue
        cx, cy, hx, hy = regions[r, 1] - ox, regions[r, 2] - oy, regions[r, 3], regions[r, 4]
        s0, lat0 = cx * c + cy * s, cx * rx + cy * ry
        circle = regions[r, 0] == REGION_CIRCLE
        for j in range(int(prm.res)):
            q = rows[0, j]
            t = dz / (q * ct - st)
            if not (t > 0 and t >= prm.near and t <= prm.far):
                continue
            s_row = t * (ct + q * st)
            if circle:
                half_chord2 = hx * hx - (s_row - s0) * (s_row - s0)
                if not half_chord2 > 0:
                    continue
                half_chord = math.sqrt(half_chord2)
                lo, hi = lat0 - half_chord, lat0 + half_chord
            else:  # |s_row f + lam r - centre| per axis within the half sizes
                lo, hi = _linear_window(s_row * c - cx, rx, -hx, hx)
                a, b = _linear_window(s_row * s - cy, ry, -hy, hy)
                lo, hi = maxf(lo, a), minf(hi, b)
                if not lo < hi:
                    continue
            if m == sf.shape[0]:
                return -1
            sf[m, 0], sf[m, 1] = lo, hi
            sf[m, 2], sf[m, 3], sf[m, 4], sf[m, 5] = 0.0, 1.0, t, 0.0
            sf[m, 6], sf[m, 7], sf[m, 8], sf[m, 9] = s_row * c, s_row * s, rx, ry
            si[m, 0], si[m, 1], si[m, 2], si[m, 3] = j, REGION_SOURCE - r, -1, code
            si[m, 4] = KIND_REGION
            m += 1
    return m


@borrow
def disk_cover(q0x, q0y, qwx, qwy, dx, dy, prm):
    """The ``lam`` interval of a region segment's trace ``q0 + lam qw`` (relative to the
    camera) that a disk at ``(dx, dy)`` (relative) hides: the disk lies higher, so a
    region point ``X`` is hidden when the sight line meets the disk's plane inside it, at
    ``X k``, ``k = (H - disk_h) / (H - REGION_HEIGHT)``: ``X`` inside the circle of centre
    ``d / k``, radius ``r / k`` (exact). None: ``(inf, -inf)``."""
    k = (prm.height - prm.disk_h) / (prm.height - REGION_HEIGHT)
    wx, wy = q0x - dx / k, q0y - dy / k
    radius = prm.disk_r / k
    a2 = qwx * qwx + qwy * qwy
    b2 = 2.0 * (qwx * wx + qwy * wy)
    c2 = (wx * wx + wy * wy) - radius * radius
    disc = b2 * b2 - 4.0 * a2 * c2
    if not disc > 0:
        return INF, -INF
    root = math.sqrt(disc)
    return (-b2 - root) / (2.0 * a2), (-b2 + root) / (2.0 * a2)


@borrow
def region_cover(q0x, q0y, qwx, qwy, regions, r, ox, oy):
    """The ``lam`` interval of a region segment's trace (relative to the camera at ``(ox,
    oy)``) that region ``r`` covers: a region listed earlier lies over a later one on the
    same plane (exact). None: ``(inf, -inf)``."""
    cx, cy, hx, hy = regions[r, 1] - ox, regions[r, 2] - oy, regions[r, 3], regions[r, 4]
    if regions[r, 0] == REGION_CIRCLE:
        wx, wy = q0x - cx, q0y - cy
        a2 = qwx * qwx + qwy * qwy
        b2 = 2.0 * (qwx * wx + qwy * wy)
        c2 = (wx * wx + wy * wy) - hx * hx
        disc = b2 * b2 - 4.0 * a2 * c2
        if not disc > 0:
            return INF, -INF
        root = math.sqrt(disc)
        return (-b2 - root) / (2.0 * a2), (-b2 + root) / (2.0 * a2)
    lo, hi = _linear_window(q0x - cx, qwx, -hx, hx)
    a, b = _linear_window(q0y - cy, qwy, -hy, hy)
    lo, hi = maxf(lo, a), minf(hi, b)
    if not lo < hi:
        return INF, -INF
    return lo, hi
