"""The results folder: atomic writes, refusing to clobber, resume and overwrite rules."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from swarmforage.storage import (MANIFEST, TABLES, ResultsDir, ResultsDirError,
                                 first_difference, load_results, slug, write_atomic,
                                 write_text)


def _manifest(trials: int = 2) -> dict:
    return {"status": "running", "started": "t0", "plan": {"seed": 1, "scenarios": [
        {"name": "a", "run": {"trials": trials}}]}}


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = write_text(tmp_path / "x.txt", "old")

    def half_then_crash(tmp):
        tmp.write_text("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        write_atomic(target, half_then_crash)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.txt"]


def test_a_new_folder_gets_a_running_manifest(tmp_path):
    folder = ResultsDir.create(tmp_path / "run", _manifest())
    saved = json.loads((tmp_path / "run" / MANIFEST).read_text())
    assert saved["status"] == "running" and not folder.complete


@pytest.mark.parametrize("complete, state", [(False, "an unfinished"), (True, "a complete")])
def test_a_second_run_into_the_same_folder_is_refused(tmp_path, complete, state):
    folder = ResultsDir.create(tmp_path, _manifest())
    if complete:
        folder.mark_complete("t1")
    with pytest.raises(ResultsDirError, match=f"holds {state} run.*--resume.*--overwrite"):
        ResultsDir.create(tmp_path, _manifest())


def test_resume_needs_the_same_plan_and_names_the_difference(tmp_path):
    ResultsDir.create(tmp_path, _manifest(trials=2))
    with pytest.raises(ResultsDirError, match=r"scenarios\[0\]\.run\.trials is 2 there, 3"):
        ResultsDir.create(tmp_path, _manifest(trials=3), resume=True)
    resumed = ResultsDir.create(tmp_path, {**_manifest(trials=2), "started": "t1"},
                                resume=True)
    assert resumed.manifest["started"] == "t0" and resumed.manifest["resumed"] == ["t1"]


def test_overwrite_starts_again_and_resume_removes_stale_temporaries(tmp_path):
    folder = ResultsDir.create(tmp_path, _manifest())
    frame = pd.DataFrame({"x": [1]})
    folder.write_batch("b", dict.fromkeys(TABLES, frame))
    stale = folder.batch_path("b", "trials").with_name(
        ".b.trials.parquet.swarmforage-tmp-0123456789ab")  # a killed write_atomic's
    stale.write_text("half")
    assert ResultsDir.create(tmp_path, _manifest(), resume=True).has_batch("b")
    assert not stale.exists()
    assert not ResultsDir.create(tmp_path, _manifest(), overwrite=True).has_batch("b")


def test_a_batch_without_its_trials_file_is_not_finished(tmp_path):
    folder = ResultsDir.create(tmp_path, _manifest())
    frame = pd.DataFrame({"x": [1]})
    folder.write_batch("b", dict.fromkeys(TABLES, frame))
    folder.batch_path("b", "trials").unlink()  # killed between the two writes
    assert not folder.has_batch("b")


def test_folders_that_are_not_results_are_left_alone(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    for flags in ({}, {"overwrite": True}, {"resume": True}):
        with pytest.raises(ResultsDirError, match="not a swarmforage results folder"):
            ResultsDir.create(tmp_path, _manifest(), **flags)
    assert (tmp_path / "notes.txt").read_text() == "mine"
    with pytest.raises(ResultsDirError, match="choose one"):
        ResultsDir.create(tmp_path / "new", _manifest(), resume=True, overwrite=True)


def test_unfinished_runs_cannot_be_loaded(tmp_path):
    ResultsDir.create(tmp_path, _manifest())
    with pytest.raises(ResultsDirError, match="unfinished.*--resume"):
        load_results(tmp_path)
    with pytest.raises(ResultsDirError, match="no manifest.json"):
        load_results(tmp_path / "elsewhere")


def test_first_difference_and_slug():
    assert first_difference({"a": [1, {"b": 2}]}, {"a": [1, {"b": 3}]}) == ("a[1].b", 2, 3)
    assert first_difference({"a": [1]}, {"a": [1, 2]}) == ("a", [1], [1, 2])
    assert first_difference({"a": 1}, {"a": 1}) is None
    assert slug("my run/2 (v1)") == "my_run_2_v1"
