"""The compiled neural-network controller ``mlp``: its decision against a forward pass
written here in numpy, a population batch against its genomes run alone, the many-steps
kernel against stepping, the genome file and its errors, and every route that names it
(run, the Python API, replay, sweep, a mixed swarm)."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from swarmforage import Simulation, load_scenario, sense, simulate
from swarmforage.checks import same_results
from swarmforage.cli import main
from swarmforage.controllers.base import ControllerContext, Observation
from swarmforage.controllers.mlp import Mlp, MlpOptions
from swarmforage.errors import ConfigError
from swarmforage.learn.actions import wheel_speeds
from swarmforage.learn.features import FeatureSpec, features
from swarmforage.learn.genome import Genome, load_genome
from swarmforage.rng import TrialRandom
from swarmforage.sense.camera.spec import CameraSpec

from conftest import make_scenario

NO_DETECTION = 0.1  # [m] hand value for the made-up records
RAB_RANGE = 0.8  # [m]
SPEC = FeatureSpec(proximity=1, blobs=3, wheels=1, ground=2, messages=1, carrying=1, leds=1)


def forward(weights: np.ndarray, layers: tuple[int, ...], x: np.ndarray) -> np.ndarray:
    """The documented network: per layer the (out, in) matrix row by row, then the out
    biases; tanh on every layer, outputs included."""
    at = 0
    for n_in, n_out in zip(layers[:-1], layers[1:]):
        matrix = weights[at:at + n_out * n_in].reshape(n_out, n_in)
        bias = weights[at + n_out * n_in:at + n_out * (n_in + 1)]
        x = np.tanh(x @ matrix.T + bias)
        at += n_out * (n_in + 1)
    assert at == weights.size
    return x


def random_record(rng, batch: int, robots: int, blobs: int = 4, ground: int = 2,
                  messages: int = 3) -> sense.Observation:
    """A record of made-up readings in the sensors' ranges."""
    shape = (batch, robots)
    k = (*shape, blobs)
    m = (*shape, messages)
    return sense.Observation(
        rng.uniform(0.0, NO_DETECTION, (*shape, 8)), rng.random(k) < 0.6, rng.random(k),
        rng.random(k), rng.random(k), rng.random(k), rng.random(k), rng.random(k),
        rng.integers(0, 4, k).astype(np.int8), np.zeros(k, np.int32),
        rng.integers(0, blobs + 2, shape).astype(np.int32), rng.uniform(-6.24, 6.24, (*shape, 2)),
        rng.integers(0, 2, shape).astype(np.int32), rng.random((*shape, 3)),
        rng.random((*shape, ground)), rng.random((*shape, ground, 3)),
        rng.integers(0, messages + 2, shape).astype(np.int32), rng.uniform(0, RAB_RANGE, m),
        rng.uniform(-np.pi, np.pi, m), np.zeros((*m, 1)), np.full(m, -1, np.int32))


def context(batch: int, robots: int) -> ControllerContext:
    return ControllerContext(batch, robots, 0.05, TrialRandom(np.arange(batch) + 1),
                             NO_DETECTION, CameraSpec(), RAB_RANGE)


@pytest.mark.parametrize("hidden, action", [((5,), "wheels"), ((6, 3), "vw"), ((), "wheels")])
def test_the_compiled_decision_is_the_documented_forward_pass(hidden, action):
    rng = np.random.default_rng(len(hidden))
    genome = Genome(SPEC, hidden, action)
    weights = rng.normal(0.0, 1.0, (3, genome.size))
    trial_genome = np.array([2, 0, 1, 2])
    rec = random_record(rng, 4, 5)
    mlp = Mlp.population(genome, weights, trial_genome, context(4, 5))
    got = mlp.act(Observation.of(rec, 0.0, 0, NO_DETECTION)).wheels
    x = features(rec, SPEC, NO_DETECTION, RAB_RANGE)
    out = np.stack([forward(weights[g], genome.layers, x[b])
                    for b, g in enumerate(trial_genome)])
    np.testing.assert_allclose(got, wheel_speeds(out, action), rtol=1e-12, atol=1e-12)
    assert np.abs(got).max() > 0.5  # the net is not saturated to zero by accident


def scene(**sections):
    return make_scenario([(0.0, 0.0, 0.0), (0.4, 0.3, 90.0), (-0.5, -0.2, 200.0)],
                         [(0.3, -0.04), (0.7, 0.5), (-0.8, 0.4), (0.2, 0.8)], side=2.0,
                         duration=3.0, **sections)


def genome_and_weights(seed: int = 7, rows: int = 3):
    genome = Genome(FeatureSpec(blobs=2), (6,), "wheels")
    return genome, np.random.default_rng(seed).normal(0.0, 1.0, (rows, genome.size))


def test_a_population_batch_gives_each_trial_what_its_genome_gives_alone():
    genome, weights = genome_and_weights()
    trial_genome = np.array([1, 0, 2, 1])
    seeds = [11, 12, 13, 14]
    sc = scene()
    whole = Simulation(sc, 1, seeds, controller_factory=lambda ctx: Mlp.population(
        genome, weights, trial_genome, ctx)).run()
    for b, g in enumerate(trial_genome):
        row = weights[g:g + 1]
        alone = Simulation(sc, 1, [seeds[b]], controller_factory=lambda ctx, row=row:
                           Mlp.population(genome, row, np.zeros(1, np.int64), ctx)).run()
        assert same_results(whole.trials_part(slice(b, b + 1), 1), alone) == []
    # different genomes drive differently (the rows reach the kernel)
    assert not np.array_equal(whole.final_poses[0], whole.final_poses[1])


def test_the_many_steps_kernel_equals_stepping_with_act():
    genome, weights = genome_and_weights(seed=3, rows=2)
    trial_genome = np.array([0, 1])

    def factory(ctx):
        return Mlp.population(genome, weights, trial_genome, ctx)
    compiled = Simulation(scene(), 1, [5, 6], controller_factory=factory)
    assert compiled._compiled_run()
    got = compiled.run()
    stepped = Simulation(scene(), 1, [5, 6], controller_factory=factory)
    while not stepped.truncated:
        stepped.step(stepped.controller.act(stepped.observation))
    assert same_results(stepped.result(), got) == []
    start = Simulation(scene(), 1, [5, 6]).state.poses
    assert np.abs(got.final_poses[..., :2] - start[..., :2]).max() > 0.01  # they moved


# --- the genome file ---------------------------------------------------------------

def test_save_and_load_give_back_the_same_genome(tmp_path):
    saved = Genome(SPEC, (4, 3), "vw").with_weights(
        np.random.default_rng(1).normal(size=Genome(SPEC, (4, 3)).size), generation=12,
        sigma=0.25, note="ok")
    path = saved.save(tmp_path / "best.npz")
    back = load_genome(path)
    assert back.features == SPEC and back.hidden == (4, 3) and back.action == "vw"
    assert back.layers == (SPEC.size, 4, 3, 2)
    assert back.weights.tobytes() == saved.weights.tobytes()
    assert back.meta == {"generation": 12, "sigma": 0.25, "note": "ok"}
    assert [p.name for p in tmp_path.iterdir()] == ["best.npz"]  # no temporary left


def test_numpy_numbers_in_meta_are_saved_as_json(tmp_path):
    genome = Genome(FeatureSpec(), (2,)).with_weights(
        np.zeros(Genome(FeatureSpec(), (2,)).size), generation=np.int64(4),
        fitness=np.float32(0.5), best=np.array([1, 2]))
    back = load_genome(genome.save(tmp_path / "g.npz"))
    assert back.meta == {"generation": 4, "fitness": 0.5, "best": [1, 2]}
    with pytest.raises(TypeError, match="JSON"):
        genome.with_weights(genome.weights, where=object()).save(tmp_path / "h.npz")


def test_with_weights_refuses_the_wrong_count():
    with pytest.raises(ValueError, match="weights"):
        Genome(SPEC, (4,)).with_weights(np.zeros(3))


def _write(path: Path, **arrays) -> Path:
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


def good_arrays() -> dict:
    genome = Genome(FeatureSpec(), (3,))
    return dict(format=np.int64(1), weights=np.zeros(genome.size),
                layers=np.array(genome.layers, np.int64), features=FeatureSpec().array(),
                action=np.str_("wheels"), meta=np.str_("{}"))


@pytest.mark.parametrize("case, change, message", [
    ("missing", None, "does not exist"),
    ("not npz", b"not a zip at all", "is not a swarmforage genome"),
    ("no weights", {"weights": None}, "is not a swarmforage genome"),
    ("version", {"format": np.int64(99)}, "is genome format 99"),
    ("layers", {"layers": np.array([5, 3, 2])}, "inconsistent layers"),
    ("outputs", {"layers": np.array([22, 3, 3]), "weights": np.zeros(81)},
     "inconsistent layers"),
    ("empty layer", {"layers": np.array([22, 0, 2]), "weights": np.zeros(2)},
     "inconsistent layers"),
    ("matrix", {"weights": np.zeros((1, 77))}, "inconsistent layers"),
    ("negative blobs", {"features": np.array([1, -1, 1, 0, 0, 0, 0])}, "blobs is -1"),
    ("flag", {"features": np.array([2, 2, 1, 0, 0, 0, 0])}, "proximity must be 0 or 1"),
    ("ground", {"features": np.array([1, 2, 1, 9, 0, 0, 0])}, "ground is 9"),
    ("short spec", {"features": np.array([1, 2, 1])}, "not 7 integers"),
    ("float spec", {"features": np.ones(7)}, "not 7 integers"),
    ("weights", {"weights": np.zeros(7)}, "inconsistent layers"),
    ("action", {"action": np.str_("torque")}, "inconsistent layers"),
])
def test_a_bad_genome_file_is_a_config_error_at_the_option(tmp_path, case, change, message):
    path = tmp_path / "best.npz"
    if isinstance(change, bytes):
        path.write_bytes(change)
    elif change is not None:
        arrays = {**good_arrays(), **change}
        _write(path, **{k: v for k, v in arrays.items() if v is not None})
    with pytest.raises(ConfigError) as err:
        load_genome(path)
    assert err.value.key == "controller.options.genome"
    assert message in str(err.value) and str(path) in str(err.value)


def test_a_genome_wanting_more_blobs_than_the_camera_keeps_is_refused(tmp_path):
    genome = Genome(FeatureSpec(blobs=5), (3,)).with_weights(
        np.zeros(Genome(FeatureSpec(blobs=5), (3,)).size))
    ctx = ControllerContext(1, 2, 0.05, TrialRandom(np.array([1])), NO_DETECTION,
                            CameraSpec(max_blobs=4))
    with pytest.raises(ConfigError, match="camera.max_blobs") as err:
        Mlp(MlpOptions(genome="x"), ctx, genome=genome)
    assert err.value.key == "controller.options.genome"


def test_a_scenario_whose_camera_keeps_fewer_blobs_is_refused_before_any_run(tmp_path):
    genome = Genome(FeatureSpec(blobs=3), (3,))
    genome.with_weights(np.zeros(genome.size)).save(tmp_path / "best.npz")
    path = tmp_path / "few.toml"
    path.write_text(SCENARIO.replace("[controller]", "[camera]\nmax_blobs = 2\n[controller]"))
    with pytest.raises(ConfigError, match="camera.max_blobs is 2") as err:
        load_scenario(path)
    assert err.value.key == "controller.options.genome"
    result = invoke("run", path, "--out", tmp_path / "out", "--no-figures")
    assert result.exit_code == 2 and "max_blobs" in result.output
    assert not (tmp_path / "out").exists()
    grouped = tmp_path / "grouped.toml"
    grouped.write_text(SCENARIO.replace("[controller]", "[camera]\nmax_blobs = 2\n"
                                        '[[robots.groups]]\nname = "a"\ncount = 3\n'
                                        'controller = "mlp"\n'
                                        'options = { genome = "best.npz" }\n[controller]')
                       .replace('name = "mlp"\noptions = { genome = "best.npz" }\n',
                                'name = "marconi2019"\n'))
    with pytest.raises(ConfigError) as err:
        load_scenario(grouped)
    assert err.value.key == "robots.groups[0].options.genome"


def test_a_python_genome_with_an_unusable_spec_is_refused():
    genome = Genome(FeatureSpec(proximity=2), (3,))
    with pytest.raises(ConfigError, match="proximity must be 0 or 1"):
        Mlp.population(genome, np.zeros((1, genome.size)), np.zeros(1, np.int64),
                       context(1, 2))


# --- the routes that name it --------------------------------------------------------

SCENARIO = """\
name = "learned"
[arena]
side = 1.5
[disks]
count = 10
[robots]
count = 3
random_rounds = 1
[controller]
name = "mlp"
options = { genome = "best.npz" }
[run]
duration = 2.0
trials = 2
"""


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> Path:
    """A scenario beside its genome file (``best.npz``)."""
    folder = tmp_path_factory.mktemp("learned")
    genome, weights = genome_and_weights(seed=5, rows=1)
    genome.with_weights(weights[0], generation=3).save(folder / "best.npz")
    (folder / "learned.toml").write_text(SCENARIO)
    return folder / "learned.toml"


def test_a_scenario_names_it_with_a_genome_beside_the_file(learned, tmp_path):
    from swarmforage import step
    sc = load_scenario(learned)
    assert sc.controller.options["genome"] == str(learned.parent / "best.npz")
    assert step.runs_compiled(sc)
    api = simulate(sc, 1)
    out = tmp_path / "run"
    result = invoke("run", learned, "--out", out, "--no-figures", "--record", "all")
    assert result.exit_code == 0, result.output
    import pandas as pd
    trials = pd.read_parquet(out / "trials.parquet")
    assert len(trials) == 2
    assert np.array_equal(trials["collected"].to_numpy(), api.counts[:, -1])
    manifest = json.loads((out / "manifest.json").read_text())
    genome = manifest["controllers"]["learned"]["files"]["genome"]
    npz = learned.parent / "best.npz"
    assert genome == {"path": str(npz),
                      "sha256": hashlib.sha256(npz.read_bytes()).hexdigest()}
    recordings = sorted((out / "recordings").glob("*.npz"))
    assert recordings
    html = tmp_path / "replay.html"
    shown = invoke("replay", recordings[0], "-o", html)
    assert shown.exit_code == 0, shown.output
    assert html.stat().st_size > 1000


def test_rerun_gives_the_same_numbers_and_refuses_a_changed_genome(tmp_path):
    genome, weights = genome_and_weights(seed=8, rows=2)
    genome.with_weights(weights[0]).save(tmp_path / "best.npz")
    (tmp_path / "learned.toml").write_text(SCENARIO)
    first = invoke("run", tmp_path / "learned.toml", "--out", tmp_path / "a", "--no-figures")
    assert first.exit_code == 0, first.output
    again = invoke("rerun", tmp_path / "a", "--out", tmp_path / "b")
    assert again.exit_code == 0, again.output
    assert (tmp_path / "a" / "trials.parquet").read_bytes() == \
        (tmp_path / "b" / "trials.parquet").read_bytes()
    genome.with_weights(weights[1]).save(tmp_path / "best.npz")
    refused = invoke("rerun", tmp_path / "a", "--out", tmp_path / "c")
    assert refused.exit_code == 2
    assert "controller.options.genome" in refused.output
    assert "changed since the run" in refused.output and not (tmp_path / "c").exists()
    resumed = invoke("run", tmp_path / "learned.toml", "--out", tmp_path / "a",
                     "--no-figures", "--resume")
    assert resumed.exit_code == 2 and "files.genome.sha256" in resumed.output


def test_without_compiling_it_gives_the_compiled_numbers(learned, tmp_path):
    """``NUMBA_DISABLE_JIT=1`` runs its decision as plain Python (to debug it)."""
    args = ["run", str(learned), "--trials", "1", "--duration", "1", "--no-figures",
            "--record", "all"]
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    subprocess.run([sys.executable, "-m", "swarmforage.cli", *args, "--out",
                    str(tmp_path / "python")], check=True, env=env, capture_output=True,
                   timeout=600)
    compiled = invoke(*args, "--out", tmp_path / "compiled")
    assert compiled.exit_code == 0, compiled.output
    [plain] = (tmp_path / "python" / "recordings").glob("*.npz")
    with np.load(plain) as a, np.load(tmp_path / "compiled" / "recordings" / plain.name) as b:
        assert sorted(a.files) == sorted(b.files) and "poses" in a.files
        for name in a.files:
            assert np.array_equal(a[name], b[name]), name
        assert np.ptp(a["poses"][..., :2], axis=1).max() > 0.005  # (B, T, N, 3): they moved


def test_a_missing_genome_exits_2_naming_file_and_key_and_writes_nothing(tmp_path):
    (tmp_path / "learned.toml").write_text(SCENARIO)
    out = tmp_path / "out"
    result = invoke("run", tmp_path / "learned.toml", "--out", out, "--no-figures")
    assert result.exit_code == 2
    assert "controller.options.genome" in result.output
    assert str(tmp_path / "best.npz") in result.output
    assert not out.exists()


def test_a_small_sweep_over_a_learned_scenario(learned, tmp_path):
    sweep = learned.parent / "sweep.toml"
    sweep.write_text('base = "learned.toml"\ntrials = 1\n[set]\nrun.duration = 1.0\n'
                     "[axes]\nrobots.count = [1, 2]\n")
    result = invoke("sweep", sweep, "--out", tmp_path / "out", "--workers", "1",
                    "--no-figures")
    assert result.exit_code == 0, result.output
    assert "2/2 cells" in result.stderr


def test_a_mixed_swarm_runs_an_mlp_group_beside_a_marconi_group(learned):
    text = SCENARIO.replace(
        'random_rounds = 1\n',
        'random_rounds = 1\n[[robots.groups]]\nname = "learned"\ncount = 2\n'
        'controller = "mlp"\noptions = { genome = "best.npz" }\n'
        '[[robots.groups]]\nname = "paper"\ncount = 1\ncontroller = "marconi2019"\n'
    ).replace('[controller]\nname = "mlp"\noptions = { genome = "best.npz" }\n', "")
    path = learned.parent / "mixed.toml"
    path.write_text(text)
    sc = load_scenario(path)
    assert [g.controller.name for g in sc.robot_groups] == ["mlp", "marconi2019"]
    result = simulate(sc, 1)
    assert result.final_poses.shape == (2, 3, 3)
    alone = simulate(load_scenario(learned), 1)
    assert not np.array_equal(result.final_poses, alone.final_poses)
