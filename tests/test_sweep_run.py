"""Sweeps on a local Dask cluster: bit-identical to `swarmforage run` and to themselves on 1
or 2 workers, the dataset and report, failures, and a killed sweep that resumes."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from swarmforage.cli import main
from swarmforage.sweep import load_sweep, read_trials, run_sweep
from swarmforage.sweep.dataset import TASKS, TRIALS

from conftest import run_and_kill
from test_sweep_spec import BASE, GRID, write_sweep

RESULT_COLUMNS = ["scenario", "round", "trial", "seed", "collected", "collected_final",
                  "aggregated"]


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def grid(tmp_path_factory) -> tuple[Path, Path]:
    """The 2 x 2 grid sweep file, and its results on a local cluster of 2 workers."""
    folder = tmp_path_factory.mktemp("grid")
    path = write_sweep(folder, GRID)
    done = run_sweep(path, folder / "two", workers=2)
    assert done.failures == [] and done.ran == done.tasks == 4 * 2
    return path, done.path


def test_one_worker_gives_the_same_dataset_as_two(grid, tmp_path):
    path, two = grid
    one = run_sweep(path, tmp_path / "one", workers=1, figures=False)
    pd.testing.assert_frame_equal(read_trials(one.path), read_trials(two), check_exact=True)


def test_a_cell_is_a_scenario_that_swarmforage_run_reproduces_bit_for_bit(grid, tmp_path):
    path, two = grid
    cell = load_sweep(path).cells[3]  # robots.count = 3, random_turn = "code"
    scenario = tmp_path / "cell.toml"
    scenario.write_text(BASE.replace('name = "small"', f"name = '{cell.scenario.name}'")
                        .replace("count = 2\n", "count = 3\n")
                        + '[controller]\noptions = { random_turn = "code" }\n')
    result = invoke("run", scenario, "--out", tmp_path / "run", "--workers", "1",
                    "--no-figures")
    assert result.exit_code == 0, result.output
    ran = pd.read_parquet(tmp_path / "run" / "trials.parquet")
    swept = read_trials(two)
    swept = swept[swept["cell"] == 3][RESULT_COLUMNS].reset_index(drop=True)
    assert len(swept) == 2 * 2
    pd.testing.assert_frame_equal(swept, ran[RESULT_COLUMNS], check_exact=True)


def test_the_dataset_has_every_trial_once_with_its_cell_s_parameters(grid):
    path, two = grid
    trials = pd.read_parquet(two / TRIALS)  # any Parquet reader: Hive partitions by cell
    assert len(trials) == 4 * 2 * 2
    assert not trials.duplicated(["cell", "round", "trial"]).any()
    mine = read_trials(two)
    assert mine["cell"].tolist() == sorted(mine["cell"])
    for cell in load_sweep(path).cells:
        rows = mine[mine["cell"] == cell.index]
        assert (rows["robots.count"] == cell.params["robots.count"]).all()
        assert (rows["controller.options.random_turn"]
                == cell.params["controller.options.random_turn"]).all()
    manifest = json.loads((two / "manifest.json").read_text())
    assert manifest["status"] == "complete"
    assert [c["id"] for c in manifest["plan"]["sweep"]["cells"]] == [
        c.id for c in load_sweep(path).cells]
    assert sorted(mine["seed"]) == sorted(
        s for rounds in manifest["trial_seeds"].values() for seeds in rounds.values()
        for s in seeds)


def test_report_recognises_a_sweep_folder_and_draws_its_heat_map(grid, tmp_path):
    _, two = grid
    (two / "figures" / "sweep.png").unlink()
    result = invoke("report", two, "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["axes"] == ["robots.count", "controller.options.random_turn"]
    assert [c["trials"] for c in data["cells"]] == [4, 4, 4, 4]
    assert data["cells"][0]["aggregated_fraction"] is None  # one robot: no group
    assert data["cells"][3]["aggregated_fraction"]["n"] == 4
    assert {p.name for p in (two / "figures").iterdir()} == {"sweep.png", "sweep.svg"}
    assert "![sweep](figures/sweep.png)" in (two / "summary.md").read_text()


def test_a_one_axis_sweep_draws_the_metric_against_the_swept_value(tmp_path):
    path = write_sweep(tmp_path, 'base = "base.toml"\ntrials = 1\n[set]\nrun.duration = 1.0\n'
                                 "[axes]\nrobots.count = [1, 2, 4]\n")
    result = invoke("sweep", path, "--out", tmp_path / "out", "--workers", "1")
    assert result.exit_code == 0, result.output
    assert "Dask dashboard:" in result.stderr and "3/3 cells" in result.stderr
    assert "robots.count" in result.stdout and "Per robot per min" in result.stdout
    assert (tmp_path / "out" / "figures" / "sweep.png").stat().st_size > 10_000


FAILING = """\
function sysCall_actuation()
  if sim.getSimulationTime() > 0.1 then error('wheels on fire') end
end
"""


def test_a_failing_task_is_reported_with_its_cell_and_traceback_and_the_rest_goes_on(
        tmp_path):
    (tmp_path / "ok.lua").write_text("function sysCall_actuation() end\n")
    (tmp_path / "bad.lua").write_text(FAILING)
    base = BASE + '[controller]\nname = "vrep-lua"\noptions = { script = "ok.lua" }\n'
    path = write_sweep(tmp_path, 'base = "base.toml"\ntrials = 1\n[set]\nrun.duration = 0.5\n'
                                 '[axes]\ncontroller.options.script = ["ok.lua", "bad.lua"]\n',
                       base=base)
    out = tmp_path / "out"
    result = invoke("sweep", path, "--out", out, "--workers", "1")
    assert result.exit_code == 1
    assert 'task cell 1 (controller.options.script="bad.lua"), round 1, trials 0-0 failed' \
        in result.stderr
    assert "Traceback" in result.stderr and "bad.lua:2: wheels on fire" in result.stderr
    assert "2 of 4 tasks failed" in result.stderr and "run the same command again" \
        in result.stderr
    assert len(read_trials(out)) == 2 and (read_trials(out)["cell"] == 0).all()
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"
    assert not (out / "summary.md").exists()


#: Many one-trial tasks, so that the sweep is surely still going when its first task lands.
MANY = """\
base = "base.toml"
trials = 1
[set]
run.duration = 0.5
robots.random_rounds = 25
[axes]
robots.count = [1, 2]
"""


#: The kill comes when this many tasks are saved; seconds the test waits for them.
KILL_AFTER = 3
DEADLINE = 300.0


def _saved_tasks(out: Path) -> list[Path]:
    """The records of the saved tasks (a task counts as saved once its record, written
    after its trials file, exists)."""
    return sorted(out.glob(f"{TASKS}/*/*.json"))


def _saved_files(out: Path) -> dict[Path, tuple[int, str]]:
    """Every saved task's trials file and record: mtime [ns] and sha256."""
    records = _saved_tasks(out)
    files = records + [out / TRIALS / r.parent.name / f"{r.stem}.parquet" for r in records]
    return {p: (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
            for p in files}


def _sweep_and_kill(path: Path, out: Path) -> str:
    """Run the sweep and kill it (then its local cluster) once ``KILL_AFTER`` tasks are
    saved (:func:`conftest.run_and_kill`)."""
    return run_and_kill(["sweep", str(path), "--out", str(out), "--workers", "2",
                         "--no-figures"], lambda: len(_saved_tasks(out)), KILL_AFTER,
                        DEADLINE, "tasks saved")


def test_a_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    """Killed after its 3rd saved task; the resume leaves the saved task files untouched
    (same mtime and bytes) and runs only the others. A machine fast enough to finish first
    gets a rerun with more rounds (never a silent pass)."""
    for rounds in (25, 100, 400):
        (tmp_path / f"r{rounds}").mkdir()
        path = write_sweep(tmp_path / f"r{rounds}", MANY.replace("random_rounds = 25",
                                                                 f"random_rounds = {rounds}"))
        out = tmp_path / f"killed-{rounds}"
        if _sweep_and_kill(path, out) == "killed":
            break
    else:
        pytest.fail("every sweep finished before the kill, even with 400 rounds")
    saved = _saved_files(out)
    assert KILL_AFTER <= len(_saved_tasks(out)) < 2 * rounds, len(_saved_tasks(out))
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"

    resumed = invoke("sweep", path, "--out", out, "--no-figures")
    assert resumed.exit_code == 0, resumed.output
    assert "tasks are saved already: running the others" in resumed.stderr
    after = _saved_files(out)
    assert {p: after[p] for p in saved} == saved  # not re-simulated, not rewritten
    assert len(_saved_tasks(out)) == 2 * rounds
    whole = run_sweep(path, tmp_path / "whole", workers=1, figures=False)
    pd.testing.assert_frame_equal(read_trials(out), read_trials(whole.path), check_exact=True)
    assert len(read_trials(out)) == 2 * rounds  # none lost, none twice
    assert not list(out.rglob(".*"))  # no temporary file left


def test_a_rerun_of_a_changed_sweep_is_refused(grid, tmp_path):
    path, two = grid
    changed = write_sweep(tmp_path, GRID.replace("trials = 2", "trials = 3"))
    result = invoke("sweep", changed, "--out", two)
    assert result.exit_code == 2 and "other settings" in result.stderr, result.stderr


def test_running_a_finished_sweep_again_only_reports_it(grid):
    path, two = grid
    result = invoke("sweep", path, "--out", two, "--no-figures")
    assert result.exit_code == 0, result.output
    assert "Dask dashboard" not in result.stderr  # no cluster: nothing to run
    assert json.loads((two / "manifest.json").read_text())["status"] == "complete"


def test_an_unreachable_scheduler_exits_2_and_writes_nothing(tmp_path, monkeypatch):
    from swarmforage.sweep import cluster
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1)
    path = write_sweep(tmp_path, GRID)
    result = invoke("sweep", path, "--scheduler", "tcp://127.0.0.1:9", "--out",
                    tmp_path / "out")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --scheduler: scheduler: no Dask scheduler "
                                    "answered at tcp://127.0.0.1:9"), result.stderr
    assert not (tmp_path / "out").exists()
