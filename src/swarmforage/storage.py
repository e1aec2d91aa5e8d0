"""The results folder of one run: manifest, per-batch results, combined tables.

Layout::

    manifest.json          what was run: version, resolved scenarios, seeds, times, host;
                           "status" is "running" until every trial is saved
    batches/*.parquet      one trials and one counts file per finished batch (resume unit)
    recordings/*.npz       step-by-step recordings of the trials asked for (``--record``)
    trials.parquet         one row per trial (written when the run completes)
    counts.parquet         collected-count time series, one row per trial and time step
    trials.csv, counts.csv the same as CSV, on request

Every file is written to a hidden temporary file and renamed into place (``os.replace``), so
an interrupted run never leaves a file that looks complete: a batch counts as finished only
once its trials file exists, and the combined tables appear only when the run completes.
"""

from __future__ import annotations

import json
import os
import re
import reprlib
import shutil
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd

from .recording import Recording
from .scenario import Scenario, scenario_from_dict

MANIFEST = "manifest.json"
BATCHES = "batches"
RECORDINGS = "recordings"
TABLES = ("trials", "counts")


class ResultsDirError(Exception):
    """A results folder that cannot be used as asked; the message says what to do instead."""


def slug(name: str) -> str:
    """``name`` made safe as part of a file name (scenario names are free text)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "scenario"


def write_atomic(path: Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` on a hidden temporary file next to ``path``, then rename it to
    ``path``: readers see the old file or the whole new one, never half of it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    # Hidden, named like Recording.save's: a results folder holds no other hidden files.
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_text(path: Path, text: str) -> Path:
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_json(path: Path, data: Any) -> Path:
    return write_text(path, json.dumps(data, indent=2) + "\n")


def write_parquet(path: Path, frame: pd.DataFrame) -> Path:
    return write_atomic(path, lambda tmp: frame.to_parquet(tmp, index=False))


def first_difference(old: Any, new: Any, key: str = "") -> tuple[str, Any, Any] | None:
    """(dotted key, old value, new value) of the first place where two JSON-like values
    differ, else None.

    >>> first_difference({"run": {"trials": 2}}, {"run": {"trials": 3}})
    ('run.trials', 2, 3)
    """
    if isinstance(old, dict) and isinstance(new, dict):
        pairs = [(f"{key}.{k}" if key else k, old.get(k), new.get(k))
                 for k in sorted(set(old) | set(new))]
    elif isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        pairs = [(f"{key}[{i}]", a, b) for i, (a, b) in enumerate(zip(old, new))]
    else:
        return None if old == new else (key, old, new)
    return next(filter(None, (first_difference(a, b, k) for k, a, b in pairs)), None)


def _brief(value: Any) -> str:
    """A plan value short enough for a one-line message: a list of tables by its length."""
    if isinstance(value, list) and any(isinstance(v, dict) for v in value):
        return f"a list of {len(value)}"
    short = reprlib.Repr()
    short.maxstring = short.maxother = 40
    return short.repr(value)


class ResultsDir:
    """One run's folder. Open it with :meth:`create` (a new or resumed run) or :meth:`open`
    (saved results)."""

    def __init__(self, path: Path, manifest: dict) -> None:
        self.path = path
        self.manifest = manifest

    @classmethod
    def create(cls, path: str | Path, manifest: dict, *, resume: bool = False,
               overwrite: bool = False) -> "ResultsDir":
        """Prepare ``path`` for the run described by ``manifest`` (a JSON-ready dict whose
        ``plan`` says what is run). Refuses a folder that already holds results unless
        ``resume`` (same plan: keep finished batches) or ``overwrite`` (delete them)."""
        path = Path(path)
        if resume and overwrite:
            raise ResultsDirError("choose one of --resume and --overwrite")
        old = cls._existing_manifest(path)
        if old is not None and overwrite:
            shutil.rmtree(path)
        elif old is not None and resume:
            diff = first_difference(old.get("plan"), manifest["plan"])
            if diff is not None:
                key, was, asked = diff
                raise ResultsDirError(
                    f"{path} holds a run made with other settings ({key} is {_brief(was)} "
                    f"there, {_brief(asked)} now): resume with the same options, or use "
                    "--overwrite or another --out")
            manifest = {**old, "status": "running",
                        "resumed": [*old.get("resumed", []), manifest["started"]]}
        elif old is not None:
            state = "a complete" if old.get("status") == "complete" else "an unfinished"
            raise ResultsDirError(f"{path} already holds {state} run: add --resume to finish "
                                  "or reuse it, --overwrite to replace it, or choose another "
                                  "--out")
        folder = cls(path, manifest)
        folder.remove_temporary_files()
        write_json(path / MANIFEST, manifest)
        return folder

    @staticmethod
    def _existing_manifest(path: Path) -> dict | None:
        if not path.exists():
            return None
        if not path.is_dir():
            raise ResultsDirError(f"{path} is a file; choose a folder for --out")
        if (path / MANIFEST).exists():
            return json.loads((path / MANIFEST).read_text())
        if any(path.iterdir()):
            raise ResultsDirError(f"{path} is not empty and holds no {MANIFEST}; it is not a "
                                  "swarmforage results folder, so choose another --out")
        return None

    @classmethod
    def open(cls, path: str | Path) -> "ResultsDir":
        """Saved results; refuses a folder without a manifest."""
        path = Path(path)
        if not (path / MANIFEST).exists():
            raise ResultsDirError(f"{path} holds no {MANIFEST}: give the folder a run wrote "
                                  "(its --out)")
        return cls(path, json.loads((path / MANIFEST).read_text()))

    def remove_temporary_files(self) -> None:
        """Delete the temporary (hidden) files a killed run left behind."""
        for tmp in self.path.rglob(".*"):
            tmp.unlink()

    # -- batches ----------------------------------------------------------------------------
    def batch_path(self, key: str, table: str) -> Path:
        return self.path / BATCHES / f"{key}.{table}.parquet"

    def has_batch(self, key: str) -> bool:
        """Whether batch ``key`` finished (its trials file, written last, exists)."""
        return self.batch_path(key, "trials").exists()

    def write_batch(self, key: str, trials: pd.DataFrame, counts: pd.DataFrame,
                    recording: Recording | None = None) -> None:
        """Save one finished batch (and its recording, as ``recordings/KEY.npz``); the
        trials file goes last and marks it finished."""
        if recording is not None:
            (self.path / RECORDINGS).mkdir(exist_ok=True)
            recording.save(self.path / RECORDINGS / f"{key}.npz")
        write_parquet(self.batch_path(key, "counts"), counts)
        write_parquet(self.batch_path(key, "trials"), trials)

    def combine(self, keys: Iterable[str], *, csv: bool) -> None:
        """Combine the finished batches ``keys`` (in that order) into the run's tables."""
        keys = list(keys)
        for table in TABLES:
            frame = pd.concat([pd.read_parquet(self.batch_path(k, table)) for k in keys],
                              ignore_index=True)
            write_parquet(self.path / f"{table}.parquet", frame)
            if csv:
                write_atomic(self.path / f"{table}.csv",
                             lambda tmp, f=frame: f.to_csv(tmp, index=False))

    def mark_complete(self, finished: str) -> None:
        """Record that every artefact of the run is written (the last write of a run)."""
        self.manifest = {**self.manifest, "status": "complete", "finished": finished}
        write_json(self.path / MANIFEST, self.manifest)

    def results(self) -> "Results":
        """The combined tables as a :class:`Results`."""
        return Results(self.path, self.manifest,
                       *(pd.read_parquet(self.path / f"{t}.parquet") for t in TABLES))

    @property
    def scenarios(self) -> dict[str, Scenario]:
        """The resolved scenarios of the run, by name, in run order."""
        return plan_scenarios(self.manifest, str(self.path / MANIFEST))

    @property
    def complete(self) -> bool:
        return self.manifest.get("status") == "complete"


@dataclass
class Results:
    """A finished run as data frames: what :func:`~swarmforage.experiment.run_experiment`
    returns and :func:`load_results` reads back.

    - ``trials``: one row per trial: scenario, round, trial, seed, collected (by the
      foraging time), collected_final (at the end), aggregated (robots in groups at the end)
    - ``counts``: scenario, round, trial, time [s], collected
    - ``manifest``: the run's manifest (``manifest["plan"]`` re-makes it)
    """

    path: Path
    manifest: dict
    trials: pd.DataFrame
    counts: pd.DataFrame

    @cached_property
    def scenarios(self) -> dict[str, Scenario]:
        """The resolved scenarios of the run, by name, in run order."""
        return plan_scenarios(self.manifest, str(self.path / MANIFEST))


def plan_scenarios(manifest: dict, source: str) -> dict[str, Scenario]:
    """The resolved scenarios a manifest's ``plan`` holds, by name, in run order."""
    return {s["name"]: scenario_from_dict(s, source) for s in manifest["plan"]["scenarios"]}


def load_results(path: str | Path) -> Results:
    """The saved results of a completed run in ``path``."""
    folder = ResultsDir.open(path)
    if not folder.complete:
        raise ResultsDirError(f"{folder.path} holds an unfinished run: finish it first with "
                              "the same command and --resume")
    return folder.results()
