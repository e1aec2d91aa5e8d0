"""Figures: every figure is written, and each draws the numbers it claims to."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.collections import PatchCollection, PathCollection, PolyCollection
from matplotlib.container import ErrorbarContainer
from matplotlib.patches import Circle, Rectangle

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
    manifest = {"version": "9.9.9", "plan": {"seed": 1,
                                             "scenarios": [s.to_dict() for s in scenarios]}}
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


def test_collected_over_time_draws_one_panel_per_round_with_mean_and_percentiles(results):
    sc, _, counts = _one(results, "paper-5robots")
    panels = [ax for ax in figures.collected_over_time(counts, sc).axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"round {r} ({TRIALS} trials)"
                                                 for r in range(1, 5)]
    assert panels[-1].get_xlabel() == "simulated time [s]"
    assert panels[0].get_ylabel() == "disks collected"
    for r, ax in enumerate(panels, start=1):
        series = counts[counts["round"] == r].sort_values(["trial", "time"])
        series = series["collected"].to_numpy().reshape(TRIALS, STEPS)
        np.testing.assert_allclose(ax.get_lines()[TRIALS].get_ydata(), series.mean(axis=0))
        band = ax.collections[0].get_paths()[0].vertices[:, 1]
        assert band.max() == pytest.approx(np.percentile(series, 84, axis=0).max())
        assert band.min() == pytest.approx(np.percentile(series, 16, axis=0).min())


def test_every_figure_carries_the_version_seed_and_trials_footer(results):
    footer = "swarmforage 9.9.9 · master seed 1 · 10 trials per round"
    sc = results.scenarios["paper-5robots"]
    assert figures.stamp_text(results.manifest, sc) == footer
    fig = figures.initial_poses(sc)
    figures.stamp(fig, footer)
    assert fig.get_supxlabel() == footer


def _paper_band(ax) -> Rectangle | None:
    bands = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_zorder() == 0]
    return bands[0] if bands else None


@pytest.mark.parametrize("name, metric, round_number, low, high", [
    ("paper-1robot", "collected", 4, 13, 15), ("paper-5robots", "collected", 1, 37, 39),
    ("paper-5robots", "aggregated", 2, 2, 4), ("paper-5robots-text", "aggregated", 2, 2, 4)])
def test_per_round_figures_draw_the_papers_best_round_range(name, metric, round_number,
                                                            low, high):
    sc = load_scenario(name)
    trials = pd.DataFrame({"round": np.repeat([1, 2, 3, 4], 2), metric: np.arange(8) % 3})
    ax = figures.per_round(trials, sc, metric).axes[0]
    band = _paper_band(ax)
    assert band.get_y() == low and band.get_y() + band.get_height() == high
    assert round_number - 0.5 <= band.get_x() < round_number
    labels = [t.get_text() for t in ax.figure.legends[0].get_texts()]
    assert f"paper: 68 % of trials in {low}–{high} (its best round, {round_number})" in labels
    short = figures.per_round(trials, sc.replace(run=dataclasses.replace(
        sc.run, duration=30.0)), metric).axes[0]
    assert _paper_band(short) is None  # read at another time: not comparable


BOUNDED = st.integers(1, 12).flatmap(lambda n: st.tuples(
    st.sampled_from(["collected", "aggregated"]),
    st.lists(st.lists(st.integers(0, 40), min_size=n, max_size=n), min_size=1, max_size=4)))


@settings(max_examples=10, deadline=None)
@given(BOUNDED)
def test_spreads_never_leave_the_metrics_bounds_and_end_dots_show(case):
    metric, per_round_values = case
    sc = load_scenario("paper-5robots")
    bound = figures.metric_bound(sc, metric)
    values = [[min(v, bound) for v in vs] for vs in per_round_values]
    trials = pd.DataFrame({"round": np.repeat(np.arange(1, len(values) + 1), len(values[0])),
                           metric: np.concatenate(values)})
    ax = figures.per_round(trials, sc, metric).axes[0]
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == len(values)
    for bar, vs in zip(bars, values):
        ends = np.concatenate([seg[:, 1] for seg in bar.lines[2][0].get_segments()])
        assert min(vs) - 1e-9 <= ends.min() and ends.max() <= max(vs) + 1e-9
        assert 0 <= ends.min() and ends.max() <= bound
    bottom, top = ax.get_ylim()
    assert bottom < min(map(min, values)) and top > max(map(max, values))  # end dots whole
    assert all(not c.get_clip_on() for c in ax.collections if isinstance(c, PathCollection))


@settings(max_examples=10, deadline=None)
@given(st.lists(st.lists(st.integers(0, 40), min_size=4, max_size=4), min_size=1,
                max_size=12))
def test_the_collection_band_stays_within_what_the_trials_collected(trials):
    series = np.maximum.accumulate(np.array(trials), axis=1)  # counts never decrease
    counts = pd.DataFrame({"round": 1, "trial": np.repeat(np.arange(len(series)), 4),
                           "time": np.tile(np.arange(4) * 0.05, len(series)),
                           "collected": series.reshape(-1)})
    ax = figures.collected_over_time(counts, load_scenario("paper-5robots")).axes[0]
    band = next(c for c in ax.collections if isinstance(c, PolyCollection))
    ys = band.get_paths()[0].vertices[:, 1]
    assert series.min() <= ys.min() and ys.max() <= series.max() <= 40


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
    p16, p84 = np.percentile(values, [16, 84])
    assert means[0] == f"{values.mean():.1f}\n{p16:.1f}–{p84:.1f}"
    assert ax.get_ylabel() == ylabel and ax.get_title().startswith("paper-5robots: ")


def test_initial_poses_draws_the_robots_where_the_scenario_puts_them(results):
    sc = results.scenarios["paper-5robots"]
    fig = figures.initial_poses(sc)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == [f"round {r}" for r in range(1, 5)]
    for r, ax in enumerate(panels, start=1):
        robots = [p.center for p in ax.patches if isinstance(p, Circle)]
        np.testing.assert_allclose(robots, sc.robot_poses(r)[:, :2])
        disks = [c for c in ax.collections if isinstance(c, PatchCollection)]
        assert len(disks) == 1 and len(disks[0].get_paths()) == 40
        assert ax.get_xlabel() == "x [m]" and ax.get_aspect() == 1.0


def test_initial_poses_ring_the_disks_under_a_start_pose():
    sc = load_scenario("paper-5robots")
    np.testing.assert_allclose(figures.disks_under_start(sc, 3), [[0.7, 0.625]])
    assert len(figures.disks_under_start(sc, 1)) == 0
    np.testing.assert_allclose(figures.disks_under_start(load_scenario("paper-1robot"), 0),
                               [[-0.675, -0.7]])
    fig = figures.initial_poses(sc)
    rings = [c for c in fig.axes[3].collections if isinstance(c, PathCollection)]
    np.testing.assert_allclose(rings[0].get_offsets(), [[0.7, 0.625]])
    assert "ringed red" in fig.get_suptitle()
