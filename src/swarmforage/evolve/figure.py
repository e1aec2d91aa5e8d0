"""``fitness.png``: the generations' training fitness: the search centre's, the best and
the mean of the population (matplotlib, no
pyplot state, like :mod:`swarmforage.figures`)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

from matplotlib.figure import Figure  # noqa: E402

from ..atomic import write_atomic  # noqa: E402
from .spec import Evolution  # noqa: E402


def fitness_figure(path: Path, evolution: Evolution, history: list[dict]) -> Path:
    """The centre's, the best and the mean fitness per generation (each generation on
    new trial seeds, so the curves are noisy; the held-out evaluation is the claim)."""
    fig = Figure(figsize=(6.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    g = [row["generation"] for row in history]
    ax.plot(g, [row["centre"] for row in history], marker=".",
            label="search centre (the saved genome is the highest)")
    ax.plot(g, [row["best"] for row in history], marker=".", alpha=0.6,
            label="the population's best")
    ax.plot(g, [row["mean"] for row in history], marker=".", alpha=0.6,
            label="population mean")
    f = evolution.spec.fitness
    ax.set_xlabel("generation")
    ax.set_ylabel(f"{f.metric} (mean of {f.trials} trials)")
    ax.set_title(f"{evolution.name}: training fitness")
    ax.grid(alpha=0.3)
    ax.legend()
    return write_atomic(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
