"""Figures: every figure is written, and each draws the numbers it claims to."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PatchCollection, PathCollection
from matplotlib.patches import Circle

from swarmforage import figures
from swarmforage.scenario import load_scenario
from swarmforage.storage import Results

TRIALS, STEPS = 3, 11


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Results:
    """Made-up results of both paper scenarios (no simulation needed to test drawing)."""
    rng = np.random.default_rng(0)
    scenarios = [load_scenario("paper-1robot"), load_scenario("paper-5robots")]
    trials, counts = [], []
    for sc in scenarios:
        for r in sc.round_numbers:
            series = np.cumsum(rng.integers(0, 2, size=(TRIALS, STEPS)), axis=1)
            trials.append(pd.DataFrame({
                "scenario": sc.name, "round": r, "trial": np.arange(TRIALS),
                "seed": rng.integers(0, 2**40, TRIALS), "collected": series[:, 5],
                "collected_final": series[:, -1],
                "aggregated": rng.integers(0, sc.robots.count + 1, TRIALS)}))
            counts.append(pd.DataFrame({
                "scenario": sc.name, "round": r, "trial": np.repeat(np.arange(TRIALS), STEPS),
                "time": np.tile(np.arange(STEPS) * 0.05, TRIALS),
                "collected": series.reshape(-1)}))
    manifest = {"plan": {"seed": 1, "scenarios": [s.to_dict() for s in scenarios]}}
    return Results(tmp_path_factory.mktemp("figs"), manifest, pd.concat(trials),
                   pd.concat(counts))


def test_every_figure_as_png_and_svg(results):
    written = figures.make_figures(results, results.path / "figures")
    names = {p.name for p in written}
    assert len(names) == 2 * 7 and all(p.stat().st_size > 1000 for p in written)
    assert "paper-5robots-aggregated-per-round.svg" in names
    assert "paper-1robot-aggregated-per-round.png" not in names  # one robot: no groups
    assert (results.path / "figures" / "paper-1robot-initial-poses.png").read_bytes()[:4] \
        == b"\x89PNG"


def _one(results, name):
    return (results.scenarios[name], results.trials[results.trials["scenario"] == name],
            results.counts[results.counts["scenario"] == name])


def test_collected_over_time_draws_each_rounds_mean_and_band(results):
    sc, _, counts = _one(results, "paper-5robots")
    ax = figures.collected_over_time(counts, sc).axes[0]
    assert ax.get_xlabel() == "simulated time [s]" and ax.get_ylabel() == "disks collected"
    lines = [line for line in ax.get_lines() if line.get_label().startswith("round")]
    assert len(lines) == 4
    for r, line in enumerate(lines, start=1):
        series = counts[counts["round"] == r].sort_values(["trial", "time"])
        series = series["collected"].to_numpy().reshape(TRIALS, STEPS)
        np.testing.assert_allclose(line.get_ydata(), series.mean(axis=0))
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    first = counts[counts["round"] == 1]["collected"].to_numpy().reshape(TRIALS, STEPS)
    top = first.mean(axis=0) + first.std(axis=0, ddof=1)
    assert band.max() == pytest.approx(top.max())


@pytest.mark.parametrize("metric, ylabel", [
    ("collected", "disks collected by t = 60 s"),
    ("aggregated", "robots in a group of ≥ 2 at t = 120 s")])
def test_per_round_draws_every_trial_and_the_mean(results, metric, ylabel):
    sc, trials, _ = _one(results, "paper-5robots")
    ax = figures.per_round(trials, sc, metric).axes[0]
    dots = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert len(dots) == 4
    for r, collection in enumerate(dots, start=1):
        values = trials.loc[trials["round"] == r, metric].to_numpy()
        assert sorted(collection.get_offsets()[:, 1]) == sorted(values)
    means = [t.get_text() for t in ax.texts]
    values = trials.loc[trials["round"] == 1, metric]
    assert means[0] == f"{values.mean():.1f} ± {values.std(ddof=1):.1f}"
    assert ax.get_ylabel() == ylabel and ax.get_title().startswith("paper-5robots: ")


def test_initial_poses_draws_the_robots_where_the_scenario_puts_them(results):
    sc = results.scenarios["paper-5robots"]
    fig = figures.initial_poses(sc)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"round {r}" for r in range(1, 5)]
    for r, ax in enumerate(panels, start=1):
        robots = [p.center for p in ax.patches if isinstance(p, Circle)]
        np.testing.assert_allclose(robots, sc.initial_poses(r - 1)[:, :2])
        disks = [c for c in ax.collections if isinstance(c, PatchCollection)]
        assert len(disks) == 1 and len(disks[0].get_paths()) == 40
        assert ax.get_xlabel() == "x [m]" and ax.get_aspect() == 1.0
