"""The results folder of one run: manifest, per-batch results, combined tables.

Layout::

    manifest.json          what was run: version, resolved scenarios, seeds, times, host,
                           where each scenario's controller and metrics came from
                           ("controllers", "metrics": route, file, SHA-256; a
                           controller's option files, such as an mlp genome, under
                           "files"); "status" is "running" until every trial is saved
    batches/*.parquet      one file per table and finished batch (the resume unit),
    batches/*.json         and its record (identity and checksums), written last
    recordings/*.npz       step-by-step recordings of the trials asked for (``--record``)
    trials.parquet         one row per trial, a column per reported metric (written when
                           the run completes)
    robots.parquet         one row per trial and robot (with its group), a column per
                           per-robot metric
    events.parquet         one row per item event: item, group, robot, time, kind
    counts.parquet         the metrics' time series (collected, delivered), one row per
                           trial and time step
    *.csv                  the same as CSV, on request

Every file is written to a hidden temporary file and renamed into place (``os.replace``), so
an interrupted run never leaves a file that looks complete: a batch counts as finished only
once its record ``batches/KEY.json`` (written last: what the batch is, and a SHA-256 of each
of its files) exists and its files still match it, and the combined tables appear only when
the run completes. The manifest says it is one of ours (``format``, ``format_version``):
``--overwrite`` deletes nothing from a folder whose manifest is not, and even then only the
names a run writes.
"""

from __future__ import annotations

import hashlib
import json
import re
import reprlib
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa

from .atomic import is_temporary, write_atomic
from .errors import ConfigError
from .recording import Recording
from .scenario import Scenario, saved_scenario

MANIFEST = "manifest.json"
BATCHES = "batches"
RECORDINGS = "recordings"
#: The tables of a run (:mod:`swarmforage.metrics`); a version 2 folder has only
#: :data:`TABLES_V2`.
TABLES = ("trials", "robots", "events", "counts")
TABLES_V2 = ("trials", "counts")
#: The manifest's marker: a folder is a results folder only if its manifest carries it.
FORMAT = "swarmforage-results"
#: 2: the manifest records each scenario's controller origin ("controllers"); a version 1
#: manifest (without it) is still read. 3: the robots and events tables, and the metrics'
#: origins ("metrics").
FORMAT_VERSION = 3
READ_VERSIONS = (1, 2, 3)
#: What a run or a sweep writes at the top of its folder: the only names ``--overwrite``
#: deletes (in the folders, only files with the suffixes we write).
_OUR_FILES = (*(f"{t}.{ext}" for t in TABLES for ext in ("parquet", "csv")),
              "summary.json", "summary.md")
_OUR_FOLDERS = (BATCHES, RECORDINGS, "figures", *TABLES)
_OUR_SUFFIXES = (".parquet", ".json", ".npz", ".png", ".svg")
#: A batch that has none of its files: not an error, simply not run yet.
NOT_SAVED = "not saved"


class ResultsDirError(Exception):
    """A results folder that cannot be used as asked; the message says what to do instead."""


def slug(name: str) -> str:
    """``name`` made safe as part of a file name (scenario names are free text)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("._") or "scenario"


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
        ``resume`` (same plan: keep finished batches; a complete run stays complete, so a
        resume that fails leaves it as it was) or ``overwrite`` (delete what a run wrote)."""
        path = Path(path)
        if resume and overwrite:
            raise ResultsDirError("choose one of --resume and --overwrite")
        manifest = {"format": FORMAT, "format_version": FORMAT_VERSION, **manifest}
        old = cls._existing_manifest(path)
        if old is not None and overwrite:
            _remove_run_files(path)
        elif old is not None and resume:
            diff = first_difference(old.get("plan"), manifest["plan"])
            if diff is not None:
                key, was, asked = diff
                raise ResultsDirError(
                    f"{path} holds a run made with other settings ({key} is {_brief(was)} "
                    f"there, {_brief(asked)} now): resume with the same options, or use "
                    "--overwrite or another --out")
            _check_same_plugins(path, old, manifest)
            status = "complete" if old.get("status") == "complete" else "running"
            manifest = {**old, "format_version": FORMAT_VERSION, "status": status,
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
            return read_manifest(path)
        if any(path.iterdir()):
            raise ResultsDirError(f"{path} is not empty and holds no {MANIFEST}; it is not a "
                                  "swarmforage results folder, so choose another --out")
        return None

    @classmethod
    def open(cls, path: str | Path) -> "ResultsDir":
        """Saved results; refuses a folder without a manifest of ours."""
        path = Path(path)
        if not (path / MANIFEST).is_file():
            raise ResultsDirError(f"{path} holds no {MANIFEST}: give the folder a run wrote "
                                  "(its --out)")
        return cls(path, read_manifest(path))

    def remove_temporary_files(self) -> None:
        """Delete the temporary files a killed run of ours left behind (by their exact name
        pattern: other hidden files are not ours)."""
        for tmp in self.path.rglob("*"):
            if is_temporary(tmp.name) and tmp.is_file() and not tmp.is_symlink():
                tmp.unlink()

    # -- batches ----------------------------------------------------------------------------
    def batch_path(self, key: str, table: str) -> Path:
        return self.path / BATCHES / f"{key}.{table}.parquet"

    def _record_path(self, key: str) -> Path:
        return self.path / BATCHES / f"{key}.json"

    def batch_problem(self, key: str, identity: Any = None) -> str | None:
        """Why batch ``key`` does not count as finished (:data:`NOT_SAVED`: none of its
        files exist), or None when its record exists, describes ``identity`` (what the
        plan says the batch is) and every file it lists still has its checksum."""
        record_path = self._record_path(key)
        if not record_path.exists():
            stray = [p for p in (self.batch_path(key, t) for t in TABLES) if p.exists()]
            return f"{stray[0].name} has no record" if stray else NOT_SAVED
        try:
            record = json.loads(record_path.read_text(encoding="utf-8"))
            files, saved_identity = record["files"], record["batch"]
        except (OSError, ValueError, TypeError, KeyError):
            return f"{record_path.name} cannot be read"
        if saved_identity != identity:
            return f"{record_path.name} describes another batch"
        wanted = {f"{BATCHES}/{key}.{t}.parquet" for t in TABLES}
        if not isinstance(files, dict) or not wanted <= set(files):
            return f"{record_path.name} does not list the batch's tables"
        for name, digest in files.items():
            if file_sha256(self.path / name) != digest:
                return f"{name} is missing or differs from what was saved"
        return None

    def has_batch(self, key: str, identity: Any = None) -> bool:
        """Whether batch ``key`` finished and its files are intact (:meth:`batch_problem`)."""
        return self.batch_problem(key, identity) is None

    def write_batch(self, key: str, tables: dict[str, pd.DataFrame],
                    recording: Recording | None = None, identity: Any = None) -> None:
        """Save one finished batch's ``tables`` (one frame per name of :data:`TABLES`) and
        its recording (``recordings/KEY.npz``); its record, with ``identity`` and every
        file's checksum, goes last and marks it finished."""
        written = []
        if recording is not None:
            written.append(recording.save(self.path / RECORDINGS / f"{key}.npz"))
        written += [write_parquet(self.batch_path(key, t), tables[t]) for t in TABLES]
        files = {p.relative_to(self.path).as_posix(): file_sha256(p) for p in written}
        write_json(self._record_path(key), {"batch": identity, "files": files})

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
        """The combined tables as a :class:`Results`; a table that cannot be read is a
        :class:`ResultsDirError` that says how to re-make it. A folder written before the
        robots and events tables has None for them."""
        frames = {}
        old = self.manifest.get("format_version", 1) < 3
        for table in TABLES:
            file = self.path / f"{table}.parquet"
            if old and table not in TABLES_V2:
                frames[table] = None
                continue
            try:
                frames[table] = pd.read_parquet(file)
            except (OSError, ValueError, pa.ArrowException) as err:
                raise ResultsDirError(
                    f"{file} cannot be read ({type(err).__name__}: {err}): run the command "
                    "that made it again with --resume to re-make it from the batches") from None
        return Results(self.path, self.manifest, **frames)

    @property
    def scenarios(self) -> dict[str, Scenario]:
        """The resolved scenarios of the run, by name, in run order."""
        return plan_scenarios(self.manifest, str(self.path / MANIFEST))

    @property
    def complete(self) -> bool:
        return self.manifest.get("status") == "complete"


def _check_same_plugins(path: Path, old: dict, new: dict) -> None:
    """Refuse to resume a run whose controller or metric files differ from the ones it
    started with (older manifests recorded none: nothing to compare)."""
    for section, what in (("controllers", "controller"), ("metrics", "metric")):
        if section not in old:
            continue
        diff = first_difference(old[section], new.get(section))
        if diff is not None:
            key, was, asked = diff
            raise ResultsDirError(
                f"{path} holds a run made with another {what} ({section}.{key} is "
                f"{_brief(was)} there, {_brief(asked)} now): restore the {what}'s file, or "
                "use --overwrite or another --out")


def file_sha256(path: Path) -> str | None:
    """The file's SHA-256 (hex), None if it cannot be read."""
    try:
        with path.open("rb") as f:
            return hashlib.file_digest(f, "sha256").hexdigest()
    except OSError:
        return None


def is_ours(manifest: Any) -> bool:
    """Whether a parsed manifest is one a run of this package wrote (those of versions
    before the ``format`` marker said ``"package": "swarmforage", "format": 1``)."""
    return isinstance(manifest, dict) and (
        (manifest.get("format") == FORMAT and manifest.get("format_version") in READ_VERSIONS)
        or (manifest.get("package") == "swarmforage" and manifest.get("format") == 1))


def read_manifest(path: Path) -> dict:
    """The manifest of folder ``path``, checked to be one of ours with a plan; anything
    else is a one-line :class:`ResultsDirError`."""
    file = path / MANIFEST
    try:
        manifest = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ResultsDirError(f"{file} cannot be read ({err}): it is not a swarmforage "
                              "manifest, so this is not a results folder of ours") from None
    if not is_ours(manifest):
        raise ResultsDirError(f"{file} is not a swarmforage manifest (no \"format\": "
                              f"\"{FORMAT}\"), so this is not a results folder of ours: "
                              "nothing is changed there; choose another folder")
    plan = manifest.get("plan")
    if not (isinstance(plan, dict) and isinstance(plan.get("scenarios"), list)
            and all(isinstance(s, dict) for s in plan["scenarios"])):
        raise ResultsDirError(f"{file}: plan.scenarios is missing or not a list of tables: "
                              "the manifest is damaged")
    return manifest


def _remove_run_files(path: Path) -> None:
    """Delete what a run or sweep of ours wrote in ``path`` (its names, and in its folders
    the files with our suffixes), the manifest last; anything else stays."""
    for name in _OUR_FILES:
        if (path / name).is_file():
            (path / name).unlink()
    for name in _OUR_FOLDERS:
        folder = path / name
        if not folder.is_dir() or folder.is_symlink():
            continue
        for file in sorted(folder.rglob("*"), reverse=True):
            if file.is_file() and (file.suffix in _OUR_SUFFIXES or is_temporary(file.name)):
                file.unlink()
            elif file.is_dir() and not any(file.iterdir()):
                file.rmdir()
        if not any(folder.iterdir()):
            folder.rmdir()
    (path / MANIFEST).unlink()


@dataclass
class Results:
    """A finished run as data frames: what :func:`~swarmforage.experiment.run_experiment`
    returns and :func:`load_results` reads back.

    - ``trials``: one row per trial: scenario, round, trial, seed, a column per reported
      metric (by default collected by the foraging time, collected_final at the end,
      aggregated robots in groups at the end; delivered when items are carried)
    - ``robots``: scenario, round, trial, seed, robot, group (its ``robots.groups`` name;
      absent from runs saved before groups), a column per per-robot metric
    - ``events``: scenario, round, trial, seed, item, group, robot, time [s], kind
    - ``counts``: scenario, round, trial, time [s], a column per metric's time series
    - ``manifest``: the run's manifest (``manifest["plan"]`` re-makes it)

    (``robots`` and ``events`` are None for a run saved before they existed.)
    """

    path: Path
    manifest: dict
    trials: pd.DataFrame
    counts: pd.DataFrame
    robots: pd.DataFrame | None = None
    events: pd.DataFrame | None = None

    @cached_property
    def scenarios(self) -> dict[str, Scenario]:
        """The resolved scenarios of the run, by name, in run order."""
        return plan_scenarios(self.manifest, str(self.path / MANIFEST))


def plan_scenarios(manifest: dict, source: str) -> dict[str, Scenario]:
    """The resolved scenarios a manifest's ``plan`` holds, by name, in run order."""
    try:
        return {s["name"]: saved_scenario(s, source) for s in manifest["plan"]["scenarios"]}
    except ConfigError:
        raise
    except (KeyError, TypeError, AttributeError) as err:
        raise ResultsDirError(f"{source}: plan.scenarios is damaged ({type(err).__name__}: "
                              f"{err})") from None


def load_results(path: str | Path) -> Results:
    """The saved results of a completed run in ``path``."""
    folder = ResultsDir.open(path)
    if not folder.complete:
        raise ResultsDirError(f"{folder.path} holds an unfinished run: finish it first with "
                              "the same command and --resume")
    return folder.results()
