"""The figure of a sweep, one panel per metric it is given (its ``labels``' keys).

- One axis, or zipped axes: the metric against the swept value, each trial a faint dot and
  each cell's mean ± std (a numeric axis spanning a factor of ten or more is drawn on a log
  scale; other values are evenly spaced categories).
- A grid of two axes: a heat map of each cell's mean, annotated with mean ± std.

Grids of three axes or more have no figure. Saved as PNG and SVG like the run figures.
"""

from __future__ import annotations

from numbers import Real
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..figures import save
from ..storage import slug
from .dataset import SweepResults

_DOT, _MEAN = "#1f77b4", "black"


def sweep_figure(results: SweepResults, frame: pd.DataFrame, labels: dict[str, str],
                 folder: Path) -> list[Path]:
    """Draw the sweep's figure (if it has one) into ``folder``; returns the files written.
    ``frame`` is :func:`~swarmforage.sweep.report.metric_frame`, ``labels`` its metrics'."""
    plan = results.plan
    axes = list(plan["axes"])
    if len(axes) == 1 or plan["mode"] == "zip":
        fig = line_figure(frame, plan["cells"], axes, labels)
    elif len(axes) == 2:
        fig = heat_map(frame, plan["cells"], axes, labels)
    else:
        return []
    fig.suptitle(f"sweep {plan['name']}: base {plan['base']}, {plan['trials']} trials per "
                 "round")
    return save(fig, folder / slug(plan["name"]))


def _numeric(values: list) -> bool:
    return all(isinstance(v, Real) and not isinstance(v, bool) for v in values)


def line_figure(frame: pd.DataFrame, cells: list[dict], axes: list[str],
                labels: dict[str, str]) -> Figure:
    """Each metric against the swept value: trials as faint dots, mean ± std per cell."""
    values = [c["params"][axes[0]] for c in cells]
    numeric = len(axes) == 1 and _numeric(values)
    x = np.asarray(values, dtype=float) if numeric else np.arange(len(cells), dtype=float)
    log = numeric and x.min() > 0 and x.max() / x.min() >= 10
    width = 0.08 if not numeric else 0.015 * (np.ptp(x) or 1.0)  # of the linear jitter
    metrics = list(labels)
    fig = Figure(figsize=(4.2 * len(metrics), 3.9), layout="constrained")
    jitter = np.random.default_rng(0)  # fixed: the same figure every time
    for ax, metric in zip(fig.subplots(1, len(metrics)), metrics):
        means, stds = [], []
        for cell, xc in zip(cells, x):
            trial_values = frame.loc[frame["cell"] == cell["cell"], metric].dropna().to_numpy()
            u = jitter.uniform(-1, 1, trial_values.size)
            xs = xc * np.exp(0.05 * u) if log else xc + width * u
            ax.scatter(xs, trial_values, s=9, color=_DOT, alpha=0.25, lw=0, zorder=2)
            means.append(trial_values.mean() if trial_values.size else np.nan)
            stds.append(trial_values.std(ddof=1) if trial_values.size > 1 else 0.0)
        ax.errorbar(x, means, yerr=stds, color=_MEAN, marker="o", ms=4, capsize=3, lw=1.2,
                    zorder=3, label="mean ± std")
        if log:
            ax.set_xscale("log")
            ax.minorticks_off()
        ax.set_xticks(x, ["\n".join(_key(c["params"][a]) for a in axes) for c in cells])
        ax.set(xlabel=" / ".join(axes), title=labels[metric])
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8, frameon=False)
    return fig


def heat_map(frame: pd.DataFrame, cells: list[dict], axes: list[str],
             labels: dict[str, str]) -> Figure:
    """Each metric's cell means over a grid of two axes (rows: the first axis)."""
    rows = list(dict.fromkeys(_key(c["params"][axes[0]]) for c in cells))
    cols = list(dict.fromkeys(_key(c["params"][axes[1]]) for c in cells))
    metrics = list(labels)
    fig = Figure(figsize=(4.6 * len(metrics), 0.5 * len(rows) + 3.2), layout="constrained")
    for ax, metric in zip(fig.subplots(1, len(metrics)), metrics):
        mean = np.full((len(rows), len(cols)), np.nan)
        text = np.full(mean.shape, "", dtype=object)
        for cell in cells:
            i = rows.index(_key(cell["params"][axes[0]]))
            j = cols.index(_key(cell["params"][axes[1]]))
            values = frame.loc[frame["cell"] == cell["cell"], metric].dropna().to_numpy()
            if values.size:
                mean[i, j] = values.mean()
                std = values.std(ddof=1) if values.size > 1 else 0.0
                text[i, j] = f"{mean[i, j]:.3g}\n± {std:.2g}"
        image = ax.imshow(mean, origin="lower", cmap="viridis", aspect="auto", vmin=0.0,
                          vmax=1.0 if metric == "aggregated_fraction" else None)
        for (i, j), label in np.ndenumerate(text):
            if label:
                bright = image.norm(mean[i, j]) > 0.6
                ax.text(j, i, label, ha="center", va="center", fontsize=7,
                        color="black" if bright else "white")
        ax.set_xticks(range(len(cols)), cols)
        ax.set_yticks(range(len(rows)), rows)
        ax.set(xlabel=axes[1], ylabel=axes[0], title=labels[metric])
        fig.colorbar(image, ax=ax, shrink=0.85)
    return fig


def _key(value) -> str:
    """A parameter value as a tick label (and a hashable key)."""
    return f"{value:g}" if _numeric([value]) else str(value)
