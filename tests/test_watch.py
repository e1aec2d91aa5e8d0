"""The live view: a clear refusal without a display, and the window's logic driven on Agg."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.figure import Figure

from conftest import make_scenario
from swarmforage.engine import Simulation
from swarmforage.recording import RecordSpec
from swarmforage.viewer import live
from swarmforage.viewer.cli import watch
from swarmforage.viewer.frames import TrialFrames
from swarmforage.viewer.live import LiveSession

POSES = [(0.0, 0.0, 0.0), (-0.6, 0.5, -90.0)]
DISKS = [(0.3, 0.0), (0.6, 0.2), (-0.6, -0.4)]
SEED = 5


@pytest.fixture
def scenario():
    return make_scenario(POSES, DISKS, duration=2.0)


@pytest.fixture
def no_display(monkeypatch):
    monkeypatch.setattr(live.sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_watch_without_a_display_says_so_and_suggests_replay(no_display):
    result = CliRunner().invoke(watch, ["paper-1robot", "--round", "2"])
    assert result.exit_code == 1
    assert "no display" in result.output and "swarmforage replay" in result.output
    assert "Traceback" not in result.output


def test_watch_rejects_a_round_the_scenario_lacks(no_display):
    result = CliRunner().invoke(watch, ["paper-1robot", "--round", "9"])
    assert result.exit_code == 2 and "rounds 1..4" in result.output


def test_display_problem_names_the_missing_display(no_display):
    assert "DISPLAY" in live.display_problem()


def test_a_display_no_backend_can_reach_is_reported_too(monkeypatch):
    monkeypatch.setattr(live.sys, "platform", "linux")
    monkeypatch.setenv("DISPLAY", ":987")  # no X server there
    result = CliRunner().invoke(watch, ["paper-1robot"])
    assert result.exit_code == 1
    assert "no interactive matplotlib backend" in result.output
    assert "swarmforage replay" in result.output


def _recorded(scenario) -> TrialFrames:
    rec = Simulation(scenario, seeds=[SEED], record=RecordSpec()).run().recording
    return TrialFrames.from_recording(rec)


def test_stepping_draws_what_a_recording_of_the_same_seed_shows(scenario):
    recorded = _recorded(scenario)
    session = LiveSession(scenario, 1, SEED, figure=Figure())
    assert session.frame.time == 0.0
    for k in range(1, 6):
        session.handle_key("right")
        assert session.paused and session.frame.time == pytest.approx(recorded.times[k])
        np.testing.assert_array_equal(session.view.robot_centres(),
                                      recorded.poses[k, :, :2])
        np.testing.assert_array_equal(session.frame.state, recorded.state[k])
    session.tick(elapsed=10.0)  # paused: time stands still
    assert session.frame.time == pytest.approx(recorded.times[5])


def test_ticks_advance_by_wall_time_times_speed_until_the_end(scenario):
    recorded = _recorded(scenario)
    session = LiveSession(scenario, 1, SEED, figure=Figure())
    session.tick(elapsed=0.25)  # 5 steps of 50 ms at x1
    assert session.frame.time == pytest.approx(0.25)
    session.handle_key("+")
    assert session.speed == 2.0
    session.tick(elapsed=0.25)  # 10 more steps at x2
    assert session.frame.time == pytest.approx(0.75)
    np.testing.assert_array_equal(session.frame.collected, recorded.collected[15])
    session.tick(elapsed=100.0)
    assert session.finished and session.frame.time == pytest.approx(recorded.times[-1])
    np.testing.assert_array_equal(session.frame.curve_counts, recorded.counts)


def test_keys_pause_change_speed_toggle_sensors_and_pick_robots(scenario):
    session = LiveSession(scenario, 1, SEED, figure=Figure(), speed=1.0)
    session.handle_key(" ")
    assert session.paused
    session.handle_key(" ")
    assert not session.paused
    for _ in range(20):
        session.handle_key("-")
    assert session.speed == live.SPEEDS[0]
    session.handle_key("up")
    assert session.speed == live.SPEEDS[1]
    session.handle_key("s")
    assert not session.view.show_sensors and not session.view.wedges.get_visible()
    session.handle_key("n")
    assert session.view.selected == 1
    session.handle_key("n")
    assert session.view.selected == 0
    assert "paused" not in session.status.get_text()
