import numpy as np
import pytest

from swarmforage.sense.proximity import read_proximity, sensor_angles
from swarmforage.rng import TrialRandom
from swarmforage.scenario import ProximitySpec

SPEC = ProximitySpec()
R = 0.037


def read(poses, half=1.0, spec=SPEC):
    return read_proximity(np.asarray(poses, dtype=float)[None], spec, half, R)[0]


def test_nothing_in_range_reads_no_detection():
    out = read([[0.0, 0.0, 0.0]])[0]
    assert np.all(out == 0.05)


def test_wall_straight_ahead_seen_by_front_sensors():
    # Robot facing +x, front of the ring 0.02 m from the wall at x = 1.
    x = 1.0 - 0.035 - 0.02
    out = read([[x, 0.0, 0.0]])[0]
    # Sensors 3 and 4 point at +-15 deg: the wall's normal lies in their cone edge, so the
    # nearest point is straight along the normal from each sensor origin.
    ox = x + 0.035 * np.cos(np.deg2rad(15))
    assert out[2] == pytest.approx(1.0 - ox)
    assert out[3] == pytest.approx(1.0 - ox)
    # Sensor 2 at +45 deg: nearest direction in its cone is 30 deg off the normal.
    ox2 = x + 0.035 * np.cos(np.deg2rad(45))
    assert out[1] == pytest.approx((1.0 - ox2) / np.cos(np.deg2rad(30)))
    assert np.all(out[[0, 5, 6, 7]] == 0.05)


def test_robot_on_the_left_seen_by_sensor_1():
    gap = 0.01
    poses = [[0.0, 0.0, 0.0], [0.0, 2 * R + gap, 0.0]]
    out = read(poses)
    # Sensor 1 (+90 deg) sits at (0, 0.035); the other body's nearest point is at 2R + gap - R.
    assert out[0, 0] == pytest.approx(2 * R + gap - R - 0.035)
    assert out[1, 5] == pytest.approx(out[0, 0])  # symmetric: sensor 6 of the other robot
    assert np.all(out[0, 2:6] == 0.05)


def test_robot_seen_at_cone_edge():
    # Other robot at bearing 35 deg from sensor 3's origin direction (outside the cone
    # centre line but inside the cone via its edge).
    poses = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    out = read(poses)
    assert out[0, 2] < 0.05 and out[0, 3] < 0.05
    assert out[0, 2] == pytest.approx(out[0, 3])


def test_layouts():
    assert np.rad2deg(sensor_angles(SPEC)).round().tolist() == [90, 45, 15, -15, -45, -90,
                                                                 -145, 145]
    real = ProximitySpec(layout="epuck")
    assert np.rad2deg(sensor_angles(real)).round().tolist() == [90, 49, 17, -17, -49, -90,
                                                                -150, 150]


def test_noise_only_on_detections_and_seeded():
    spec = ProximitySpec(noise_std=0.002)
    poses = np.array([[[0.94, 0.0, 0.0]]] * 3)
    rng = TrialRandom(np.array([1, 2, 1]))
    out = read_proximity(poses, spec, 1.0, R, rng, step=3)
    assert np.all(out[..., [0, 5, 6, 7]] == 0.05)
    assert np.all(out[0] == out[2]) and not np.all(out[0] == out[1])
    assert np.all((out[..., 2:4] >= 0) & (out[..., 2:4] <= 0.04))


def test_noise_standard_deviation_is_the_configured_one():
    """Sensors 3 and 4 of 1,000 robots facing a wall read 0.0212 m plus noise (clipping at 0
    and 0.04 m is 9 standard deviations away), over 10 steps: 20,000 draws. Their sample
    standard deviation has a relative standard error of 1/sqrt(2 x 20,000) = 0.5 %, so a
    3 % band is 6 standard errors wide (seeded: the numbers are fixed anyway), and a
    noise twice or half as strong, or a variance taken for a standard deviation, is far
    outside it. The mean is 0 within 5 standard errors."""
    std = 0.002
    spec = ProximitySpec(noise_std=std)
    x = 1.0 - 0.035 - 0.02
    robots = 1000
    poses = np.tile([x, 0.0, 0.0], (robots, 1, 1))  # 1,000 trials of one robot
    exact = 1.0 - (x + 0.035 * np.cos(np.deg2rad(15)))
    rng = TrialRandom(np.arange(robots, dtype=np.uint64) + 7)
    draws = np.concatenate([read_proximity(poses, spec, 1.0, R, rng, step=k)[..., 2:4]
                            .ravel() - exact for k in range(10)])
    assert draws.size == 20_000 and abs(exact - 0.0212) < 0.0001
    assert np.std(draws, ddof=1) == pytest.approx(std, rel=0.03)
    assert abs(draws.mean()) < 5 * std / np.sqrt(draws.size)
    # steps and sensors draw independently (a repeated draw would correlate them)
    by_step = draws.reshape(10, -1)
    assert abs(np.corrcoef(by_step[0], by_step[1])[0, 1]) < 0.05


def test_a_crowd_on_cell_lists_reads_what_each_robot_reads_among_its_neighbours():
    """Over 64 robots the sensors pair robots through a cell list. A reading is a minimum
    over the walls and the robots in reach, so each robot of a crowd must read exactly
    what it reads in a small scene (paired densely) of itself and the robots within
    sensing reach of it: a neighbour the cell list missed would change a reading."""
    rng = np.random.default_rng(5)
    robots, half = 120, 0.6
    poses = np.concatenate([rng.uniform(-half, half, (1, robots, 2)),
                            rng.uniform(-np.pi, np.pi, (1, robots, 1))], axis=-1)
    crowd = read(poses[0], half=half)
    reach = SPEC.ring_radius + SPEC.range + R
    xy = poses[0, :, :2]
    for i in range(robots):
        close = np.hypot(*(xy - xy[i]).T) <= reach * (1 + 1e-9)
        keep = np.r_[i, np.nonzero(close & (np.arange(robots) != i))[0]]
        assert keep.size <= 64
        alone = read(poses[0, keep], half=half)[0]
        assert np.array_equal(crowd[i], alone), i
    assert (crowd < SPEC.range).sum() > 100
