"""The static world as the compiled stages take it: the arena's bounds and walls as
segments, obstacles as segments, circles and convex boxes (:class:`StaticScene`,
:func:`static_scene`), and the tests every stage shares (:func:`is_free`,
:func:`push_out`, :func:`free_points`).

Cost: a query (is a disc free? push a robot out) looks at the shapes listed in the one
cell of a coarse static grid holding the query point; every shape is listed in each
cell that comes within ``margin`` of it. A query of reach up to ``margin`` therefore
costs the shapes near it only (none for a robot far from every obstacle: an empty cell),
one of a larger reach scans every shape. A polygon arena's inside test also scans its
edges (the crossing number).
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING, NamedTuple, get_type_hints

import numpy as np

from .accel import jit

if TYPE_CHECKING:
    from .arena import ArenaSpec, ObstacleSpec

#: ``StaticScene.shape`` codes of the arena's free floor.
SQUARE, RECTANGLE, CIRCLE, POLYGON = range(4)
#: Reach [m] of the queries the static grid answers from one cell (our choice: a robot's
#: body and its proximity cones, 3.7 + 3.5 + 4 cm, with room for larger bodies).
STATIC_MARGIN = 0.25
#: Most cells of the static grid along x or y (our choice: bounds its memory).
MAX_CELLS = 256


class StaticScene(NamedTuple):
    """What does not move, for the compiled stages.

    ``shape`` (a code above) and ``half_x``, ``half_y`` [m] (rectangle and square: the free
    floor is ``|x| <= half_x, |y| <= half_y``), ``radius`` [m] (circle), ``segments``
    ``(S, 4)`` x0, y0, x1, y1 [m] of every solid edge (a polygon arena's walls first, then
    every box and wall obstacle's sides), ``circles`` ``(C, 3)`` cx, cy, r [m] of cylinders.

    For the kernels: ``walls``, how many of ``segments`` are the polygon arena's edges;
    ``boxes`` ``(P, 4, 2)`` the box and wall obstacles' corners, counter-clockwise (their
    sides are segments ``walls + 4 p ...``); the static grid (cells ``cell`` [m] wide from
    ``(x0, y0)``, ``nx`` by ``ny``; cell ``c`` lists ``items[start[c]:start[c + 1]]``,
    shape indices: segment ``k < S``, circle ``k - S < C``, box ``k - S - C``), complete
    for queries of reach up to ``margin`` [m]; ``solid``: whether anything is there beyond
    a square of free floor (the paper's scene: no; every new branch is gated on it)."""

    shape: int
    half_x: float
    half_y: float
    radius: float
    segments: np.ndarray
    circles: np.ndarray
    walls: int
    boxes: np.ndarray
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    start: np.ndarray
    items: np.ndarray
    margin: float
    solid: bool


def _grid(bounds, boxes_of_shapes, margin):
    """The static grid over ``bounds`` (xmin, xmax, ymin, ymax) listing shape ``k`` in
    every cell its bounding box ``boxes_of_shapes[k]`` grown by ``margin`` touches."""
    xmin, xmax, ymin, ymax = bounds
    xmin, ymin = xmin - margin, ymin - margin
    width, depth = xmax + margin - xmin, ymax + margin - ymin
    cell = max(margin, width / MAX_CELLS, depth / MAX_CELLS)
    nx, ny = max(1, math.ceil(width / cell)), max(1, math.ceil(depth / cell))
    lists: list[list[int]] = [[] for _ in range(nx * ny)]
    for k, (a, b, c, d) in enumerate(boxes_of_shapes):
        i0 = min(max(int((a - margin - xmin) // cell), 0), nx - 1)
        i1 = min(max(int((b + margin - xmin) // cell), 0), nx - 1)
        j0 = min(max(int((c - margin - ymin) // cell), 0), ny - 1)
        j1 = min(max(int((d + margin - ymin) // cell), 0), ny - 1)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                lists[j * nx + i].append(k)
    start = np.zeros(nx * ny + 1, np.int64)
    start[1:] = np.cumsum([len(x) for x in lists])
    items = np.array([k for x in lists for k in x], np.int64)
    return float(xmin), float(ymin), float(cell), nx, ny, start, items


@functools.lru_cache(maxsize=32)
def static_scene(arena: ArenaSpec, obstacles: tuple[ObstacleSpec, ...] = (),
                 margin: float = STATIC_MARGIN) -> StaticScene:
    """The :class:`StaticScene` of a scenario's ``arena`` and ``obstacles`` (cached: it
    changes only with the scene)."""
    shape = ("square", "rectangle", "circle", "polygon").index(arena.shape)
    segments: list[tuple[float, float, float, float]] = []
    if shape == POLYGON:
        v = [tuple(map(float, p)) for p in arena.vertices]
        segments += [(*v[i], *v[(i + 1) % len(v)]) for i in range(len(v))]
    walls = len(segments)
    boxes = [o.corners() for o in obstacles if o.kind != "cylinder"]
    for c in boxes:
        segments += [(*c[i], *c[(i + 1) % 4]) for i in range(4)]
    circles = [(*map(float, o.centre), float(o.radius)) for o in obstacles
               if o.kind == "cylinder"]
    seg = np.array(segments, np.float64).reshape(-1, 4)
    cir = np.array(circles, np.float64).reshape(-1, 3)
    box = np.array(boxes, np.float64).reshape(-1, 4, 2)
    extents = ([(min(s[0], s[2]), max(s[0], s[2]), min(s[1], s[3]), max(s[1], s[3]))
                for s in seg]
               + [(x - r, x + r, y - r, y + r) for x, y, r in cir]
               + [(c[:, 0].min(), c[:, 0].max(), c[:, 1].min(), c[:, 1].max()) for c in box])
    x0, y0, cell, nx, ny, start, items = _grid(arena.bounds, extents, margin)
    solid = shape != SQUARE or len(extents) > 0
    return StaticScene(shape, float(arena.half_x), float(arena.half_y),
                       float(arena.radius or 0.0), seg, cir, walls, box, x0, y0, cell,
                       nx, ny, start, items, float(margin), bool(solid))


def square_scene(half: float) -> StaticScene:
    """The :class:`StaticScene` of the bare square arena ``|x|, |y| <= half`` [m]."""
    from .arena import ArenaSpec
    return static_scene(ArenaSpec(side=2.0 * float(half)))


def with_static_scene(fields: type, name: str) -> type:
    """The NamedTuple ``name``: the fields of the NamedTuple class ``fields``, then
    :class:`StaticScene`'s as ``static_<field>``. A stage's parameters carry the scene flat
    because numba's parallel loops take no NamedTuple nested in another (:func:`static_fields`
    fills them, :func:`static_of` gives the scene back)."""
    hints = [*get_type_hints(fields).items(),
             *((f"static_{k}", t) for k, t in get_type_hints(StaticScene).items())]
    cls = NamedTuple(name, hints)
    cls.__doc__, cls.__module__, cls.__qualname__ = fields.__doc__, fields.__module__, name
    return cls


def static_fields(static: StaticScene) -> dict:
    """``static``'s fields as ``static_<field>`` keywords: how a stage's parameters carry
    it (numba's parallel loops take no NamedTuple nested in another; :func:`static_of`)."""
    return {f"static_{name}": value for name, value in static._asdict().items()}


@jit
def static_of(prm):
    """The :class:`StaticScene` a stage's parameters carry as :func:`static_fields`."""
    return StaticScene(prm.static_shape, prm.static_half_x, prm.static_half_y, prm.static_radius, prm.static_segments, prm.static_circles, prm.static_walls, prm.static_boxes, prm.static_x0, prm.static_y0, prm.static_cell, prm.static_nx, prm.static_ny, prm.static_start, prm.static_items, prm.static_margin, prm.static_solid)


@jit
def nearest_on_segment(x, y, x0, y0, x1, y1):
    """The point of segment ``(x0, y0)-(x1, y1)`` nearest to ``(x, y)``."""
    dx, dy = x1 - x0, y1 - y0
    length2 = dx * dx + dy * dy
    t = ((x - x0) * dx + (y - y0) * dy) / length2 if length2 > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return x0 + t * dx, y0 + t * dy


@jit
def in_polygon(x, y, segments, first, count):
    """Whether ``(x, y)`` lies inside the closed polygon whose edges are ``segments[first:
    first + count]`` (crossing number: a ray towards +x)."""
    inside = False
    for k in range(first, first + count):
        ax, ay, bx, by = segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        if (ay > y) != (by > y):
            if x < ax + (y - ay) * (bx - ax) / (by - ay):
                inside = not inside
    return inside


@jit
def in_box(x, y, boxes, p):
    """Whether ``(x, y)`` lies inside (or on) the convex counter-clockwise box ``p``."""
    for k in range(4):
        ax, ay = boxes[p, k, 0], boxes[p, k, 1]
        bx, by = boxes[p, (k + 1) % 4, 0], boxes[p, (k + 1) % 4, 1]
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < 0.0:
            return False
    return True


@jit
def cell_range(static, x, y, reach):
    """``(first, last)``: the slice of ``static.items`` holding every shape that comes
    within ``reach`` of ``(x, y)``; every shape when ``reach`` exceeds the grid's margin
    (then ``first`` is -1: the caller scans all shapes)."""
    if reach > static.margin:
        return -1, 0
    i = min(max(int((x - static.x0) // static.cell), 0), static.nx - 1)
    j = min(max(int((y - static.y0) // static.cell), 0), static.ny - 1)
    c = j * static.nx + i
    return static.start[c], static.start[c + 1]


@jit
def shape_count(static):
    """How many shapes the static grid indexes (segments, circles, boxes)."""
    return static.segments.shape[0] + static.circles.shape[0] + static.boxes.shape[0]


@jit
def _shape_at(static, first, a):
    """The ``a``-th shape index of a :func:`cell_range` (``first`` -1: all shapes)."""
    return a if first < 0 else static.items[first + a]


@jit
def is_free(static, x, y, clearance):
    """Whether a disc of radius ``clearance`` [m] at ``(x, y)`` lies on the free floor,
    touching no wall or obstacle (its centre inside the arena by ``clearance``, at least
    ``clearance`` from every solid edge, inside no box and outside every cylinder by
    ``clearance``)."""
    if static.shape == CIRCLE:
        if x * x + y * y > (static.radius - clearance) ** 2 or clearance > static.radius:
            return False
    elif static.shape == POLYGON:
        if not in_polygon(x, y, static.segments, 0, static.walls):
            return False
    elif not (abs(x) <= static.half_x - clearance and abs(y) <= static.half_y - clearance):
        return False
    if not static.solid:
        return True
    n_seg, n_cir = static.segments.shape[0], static.circles.shape[0]
    first, last = cell_range(static, x, y, clearance)
    count = shape_count(static) if first < 0 else last - first
    c2 = clearance * clearance
    for a in range(count):
        k = _shape_at(static, first, a)
        if k < n_seg:
            s = static.segments
            px, py = nearest_on_segment(x, y, s[k, 0], s[k, 1], s[k, 2], s[k, 3])
            if (x - px) ** 2 + (y - py) ** 2 < c2:
                return False
        elif k < n_seg + n_cir:
            c = static.circles
            q = k - n_seg
            if math.hypot(x - c[q, 0], y - c[q, 1]) < c[q, 2] + clearance:
                return False
        elif in_box(x, y, static.boxes, k - n_seg - n_cir):
            return False
    return True


@jit
def free_points(static, points, clearance, out):
    """``out[k]``: :func:`is_free` of ``points[k]`` ``(K, 2)`` (one compiled call for a
    batch of candidates)."""
    for k in range(points.shape[0]):
        out[k] = is_free(static, points[k, 0], points[k, 1], clearance)


@jit
def _away(x, y, px, py, radius):
    """``(x, y)`` moved straight away from the point ``(px, py)`` until it is ``radius``
    from it (unchanged when already that far, or exactly on it)."""
    dx, dy = x - px, y - py
    d = math.hypot(dx, dy)
    if d >= radius or d <= 1e-12:
        return x, y
    return px + dx * (radius / d), py + dy * (radius / d)


@jit
def push_out(static, xy, i, radius):
    """Robot ``i`` of ``xy`` ``(N, 2)`` (a disc of ``radius``), in place, inside the arena
    and out of every obstacle near it, each in turn: a circle arena projects it back to
    ``radius - r`` of the centre; a polygon arena's edges and a box's outside push it
    along the normal from the nearest point; a centre inside a box goes out through the
    nearest side; a cylinder pushes it out radially. One pass; pushes can conflict, which
    ``contacts.resolve``'s final check undoes."""
    x, y = xy[i, 0], xy[i, 1]
    if static.shape == CIRCLE:
        d = math.hypot(x, y)
        reach = static.radius - radius
        if d > reach and d > 1e-12:
            x, y = x * (reach / d), y * (reach / d)
    elif static.shape != POLYGON:
        x = min(max(x, -static.half_x + radius), static.half_x - radius)
        y = min(max(y, -static.half_y + radius), static.half_y - radius)
    n_seg, n_cir = static.segments.shape[0], static.circles.shape[0]
    first, last = cell_range(static, x, y, radius)
    count = shape_count(static) if first < 0 else last - first
    s, c, boxes = static.segments, static.circles, static.boxes
    for a in range(count):
        k = _shape_at(static, first, a)
        if k < static.walls:
            px, py = nearest_on_segment(x, y, s[k, 0], s[k, 1], s[k, 2], s[k, 3])
            x, y = _away(x, y, px, py, radius)
        elif k < n_seg:
            continue  # a box's side: the box below
        elif k < n_seg + n_cir:
            q = k - n_seg
            x, y = _away(x, y, c[q, 0], c[q, 1], c[q, 2] + radius)
            if x == c[q, 0] and y == c[q, 1]:
                x = c[q, 0] + c[q, 2] + radius
        else:
            p = k - n_seg - n_cir
            best, bx, by = np.inf, x, y
            for side in range(4):
                e = static.walls + 4 * p + side
                px, py = nearest_on_segment(x, y, s[e, 0], s[e, 1], s[e, 2], s[e, 3])
                d = math.hypot(x - px, y - py)
                if d < best:
                    best, bx, by = d, px, py
            if in_box(x, y, boxes, p):
                if best > 1e-12:
                    x, y = bx + (bx - x) * (radius / best), by + (by - y) * (radius / best)
            elif best < radius:
                x, y = _away(x, y, bx, by, radius)
    xy[i, 0], xy[i, 1] = x, y


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segments_cross(a, b, c, d) -> bool:
    """Whether segments ``a-b`` and ``c-d`` share a point (touching counts)."""
    d1, d2, d3, d4 = _cross(c, d, a), _cross(c, d, b), _cross(a, b, c), _cross(a, b, d)
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True

    def on(p, q, r):  # r on segment p-q, given collinear
        return (min(p[0], q[0]) <= r[0] <= max(p[0], q[0])
                and min(p[1], q[1]) <= r[1] <= max(p[1], q[1]))
    return ((d1 == 0 and on(c, d, a)) or (d2 == 0 and on(c, d, b))
            or (d3 == 0 and on(a, b, c)) or (d4 == 0 and on(a, b, d)))


def crossing_edges(vertices) -> tuple[int, int] | None:
    """The first two edges ``(i, j)`` of a closed polygon that meet though they are not
    neighbours (edge ``i`` runs from vertex ``i`` to ``i + 1``), or None: the polygon is
    simple. Setup code: all pairs."""
    v = [tuple(map(float, p)) for p in vertices]
    n = len(v)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return i, j
    return None


def inside_arena(arena: ArenaSpec, points, margin: float = 0.0) -> bool:
    """Whether every point of ``points`` lies on the free floor of the bare ``arena`` by
    ``margin`` [m] and, for a polygon arena, the closed path through them crosses none of
    its walls (a convex shape inside it then is, as its corners are)."""
    static = static_scene(arena)
    pts = [tuple(map(float, p)) for p in points]
    if not all(is_free(static, x, y, margin) for x, y in pts):
        return False
    if arena.shape != "polygon" or len(pts) < 2:
        return True
    v = arena.vertices
    edges = list(zip(pts, pts[1:] + pts[:1]))
    return not any(segments_cross(a, b, v[k], v[(k + 1) % len(v)])
                   for a, b in edges for k in range(len(v)))
