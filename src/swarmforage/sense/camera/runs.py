"""Blob detection on run-length images: V-REP's blob rules without drawing any pixel.

The fast camera describes every view's filtered image as *runs*: horizontal stretches of
pixels ``[c0, c1]`` in one row, each painted by one object. This module finds the blobs
(8-connected components, like V-REP: two runs touch when they are in the same row and
adjacent, or in neighbouring rows and overlap once widened by one column) for all views at
once with ``scipy.sparse.csgraph.connected_components``, and computes V-REP's per-blob
numbers: size (pixel count), orientation / position / box from ``rectangle_search`` over
the runs' end pixels (same convex hull as V-REP's boundary pixels, hence the same result),
the colour of the pixel at the reported position, and the dominant source.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .spec import COLOUR_NONE
from .vrep_blob import centroid_pixel, dominant_source, rectangle_search


@dataclass
class Runs:
    """Painted runs, ``R`` of them, arrays ``(R,)``: view, row, first/last column, source
    code of the object and its COLOUR_*."""

    view: np.ndarray
    row: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    item: np.ndarray
    colour: np.ndarray


@dataclass
class Blobs:
    """Per-blob results, arrays ``(M,)``; pixel units for ``cx, cy, w, h``, ``size`` in px."""

    view: np.ndarray
    size: np.ndarray
    orientation: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    w: np.ndarray
    h: np.ndarray
    colour: np.ndarray
    source: np.ndarray
    has_robot: np.ndarray


def _keys(view: np.ndarray, row: np.ndarray, col: np.ndarray, res: int) -> np.ndarray:
    return (view.astype(np.int64) * (res + 2) + (row + 1)) * (res + 2) + (col + 1)


def blobs_from_runs(runs: Runs, res: int, n_disks: int, n_robots: int) -> Blobs:
    """All blobs of all views described by ``runs`` (any order, non-empty runs)."""
    key = _keys(runs.view, runs.row, runs.c0, res)
    order = np.argsort(key, kind="stable")
    key = key[order]
    view, row, c0, c1 = runs.view[order], runs.row[order], runs.c0[order], runs.c1[order]
    item, colour = runs.item[order], runs.colour[order]
    count = key.shape[0]
    if count == 0:
        e = np.zeros(0)
        return Blobs(e.astype(np.int64), e, e, e, e, e, e, e.astype(np.int8),
                     e.astype(np.int32), e.astype(bool))
    # same row: a run touches the furthest-reaching run before it in its row
    line = view.astype(np.int64) * (res + 2) + row
    group = np.cumsum(np.r_[0, line[1:] != line[:-1]])
    reach = np.maximum.accumulate(c1 + group * (res + 4)) - group * (res + 4)
    same = (line[1:] == line[:-1]) & (c0[1:] <= reach[:-1] + 1)
    a_same = np.nonzero(same)[0]
    # the row below: runs whose first column is <= c1 + 1, filtered by last column >= c0 - 1
    lo = np.searchsorted(key, _keys(view, row - 1, np.full(count, -1), res), side="left")
    hi = np.searchsorted(key, _keys(view, row - 1, c1 + 1, res), side="right")
    n_pairs = np.maximum(hi - lo, 0)
    upper = np.repeat(np.arange(count), n_pairs)
    lower = lo[upper] + (np.arange(upper.shape[0]) - (np.cumsum(n_pairs) - n_pairs)[upper])
    touch = c1[lower] >= c0[upper] - 1
    src = np.concatenate([a_same, upper[touch]])
    dst = np.concatenate([a_same + 1, lower[touch]])
    graph = coo_matrix((np.ones(src.shape[0], dtype=np.int8), (src, dst)), shape=(count, count))
    n_blobs, label = connected_components(graph, directed=False)
    length = (c1 - c0 + 1).astype(np.float64)
    size = np.bincount(label, weights=length, minlength=n_blobs)
    blob_view = np.zeros(n_blobs, dtype=np.int64)
    blob_view[label] = view
    # rectangle search over the runs' end pixels
    pts_label = np.concatenate([label, label])
    pts_x = np.concatenate([c0, c1])
    pts_y = np.concatenate([row, row])
    p_order = np.argsort(pts_label, kind="stable")
    starts = np.searchsorted(pts_label[p_order], np.arange(n_blobs))
    orient, cx, cy, w, h = rectangle_search(pts_x[p_order], pts_y[p_order], starts)
    # colour of the pixel the script reads
    pi, pj = centroid_pixel(cx, cy, res)
    pos = np.searchsorted(key, _keys(blob_view, pj, pi, res), side="right") - 1
    pos_c = np.clip(pos, 0, count - 1)
    hit = ((pos >= 0) & (view[pos_c] == blob_view) & (row[pos_c] == pj) & (c1[pos_c] >= pi))
    blob_colour = np.where(hit, colour[pos_c], COLOUR_NONE).astype(np.int8)
    source, has_robot = dominant_source(label, item, length, n_blobs, n_disks, n_robots)
    return Blobs(view=blob_view, size=size, orientation=orient, cx=cx, cy=cy, w=w, h=h,
                 colour=blob_colour, source=source, has_robot=has_robot)
