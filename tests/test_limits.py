"""Bounded resources and input validation: what would hang, grow without bound or pass
silently is refused at once, naming the key (or option) and what is allowed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner

from swarmforage import limits
from swarmforage.cli import main
from swarmforage.controllers import Action
from swarmforage.controllers.marconi import Marconi2019
from swarmforage.engine import Simulation
from swarmforage.errors import ConfigError, ControllerError
from swarmforage.experiment import plan, resolve
from swarmforage.recording import RecordRequest
from swarmforage.scenario import ControllerSpec, load_scenario, scenario_from_dict

# imported in the tests that use them, so that each test fails alone without them:
# swarmforage.scenario.parse_rounds, swarmforage.engine.CountSeries


def _patched(**sections) -> dict:
    """The paper-1robot scenario as a mapping, with some keys of some sections replaced
    (a value of None removes the key)."""
    data = load_scenario("paper-1robot").to_dict()
    for section, values in sections.items():
        merged = {**data.get(section, {}), **values}
        data[section] = {k: v for k, v in merged.items() if v is not None}
    return data


def _refused(key: str, **sections) -> ConfigError:
    with pytest.raises(ConfigError) as err:
        scenario_from_dict(_patched(**sections))
    assert err.value.key == key, str(err.value)
    return err.value


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


# -- scenario values -------------------------------------------------------------------------
@pytest.mark.parametrize("count", [1000, 10 ** 6])
def test_too_many_random_disks_are_refused_naming_the_most_that_fit(count):
    err = _refused("disks.count", disks={"positions": None, "count": count})
    assert "2.95 m arena" in str(err) and "at most 443 disks" in str(err)
    scenario_from_dict(_patched(disks={"positions": None, "count": 443})).item_positions()


def test_a_random_robot_layout_is_refused_at_once_unless_it_surely_places():
    # 800 robots passed the check and failed in the worker, after the manifest was written
    err = _refused("robots.count", robots={"count": 800, "rounds": None})
    assert "at most 623 robots" in str(err)
    sc = scenario_from_dict(_patched(robots={"count": 623, "rounds": None}))
    assert sc.robot_poses(0 + 1).shape == (623, 3)


def test_more_listed_disks_than_the_count_cap_are_refused():
    positions = [[0.0, 0.0]] * 1_000_001
    err = _refused("disks.positions", disks={"positions": positions})
    assert "1000000" in err.allowed


@pytest.mark.parametrize("run, physics", [({"duration": 1e7}, {}),
                                          ({}, {"dt": 1e-300})])
def test_a_trial_of_more_than_1e8_steps_is_refused_naming_duration_and_dt(run, physics):
    err = _refused("run.duration", run=run, physics=physics)
    assert "physics.dt" in str(err) and "100,000,000 steps" in str(err)


@pytest.mark.parametrize("value", [float("inf"), float("-inf"), float("nan"), 10 ** 400],
                         ids=["inf", "-inf", "nan", "int-beyond-float"])
def test_every_float_key_must_be_finite(value):
    rounds = [[[0.0, 0.0, value]]] * 4
    _refused("robots.rounds[0][0][2]", robots={"rounds": rounds})
    _refused("arena.wall_thickness", arena={"wall_thickness": value})


@pytest.mark.parametrize("rounds, problem", [([], "is empty"), ([1, 1], "given twice")])
def test_run_rounds_empty_or_repeated_is_refused(rounds, problem):
    assert problem in str(_refused("run.rounds", run={"rounds": rounds}))


def test_controller_options_are_not_shared_between_specs():
    first, second = ControllerSpec(), ControllerSpec()
    assert first.options is not second.options
    first.options["poisoned"] = 1
    assert ControllerSpec().options == {}


# -- --rounds and --record -----------------------------------------------------------------
@pytest.mark.parametrize("text, problem", [("1-100000000", "round 100000000 does not exist"),
                                           ("3-1", "'3-1' counts down"),
                                           ("1,1", "round 1 is given twice"),
                                           ("2,1-3", "round 2 is given twice"),
                                           ("0", "round 0 does not exist"),
                                           ("", "cannot read ''")])
def test_rounds_text_is_checked_against_the_scenario_s_rounds(text, problem):
    from swarmforage.scenario import parse_rounds
    with pytest.raises(ConfigError) as err:
        parse_rounds(text, 4)
    assert problem in str(err.value) and "1..4" in err.value.allowed
    assert str(err.value).startswith("--rounds: run.rounds:")


def test_rounds_text_reads_lists_and_ranges():
    from swarmforage.scenario import parse_rounds
    assert parse_rounds(" 4, 1-2", 4) == (4, 1, 2)


@pytest.mark.parametrize("rounds, problem", [("1-100000000", "round 100000000 does not"),
                                             ("3-1", "counts down"), ("1,1", "given twice")])
def test_bad_rounds_option_exits_2_before_anything_runs(rounds, problem, tmp_path):
    result = invoke("run", "paper-1robot", "--rounds", rounds, "--out", tmp_path / "out")
    assert result.exit_code == 2, result.stderr
    assert result.stderr.startswith("error: --rounds: run.rounds:") and "1..4" in result.stderr
    assert problem in result.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("record, problem", [("5", "trial 5 does not exist"),
                                             ("3-1", "'3-1' counts down"),
                                             ("", "cannot read ''")])
def test_bad_record_option_exits_2_naming_the_trials(record, problem, tmp_path):
    result = invoke("run", "paper-1robot", "--trials", "3", "--record", record,
                    "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --record:") and problem in result.stderr
    assert not (tmp_path / "out").exists()


def test_record_request_checks_the_scenario_s_trials():
    RecordRequest.parse("0-2").check(3, "paper-1robot")
    with pytest.raises(ConfigError, match="trials 0..2"):
        RecordRequest.parse("0-3").check(3, "paper-1robot")


# -- the engine --------------------------------------------------------------------------------
class _FlatWheels(Marconi2019):
    """The paper's controller with its wheel speeds flattened to (trials, 2 * robots)."""

    def act(self, obs):
        action = super().act(obs)
        return Action(action.wheels.reshape(action.wheels.shape[0], -1), action.state)


def test_wheels_of_the_wrong_shape_name_the_controller_and_the_shapes():
    sc = load_scenario("paper-5robots")
    sim = Simulation(sc, 1, [1, 2], controller_factory=lambda ctx: _FlatWheels(
        Marconi2019.Options(), ctx))
    with pytest.raises(ControllerError) as err:
        sim.step()
    text = str(err.value)
    assert "'marconi2019'" in text and "(2, 10)" in text
    assert "(trials, robots, 2) = (2, 5, 2)" in text


def test_count_series_grow_into_one_int16_array():
    from swarmforage.engine import CountSeries
    series = CountSeries(np.array([0, 1]), most=40)
    for k in range(1, 6):
        series.extend(np.array([[k], [k + 1]]))
    series.extend(np.array([[6, 7], [7, 8]]))
    out = series.array()
    assert out.dtype == np.int16 and out.tolist() == [list(range(8)), list(range(1, 9))]


# -- memory ----------------------------------------------------------------------------------
def test_run_memory_counts_every_trial_step_and_robot_and_the_largest_recording():
    sc = resolve("paper-5robots", trials=3, duration=10.0)
    rows = 4 * 3 * 201  # rounds x trials x (steps + 1)
    tables = rows * limits.COUNT_ROW_BYTES + 4 * 3 * 5 * limits.ROBOT_ROW_BYTES
    assert limits.run_memory(plan([sc])) == tables
    recorded = limits.run_memory(plan([sc], RecordRequest.parse("0", every=2)))
    per_robot = limits.RECORD_ROBOT_BYTES + 16 * limits.RECORD_BLOB_BYTES
    assert recorded - tables == 2 * 1 * 100 * 5 * per_robot


def test_run_memory_counts_a_column_per_further_time_series():
    sc = resolve("paper-1robot", trials=1, duration=10.0)
    more = sc.replace(metrics=dataclasses.replace(sc.metrics, report=(
        "collected", "delivered", "time_to_collect_all")))
    rows = 4 * 201
    assert (limits.run_memory(plan([more])) - limits.run_memory(plan([sc]))
            == rows * limits.SERIES_COLUMN_BYTES)


def test_a_run_larger_than_the_memory_available_exits_2_with_the_estimate(monkeypatch,
                                                                         tmp_path):
    monkeypatch.setattr(limits, "available_memory", lambda: 10 ** 4)
    result = invoke("run", "paper-1robot", "--trials", "1", "--duration", "10",
                    "--out", tmp_path / "out")
    need = (4 * 201 * limits.COUNT_ROW_BYTES + 4 * limits.ROBOT_ROW_BYTES) / 1e9
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: paper-1robot: run: needs about {need:.3g} GB")
    assert "1e-05 GB are available" in result.stderr and "run.duration" in result.stderr
    assert not (tmp_path / "out").exists()


def test_count_series_of_more_disks_than_int16_counts_are_int32():
    from swarmforage.engine import CountSeries
    assert CountSeries(np.zeros(2), most=32767).array().dtype == np.int16
    series = CountSeries(np.zeros(2), most=40_000)
    series.extend(np.full((2, 1), 40_000))
    assert series.array()[:, -1].tolist() == [40_000, 40_000]
