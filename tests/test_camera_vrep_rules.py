"""V-REP's colour filter and blob rules (``camera.vrep_blob``) and the run-based version."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmforage.sense.camera import COLOUR_GREEN, COLOUR_NONE, COLOUR_RED
from swarmforage.sense.camera.runs import Runs, blobs_from_runs
from swarmforage.sense.camera.vrep_blob import (blob_mask, detect, keep_saturated, rectangle_search)


def search(points):
    pts = np.asarray(points, dtype=float)
    o, cx, cy, w, h = rectangle_search(pts[:, 0], pts[:, 1], np.array([0]))
    return o[0], cx[0], cy[0], w[0], h[0]


def test_single_pixel_and_runs_have_zero_orientation():
    assert search([(5, 7)]) == (0.0, 5.5, 7.5, 0.0, 0.0)
    o, cx, cy, w, h = search([(3, 2), (4, 2), (5, 2), (6, 2)])
    assert (o, cx, cy, w, h) == (0.0, 5.0, 2.5, 3.0, 0.0)


def test_axis_aligned_rectangle_box_between_pixel_indices():
    pts = [(i, j) for i in range(10, 15) for j in range(20, 23)]  # 5 x 3 pixels
    o, cx, cy, w, h = search(pts)
    assert o == 0.0 and (w, h) == (4.0, 2.0) and (cx, cy) == (12.5, 21.5)


def test_diagonal_pair_is_minus_45_degrees():
    o, *_ = search([(0, 0), (1, 1)])
    assert o == pytest.approx(-math.pi / 4, abs=1e-6)


def test_tilted_bar_orientation():
    """A bar at +30 deg: the search (angles 0..67.5 deg, then refinements) finds the box
    at 60 deg (bar rotated to vertical), reported as -60 deg; the rectangle's angle is
    only defined modulo 90 deg (-60 == +30 mod 90)."""
    ang = math.radians(30)
    pts = [(round(20 + t * math.cos(ang) - u * math.sin(ang)),
            round(20 + t * math.sin(ang) + u * math.cos(ang)))
           for t in np.linspace(0, 40, 200) for u in np.linspace(-2, 2, 20)]
    o, *_ = search(sorted(set(pts)))
    assert o == pytest.approx(ang - math.pi / 2, abs=math.radians(2))


def sequential_search(points):
    """V-REP's loop as written in simpleFilter.cpp: angles one by one, strict improvement."""
    best = [0.0, math.inf, 0.0, 0.0, 0.0, 0.0]

    def consider(a):
        xs = [x * math.cos(a) - y * math.sin(a) for x, y in points]
        ys = [x * math.sin(a) + y * math.cos(a) for x, y in points]
        area = (max(xs) - min(xs)) * (max(ys) - min(ys))
        if area < best[1]:
            c = ((max(xs) + min(xs)) / 2, (max(ys) + min(ys)) / 2)
            best[:] = [a, area, max(xs) - min(xs), max(ys) - min(ys),
                       c[0] * math.cos(-a) - c[1] * math.sin(-a),
                       c[0] * math.sin(-a) + c[1] * math.cos(-a)]

    step = 0.392699081
    for j in range(4):
        consider(step * j)
    for _ in range(3):
        step /= 3
        base = best[0]
        for j in (-2, -1, 1, 2):
            consider(base + step * j)
    return -best[0], best[4] + 0.5, best[5] + 0.5, best[2], best[3]


def test_batched_search_equals_sequential_loop():
    rng = np.random.default_rng(3)
    groups = []
    for _ in range(60):
        n = int(rng.integers(1, 12))
        centre = rng.integers(5, 100, size=2)
        groups.append([tuple(centre + rng.integers(-6, 7, size=2)) for _ in range(n)])
    pts = np.array([p for g in groups for p in g], dtype=float)
    starts = np.cumsum([0] + [len(g) for g in groups[:-1]])
    got = rectangle_search(pts[:, 0], pts[:, 1], starts)
    for b, g in enumerate(groups):
        want = sequential_search([(float(x), float(y)) for x, y in g])
        assert [v[b] for v in got] == pytest.approx(list(want), abs=1e-9)


def test_keep_saturated_filter():
    rgb = np.array([[1, 0, 0], [0, 1, 0], [0, 0.4, 0], [0.52, 0.94, 0.66], [1, 1, 1],
                    [0.5, 0.5, 0.5], [0, 0, 0], [1, 0.05, 0]])
    kept = keep_saturated(rgb).any(axis=-1)
    assert kept.tolist() == [True, True, True, False, False, False, False, True]


def test_intensity_threshold_ignores_colour():
    img = np.array([[[0, 0.29, 0], [0, 0.31, 0], [0.31, 0, 0]]])
    assert blob_mask(img).tolist() == [[False, True, True]]


def paint(shape, pixels):
    img = np.zeros(shape + (3,))
    for (j, i), rgb in pixels.items():
        img[j, i] = rgb
    return img


def test_eight_connected_and_colours_merge():
    red, green = (1.0, 0, 0), (0, 1.0, 0)
    img = paint((8, 8), {(1, 1): red, (2, 2): red, (2, 3): green, (6, 6): green})
    _, count, blobs = detect(img)
    assert count == 2  # diagonal touch links, red and green touching merge
    assert sorted((blobs["size"] * 64).tolist()) == [1.0, 3.0]


def test_centroid_colour_can_be_none_for_a_ring():
    img = np.zeros((20, 20, 3))
    for j in range(20):
        for i in range(20):
            if 5 <= math.hypot(i - 9.5, j - 9.5) <= 8:
                img[j, i] = (0, 1, 0)
    _, count, blobs = detect(img)
    assert count == 1 and blobs["colour"][0] == COLOUR_NONE
    img[9:11, 9:11] = (1, 0, 0)  # a red dot in the hole is read instead
    _, _, blobs = detect(img)
    colours = sorted(blobs["colour"].tolist())
    assert colours == sorted([COLOUR_RED, COLOUR_RED])


def image_runs(mask, view=0):
    rows, c0, c1 = [], [], []
    for j in range(mask.shape[0]):
        i = 0
        while i < mask.shape[1]:
            if mask[j, i]:
                k = i
                while k + 1 < mask.shape[1] and mask[j, k + 1]:
                    k += 1
                rows.append(j)
                c0.append(i)
                c1.append(k)
                i = k + 1
            else:
                i += 1
    n = len(rows)
    return (np.full(n, view), np.array(rows, dtype=np.int64), np.array(c0, dtype=np.int64),
            np.array(c1, dtype=np.int64))


@pytest.mark.parametrize("seed", range(4))
def test_runs_equal_image_blob_detection(seed):
    """Blob detection on runs gives exactly V-REP's numbers on random images."""
    rng = np.random.default_rng(seed)
    res = 32
    views = []
    for v in range(3):
        mask = rng.uniform(size=(res, res)) < 0.35
        mask[rng.uniform(size=(res, res)) < 0.5] = False
        views.append(mask)
    parts = [image_runs(m, v) for v, m in enumerate(views)]
    view, row, c0, c1 = (np.concatenate(x) for x in zip(*parts))
    runs = Runs(view=view, row=row, c0=c0, c1=c1, item=np.zeros_like(view),
                colour=np.full(view.shape, COLOUR_GREEN, dtype=np.int8))
    got = blobs_from_runs(runs, res, n_disks=1, n_robots=1)
    for v, mask in enumerate(views):
        img = np.where(mask[..., None], (0.0, 1.0, 0.0), 0.0)
        _, count, want = detect(img)
        mine = got.view == v
        assert mine.sum() == count
        key_w = np.lexsort((want["y"], want["x"], want["size"]))
        order_g = np.lexsort((got.cy[mine], got.cx[mine], got.size[mine]))
        np.testing.assert_allclose(got.size[mine][order_g] / res ** 2, want["size"][key_w])
        np.testing.assert_allclose(got.orientation[mine][order_g], want["orientation"][key_w],
                                   atol=1e-12)
        np.testing.assert_allclose(got.cx[mine][order_g] / res, want["x"][key_w], atol=1e-12)
        np.testing.assert_allclose(got.cy[mine][order_g] / res, want["y"][key_w], atol=1e-12)
        np.testing.assert_array_equal(got.colour[mine][order_g], want["colour"][key_w])
