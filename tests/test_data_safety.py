"""Results-folder safety: nothing a run did not write is deleted, saved batches are verified
before they are trusted, damaged folders are one-line errors, and what a run simulated is
saved (or said not to be) however it ends."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmforage import experiment, metrics
from swarmforage.cli import main
from swarmforage.experiment import run_experiment
from swarmforage.task.metrics import aggregated_robots
from swarmforage.recording import RecordRequest
from swarmforage.scenario import scenario_from_dict
from swarmforage.storage import (MANIFEST, TABLES, ResultsDir, ResultsDirError,
                                 load_results, write_json, write_parquet, write_text)

#: Two one-trial rounds of two robots, half a second each: the smallest run with batches.
TINY = {"name": "tiny", "arena": {"side": 1.2},
        "disks": {"count": 30, "seed": 3, "radius": 0.03},
        "robots": {"count": 2, "random_rounds": 2, "seed": 5},
        "run": {"duration": 0.5, "trials": 2, "seed": 7}}
TINY_TOML = """\
name = "tiny"
[arena]
side = 1.2
[disks]
count = 30
seed = 3
radius = 0.03
[robots]
count = 2
random_rounds = 2
seed = 5
[run]
duration = 0.5
trials = 2
seed = 7
"""


def _run(out: Path, **options):
    return run_experiment(scenario_from_dict(TINY), out, **{"workers": 1, "figures": False,
                                                           **options})


def _manifest() -> dict:
    return {"status": "running", "started": "t0", "plan": {"seed": 1, "scenarios": [
        {"name": "a", "run": {"trials": 2}}]}}


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _one_line_error(result, status: int = 2) -> None:
    assert result.exit_code == status, result.output
    assert result.stderr.startswith("error: ") and result.stderr.count("\n") == 1, \
        result.stderr


@pytest.fixture(scope="module")
def complete(tmp_path_factory) -> Path:
    """A complete run of TINY (copy it before changing it)."""
    return _run(tmp_path_factory.mktemp("complete") / "run").path


def _copy(folder: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(folder, tmp_path / "copy"))


def _same_tables(a: Path, b: Path) -> None:
    for table in ("trials", "counts"):
        pd.testing.assert_frame_equal(pd.read_parquet(a / f"{table}.parquet"),
                                      pd.read_parquet(b / f"{table}.parquet"), check_exact=True)


# -- 1. only our own temporary files are cleaned up ------------------------------------------
def test_resume_keeps_hidden_files_that_are_not_ours(tmp_path):
    ResultsDir.create(tmp_path, _manifest())
    mine = [tmp_path / ".gitignore", tmp_path / "notes" / ".mynotes",
            tmp_path / ".git" / "HEAD"]
    for path in mine:
        path.parent.mkdir(exist_ok=True)
        path.write_text("mine")
    stale = tmp_path / "batches" / ".b.trials.parquet.swarmforage-tmp-00112233aabb"
    stale.parent.mkdir()
    stale.write_text("half")
    ResultsDir.create(tmp_path, _manifest(), resume=True)
    assert all(p.read_text() == "mine" for p in mine)
    assert not stale.exists()


# -- 2. --overwrite deletes only what a run of ours wrote ------------------------------------
def test_overwrite_refuses_a_folder_whose_manifest_is_not_ours(tmp_path):
    (tmp_path / MANIFEST).write_text('{"name": "my web app", "icons": []}')
    (tmp_path / "index.html").write_text("<html>")
    with pytest.raises(ResultsDirError, match="not a swarmforage manifest"):
        ResultsDir.create(tmp_path, _manifest(), overwrite=True)
    result = invoke("run", "paper-1robot", "--out", tmp_path, "--overwrite")
    _one_line_error(result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", MANIFEST]


def test_overwrite_removes_only_the_names_a_run_writes(tmp_path):
    folder = ResultsDir.create(tmp_path, _manifest())
    frame = pd.DataFrame({"x": [1]})
    folder.write_batch("b", dict.fromkeys(TABLES, frame))
    write_parquet(tmp_path / "trials.parquet", frame)
    write_text(tmp_path / "summary.md", "# results")
    user = [tmp_path / "notes.txt", tmp_path / "figures" / "mine.txt",
            tmp_path / "batches" / "README"]
    for path in user:
        path.parent.mkdir(exist_ok=True)
        path.write_text("mine")
    again = ResultsDir.create(tmp_path, _manifest(), overwrite=True)
    assert not again.has_batch("b")
    assert all(p.read_text() == "mine" for p in user)
    left = {p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file()}
    assert left == {"notes.txt", "figures/mine.txt", "batches/README", MANIFEST}


# -- 3. saved batches are verified before a resume trusts them -------------------------------
def _batch(folder: Path, round_number: int, table: str = "trials") -> Path:
    return folder / "batches" / f"tiny-r{round_number}-t0-1.{table}.parquet"


@pytest.mark.parametrize("damage", ["copied from another round", "copied with its record",
                                    "truncated", "empty"])
def test_resume_simulates_again_a_batch_that_does_not_verify(complete, tmp_path, capfd,
                                                             damage):
    out = _copy(complete, tmp_path)
    target = _batch(out, 2)
    if damage.startswith("copied"):
        shutil.copyfile(_batch(out, 1), target)
    if damage == "copied with its record":
        shutil.copyfile(_batch(out, 1, "counts"), _batch(out, 2, "counts"))
        shutil.copyfile(out / "batches" / "tiny-r1-t0-1.json",
                        out / "batches" / "tiny-r2-t0-1.json")
    elif damage == "truncated":
        target.write_bytes(target.read_bytes()[:200])
    elif damage == "empty":
        target.write_bytes(b"")
    _run(out, resume=True)
    said = capfd.readouterr().err
    assert "tiny-r2-t0-1" in said and "simulating it again" in said, said
    assert "tiny-r1-t0-1" not in said
    _same_tables(out, complete)
    trials = pd.read_parquet(out / "trials.parquet")
    assert sorted(zip(trials["round"], trials["trial"])) == [(1, 0), (1, 1), (2, 0), (2, 1)]


def test_a_failed_resume_leaves_a_complete_run_complete(complete, tmp_path, monkeypatch):
    out = _copy(complete, tmp_path)
    _batch(out, 1).write_bytes(b"")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "simulate_group", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _run(out, resume=True)
    assert json.loads((out / MANIFEST).read_text())["status"] == "complete"
    pd.testing.assert_frame_equal(load_results(out).trials, load_results(complete).trials)


# -- 4. metrics scale, and a failing metric keeps what was simulated ------------------------
def _brute_force(xy: np.ndarray, radius: float, gap: float, min_group: int) -> int:
    """One trial by a flood fill over the all-pairs test, the definition written plainly."""
    n = len(xy)
    near = np.linalg.norm(xy[:, None] - xy[None], axis=-1) - 2 * radius <= gap
    seen, total = np.zeros(n, bool), 0
    for start in range(n):
        if seen[start]:
            continue
        group, todo = [start], [start]
        seen[start] = True
        while todo:
            i = todo.pop()
            for j in np.flatnonzero(near[i] & ~seen):
                seen[j] = True
                group.append(j)
                todo.append(j)
        total += len(group) if len(group) >= min_group else 0
    return total


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 3), st.integers(1, 300),
       st.one_of(st.floats(0.0, 0.3), st.just(0.05)), st.integers(2, 6), st.booleans(),
       st.integers(0, 2**31))
def test_aggregation_matches_the_all_pairs_definition(batch, n, gap, min_group, on_grid,
                                                      seed):
    xy = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(batch, n, 3))
    if on_grid:  # many pairs at (or a rounding away from) the largest distance that counts
        xy = np.round(xy / 0.124) * 0.124
    expected = [_brute_force(xy[b, :, :2], 0.037, gap, min_group) for b in range(batch)]
    assert aggregated_robots(xy, 0.037, gap, min_group).tolist() == expected


def test_aggregation_memory_grows_with_the_robots_not_their_square():
    n = 5000  # all pairs: 5000^2 distances are 200 MB, the differences 400 MB
    xy = np.random.default_rng(1).uniform(0.0, 20.0, size=(1, n, 3))
    tracemalloc.start()
    try:
        aggregated = aggregated_robots(xy, 0.037, 0.05, 2)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20, peak
    assert 0 < aggregated[0] < n


def test_a_failing_metric_keeps_the_simulated_result(tmp_path, monkeypatch):
    def fails(*args):
        raise MemoryError("no room")

    monkeypatch.setattr(metrics, "batch_tables", fails)
    with pytest.raises(experiment.MetricFailed, match="no room.*kept in") as err:
        _run(tmp_path / "run")
    kept = Path(str(err.value).split("kept in ")[1].split(",")[0])
    with np.load(kept) as saved:
        assert len(saved["seeds"]) == 2 and saved["final_poses"].shape == (2, 2, 3)
        assert json.loads(str(saved["meta"]))["scenario"] == "tiny"


# -- 5. Ctrl-C says what was saved -----------------------------------------------------------
@pytest.mark.parametrize("finished, said", [(0, "nothing was saved"),
                                            (1, "1 of 2 batches are saved")])
def test_an_interrupted_run_says_what_was_saved(tmp_path, monkeypatch, finished, said):
    scenario = tmp_path / "tiny.toml"
    scenario.write_text(TINY_TOML)
    real, calls = experiment.simulate_group, []

    def interrupt_after(group, progress=None):
        calls.append(group)
        if len(calls) > finished:
            raise KeyboardInterrupt
        return real(group, progress)

    monkeypatch.setattr(experiment, "group_batches", lambda batches, workers: [
        (b,) for b in batches])
    monkeypatch.setattr(experiment, "simulate_group", interrupt_after)
    result = invoke("run", scenario, "--out", tmp_path / "run", "--workers", "1")
    assert result.exit_code == 130 and said in result.stderr, result.stderr
    assert len(list((tmp_path / "run" / "batches").glob("*.json"))) == finished


# -- 6. damaged folders are one-line errors --------------------------------------------------
DAMAGED_MANIFESTS = {"garbage": "\x00\x01 not json", "list-shaped": "[1, 2, 3]",
                     "half-written": '{"format": "swarmforage-results", "plan": {"sc',
                     "plan-less": None}


@pytest.mark.parametrize("damage", sorted(DAMAGED_MANIFESTS))
def test_a_damaged_manifest_is_a_one_line_error(complete, tmp_path, damage):
    out = _copy(complete, tmp_path)
    text = DAMAGED_MANIFESTS[damage]
    if text is None:
        manifest = json.loads((out / MANIFEST).read_text())
        del manifest["plan"]
        text = json.dumps(manifest)
    (out / MANIFEST).write_text(text)
    _one_line_error(invoke("report", out))
    _one_line_error(invoke("rerun", out, "--out", tmp_path / "again"))
    _one_line_error(invoke("run", "paper-1robot", "--out", out, "--resume"))
    assert not (tmp_path / "again").exists()


def test_a_truncated_table_is_a_one_line_error(complete, tmp_path):
    out = _copy(complete, tmp_path)
    table = out / "trials.parquet"
    table.write_bytes(table.read_bytes()[:100])
    result = invoke("report", out)
    _one_line_error(result)
    assert "trials.parquet" in result.stderr and "--resume" in result.stderr


# -- 7. result files get the mode of a new file ----------------------------------------------
@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_result_files_follow_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        folder = ResultsDir.create(tmp_path / "run", _manifest())
        frame = pd.DataFrame({"x": [1]})
        folder.write_batch("b", dict.fromkeys(TABLES, frame))
        write_json(tmp_path / "run" / "extra.json", {"a": 1})
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "run").rglob("*") if p.is_file()]
    assert {p.stat().st_mode & 0o777 for p in files} == {0o666 & ~umask}
    assert len(files) == 3 + len(TABLES)  # manifest, extra.json, the batch's tables, record


def test_recordings_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        _run(tmp_path / "run", record=RecordRequest.parse("0", 1))
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "run").rglob("*") if p.is_file()]
    assert any(p.suffix == ".npz" for p in files)
    assert {p.stat().st_mode & 0o777 for p in files} == {0o644}


# -- 8. pool workers end with the run's process ----------------------------------------------
LONG_TOML = TINY_TOML.replace("duration = 0.5", "duration = 3000.0").replace(
    "trials = 2", "trials = 1")


def _children(pid: int) -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    """Running (not gone, not a zombie waiting for a reaper)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc")
def test_pool_workers_exit_when_the_run_is_killed(tmp_path):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_TOML)
    command = [sys.executable, "-m", "swarmforage.cli", "run", str(scenario), "--out",
               str(tmp_path / "run"), "--workers", "2", "--no-figures"]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env=os.environ.copy())
    workers: set[int] = set()
    try:
        for _ in range(6000):  # at most ~10 min for the workers to start (compiling)
            workers = _children(proc.pid)
            if len(workers) >= 2 or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert len(workers) == 2 and proc.poll() is None, "the pool did not start"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for _ in range(300):  # at most ~30 s
            if not any(map(_alive, workers)):
                break
            time.sleep(0.1)
        assert not any(map(_alive, workers)), "pool workers outlived the run"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in filter(_alive, workers):
            os.kill(pid, signal.SIGKILL)


# -- 9. an interrupted video leaves nothing under its name ----------------------------------
def test_an_interrupted_animation_leaves_no_partial_video(tmp_path, monkeypatch):
    from conftest import make_scenario
    from swarmforage.engine import Simulation
    from swarmforage.recording import RecordSpec
    from swarmforage.viewer import animate as animate_module
    from swarmforage.viewer.frames import TrialFrames

    sc = make_scenario([(0.0, 0.0, 0.0)], [(0.3, 0.0)], duration=1.0)
    frames = TrialFrames.from_recording(
        Simulation(sc, seeds=[8], record=RecordSpec()).run().recording)
    grabbed = []
    real = animate_module.PaletteGifWriter.grab_frame

    def grab_then_interrupt(self, **kwargs):
        grabbed.append(1)
        if len(grabbed) == 3:
            raise KeyboardInterrupt
        real(self, **kwargs)

    monkeypatch.setattr(animate_module.PaletteGifWriter, "grab_frame", grab_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        animate_module.animate(frames, tmp_path / "t.gif", fps=5, dpi=20, progress=False)
    assert list(tmp_path.iterdir()) == []
