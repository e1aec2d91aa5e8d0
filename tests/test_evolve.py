"""swarmforage evolve: deterministic CMA-ES, the same result in-process and on Dask,
exact resume after SIGKILL, runnable best files, held-out seeds and evaluation, errors."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import run_and_kill, skip_or_fail

try:
    import cma  # noqa: F401
except ImportError:
    skip_or_fail("pycma is not installed (pip install 'swarmforage[learn]')")

from swarmforage.cli import main
from swarmforage.controllers.mlp import Mlp
from swarmforage.engine import Simulation
from swarmforage.evolve import evolve, load_evolution
from swarmforage.evolve.fitness import metric_value
from swarmforage.learn.genome import load_genome

TINY = """
name = "tiny"
scenario = "open-foraging"
[genome]
hidden = [3]
blobs = 1
[fitness]
trials = 2
duration = 1.5
[cma]
generations = {generations}
population = 4
seed = 3
[evaluate]
trials = 5
"""

OPTIONS = """
name = "tiny-options"
scenario = "open-foraging"
[genome]
kind = "options"
[genome.options]
stop_threshold = true
max_speed = [0.05, 0.12]
[fitness]
trials = 2
duration = 1.5
[cma]
generations = 2
population = 4
sigma0 = 0.3
[evaluate]
trials = 3
"""


def write(folder: Path, text: str, name: str = "e.toml", generations: int = 3) -> Path:
    path = folder / name
    path.write_text(text.replace("{generations}", str(generations)))
    return path


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def without_time(history: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "seconds"} for row in history]


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    folder = tmp_path_factory.mktemp("evolve")
    path = write(folder, TINY)
    return path, evolve(path, folder / "out")


def test_the_same_seed_gives_the_same_history_and_best(done, tmp_path):
    path, first = done
    np.random.seed(99)  # the caller's global state: neither used nor changed
    theirs = np.random.get_state()[1].copy()
    again = evolve(path, tmp_path / "again", evaluate=False)
    assert np.array_equal(np.random.get_state()[1], theirs)
    assert without_time(again.history) == without_time(first.history)
    assert np.array_equal(again.best_x, first.best_x)
    assert len(first.history) == 3 and first.best_x.shape == (first.evolution.dimension,)
    assert first.best_fitness == max(row["centre"] for row in first.history)


def test_dask_workers_give_the_in_process_result_bit_for_bit(done, tmp_path):
    path, first = done
    for workers in (1, 2):
        other = evolve(path, tmp_path / f"w{workers}", workers=workers)
        assert without_time(other.history) == without_time(first.history)
        assert other.best_x.tobytes() == first.best_x.tobytes()
        assert np.array_equal(other.evaluation.best, first.evaluation.best)


def test_a_killed_evolution_resumes_to_the_uninterrupted_result(tmp_path):
    path = write(tmp_path, TINY, generations=40)
    out = tmp_path / "out"

    def saved() -> int:
        history = out / "history.csv"
        return max(0, len(history.read_text().splitlines()) - 1) if history.exists() else 0
    how = run_and_kill(["evolve", str(path), "--out", str(out), "--workers", "0", "--quiet"],
                       saved, 3, 600, "generations checkpointed")
    assert how == "killed", "the evolution finished before the kill: raise generations"
    with open(out / "checkpoint.pkl", "rb") as f:
        assert 3 <= pickle.load(f)["state"].generation < 40
    assert invoke("evolve", path, "--out", out, "--workers", "0", "--quiet").exit_code == 0
    resumed = pd.read_csv(out / "history.csv")
    whole = evolve(path, tmp_path / "whole", evaluate=False)
    assert resumed.drop(columns="seconds").to_dict("records") == without_time(whole.history)
    assert load_genome(out / "best.npz").weights.tobytes() == whole.best_x.tobytes()


def test_the_best_runs_through_swarmforage_run(done, tmp_path):
    _, first = done
    best = load_genome(first.path / "best.npz")
    assert best.meta["generation"] == first.best_generation
    assert best.meta["evolution_digest"] == first.evolution.digest()
    result = invoke("run", first.path / "best.toml", "--out", tmp_path / "run", "--trials",
                    "1", "--duration", "1", "--no-figures")
    assert result.exit_code == 0, result.output


def test_options_kind_evolves_marconi_options_into_a_runnable_best(tmp_path):
    path = write(tmp_path, OPTIONS)
    done = evolve(path, tmp_path / "out")
    options = done.best_options
    assert 0.0 <= options["stop_threshold"] <= 1.0 and 0.05 <= options["max_speed"] <= 0.12
    assert (done.path / "best-options.toml").exists()
    assert not (done.path / "best.npz").exists()
    result = invoke("run", done.path / "best.toml", "--out", tmp_path / "run", "--trials",
                    "1", "--duration", "1", "--no-figures")
    assert result.exit_code == 0, result.output


def test_held_out_seeds_are_new_and_the_table_is_the_hand_run(done):
    _, first = done
    ev = first.evolution
    training = np.concatenate([ev.train_seeds(g) for g in range(len(first.history))])
    held = ev.held_out_seeds()
    assert np.intersect1d(training, held).size == 0 and np.unique(held).size == held.size
    table = pd.read_csv(first.path / "evaluation.csv")
    assert table["seed"].tolist() == held.tolist()
    genome = load_genome(first.path / "best.npz")
    sim = Simulation(ev.train, 1, held, controller_factory=lambda ctx: Mlp.population(
        genome, genome.weights[None], np.zeros(held.size, np.int64), ctx))
    by_hand = metric_value(ev.train, "collected", sim.run())
    baseline = metric_value(ev.train, "collected", Simulation(ev.train, 1, held).run())
    assert table["best"].tolist() == by_hand.tolist()
    assert table["baseline"].tolist() == baseline.tolist()
    summary = json.loads((first.path / "evaluation.json").read_text())
    d = by_hand - baseline
    assert summary["difference"]["mean"] == pytest.approx(d.mean())
    assert summary["difference"]["low"] < d.mean() < summary["difference"]["high"] \
        or d.std() == 0
    assert summary["best"]["mean"] == pytest.approx(by_hand.mean())


@pytest.mark.parametrize("edit, key", [
    (("[cma]", "[cma]\nspeed = 2"), "cma.speed"),
    (("population = 4", "population = -1"), "cma.population"),
    (('[fitness]', '[fitness]\nmetric = "no-such-metric"'), "fitness.metric"),
    (("hidden = [3]", "hidden = [0]"), "genome.hidden[0]"),
])
def test_a_bad_evolution_file_names_the_file_and_key_and_writes_nothing(tmp_path, edit, key):
    path = write(tmp_path, TINY.replace(*edit))
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["evolve", str(path), "--out", str(out)])
    assert result.exit_code == 2
    assert str(path) in result.output and key in result.output
    assert not out.exists()


@pytest.mark.parametrize("edit, key", [
    (("stop_threshold = true", "no_such = true"), "genome.options.no_such"),
    (("stop_threshold = true", "switch_time = true"), "genome.options.switch_time"),
    (("max_speed = [0.05, 0.12]", "max_speed = [0.05, 7.0]"), "genome.options.max_speed"),
])
def test_bad_evolved_options_are_refused(tmp_path, edit, key):
    path = write(tmp_path, OPTIONS.replace(*edit))
    result = CliRunner().invoke(main, ["evolve", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and key in result.output and str(path) in result.output
    assert not (tmp_path / "o").exists()


def test_a_scenario_without_per_trial_layouts_is_warned_about(tmp_path):
    path = write(tmp_path, TINY.replace("open-foraging", "paper-1robot")
                 .replace("generations = {generations}", "generations = 1"))
    result = CliRunner().invoke(main, ["evolve", str(path), "--out", str(tmp_path / "o"),
                                       "--workers", "0"])
    assert result.exit_code == 0, result.output
    assert "draws no layout per trial" in result.output


def test_a_folder_of_another_evolution_is_refused(done, tmp_path):
    _, first = done
    other = write(tmp_path, TINY.replace("seed = 3", "seed = 4"))
    before = {p.name: p.read_bytes() for p in first.path.iterdir()}
    result = CliRunner().invoke(main, ["evolve", str(other), "--out", str(first.path),
                                       "--workers", "0"])
    assert result.exit_code == 2 and "another evolution" in result.output
    assert {p.name: p.read_bytes() for p in first.path.iterdir()} == before


def test_a_folder_with_our_file_names_but_no_checkpoint_is_refused(tmp_path):
    path = write(tmp_path, TINY)
    out = tmp_path / "out"
    out.mkdir()
    (out / "history.csv").write_text("someone else's\n")
    result = CliRunner().invoke(main, ["evolve", str(path), "--out", str(out),
                                       "--workers", "0"])
    assert result.exit_code == 2 and "checkpoint.pkl" in result.output
    assert (out / "history.csv").read_text() == "someone else's\n"


def test_more_generations_continue_a_finished_evolution(done, tmp_path):
    path, first = done
    longer = evolve(write(tmp_path, TINY, generations=4), tmp_path / "w4", evaluate=False)
    import shutil
    shutil.copytree(first.path, tmp_path / "go-on")
    went_on = evolve(write(tmp_path, TINY, "e4.toml", generations=4), tmp_path / "go-on",
                     evaluate=False)
    assert without_time(went_on.history) == without_time(longer.history)
    assert load_evolution(path).digest() == went_on.evolution.digest()


def test_evaluate_only_prints_the_saved_evaluation_again(done):
    path, first = done
    before = (first.path / "evaluation.csv").read_bytes()
    result = invoke("evolve", path, "--out", first.path, "--workers", "0", "--evaluate-only")
    assert result.exit_code == 0, result.output
    assert "best - baseline" in result.output and "95% interval" in result.output
    assert (first.path / "evaluation.csv").read_bytes() == before


DISTANCE = '''
import numpy as np
from swarmforage.metrics.base import Metric


class Spread(Metric):
    """How far the robots end from the arena's centre, summed."""

    name = "spread"

    def trial(self, result):
        return np.hypot(result.final_poses[..., 0], result.final_poses[..., 1]).sum(axis=1)
'''


def test_a_non_finite_fitness_stops_with_one_line_and_saves_no_generation(tmp_path):
    (tmp_path / "spread.py").write_text(DISTANCE.replace("return np.hypot",
                                                         "return np.nan * np.hypot"))
    path = write(tmp_path, TINY.replace("[fitness]", '[fitness]\nmetric = "spread.py:Spread"'))
    result = CliRunner().invoke(main, ["evolve", str(path), "--out", str(tmp_path / "o"),
                                       "--workers", "0", "--quiet"])
    assert result.exit_code == 1 and "non-finite" in result.output, result.output
    assert "no generation is saved" in result.output
    assert not (tmp_path / "o" / "checkpoint.pkl").exists()


def test_a_metric_file_is_relative_to_the_evolution_file(tmp_path, monkeypatch):
    (tmp_path / "spread.py").write_text(DISTANCE)
    path = write(tmp_path, TINY.replace("[fitness]", '[fitness]\nmetric = "spread.py:Spread"')
                 .replace("generations = {generations}", "generations = 1"))
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    done = evolve(path, tmp_path / "out", evaluate=False)
    assert done.best_fitness > 0.0  # the robots start spread over the arena


def test_the_workers_get_every_group_controllers_file():
    """A mixed swarm's baseline runs every group's controller: a Dask task carries each
    file controller (and the metric file), not only the scenario's [controller]'s."""
    from swarmforage.controllers import plugins
    from swarmforage.evolve.fitness import job_sources
    from swarmforage.scenario import scenario_from_dict

    greedy = Path(__file__).resolve().parents[1] / "examples" / "controllers" / "greedy.py"
    scenario = scenario_from_dict({
        "name": "mixed", "run": {"trials": 1, "duration": 1.0},
        "robots": {"count": 3, "groups": [
            {"name": "paper", "count": 2},
            {"name": "greedy", "count": 1, "controller": f"{greedy}:Greedy"}]}})
    sources = job_sources(scenario, "collected")
    assert [s.sha256 for s in sources] == [plugins.sha256_of(greedy)]
