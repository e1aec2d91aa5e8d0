"""The feature vector of one robot: what a learned controller (the compiled ``mlp``, a
policy trained through :mod:`swarmforage.envs`) sees of its observation record.

One compiled function (:func:`write_features`) writes it, so the ``mlp`` controller in the
many-steps kernel and the environments' observation spaces see the same numbers.
A :class:`FeatureSpec` says which sensors enter, in this order, each scaled to a
documented range (:func:`feature_names`):

- ``proximity``: the 8 IR sensors as closeness ``1 - d / no_detection`` in [0, 1]
  (0: nothing detected, 1: touching), sensors 1..8 (``sense.proximity``);
- ``blobs``: the ``k`` largest camera blobs, each ``x``, ``y`` in [-1, 1] (image centre 0,
  right and up positive), ``sqrt(size)`` in [0, 1] and its colour one-hot (green, red,
  blue); all zeros for an empty slot;
- ``wheels``: both wheels' speeds over the motors' limit, in [-1, 1];
- ``ground``: the ``G`` ground sensors' grey levels in [0, 1];
- ``messages``: range-and-bearing: messages received over ``max_messages`` (capped at 1),
  the nearest sender's closeness ``1 - range / board range``, and its bearing's cosine and
  sine (zeros when nothing arrived);
- ``carrying``: 1 while the robot carries an item, else 0;
- ``leds``: the robot's own LED colour, RGB in [0, 1].

The spec is an int64 array (:data:`SPEC_FIELDS` order) so that it travels in a compiled
controller's ``Params`` (no nested tuples there).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import epuck
from ..accel import jit, jit_inline
from ..sense import ground
from ..sense.camera.spec import COLOUR_BLUE, COLOUR_GREEN, COLOUR_RED

#: Floats a blob slot adds: x, y, sqrt(size), green, red, blue.
BLOB_FEATURES = 6
#: Floats the range-and-bearing board adds: count, nearest closeness, cos and sin bearing.
MESSAGE_FEATURES = 4
PROXIMITY_SENSORS = 8


class FeatureSpec(NamedTuple):
    """Which sensors enter the feature vector (see the module docstring): flags are 0/1,
    ``blobs`` and ``ground`` counts; ``no_detection`` [m] and ``rab_range`` [m] scale."""

    proximity: int = 1
    blobs: int = 2
    wheels: int = 1
    ground: int = 0
    messages: int = 0
    carrying: int = 0
    leds: int = 0

    def array(self) -> np.ndarray:
        """The spec as the compiled function takes it (:data:`SPEC_FIELDS` order)."""
        return np.array(self, dtype=np.int64)

    @classmethod
    def of_array(cls, values) -> "FeatureSpec":
        return cls(*(int(v) for v in values))

    def problem(self) -> str | None:
        """What makes this spec unusable (None: nothing): a flag not 0/1, a negative blob
        count, more ground sensors than the e-puck's module has. The compiled feature
        writer trusts the spec (no bounds checks), so a file's spec is checked first."""
        flags = [f for f in ("proximity", "wheels", "messages", "carrying", "leds")
                 if getattr(self, f) not in (0, 1)]
        if flags:
            return f"{', '.join(flags)} must be 0 or 1"
        if self.blobs < 0:
            return f"blobs is {self.blobs}"
        if not 0 <= self.ground <= len(ground.SENSOR_XY):
            return f"ground is {self.ground}, the module has {len(ground.SENSOR_XY)} sensors"
        return None

    @property
    def size(self) -> int:
        """Floats of the feature vector."""
        return (PROXIMITY_SENSORS * self.proximity + BLOB_FEATURES * self.blobs
                + 2 * self.wheels + self.ground + MESSAGE_FEATURES * self.messages
                + self.carrying + 3 * self.leds)


SPEC_FIELDS = FeatureSpec._fields


class Feature(NamedTuple):
    """One entry of the feature vector: its name, range and unit (for spaces and docs)."""

    name: str
    low: float
    high: float
    unit: str


def feature_names(spec: FeatureSpec) -> list[Feature]:
    """Every entry of ``spec``'s feature vector, in order."""
    out: list[Feature] = []
    if spec.proximity:
        out += [Feature(f"proximity{s}", 0.0, 1.0, "closeness") for s in range(1, 9)]
    for k in range(spec.blobs):
        out += [Feature(f"blob{k}_x", -1.0, 1.0, "image half-widths"),
                Feature(f"blob{k}_y", -1.0, 1.0, "image half-heights"),
                Feature(f"blob{k}_size", 0.0, 1.0, "sqrt of image fraction"),
                Feature(f"blob{k}_green", 0.0, 1.0, "flag"),
                Feature(f"blob{k}_red", 0.0, 1.0, "flag"),
                Feature(f"blob{k}_blue", 0.0, 1.0, "flag")]
    if spec.wheels:
        out += [Feature("wheel_left", -1.0, 1.0, "of 6.24 rad/s"),
                Feature("wheel_right", -1.0, 1.0, "of 6.24 rad/s")]
    out += [Feature(f"ground{g}", 0.0, 1.0, "grey level") for g in range(spec.ground)]
    if spec.messages:
        out += [Feature("messages", 0.0, 1.0, "of max_messages"),
                Feature("nearest_closeness", 0.0, 1.0, "1 - range / board range"),
                Feature("nearest_cos", -1.0, 1.0, "cos bearing"),
                Feature("nearest_sin", -1.0, 1.0, "sin bearing")]
    if spec.carrying:
        out.append(Feature("carrying", 0.0, 1.0, "flag"))
    if spec.leds:
        out += [Feature(f"led_{c}", 0.0, 1.0, "RGB") for c in ("red", "green", "blue")]
    return out


def scenario_spec(scenario, blobs: int = 2) -> FeatureSpec:
    """Every sensor ``scenario``'s robots carry, with its ``blobs`` largest blobs."""
    return FeatureSpec(
        proximity=1, blobs=blobs, wheels=1,
        ground=len(ground.SENSOR_XY) if scenario.carries("ground").any() else 0,
        messages=int(bool(scenario.carries("range_and_bearing").any())),
        carrying=int(any(g.mode == "carry" for g in scenario.item_groups)),
        leds=int(bool(scenario.robots.leds.enabled)))


def check_spec(spec: FeatureSpec, max_blobs: int, where: str) -> None:
    """Refuse an unusable spec (:meth:`FeatureSpec.problem`) or one asking for more blob
    slots than the camera keeps."""
    from ..errors import ConfigError
    problem = spec.problem()
    if problem is not None:
        raise ConfigError(where, f"features {tuple(spec)}: {problem}",
                          allowed="a feature spec of learn.features.FeatureSpec")
    if spec.blobs > max_blobs:
        raise ConfigError(where, f"wants {spec.blobs} blobs but camera.max_blobs is "
                          f"{max_blobs}", allowed=f"at most {max_blobs} blobs, or raise "
                          "camera.max_blobs")


@jit_inline
def write_features(spec, obs, b, i, no_detection, rab_range, out):
    """Robot ``i`` of trial ``b``'s feature vector into ``out`` (``spec``:
    :meth:`FeatureSpec.array`); a sensor the record does not carry reads zeros."""
    k = 0
    if spec[0]:
        for s in range(PROXIMITY_SENSORS):
            out[k] = max(1.0 - obs.proximity[b, i, s] / no_detection, 0.0)
            k += 1
    slots = obs.blob_valid.shape[2]
    for j in range(spec[1]):
        for f in range(BLOB_FEATURES):
            out[k + f] = 0.0
        if j < slots and obs.blob_valid[b, i, j]:
            out[k] = 2.0 * obs.blob_x[b, i, j] - 1.0
            out[k + 1] = 2.0 * obs.blob_y[b, i, j] - 1.0
            out[k + 2] = np.sqrt(max(obs.blob_size[b, i, j], 0.0))
            colour = obs.blob_colour[b, i, j]
            out[k + 3] = 1.0 if colour == COLOUR_GREEN else 0.0
            out[k + 4] = 1.0 if colour == COLOUR_RED else 0.0
            out[k + 5] = 1.0 if colour == COLOUR_BLUE else 0.0
        k += BLOB_FEATURES
    if spec[2]:
        out[k] = obs.wheels[b, i, 0] / epuck.MAX_WHEEL_SPEED
        out[k + 1] = obs.wheels[b, i, 1] / epuck.MAX_WHEEL_SPEED
        k += 2
    sensors = obs.ground.shape[2]
    for g in range(spec[3]):
        out[k] = obs.ground[b, i, g] if g < sensors else 0.0
        k += 1
    if spec[4]:
        kept = obs.rab_range.shape[2]
        count = obs.rab_count[b, i]
        out[k] = min(count / kept, 1.0) if kept > 0 else 0.0
        if kept > 0 and count > 0:
            out[k + 1] = max(1.0 - obs.rab_range[b, i, 0] / rab_range, 0.0)
            out[k + 2] = np.cos(obs.rab_bearing[b, i, 0])
            out[k + 3] = np.sin(obs.rab_bearing[b, i, 0])
        else:
            out[k + 1] = 0.0
            out[k + 2] = 0.0
            out[k + 3] = 0.0
        k += MESSAGE_FEATURES
    if spec[5]:
        out[k] = 1.0 if obs.carrying[b, i] > 0 else 0.0
        k += 1
    if spec[6]:
        for c in range(3):
            out[k + c] = obs.leds[b, i, c]
        k += 3


@jit
def batch_features(spec, obs, no_detection, rab_range, out):
    """Every robot's feature vector: ``out`` ``(B, N, F)``."""
    for b in range(out.shape[0]):
        for i in range(out.shape[1]):
            write_features(spec, obs, b, i, no_detection, rab_range, out[b, i])


def features(record, spec: FeatureSpec, no_detection: float, rab_range: float = 0.8
             ) -> np.ndarray:
    """``(B, N, F)`` the feature vectors of an observation record
    (:class:`swarmforage.sense.Observation`)."""
    batch, robots = record.proximity.shape[:2]
    out = np.empty((batch, robots, spec.size))
    batch_features(spec.array(), record, float(no_detection), float(rab_range), out)
    return out
