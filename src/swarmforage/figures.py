"""The study's figures, drawn from a run's tables (matplotlib, no pyplot state).

Per scenario: (a) disks collected over time, one panel per round (mean and 16th–84th
percentile band over its trials); (b) the paper's Fig. 3a/3c, each trial's total per round
with the round's mean and 16th–84th percentiles; (c) Fig. 3e, robots aggregated at the end
per round (scenarios with enough robots); (d) Fig. 3b/3d, each round's initial poses in the
arena with the disks. The per-round figures draw the paper's stated best-round range. Counts
are bounded (0 to all disks or robots), so spreads are percentiles, which stay within what
happened, never a mean ± std that can pass the bound. Every figure carries a footer: package
version, master seed, trials per round. Each is saved as PNG and SVG.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Patch, Rectangle  # noqa: E402

from .task.metrics import foraging_read_time, measures_aggregation, round_stats  # noqa: E402
from .scenario import Scenario  # noqa: E402
from .storage import Results, slug, write_atomic  # noqa: E402
from .viewer.mplview import add_obstacles, add_world  # noqa: E402
from .viewer.shapes import world_shapes  # noqa: E402

FORMATS = ("png", "svg")
_ROUND_COLOURS = matplotlib.colormaps["tab10"].colors
_DISK_GREEN, _ROBOT, _PAPER, _UNDER = "#2ca02c", "#1f3a93", "#7f7f7f", "#d62728"


@dataclass(frozen=True)
class PaperRange:
    """A range the paper states for its best round: "68 % of the time between ``low`` and
    ``high``" (section III), of a metric read at ``read_at`` [s] in round ``round``."""

    round: int
    low: int
    high: int
    read_at: float


#: The paper's stated best-round ranges, per study scenario (its seed name, so both
#: controller variants) and metric; the other rounds appear only as dots in its Fig. 3.
PAPER_RANGES = {("paper-1robot", "collected"): PaperRange(4, 13, 15, 60.0),
                ("paper-5robots", "collected"): PaperRange(1, 37, 39, 60.0),
                ("paper-5robots", "aggregated"): PaperRange(2, 2, 4, 120.0)}


def paper_range(scenario: Scenario, metric: str) -> PaperRange | None:
    """The paper's range for ``metric`` of ``scenario``: only for a study scenario whose
    metric is read when the paper read it (a shorter run is not comparable)."""
    stated = PAPER_RANGES.get((scenario.seed_name, metric))
    read_at = (foraging_read_time(scenario) if metric == "collected"
               else scenario.run.duration)
    return stated if stated is not None and stated.read_at == read_at else None


#: Lower and upper percentile of every spread drawn (the paper's "68 % of the time").
PERCENTILES = (16.0, 84.0)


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
        footer = stamp_text(results.manifest, scenario)
        for what, fig in figures.items():
            stamp(fig, footer)
            written += save(fig, folder / f"{slug(name)}-{what}")
    return written


def stamp_text(manifest: dict, scenario: Scenario) -> str:
    """The footer of a run's figures: what made them, so that a figure alone says it."""
    return (f"swarmforage {manifest['version']} · master seed {manifest['plan']['seed']} · "
            f"{scenario.run.trials} trials per round")


def stamp(fig: Figure, text: str) -> None:
    """Write ``text`` small in the bottom right corner (as the figure's x label, so that
    the layout keeps room for it below everything else)."""
    fig.supxlabel(text, x=0.995, ha="right", fontsize=6, color="0.45")


def save(fig: Figure, stem: Path) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.svg`` (atomically)."""
    return [write_atomic(stem.with_suffix(f".{ext}"),
                         lambda tmp, ext=ext: fig.savefig(tmp, format=ext, dpi=150))
            for ext in FORMATS]


def _round_colour(round_number: int) -> tuple[float, float, float]:
    return _ROUND_COLOURS[(round_number - 1) % len(_ROUND_COLOURS)]


def spread(values: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The :data:`PERCENTILES` of ``values`` along ``axis`` (linear interpolation, as the
    summary tables): always within the smallest and largest value, so within the bounds
    of a bounded count."""
    low, high = np.percentile(np.asarray(values, dtype=np.float64), PERCENTILES, axis=axis)
    return low, high


def collected_over_time(counts: pd.DataFrame, scenario: Scenario) -> Figure:
    """(a) Disks collected over time, one panel per round (shared axes): every trial as a
    thin line, the mean over its trials and the 16th–84th percentile band."""
    rounds = sorted(int(r) for r in counts["round"].unique())
    cols = min(len(rounds), 2)
    rows = -(-len(rounds) // cols)
    fig = Figure(figsize=(4.2 * cols, 2.7 * rows + 0.5), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True)
    for ax in axes.flat[len(rounds):]:
        ax.set_visible(False)
    read = foraging_read_time(scenario)
    stated = paper_range(scenario, "collected")
    for ax, r in zip(axes.flat, rounds):
        group = counts[counts["round"] == r].sort_values(["trial", "time"])
        series = group["collected"].to_numpy().reshape(group["trial"].nunique(), -1)
        times = group["time"].to_numpy()[:series.shape[1]]
        colour = _round_colour(r)
        ax.plot(times, series.T, color="0.6", lw=0.4, alpha=0.5)
        low, high = spread(series)
        ax.fill_between(times, low, high, color=colour, alpha=0.25, lw=0)
        ax.plot(times, series.mean(axis=0), color=colour, lw=1.8)
        if read < scenario.run.duration:
            ax.axvline(read, color="0.4", ls="--", lw=0.8)
        if stated is not None and stated.round == r:
            ax.errorbar(stated.read_at + 0.012 * scenario.run.duration,  # beside the line
                        (stated.low + stated.high) / 2,
                        yerr=(stated.high - stated.low) / 2, color=_PAPER, capsize=4, lw=2.2,
                        zorder=5)
        ax.set_title(f"round {r} ({len(series)} trials)", fontsize=9)
        ax.grid(alpha=0.3)
    top = max(1.0, float(counts["collected"].max()), stated.high if stated else 0.0)
    axes[0, 0].set(xlim=(0, 1.03 * scenario.run.duration), ylim=(0, 1.04 * top))
    axes[0, 0].yaxis.get_major_locator().set_params(integer=True)
    for ax in axes[-1, :]:
        ax.set_xlabel("simulated time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("disks collected")
    handles = [Line2D([], [], color="0.25", lw=1.8, label="mean over trials"),
               Patch(color="0.25", alpha=0.25, lw=0, label="16th–84th percentile"),
               Line2D([], [], color="0.6", lw=0.6, label="one trial")]
    if read < scenario.run.duration:
        handles.append(Line2D([], [], color="0.4", ls="--", lw=0.8,
                              label=f"foraging total read at {read:g} s"))
    if stated is not None and stated.round in rounds:
        handles.append(Line2D([], [], color=_PAPER, lw=2.2, marker="_", ms=8,
                              label=f"paper: {stated.low}–{stated.high} (68 %, its best "
                                    f"round, {stated.round})"))
    axes[0, 0].legend(handles=handles, loc="lower right", fontsize=6.5, frameon=False)
    fig.suptitle(f"{scenario.name}: disks collected over time", fontsize=11)
    return fig


def _side_by_side(values: np.ndarray, width: float = 0.045) -> np.ndarray:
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


def metric_bound(scenario: Scenario, metric: str) -> int:
    """The largest value ``metric`` can take: every disk, or every robot."""
    return scenario.disks.n if metric == "collected" else scenario.robots.count


def per_round(trials: pd.DataFrame, scenario: Scenario, metric: str) -> Figure:
    """(b)/(c) Each trial's ``metric`` as a dot per round, the round's mean with its
    16th–84th percentiles as the bar, and the paper's stated best-round range."""
    ylabel, title, read_time = _PER_ROUND_LABELS[metric]
    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = fig.add_subplot()
    rounds = sorted(trials["round"].unique())
    stated = paper_range(scenario, metric)
    handles = [Line2D([], [], ls="", marker="o", color="0.55", label="one trial")]
    for r in rounds:
        values = trials.loc[trials["round"] == r, metric].to_numpy()
        colour = _round_colour(int(r))
        ax.scatter(r - 0.12 + _side_by_side(values), values, s=22, color=colour, alpha=0.8,
                   edgecolor="white", lw=0.5, zorder=3, clip_on=False)
        stats = round_stats(values)
        # the mean can lie outside the percentiles (a skewed round): drawn apart
        bar = ax.errorbar(r + 0.22, (stats.p16 + stats.p84) / 2,
                          yerr=(stats.p84 - stats.p16) / 2, fmt="none", ecolor="black",
                          capsize=4, zorder=4, label="16th–84th percentile")
        mean = ax.plot(r + 0.22, stats.mean, "o", color="black", ms=5, zorder=5,
                       label="round mean")[0]
        ax.annotate(f"{stats.mean:.1f}\n{stats.p16:.1f}–{stats.p84:.1f}",
                    (r + 0.28, stats.mean), fontsize=7, va="center")
    handles += [mean, bar]
    if stated is not None and stated.round in rounds:
        # behind the round's column, so that it hides no dot, bar or label
        ax.add_patch(Rectangle((stated.round - 0.5, stated.low), 1.0,
                               stated.high - stated.low, facecolor=_PAPER, alpha=0.2, lw=0,
                               zorder=0))
        handles.append(Patch(facecolor=_PAPER, alpha=0.2, lw=0,
                             label=f"paper: 68 % of trials in {stated.low}–{stated.high} "
                                   f"(its best round, {stated.round})"))
    ax.set_xticks(rounds, [f"round {r}" for r in rounds])
    ax.set_xlim(min(rounds) - 0.6, max(rounds) + 0.8)
    fig.legend(handles=handles, loc="outside upper center", ncols=len(handles), fontsize=7,
               frameon=False)  # outside: never over a dot
    ax.set(title=title.format(name=scenario.name),
           ylabel=ylabel.format(t=read_time(scenario), g=scenario.metrics.min_group))
    if metric == "aggregated":  # every possible value, 0 to all robots
        low, high = 0.0, float(scenario.robots.count)
    else:  # disks: the range the trials (and the paper) span
        low = min(float(trials[metric].min()), stated.low if stated else np.inf)
        high = max(float(trials[metric].max()), stated.high if stated else -np.inf)
    pad = 0.05 * max(high - low, 4.0)  # room above and below, so end dots show whole
    ax.set_ylim(low - pad, high + pad)
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.grid(axis="y", alpha=0.3)
    return fig


def disks_under_start(scenario: Scenario, round_index: int) -> np.ndarray:
    """``(K, 2)`` centres of the disks a start pose of round ``round_index`` (0-based)
    overlaps: a property of the scene and the poses, worth seeing (docs/model.md)."""
    disks, poses = scenario.item_positions(), scenario.robot_poses(round_index + 1)
    gap = np.hypot(*(disks[:, None, :] - poses[None, :, :2]).transpose(2, 0, 1))
    return disks[(gap < scenario.robots.radius + scenario.disks.radius).any(axis=1)]


def initial_poses(scenario: Scenario) -> Figure:
    """(d) Each round's initial robot poses in the arena, with the disks (to scale; the
    heading arrows are longer than a body so that they can be read); a disk under a start
    pose is ringed in red."""
    rounds = scenario.round_numbers
    cols = min(len(rounds), 2)
    rows = -(-len(rounds) // cols)
    fig = Figure(figsize=(4.2 * cols, 4.3 * rows + 0.4), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    half = scenario.arena.half
    shapes = world_shapes(scenario.arena, scenario.obstacles, scenario.regions)
    xmin, xmax, ymin, ymax = shapes.extent
    disks = scenario.item_positions()
    arrow = 0.2 * half
    ringed = False
    for ax in axes.flat[len(rounds):]:
        ax.set_visible(False)
    for ax, r in zip(axes.flat, rounds):
        add_world(ax, shapes, floor_colour="0.97", wall_colour="0.45")
        add_obstacles(ax, shapes, wall_colour="0.45")
        ax.add_collection(PatchCollection([Circle(xy, scenario.disks.radius) for xy in disks],
                                          color=_DISK_GREEN, alpha=0.55, lw=0))
        under = disks_under_start(scenario, r - 1)
        ringed = ringed or len(under) > 0
        ax.scatter(under[:, 0], under[:, 1], s=150, facecolors="none", edgecolors=_UNDER,
                   lw=1.3, zorder=2)
        poses = scenario.robot_poses(r)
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
        ax.set(xlim=(xmin, xmax), ylim=(ymin, ymax), aspect="equal", title=f"round {r}",
               xlabel="x [m]", ylabel="y [m]")
    count = scenario.robots.count
    fig.suptitle(f"{scenario.name}: initial poses of {count} robot{'s' * (count > 1)} "
                 f"(arrows: heading) and {len(disks)} disks (green)"
                 + ("\nringed red: a disk that a robot overlaps at the start" if ringed else ""))
    return fig
