"""What one generation of ``swarmforage evolve`` costs:
``python -m benchmarks.evolve [--population 16] [--trials 10] [--duration 30] [--workers 2]``,
and what the shipped example costs whole: ``python -m benchmarks.evolve --example``.

A generation of the learning example's size (16 genomes of an 8-hidden mlp, 10 trials
each, 30 s, five e-pucks and 40 disks in the paper's arena, a random layout per trial),
judged in this process (one batch of 160 trials) and on a private local Dask cluster
(the generation cut into one task per worker). Genome-trials/s and robot-steps/s, after
a warm-up generation (compilation, the cluster's start). Numbers, not assertions: the
machine may be shared (the load average is printed).

``--example`` runs ``swarmforage evolve examples/learning/forage5.evolve.toml`` into a new
temporary folder, as a user would (the default local cluster; ``--fresh-cache``: with an
empty numba cache, so compiling is counted as on a fresh machine), and prints its wall
time, its first generation's and the held-out result.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
import os
import time
from pathlib import Path

import numpy as np

from swarmforage.evolve.fitness import Job, Runner
from swarmforage.learn.features import scenario_spec
from swarmforage.learn.genome import Genome
from swarmforage.scenario import load_scenario, scenario_from_dict
from swarmforage.sweep.cluster import dask_client

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "learning" / "forage5.toml"


def forage5(duration: float):
    """The learning example's world (examples/learning/forage5.toml), ``duration`` long."""
    data = load_scenario(EXAMPLE).to_dict()
    data["run"].update(duration=duration, foraging_time=duration)
    return scenario_from_dict(data)


def generation(scenario, population: int, trials: int) -> Job:
    genome = Genome(scenario_spec(scenario, blobs=2), (8,), "wheels")
    weights = np.random.default_rng(0).normal(0.0, 0.5, (population, genome.size))
    return Job((scenario,), np.arange(trials, dtype=np.int64), genome, weights)


def time_it(runner: Runner, job: Job, repeats: int) -> tuple[float, np.ndarray]:
    values = runner(job)  # warm up: compile, start the workers' numba
    start = time.perf_counter()
    for _ in range(repeats):
        again = runner(job)
    assert np.array_equal(again, values)
    return (time.perf_counter() - start) / repeats, values


def example(fresh_cache: bool) -> None:
    """The shipped example, whole, timed from outside (see the module docstring)."""
    spec = EXAMPLE.with_name("forage5.evolve.toml")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, **({"NUMBA_CACHE_DIR": f"{tmp}/numba"} if fresh_cache else {}))
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "swarmforage.cli", "evolve", str(spec),
                        "--out", f"{tmp}/out", "--quiet"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        with open(f"{tmp}/out/history.csv", newline="") as f:
            history = list(csv.DictReader(f))
        summary = json.loads(Path(f"{tmp}/out/evaluation.json").read_text())
    d = summary["difference"]
    print(f"example: {len(history)} generations, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.2f}, {'empty' if fresh_cache else 'existing'} numba cache")
    print(f"wall {wall / 60:.1f} min, first generation {float(history[0]['seconds']):.0f} s, "
          f"later ones {np.median([float(r['seconds']) for r in history[1:]]):.2f} s each")
    print(f"held-out ({summary['trials']} trials): evolved {summary['best']['mean']:.2f}, "
          f"baseline {summary['baseline']['mean']:.2f}, difference {d['mean']:+.2f} "
          f"[{d['low']:+.2f}, {d['high']:+.2f}]")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=16)
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--example", action="store_true",
                        help="time the shipped example instead, whole")
    parser.add_argument("--fresh-cache", action="store_true",
                        help="--example with an empty numba cache")
    args = parser.parse_args()
    if args.example:
        example(args.fresh_cache)
        return
    sc = forage5(args.duration)
    job = generation(sc, args.population, args.trials)
    steps = round(args.duration / sc.physics.dt)
    pairs = args.population * args.trials
    print(f"generation: {args.population} genomes x {args.trials} trials x "
          f"{args.duration:g} s, {sc.robots.count} robots, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.2f}")
    rows = []
    wall, reference = time_it(Runner("collected", 1, ()), job, args.repeats)
    rows.append(("in-process", wall))
    with dask_client(None, args.workers) as client:
        wall, values = time_it(Runner("collected", 1, (), client), job, args.repeats)
    assert np.array_equal(values, reference), "Dask and in-process values differ"
    rows.append((f"local cluster, {args.workers} workers", wall))
    print(f"{'where':<26} {'wall s':>8} {'genome-trials/s':>16} {'robot-steps/s':>14}")
    for where, wall in rows:
        print(f"{where:<26} {wall:>8.3f} {pairs / wall:>16.1f} "
              f"{pairs * steps * sc.robots.count / wall:>14,.0f}")


if __name__ == "__main__":
    main()
