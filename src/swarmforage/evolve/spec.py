"""Evolution files (``EVOLVE.toml``): what to evolve, on which scenario, judged how.

An evolution file is TOML, validated like a scenario or sweep file (an unknown key or a
bad value names the file, the key and what is allowed)::

    name = "forage5"
    scenario = "forage5.toml"   # a scenario file (relative to this file) or a built-in;
                                # its own [controller] is the held-out BASELINE
    [genome]
    kind = "mlp"                # mlp: the weights of controllers/mlp.py's network
    hidden = [8]
    blobs = 2
    action = "wheels"           # or "vw"
    # kind = "options": the scenario controller's numeric options instead:
    # [genome.options]
    # forward_time = [0.5, 5.0] # [low, high], or true: the option's own finite range
    [fitness]
    metric = "collected"        # a metric route (swarmforage metrics)
    trials = 10                 # per genome and generation, new seeds every generation
    duration = 30.0             # default: the scenario's run.duration
    [cma]
    generations = 100
    population = 0              # 0: pycma's default 4 + 3 ln(n)
    sigma0 = 0.5
    seed = 1
    [evaluate]
    trials = 100                # held-out trials, each with a new random layout
    seed = 1

Seeds: generation ``g``'s trials seed from ``(cma.seed, TRAIN_NAME, g, i)``, the held-out
trials from ``(evaluate.seed, HELD_OUT_NAME, 0, i)`` (:func:`swarmforage.rng.trial_seeds`):
different spawn keys, so no held-out trial is ever a training trial (checked, too).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
import typing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..controllers import controller_options, get_controller
from ..errors import ConfigError, read_user_text
from ..learn.actions import ACTIONS
from ..learn.features import FeatureSpec, check_spec, scenario_spec
from ..learn.genome import Genome
from ..metrics import get_metric
from ..rng import trial_seeds
from ..scenario import ControllerSpec, Scenario, load_scenario
from ..schema import from_mapping, option, to_mapping

#: Names the training and the held-out seeds derive from (never a scenario's seed name
#: in practice: scenarios seed from their own names).
TRAIN_NAME = "swarmforage-evolve/train"
HELD_OUT_NAME = "swarmforage-evolve/held-out"
KINDS = ("mlp", "options")


@dataclass(frozen=True)
class GenomeSection:
    """What a genome is."""

    kind: str = option("mlp", choices=KINDS,
                       help="mlp: the weights of the mlp controller's network; options: "
                            "the scenario controller's numeric options")
    hidden: tuple[int, ...] = option((8,), low=1, high=4096,
                                     help="mlp: the hidden layers' widths ([] for none)")
    blobs: int = option(2, low=0, high=64, help="mlp: camera blobs in the features "
                        "(the largest first; at most the scenario's camera.max_blobs)")
    action: str = option("wheels", choices=ACTIONS,
                         help="mlp: the two outputs are wheel speeds or (v, w)")
    options: dict = option({}, help="options: the controller options to evolve, each "
                                    "[low, high] or true (the option's own finite range)")


@dataclass(frozen=True)
class FitnessSection:
    """How a genome is judged in training."""

    metric: str = option("collected", help="a metric route (swarmforage metrics); the "
                         "fitness is its mean over the generation's trials")
    trials: int = option(10, low=1, high=100_000, help="trials per genome and generation")
    duration: float | None = option(None, low=0.0, low_open=True, high=1e7, unit="s",
                                    help="simulated time of a trial (default: the "
                                         "scenario's run.duration)")


@dataclass(frozen=True)
class CmaSection:
    """CMA-ES (pycma) settings."""

    generations: int = option(100, low=1, high=1_000_000,
                              help="generations (raise it and run again to go on)")
    population: int = option(0, low=0, high=100_000,
                             help="genomes per generation; 0: pycma's 4 + 3 ln(n)")
    sigma0: float = option(0.5, low=0.0, low_open=True, high=1e3,
                           help="initial step size (mlp: weight units; options: the "
                                "[0, 1] scale of each option's range)")
    seed: int = option(1, low=1, high=2**32 - 1,
                       help="seeds CMA-ES's draws and every training trial")


@dataclass(frozen=True)
class EvaluateSection:
    """The held-out evaluation."""

    trials: int = option(100, low=1, high=1_000_000,
                         help="held-out trials (each its own random layout)")
    seed: int = option(1, low=0, help="master seed of the held-out trials")


@dataclass(frozen=True)
class EvolveSpec:
    """The keys of an evolution file."""

    scenario: str = option(help="a scenario file (relative to the evolution file) or a "
                                "built-in name; its controller is the baseline")
    name: str = option("evolve", help="short name (default: the file name)")
    description: str = option("", help="what the evolution is for")
    genome: GenomeSection = option(GenomeSection(), help="the genome")
    fitness: FitnessSection = option(FitnessSection(), help="the fitness")
    cma: CmaSection = option(CmaSection(), help="CMA-ES")
    evaluate: EvaluateSection = option(EvaluateSection(), help="held-out evaluation")


@dataclass(frozen=True)
class Bound:
    """One evolved controller option: ``name`` in ``[low, high]``, whole numbers if
    ``integer``."""

    name: str
    low: float
    high: float
    integer: bool

    def value(self, u: float) -> float | int:
        """The option's value at ``u`` of the search's [0, 1] (clipped)."""
        v = self.low + min(max(u, 0.0), 1.0) * (self.high - self.low)
        return round(v) if self.integer else float(v)

    def unit(self, value: float) -> float:
        return (value - self.low) / (self.high - self.low)


@dataclass(frozen=True)
class Evolution:
    """A validated evolution: its ``spec``, ``source`` file, the ``scenario`` the baseline
    runs, the ``train`` scenario (fitness duration), and the genome's shape: ``genome``
    (mlp, no weights) or ``bounds`` (options)."""

    spec: EvolveSpec
    source: str
    scenario: Scenario
    train: Scenario
    genome: Genome | None
    bounds: tuple[Bound, ...]

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def kind(self) -> str:
        return self.spec.genome.kind

    @property
    def dimension(self) -> int:
        return self.genome.size if self.genome is not None else len(self.bounds)

    @property
    def round_number(self) -> int:
        return self.scenario.round_numbers[0]

    def digest(self) -> str:
        """SHA-256 of what decides the evolution's generations: the spec but
        ``cma.generations`` (more may follow) and ``evaluate`` (only read at the end),
        and the resolved scenario. A checkpoint of another digest is another evolution."""
        spec = to_mapping(self.spec)
        spec["cma"].pop("generations")
        spec.pop("evaluate")
        spec.pop("description")
        text = json.dumps({"spec": spec, "scenario": self.scenario.to_dict()},
                          sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def train_seeds(self, generation: int) -> np.ndarray:
        """The seeds every genome of ``generation`` (0-based) is judged on."""
        return trial_seeds(self.spec.cma.seed, TRAIN_NAME, generation,
                           self.spec.fitness.trials)

    def held_out_seeds(self) -> np.ndarray:
        return trial_seeds(self.spec.evaluate.seed, HELD_OUT_NAME, 0,
                           self.spec.evaluate.trials)

    def controller_of(self, x: np.ndarray) -> ControllerSpec:
        """options kind: the scenario's controller with the options at search point x."""
        c = self.scenario.controller
        return ControllerSpec(c.name, {**c.options, **{b.name: b.value(float(u))
                                                       for b, u in zip(self.bounds, x)}})

    def x0(self) -> np.ndarray:
        """Where the search starts: zero weights (mlp: the robot stands still, no genome
        is favoured) or the scenario's current option values."""
        if self.genome is not None:
            return np.zeros(self.genome.size)
        current = controller_options(self.scenario.controller)
        return np.array([min(max(b.unit(getattr(current, b.name)), 0.0), 1.0)
                         for b in self.bounds])


def load_evolution(spec: str | Path | EvolveSpec, folder: Path | None = None) -> Evolution:
    """An evolution from a TOML file (or an :class:`EvolveSpec`, its scenario relative to
    ``folder``, default the working folder), validated: errors name the file and key."""
    if isinstance(spec, EvolveSpec):
        return _build(spec, "<python>", Path(folder or "."))
    path = Path(spec)
    try:
        data = tomllib.loads(read_user_text(path, "evolution"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("toml", f"not valid TOML: {err}", source=str(path)) from None
    try:
        parsed = from_mapping(EvolveSpec, {"name": path.stem, **data})
        return _build(parsed, str(path), path.resolve().parent)
    except ConfigError as err:
        raise err.with_source(err.source or str(path)) from None


def _build(spec: EvolveSpec, source: str, folder: Path) -> Evolution:
    from ..controllers import plugins
    # a FILE.py:Class metric is relative to the evolution file, as a scenario's are to it
    spec = dataclasses.replace(spec, fitness=dataclasses.replace(
        spec.fitness, metric=plugins.absolute_name(spec.fitness.metric, folder)))
    target = folder / spec.scenario
    try:
        scenario = load_scenario(target if target.exists() else spec.scenario)
    except ConfigError as err:
        if err.source is None:  # the name itself: the evolution file's key
            raise ConfigError("scenario", err.problem, allowed=err.allowed) from None
        raise
    scenario.check_controllers()
    duration = spec.fitness.duration or scenario.run.duration
    train = scenario.replace(run=dataclasses.replace(scenario.run, duration=duration))
    get_metric(spec.fitness.metric, "fitness.metric")
    g = spec.genome
    genome, bounds = None, ()
    if g.kind == "mlp":
        if g.options:
            raise ConfigError("genome.options", "is for kind = \"options\"",
                              allowed="omit it with kind = \"mlp\"")
        features: FeatureSpec = scenario_spec(scenario, blobs=g.blobs)
        check_spec(features, scenario.camera.max_blobs, "genome.blobs")
        genome = Genome(features, tuple(g.hidden), g.action)
    else:
        bounds = _bounds(scenario, g.options)
    return Evolution(spec, source, scenario, train, genome, bounds)


def _bounds(scenario: Scenario, table: dict) -> tuple[Bound, ...]:
    """The evolved options of the scenario's controller, checked against its schema."""
    if not table:
        raise ConfigError("genome.options", "is empty with kind = \"options\"",
                          allowed="options of the scenario's controller, each [low, high] "
                                  "or true")
    cls = get_controller(scenario.controller.name).Options
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    numeric = sorted(n for n in fields if hints[n] in (int, float))
    out = []
    for name, given in table.items():
        key = f"genome.options.{name}"
        if name not in numeric:
            raise ConfigError(key, f"is not a numeric option of controller "
                              f"{scenario.controller.name!r}",
                              allowed=", ".join(numeric) or "no numeric options")
        meta = fields[name].metadata
        own = (meta.get("low"), meta.get("high"))
        if given is True:
            if any(v is None or not math.isfinite(v) for v in own):
                raise ConfigError(key, "has no finite range of its own",
                                  allowed="[low, high]")
            low, high = own
        elif (isinstance(given, list) and len(given) == 2
              and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                      and math.isfinite(v) for v in given)):
            low, high = map(float, given)
        else:
            raise ConfigError(key, f"{given!r} is not a range", value=given,
                              allowed="[low, high] (two finite numbers) or true")
        if not low < high:
            raise ConfigError(key, f"[{low:g}, {high:g}] is empty", allowed="low < high")
        for end in (low, high):  # both ends must be values the controller accepts
            try:
                from_mapping(cls, {**scenario.controller.options,
                                   name: int(end) if hints[name] is int else end})
            except ConfigError as err:
                raise ConfigError(key, f"{end:g} is not allowed: {err.problem}",
                                  allowed=err.allowed) from None
        out.append(Bound(name, float(low), float(high), hints[name] is int))
    return tuple(out)
