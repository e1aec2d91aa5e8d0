"""The held-out evaluation as a table for people (``swarmforage evolve``)."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from .heldout import Evaluation
from .spec import Evolution


def print_evaluation(evaluation: Evaluation, evolution: Evolution, console: Console) -> None:
    """Mean +- sd of the best genome and the baseline, and the paired difference with its
    95 % t interval."""
    s = evaluation.summary()
    d = s["difference"]
    table = Table(title=f"{evolution.name}: held-out {s['metric']} over {s['trials']} "
                        f"trials (paired: the same seeds for both)")
    for column in ("controller", "mean", "sd"):
        table.add_column(column)
    table.add_row(f"best genome (generation {s['generation']})",
                  f"{s['best']['mean']:.4g}", f"{s['best']['sd']:.4g}")
    table.add_row(f"baseline ({evolution.scenario.controller.name})",
                  f"{s['baseline']['mean']:.4g}", f"{s['baseline']['sd']:.4g}")
    table.add_row("best - baseline", f"{d['mean']:.4g}", f"{d['sd']:.4g}")
    console.print(table)
    console.print(f"Paired difference: {d['mean']:.4g}, {d['level']:.0%} interval "
                  f"[{d['low']:.4g}, {d['high']:.4g}] ({d['interval']})")
