"""The experiment runner: rounds x trials of one or more scenarios, saved as one run.

A run is planned as batches: the trials of one scenario round (at most :data:`MAX_BATCH` at
a time) run together on the core as one :class:`~swarmforage.engine.Simulation`. Batches
are independent, so a process pool runs them in parallel, and every trial's seed derives from
the master seed (:func:`~swarmforage.rng.trial_seeds`), so neither the pool nor the batching
nor a resume changes any number. Each batch is saved as soon as it finishes, which is what
makes ``resume`` lose only the batches that were running.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import platform
import queue
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from rich.console import Console

from . import __version__
from .errors import ConfigError, ControllerError
from .limits import check_memory
from .progress import COMPILING, ProgressBar, on_compile
from .recording import RecordRequest, RecordSpec
from .results import BatchResult
from .rng import trial_seeds
from .scenario import Scenario, load_scenario, scenario_from_dict
from .storage import (BATCHES, MANIFEST, NOT_SAVED, Results, ResultsDir, ResultsDirError,
                      file_sha256, slug)

#: The paper's study, scenario 1 (one robot) and scenario 2 (five robots), per controller
#: variant: ``code`` (the appendix listing, which produced the paper's numbers; the default)
#: or ``text`` (the paper's prose). Both variants of a scenario share their trial seeds.
PAPER_VARIANTS = {"code": ("paper-1robot", "paper-5robots"),
                  "text": ("paper-1robot-text", "paper-5robots-text")}
#: The study as :func:`reproduce` runs it by default.
PAPER_SCENARIOS = PAPER_VARIANTS["code"]
#: Where :func:`reproduce` writes by default, per variant.
PAPER_OUT = {"code": Path("results/paper"), "text": Path("results/paper-text")}
#: Most trials simulated together: bounds memory, and what a kill can lose per worker.
MAX_BATCH = 64
#: Worker progress is reported every this many steps (a queue message per step is too many).
_REPORT_EVERY = 20
#: prctl option: the signal a process gets when its parent dies (linux/prctl.h).
_PR_SET_PDEATHSIG = 1
#: How often [s] a pool worker checks that the run's process is still alive.
_PARENT_POLL = 0.5

ScenarioLike = Scenario | str | Path


@dataclass(frozen=True)
class Batch:
    """Trials ``trials`` (indices within the round) of one round of a resolved scenario."""

    scenario: Scenario
    round_number: int
    trials: range
    seeds: np.ndarray
    record: RecordSpec | None = None

    @property
    def key(self) -> str:
        """Unique name of the batch in a run (its file names in the results folder)."""
        return (f"{slug(self.scenario.name)}-r{self.round_number}"
                f"-t{self.trials.start}-{self.trials.stop - 1}")

    @property
    def identity(self) -> dict:
        """What the batch is, as saved in its record: a saved batch counts for this one
        only if they are equal (a file copied under another batch's name does not)."""
        return {"scenario": self.scenario.name, "round": self.round_number,
                "trials": [self.trials.start, self.trials.stop],
                "seeds": [int(s) for s in self.seeds]}

    @property
    def work(self) -> int:
        """Trial-steps to simulate, the unit of the progress bar."""
        return len(self.trials) * round(self.scenario.run.duration / self.scenario.physics.dt)


def resolve(scenario: ScenarioLike, *, trials: int | None = None,
            rounds: Sequence[int] | None = None, seed: int | None = None,
            duration: float | None = None) -> Scenario:
    """The scenario with the given ``run`` settings replaced, validated like a file.

    A bad value raises :class:`ConfigError` naming the option (e.g. ``--trials``) as its
    source and the scenario key (``run.trials``) with its allowed range.
    """
    scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    given = {k: v for k, v in {"trials": trials, "seed": seed, "duration": duration,
                               "rounds": None if rounds is None else list(rounds)}.items()
             if v is not None}
    if not given:
        return scenario
    data = scenario.to_dict()
    data["run"] = {**data["run"], **given}
    try:
        return scenario_from_dict(data)
    except ConfigError as err:
        option = err.key.removeprefix("run.").split("[")[0]
        raise err.with_source(f"--{option}" if option in given else scenario.name) from None


def plan(scenarios: Sequence[Scenario], record: RecordRequest | None = None) -> list[Batch]:
    """Every batch of a run of resolved scenarios, in run order (scenario, round, trials),
    each with the :class:`RecordSpec` of the trials ``record`` asks for."""
    names = [s.name for s in scenarios]
    if len(set(map(slug, names))) != len(names):
        raise ConfigError("name", f"scenario names {names} must differ within one run",
                          allowed="distinct names")
    batches = []
    for sc in scenarios:
        if record is not None:
            record.check(sc.run.trials, sc.name)
        for r in sc.round_numbers:
            for start in range(0, sc.run.trials, MAX_BATCH):
                trials = range(start, min(start + MAX_BATCH, sc.run.trials))
                seeds = trial_seeds(sc.run.seed, sc.seed_name, r, trials)
                spec = None if record is None else record.spec_for(list(trials))
                batches.append(Batch(sc, r, trials, seeds, spec))
    return batches


class TrialFailed(RuntimeError):
    """A batch's controller failed (a Lua script's error, non-finite wheel speeds): the
    message names the scenario, round, trial and seed. The batches saved before it stay,
    so after a fix ``resume`` finishes the run."""


class MetricFailed(RuntimeError):
    """A batch was simulated but its metrics could not be computed: its raw result was
    saved first, and the message says where and how many batches are saved."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; the message says what was saved (or that nothing was)."""


def simulate_batch(batch: Batch, progress: Callable[[int], None] | None = None) -> BatchResult:
    """Run one batch to the end of its trials on the core."""
    from .engine import Simulation  # the engine (and camera) load only when simulating
    try:
        sim = Simulation(batch.scenario, batch.round_number, batch.seeds,
                         trial_ids=list(batch.trials), record=batch.record)
        return sim.run(progress=progress)
    except ControllerError as err:
        which = (f"trials {batch.trials.start}-{batch.trials.stop - 1}" if err.trial is None
                 else f"trial {batch.trials[err.trial]} (seed {batch.seeds[err.trial]})")
        raise TrialFailed(f"{batch.scenario.name} round {batch.round_number}, {which}: "
                          f"{err}") from None


def group_batches(batches: Sequence[Batch], workers: int) -> list[tuple[Batch, ...]]:
    """Batches of one scenario merged into groups simulated as one :class:`Simulation`
    (trials of several rounds side by side), so that a run takes fewer, larger steps:
    each scenario's batches are split into ``workers`` groups (fewer if it has fewer
    batches; at most :data:`MAX_BATCH` trials a group), so that every worker gets a share
    of every scenario. Trials are independent, so grouping changes no number; batches
    that record stay alone (a recording is of one round). Largest groups first, for the
    pool."""
    groups: list[tuple[Batch, ...]] = []
    for name in dict.fromkeys(b.scenario.name for b in batches):
        own = [b for b in batches if b.scenario.name == name]
        groups += [(b,) for b in own if b.record is not None]
        free = [b for b in own if b.record is None]
        if not free:
            continue
        size = -(-len(free) // max(1, min(len(free), workers)))
        current: list[Batch] = []
        for b in free:
            if current and (len(current) == size or sum(len(c.trials) for c in current)
                            + len(b.trials) > MAX_BATCH):
                groups.append(tuple(current))
                current = []
            current.append(b)
        groups.append(tuple(current))
    return sorted(groups, key=lambda g: -sum(b.work * b.scenario.robots.count for b in g))


def simulate_group(group: Sequence[Batch], progress: Callable[[int], None] | None = None
                   ) -> list[BatchResult]:
    """Run a group of batches of one scenario as one batch; one result per batch, the
    same as :func:`simulate_batch` gives it. (If a controller fails, the batches are
    re-run one by one, so that the error names the failing trial.)"""
    if len(group) == 1:
        return [simulate_batch(group[0], progress)]
    from .engine import Simulation
    rounds = np.concatenate([np.full(len(b.trials), b.round_number) for b in group])
    try:
        sim = Simulation(group[0].scenario, rounds, np.concatenate([b.seeds for b in group]),
                         trial_ids=[t for b in group for t in b.trials])
        whole = sim.run(progress=progress)
    except ControllerError:
        return [simulate_batch(b) for b in group]
    out, start = [], 0
    for b in group:
        part = slice(start, start + len(b.trials))
        start = part.stop
        out.append(whole.trials_part(part, b.round_number))
    return out


def manifest(scenarios: Sequence[Scenario], batches: Sequence[Batch],
             record: RecordRequest | None = None) -> dict:
    """The manifest of a run: ``plan`` (the resolved scenarios and what is recorded, enough
    to re-make the run), every trial's seed, where each scenario's controller and metrics
    came from (``controllers``, ``metrics``: route, file, SHA-256, which ``rerun`` checks),
    where and when it ran."""
    from .controllers import controller_origin  # late import: registry needs scenario
    from .metrics import metric_origins
    return {
        "package": "swarmforage", "version": __version__, "status": "running",
        "started": _now(), "finished": None,
        "host": {"name": socket.gethostname(), "platform": platform.platform(),
                 "python": platform.python_version(), "numpy": np.__version__,
                 "cpus": os.cpu_count()},
        "plan": {"seed": scenarios[0].run.seed, "scenarios": [s.to_dict() for s in scenarios],
                 "record": _record_to_plan(record)},
        "trial_seeds": _trial_seeds(batches),
        "controllers": {name: _controller_record(spec, controller_origin(spec.name))
                        for s in scenarios for name, spec in _controllers(s)},
        "metrics": {s.name: metric_origins(s) for s in scenarios},
    }


def _controller_record(spec, origin) -> dict:
    """A controller's origin, with the files its options name (``path_options``: an mlp
    genome, a V-REP script) as ``files``: option -> path and SHA-256, so that a result
    names the very file that produced it."""
    from .controllers import get_controller
    files = {}
    for option in get_controller(spec.name).path_options:
        path = spec.options.get(option)
        if isinstance(path, str):
            files[option] = {"path": path, "sha256": file_sha256(Path(path))}
    return {**origin.as_dict(), "files": files} if files else origin.as_dict()


def _check_files_unchanged(record: dict, where: str) -> None:
    """Refuse a controller's option file (``files`` of :func:`_controller_record`) that is
    gone or differs from the one a saved run read (``where``: which run)."""
    for option, file in (record.get("files") or {}).items():
        now = file_sha256(Path(file["path"]))
        if now != file["sha256"]:
            state = "is gone" if now is None else "changed since the run"
            raise ConfigError(f"controller.options.{option}", f"{file['path']} of {where} "
                              f"{state}", allowed="restore it, or run the scenario again "
                              "with swarmforage run")


def _controllers(scenario: Scenario) -> list[tuple[str, object]]:
    """The manifest's names of a scenario's controllers and their specs: the scenario's
    name for its controller, "scenario/group" for each group's own (``robots.groups``)."""
    own = [(f"{scenario.name}/{g.name}", g.controller) for g in scenario.robot_groups
           if scenario.robots.groups and g.controller != scenario.controller]
    return [(scenario.name, scenario.controller), *own]


def _record_to_plan(record: RecordRequest | None) -> dict | None:
    """JSON form of a record request (``trials`` None: all)."""
    if record is None:
        return None
    return {"trials": None if record.trials is None else sorted(record.trials),
            "every": record.every}


def _record_from_plan(data: dict | None) -> RecordRequest | None:
    """The inverse of :func:`_record_to_plan`."""
    if data is None:
        return None
    trials = data["trials"]
    return RecordRequest(None if trials is None else frozenset(trials), data["every"])


def _trial_seeds(batches: Sequence[Batch]) -> dict[str, dict[str, list[int]]]:
    out: dict[str, dict[str, list[int]]] = {}
    for b in batches:
        out.setdefault(b.scenario.name, {}).setdefault(str(b.round_number), []).extend(
            int(s) for s in b.seeds)
    return out


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def run_experiment(scenarios: ScenarioLike | Sequence[ScenarioLike], out: str | Path, *,
                   trials: int | None = None, rounds: Sequence[int] | None = None,
                   seed: int | None = None, duration: float | None = None,
                   workers: int | None = None,
                   resume: bool = False, overwrite: bool = False, csv: bool = False,
                   figures: bool = True, record: RecordRequest | None = None,
                   progress: bool = False) -> Results:
    """Run every round x trial of ``scenarios`` (objects, files or built-in names) into the
    results folder ``out``, then write its tables, summary and figures.

    ``trials``, ``rounds``, ``seed`` (the master seed of every scenario) and ``duration``
    replace the scenarios' ``run`` settings. ``workers`` processes run batches in parallel
    (1: in this process; None: :func:`default_workers`). ``resume`` keeps the batches a
    previous, identical run finished (those whose files verify against their record; the
    others are simulated again); ``overwrite`` deletes what a previous run wrote first;
    without either, a folder holding results is refused
    (:class:`~swarmforage.storage.ResultsDirError`). ``csv`` adds CSV copies of the tables;
    ``figures=False`` skips drawing (``swarmforage report`` draws them later). ``record``
    saves step-by-step recordings of the trials it names (``recordings/``, for ``swarmforage
    replay``). ``progress`` shows a progress bar on stderr. Everything is validated before
    anything is written, the memory the run needs included
    (``limits.check_memory``). Ctrl-C raises
    :class:`RunInterrupted`, saying how many batches are saved; a batch whose metrics fail
    raises :class:`MetricFailed` after saving its simulated result.
    """
    if isinstance(scenarios, (Scenario, str, Path)):
        scenarios = [scenarios]
    resolved = [resolve(s, trials=trials, rounds=rounds, seed=seed, duration=duration)
                for s in scenarios]
    if len({s.run.seed for s in resolved}) > 1:
        raise ConfigError("run.seed", "the scenarios of one run have different master seeds",
                          allowed="one master seed: pass seed= (--seed)")
    if workers is not None and workers < 1:
        raise ConfigError("workers", f"{workers} is out of range", allowed="1 <= value",
                          source="--workers")
    batches = plan(resolved, record)
    check_memory(batches)
    folder = ResultsDir.create(out, manifest(resolved, batches, record), resume=resume,
                               overwrite=overwrite)
    todo = _unfinished(batches, folder)
    saved: list[Batch] = []
    try:
        _execute(todo, folder, default_workers(todo) if workers is None else workers,
                 _ProgressBar(batches, todo, enabled=progress), saved)
        folder.combine([b.key for b in batches], csv=csv)
        results = folder.results()
        from .report import write_report  # report draws figures: matplotlib loads only here
        write_report(results, figures=figures)
        folder.mark_complete(_now())
    except KeyboardInterrupt:
        raise RunInterrupted(_saved_text(folder, len(batches) - len(todo) + len(saved),
                                         len(batches), len(saved))) from None
    except TrialFailed as err:
        raise TrialFailed(f"{err}\n" + _saved_text(
            folder, len(batches) - len(todo) + len(saved), len(batches), len(saved),
            stopped="the run stopped", then="fix the cause, then run the same command "
            "with --resume to finish")) from None
    results.manifest = folder.manifest
    return results


def _unfinished(batches: Sequence[Batch], folder: ResultsDir) -> list[Batch]:
    """The batches to simulate: those not saved, and (said on stderr) those whose saved
    files do not verify against the plan (:meth:`ResultsDir.batch_problem`)."""
    todo = []
    for b in batches:
        problem = folder.batch_problem(b.key, b.identity)
        if problem is not None:
            todo.append(b)
        if problem not in (None, NOT_SAVED):
            print(f"{folder.path / BATCHES / b.key}: {problem}; simulating it again",
                  file=sys.stderr)
    return todo


def _saved_text(folder: ResultsDir, saved: int, total: int, by_this_run: int, *,
                stopped: str = "interrupted",
                then: str = "run the same command with --resume to finish") -> str:
    """What a run that stopped early tells: how many batches are saved, or that none is."""
    if saved == 0:
        return (f"{stopped}; nothing was saved in {folder.path} (no batch had finished): "
                f"{then}")
    return (f"{stopped}; {saved} of {total} batches are saved in {folder.path} "
            f"({by_this_run} by this run): {then}")


def reproduce(out: str | Path | None = None, *, variant: str = "code",
              trials: int | None = None, seed: int | None = None,
              duration: float | None = None, **options) -> Results:
    """The paper's study: both scenarios, 4 rounds x 10 trials (``trials`` per round),
    into ``out`` (None: :data:`PAPER_OUT` of the variant), with the controller
    ``variant`` (:data:`PAPER_VARIANTS`). Other keyword arguments as
    :func:`run_experiment`."""
    if variant not in PAPER_VARIANTS:
        raise ConfigError("variant", f"{variant!r} is not a variant of the study",
                          allowed=", ".join(PAPER_VARIANTS), source="--variant")
    return run_experiment(list(PAPER_VARIANTS[variant]), PAPER_OUT[variant] if out is None
                          else out, trials=trials, seed=seed,
                          duration=duration, **options)


def rerun(results_dir: str | Path, out: str | Path, **options) -> Results:
    """Re-make a saved run from its manifest into ``out`` (same scenarios, seeds, settings):
    every number comes out identical. A controller or metric file that is gone or changed
    since the run (its SHA-256) is refused. Keyword arguments as :func:`run_experiment`."""
    from .controllers import plugins
    from .metrics import build_metrics
    folder = ResultsDir.open(results_dir)
    try:
        record = _record_from_plan(folder.manifest["plan"].get("record"))
        origins = list(folder.manifest.get("controllers", {}).values())
        metric_origins = {name: list(o) for name, o in
                          folder.manifest.get("metrics", {}).items()}
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise ResultsDirError(f"{folder.path / MANIFEST}: plan.record, controllers or "
                              f"metrics is damaged ({type(err).__name__}: {err})") from None
    for origin in origins:
        plugins.check_unchanged(origin, f"the run in {folder.path}")
        _check_files_unchanged(origin, f"the run in {folder.path}")
    for listed in metric_origins.values():
        for i, origin in enumerate(listed):
            plugins.check_unchanged(origin, f"the run in {folder.path}",
                                    f"metrics.report[{i}]")
    scenarios = list(folder.scenarios.values())
    for sc in scenarios:  # read back unchecked (saved_scenario): check them before running
        try:
            sc.check_controllers()
            build_metrics(sc)
        except ConfigError as err:
            raise err.with_source(str(folder.path / MANIFEST)) from None
    return run_experiment(scenarios, out, record=record, **options)


# -- execution ---------------------------------------------------------------------------
def default_workers(batches: Sequence[Batch]) -> int:
    """Worker processes for ``batches`` when none are asked for: one (this process) when
    the compiled step runs them all, as it already spreads a batch's trials over
    numba's threads (no pool to start, no second copy of the kernels to load); else one
    per core."""
    from .step import runs_compiled
    if all(runs_compiled(b.scenario) for b in batches):
        return 1
    return os.cpu_count() or 1


def _execute(todo: list[Batch], folder: ResultsDir, workers: int,
             bar: "_ProgressBar", saved: list[Batch]) -> None:
    """Simulate the batches ``todo`` (in groups, :func:`group_batches`) and save each as
    its group finishes (appended to ``saved`` once its files are all written)."""
    from .metrics import batch_tables

    def save(group: tuple[Batch, ...], results: list[BatchResult]) -> None:
        for batch, result in zip(group, results):
            try:
                tables = batch_tables(result, batch.scenario)
            except Exception as err:
                kept = result.save(folder.path / BATCHES / f"{batch.key}.result.npz")
                raise MetricFailed(
                    f"{batch.scenario.name} round {batch.round_number}: the metrics of "
                    f"trials {batch.trials.start}-{batch.trials.stop - 1} failed "
                    f"({type(err).__name__}: {err}); the simulated result is kept in {kept}, "
                    f"and {len(saved)} batches of this run are saved") from err
            folder.write_batch(batch.key, tables, result.recording, batch.identity)
            saved.append(batch)
            bar.finished(batch)

    groups = group_batches(todo, workers)
    workers = min(workers, len(groups))
    if workers <= 1:
        with bar:
            for group in groups:
                def tick(n: int, g: tuple[Batch, ...] = group) -> None:
                    for b in g:
                        bar.advance(b.key, n * len(b.trials))
                save(group, simulate_group(group, tick))
        return
    ctx = _pool_context()
    _warm_up(groups, bar.bar.console if bar.bar.enabled else None)
    reports = ctx.Queue()
    pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                               initargs=(reports, os.getpid()))
    try:
        # Submitting starts every worker; the progress bar's thread starts only after.
        running: dict[Future, tuple[Batch, ...]] = {pool.submit(_pool_group, g): g
                                                    for g in groups}
        with bar:
            while running:
                done, _ = wait(running, timeout=0.1, return_when=FIRST_COMPLETED)
                _drain(reports, bar)
                for future in done:
                    save(running.pop(future), future.result())
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _warm_up(groups: Sequence[tuple[Batch, ...]], console: Console | None) -> None:
    """One step of each scenario here, before the pool forks: the compiled kernels
    (``accel``) load (or compile) once and every forked worker inherits them. If they
    compile, a line on ``console`` says so (the progress bar, whose thread must not run
    while the pool forks, has not started yet)."""
    if sys.platform != "linux":
        return
    from .engine import Simulation
    told: list[bool] = []

    def notice() -> None:
        if console is not None and not told:
            told.append(True)
            console.print(COMPILING)

    with on_compile(notice):
        for name in dict.fromkeys(g[0].scenario.name for g in groups):
            first = next(g[0] for g in groups if g[0].scenario.name == name)
            try:
                Simulation(first.scenario, first.round_number, first.seeds[:1]).step()
            except ControllerError:
                pass  # the worker reports it, naming the trial


def _pool_context() -> multiprocessing.context.BaseContext:
    """Fork on Linux: workers start at once, and scripts need no ``__main__`` guard. Forking
    is safe here because the pool starts its workers before any thread of ours runs.
    Elsewhere spawn (fork is unsafe on macOS), which needs the guard in user scripts."""
    return multiprocessing.get_context("fork" if sys.platform == "linux" else "spawn")


_reports: "multiprocessing.Queue | None" = None  # set in each pool worker by _init_worker


def _init_worker(reports: "multiprocessing.Queue", parent: int) -> None:
    global _reports
    _reports = reports
    _exit_with_parent(parent)
    from .accel import use_parallel
    use_parallel(False)  # the pool is the parallelism (accel.use_parallel)


def _exit_with_parent(parent: int) -> None:
    """End this pool worker when the run's process ``parent`` dies, even by SIGKILL (which
    runs no clean-up), instead of simulating on for nobody: on Linux the kernel kills it
    (``PR_SET_PDEATHSIG``); everywhere a thread watching the parent's pid ends it (and
    covers a parent that died before the signal was asked for)."""
    if sys.platform == "linux":
        try:
            ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
        except (OSError, AttributeError):
            pass  # no prctl in this libc: the thread below still ends the worker

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_PARENT_POLL)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _pool_group(group: tuple[Batch, ...]) -> list[BatchResult]:
    """:func:`simulate_group` in a pool worker, sending progress to the parent."""
    steps = 0

    def tick(n: int) -> None:
        nonlocal steps
        steps += n
        if steps >= _REPORT_EVERY:
            for batch in group:
                _reports.put((batch.key, steps * len(batch.trials)))
            steps = 0

    return simulate_group(group, tick)


def _drain(reports: "multiprocessing.Queue", bar: "_ProgressBar") -> None:
    while True:
        try:
            key, work = reports.get_nowait()
        except queue.Empty:
            return
        bar.advance(key, work)


class _ProgressBar:
    """The run's :class:`~swarmforage.progress.ProgressBar` over trial-steps, exact whatever
    order reports come in: a finished batch counts in full, late reports about it are
    ignored."""

    def __init__(self, batches: Sequence[Batch], todo: Sequence[Batch], enabled: bool) -> None:
        self._reported = {b.key: 0 for b in todo}  # trial-steps so far, unfinished batches
        self._trials_done = sum(len(b.trials) for b in batches if b.key not in self._reported)
        self._trials_total = sum(len(b.trials) for b in batches)
        self.bar = ProgressBar(
            "simulating", sum(b.work for b in batches), status=self._trials_text(),
            completed=sum(b.work for b in batches if b.key not in self._reported),
            enabled=enabled)

    def _trials_text(self) -> str:
        return f"{self._trials_done}/{self._trials_total} trials"

    def advance(self, key: str, work: int) -> None:
        """``work`` more trial-steps of batch ``key`` done."""
        if key in self._reported:
            self._reported[key] += work
            self.bar.advance(work)

    def finished(self, batch: Batch) -> None:
        self._trials_done += len(batch.trials)
        self.bar.advance(batch.work - self._reported.pop(batch.key), self._trials_text())

    def __enter__(self) -> "_ProgressBar":
        self.bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.bar.__exit__(*exc)
