"""Scenario schema: defaults, built-ins, and errors that name the key and the allowed range."""

from __future__ import annotations

import numpy as np
import pytest

from swarmforage.builtin import builtin_names
from swarmforage.errors import ConfigError
from swarmforage.scenario import Scenario, load_scenario, scenario_from_dict
from swarmforage.schema import describe, from_mapping, to_mapping


def test_builtins_load_and_match_the_paper():
    assert {"paper-1robot", "paper-5robots"} <= set(builtin_names())
    s1, s2 = load_scenario("paper-1robot"), load_scenario("paper-5robots")
    assert s1.robots.count == 1 and s2.robots.count == 5
    assert s1.disks.n == s2.disks.n == 40
    assert s1.robots.n_rounds == s2.robots.n_rounds == 4
    assert s1.run.duration == 60.0 and s2.run.duration == 120.0
    # the two scenes differ in exactly one disk (reference notes)
    assert (np.abs(s1.item_positions() - s2.item_positions()).sum(axis=1) > 0).sum() == 1
    assert s2.robot_poses(0 + 1)[0].tolist() == pytest.approx([-1.16, 1.16, np.deg2rad(-49.8)])


def test_round_trip_through_mapping():
    s = load_scenario("paper-5robots")
    assert scenario_from_dict(to_mapping(s)) == s


@pytest.mark.parametrize("patch, key, allowed", [
    ({"arena": {"side": -1.0}}, "arena.side", "0.2 < value"),
    ({"arena": {"sidee": 3.0}}, "arena.sidee", "side"),
    ({"physics": {"dt": "fast"}}, "physics.dt", None),
    ({"physics": {"motor": "jet"}}, "physics.motor", "instant"),
    ({"robots": {"count": 0}}, "robots.count", "1 <= value"),
    ({"camera": {"resolution": 12.5}}, "camera.resolution", None),
    ({"controller": {"name": "nope"}}, "controller.name", "marconi2019"),
    ({"controller": {"name": "marconi2019", "options": {"random_turn": "x"}}},
     "controller.options.random_turn", "paper, code"),
])
def test_errors_name_the_key(patch, key, allowed):
    data = {"name": "t", "robots": {"count": 1, "rounds": [[[0, 0, 0]]]}}
    for section, values in patch.items():
        data.setdefault(section, {}).update(values)
    with pytest.raises(ConfigError) as err:
        scenario_from_dict(data, "my.toml")
    assert err.value.key == key
    assert str(err.value).startswith("my.toml: " + key)
    if allowed:
        assert allowed in str(err.value)


def test_overlapping_robots_and_walls_and_disks_outside():
    base = {"name": "t", "arena": {"side": 1.0}}
    with pytest.raises(ConfigError, match=r"robots.rounds\[0\]\[1\].*overlaps"):
        scenario_from_dict({**base, "robots": {"count": 2, "rounds": [[[0, 0, 0], [0.05, 0, 0]]]}})
    with pytest.raises(ConfigError, match=r"robots.rounds\[0\]\[0\].*wall"):
        scenario_from_dict({**base, "robots": {"count": 1, "rounds": [[[0.49, 0, 0]]]}})
    with pytest.raises(ConfigError, match=r"disks.positions\[1\].*outside"):
        scenario_from_dict({**base, "robots": {"count": 1, "rounds": [[[0, 0, 0]]]},
                            "disks": {"positions": [[0, 0], [0.6, 0]]}})
    with pytest.raises(ConfigError, match="robots.count"):
        scenario_from_dict({**base, "robots": {"count": 500}})
    with pytest.raises(ConfigError, match=r"robots.rounds\[0\].*has 1 poses"):
        scenario_from_dict({**base, "robots": {"count": 2, "rounds": [[[0, 0, 0]]]}})


def test_random_layouts_are_seeded_and_valid():
    s = scenario_from_dict({"name": "t", "robots": {"count": 20, "seed": 3},
                            "disks": {"count": 100, "seed": 4}})
    a, b = s.robot_poses(0 + 1), s.robot_poses(0 + 1)
    assert np.array_equal(a, b) and not np.array_equal(a, s.robot_poses(1 + 1))
    d = np.hypot(*(a[:, None, :2] - a[None, :, :2]).transpose(2, 0, 1))
    d[np.diag_indices(20)] = np.inf
    assert d.min() >= 2 * s.robots.radius
    assert np.all(np.abs(a[:, :2]) <= s.arena.half - s.robots.radius)
    assert s.item_positions().shape == (100, 2)


def test_describe_documents_every_key():
    keys = [row[0] for row in describe(Scenario)]
    assert "camera.view_angle_deg" in keys and "proximity.range" in keys
    assert all(row[3] for row in describe(Scenario))  # every key has help text


def test_options_reject_unknown_keys():
    from swarmforage.controllers.marconi import MarconiOptions
    with pytest.raises(ConfigError, match="unknown key"):
        from_mapping(MarconiOptions, {"speed": 1}, "controller.options")
