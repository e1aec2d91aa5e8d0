"""A neural-network controller whose weights are a genome (``mlp``): evolved by
``swarmforage evolve``, or trained elsewhere and saved in the genome file format
(:mod:`swarmforage.learn.genome`).

Every step each robot feeds its feature vector (:mod:`swarmforage.learn.features`)
through the network and drives its two outputs as wheel speeds or (v, w). It is a
compiled controller, so a scenario naming it runs in the many-steps kernel; a batch may
hold a population of genomes, one per trial (:meth:`Mlp.population`), so that
evolution evaluates a whole generation in one call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..accel import jit
from ..errors import ConfigError
from ..learn.actions import ACTIONS, to_wheels
from ..learn.features import check_spec, write_features
from ..learn.genome import Genome, load_genome
from ..schema import option
from . import register
from .base import ControllerContext
from .compiled import CompiledController

FORWARD, TURN, REVERSE = 0, 1, 2


@dataclass(frozen=True)
class MlpOptions:
    genome: str = option(help="the genome file (.npz, saved by swarmforage evolve or "
                              "Genome.save); a relative path is relative to the scenario "
                              "file", source="learn.genome")

    def check(self, key: str) -> None:
        """The file is a genome, so a wrong path fails before any run."""
        load_genome(self.genome, f"{key}.genome")


class MlpParams(NamedTuple):
    features: np.ndarray       # FeatureSpec.array()
    layers: np.ndarray         # (L + 1,) widths, inputs first, 2 outputs last
    weights: np.ndarray        # (G, W) one genome per row
    trial_genome: np.ndarray   # (B,) the genome row each trial runs
    vw: bool                   # outputs are (v, w), not wheel speeds
    width: int                 # the widest layer
    no_detection: float        # [m] the proximity sensors' no-detection reading
    rab_range: float           # [m] the range-and-bearing board's range


@jit
def decide(p, obs, b, i, step, time, memory, key, command):
    """Robot (b, i): features -> tanh layers -> two outputs in [-1, 1] -> wheels."""
    g = p.trial_genome[b]
    x = np.zeros(p.width)
    y = np.zeros(p.width)
    write_features(p.features, obs, b, i, p.no_detection, p.rab_range, x)
    at = 0
    for layer in range(p.layers.size - 1):
        n_in, n_out = p.layers[layer], p.layers[layer + 1]
        for o in range(n_out):
            s = p.weights[g, at + n_out * n_in + o]  # the bias
            row = at + o * n_in
            for j in range(n_in):
                s += p.weights[g, row + j] * x[j]
            y[o] = math.tanh(s)
        at += n_out * (n_in + 1)
        x, y = y, x
    left, right = to_wheels(x[0], x[1], p.vw)
    command[b, i, 0] = left
    command[b, i, 1] = right
    if left >= 0.0 and right >= 0.0:
        return FORWARD
    if left < 0.0 and right < 0.0:
        return REVERSE
    return TURN


@register
class Mlp(CompiledController):
    """A small neural network on the robot's features (proximity, largest blobs, wheels
    and any other sensor it carries), weights from a genome file: the controller that
    swarmforage evolve evolves (docs/learning.md)."""

    name = "mlp"
    Options = MlpOptions
    Params = MlpParams
    decide = decide
    state_names = ("forward", "turn", "reverse")
    path_options = ("genome",)

    @classmethod
    def check_scenario(cls, options: MlpOptions, scenario, key: str) -> None:
        """The genome's blob slots fit the scenario's camera (``camera.max_blobs``)."""
        check_spec(load_genome(options.genome, f"{key}.genome").features,
                   scenario.camera.max_blobs, f"{key}.genome")

    def __init__(self, options: MlpOptions, context: ControllerContext,
                 genome: Genome | None = None, weights: np.ndarray | None = None,
                 trial_genome: np.ndarray | None = None) -> None:
        super().__init__(options, context)
        self.genome = load_genome(options.genome) if genome is None else genome
        check_spec(self.genome.features, context.camera.max_blobs, "controller.options.genome")
        w = self.genome.weights if weights is None else weights
        self.weights = np.ascontiguousarray(np.atleast_2d(w), dtype=np.float64)
        if self.weights.shape[1] != self.genome.size:
            raise ValueError(f"genome of layers {self.genome.layers} takes "
                             f"{self.genome.size} weights, got {self.weights.shape[1]}")
        self.trial_genome = (np.zeros(context.batch, np.int64) if trial_genome is None
                             else np.ascontiguousarray(trial_genome, dtype=np.int64))
        if self.trial_genome.shape != (context.batch,) or (
                self.trial_genome.size and not 0 <= self.trial_genome.min()
                <= self.trial_genome.max() < self.weights.shape[0]):
            raise ValueError(f"trial_genome must give each of the {context.batch} trials a "
                             f"row of the {self.weights.shape[0]} genomes")

    @classmethod
    def population(cls, genome: Genome, weights: np.ndarray, trial_genome: np.ndarray,
                   context: ControllerContext) -> "Mlp":
        """A batch whose trial ``b`` runs genome row ``trial_genome[b]`` of ``weights``
        ``(G, genome.size)``: a generation evaluated in one batch (no file)."""
        return cls(MlpOptions(genome="<population>"), context, genome=genome,
                   weights=weights, trial_genome=trial_genome)

    def make_params(self) -> MlpParams:
        g = self.genome
        if g.action not in ACTIONS:
            raise ConfigError("controller.options.genome", f"action {g.action!r}",
                              allowed=", ".join(ACTIONS))
        return MlpParams(g.features.array(), np.asarray(g.layers, np.int64), self.weights,
                         self.trial_genome, g.action == "vw", int(max(g.layers)),
                         float(self.context.no_detection), float(self.context.rab_range))
