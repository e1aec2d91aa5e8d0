"""The experiment runner: seeds, determinism across processes and batching, the manifest."""

from __future__ import annotations

import pandas as pd
import pytest

from swarmforage import experiment
from swarmforage.errors import ConfigError
from swarmforage.experiment import plan, rerun, resolve, run_experiment
from swarmforage.recording import Recording, RecordRequest
from swarmforage.rng import trial_seeds
from swarmforage.scenario import scenario_from_dict


#: Many disks close together, so that every trial collects some and seeds show.
DENSE = {"name": "dense", "arena": {"side": 1.2},
         "disks": {"count": 60, "seed": 3, "radius": 0.03},
         "robots": {"count": 3, "random_rounds": 2, "seed": 5},
         "run": {"duration": 3.0, "trials": 3, "seed": 7}}


def _run(out, **options):
    options = {"workers": 1, "figures": False, **options}
    return run_experiment(scenario_from_dict(DENSE), out, **options)


def _same(a, b) -> None:
    for table in ("trials", "counts"):
        pd.testing.assert_frame_equal(getattr(a, table), getattr(b, table), check_exact=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("reference"))


def test_same_master_seed_gives_identical_parquet(reference, tmp_path):
    again = _run(tmp_path)
    for table in ("trials", "counts"):
        pd.testing.assert_frame_equal(pd.read_parquet(reference.path / f"{table}.parquet"),
                                      pd.read_parquet(tmp_path / f"{table}.parquet"),
                                      check_exact=True)
    assert reference.trials["collected"].sum() > 0  # the comparison is not of empty runs
    _same(reference, again)


def test_different_master_seeds_give_different_trials(reference, tmp_path):
    other = _run(tmp_path, seed=8)
    assert set(other.trials["seed"]).isdisjoint(reference.trials["seed"])
    assert not reference.counts["collected"].equals(other.counts["collected"])


def test_pool_and_batch_size_do_not_change_any_number(reference, tmp_path, monkeypatch):
    _same(reference, _run(tmp_path / "pool", workers=2))
    monkeypatch.setattr(experiment, "MAX_BATCH", 2)  # 3 trials -> batches of 2 and 1
    batched = _run(tmp_path / "small-batches", workers=2)
    assert len(list((tmp_path / "small-batches" / "batches").glob("*.trials.parquet"))) == 4
    _same(reference, batched)


def test_every_trial_once_with_its_recorded_seed(reference):
    trials, seeds = reference.trials, reference.manifest["trial_seeds"]["dense"]
    assert len(trials) == 2 * 3
    assert not trials.duplicated(["round", "trial"]).any()
    for r in (1, 2):
        recorded = trials.loc[trials["round"] == r].sort_values("trial")["seed"].tolist()
        assert recorded == seeds[str(r)] == trial_seeds(7, "dense", r, 3).tolist()


def test_manifest_holds_the_resolved_scenario_and_the_run(reference):
    m = reference.manifest
    assert m["status"] == "complete" and m["finished"] >= m["started"]
    assert m["version"] and m["host"]["name"] and m["plan"]["seed"] == 7
    assert reference.scenarios["dense"] == scenario_from_dict(DENSE)
    assert m["plan"]["scenarios"][0]["physics"]["dt"] == 0.05  # defaults written out too


def test_overrides_are_validated_and_name_the_option():
    sc = scenario_from_dict(DENSE)
    assert resolve(sc, trials=5, rounds=[2], seed=3, duration=1.5).run.trials == 5
    with pytest.raises(ConfigError) as err:
        resolve(sc, trials=0)
    assert (err.value.source, err.value.key) == ("--trials", "run.trials")
    with pytest.raises(ConfigError) as err:
        resolve(sc, rounds=[3])
    assert (err.value.source, err.value.key, err.value.allowed) == ("--rounds", "run.rounds",
                                                                     "1..2")


def test_one_master_seed_and_distinct_names_per_run(tmp_path):
    a = scenario_from_dict(DENSE)
    b = scenario_from_dict({**DENSE, "run": {**DENSE["run"], "seed": 8}})
    with pytest.raises(ConfigError, match="master seed"):
        run_experiment([a, b], tmp_path / "x")
    with pytest.raises(ConfigError, match="must differ"):
        plan([a, a])
    with pytest.raises(ConfigError, match="workers"):
        run_experiment(a, tmp_path / "x", workers=0)
    assert not (tmp_path / "x").exists()


def test_progress_bar_ends_at_every_trial(tmp_path, capsys):
    _run(tmp_path, workers=2, progress=True)
    err = capsys.readouterr().err
    assert "100%" in err and "6/6 trials" in err


def test_recordings_of_the_asked_trials_and_rerun_makes_them_again(reference, tmp_path):
    res = _run(tmp_path / "rec", record=RecordRequest.parse("1-2", every=2))
    _same(reference, res)  # recording changes no number
    files = sorted((tmp_path / "rec" / "recordings").glob("*.npz"))
    assert [f.name for f in files] == ["dense-r1-t0-2.npz", "dense-r2-t0-2.npz"]
    rec = Recording.load(files[1])
    assert rec.meta["trials"] == [1, 2] and rec.meta["round"] == 2
    seeds = res.trials.query("round == 2 and trial >= 1")["seed"].tolist()
    assert rec.seeds.tolist() == seeds
    assert rec.poses.shape[:2] == (2, 30)  # 3 s / 50 ms, every 2nd step
    again = rerun(tmp_path / "rec", tmp_path / "again", workers=1, figures=False)
    assert again.manifest["plan"] == res.manifest["plan"]
    assert len(list((tmp_path / "again" / "recordings").glob("*.npz"))) == 2


def test_grouped_batches_give_each_batch_its_own_results():
    sc = scenario_from_dict({**DENSE, "robots": {**DENSE["robots"], "random_rounds": 3}})
    batches = plan([sc])
    groups = experiment.group_batches(batches, workers=1)
    assert [len(g) for g in groups] == [3]  # all rounds of the scenario in one batch
    for batch, result in zip(groups[0], experiment.simulate_group(groups[0])):
        alone = experiment.simulate_batch(batch)
        assert result.round_number == batch.round_number
        for name in ("seeds", "trial_ids", "counts", "final_poses", "collected_by"):
            assert (getattr(result, name) == getattr(alone, name)).all(), name


def test_default_workers_one_process_for_the_compiled_step_else_one_per_core():
    import os
    paper = plan([experiment.load_scenario("paper-5robots")])
    other = plan([scenario_from_dict({**DENSE, "controller": {"name": "braitenberg"}})])
    assert experiment.default_workers(paper) == 1
    assert experiment.default_workers(paper + other) == (os.cpu_count() or 1)
