"""The evolution loop: CMA-ES (pycma) ask/tell on the genomes' mean fitness, every
generation checkpointed so that running the same command again resumes it exactly.

The output folder holds only files of this module's :data:`OUTPUTS`; a folder holding
any of them without our checkpoint, or a checkpoint of another evolution (another
:meth:`~.spec.Evolution.digest`), is refused, so no file the run did not write is ever
changed. The checkpoint is written first and atomically (pickle of the CMA state, the
generation count, the history, the saved genome so far, and the numpy global random state
pycma may draw from outside its sampler), then the files derived from it.

Exactness: CMA-ES samples with its own ``randn`` (a :class:`Normal` holding a
``numpy.random.Generator``, pickled with the strategy), and every pycma call runs with the
evolution's own numpy global state swapped in (:func:`_own_random`), so a resumed run asks
the same genomes as an uninterrupted one; the fitness is a pure function of the genomes
and the generation's seeds.
"""

from __future__ import annotations

import csv
import io
import pickle
import time
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from rich.console import Console

from ..atomic import write_atomic
from ..errors import ConfigError
from ..experiment import MetricFailed
from ..progress import ProgressBar
from ..schema import to_mapping
from ..storage import ResultsDirError, slug
from .fitness import Job, Runner, job_sources
from .heldout import Evaluation, evaluate_best
from .spec import Evolution, EvolveSpec, load_evolution
from .toml import dumps

if TYPE_CHECKING:
    from distributed.security import Security

CHECKPOINT = "checkpoint.pkl"
#: What a run writes into its folder (and nothing else).
OUTPUTS = (CHECKPOINT, "history.csv", "fitness.png", "best.npz", "best-options.toml",
           "best.toml", "evaluation.csv", "evaluation.json")
#: The checkpoint's marker and version: a pickle without them is not ours.
FORMAT, FORMAT_VERSION = "swarmforage-evolve", 1
HISTORY = ("generation", "centre", "best", "mean", "median", "sigma", "evaluations", "seconds")


class Normal:
    """pycma's ``randn`` option: standard normal draws from its own generator (picklable,
    so the checkpoint carries its state)."""

    def __init__(self, seed: int) -> None:
        self.generator = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.generator.standard_normal(shape)


@dataclass
class State:
    """What a checkpoint holds."""

    digest: str
    es: Any
    random_state: tuple
    generation: int = 0                       # generations done
    history: list[dict] = field(default_factory=list)
    best_x: np.ndarray | None = None
    best_fitness: float = -np.inf
    best_generation: int = -1


@dataclass(frozen=True)
class EvolutionResult:
    """A finished (or resumed and finished) evolution: its folder, history, best genome
    (``best_x``: weights, or the search point of the options) and held-out evaluation."""

    path: Path
    evolution: Evolution
    history: list[dict]
    best_x: np.ndarray
    best_fitness: float
    best_generation: int
    evaluation: Evaluation | None

    @property
    def best_options(self) -> dict | None:
        """options kind: the evolved option values."""
        if self.evolution.genome is not None:
            return None
        return self.evolution.controller_of(self.best_x).options


@contextmanager
def _own_random(state: State):
    """Run pycma with the evolution's numpy global random state, then give the caller's
    back (pycma may draw from ``np.random`` outside its sampler)."""
    theirs = np.random.get_state()
    np.random.set_state(state.random_state)
    try:
        yield
    finally:
        state.random_state = np.random.get_state()
        np.random.set_state(theirs)


def _new_state(evolution: Evolution) -> State:
    try:
        import cma
    except ImportError:
        raise ConfigError("cma", "CMA-ES needs pycma, which is not installed",
                          allowed="pip install 'swarmforage[learn]'") from None
    c = evolution.spec.cma
    options = {"seed": c.seed, "randn": Normal(c.seed), "verbose": -9}
    if c.population:
        options["popsize"] = c.population
    state = State(evolution.digest(), None,
                  np.random.RandomState(c.seed).get_state())
    with _own_random(state):
        state.es = cma.CMAEvolutionStrategy(evolution.x0(), c.sigma0, options)
    return state


def default_out(evolution: Evolution) -> Path:
    return Path("results") / "evolve" / slug(evolution.name)


def open_folder(out: Path, evolution: Evolution) -> State | None:
    """The checkpoint in ``out`` (None: a new evolution), refusing a folder that is not
    this evolution's (module docstring)."""
    path = out / CHECKPOINT
    if out.exists() and not out.is_dir():
        raise ResultsDirError(f"{out} is a file, not a folder: choose another --out")
    if not path.exists():
        ours = [n for n in OUTPUTS if (out / n).exists()]
        if ours:
            raise ResultsDirError(f"{out} holds {', '.join(ours)} but no {CHECKPOINT}: not "
                                  "an evolution of this command's; choose another --out")
        return None
    try:
        with open(path, "rb") as f:
            saved = pickle.load(f)
    except Exception as err:  # noqa: BLE001 - any unreadable pickle is the same answer
        raise ResultsDirError(f"{path} cannot be read ({type(err).__name__}: {err}): "
                              "choose another --out") from None
    if not (isinstance(saved, dict) and saved.get("format") == FORMAT
            and saved.get("format_version") == FORMAT_VERSION):
        raise ResultsDirError(f"{path} is not a swarmforage evolve checkpoint: choose "
                              "another --out")
    state = saved["state"]
    if state.digest != evolution.digest():
        raise ResultsDirError(f"{out} holds a checkpoint of another evolution (its file, "
                              "scenario or settings differ; only cma.generations and "
                              "[evaluate] may change): choose another --out")
    return state


def _save(out: Path, state: State) -> None:
    data = pickle.dumps({"format": FORMAT, "format_version": FORMAT_VERSION,
                         "state": state}, protocol=pickle.HIGHEST_PROTOCOL)
    write_atomic(out / CHECKPOINT, lambda p: p.write_bytes(data))


def _history_csv(history: list[dict]) -> str:
    text = io.StringIO()
    w = csv.DictWriter(text, HISTORY, lineterminator="\n")
    w.writeheader()
    for row in history:
        w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return text.getvalue()


def write_outputs(out: Path, evolution: Evolution, state: State) -> None:
    """The files derived from the checkpoint: history, figure, best genome, best.toml."""
    text = _history_csv(state.history)
    write_atomic(out / "history.csv", lambda p: p.write_text(text))
    from .figure import fitness_figure
    fitness_figure(out / "fitness.png", evolution, state.history)
    if state.best_x is None:
        return
    meta = {"generation": state.best_generation, "fitness": state.best_fitness,
            "metric": evolution.spec.fitness.metric, "seed": evolution.spec.cma.seed,
            "evolution": evolution.name, "evolution_digest": state.digest}
    scenario = evolution.scenario.to_dict()
    if evolution.genome is not None:
        evolution.genome.with_weights(state.best_x, **meta).save(out / "best.npz")
        scenario["controller"] = {"name": "mlp", "options": {"genome": "best.npz"}}
        for group in scenario["robots"].get("groups", []):  # trained: mlp drives every robot
            group.pop("controller", None)
            group["options"] = {}
    else:
        controller = evolution.controller_of(state.best_x)
        options = {k: controller.options[k] for k in (b.name for b in evolution.bounds)}
        best = dumps({"controller": {"name": controller.name, "options": options},
                      "meta": meta}, f"The best options of evolution {evolution.name!r}.")
        write_atomic(out / "best-options.toml", lambda p: p.write_text(best))
        scenario["controller"] = to_mapping(controller)
    scenario["name"] = f"{evolution.scenario.name}-evolved"
    scenario["description"] = (f"{evolution.scenario.name} with the best genome of "
                               f"evolution {evolution.name!r} (generation "
                               f"{state.best_generation}).")
    text = dumps(scenario, f"Written by swarmforage evolve ({evolution.name}): run it with "
                           "`swarmforage run` on this file.")
    write_atomic(out / "best.toml", lambda p: p.write_text(text))


def _generation(evolution: Evolution, state: State, runner: Runner) -> dict:
    """Ask, judge and tell one generation; returns its history row.

    The search distribution's centre (pycma's mean, which the population was sampled
    around) is judged on the same trials as the population: with a noisy fitness, the
    best of a population mostly had lucky trials, while the centre averages the
    population's information. The saved genome is the centre of highest fitness."""
    started = time.perf_counter()
    with _own_random(state):
        xs = state.es.ask()
    centre = np.asarray(state.es.mean, dtype=np.float64)
    X = np.vstack([np.asarray(xs, dtype=np.float64), centre[None, :]])
    seeds = evolution.train_seeds(state.generation)
    if evolution.genome is not None:
        job = Job((evolution.train,), seeds, evolution.genome, X)
    else:
        job = Job(tuple(evolution.train.replace(controller=evolution.controller_of(x))
                        for x in X), seeds)
    judged = runner(job).mean(axis=1)
    bad = np.flatnonzero(~np.isfinite(judged))
    if bad.size:  # CMA-ES cannot rank them; the checkpoint stays at the last generation
        saved = (f"generations 0-{state.generation - 1} are saved" if state.generation
                 else "no generation is saved")
        raise MetricFailed(f"metric {evolution.spec.fitness.metric!r} gave non-finite values "
                           f"for genomes {bad.tolist()} of generation {state.generation} "
                           f"(the last is the centre); {saved}")
    fitness, centre_fitness = judged[:-1], float(judged[-1])
    with _own_random(state):
        state.es.tell(xs, (-fitness).tolist())  # pycma minimises
    if centre_fitness > state.best_fitness:
        state.best_x, state.best_fitness = centre, centre_fitness
        state.best_generation = state.generation
    row = {"generation": state.generation, "centre": centre_fitness,
           "best": float(fitness.max()), "mean": float(fitness.mean()),
           "median": float(np.median(fitness)), "sigma": float(state.es.sigma),
           "evaluations": int(X.shape[0] * seeds.size),
           "seconds": time.perf_counter() - started}
    state.history.append(row)
    state.generation += 1
    return row


def _runner(evolution: Evolution, client) -> Runner:
    return Runner(evolution.spec.fitness.metric, evolution.round_number,
                  job_sources(evolution.scenario, evolution.spec.fitness.metric), client)


def _check_workers(workers: int, scheduler: str | None) -> None:
    """Refuse a ``workers`` no local cluster can have (before anything is written)."""
    if scheduler is not None:
        return
    if workers < 0:
        raise ConfigError("workers", f"{workers} is out of range",
                          allowed="0 (this process) or more", source="--workers")
    if workers:
        from ..sweep.cluster import check_workers
        check_workers(workers)


def _client(workers: int, scheduler: str | None, security: "Security | None"):
    _check_workers(workers, scheduler)
    if scheduler is None and workers == 0:
        return nullcontext(None)
    from ..sweep.cluster import dask_client
    return dask_client(scheduler, workers, security=security)


def _train_seeds(evolution: Evolution, generations: int) -> np.ndarray:
    return np.concatenate([evolution.train_seeds(g) for g in range(generations)])


def evolve(spec: str | Path | EvolveSpec | Evolution, out: str | Path | None = None, *,
           workers: int = 0, scheduler: str | None = None,
           security: "Security | None" = None, evaluate: bool = True,
           progress: bool = False, console: Console | None = None) -> EvolutionResult:
    """Evolve ``spec`` (an evolution file, spec or :class:`Evolution`) into ``out``
    (default ``results/evolve/<name>``), resuming its checkpoint there, then evaluate the
    best genome on the held-out trials (``evaluate``).

    ``workers``: 0 runs the trials in this process; N a private local Dask cluster of N
    processes (:mod:`swarmforage.sweep.cluster`; from a script, under the ``__main__``
    guard); ``scheduler``: a running Dask scheduler's address (``security``: its TLS
    credentials). The result is the same bit for bit whichever.
    """
    evolution = spec if isinstance(spec, Evolution) else load_evolution(spec)
    out = Path(out) if out is not None else default_out(evolution)
    console = console or Console(stderr=True, quiet=not progress, soft_wrap=True)
    _warn_layouts(evolution)
    state = open_folder(out, evolution) or _new_state(evolution)
    total = evolution.spec.cma.generations
    _check_workers(workers, scheduler)
    out.mkdir(parents=True, exist_ok=True)  # before a cluster starts: a bad --out is quick
    with _client(workers, scheduler, security) as client:
        runner = _runner(evolution, client)
        if state.generation:
            console.print(f"Resuming {out} after generation {state.generation - 1}")
        with ProgressBar("evolve", total, completed=min(state.generation, total),
                         status=_status(state, total), rate="generations",
                         console=console, enabled=progress) as bar:
            ran = state.generation < total
            while state.generation < total:
                row = _generation(evolution, state, runner)
                _save(out, state)
                write_outputs(out, evolution, state)
                bar.advance(1, _status(state, total))
                console.print(_line(row))
        if not ran:  # a kill between the checkpoint and its files leaves them behind it
            write_outputs(out, evolution, state)
        result = None
        if evaluate:
            result = evaluate_best(evolution, state.best_x, state.best_generation, runner,
                                   _train_seeds(evolution, state.generation))
            result.write(out)
    return EvolutionResult(out, evolution, state.history, state.best_x, state.best_fitness,
                           state.best_generation, result)


def evaluate(spec: str | Path | EvolveSpec | Evolution, out: str | Path | None = None, *,
             workers: int = 0, scheduler: str | None = None,
             security: "Security | None" = None) -> Evaluation:
    """The held-out evaluation of the best genome saved in ``out`` (an evolution of
    ``spec`` with at least one generation), written there again."""
    evolution = spec if isinstance(spec, Evolution) else load_evolution(spec)
    out = Path(out) if out is not None else default_out(evolution)
    state = open_folder(out, evolution)
    if state is None or state.best_x is None:
        raise ResultsDirError(f"{out} holds no evolution of {evolution.source} to evaluate:"
                              " run swarmforage evolve first")
    with _client(workers, scheduler, security) as client:
        result = evaluate_best(evolution, state.best_x, state.best_generation,
                               _runner(evolution, client),
                               _train_seeds(evolution, state.generation))
    result.write(out)
    return result


def _warn_layouts(evolution: Evolution) -> None:
    """On stderr even with ``--quiet``: the held-out claim depends on it."""
    if not evolution.scenario.layouts_per_trial:
        Console(stderr=True, soft_wrap=True).print(
            f"[yellow]warning:[/] scenario {evolution.scenario.name!r} draws no layout per "
            "trial (layout = \"trial\" in [disks] or [robots]): every trial starts from "
            "the same layout, so the held-out evaluation tests new noise only, not new "
            "layouts", markup=True, highlight=False)


def _status(state: State, total: int) -> str:
    best = "-" if state.best_x is None else f"{state.best_fitness:.4g}"
    return f"{state.generation}/{total} saved {best}"


def _line(row: dict) -> str:
    rate = row["evaluations"] / row["seconds"] if row["seconds"] > 0 else float("inf")
    return (f"generation {row['generation']}: centre {row['centre']:.4g}  best "
            f"{row['best']:.4g}  mean "
            f"{row['mean']:.4g}  sigma {row['sigma']:.3g}  {rate:.1f} evaluations/s")
