"""V-REP's colour filter and blob-detection rules, re-implemented (shared by both cameras).

Source: V-REP / CoppeliaSim core, repository CoppeliaRobotics/coppeliaSimLib, file
``sourceCode/3dObjects/visionSensorObjectRelated/simpleFilter.cpp`` (the V-REP 3.x version
including ``vrepMainHeader.h``), functions ``CSimpleFilter::processAndTrigger_keepOrRemoveColors``
and ``CSimpleFilter::processAndTrigger_blobExtraction``; the same blob algorithm is in the
later plugin CoppeliaRobotics/simVision ``simExtVision.cpp`` (``blobDetectionOnWorkImg``).
HSL conversion: ``tt::rgbToHsl`` (standard HSL). What those functions do, as we read them:

Keep colours (HSL mode, "keep" bit set)
    A pixel is kept when every one of S and L lies in ``value +- tolerance``; the hue is only
    tested when its tolerance window is narrower than 1. The e-puck's filter is
    (H, S, L) = (0.5, 1.0, 0.5) +- (0.5, 0.1, 0.5) (reference notes): keep S in [0.9, 1.1],
    any L, any H. Other pixels become black.

Blob detection (threshold 0.1, minimum size 0, the scene's values = V-REP's defaults)
    - A pixel belongs to a blob when its *intensity* ``(R + G + B) / 3 >= threshold``: the
      test ignores colour, so touching green and red regions merge into one blob.
    - Connectivity: the raster scan (row by row from the bottom) links a pixel to its left,
      lower-left, lower and lower-right neighbours, i.e. **8-connected** blobs.
    - size = pixel count / (W H).
    - The blob's *boundary pixels* are those on the image border or with at least one of
      their 8 neighbours outside every blob; their integer pixel indices ``(i, j)`` are the
      vertices used next.
    - Orientation, position and box come from a **minimum-area bounding rectangle search**
      over those vertices: try the angles 0, 22.5, 45, 67.5 deg, then three refinements
      around the best so far with steps 7.5, 2.5 and 0.833 deg (offsets -2, -1, +1, +2
      steps); a candidate replaces the best only if its area (extent x extent, measured
      between vertex indices) is strictly smaller, so 0 wins ties. Reported orientation is
      ``-angle``; position is the centre of that rectangle (rotated back) plus half a pixel,
      divided by the resolution; width and height are the rectangle's extents (between
      pixel indices, so a one-pixel blob has width 0) divided by the resolution.

Consequences worth knowing
    - The reported "position" is the centre of the (rotated) bounding box, **not** the area
      centroid and not the projected centre of the object.
    - Orientation is 0 for one-pixel blobs, horizontal or vertical runs and axis-aligned
      shapes, and non-zero for shapes whose bounding box shrinks when rotated; the angle is
      only defined modulo 90 deg and the search reports values in about (-90, +22.5] deg
      (a bar at +30 deg is reported as -60 deg).
    - A floor disk seen off-centre projects to a slightly *tilted* ellipse (the conic's
      ``u v`` term is proportional to the disk's lateral offset), but the tilt is too small
      for the coarse-to-fine search to leave 0: measured on random scenes, whole disks
      always give 0, as the paper says. Disks cut by the image border (~3 % of those) or
      merged with another blob can give non-zero values; see ``CameraSpec.orientation_rule``.

Precision and order
    V-REP 3.x computes in single precision, we use double; only exact ties in the
    rectangle search could resolve differently (none seen). V-REP lists blobs in label
    order (raster order of their first pixel); ``BlobObservation`` lists them largest first
    (``ReferenceCamera.view_blobs`` keeps V-REP's order).

Reading a blob's colour (appendix lines 36-42)
    ``sim.getVisionSensorImage(cam, res*x, res*y, 1, 1)``: V-REP converts the Lua numbers to
    integers with a C cast (``luaToInt`` -> ``lua_tointeger``; on 64-bit builds of Lua 5.1 a
    truncation), so the pixel read is ``(int(res*x), int(res*y))``; the colour is the channel
    that is strictly largest, else none. We read the *filtered* image (V-REP's blob filter
    can also recolour blobs with an index colour; we assume that option is off, since the
    paper's red/green classification works).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .spec import (COLOUR_BLUE, COLOUR_GREEN, COLOUR_NONE, COLOUR_RED, BlobObservation)

#: Keep-colours filter window on HSL saturation and lightness (reference notes: the e-puck
#: camera's filter (H, S, L) = (0.5, 1.0, 0.5) +- (0.5, 0.1, 0.5)).
SATURATION_RANGE = (0.9, 1.1)
LIGHTNESS_RANGE = (0.0, 1.0)
#: Blob-detection intensity threshold and minimum relative size (reference notes; also
#: V-REP's defaults in ``CSimpleFilter::setFilterType``).
BLOB_THRESHOLD = 0.1
MIN_BLOB_SIZE = 0.0
#: First angular step of V-REP's rectangle search [rad] (the literal ``0.392699081f``).
COARSE_STEP = 0.392699081


def rgb_to_hsl_sl(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """HSL saturation and lightness of ``rgb`` ``(..., 3)`` in [0, 1] (``tt::rgbToHsl``)."""
    cmax = rgb.max(axis=-1)
    cmin = rgb.min(axis=-1)
    light = (cmax + cmin) / 2.0
    delta = cmax - cmin
    with np.errstate(divide="ignore", invalid="ignore"):
        sat = np.where(light < 0.5, delta / (cmax + cmin), delta / (2.0 - cmax - cmin))
    sat = np.where(delta == 0, 0.0, sat)
    return sat, light


def keep_saturated(rgb: np.ndarray) -> np.ndarray:
    """The e-puck camera's colour filter: pixels outside the S/L window become black."""
    sat, light = rgb_to_hsl_sl(rgb)
    keep = ((sat >= SATURATION_RANGE[0]) & (sat <= SATURATION_RANGE[1])
            & (light >= LIGHTNESS_RANGE[0]) & (light <= LIGHTNESS_RANGE[1]))
    return np.where(keep[..., None], rgb, 0.0)


def blob_mask(filtered: np.ndarray, threshold: float = BLOB_THRESHOLD) -> np.ndarray:
    """Pixels that belong to some blob: intensity ``mean(R, G, B) >= threshold``."""
    return filtered.mean(axis=-1) >= threshold


def colour_code(rgb: np.ndarray) -> np.ndarray:
    """COLOUR_* of ``rgb`` ``(..., 3)``: the strictly largest channel, else COLOUR_NONE."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    out = np.full(r.shape, COLOUR_NONE, dtype=np.int8)
    out[(r > g) & (r > b)] = COLOUR_RED
    out[(g > r) & (g > b)] = COLOUR_GREEN
    out[(b > r) & (b > g)] = COLOUR_BLUE
    return out


def centroid_pixel(cx: np.ndarray, cy: np.ndarray, res: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel the script reads for a blob at ``(cx, cy)`` [px]: ``int()`` truncation, clipped."""
    i = np.clip(np.trunc(cx), 0, res - 1).astype(np.int64)
    j = np.clip(np.trunc(cy), 0, res - 1).astype(np.int64)
    return i, j


def _boxes(px: np.ndarray, py: np.ndarray, starts: np.ndarray, owner: np.ndarray,
           angles: np.ndarray) -> tuple[np.ndarray, ...]:
    """Extents of every blob's points rotated by ``angles`` ``(S, nb)``: x0, x1, y0, y1.

    ``owner`` ``(M,)`` is the blob of each point (points grouped as ``starts`` says)."""
    ca = np.cos(angles)[:, owner]
    sa = np.sin(angles)[:, owner]
    x = px * ca - py * sa
    y = px * sa + py * ca
    return (np.minimum.reduceat(x, starts, axis=1), np.maximum.reduceat(x, starts, axis=1),
            np.minimum.reduceat(y, starts, axis=1), np.maximum.reduceat(y, starts, axis=1))


def rectangle_search(px: np.ndarray, py: np.ndarray, starts: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """V-REP's minimum-area bounding-rectangle search, for many blobs at once.

    ``px, py`` ``(M,)``: vertex pixel indices (column, row from the bottom) of all blobs,
    grouped: blob ``b`` owns ``[starts[b], starts[b+1])`` (each group non-empty). Any point
    set with the same convex hull gives the same answer (only extremes along directions
    matter), so callers may pass all boundary pixels (as V-REP does) or just the end pixels
    of every row run.

    V-REP tries the angles one after the other and keeps a candidate only if its area is
    strictly smaller; here each stage's candidates are evaluated together and the first
    minimum (current best first, then candidates in V-REP's order) is kept, which selects
    the same angle. Blobs within one row or one column have area 0 at angle 0, which
    nothing can beat, and skip the search.

    Returns per blob: ``orientation`` [rad] (V-REP's sign: minus the best angle), centre
    ``cx, cy`` [px] (already including V-REP's +0.5), and extents ``w, h`` [px].
    """
    starts = np.asarray(starts, dtype=np.int64)
    px = np.asarray(px, dtype=np.float64)
    py = np.asarray(py, dtype=np.float64)
    nb = starts.shape[0]
    if nb == 0:
        e = np.zeros(0)
        return e, e, e, e, e
    counts = np.diff(np.append(starts, px.shape[0]))
    x0, x1 = np.minimum.reduceat(px, starts), np.maximum.reduceat(px, starts)
    y0, y1 = np.minimum.reduceat(py, starts), np.maximum.reduceat(py, starts)
    angle = np.zeros(nb)
    w, h = x1 - x0, y1 - y0
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    hard = (w > 0) & (h > 0)
    if hard.any():
        sel = np.nonzero(hard)[0]
        keep = np.repeat(hard, counts)
        sx, sy, sc = px[keep], py[keep], counts[sel]
        ss = np.cumsum(sc) - sc
        owner = np.repeat(np.arange(sel.shape[0]), sc)
        cand = COARSE_STEP * np.arange(4.0)[:, None] * np.ones(sel.shape[0])
        x0, x1, y0, y1 = _boxes(sx, sy, ss, owner, cand)
        area = (x1 - x0) * (y1 - y0)
        pick = np.argmin(area, axis=0)
        cols = np.arange(sel.shape[0])
        best_a, best_s = cand[pick, cols], area[pick, cols]
        step = COARSE_STEP
        offsets = np.array([-2.0, -1.0, 1.0, 2.0])[:, None]
        for _ in range(3):
            step /= 3.0
            cand = best_a + step * offsets
            x0, x1, y0, y1 = _boxes(sx, sy, ss, owner, cand)
            area = np.concatenate([best_s[None], (x1 - x0) * (y1 - y0)])
            pick = np.argmin(area, axis=0)  # first minimum: the current best wins ties
            moved = pick > 0
            best_a = np.where(moved, cand[np.maximum(pick - 1, 0), cols], best_a)
            best_s = area[pick, cols]
        x0, x1, y0, y1 = (v[0] for v in _boxes(sx, sy, ss, owner, best_a[None]))
        mx, my = (x0 + x1) / 2, (y0 + y1) / 2
        cb, sb = np.cos(-best_a), np.sin(-best_a)
        angle[sel], w[sel], h[sel] = best_a, x1 - x0, y1 - y0
        cx[sel], cy[sel] = mx * cb - my * sb, mx * sb + my * cb
    return -angle, cx + 0.5, cy + 0.5, w, h


def pack_blobs(batch: int, robots: int, slots: int, view: np.ndarray, size: np.ndarray,
               orientation: np.ndarray, x: np.ndarray, y: np.ndarray, width: np.ndarray,
               height: np.ndarray, colour: np.ndarray, source: np.ndarray,
               order_key: np.ndarray | None = None) -> BlobObservation:
    """Scatter per-blob arrays ``(M,)`` into a :class:`BlobObservation`, largest first.

    ``view`` is ``b * robots + n``. Ties in size keep ``order_key`` order (default: input
    order). Blobs past ``slots`` are dropped but counted in ``count``.
    """
    obs = BlobObservation.empty(batch, robots, slots)
    if view.shape[0] == 0:
        return obs
    secondary = np.arange(view.shape[0]) if order_key is None else order_key
    order = np.lexsort((secondary, -size, view))
    view_s = view[order]
    first = np.searchsorted(view_s, view_s, side="left")
    rank = np.arange(view_s.shape[0]) - first
    keep = rank < slots
    sel = order[keep]
    b, n = np.divmod(view_s[keep], robots)
    k = rank[keep]
    obs.valid[b, n, k] = True
    obs.size[b, n, k] = size[sel]
    obs.orientation[b, n, k] = orientation[sel]
    obs.x[b, n, k] = x[sel]
    obs.y[b, n, k] = y[sel]
    obs.width[b, n, k] = width[sel]
    obs.height[b, n, k] = height[sel]
    obs.colour[b, n, k] = colour[sel]
    obs.source[b, n, k] = source[sel]
    counts = np.bincount(view, minlength=batch * robots).reshape(batch, robots)
    obs.count[...] = counts
    return obs


def dominant_source(labels: np.ndarray, items: np.ndarray, weights: np.ndarray,
                    n_labels: int, n_disks: int, n_robots: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Name each blob by the object contributing most of its pixels.

    ``labels`` ``(M,)``: blob index in ``[0, n_labels)`` of each pixel (or run);
    ``items`` ``(M,)``: its object, disk ``d >= 0`` or robot ``-(k+1)``; ``weights``: pixel
    counts. Returns per blob the source code (ties: the lowest index, disks before robots)
    and whether any robot pixel is part of it. Both cameras use this rule.
    """
    n_items = n_disks + n_robots
    index = np.where(items >= 0, items, n_disks + (-items - 1))
    ok = (index >= 0) & (index < n_items)
    hist = np.bincount(labels[ok] * n_items + index[ok], weights=weights[ok],
                       minlength=n_labels * n_items).reshape(n_labels, n_items)
    best = np.argmax(hist, axis=1)
    source = np.where(best < n_disks, best, -(best - n_disks + 1)).astype(np.int32)
    has_robot = hist[:, n_disks:].sum(axis=1) > 0
    return source, has_robot


def detect(filtered: np.ndarray, threshold: float = BLOB_THRESHOLD
           ) -> tuple[np.ndarray, int, dict[str, np.ndarray]]:
    """V-REP's blob detection on one filtered image ``(H, W, 3)`` in [0, 1], rows from the bottom.

    Returns the label image (0 = background, blob ``m`` is ``m + 1``; labels follow the
    raster order of each blob's first pixel, as V-REP numbers them), the blob count, and per
    blob ``size`` (fraction of the image), ``orientation`` [rad], ``x``, ``y``, ``width``,
    ``height`` (fractions of the image) and ``colour`` (COLOUR_* at the read pixel).
    """
    height_px, width_px = filtered.shape[:2]
    mask = blob_mask(filtered, threshold)
    eight = np.ones((3, 3), dtype=bool)
    labels, count = ndimage.label(mask, structure=eight)
    if count == 0:
        return labels, 0, {}
    size = np.bincount(labels.ravel(), minlength=count + 1)[1:] / float(height_px * width_px)
    interior = ndimage.binary_erosion(mask, structure=eight, border_value=0)
    jj, ii = np.nonzero(mask & ~interior)
    lab = labels[jj, ii] - 1
    order = np.argsort(lab, kind="stable")
    starts = np.searchsorted(lab[order], np.arange(count))
    orient, cx, cy, w, h = rectangle_search(ii[order], jj[order], starts)
    pi = np.clip(np.trunc(cx), 0, width_px - 1).astype(np.int64)
    pj = np.clip(np.trunc(cy), 0, height_px - 1).astype(np.int64)
    return labels, count, dict(size=size, orientation=orient, x=cx / width_px,
                               y=cy / height_px, width=w / width_px, height=h / height_px,
                               colour=colour_code(filtered[pj, pi]))
