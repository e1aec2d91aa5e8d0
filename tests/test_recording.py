"""Recordings: round trip, what a viewer needs in meta, agreement with the simulation, size,
and the ``--record`` selection."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import make_scenario
from swarmforage import load_scenario
from swarmforage.engine import Simulation
from swarmforage.errors import ConfigError
from swarmforage.recording import Recording, RecordRequest, RecordSpec
from swarmforage.viewer.frames import Scene, TrialFrames

#: Two robots, one heading straight for a disk 0.3 m ahead: collections happen in seconds.
POSES = [(0.0, 0.0, 0.0), (-0.6, 0.5, -90.0)]
DISKS = [(0.3, 0.0), (0.6, 0.2), (-0.6, -0.4), (1.0, 1.0)]


def _scenario(duration: float = 4.0):
    return make_scenario(POSES, DISKS, duration=duration)


def test_save_load_round_trip(tmp_path):
    rec = Simulation(_scenario(), seeds=[3, 4], record=RecordSpec(every=2)).run().recording
    back = Recording.load(rec.save(tmp_path / "trial.npz"))
    assert back.meta == rec.meta
    for name in ("seeds", "times", "poses", "wheels", "state", "proximity", "disks_xy",
                 "collected_step"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
        assert getattr(back, name).dtype == getattr(rec, name).dtype
    assert back.blobs.keys() == rec.blobs.keys()
    for name, value in rec.blobs.items():
        np.testing.assert_array_equal(back.blobs[name], value)
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_meta_says_what_a_viewer_needs():
    sc = _scenario()
    rec = Simulation(sc, seeds=[3, 4], trial_ids=[5, 6],
                     record=RecordSpec(trials=(1,), every=3)).run().recording
    meta = rec.meta
    assert meta["trials"] == [6] and meta["every"] == 3
    assert meta["state_names"] == ["B", "F", "R", "A", "Ra"]
    assert meta["camera"]["view_angle_deg"] == sc.camera.view_angle_deg
    assert meta["camera"]["resolution"] == sc.camera.resolution
    assert meta["proximity"]["angles_deg"] == pytest.approx(
        [90, 45, 15, -15, -45, -90, -145, 145])
    scene = Scene.from_meta(meta, rec.disks_xy[0])
    assert scene.fov == pytest.approx(np.deg2rad(sc.camera.view_angle_deg))
    assert scene.ring_radius == sc.proximity.ring_radius
    np.testing.assert_array_equal(rec.times, np.arange(0, 80, 3) * sc.physics.dt)


def test_recorded_frames_are_the_states_the_simulation_went_through():
    sc = _scenario()
    rec = Simulation(sc, seeds=[3], record=RecordSpec()).run().recording
    sim = Simulation(sc, seeds=[3])
    poses, collected, states = [], [], []
    while sim.time < sc.run.duration - 1e-9:
        poses.append(sim.state.poses[0].copy())
        collected.append(sim.state.collected[0].copy())
        sim.step()
        states.append(sim.state.controller_state[0].copy())
    assert sim.state.collected.any(), "the test scenario should collect a disk"
    frames = TrialFrames.from_recording(rec)
    np.testing.assert_array_equal(frames.poses, np.stack(poses))
    np.testing.assert_array_equal(frames.state, np.stack(states))
    # A disk turns red in the state after the step that collected it, as the camera saw it.
    np.testing.assert_array_equal(frames.collected, np.stack(collected))
    np.testing.assert_array_equal(frames.counts, np.stack(collected).sum(axis=1))


def test_a_full_rate_120s_five_robot_recording_is_under_5_mb(tmp_path):
    sc = load_scenario("paper-5robots")
    result = Simulation(sc, 1, seeds=[11], record=RecordSpec(trials=(0,))).run()
    path = result.recording.save(tmp_path / "trial.npz")
    assert result.recording.times.size == 2400
    assert path.stat().st_size < 5_000_000


@pytest.mark.parametrize("text, trials", [
    ("all", None), ("first-per-round", {0}), ("0,3", {0, 3}), (" 1-3 , 7", {1, 2, 3, 7}),
])
def test_record_request_parses_the_cli_spelling(text, trials):
    request = RecordRequest.parse(text, every=2)
    assert request.every == 2
    assert request.trials == (None if trials is None else frozenset(trials))


@pytest.mark.parametrize("text", ["none", "None"])
def test_record_request_none_records_nothing(text):
    assert RecordRequest.parse(text) is None


@pytest.mark.parametrize("text, every", [("first", 1), ("1,x", 1), ("-2", 1), ("all", 0),
                                         ("", 1), ("3-1", 1)])
def test_record_request_rejects_what_it_cannot_read(text, every):
    with pytest.raises(ConfigError):
        RecordRequest.parse(text, every=every)


def test_record_request_gives_each_batch_its_own_spec():
    request = RecordRequest.parse("0,3")
    assert request.spec_for([0, 1, 2]) == RecordSpec(trials=(0,))
    assert request.spec_for(np.array([3, 4, 5])) == RecordSpec(trials=(0,))
    assert request.spec_for([1, 2]) is None
    assert RecordRequest.parse("all").spec_for([4, 5]) == RecordSpec(trials=(0, 1))
