"""Videos and the matplotlib picture: what is drawn is where the simulation was, and the
GIF and MP4 files have the frames and size asked for."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from conftest import make_scenario
from swarmforage.engine import Simulation
from swarmforage.recording import RecordSpec
from swarmforage.viewer.animate import animate
from swarmforage.viewer.cli import animate as animate_command
from swarmforage.viewer.frames import DISK_GREEN, DISK_RED, TrialFrames, sensor_rays
from swarmforage.viewer.mplview import ArenaView

POSES = [(0.0, 0.0, 0.0), (-0.6, 0.5, -90.0)]
DISKS = [(0.3, 0.0), (0.6, 0.2), (-0.6, -0.4)]
DPI = 40


@pytest.fixture(scope="module")
def frames():
    sc = make_scenario(POSES, DISKS, duration=3.0)
    recording = Simulation(sc, seeds=[8], record=RecordSpec()).run().recording
    return TrialFrames.from_recording(recording)


def test_the_picture_draws_robots_disks_and_rays_where_the_simulation_had_them(frames):
    view = ArenaView(frames.scene, t_end=3.0, robots=len(POSES))
    for k in (0, frames.n_frames // 2, frames.n_frames - 1):
        frame = frames.frame(k, trail_seconds=1.0)
        view.update(frame)
        np.testing.assert_array_equal(view.robot_centres(), frames.poses[k, :, :2])
        red = np.array([c[0] > 0.5 for c in view.disks.get_facecolor()])
        np.testing.assert_array_equal(red, frames.collected[k])
        rays, _ = sensor_rays(frames.poses[k], frames.proximity[k], frames.scene)
        np.testing.assert_allclose(np.array(view.rays.get_segments()), rays.reshape(-1, 2, 2))
        _, y = view.curve_line.get_data()
        np.testing.assert_array_equal(y, frames.counts[:k + 1])
    assert frames.collected[-1].any() and DISK_RED != DISK_GREEN


def test_video_frames_follow_simulated_time(frames):
    np.testing.assert_array_equal(frames.frame_indices(fps=10, speed=2, start=0, end=1),
                                  [0, 4, 8, 12, 16, 20])
    # the recording ends at 2.95 s; the last video frame on a 0.25 s grid shows 2.75 s
    assert frames.times[frames.frame_indices(fps=4, speed=1)][-1] == pytest.approx(2.75)
    with pytest.raises(ValueError):
        frames.frame_indices(fps=10, start=2, end=1)


def test_gif_has_the_frames_and_size_asked_for(frames, tmp_path):
    path = animate(frames, tmp_path / "t.gif", fps=5, speed=2, dpi=DPI, progress=False)
    expected = frames.frame_indices(fps=5, speed=2).size
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == expected
        assert gif.size == (round(9.6 * DPI), round(6.0 * DPI))
        assert gif.info["duration"] == 200


def test_mp4_has_the_frames_and_size_asked_for(frames, tmp_path):
    import imageio_ffmpeg
    path = animate(frames, tmp_path / "t.mp4", fps=5, speed=2, dpi=DPI, progress=False)
    expected = frames.frame_indices(fps=5, speed=2).size
    count, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert count == expected
    assert seconds == pytest.approx(expected / 5, abs=0.21)
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    reader.close()
    assert tuple(meta["size"]) == (round(9.6 * DPI), round(6.0 * DPI))


def test_animate_command_wants_a_video_suffix(frames, tmp_path):
    path = tmp_path / "t.npz"
    path.write_bytes(b"")  # the suffix is checked before the file is read
    result = CliRunner().invoke(animate_command, [str(path), "-o", str(tmp_path / "t.avi")])
    assert result.exit_code == 2 and ".mp4 or .gif" in result.output
