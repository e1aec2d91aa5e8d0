"""The learned controllers' feature vector and actions, checked against the documented
formulas written out here by hand (learn/features.py, learn/actions.py docstrings)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmforage import sense
from swarmforage.builtin import builtin_path
from swarmforage.learn.actions import wheel_speeds
from swarmforage.learn.features import FeatureSpec, feature_names, features, scenario_spec
from swarmforage.scenario import load_scenario, scenario_from_dict
from swarmforage.sense.camera.spec import COLOUR_BLUE, COLOUR_GREEN, COLOUR_RED

NO_DETECTION = 0.1  # [m] a hand value: closeness = 1 - d / 0.1
RAB_RANGE = 0.8  # [m]


def record(blobs: int = 3, ground: int = 3, messages: int = 2, payload: int = 1
           ) -> sense.Observation:
    """One trial, two robots, with every sensor set by hand (robot 1: nothing sensed,
    but stale numbers in the slots that say they are empty)."""
    b, n, k = 1, 2, blobs
    f = np.zeros
    obs = sense.Observation(
        proximity=np.array([[[0.1, 0.05, 0.0, 0.12, 0.025, 0.1, 0.075, 0.1],
                             [0.1] * 8]]),
        blob_valid=f((b, n, k), np.bool_), blob_size=f((b, n, k)),
        blob_orientation=f((b, n, k)), blob_x=f((b, n, k)), blob_y=f((b, n, k)),
        blob_width=f((b, n, k)), blob_height=f((b, n, k)), blob_colour=f((b, n, k), np.int8),
        blob_source=f((b, n, k), np.int32), blob_count=f((b, n), np.int32),
        wheels=np.array([[[3.12, -6.24], [0.0, 1.56]]]),
        carrying=np.array([[2, 0]], np.int32),
        leds=np.array([[[1.0, 0.5, 0.0], [0.0, 0.0, 0.25]]]),
        ground=np.array([[[0.2, 0.9, 0.5], [0.0, 0.0, 0.0]]])[..., :ground],
        ground_rgb=f((b, n, ground, 3)),
        rab_count=np.array([[3, 0]], np.int32), rab_range=f((b, n, messages)),
        rab_bearing=f((b, n, messages)), rab_payload=f((b, n, messages, payload)),
        rab_sender=np.full((b, n, messages), -1, np.int32))
    if k >= 3:  # slot 0: a red blob; slot 1: empty with stale numbers; slot 2: blue
        obs.blob_valid[0, 0, [0, 2]] = True
        obs.blob_x[0, 0, :3] = [0.75, 0.9, 0.0]
        obs.blob_y[0, 0, :3] = [0.5, 0.9, 1.0]
        obs.blob_size[0, 0, :3] = [0.04, 0.3, 0.25]
        obs.blob_colour[0, 0, :3] = [COLOUR_RED, COLOUR_GREEN, COLOUR_BLUE]
        obs.blob_x[0, 1, 0], obs.blob_size[0, 1, 0] = 0.3, 0.5  # robot 1: stale, invalid
    if messages:
        obs.rab_range[0, 0, :2] = [0.2, 0.5]
        obs.rab_bearing[0, 0, :2] = [math.pi / 2, 0.3]
        obs.rab_range[0, 1, :2] = [0.1, 0.1]  # stale: rab_count is 0
    return obs


ALL = FeatureSpec(proximity=1, blobs=4, wheels=1, ground=3, messages=1, carrying=1, leds=1)


def test_every_entry_is_its_documented_formula():
    got = features(record(), ALL, NO_DETECTION, RAB_RANGE)
    robot0 = [
        # proximity: 1 - d / 0.1, at least 0
        0.0, 0.5, 1.0, 0.0, 0.75, 0.0, 0.25, 0.0,
        # blob 0: 2x - 1, 2y - 1, sqrt(0.04), red
        0.5, 0.0, 0.2, 0.0, 1.0, 0.0,
        # blob 1: an empty slot reads zeros whatever it holds
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        # blob 2: x = 0 -> -1, y = 1 -> 1, sqrt(0.25), blue
        -1.0, 1.0, 0.5, 0.0, 0.0, 1.0,
        # blob 3: beyond the camera's 3 slots: zeros
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        # wheels over 6.24 rad/s
        0.5, -1.0,
        # ground grey levels as read
        0.2, 0.9, 0.5,
        # messages: min(3 / 2, 1), 1 - 0.2 / 0.8, cos and sin of pi/2
        1.0, 0.75, 0.0, 1.0,
        # carrying 2 items -> 1
        1.0,
        # own LEDs
        1.0, 0.5, 0.0]
    robot1 = [0.0] * 8 + [0.0] * 24 + [0.0, 0.25] + [0.0] * 3 + [0.0] * 4 + [0.0] \
        + [0.0, 0.0, 0.25]
    assert got.shape == (1, 2, ALL.size) == (1, 2, len(robot0))
    np.testing.assert_allclose(got[0, 0], robot0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got[0, 1], robot1, rtol=0, atol=1e-15)


def test_a_sensor_the_record_does_not_carry_reads_zeros():
    """A genome asking ground and messages on a robot without the devices (G = M = 0)."""
    got = features(record(ground=0, messages=0, payload=0), ALL, NO_DETECTION, RAB_RANGE)
    ground_at = 8 + 6 * 4 + 2
    assert (got[..., ground_at:ground_at + 3 + 4] == 0).all()
    assert got[0, 0, ground_at + 7] == 1.0  # carrying still read


def test_the_spec_picks_and_orders_the_sensors():
    got = features(record(), FeatureSpec(proximity=0, blobs=1, wheels=0, carrying=1),
                   NO_DETECTION)
    np.testing.assert_allclose(got[0, 0], [0.5, 0.0, 0.2, 0.0, 1.0, 0.0, 1.0], atol=1e-15)


specs = st.builds(FeatureSpec, st.integers(0, 1), st.integers(0, 5), st.integers(0, 1), st.integers(0, 3),
                  st.integers(0, 1), st.integers(0, 1), st.integers(0, 1))


@settings(max_examples=60, deadline=None)
@given(specs)
def test_one_name_and_range_per_float(spec):
    names = feature_names(spec)
    assert len(names) == spec.size == len({f.name for f in names})
    got = features(record(), spec, NO_DETECTION, RAB_RANGE)
    assert got.shape == (1, 2, spec.size)
    low, high = np.array([f.low for f in names]), np.array([f.high for f in names])
    assert ((low <= got) & (got <= high)).all()
    assert FeatureSpec.of_array(spec.array()) == spec


@pytest.mark.parametrize("name, expect", [
    ("paper-5robots", dict(ground=0, messages=0, carrying=0, leds=0)),
    ("dispersion", dict(ground=0, messages=1, carrying=0, leds=0)),
    ("signal-aggregation", dict(ground=0, messages=0, carrying=0, leds=1)),
    ("nest-foraging", dict(ground=0, messages=0, carrying=1, leds=0)),
])
def test_scenario_spec_takes_every_sensor_the_robots_carry(name, expect):
    spec = scenario_spec(load_scenario(builtin_path(name)), blobs=3)
    assert spec == FeatureSpec(proximity=1, blobs=3, wheels=1, **expect)


def test_scenario_spec_takes_the_ground_sensors_when_a_group_carries_them():
    sc = scenario_from_dict({
        "name": "ground", "arena": {"side": 2.0}, "disks": {"positions": [[0.9, 0.9]]},
        "robots": {"count": 2, "layout": "trial", "ground": {"enabled": True},
                   "groups": [{"name": "with", "count": 1},
                              {"name": "without", "count": 1, "devices": []}]},
        "run": {"duration": 1.0, "trials": 1}})
    assert scenario_spec(sc).ground == 3


# The e-puck's wheel radius and axle length [m] (GCtronic's e-puck documentation), its
# motors' limit [rad/s]: written here, not taken from the code under test.
RADIUS, AXLE, LIMIT = 0.0205, 0.051, 6.24


def test_wheels_action_is_the_motors_limit_times_the_outputs_clamped():
    a = np.array([[[0.5, -0.25], [1.5, -3.0]]])
    np.testing.assert_allclose(wheel_speeds(a, "wheels"),
                               [[[3.12, -1.56], [6.24, -6.24]]], rtol=0, atol=1e-12)


def test_vw_action_is_the_inverse_kinematics_of_v_and_w():
    a = np.array([[[0.5, 0.0], [0.0, 0.1], [0.3, -0.2], [1.0, 1.0], [2.0, 0.0]]])
    out = wheel_speeds(a, "vw")
    for (a0, a1), (left, right) in zip(a[0], out[0]):
        v = min(max(a0, -1), 1) * 0.127
        w = min(max(a1, -1), 1) * 2 * 0.127 / AXLE
        want_l = (v - w * AXLE / 2) / RADIUS
        want_r = (v + w * AXLE / 2) / RADIUS
        assert left == pytest.approx(min(max(want_l, -LIMIT), LIMIT), abs=1e-9)
        assert right == pytest.approx(min(max(want_r, -LIMIT), LIMIT), abs=1e-9)
    # full forward and full turn together saturate the right wheel at the limit
    assert out[0, 3, 1] == pytest.approx(LIMIT)
    # the body velocity of the wheels is (v, w) back where nothing clamps
    left, right = out[0, 2]
    assert (left + right) / 2 * RADIUS == pytest.approx(0.3 * 0.127)
    assert (right - left) * RADIUS / AXLE == pytest.approx(-0.2 * 2 * 0.127 / AXLE)


def test_an_unknown_action_is_refused():
    with pytest.raises(ValueError, match="wheels, vw"):
        wheel_speeds(np.zeros((1, 1, 2)), "torque")
