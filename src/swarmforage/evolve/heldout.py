"""The held-out evaluation: the best genome against the scenario's own controller on
trials no training generation saw, paired (same seeds, so the same layouts, for both).

The paired differences' 95 % interval is Student's t interval of their mean
(``scipy.stats.t``): trials are independent draws of a random layout, and with >= 100 of
them the mean's sampling distribution is close to normal even for counts.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import write_atomic
from .fitness import Job, Runner
from .spec import Evolution

#: The interval's coverage.
LEVEL = 0.95


@dataclass(frozen=True)
class Evaluation:
    """Per held-out trial: ``seeds``, the ``best``'s and the ``baseline``'s metric."""

    metric: str
    seeds: np.ndarray
    best: np.ndarray
    baseline: np.ndarray
    generation: int

    @property
    def difference(self) -> np.ndarray:
        return self.best - self.baseline

    def summary(self) -> dict:
        """Means, standard deviations and the paired difference's t interval."""
        from scipy import stats
        n, d = self.seeds.size, self.difference
        sd = float(np.std(d, ddof=1)) if n > 1 else math.nan
        half = float(stats.t.ppf(0.5 + LEVEL / 2, n - 1) * sd / math.sqrt(n)) if n > 1 \
            else math.nan
        mean = float(d.mean())

        def side(v: np.ndarray) -> dict:
            return {"mean": float(v.mean()),
                    "sd": float(np.std(v, ddof=1)) if n > 1 else math.nan}
        return {"metric": self.metric, "trials": n, "generation": self.generation,
                "best": side(self.best), "baseline": side(self.baseline),
                "difference": {"mean": mean, "sd": sd, "level": LEVEL,
                               "low": mean - half, "high": mean + half,
                               "interval": "Student t on the paired differences"}}

    def write(self, folder: Path) -> None:
        """``evaluation.csv`` (a row per trial) and ``evaluation.json`` (the summary)."""
        text = io.StringIO()
        w = csv.writer(text, lineterminator="\n")
        w.writerow(["trial", "seed", "best", "baseline", "difference"])
        for i, row in enumerate(zip(self.seeds, self.best, self.baseline, self.difference)):
            w.writerow([i, int(row[0]), *map(repr, map(float, row[1:]))])
        write_atomic(folder / "evaluation.csv", lambda p: p.write_text(text.getvalue()))
        # one trial has no sd (NaN); otherwise every number is finite
        summary = json.dumps(self.summary(), indent=2, allow_nan=self.seeds.size == 1)
        write_atomic(folder / "evaluation.json", lambda p: p.write_text(summary + "\n"))


def evaluate_best(evolution: Evolution, x: np.ndarray, generation: int, runner: Runner,
                  train_seeds: np.ndarray) -> Evaluation:
    """The best genome ``x`` (of ``generation``) and the baseline on the held-out seeds;
    ``train_seeds``: every training seed so far, which none of them may be."""
    seeds = evolution.held_out_seeds()
    shared = np.intersect1d(seeds, train_seeds)
    assert shared.size == 0, f"held-out seeds {shared[:3]} are training seeds"
    sc = evolution.train
    if evolution.genome is not None:
        best = Job((sc,), seeds, evolution.genome, np.asarray(x, np.float64)[None, :])
    else:
        best = Job((sc.replace(controller=evolution.controller_of(x)),), seeds)
    return Evaluation(evolution.spec.fitness.metric, seeds, runner(best)[0],
                      runner(Job((sc,), seeds))[0], generation)
