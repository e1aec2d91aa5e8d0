"""Ray hits on the static world for the reference camera: obstacles, arena walls, regions.

Every function takes one view's pixel rays ``(H, W, 3)`` (scaled so that ``t`` is the depth
along the optical axis, ``geometry.pixel_rays``) and the camera origin ``o`` and returns the
depth ``t`` of the visible hit per pixel (``inf``: none). The reference camera paints them
with its z-buffer; nothing here is shared with the fast camera.

Solids nearer than the near plane. Obstacles and walls are solid, like the robots' bodies:
a ray whose first crossing of the solid lies before the near plane but which is still inside
it at the near plane is blocked there (``t = near``), where OpenGL would show the clipped
solid's inside. A robot touching an obstacle or a wall has its camera 3 mm from the face
(camera 0.034 m ahead of the centre, body radius 0.037 m), nearer than ``near`` = 0.01 m.
"""

from __future__ import annotations

import numpy as np

#: Pixel has no hit.
MISS = np.inf


def _clip(o: np.ndarray, rays: np.ndarray, planes: list[tuple[float, np.ndarray, np.ndarray]]
          ) -> tuple[np.ndarray, np.ndarray]:
    """Cyrus-Beck: the interval ``[t_in, t_out]`` of each ray inside the intersection of the
    half-spaces ``n . (p - a) <= 0`` given as ``(n . (o - a), n)`` pairs (``t_in > t_out``:
    the ray misses)."""
    shape = rays.shape[:-1]
    t_in = np.full(shape, -np.inf)
    t_out = np.full(shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for num, normal in planes:
            den = rays @ normal
            t = -num / den
            t_in = np.where(den < 0, np.maximum(t_in, t), t_in)
            t_out = np.where(den > 0, np.minimum(t_out, t), t_out)
            if num > 0:  # the origin is outside this plane: parallel rays never enter
                t_in = np.where(den == 0, np.inf, t_in)
    return t_in, t_out


def _solid_depth(t_in: np.ndarray, t_out: np.ndarray, near: float) -> np.ndarray:
    """Visible depth of a solid crossed on ``[t_in, t_out]`` (see the module doc)."""
    hit = (t_in <= t_out) & (t_out > near)
    return np.where(hit, np.maximum(t_in, near), MISS)


def _slab_planes(o: np.ndarray, height: float) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The half-spaces ``0 <= z <= height``."""
    return [(float(-o[2]), np.array([0.0, 0.0, -1.0])),
            (float(o[2] - height), np.array([0.0, 0.0, 1.0]))]


def prism_depth(rays: np.ndarray, o: np.ndarray, corners, height: float,
                near: float) -> np.ndarray:
    """A convex vertical prism from the floor to ``height`` over ``corners`` (counter-
    clockwise): its four (or more) side faces and its top face."""
    c = np.asarray(corners, dtype=np.float64)
    planes = _slab_planes(o, height)
    for i in range(c.shape[0]):
        a, b = c[i], c[(i + 1) % c.shape[0]]
        normal = np.array([b[1] - a[1], a[0] - b[0], 0.0])  # outward for counter-clockwise
        planes.append((float(normal[0] * (o[0] - a[0]) + normal[1] * (o[1] - a[1])), normal))
    return _solid_depth(*_clip(o, rays, planes), near)


def cylinder_depth(rays: np.ndarray, o: np.ndarray, centre, radius: float, height: float,
                   near: float) -> np.ndarray:
    """A vertical cylinder from the floor to ``height``: its side and its top cap."""
    dx, dy = rays[..., 0], rays[..., 1]
    ox, oy = o[0] - centre[0], o[1] - centre[1]
    a = dx * dx + dy * dy
    b = 2.0 * (dx * ox + dy * oy)
    c = ox * ox + oy * oy - radius * radius
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(disc)
        t_in = np.where(disc >= 0, (-b - root) / (2.0 * a), np.inf)
        t_out = np.where(disc >= 0, (-b + root) / (2.0 * a), -np.inf)
    z_in, z_out = _clip(o, rays, _slab_planes(o, height))
    return _solid_depth(np.maximum(t_in, z_in), np.minimum(t_out, z_out), near)


def boundary_polygon(arena) -> np.ndarray | None:
    """``(V, 2)`` corners of the free floor of a square, rectangle or polygon arena; None
    for a circle."""
    if arena.shape == "circle":
        return None
    if arena.shape == "polygon":
        return np.asarray(arena.vertices, dtype=np.float64)
    xmin, xmax, ymin, ymax = arena.bounds
    return np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])


def wall_face_depth(rays: np.ndarray, o: np.ndarray, arena, near: float) -> np.ndarray:
    """The walls' faces: vertical, from the floor to ``arena.wall_height``, standing on the
    free floor's boundary (every crossing of the boundary is a face: a non-convex polygon's
    walls can be seen one behind the other over a lower wall's top; a wall's outer face is
    drawn where its inner face stands, the thickness shows only on the top)."""
    dx, dy, dz = rays[..., 0], rays[..., 1], rays[..., 2]
    poly = boundary_polygon(arena)
    with np.errstate(divide="ignore", invalid="ignore"):
        if poly is None:  # circle, camera inside: the far root
            a = dx * dx + dy * dy
            b = 2.0 * (dx * o[0] + dy * o[1])
            c = o[0] * o[0] + o[1] * o[1] - arena.radius ** 2
            crossings = [(-b + np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)]
        else:
            crossings = []
            for i in range(poly.shape[0]):
                ax, ay = poly[i]
                ex, ey = poly[(i + 1) % poly.shape[0]] - poly[i]
                den = dx * ey - dy * ex  # ray x edge
                qx, qy = ax - o[0], ay - o[1]
                t = (qx * ey - qy * ex) / den
                s = (qx * dy - qy * dx) / den
                crossings.append(np.where((s >= 0) & (s <= 1) & (den != 0), t, np.nan))
        out = np.full(rays.shape[:-1], MISS)
        for t in crossings:
            z = o[2] + t * dz
            face = (t > 0) & (z >= 0) & (z <= arena.wall_height)
            out = np.minimum(out, np.where(face, np.maximum(t, near), MISS))
    return out


def inside_polygon(x: np.ndarray, y: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule: whether each point lies inside the polygon."""
    inside = np.zeros(np.shape(x), dtype=bool)
    for i in range(poly.shape[0]):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % poly.shape[0]]
        if y0 == y1:
            continue
        spans = (y0 > y) != (y1 > y)
        cross = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= spans & (x < cross)
    return inside


def _segment_distance(x: np.ndarray, y: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point to the polygon's boundary."""
    best = np.full(np.shape(x), np.inf)
    for i in range(poly.shape[0]):
        a, b = poly[i], poly[(i + 1) % poly.shape[0]]
        e = b - a
        s = np.clip(((x - a[0]) * e[0] + (y - a[1]) * e[1]) / (e @ e), 0.0, 1.0)
        best = np.minimum(best, np.hypot(x - a[0] - s * e[0], y - a[1] - s * e[1]))
    return best


def wall_top_depth(rays: np.ndarray, o: np.ndarray, arena) -> np.ndarray:
    """The walls' top (only a camera above it sees it): at ``wall_height``, outside the free
    floor and within ``wall_thickness`` of it (square and rectangle: square outer corners;
    circle: an annulus; polygon: within the thickness of an edge, round outer corners)."""
    h, th = arena.wall_height, arena.wall_thickness
    if o[2] <= h or th <= 0:
        return np.full(rays.shape[:-1], MISS)
    dz = rays[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < 0, (h - o[2]) / dz, MISS)
        x = o[0] + t * rays[..., 0]
        y = o[1] + t * rays[..., 1]
        if arena.shape == "circle":
            r = np.hypot(x, y)
            top = (r >= arena.radius) & (r <= arena.radius + th)
        elif arena.shape == "polygon":
            poly = boundary_polygon(arena)
            top = ~inside_polygon(x, y, poly) & (_segment_distance(x, y, poly) <= th)
        else:
            hx, hy = arena.half_x, arena.half_y
            top = ((np.abs(x) <= hx + th) & (np.abs(y) <= hy + th)
                   & ~((np.abs(x) < hx) & (np.abs(y) < hy)))
    return np.where(top & np.isfinite(t), t, MISS)


def region_depth(rays: np.ndarray, o: np.ndarray, region, height: float) -> np.ndarray:
    """A flat floor region (circle or axis-aligned rectangle) lying at ``height``."""
    dz = rays[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < 0, (height - o[2]) / dz, MISS)
        x = o[0] + t * rays[..., 0] - region.centre[0]
        y = o[1] + t * rays[..., 1] - region.centre[1]
        if region.shape == "circle":
            inside = x * x + y * y <= region.radius ** 2
        else:
            inside = (np.abs(x) <= region.size[0] / 2.0) & (np.abs(y) <= region.size[1] / 2.0)
    return np.where(inside & np.isfinite(t) & (t > 0), t, MISS)
