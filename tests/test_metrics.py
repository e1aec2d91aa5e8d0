"""Metrics: the aggregation criterion, the per-round statistics, the per-trial table
(the built-ins one by one: test_metric_plugins.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmforage.metrics import batch_tables
from swarmforage.task.metrics import aggregated_robots, mean_std, round_stats
from swarmforage.results import BatchResult

R = 0.037


def _brute_force(xy: np.ndarray, radius: float, gap: float, min_group: int) -> int:
    """One trial by a plain flood fill: the definition, written the obvious way."""
    n = len(xy)
    near = [[j for j in range(n) if j != i and
             np.hypot(*(xy[i] - xy[j])) - 2 * radius <= gap] for i in range(n)]
    seen, total = set(), 0
    for start in range(n):
        if start in seen:
            continue
        group, todo = {start}, [start]
        while todo:
            for j in near[todo.pop()]:
                if j not in group:
                    group.add(j)
                    todo.append(j)
        seen |= group
        total += len(group) if len(group) >= min_group else 0
    return total


def test_gap_threshold_is_inclusive_and_measured_between_bodies():
    gap = 0.05
    touching = 2 * R + gap  # centre distance at exactly the allowed body gap
    xy = np.array([[[0, 0], [touching, 0]], [[0, 0], [touching + 1e-6, 0]]])
    assert aggregated_robots(xy, R, gap, 2).tolist() == [2, 0]


def test_chains_count_as_one_group_and_min_group_filters():
    step = 2 * R + 0.04
    chain = [[i * step, 0.0] for i in range(3)]
    far = [[1.0, 1.0], [1.0 + step, 1.0]]
    xy = np.array([chain + far])
    assert aggregated_robots(xy, R, 0.05, 2).tolist() == [5]
    assert aggregated_robots(xy, R, 0.05, 3).tolist() == [3]
    assert aggregated_robots(xy, R, 0.05, 4).tolist() == [0]


def test_a_lone_robot_is_never_aggregated():
    assert aggregated_robots(np.zeros((3, 1, 3)), R, 0.05, 2).tolist() == [0, 0, 0]


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4), st.integers(1, 7), st.floats(0.0, 0.2), st.integers(2, 4),
       st.integers(0, 2**31))
def test_batched_components_match_a_flood_fill_per_trial(batch, n, gap, min_group, seed):
    xy = np.random.default_rng(seed).uniform(-0.3, 0.3, size=(batch, n, 2))
    expected = [_brute_force(xy[b], R, gap, min_group) for b in range(batch)]
    assert aggregated_robots(xy, R, gap, min_group).tolist() == expected


def test_round_stats_by_hand():
    s = round_stats(np.array([13, 14, 15, 14, 14]))
    assert s.n == 5 and s.mean == 14.0
    assert s.std == pytest.approx(np.sqrt(2 / 4))  # sample std, n - 1
    assert (s.low, s.high) == pytest.approx((14 - s.std, 14 + s.std))
    assert s.p16 == pytest.approx(13.64) and s.p84 == pytest.approx(14.36)


def test_one_trial_has_zero_spread():
    s = round_stats(np.array([7]))
    assert (s.mean, s.std, s.low, s.high, s.p16, s.p84) == (7, 0, 7, 7, 7, 7)
    mean, std = mean_std(np.array([[1, 2, 3]]))
    assert mean.tolist() == [1, 2, 3] and std.tolist() == [0, 0, 0]


def test_the_trials_table_reads_the_foraging_total_on_the_time_grid(make_result):
    result, scenario = make_result
    frame = batch_tables(result, scenario)["trials"]
    assert list(frame.columns) == ["scenario", "round", "trial", "seed", "collected",
                                   "collected_final", "aggregated"]
    assert frame["trial"].tolist() == [4, 5]
    assert frame["collected"].tolist() == [2, 1]        # at 0.1 s (foraging_time)
    assert frame["collected_final"].tolist() == [3, 1]  # at the end
    assert frame["aggregated"].tolist() == [2, 0]


@pytest.fixture
def make_result():
    from swarmforage.scenario import scenario_from_dict
    scenario = scenario_from_dict({
        "robots": {"count": 2, "rounds": [[[0, 0, 0], [0.5, 0, 0]]]},
        "run": {"duration": 0.2, "foraging_time": 0.1}})
    counts = np.array([[0, 1, 2, 3, 3], [0, 0, 1, 1, 1]])
    poses = np.array([[[0, 0, 0], [0.1, 0, 0]], [[0, 0, 0], [0.5, 0, 0]]])
    result = BatchResult(scenario="custom", round_number=1, seeds=np.array([11, 12]),
                         trial_ids=np.array([4, 5]), dt=0.05, counts=counts,
                         disks_xy=np.zeros((2, 0, 2)), collected_by=np.zeros((2, 0), int),
                         collected_step=np.zeros((2, 0), int), final_poses=poses,
                         final_state=np.zeros((2, 2)), state_names=("run",))
    return result, scenario
