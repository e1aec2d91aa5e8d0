"""The command line: the study end to end, its artefacts, errors, and kill + resume."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from swarmforage.builtin import builtin_path
from swarmforage.cli import main
from swarmforage.experiment import run_experiment
from swarmforage.rng import trial_seeds
from swarmforage.scenario import load_scenario

from conftest import run_and_kill

ROOT = Path(__file__).resolve().parents[1]
STUDY = ["reproduce", "--trials", "2", "--duration", "2", "--workers", "2"]
FIGURES = {f"{s}-{what}.{ext}" for ext in ("png", "svg") for s, what in [
    ("paper-1robot", "collected-over-time"), ("paper-1robot", "collected-per-round"),
    ("paper-1robot", "initial-poses"), ("paper-5robots", "collected-over-time"),
    ("paper-5robots", "collected-per-round"), ("paper-5robots", "aggregated-per-round"),
    ("paper-5robots", "initial-poses")]}


def invoke(*args: str):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _same_tables(a: Path, b: Path) -> None:
    for table in ("trials", "counts"):
        pd.testing.assert_frame_equal(pd.read_parquet(a / f"{table}.parquet"),
                                      pd.read_parquet(b / f"{table}.parquet"), check_exact=True)


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("study") / "paper"
    result = invoke(*STUDY, "--out", out, "--csv")
    assert result.exit_code == 0, result.output
    assert "paper-5robots: robots in a group of ≥ 2 at t = 2 s" in result.stdout
    return out


def test_reproduce_writes_every_artefact(study):
    names = {p.name for p in study.iterdir()}
    assert {"manifest.json", "trials.parquet", "counts.parquet", "trials.csv", "counts.csv",
            "summary.md", "summary.json", "figures", "batches"} <= names
    assert {p.name for p in (study / "figures").iterdir()} == FIGURES
    assert len(list((study / "batches").glob("*.trials.parquet"))) == 2 * 4
    trials = pd.read_parquet(study / "trials.parquet")
    assert len(trials) == 2 * 4 * 2 and not trials.duplicated(["scenario", "round", "trial"]).any()
    counts = pd.read_parquet(study / "counts.parquet")
    assert len(counts) == 2 * 4 * 2 * 41  # 2 s on the 50 ms grid: 41 points per trial
    pd.testing.assert_frame_equal(pd.read_csv(study / "trials.csv"), trials, check_dtype=False)
    manifest = json.loads((study / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["plan"]["seed"] == 2019
    assert [s["name"] for s in manifest["plan"]["scenarios"]] == ["paper-1robot",
                                                                  "paper-5robots"]
    summary_md = (study / "summary.md").read_text()
    assert "| Round | Trials | Mean | Std |" in summary_md
    assert "figures/paper-5robots-initial-poses.png" in summary_md


def test_the_manifest_re_makes_the_run(study, tmp_path):
    result = invoke("rerun", study, "--out", tmp_path / "again", "--workers", "1")
    assert result.exit_code == 0, result.output
    _same_tables(study, tmp_path / "again")


def test_json_summary_per_scenario_and_round(study):
    result = invoke(*STUDY, "--out", study, "--resume", "--json", "--no-figures")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    trials = pd.read_parquet(study / "trials.parquet")
    assert data["seed"] == 2019
    by_name = {s["scenario"]: s for s in data["scenarios"]}
    assert set(by_name["paper-1robot"]["metrics"]) == {"collected"}
    assert set(by_name["paper-5robots"]["metrics"]) == {"collected", "aggregated"}
    for name, sc in by_name.items():
        assert [r["round"] for r in sc["rounds"]] == [1, 2, 3, 4]
        for r in sc["rounds"]:
            rows = trials[(trials["scenario"] == name) & (trials["round"] == r["round"])]
            for metric in sc["metrics"]:
                assert r[metric]["values"] == rows[metric].tolist()
                assert r[metric]["mean"] == pytest.approx(rows[metric].mean())
                assert r[metric]["std"] == pytest.approx(rows[metric].std(ddof=1))


def test_report_re_makes_tables_and_figures(study):
    for figure in (study / "figures").iterdir():
        figure.unlink()
    (study / "summary.md").unlink()
    result = invoke("report", study)
    assert result.exit_code == 0, result.output
    assert {p.name for p in (study / "figures").iterdir()} == FIGURES
    assert "paper-1robot: disks collected by t = 2 s" in (study / "summary.md").read_text()


def test_a_second_run_into_a_results_folder_is_refused(study):
    before = {p: p.stat().st_mtime_ns for p in study.rglob("*")}
    result = invoke(*STUDY, "--out", study)
    assert result.exit_code == 2
    assert "--resume" in result.stderr and "--overwrite" in result.stderr
    assert {p: p.stat().st_mtime_ns for p in study.rglob("*")} == before


# -- validation errors: key named, exit status 2, nothing written ---------------------------
BASE = """\
name = "small"
[arena]
side = 2.0
[disks]
positions = [[0.5, 0.5], [-0.5, 0.5]]
[robots]
count = 2
rounds = [[[0.0, 0.0, 0.0], [0.3, 0.0, 90.0]]]
[physics]
dt = 0.05
[run]
duration = 1.0
trials = 2
"""

CASES = {
    "unknown key": ("side = 2.0", "side = 2.0\nsidee = 1.0", "arena.sidee",
                    "shape, side, size"),
    "wrong type": ("dt = 0.05", 'dt = "fast"', "physics.dt", "0.0 < value"),
    "out of range": ("side = 2.0", "side = -1.0", "arena.side", "0.2 < value"),
    "robots overlap": ("[0.3, 0.0, 90.0]", "[0.05, 0.0, 90.0]", "robots.rounds[0][1]",
                       "at least 0.074 m apart"),
    "robot in a wall": ("[0.0, 0.0, 0.0]", "[0.98, 0.0, 0.0]", "robots.rounds[0][0]",
                        "|x|, |y| <= 0.963"),
    "disk outside": ("[-0.5, 0.5]]", "[-1.2, 0.5]]", "disks.positions[1]", "|x|, |y| <= 1"),
    "too many robots": ("rounds = [[[0.0, 0.0, 0.0], [0.3, 0.0, 90.0]]]\n", "", "robots.count",
                        "at most 40 %"),
    "pose count": ("count = 2", "count = 3", "robots.rounds[0]", "3 poses"),
    "not TOML": ("side = 2.0", "side = = 2.0", "toml", None),
}


@pytest.mark.parametrize("case", CASES)
def test_invalid_scenarios_exit_2_naming_the_key_and_write_nothing(case, tmp_path):
    old, new, key, allowed = CASES[case]
    text = BASE.replace(old, new, 1)
    if case == "too many robots":
        text = text.replace("count = 2", "count = 400")
    assert text != BASE
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    out.mkdir()
    result = invoke("run", path, "--out", out)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: {path}: {key}:"), lines[0]
    if allowed:
        assert allowed in lines[0]
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("option, value, key", [("--trials", "0", "run.trials"),
                                                ("--duration", "-1", "run.duration"),
                                                ("--rounds", "2", "run.rounds"),
                                                ("--seed", "-3", "run.seed")])
def test_invalid_options_exit_2_naming_the_key(option, value, key, tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(BASE)
    result = invoke("run", path, option, value, "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {option}: {key}:")
    assert not (tmp_path / "out").exists()


def test_a_bad_record_selection_exits_2(tmp_path):
    result = invoke("run", "paper-1robot", "--record", "some", "--out", tmp_path / "out")
    assert result.exit_code == 2 and "record: cannot read 'some'" in result.stderr
    assert "first-per-round" in result.stderr and not (tmp_path / "out").exists()


def test_an_unknown_scenario_name_lists_the_built_ins(tmp_path):
    result = invoke("run", "paper-2robots", "--out", tmp_path / "out")
    assert result.exit_code == 2 and ("paper-1robot, paper-1robot-text, paper-5robots, "
                                      "paper-5robots-text") in result.stderr
    assert not (tmp_path / "out").exists()


# -- kill mid-way, then resume -------------------------------------------------------------
#: Many one-trial rounds, so that the run is still going when the kill comes; a machine
#: fast enough to finish first gets a rerun with more rounds (never a silent pass).
MANY_ROUNDS = """\
name = "many-rounds"
[arena]
side = 1.2
[disks]
count = 40
radius = 0.03
[robots]
count = 2
random_rounds = {rounds}
[run]
duration = 0.5
trials = 1
"""
#: The kill comes when this many batches have finished (their trials files exist).
KILL_AFTER = 3
#: Seconds the test waits for those batches, and for a killed run to exit.
DEADLINE = 300.0


def _batch_files(out: Path) -> dict[Path, tuple[int, str]]:
    """Every finished batch's files (trials and counts, and the record written last that
    marks the batch finished): mtime [ns] and sha256."""
    keys = [p.name.removesuffix(".json") for p in (out / "batches").glob("*.json")]
    files = [out / "batches" / f"{key}.{table}.parquet" for key in keys
             for table in ("trials", "counts")] + [out / "batches" / f"{k}.json" for k in keys]
    return {p: (p.stat().st_mtime_ns, hashlib.sha256(p.read_bytes()).hexdigest())
            for p in files}


def _run_and_kill(scenario: Path, out: Path) -> str:
    """Run ``scenario`` with ``--workers 2`` and kill it (and its pool) once ``KILL_AFTER``
    batches have finished (:func:`conftest.run_and_kill`)."""
    return run_and_kill(["run", str(scenario), "--out", str(out), "--workers", "2",
                         "--no-figures"], lambda: len(list((out / "batches").glob("*.json"))),
                        KILL_AFTER, DEADLINE, "batches")


def test_a_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    """Killed after its 3rd batch; the resume leaves the finished batch files untouched
    (same mtime and bytes) and runs only the others, to the uninterrupted result."""
    for rounds in (40, 160, 640):
        scenario = tmp_path / f"many-{rounds}.toml"
        scenario.write_text(MANY_ROUNDS.format(rounds=rounds))
        out = tmp_path / f"killed-{rounds}"
        if _run_and_kill(scenario, out) == "killed":
            break
    else:
        pytest.fail("every run finished before the kill, even with 640 rounds")
    manifest = json.loads((out / "manifest.json").read_text())
    finished = _batch_files(out)
    done = len(list((out / "batches").glob("*.json")))
    assert manifest["status"] == "running" and KILL_AFTER <= done < rounds, done
    assert not (out / "trials.parquet").exists()  # nothing that looks complete

    refused = invoke("run", scenario, "--out", out)
    assert refused.exit_code == 2 and "unfinished" in refused.stderr
    resumed = invoke("run", scenario, "--out", out, "--resume", "--no-figures")
    assert resumed.exit_code == 0, resumed.output
    after = _batch_files(out)
    assert {p: after[p] for p in finished} == finished  # not re-simulated, not rewritten
    assert len(list((out / "batches").glob("*.trials.parquet"))) == rounds
    whole = run_experiment(load_scenario(scenario), tmp_path / "whole", workers=1,
                           figures=False)
    _same_tables(out, whole.path)
    trials = pd.read_parquet(out / "trials.parquet")
    assert sorted(trials["round"]) == list(range(1, rounds + 1))  # none lost, none twice
    assert not list(out.rglob(".*"))  # no temporary file left


# -- scenarios, controllers, help ----------------------------------------------------------
def test_scenarios_list_show_copy_and_run_the_copy(tmp_path):
    listed = invoke("scenarios", "list")
    assert "paper-1robot" in listed.stdout and "paper-5robots" in listed.stdout
    shown = invoke("scenarios", "show", "paper-1robot")
    assert shown.stdout == builtin_path("paper-1robot").read_text()
    copy = tmp_path / "mine.toml"
    assert invoke("scenarios", "copy", "paper-1robot", copy).exit_code == 0
    assert load_scenario(copy) == load_scenario("paper-1robot")
    again = invoke("scenarios", "copy", "paper-1robot", copy)
    assert again.exit_code == 2 and "--force" in again.stderr
    assert invoke("scenarios", "show", "nope").exit_code == 2


def test_schema_lists_every_key_and_the_readme_table_is_current():
    from swarmforage.scenario import Scenario
    from swarmforage.schema import describe
    text = invoke("scenarios", "schema").stdout
    assert all(row[0] in text for row in describe(Scenario))
    table = invoke("scenarios", "schema", "--markdown").stdout.strip()
    assert table in (ROOT / "README.md").read_text(), \
        "README's scenario table is stale: paste `swarmforage scenarios schema --markdown`"


def test_the_readme_scenario_example_is_valid(tmp_path):
    text = (ROOT / "README.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "mine.toml").write_text(example)
    sc = load_scenario(tmp_path / "mine.toml")
    assert sc.robots.count == 5 and sc.controller.options == {"random_turn": "code"}


def test_controllers_show_their_help_and_options():
    text = invoke("controllers").stdout
    assert "marconi2019" in text and "braitenberg" in text
    assert "controller.options.random_turn = 'paper'" in text
    assert invoke("controllers", "nope").exit_code == 2


def test_help_of_every_command():
    for command in (["reproduce"], ["run"], ["rerun"], ["report"], ["scenarios"],
                    ["scenarios", "schema"], ["controllers"]):
        result = invoke(*command, "--help")
        assert result.exit_code == 0 and "Usage:" in result.stdout


def test_rounds_option_picks_rounds(tmp_path):
    result = invoke("run", "paper-1robot", "--rounds", "2,4", "--trials", "1", "--duration",
                    "0.5", "--out", tmp_path / "o", "--json", "--workers", "1", "--no-figures")
    assert result.exit_code == 0, result.output
    assert [r["round"] for r in json.loads(result.stdout)["scenarios"][0]["rounds"]] == [2, 4]
    bad = invoke("run", "paper-1robot", "--rounds", "x", "--out", tmp_path / "p")
    assert bad.exit_code == 2 and "--rounds" in bad.stderr


def test_a_failing_lua_script_names_the_trial_and_seed_and_exits_1(tmp_path):
    (tmp_path / "bad.lua").write_text("""
function sysCall_actuation()
  if sim.getSimulationTime() > 0.1 then error('wheels on fire') end
end
""")
    (tmp_path / "bad.toml").write_text(BASE.replace("[run]", '[controller]\nname = "vrep-lua"\n'
                                                    'options = { script = "bad.lua" }\n[run]'))
    result = invoke("run", tmp_path / "bad.toml", "--out", tmp_path / "out", "--workers", "2")
    assert result.exit_code == 1
    seed = trial_seeds(2019, "small", 1, 1)[0]
    assert f"small round 1, trial 0 (seed {seed}): " in result.stderr
    assert "bad.lua:3: wheels on fire" in result.stderr and "--resume" in result.stderr
    assert "the run stopped; nothing was saved" in result.stderr  # its one batch failed
    assert not list((tmp_path / "out" / "batches").glob("*.json"))
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["status"] == "running" and not (tmp_path / "out" / "trials.parquet").exists()
