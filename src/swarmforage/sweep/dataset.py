"""The results folder of a sweep: a manifest and one Parquet dataset per table.

Layout::

    manifest.json                         what was run: version, the sweep (plan.sweep), every
                                          cell's resolved scenario, every trial's seed; status
                                          "running" until every task is saved and reported
    trials/cell=0003/r1-t0-9-<seeds>.parquet
                                          one file per finished task: its trials' rows
                                          (with the cell's parameters as columns)
    robots/, events/, counts/             the same per task for the other tables of a run
                                          (:data:`swarmforage.metrics.TABLES`)
    tasks/cell=0003/r1-t0-9-<seeds>.json  its record, written after them: the task (cell,
                                          round, trials, seeds) and each file's SHA-256
    summary.json, summary.md, figures/    the sweep's report

Each table's folder is a Hive-partitioned dataset: ``pandas.read_parquet(folder /
"trials")`` reads it whole, with ``cell`` from the partition (:func:`read_table`); its
rows are those ``swarmforage run`` writes for the cell's scenario. Every file is written atomically
(:func:`~swarmforage.storage.write_parquet`). A task counts as finished only when its record
says it is this task of this sweep and its file still has the recorded checksum
(:func:`verified`): a truncated, emptied or copied-in file is simulated again, not trusted.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import pandas as pd
import pyarrow as pa

from ..experiment import manifest
from ..metrics import TABLES
from ..scenario import Scenario
from ..storage import (MANIFEST, ResultsDir, ResultsDirError, file_sha256, first_difference,
                       plan_scenarios, write_json, write_parquet)
from .spec import Sweep
from .tasks import Task

TRIALS = "trials"
TASKS = "tasks"


def open_folder(out: Path, manifest: dict, *, overwrite: bool) -> ResultsDir:
    """The results folder for the sweep whose manifest is ``manifest``: new, resumed, or
    (``overwrite``) started again; its cleanup removes only :mod:`~swarmforage.atomic`'s
    temporary names, so ``.gitignore``, ``.git/`` or a user's notes in ``--out`` stay. A
    complete folder of the same sweep is opened as it is, without marking it running: a
    rerun that then fails leaves it complete."""
    if not overwrite and (out / MANIFEST).is_file():
        old = ResultsDir.open(out)
        if old.complete and first_difference(old.manifest.get("plan"), manifest["plan"]) is None:
            old.remove_temporary_files()
            return old
    return ResultsDir.create(out, manifest, resume=not overwrite, overwrite=overwrite)


def sweep_manifest(sweep: Sweep, tasks: list[Task]) -> dict:
    """A run's manifest (:func:`swarmforage.experiment.manifest`) for the cells' scenarios,
    with the sweep in ``plan.sweep`` and the sweep file it came from."""
    out = manifest([c.scenario for c in sweep.cells], [t.batch for t in tasks])
    out["plan"]["sweep"] = sweep.to_plan()
    return {**out, "sweep_file": sweep.source}


def task_path(folder: Path, task: Task, table: str = TRIALS) -> Path:
    return folder / table / f"cell={task.cell.index:04d}" / f"{task.name}.parquet"


def record_path(folder: Path, task: Task) -> Path:
    return folder / TASKS / f"cell={task.cell.index:04d}" / f"{task.name}.json"


def _record(task: Task) -> dict:
    """What a task's record says it is: its cell, round, trials and seeds (the manifest's)."""
    b = task.batch
    return {"task": task.name, "cell": task.cell.index, "scenario": b.scenario.name,
            "round": b.round_number, "trials": [b.trials.start, b.trials.stop - 1],
            "seeds": [int(s) for s in b.seeds]}


def verified(folder: Path, task: Task) -> bool:
    """Whether ``task`` is saved: its record is this task's, and each of its files has
    the SHA-256 recorded when it was written (anything unreadable is simply not saved;
    a record from before the robots, events and counts tables lists only trials)."""
    try:
        record = json.loads(record_path(folder, task).read_text())
        files = record.get("files") if isinstance(record, dict) else None
        return (isinstance(files, dict) and set(files) == set(TABLES)
                and all(files[t] == file_sha256(task_path(folder, task, t)) for t in TABLES)
                and {k: record.get(k) for k in _record(task)} == _record(task))
    except (OSError, ValueError):
        return False


def write_task(folder: Path, task: Task, tables: dict[str, pd.DataFrame]) -> None:
    """Save a task's tables, then its record (which makes it count as saved)."""
    paths = {t: write_parquet(task_path(folder, task, t), tables[t]) for t in TABLES}
    files = {t: file_sha256(p) for t, p in paths.items()}
    write_json(record_path(folder, task), {**_record(task), "rows": len(tables[TRIALS]),
                                           "files": files})


#: How each table's rows are ordered (after the cell), a run's order.
_ORDER = {"trials": ["round", "trial"], "robots": ["round", "trial", "robot"],
          "events": ["round", "trial", "time"], "counts": ["round", "trial", "time"]}


def read_table(folder: Path, table: str = TRIALS) -> pd.DataFrame:
    """Every saved row of ``table`` (:data:`swarmforage.metrics.TABLES`), ordered by cell
    and as ``swarmforage run`` orders it; ``cell`` as an integer."""
    try:
        frame = pd.read_parquet(folder / table)
    except (OSError, pa.ArrowException) as err:
        raise ResultsDirError(f"{folder / table} holds an unreadable task file ({err}): run "
                              "the same `swarmforage sweep` command again to simulate it "
                              "again") from None
    frame["cell"] = frame["cell"].astype("int64")
    columns = ["cell", *(c for c in frame.columns if c != "cell")]
    return frame[columns].sort_values(["cell", *_ORDER[table]], ignore_index=True,
                                      kind="stable")


def read_trials(folder: Path) -> pd.DataFrame:
    """Every saved trial row, ordered by cell, round and trial (:func:`read_table`)."""
    return read_table(folder, TRIALS)


def is_sweep_folder(path: Path) -> bool:
    """Whether ``path`` holds a sweep's results (rather than a run's)."""
    try:
        return "sweep" in ResultsDir.open(path).manifest["plan"]
    except ResultsDirError:
        return False


@dataclass
class SweepResults:
    """A finished sweep as data: the manifest and ``trials`` (:func:`read_trials`); the
    other tables are read when first asked for (:func:`read_table`)."""

    path: Path
    manifest: dict
    trials: pd.DataFrame

    @cached_property
    def robots(self) -> pd.DataFrame:
        return read_table(self.path, "robots")

    @cached_property
    def events(self) -> pd.DataFrame:
        return read_table(self.path, "events")

    @cached_property
    def counts(self) -> pd.DataFrame:
        return read_table(self.path, "counts")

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
