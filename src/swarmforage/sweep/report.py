"""The report of a sweep: per cell, the study's metrics over its trials.

Per trial (:func:`metric_frame`), from the rows of the dataset and the cell's scenario:

- ``collected``: disks collected by the foraging time (``run.foraging_time``, 60 s);
- ``rate_per_robot``: that, per robot and minute of foraging, where interference shows;
- ``aggregated_fraction``: the fraction of robots in a group at the end (NaN for a cell
  with fewer robots than ``metrics.min_group``, where it means nothing);
- every other per-trial metric the cells report (``metrics.report``: delivered,
  time_to_collect_all, a user's metric), by its column.

Per cell, :class:`~swarmforage.task.metrics.RoundStats` of each, rendered as a rich table, as
Markdown (``summary.md``) and as JSON (``summary.json``; ``swarmforage report --json``).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
from rich.console import Console
from rich.table import Table

from ..metrics import ID_COLUMNS, get_metric, help_text, metric_names
from ..task.metrics import foraging_read_time, measures_aggregation, round_stats
from ..report import FIGURES, markdown_table
from ..storage import write_json, write_text
from .dataset import SweepResults

METRICS = ("collected", "rate_per_robot", "aggregated_fraction")
#: The trials table's columns behind :data:`METRICS`, not shown again as reported metrics.
_STUDY_COLUMNS = ("collected", "collected_final", "aggregated")
#: Short column titles; :func:`metric_labels` says what each counts.
TITLES = {"collected": "Collected", "rate_per_robot": "Per robot per min",
          "aggregated_fraction": "Aggregated fraction"}


def metric_frame(results: SweepResults) -> pd.DataFrame:
    """The trial rows with the per-robot metrics added (see the module docstring)."""
    sc = results.scenarios
    name = results.trials["scenario"]
    robots = name.map({n: s.robots.count for n, s in sc.items()})
    minutes = name.map({n: foraging_read_time(s) / 60.0 for n, s in sc.items()})
    minutes = minutes.where(minutes > 0)  # foraging_time = 0: no rate (NaN), not infinity
    grouped = name.map({n: measures_aggregation(s) for n, s in sc.items()})
    return results.trials.assign(
        rate_per_robot=results.trials["collected"] / robots / minutes,
        aggregated_fraction=(results.trials["aggregated"] / robots).where(grouped))


def other_metrics(results: SweepResults) -> list[str]:
    """The reported per-trial metrics beyond the study's: the trials table's columns that
    are neither ids, the sweep's parameters nor :data:`METRICS`' own."""
    skip = {*ID_COLUMNS, *_STUDY_COLUMNS, *results.plan["axes"]}
    return [c for c in results.trials.columns if c not in skip]


def metric_labels(results: SweepResults) -> dict[str, str]:
    """What each metric counts, with its read time when every cell reads it at one time;
    the other reported metrics by their help text (a user's by its column)."""
    scenarios = list(results.scenarios.values())
    reads = {foraging_read_time(s) for s in scenarios}
    ends = {s.run.duration for s in scenarios}
    read = f"{reads.pop():g} s" if len(reads) == 1 else "the foraging time"
    end = f"{ends.pop():g} s" if len(ends) == 1 else "the end"
    group = min(s.metrics.min_group for s in scenarios)
    return {"collected": f"disks collected by {read}",
            "rate_per_robot": f"disks per robot per minute, by {read}",
            "aggregated_fraction": f"fraction of robots in a group of ≥ {group} at {end}",
            **{c: help_text(get_metric(c)) if c in metric_names() else c
               for c in other_metrics(results)}}


def summary(results: SweepResults) -> dict:
    """JSON-ready summary: the sweep, and per cell its parameters and each metric's
    statistics (``None`` where a metric means nothing for the cell)."""
    frame = metric_frame(results)
    cells = []
    for cell in results.plan["cells"]:
        rows = frame[frame["cell"] == cell["cell"]]
        stats = {}
        for metric in (*METRICS, *other_metrics(results)):
            values = rows[metric].dropna().to_numpy()
            stats[metric] = round_stats(values).as_dict() if values.size else None
        cells.append({"cell": cell["cell"], "params": cell["params"], "trials": len(rows),
                      **stats})
    plan = results.plan
    return {"sweep": plan["name"], "base": plan["base"], "mode": plan["mode"],
            "axes": list(plan["axes"]), "seed": plan["seed"],
            "trials_per_round": plan["trials"], "metrics": metric_labels(results),
            "cells": cells}


def _mean_std(stats: dict | None, digits: int) -> str:
    if stats is None or math.isnan(stats["mean"]):
        return "–"
    return f"{stats['mean']:.{digits}f} ± {stats['std']:.{digits}f}"


def table(summary_data: dict) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the summary table: cell, axis values, trials, metrics."""
    others = [m for m in summary_data["metrics"] if m not in METRICS]
    header = ["Cell", *summary_data["axes"], "Trials",
              *(TITLES.get(m, m) for m in (*METRICS, *others))]
    rows = [[str(c["cell"]), *(str(c["params"][a]) for a in summary_data["axes"]),
             str(c["trials"]), _mean_std(c["collected"], 1),
             _mean_std(c["rate_per_robot"], 2), _mean_std(c["aggregated_fraction"], 2),
             *(_mean_std(c[m], 2) for m in others)]
            for c in summary_data["cells"]]
    return header, rows


def print_summary(summary_data: dict, console: Console) -> None:
    header, rows = table(summary_data)
    out = Table(*header, title=f"sweep {summary_data['sweep']} (mean ± std over trials)",
                title_justify="left")
    for row in rows:
        out.add_row(*row)
    console.print(out)
    console.print(legend(summary_data), style="dim")


def legend(summary_data: dict) -> str:
    """What the metric columns count, and the statistics shown."""
    return ("; ".join(f"{TITLES.get(m, m)}: {label}"
                      for m, label in summary_data["metrics"].items())
            + ". Mean ± sample standard deviation (n − 1) over each cell's trials.")


def markdown(results: SweepResults, summary_data: dict, figures: list[Path]) -> str:
    """``summary.md``: what was swept, the table and the figures."""
    m, plan = results.manifest, results.plan
    about = [plan["description"], ""] if plan["description"] else []
    lines = [f"# Sweep: {plan['name']}", "", *about,
             f"swarmforage {m['version']}, base scenario `{plan['base']}`, {plan['mode']} over "
             f"{', '.join(f'`{a}`' for a in plan['axes'])}, {plan['trials']} trials per round, "
             f"master seed {plan['seed']}, started {m['started']} on {m['host']['name']}.", "",
             legend(summary_data), "", markdown_table(*table(summary_data)), "", "## Figures",
             ""]
    lines += [f"![{p.stem}]({FIGURES}/{p.name})" for p in figures if p.suffix == ".png"]
    if not figures:
        lines.append("None: a sweep has a figure when it runs over one axis, zipped axes or "
                     f"a grid of two, and `swarmforage report {results.path}` draws it.")
    return "\n".join(lines) + "\n"


def write_sweep_report(results: SweepResults, figures: bool = True) -> list[Path]:
    """(Re-)write ``summary.json``, ``summary.md`` and (if ``figures``) the sweep's figure
    in its folder; returns the files written."""
    data = summary(results)
    drawn: list[Path] = []
    if figures:
        from .figures import sweep_figure  # matplotlib loads only when drawing
        drawn = sweep_figure(results, metric_frame(results), data["metrics"],
                             results.path / FIGURES)
    return [write_json(results.path / "summary.json", data),
            write_text(results.path / "summary.md", markdown(results, data, drawn)), *drawn]

