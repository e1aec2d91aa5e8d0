"""A user's compiled controller runs inside the many-steps kernel, with the same bits as
stepping it from Python, and compiles once per machine (numba's cache)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

from swarmforage import Simulation, step
from swarmforage.checks import same_results

from conftest import make_scenario

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "controllers" / "homing.py"


def load_example():
    spec = importlib.util.spec_from_file_location("homing_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def homing_factory(module, **options):
    return lambda context: module.Homing(module.HomingOptions(**options), context)


SCENE = make_scenario([(0.0, 0.0, 0.0), (0.5, 0.3, 90.0), (-0.6, -0.2, 200.0)],
                      [(0.3, -0.04), (0.8, 0.5), (-0.9, 0.4), (0.2, 0.9)], side=2.0,
                      duration=6.0)


def test_a_user_compiled_controller_runs_in_the_kernel_with_the_stepped_bits(monkeypatch):
    module = load_example()
    factory = homing_factory(module, gain=10.0)
    monkeypatch.setattr(step, "CHUNK_STEPS", 40)
    compiled = Simulation(SCENE, 1, [3, 4, 5], controller_factory=factory)
    assert compiled._compiled_run()
    calls = []
    got = compiled.run(progress=calls.append)
    assert calls == [40, 40, 40]  # three compiled calls, not one call a step
    stepped = Simulation(SCENE, 1, [3, 4, 5], controller_factory=factory)
    while not stepped.truncated:
        stepped.step(stepped.controller.act(stepped.observation))
    ref = stepped.result()
    assert same_results(ref, got) == []
    assert set(np.unique(got.final_state)) <= {0, 1, 2}
    assert got.counts[:, -1].max() > 0  # it homes on disks and collects some


def test_its_options_reach_the_compiled_decision():
    module = load_example()
    still = Simulation(SCENE, 1, [3], controller_factory=homing_factory(
        module, speed=0.0, gain=0.0, wander=0.0)).run()
    start = Simulation(SCENE, 1, [3]).state.poses
    assert np.array_equal(still.final_poses[..., :2], start[..., :2])  # nobody moved
    np.testing.assert_allclose(np.exp(1j * still.final_poses[..., 2]),
                               np.exp(1j * start[..., 2]))  # headings wrapped to (-pi, pi]


def test_a_second_process_loads_it_from_numbas_cache(tmp_path):
    """The first use compiles the kernels for this controller; a later process finds them
    in the cache and compiles nothing (numba reports no compilation)."""
    code = f"""
import importlib.util, sys, time
from numba.core import event
spec = importlib.util.spec_from_file_location("homing_example", {str(EXAMPLE)!r})
module = importlib.util.module_from_spec(spec); sys.modules[spec.name] = module
spec.loader.exec_module(module)
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_compiled_controller import SCENE, homing_factory
from swarmforage import Simulation
compiled = []
class Listener(event.Listener):
    def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__name__)
    def on_end(self, ev): pass
sim = Simulation(SCENE, 1, [1], controller_factory=homing_factory(module))
with event.install_listener("numba:compile", Listener()):
    sim.run(1.0)
print(len(compiled))
"""
    for _ in range(2):  # the first may compile (or find what another test compiled)
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              check=True)
    assert int(done.stdout.split()[-1]) == 0, done.stdout


def test_named_by_a_scenario_file_it_runs_compiled_from_the_command_line(tmp_path):
    """``controller.name = "homing.py:Homing"`` beside the scenario: the run takes the
    compiled loop (one process, no pool) and ``rerun`` gives the same tables."""
    from click.testing import CliRunner

    from swarmforage import load_scenario
    from swarmforage.cli import main
    (tmp_path / "homing.py").write_text(EXAMPLE.read_text())
    (tmp_path / "mine.toml").write_text(
        'name = "mine"\n[arena]\nside = 1.5\n[disks]\ncount = 10\n[robots]\ncount = 3\n'
        'random_rounds = 1\n[controller]\nname = "homing.py:Homing"\n'
        '[controller.options]\ngain = 9.0\n[run]\nduration = 2.0\ntrials = 2\n')
    assert step.runs_compiled(load_scenario(tmp_path / "mine.toml"))
    runner = CliRunner()
    first = runner.invoke(main, ["run", str(tmp_path / "mine.toml"), "--out",
                                 str(tmp_path / "a"), "--no-figures"], catch_exceptions=False)
    assert first.exit_code == 0, first.output
    again = runner.invoke(main, ["rerun", str(tmp_path / "a"), "--out", str(tmp_path / "b")],
                          catch_exceptions=False)
    assert again.exit_code == 0, again.output
    import pandas as pd
    for table in ("trials.parquet", "counts.parquet"):
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "a" / table),
                                      pd.read_parquet(tmp_path / "b" / table))
