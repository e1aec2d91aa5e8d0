"""Judging genomes: trials of a scenario, one metric per trial, in-process or on Dask.

A *task* is some genomes and the seeds each is run on: for the mlp kind one
:class:`~swarmforage.engine.Simulation` batch runs every (genome, seed) pair at once
(:meth:`~swarmforage.controllers.mlp.Mlp.population`); for the options kind each genome is
its own scenario and batch. Trials are independent (a trial's numbers depend only on its
seed), so a generation gives the same values bit for bit however it is cut into tasks
and wherever they run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..controllers.mlp import Mlp
from ..controllers.plugins import PluginSource, provide, source_of
from ..engine import Simulation
from ..learn.genome import Genome
from ..metrics import get_metric
from ..scenario import Scenario
from ..schema import from_mapping
from ..sweep.tasks import controller_names

if TYPE_CHECKING:
    from distributed import Client


@dataclass(frozen=True)
class Job:
    """Trials to run: ``scenario`` (each genome's, for the options kind) on every seed of
    ``seeds``; with ``genome``, the mlp network of each row of ``weights`` instead of the
    scenario's controller."""

    scenarios: tuple[Scenario, ...]
    seeds: np.ndarray
    genome: Genome | None = None
    weights: np.ndarray | None = None

    @property
    def rows(self) -> int:
        return len(self.weights) if self.genome is not None else len(self.scenarios)


def metric_value(scenario: Scenario, metric: str, result) -> np.ndarray:
    """``(B,)`` the metric route ``metric`` of each trial of ``result`` (its options from
    the scenario's ``metrics.options``)."""
    cls = get_metric(metric, "fitness.metric")
    options = from_mapping(cls.Options, scenario.metrics.options.get(cls.name, {}),
                           f"metrics.options.{cls.name}")
    values = np.asarray(cls(options, scenario).trial(result), dtype=np.float64)
    if values.shape != (result.seeds.size,):
        raise ValueError(f"metric {metric!r} gave values of shape {values.shape}, not one "
                         f"per trial ({result.seeds.size})")
    return values


def run_job(job: Job, metric: str, round_number: int,
            sources: tuple[PluginSource, ...] = ()) -> np.ndarray:
    """What a worker runs: ``(rows, seeds)`` metric values. ``sources``: the plug-in
    files (controller, metric) the job names, imported here."""
    for source in sources:
        provide(source)
    n = job.seeds.size
    if job.genome is not None:
        rows = len(job.weights)
        trial_genome = np.repeat(np.arange(rows), n)
        sc = job.scenarios[0]
        sim = Simulation(sc, round_number, np.tile(job.seeds, rows),
                         controller_factory=lambda ctx: Mlp.population(
                             job.genome, job.weights, trial_genome, ctx))
        return metric_value(sc, metric, sim.run()).reshape(rows, n)
    return np.stack([metric_value(sc, metric, Simulation(sc, round_number, job.seeds).run())
                     for sc in job.scenarios])


def job_sources(scenario: Scenario, metric: str) -> tuple[PluginSource, ...]:
    """The plug-in files a worker needs: every group's controller's (the baseline of a
    mixed swarm runs them all) and the metric's (file routes)."""
    found = (*(source_of(name) for name in controller_names(scenario)),
             source_of(metric, "fitness.metric"))
    return tuple(s for s in found if s is not None)


def split(job: Job, parts: int) -> list[Job]:
    """``job`` cut into at most ``parts`` jobs of consecutive genome rows (or, with one
    row, of consecutive seeds), their values concatenated by :func:`join`."""
    if job.rows > 1:
        cuts = np.array_split(np.arange(job.rows), min(parts, job.rows))  # none empty
        if job.genome is not None:
            return [dataclasses.replace(job, weights=job.weights[c]) for c in cuts]
        return [dataclasses.replace(job, scenarios=tuple(job.scenarios[i] for i in c))
                for c in cuts]
    cuts = np.array_split(np.arange(job.seeds.size), min(parts, job.seeds.size))
    return [dataclasses.replace(job, seeds=job.seeds[c]) for c in cuts]


def join(job: Job, values: Sequence[np.ndarray]) -> np.ndarray:
    """The values of :func:`split`'s jobs as those of ``job``: ``(rows, seeds)``."""
    return np.concatenate(values, axis=0 if job.rows > 1 else 1)


class Runner:
    """Runs jobs in this process (``client`` None) or as Dask tasks, ``parts`` of them
    per job (default: one per worker thread of the cluster)."""

    def __init__(self, metric: str, round_number: int, sources: tuple[PluginSource, ...],
                 client: "Client | None" = None, parts: int | None = None) -> None:
        self.metric, self.round_number, self.sources = metric, round_number, sources
        self.client = client
        self.parts = parts

    def __call__(self, job: Job) -> np.ndarray:
        if self.client is None:
            return run_job(job, self.metric, self.round_number)
        parts = self.parts or max(1, sum(self.client.nthreads().values()))
        jobs = split(job, parts)
        futures = self.client.map(run_job, jobs, metric=self.metric,
                                  round_number=self.round_number, sources=self.sources,
                                  pure=False)
        return join(job, self.client.gather(futures))
