"""The study's figures, drawn from a run's tables (matplotlib, no pyplot state).

Per scenario: (a) disks collected over time, mean ± std band per round; (b) the paper's
Fig. 3a/3c, each trial's total per round with the round's mean ± std; (c) Fig. 3e, robots
aggregated at the end per round (scenarios with enough robots); (d) Fig. 3b/3d, each round's
initial poses in the arena with the disks. Each is saved as PNG and SVG.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from .metrics import foraging_read_time, mean_std, measures_aggregation  # noqa: E402
from .scenario import Scenario  # noqa: E402
from .storage import Results, slug, write_atomic  # noqa: E402

FORMATS = ("png", "svg")
_ROUND_COLOURS = matplotlib.colormaps["tab10"].colors
_DISK_GREEN, _ROBOT = "#2ca02c", "#1f3a93"


def make_figures(results: Results, folder: Path) -> list[Path]:
    """Draw every figure of ``results`` into ``folder``; returns the files written."""
    written = []
    for name, scenario in results.scenarios.items():
        trials = results.trials[results.trials["scenario"] == name]
        counts = results.counts[results.counts["scenario"] == name]
        figures = {"collected-over-time": collected_over_time(counts, scenario),
                   "collected-per-round": per_round(trials, scenario, "collected")}
        if measures_aggregation(scenario):
            figures["aggregated-per-round"] = per_round(trials, scenario, "aggregated")
        figures["initial-poses"] = initial_poses(scenario)
        for what, fig in figures.items():
            written += save(fig, folder / f"{slug(name)}-{what}")
    return written


def save(fig: Figure, stem: Path) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.svg`` (atomically)."""
    return [write_atomic(stem.with_suffix(f".{ext}"),
                         lambda tmp, ext=ext: fig.savefig(tmp, format=ext, dpi=150))
            for ext in FORMATS]


def _round_colour(round_number: int) -> tuple[float, float, float]:
    return _ROUND_COLOURS[(round_number - 1) % len(_ROUND_COLOURS)]


def collected_over_time(counts: pd.DataFrame, scenario: Scenario) -> Figure:
    """(a) Disks collected over time: per round, the mean over its trials ± one std."""
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for r, group in counts.groupby("round", sort=True):
        group = group.sort_values(["trial", "time"])
        series = group["collected"].to_numpy().reshape(group["trial"].nunique(), -1)
        times = group["time"].to_numpy()[:series.shape[1]]
        mean, std = mean_std(series)
        colour = _round_colour(int(r))
        ax.plot(times, mean, color=colour, lw=1.8,
                label=f"round {r} ({len(series)} trials)")
        ax.fill_between(times, mean - std, mean + std, color=colour, alpha=0.18, lw=0)
    read = foraging_read_time(scenario)
    if read < scenario.run.duration:
        ax.axvline(read, color="0.4", ls="--", lw=1)
        ax.text(read, 0.02, f" foraging total read at {read:g} s", color="0.3",
                transform=ax.get_xaxis_transform(), fontsize=8)
    ax.set(title=f"{scenario.name}: disks collected over time (mean ± std over trials)",
           xlabel="simulated time [s]", ylabel="disks collected", xlim=(0, scenario.run.duration))
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, frameon=False)
    return fig


def _spread(values: np.ndarray, width: float = 0.045) -> np.ndarray:
    """Horizontal offsets so that equal values sit side by side instead of on top."""
    offsets = np.zeros(len(values))
    for v in np.unique(values):
        same = np.flatnonzero(values == v)
        offsets[same] = (np.arange(len(same)) - (len(same) - 1) / 2) * width
    return offsets


_PER_ROUND_LABELS = {
    "collected": ("disks collected by t = {t:g} s", "{name}: disks collected per round",
                  foraging_read_time),
    "aggregated": ("robots in a group of ≥ {g} at t = {t:g} s",
                   "{name}: robots aggregated per round",
                   lambda sc: sc.run.duration),
}


def per_round(trials: pd.DataFrame, scenario: Scenario, metric: str) -> Figure:
    """(b)/(c) Each trial's ``metric`` as a dot per round, and the round's mean ± std."""
    ylabel, title, read_time = _PER_ROUND_LABELS[metric]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    rounds = sorted(trials["round"].unique())
    for r in rounds:
        values = trials.loc[trials["round"] == r, metric].to_numpy()
        colour = _round_colour(int(r))
        ax.scatter(r - 0.12 + _spread(values), values, s=22, color=colour, alpha=0.8,
                   edgecolor="white", lw=0.5, zorder=3)
        mean, std = mean_std(values)
        bar = ax.errorbar(r + 0.22, mean, yerr=std, fmt="o", color="black", ms=5, capsize=4,
                          zorder=4, label="round mean ± std")
        ax.annotate(f"{mean:.1f} ± {std:.1f}", (r + 0.3, mean), fontsize=8, va="center")
    ax.set_xticks(rounds, [f"round {r}" for r in rounds])
    ax.set_xlim(min(rounds) - 0.6, max(rounds) + 0.8)
    ax.legend(handles=[Line2D([], [], ls="", marker="o", color="0.55", label="one trial"), bar],
              loc="best", fontsize=8)
    ax.set(title=title.format(name=scenario.name),
           ylabel=ylabel.format(t=read_time(scenario), g=scenario.metrics.min_group))
    top = scenario.robots.count + 0.3 if metric == "aggregated" else max(1.0, ax.get_ylim()[1])
    ax.set_ylim(-0.04 * top, top)  # a little below 0, so that dots at 0 show whole
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.grid(axis="y", alpha=0.3)
    return fig


def initial_poses(scenario: Scenario) -> Figure:
    """(d) Each round's initial robot poses in the arena, with the disks (to scale; the
    heading arrows are longer than a body so that they can be read)."""
    rounds = scenario.round_numbers
    cols = min(len(rounds), 2)
    rows = -(-len(rounds) // cols)
    fig = Figure(figsize=(4.2 * cols, 4.3 * rows + 0.4), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    half, wall = scenario.arena.half, scenario.arena.wall_thickness
    disks = scenario.disk_positions()
    arrow = 0.2 * half
    for ax in axes.flat[len(rounds):]:
        ax.set_visible(False)
    for ax, r in zip(axes.flat, rounds):
        ax.add_patch(Rectangle((-half - wall, -half - wall), 2 * (half + wall),
                               2 * (half + wall), color="0.45"))
        ax.add_patch(Rectangle((-half, -half), 2 * half, 2 * half, color="0.97"))
        ax.add_collection(PatchCollection([Circle(xy, scenario.disks.radius) for xy in disks],
                                          color=_DISK_GREEN, alpha=0.55, lw=0))
        poses = scenario.initial_poses(r - 1)
        for i, (x, y, heading) in enumerate(poses):
            ax.add_patch(Circle((x, y), scenario.robots.radius, facecolor=_ROBOT,
                                edgecolor="black", lw=0.8, zorder=3))
            ax.annotate("", (x + arrow * np.cos(heading), y + arrow * np.sin(heading)),
                        (x, y), arrowprops={"arrowstyle": "-|>", "color": _ROBOT, "lw": 1.6,
                                            "shrinkA": 0, "shrinkB": 0}, zorder=4)
            if len(poses) > 1:
                behind = (-11 * np.cos(heading), -11 * np.sin(heading))  # opposite the arrow
                ax.annotate(str(i + 1), (x, y), behind, textcoords="offset points",
                            ha="center", va="center", fontsize=8, fontweight="bold",
                            color=_ROBOT)
        lim = half + wall
        ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", title=f"round {r}",
               xlabel="x [m]", ylabel="y [m]")
    count = scenario.robots.count
    fig.suptitle(f"{scenario.name}: initial poses of {count} robot{'s' * (count > 1)} "
                 f"(arrows: heading) and {len(disks)} disks (green)")
    return fig
