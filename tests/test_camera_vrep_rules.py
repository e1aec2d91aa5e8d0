"""V-REP's colour filter and blob rules (``camera.vrep_blob``) and the fast camera's run-based
version of them (``camera.fast.blobs``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmforage.sense.camera import COLOUR_GREEN, COLOUR_NONE, COLOUR_RED, CameraSpec, FastCamera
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


def image_runs(mask):
    """The runs of a boolean image: rows, first and last columns."""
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
    return rows, c0, c1


def kernel_blobs(views, res, slots):
    """The fast camera's blob stage (``fast.blobs.view_blobs``) on the runs of each image
    of ``views`` (one trial, a robot per image, every run one green disk's): the packed
    ``(floats (6, 1, V, slots), colour, source, valid, count)``."""
    from swarmforage.sense.camera.fast import blobs, driver
    cam = FastCamera(CameraSpec(resolution=res, max_blobs=slots)).kernel_inputs(0.05, 0.002,
                                                                                0.037)
    shape = (1, len(views), slots)
    out = (np.zeros((6, *shape)), np.zeros(shape, np.int8), np.zeros(shape, np.int32),
           np.zeros(shape, np.bool_), np.zeros(shape[:2], np.int32))
    for v, mask in enumerate(views):
        rows, c0, c1 = image_runs(mask)
        n = len(rows)
        bufs = driver.buffers(1, n, 1, 1, res, 1)
        ri = bufs[2]
        ri[:n, 0], ri[:n, 1], ri[:n, 2], ri[:n, 3], ri[:n, 4] = rows, c0, c1, 0, COLOUR_GREEN
        blobs.view_blobs(ri, n, cam.params[0], cam.angles, (1, 1, 0, 0), 0, v, out, bufs[7],
                         bufs[8], bufs[9], bufs[10])
    return out


@pytest.mark.parametrize("seed", range(4))
def test_runs_equal_image_blob_detection(seed):
    """The fast camera's blob detection on runs gives exactly V-REP's numbers on random
    images (V-REP's rules on the drawn image: ``vrep_blob.detect``)."""
    rng = np.random.default_rng(seed)
    res, slots = 32, 256
    views = []
    for v in range(3):
        mask = rng.uniform(size=(res, res)) < 0.35
        mask[rng.uniform(size=(res, res)) < 0.5] = False
        views.append(mask)
    floats, colour, source, valid, count = kernel_blobs(views, res, slots)
    for v, mask in enumerate(views):
        img = np.where(mask[..., None], (0.0, 1.0, 0.0), 0.0)
        _, n_blobs, want = detect(img)
        assert count[0, v] == n_blobs < slots
        mine = valid[0, v]
        assert mine.sum() == n_blobs and (source[0, v][mine] == 0).all()
        size, orient, x, y = (f[0, v][mine] for f in floats[:4])
        assert np.all(np.diff(size) <= 0)  # packed largest first
        key_w = np.lexsort((want["y"], want["x"], want["size"]))
        order_g = np.lexsort((y, x, size))
        np.testing.assert_allclose(size[order_g], want["size"][key_w])
        np.testing.assert_allclose(orient[order_g], want["orientation"][key_w], atol=1e-12)
        np.testing.assert_allclose(x[order_g], want["x"][key_w], atol=1e-12)
        np.testing.assert_allclose(y[order_g], want["y"][key_w], atol=1e-12)
        np.testing.assert_array_equal(colour[0, v][mine][order_g], want["colour"][key_w])
