"""The genome of the compiled neural-network controller ``mlp``: a small multilayer
perceptron on the feature vector (:mod:`.features`), and the ``.npz`` file it is saved in.

The network maps the ``F`` features through hidden layers of ``tanh`` units to two
``tanh`` outputs in [-1, 1], read as wheel speeds or (v, w) by ``action``
(:mod:`.actions`).

The weights are one flat vector, layer after layer: each layer's ``(out, in)`` matrix row
by row, then its ``out`` biases (:func:`weight_count`). The file holds ``weights``,
``layers`` (the widths, inputs first), ``features`` (:class:`FeatureSpec` as an array),
``action`` and ``meta`` (a JSON text: how it was made).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_atomic
from ..errors import ConfigError
from .actions import ACTIONS
from .features import SPEC_FIELDS, FeatureSpec

#: The file format's version, saved with every genome.
FORMAT = 1


def weight_count(layers) -> int:
    """Floats of the weights of a network of widths ``layers`` (inputs first)."""
    return int(sum(o * (i + 1) for i, o in zip(layers[:-1], layers[1:])))


@dataclass(frozen=True)
class Genome:
    """A network's shape (``features`` in, ``hidden`` widths, two outputs read by
    ``action``) and its ``weights`` (one flat vector: :func:`weight_count`)."""

    features: FeatureSpec
    hidden: tuple[int, ...]
    action: str = "wheels"
    weights: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def layers(self) -> tuple[int, ...]:
        return (self.features.size, *self.hidden, 2)

    @property
    def size(self) -> int:
        """Floats of the weight vector."""
        return weight_count(self.layers)

    def with_weights(self, weights, **meta) -> "Genome":
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.size != self.size:
            raise ValueError(f"a genome of layers {self.layers} has {self.size} weights, "
                             f"got {w.size}")
        return Genome(self.features, self.hidden, self.action, w, {**self.meta, **meta})

    def save(self, path: str | Path) -> Path:
        """Write the genome to ``path`` (``.npz``) atomically."""
        if self.weights is None:
            raise ValueError("a genome without weights cannot be saved")
        layers = np.asarray(self.layers, dtype=np.int64)

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as f:
                np.savez(f, format=np.int64(FORMAT), weights=self.weights, layers=layers,
                         features=self.features.array(), action=np.str_(self.action),
                         meta=np.str_(json.dumps(self.meta, sort_keys=True,
                                                 default=_plain)))
        return write_atomic(Path(path), write)


def _plain(value):
    """A numpy number or array in ``meta`` (a generation counter, a fitness) as JSON."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"meta holds a {type(value).__name__}, which JSON cannot write")


def load_genome(path: str | Path, key: str = "controller.options.genome") -> Genome:
    """The genome saved at ``path``; a missing or malformed file is a ConfigError at
    ``key``."""
    try:
        with np.load(path, allow_pickle=False) as data:
            version = int(data["format"])
            weights = np.asarray(data["weights"], dtype=np.float64)
            layers = tuple(int(v) for v in data["layers"])
            values = np.asarray(data["features"])
            if values.shape != (len(SPEC_FIELDS),) or values.dtype.kind not in "iu":
                raise ValueError(f"features is {values.dtype} {values.shape}, not "
                                 f"{len(SPEC_FIELDS)} integers")
            spec = FeatureSpec.of_array(values)
            action = str(data["action"])
            meta = json.loads(str(data["meta"]))
    except FileNotFoundError:
        raise ConfigError(key, f"{path} does not exist", allowed="a genome file saved by "
                          "swarmforage evolve (best.npz)") from None
    except (OSError, KeyError, ValueError, TypeError) as err:
        raise ConfigError(key, f"{path} is not a swarmforage genome ({err})",
                          allowed="a genome file saved by swarmforage evolve") from None
    if version != FORMAT:
        raise ConfigError(key, f"{path} is genome format {version}",
                          allowed=f"format {FORMAT}: evolve it again with this version")
    problem = spec.problem()
    if problem is not None:
        raise ConfigError(key, f"{path} has features {tuple(spec)}: {problem}",
                          allowed="a genome file saved by swarmforage evolve")
    if action not in ACTIONS or len(layers) < 2 or min(layers) < 1 \
            or layers[0] != spec.size or layers[-1] != 2 \
            or weights.ndim != 1 or weights.size != weight_count(layers):
        raise ConfigError(key, f"{path} has inconsistent layers {layers}, features "
                          f"{tuple(spec)} or {weights.size} weights",
                          allowed="a genome file saved by swarmforage evolve")
    return Genome(spec, layers[1:-1], action, weights, meta)
