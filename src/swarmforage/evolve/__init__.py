"""Evolving controllers with CMA-ES (``swarmforage evolve``): an mlp network's weights or
a controller's numeric options, judged on batched trials in-process or on Dask,
checkpointed every generation, and evaluated against the scenario's own controller on
held-out trials (docs/learning.md)."""

from .heldout import Evaluation
from .run import EvolutionResult, evaluate, evolve
from .spec import Evolution, EvolveSpec, load_evolution

__all__ = ["Evaluation", "Evolution", "EvolutionResult", "EvolveSpec", "evaluate", "evolve",
           "load_evolution"]
