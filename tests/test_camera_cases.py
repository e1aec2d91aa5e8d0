"""Hand-computed camera cases, run against both cameras (fast and reference).

Geometry used throughout: the viewing robot at the origin heading +x, so its camera is at
(0.034, 0, 0.028) looking along +x, image right = world -y. Focal length
F = 64 / tan(22.5 deg) = 154.5097 px. A floor point (disk plane z = 0.002) at forward
distance s from the camera projects to py = 64 - F * 0.026 / s pixels from the bottom.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmforage.sense.camera import (COLOUR_GREEN, COLOUR_RED, CameraScene, CameraSpec, FastCamera,
                                ReferenceCamera, make_camera)

RES = 128
F = 64 / math.tan(math.radians(22.5))
CAM_X = 0.034
DROP = 0.028 - 0.002


def scene(disks, collected=None, robots=()):
    """One trial: robot 0 at the origin heading +x, extra robots ``(x, y, heading)``."""
    disks = np.asarray(disks, dtype=float).reshape(1, -1, 2)
    poses = np.array([[[0.0, 0.0, 0.0], *robots]], dtype=float)
    if collected is None:
        collected = np.zeros(disks.shape[:2], dtype=bool)
    return CameraScene(poses=poses, disks_xy=disks, collected=np.asarray(collected).reshape(1, -1),
                       disk_radius=0.05, disk_height=0.002, robot_radius=0.037)


@pytest.fixture(params=["fast", "reference"])
def camera_model(request):
    return request.param


def blobs_of(obs, n=0):
    """Blobs of robot ``n`` as dicts, largest first."""
    out = []
    for k in np.nonzero(obs.valid[0, n])[0]:
        out.append({f: getattr(obs, f)[0, n, k] for f in
                    ("size", "orientation", "x", "y", "width", "height", "colour", "source")})
    return out


def test_disk_straight_ahead_hand_computed(camera_model):
    """Disk centre 0.30 m ahead of the camera.

    Its near and far edges (0.25 m, 0.35 m) project to py = 47.931 and 52.522, so it covers
    rows 48..52 (centres 48.5..52.5). Row j's floor line is at s = F*0.026/(64 - (j+0.5));
    the chord half-width there is sqrt(0.05^2 - (s-0.3)^2), i.e. F*that/s pixels either
    side of the image centre: rows 48..52 cover 34, 50, 52, 44 and 8 columns (row 50:
    columns 38..89). Hence size 188 px, width 51 px, height 4 px, and V-REP's position
    (bounding-box centre + 0.5): x = 64/128 = 0.5, y = ((48+52)/2 + 0.5)/128 = 50.5/128 --
    not the projected centre (py 50.61) nor the area centroid (py 50.19).
    """
    obs = make_camera(CameraSpec(model=camera_model)).observe(scene([[CAM_X + 0.3, 0.0]]))
    (blob,) = blobs_of(obs)
    assert blob["source"] == 0
    assert blob["x"] == pytest.approx(0.5, abs=1e-12)
    assert blob["y"] == pytest.approx(50.5 / RES, abs=1e-12)
    assert blob["height"] == pytest.approx(4 / RES, abs=1e-12)
    assert blob["width"] == pytest.approx(51 / RES, abs=1e-12)
    assert blob["size"] == pytest.approx(188 / RES ** 2, abs=1e-12)
    assert blob["orientation"] == 0.0
    assert blob["colour"] == COLOUR_GREEN
    # the formula the docstring uses, evaluated independently of the cameras
    rows = [j for j in range(RES) if 64 - F * DROP / 0.25 <= j + 0.5 <= 64 - F * DROP / 0.35]
    assert rows == [48, 49, 50, 51, 52]


def test_disk_to_the_right_appears_right_of_centre(camera_model):
    cam = make_camera(CameraSpec(model=camera_model))
    (blob,) = blobs_of(cam.observe(scene([[CAM_X + 0.4, -0.1]])))  # world -y = robot's right
    assert blob["x"] > 0.5
    (blob,) = blobs_of(cam.observe(scene([[CAM_X + 0.4, +0.1]])))
    assert blob["x"] < 0.5


def test_disk_behind_or_between_rows_is_not_seen(camera_model):
    """Behind the camera: nothing. Far away a disk is less than a pixel tall: at 0.9 m its
    vertical extent [59.27, 59.77] px contains the row centre 59.5 (seen, one row); at 1.0 m
    it is [59.77, 60.17] and at 2.0 m [61.94, 62.04]: no row centre, not seen."""
    cam = make_camera(CameraSpec(model=camera_model))
    assert not cam.observe(scene([[-0.3, 0.0]])).valid.any()
    near = blobs_of(cam.observe(scene([[CAM_X + 0.9, 0.0]])))
    assert len(near) == 1 and near[0]["height"] == 0.0 and near[0]["y"] == pytest.approx(59.5 / RES)
    assert not cam.observe(scene([[CAM_X + 1.0, 0.0]])).valid.any()
    assert not cam.observe(scene([[CAM_X + 2.0, 0.0]])).valid.any()


def test_collected_disk_reads_red_uncollected_green(camera_model):
    cam = make_camera(CameraSpec(model=camera_model))
    obs = cam.observe(scene([[CAM_X + 0.3, 0.15], [CAM_X + 0.3, -0.15]], collected=[True, False]))
    by_source = {b["source"]: b for b in blobs_of(obs)}
    assert by_source[0]["colour"] == COLOUR_RED
    assert by_source[1]["colour"] == COLOUR_GREEN


def test_disk_hidden_behind_robot_is_not_seen(camera_model):
    """A robot 0.15 m ahead spans +-14.3 deg; the disk 0.40 m ahead spans +-7.1 deg."""
    cam = make_camera(CameraSpec(model=camera_model, robot_appearance="invisible"))
    disk = [[CAM_X + 0.4, 0.0]]
    assert [b["source"] for b in blobs_of(cam.observe(scene(disk)))] == [0]
    hidden = cam.observe(scene(disk, robots=[(CAM_X + 0.15, 0.0, 0.0)]))
    assert not hidden.valid[0, 0].any()  # (the robot in front does see it)
    assert hidden.valid[0, 1].any()


def test_partly_hidden_disk_shrinks(camera_model):
    cam = make_camera(CameraSpec(model=camera_model, robot_appearance="invisible"))
    disk = [[CAM_X + 0.4, 0.0]]
    (full,) = blobs_of(cam.observe(scene(disk)))
    (part,) = blobs_of(cam.observe(scene(disk, robots=[(CAM_X + 0.15, 0.03, 0.0)])))
    assert part["source"] == 0
    assert 0 < part["size"] < 0.8 * full["size"]
    assert part["x"] > full["x"]  # the robot stands on the left, the right part remains


def side_on_neighbour():
    """A neighbour 0.25 m ahead, heading +y: its left wheel face looks at the camera."""
    return scene(np.zeros((0, 2)), robots=[(CAM_X + 0.25, 0.0, math.pi / 2)])


def test_other_robot_gives_red_blob_with_nonzero_orientation(camera_model):
    obs = make_camera(CameraSpec(model=camera_model)).observe(side_on_neighbour())
    blobs = blobs_of(obs)
    assert blobs and all(b["source"] == -2 for b in blobs)
    biggest = blobs[0]
    assert biggest["orientation"] != 0.0
    assert biggest["colour"] == COLOUR_RED
    assert abs(biggest["x"] - 0.5) < 0.1


def test_other_robot_invisible_and_green_appearances(camera_model):
    invisible = make_camera(CameraSpec(model=camera_model, robot_appearance="invisible"))
    assert not invisible.observe(side_on_neighbour()).valid[0, 0].any()
    green = make_camera(CameraSpec(model=camera_model, robot_appearance="green"))
    blobs = blobs_of(green.observe(side_on_neighbour()))
    assert blobs[0]["colour"] == COLOUR_GREEN and blobs[0]["orientation"] != 0.0


def test_robot_never_sees_itself(camera_model):
    cam = make_camera(CameraSpec(model=camera_model))
    assert not cam.observe(scene(np.zeros((0, 2)))).valid.any()


def test_paper_rule_zeroes_disks_only():
    """A near disk cut by the image's bottom edge is no longer an ellipse: V-REP's rectangle
    search gives it a non-zero orientation; the "paper" rule reports 0 for it but keeps
    robots' values. (Whole disk ellipses get 0 under both rules.)"""
    (whole,) = blobs_of(FastCamera(CameraSpec()).observe(scene([[CAM_X + 0.3, -0.1]])))
    assert whole["orientation"] == 0.0
    disk = [[CAM_X + 0.125, -0.025]]
    for cls in (FastCamera, ReferenceCamera):
        (vrep,) = blobs_of(cls(CameraSpec(orientation_rule="vrep")).observe(scene(disk)))
        (paper,) = blobs_of(cls(CameraSpec(orientation_rule="paper")).observe(scene(disk)))
        assert vrep["orientation"] != 0.0 and paper["orientation"] == 0.0
        robot = blobs_of(cls(CameraSpec(orientation_rule="paper")).observe(side_on_neighbour()))
        assert robot[0]["orientation"] != 0.0


def test_render_shows_the_disk_rows_and_filtered_colour():
    cam = ReferenceCamera(CameraSpec(model="reference"))
    sc = scene([[CAM_X + 0.3, 0.0]], collected=[True])
    raw = cam.render(sc, 0, 0)
    filtered = cam.filtered(sc, 0, 0)
    assert raw.shape == (RES, RES, 3) and raw.dtype == np.uint8
    red = (filtered[..., 0] == 255) & (filtered[..., 1] == 0)
    assert sorted(set(np.nonzero(red)[0])) == [48, 49, 50, 51, 52]  # rows from the bottom
    assert red.sum() == 188
    assert (filtered[~red] == 0).all()  # floor and background fail the filter


def test_make_camera_picks_the_model():
    assert isinstance(make_camera(CameraSpec(model="fast")), FastCamera)
    assert isinstance(make_camera(CameraSpec(model="reference")), ReferenceCamera)


def test_batch_views_are_independent():
    """The fast camera's batched result equals per-trial results (no cross-trial leaks)."""
    from swarmforage.sense.camera.scenes import random_scene
    sc = random_scene(21, batch=4)
    cam = FastCamera(CameraSpec(max_blobs=32))
    whole = cam.observe(sc)
    for b in range(4):
        one = CameraScene(poses=sc.poses[b:b + 1], disks_xy=sc.disks_xy[b:b + 1],
                          collected=sc.collected[b:b + 1], disk_radius=sc.disk_radius,
                          disk_height=sc.disk_height, robot_radius=sc.robot_radius)
        single = cam.observe(one)
        np.testing.assert_array_equal(whole.count[b], single.count[0])
        np.testing.assert_allclose(np.sort(whole.size[b], axis=-1), np.sort(single.size[0], axis=-1))
