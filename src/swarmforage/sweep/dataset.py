"""The results folder of a sweep: a manifest and one Parquet dataset of per-trial rows.

Layout::

    manifest.json                         what was run: version, the sweep (plan.sweep), every
                                          cell's resolved scenario, every trial's seed; status
                                          "running" until every task is saved and reported
    trials/cell=0003/r1-t0-9-<seeds>.parquet
                                          one file per finished task: its trials' rows
    summary.json, summary.md, figures/    the sweep's report

``trials/`` is a Hive-partitioned dataset: ``pandas.read_parquet(folder / "trials")`` reads
it whole, with ``cell`` from the partition. Every file is written atomically
(:func:`~swarmforage.storage.write_parquet`), so a task counts as finished exactly when its
file exists, and a rerun of the sweep simulates only the tasks without one.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import pandas as pd

from ..experiment import manifest
from ..scenario import Scenario
from ..storage import MANIFEST, ResultsDir, ResultsDirError, plan_scenarios, write_parquet
from .spec import Sweep
from .tasks import Task

TRIALS = "trials"


def sweep_manifest(sweep: Sweep, tasks: list[Task]) -> dict:
    """A run's manifest (:func:`swarmforage.experiment.manifest`) for the cells' scenarios,
    with the sweep in ``plan.sweep`` and the sweep file it came from."""
    out = manifest([c.scenario for c in sweep.cells], [t.batch for t in tasks])
    out["plan"]["sweep"] = sweep.to_plan()
    return {**out, "sweep_file": sweep.source}


def task_path(folder: Path, task: Task) -> Path:
    return folder / TRIALS / f"cell={task.cell.index:04d}" / f"{task.name}.parquet"


def has_task(folder: Path, task: Task) -> bool:
    return task_path(folder, task).exists()


def write_task(folder: Path, task: Task, rows: pd.DataFrame) -> None:
    write_parquet(task_path(folder, task), rows)


def read_trials(folder: Path) -> pd.DataFrame:
    """Every saved trial row, ordered by cell, round and trial; ``cell`` as an integer."""
    frame = pd.read_parquet(folder / TRIALS)
    frame["cell"] = frame["cell"].astype("int64")
    columns = ["cell", *(c for c in frame.columns if c != "cell")]
    return frame[columns].sort_values(["cell", "round", "trial"], ignore_index=True)


def is_sweep_folder(path: Path) -> bool:
    """Whether ``path`` holds a sweep's results (rather than a run's)."""
    try:
        return "sweep" in ResultsDir.open(path).manifest["plan"]
    except ResultsDirError:
        return False


@dataclass
class SweepResults:
    """A finished sweep as data: the manifest and ``trials`` (:func:`read_trials`)."""

    path: Path
    manifest: dict
    trials: pd.DataFrame

    @property
    def plan(self) -> dict:
        """The sweep as run (:meth:`swarmforage.sweep.spec.Sweep.to_plan`)."""
        return self.manifest["plan"]["sweep"]

    @cached_property
    def scenarios(self) -> dict[str, Scenario]:
        """Each cell's resolved scenario, by name, in cell order."""
        return plan_scenarios(self.manifest, str(self.path / MANIFEST))


def load_sweep_results(path: str | Path) -> SweepResults:
    """The saved results of a completed sweep in ``path``."""
    folder = ResultsDir.open(path)
    if "sweep" not in folder.manifest["plan"]:
        raise ResultsDirError(f"{folder.path} holds a run, not a sweep")
    if not folder.complete:
        raise ResultsDirError(f"{folder.path} holds an unfinished sweep: finish it first by "
                              "running the same `swarmforage sweep` command again")
    return SweepResults(folder.path, folder.manifest, read_trials(folder.path))
