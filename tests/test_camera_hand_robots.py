"""A neighbouring e-puck seen side-on, head-on and at 45 deg, worked out by hand.

Both cameras (the reference renderer and the fast, compiled camera) take the robot's
parts from ``camera.appearance``; those numbers are what is under test here, so this file
does not import them. It restates the documented e-puck from its dimensions and projects
it with its own few lines of ray casting, and for the faces that look straight at the
camera (an image-parallel plane projects without distortion) the docstrings give the
pixel rows and columns in closed form, asserted literally.

The e-puck (reference notes and ``docs``): body radius R = 0.037 m, height 0.05 m; wheel
diameter 0.041 m (its centre 0.0205 m above the floor); 8 ring LEDs every 45 deg at height
0.046 m and a front LED at 0.020 m, each a 3 mm square; on each wheel face a red bar 33 mm
x 5 mm (the white disc inside a 4 mm tyre) at 45 deg to the horizontal. Every part lies on
the body's tangent plane at its azimuth and is drawn only inside the body's outline.

Geometry: the viewing robot at the origin heading +x; camera at (0.034, 0, 0.028), 128 x
128 px, 45 deg, so F = 64 / tan(22.5 deg) = 154.51 px; image right = world -y, rows count
from the bottom. The neighbour's centre is D = 0.25 m ahead of the camera, so the tangent
plane facing the camera is at depth D - R = 0.213 m: there one metre is F / 0.213 =
725.4 px, a 3 mm LED covers +-1.088 px and a height z maps to py = 64 + 725.4 (z - 0.028).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from swarmforage.sense.camera import (COLOUR_RED, CameraScene, CameraSpec, FastCamera,
                                ReferenceCamera)

RES = 128
F = 64 / math.tan(math.radians(22.5))
CAMERA = np.array([0.034, 0.0, 0.028])
R = 0.037
D = 0.25
#: The documented parts: (robot-frame azimuth [deg], height [m], angle [deg],
#: half length [m], half width [m]); all centred on their tangent plane's touching line.
LED = 0.0015
RING = [(45.0 * k, 0.046, 0.0, LED, LED) for k in range(8)]
FRONT = [(0.0, 0.020, 0.0, LED, LED)]
BARS = [(side * 90.0, 0.0205, 45.0, 0.0165, 0.0025) for side in (+1, -1)]
PARTS = RING + FRONT + BARS


def neighbour_heading(facing_deg: float) -> float:
    """Heading [rad] of a neighbour at +x whose robot-frame azimuth ``facing_deg`` points
    at the camera (0: head-on, 90: its left side, 45: between the two)."""
    return math.pi - math.radians(facing_deg)


def pixel_rays() -> np.ndarray:
    """Direction through every pixel centre ``[row, column]``, unit depth along +x."""
    off = (np.arange(RES) + 0.5 - RES / 2) / F
    rays = np.zeros((RES, RES, 3))
    rays[..., 0] = 1.0
    rays[..., 1] = -off[None, :]
    rays[..., 2] = off[:, None]
    return rays


def part_pixels(centre, heading: float, part) -> np.ndarray:
    """Pixels showing one part of the neighbour at ``centre``: bool ``(RES, RES)``."""
    azimuth, height, angle, half_length, half_width = part
    a = heading + math.radians(azimuth)
    normal = np.array([math.cos(a), math.sin(a), 0.0])
    tangent = np.array([-math.sin(a), math.cos(a), 0.0])
    touch = np.array([centre[0] + R * normal[0], centre[1] + R * normal[1], 0.0])
    if (CAMERA - touch) @ normal <= 0:  # the camera is behind this tangent plane
        return np.zeros((RES, RES), dtype=bool)
    rays = pixel_rays()
    facing = rays @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((touch - CAMERA) @ normal) / facing
    hit = CAMERA + t[..., None] * rays
    s1 = (hit - touch) @ tangent
    s2 = hit[..., 2] - height
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    along, across = s1 * c + s2 * s, -s1 * s + s2 * c
    # inside the body's outline: the ray's closest approach to the axis is within R
    rel = CAMERA[:2] - np.asarray(centre)
    flat = rays[..., :2]
    t_near = -(flat @ rel) / (flat * flat).sum(-1)
    closest = rel + t_near[..., None] * flat
    outline = ((closest * closest).sum(-1) <= R * R) & (t_near > 0)
    return (facing < 0) & (np.abs(along) <= half_length) & (np.abs(across) <= half_width) & outline


def hand_scene(facing_deg: float) -> tuple[CameraScene, tuple[float, float], float]:
    centre = (CAMERA[0] + D, 0.0)
    heading = neighbour_heading(facing_deg)
    poses = np.array([[[0.0, 0.0, 0.0], [centre[0], centre[1], heading]]])
    scene = CameraScene(poses=poses, disks_xy=np.zeros((1, 0, 2)),
                        collected=np.zeros((1, 0), dtype=bool), disk_radius=0.05,
                        disk_height=0.002, robot_radius=R)
    return scene, centre, heading


def expected(facing_deg: float) -> dict[tuple, np.ndarray]:
    """The visible parts' pixels, keyed by part."""
    _, centre, heading = hand_scene(facing_deg)
    out = {}
    for part in PARTS:
        mask = part_pixels(centre, heading, part)
        if mask.any():
            out[part] = mask
    return out


def spans(mask: np.ndarray) -> tuple[list[int], list[int]]:
    rows, cols = np.nonzero(mask)
    return sorted(set(rows.tolist())), sorted(set(cols.tolist()))


def reference_red(scene: CameraScene) -> np.ndarray:
    filtered = ReferenceCamera(CameraSpec(model="reference")).filtered(scene, 0, 0)
    return (filtered[..., 0] == 255) & (filtered[..., 1] == 0) & (filtered[..., 2] == 0)


def fast_red(scene: CameraScene) -> np.ndarray:
    runs = FastCamera(CameraSpec()).runs(scene)
    mask = np.zeros((RES, RES), dtype=bool)
    for view, row, c0, c1, item, colour in zip(runs.view, runs.row, runs.c0, runs.c1,
                                               runs.item, runs.colour):
        if view == 0:
            assert item == -2 and colour == COLOUR_RED
            mask[row, c0:c1 + 1] = True
    return mask


def observe(path: str, scene: CameraScene):
    """Blobs of robot 0 by ``path``: the reference or the fast camera."""
    if path == "reference":
        return ReferenceCamera(CameraSpec(model="reference", max_blobs=32)).observe(scene)
    return FastCamera(CameraSpec(max_blobs=32)).observe(scene)


# ------------------------------------------------------------------ closed-form pixels
def test_side_on_pixels_in_closed_form():
    """Side-on (its left side faces the camera, tangent plane at depth 0.213 m).

    The left ring LED (azimuth 90) is centred on the optical axis: columns with centres in
    64 +- 1.088 are 63, 64; its height 0.046 m gives py = 64 + 725.4 x 0.018 = 77.06, rows
    with centres in [75.97, 78.15] are 76, 77. The left wheel bar is centred at py = 64 -
    725.4 x 0.0075 = 58.56 and, at 45 deg, reaches 725.4 x (0.0165 cos 45 + 0.0025 sin 45)
    = 9.74 px either way: columns with centres in [54.26, 73.74] (54..73) and rows in
    [48.82, 68.30] (49..67). The LEDs at azimuth 45 and 135 are on oblique planes (by
    ray casting: columns 45-46 and 81-82, rows 75-77); the front LED, the right wheel and
    the other LEDs face away."""
    parts = expected(90.0)
    assert set(parts) == {RING[1], RING[2], RING[3], BARS[0]}
    assert spans(parts[RING[2]]) == ([76, 77], [63, 64])
    assert spans(parts[BARS[0]]) == (list(range(49, 68)), list(range(54, 74)))
    assert spans(parts[RING[1]]) == ([75, 76, 77], [45, 46])
    assert spans(parts[RING[3]]) == ([75, 76, 77], [81, 82])


def test_head_on_pixels_in_closed_form():
    """Head-on (its front faces the camera). The front ring LED and the front LED are on
    the optical axis (columns 63, 64); the front LED's height 0.020 m gives py = 64 -
    725.4 x 0.008 = 58.20, rows with centres in [57.11, 59.29]: 57, 58; the ring LED rows
    76, 77 as side-on. The LEDs at +-45 deg are mirror images (columns 45-46 and 81-82).
    Both wheel faces are edge-on (their planes contain the line of sight's direction and
    the camera is behind them): no wheel bar, so no blob with non-zero orientation."""
    parts = expected(0.0)
    assert set(parts) == {RING[0], RING[1], RING[7], FRONT[0]}
    assert spans(parts[RING[0]]) == ([76, 77], [63, 64])
    assert spans(parts[FRONT[0]]) == ([57, 58], [63, 64])
    assert spans(parts[RING[1]])[1] == [81, 82] and spans(parts[RING[7]])[1] == [45, 46]


def test_45_degrees_pixels():
    """At 45 deg the LED at azimuth 45 faces the camera (rows 76-77, columns 63-64, as
    side-on); the left wheel's plane is turned 45 deg away, so its bar is foreshortened
    sideways: it lies right of the centre (image right = the neighbour's front here),
    between columns 76 and 86, and is still centred near py 58.6 in height."""
    parts = expected(45.0)
    assert set(parts) == {RING[0], RING[1], RING[2], FRONT[0], BARS[0]}
    assert spans(parts[RING[1]]) == ([76, 77], [63, 64])
    rows, cols = spans(parts[BARS[0]])
    assert (cols[0], cols[-1]) == (76, 86) and (rows[0], rows[-1]) == (49, 66)
    assert parts[BARS[0]].sum() < 0.6 * expected(90.0)[BARS[0]].sum()


# ------------------------------------------------------------------ the cameras
@pytest.mark.parametrize("facing", [90.0, 0.0, 45.0])
@pytest.mark.parametrize("draw", [reference_red, fast_red], ids=["reference", "fast"])
def test_cameras_paint_exactly_the_hand_computed_pixels(facing, draw):
    scene, _, _ = hand_scene(facing)
    want = np.zeros((RES, RES), dtype=bool)
    for mask in expected(facing).values():
        want |= mask
    got = draw(scene)
    assert np.array_equal(got, want), (f"missing {list(zip(*np.nonzero(want & ~got)))[:8]}, "
                                       f"extra {list(zip(*np.nonzero(got & ~want)))[:8]}")


def expected_blobs(facing: float) -> list[dict]:
    """Blobs of the hand-computed pixels (8-connected), largest first: pixel count, the
    bounding box of pixel indices (V-REP's extents) and its centre + 0.5 (its position)."""
    union = np.zeros((RES, RES), dtype=bool)
    for mask in expected(facing).values():
        union |= mask
    labels, count = ndimage.label(union, structure=np.ones((3, 3)))
    out = []
    for k in range(1, count + 1):
        rows, cols = np.nonzero(labels == k)
        out.append({"pixels": rows.size, "x": (cols.min() + cols.max()) / 2 + 0.5,
                    "y": (rows.min() + rows.max()) / 2 + 0.5,
                    "width": cols.max() - cols.min(), "height": rows.max() - rows.min()})
    return sorted(out, key=lambda b: -b["pixels"])


@pytest.mark.parametrize("facing", [90.0, 0.0, 45.0])
@pytest.mark.parametrize("path", ["reference", "fast"])
def test_blobs_match_the_hand_computed_parts(facing, path):
    """Both cameras report one red blob per visible part with the hand-computed
    pixel count; the LEDs are axis-aligned (orientation 0, box = pixel extents); the
    side-on wheel bar reports V-REP's -45 deg (the bar's 45 deg, sign flipped) within the
    search's finest step, is centred on the projected wheel centre (64, 58.56) and is as
    long and wide as the bar: 725.4 x 0.033 = 23.9 px by 725.4 x 0.005 = 3.6 px."""
    obs = observe(path, hand_scene(facing)[0])
    valid = np.nonzero(obs.valid[0, 0])[0]
    want = expected_blobs(facing)
    assert len(valid) == len(want) == obs.count[0, 0]
    got = sorted(valid, key=lambda k: (-obs.size[0, 0, k], obs.x[0, 0, k]))
    bars = 0
    for k, blob in zip(got, sorted(want, key=lambda b: (-b["pixels"], b["x"]))):
        assert obs.source[0, 0, k] == -2 and obs.colour[0, 0, k] == COLOUR_RED
        assert obs.size[0, 0, k] * RES ** 2 == pytest.approx(blob["pixels"], abs=1e-9)
        if blob["pixels"] > 10:  # a wheel bar
            bars += 1
            assert obs.orientation[0, 0, k] != 0.0
            if facing == 90.0:
                assert obs.orientation[0, 0, k] == pytest.approx(-math.pi / 4,
                                                                 abs=math.radians(0.9))
                assert obs.x[0, 0, k] * RES == pytest.approx(64.0, abs=0.5)
                assert obs.y[0, 0, k] * RES == pytest.approx(58.56, abs=0.5)
                assert obs.height[0, 0, k] * RES == pytest.approx(23.9, abs=1.5)
                assert obs.width[0, 0, k] * RES == pytest.approx(3.6, abs=1.0)
        else:  # an LED
            assert obs.orientation[0, 0, k] == 0.0
            for field in ("x", "y", "width", "height"):
                assert getattr(obs, field)[0, 0, k] * RES == pytest.approx(blob[field], abs=1e-9)
    assert bars == (0 if facing == 0.0 else 1)
