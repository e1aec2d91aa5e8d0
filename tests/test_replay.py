"""The HTML replay: its embedded data equals the simulation, it is self-contained, the CLI
writes it, and a real headless Chromium plays it."""

from __future__ import annotations

import base64
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import make_scenario
from swarmforage.engine import Simulation
from swarmforage.recording import RecordSpec
from swarmforage.viewer.cli import replay
from swarmforage.viewer.frames import TrialFrames, camera_wedges, sensor_rays
from swarmforage.viewer.html import Replay, payload

#: Browsers .ci/install-browser accepts on PATH, in its order; none: Playwright's own.
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")
CHROMIUM_ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
POSES = [(0.0, 0.0, 0.0), (-0.6, 0.5, -90.0), (0.7, -0.7, 135.0)]
DISKS = [(0.3, 0.0), (0.6, 0.2), (-0.6, -0.4), (1.0, 1.0), (0.2, -0.5)]


@pytest.fixture(scope="module")
def recording():
    sc = make_scenario(POSES, DISKS, duration=4.0)
    return Simulation(sc, seeds=[21], record=RecordSpec()).run().recording


@pytest.fixture(scope="module")
def frames(recording):
    return TrialFrames.from_recording(recording)


def _decode(text: str, dtype: str, shape) -> np.ndarray:
    return np.frombuffer(base64.b64decode(text), dtype=dtype).reshape(shape)


def test_page_data_are_the_simulated_poses_counts_and_blobs(recording, frames):
    data = payload(frames)["frames"]
    t, n = data["count"], data["robots"]
    np.testing.assert_allclose(_decode(data["poses"], "<f4", (t, n, 3)), recording.poses[0],
                               atol=1e-6)
    np.testing.assert_array_equal(_decode(data["times"], "<f8", (t,)), recording.times)
    np.testing.assert_array_equal(_decode(data["state"], "u1", (t, n)), recording.state[0])
    np.testing.assert_array_equal(_decode(data["counts"], "<u2", (t,)), frames.counts)
    assert frames.counts[-1] > 0
    offsets = _decode(data["blobs"]["offsets"], "<i4", (t * n + 1,))
    np.testing.assert_array_equal(np.diff(offsets),
                                  recording.blobs["valid"][0].sum(-1).reshape(-1))
    boxes = _decode(data["blobs"]["boxes"], "<f4", (-1, 4))
    valid = recording.blobs["valid"][0]
    np.testing.assert_array_equal(boxes[:, 0], recording.blobs["x"][0][valid])


def test_page_is_self_contained_and_shows_in_jupyter(frames):
    page = Replay(frames)
    assert not re.search(r"https?://|<link|<script[^>]+src=|@import", page.html)
    assert "</script>" not in page.html.split("const DATA = ", 1)[1].split(";\n", 1)[0]
    inline = page._repr_html_()
    assert inline.startswith("<iframe srcdoc=\"") and "&lt;canvas" in inline
    assert '"' not in inline.split('srcdoc="', 1)[1].split('" style=', 1)[0]


def test_replay_command_writes_the_page(recording, tmp_path):
    path = recording.save(tmp_path / "trial.npz")
    result = CliRunner().invoke(replay, [str(path), "-o", str(tmp_path / "t.html"),
                                         "--every", "2"])
    assert result.exit_code == 0, result.output
    text = (tmp_path / "t.html").read_text()
    data = json.loads(text.split("const DATA = ", 1)[1].split(";\n", 1)[0])
    assert data["frames"]["count"] == (recording.times.size + 1) // 2


def test_replay_command_says_what_is_wrong_with_a_bad_file(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not a recording")
    result = CliRunner().invoke(replay, [str(bad)])
    assert result.exit_code == 2
    assert "is not a recording" in result.output and "Traceback" not in result.output


def _installed_chromium() -> str | None:
    """The Chrome/Chromium .ci/install-browser found on PATH, or None."""
    return next(filter(None, map(shutil.which, BROWSERS)), None)


def _browser_or_skip():
    """Playwright and a Chromium for it (installed, or Playwright's own), as
    ``(sync_playwright, executable_path)``, or a skip with the reason; in CI neither may be
    missing."""
    executable = _installed_chromium()
    missing = []
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing.append("playwright (pip install -e '.[test]')")
        sync_playwright = None
    if sync_playwright is not None and executable is None:
        with sync_playwright() as p:
            if not Path(p.chromium.executable_path).exists():
                missing.append("a Chromium (bash .ci/install-browser)")
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the browser test; missing {', '.join(missing)}: "
                        "run .ci/install-browser")
        pytest.skip(f"no headless browser here: missing {', '.join(missing)}")
    return sync_playwright, executable


def test_replay_plays_in_a_real_browser(frames, tmp_path):
    sync_playwright, executable = _browser_or_skip()
    html_path = Replay(frames).save(tmp_path / "trial.html")
    url = html_path.resolve().as_uri()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 860})
            errors, requests = [], []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(url)
            state = page.evaluate("window.replayState")
            assert state["frame"] == 0 and state["robotsDrawn"] == len(POSES)
            assert state["frames"] == frames.n_frames

            page.evaluate("window.replay.setSpeed(16); window.replay.play()")
            page.wait_for_function("window.replayState.time >= 2", timeout=20_000)
            page.evaluate("window.replay.pause()")
            state = page.evaluate("window.replayState")
            k = state["frame"]
            assert state["time"] == pytest.approx(frames.times[k])
            assert state["collected"] == frames.counts[k]
            assert page.inner_text("#collected") == str(frames.counts[k])
            assert page.get_attribute("body", "data-robots-drawn") == str(len(POSES))

            page.evaluate("window.replay.select(1)")
            state = page.evaluate("window.replayState")
            assert state["selected"] == 1
            assert state["blobsDrawn"] == frames.blobs["valid"][k, 1].sum()
            poses = frames.poses[k]
            np.testing.assert_allclose(state["robots"], poses, atol=1e-5)
            rays, _ = sensor_rays(poses, frames.proximity[k], frames.scene)
            np.testing.assert_allclose(np.array(state["rays"]).reshape(rays.shape[:2] + (4,)),
                                       rays.reshape(rays.shape[:2] + (4,)), atol=1e-5)
            np.testing.assert_allclose(state["wedges"], camera_wedges(poses, frames.scene),
                                       atol=1e-5)

            page.evaluate(f"window.replay.seek({frames.n_frames - 1})")
            assert page.evaluate("window.replayState.collected") == frames.counts[-1]
            shot = page.screenshot(path=str(tmp_path / "replay.png"))
        finally:
            browser.close()
    assert errors == []
    assert requests == [url]
    assert shot[:8] == b"\x89PNG\r\n\x1a\n" and len(shot) > 20_000
