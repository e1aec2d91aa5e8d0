"""The summary tables print only possible numbers: ranges clipped to the metric's bounds
(and said so), no std for one trial, no aggregation value for a lone robot."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from swarmforage.cli import main
from swarmforage.report import CLIPPED_NOTE, ONE_TRIAL_NOTE, _stats, tables


def _summary(values: list[int], robots: int = 5) -> dict:
    """A one-scenario, one-round summary whose aggregation values are ``values``."""
    stats = _stats(np.asarray(values, float))
    return {"seed": 1, "scenarios": [{
        "scenario": "s", "robots": robots,
        "metrics": {"aggregated": {"label": "robots in a group of ≥ 2 at", "read_at": 120.0,
                                   "bounds": [0, robots]}},
        "rounds": [{"round": 1, "aggregated": {"values": values, **stats}}]}]}


def test_a_range_past_the_bounds_is_clipped_and_footnoted():
    (_, rows, notes), = tables(_summary([0, 0, 5]))  # mean 1.67, std 2.89: -1.2 .. 4.6
    assert rows[0][4] == "0.0 – 4.6 †"
    assert notes == [CLIPPED_NOTE.format(low=0, high=5)]
    (_, rows, notes), = tables(_summary([5, 5, 0]))  # 3.33 ± 2.89: 0.4 .. 6.2 > 5 robots
    assert rows[0][4] == "0.4 – 5.0 †"


def test_a_range_inside_the_bounds_is_left_alone():
    (_, rows, notes), = tables(_summary([2, 3, 4]))
    assert rows[0][4] == "2.0 – 4.0" and notes == []


def test_one_trial_has_no_std():
    (_, rows, notes), = tables(_summary([3]))
    assert rows[0][3] == "–" and rows[0][4] == "–" and notes == [ONE_TRIAL_NOTE]
    stats = _summary([3])["scenarios"][0]["rounds"][0]["aggregated"]
    assert stats["std"] is None and stats["low"] is None and stats["mean"] == 3


@pytest.fixture(scope="module")
def lone_robot_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("lone") / "run"
    result = CliRunner().invoke(main, ["run", "paper-1robot", "--trials", "1", "--rounds",
                                       "1", "--duration", "0.5", "--no-figures", "--out",
                                       str(out), "--json"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    return out, json.loads(result.stdout)


def test_a_lone_robot_has_no_aggregation_value(lone_robot_run):
    out, data = lone_robot_run
    trials = pd.read_parquet(out / "trials.parquet")
    assert trials["aggregated"].isna().all()
    scenario, = data["scenarios"]
    assert "aggregated" not in scenario["metrics"]
    assert "aggregated" not in scenario["rounds"][0]
    assert "robots in a group" not in (out / "summary.md").read_text()
    assert scenario["rounds"][0]["collected"]["std"] is None  # one trial
