"""Rewards of the learning environments, as plug-ins: what a robot earns for the step just
taken.

A reward is a :class:`Reward` subclass with a ``name``, an ``Options`` dataclass of
:func:`~swarmforage.schema.option` fields (every reward's include ``shared``: the
:class:`RewardOptions` base) and its docstring as help. An environment builds it once with
its options and the scenario, calls :meth:`Reward.reset` at every reset and
:meth:`Reward.step` after every step. Rewards take the routes controllers and metrics take
(:mod:`swarmforage.controllers.plugins`): a built-in's name, ``FILE.py:Class``,
``package.module:Class`` or an installed package's entry point in the group
``swarmforage.rewards``.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from .. import metrics
from ..controllers import plugins
from ..controllers.plugins import PluginKind
from ..errors import ConfigError
from ..results import COLLECTED, DELIVERED, ItemEvents
from ..scenario import Scenario
from ..schema import from_mapping, option
from ..metrics.builtin import events_by_robot
from ..task.metrics import grouped_robots, measures_aggregation


@dataclasses.dataclass(frozen=True, kw_only=True)
class RewardOptions:
    """The options every reward has (a subclass's ``Options`` extends this)."""

    shared: bool = option(False, help="give every robot of a trial the sum over the "
                          "trial's robots (a team reward) instead of its own")


class Reward(ABC):
    """Base class of every reward. Subclasses set ``name`` and ``Options`` (a
    :class:`RewardOptions` subclass, ``kw_only``) and implement :meth:`step`; the class
    docstring's first paragraph is its help text."""

    name: ClassVar[str]
    Options: ClassVar[type] = RewardOptions

    def __init__(self, options: Any, scenario: Scenario) -> None:
        self.options = options
        self.scenario = scenario

    def reset(self, sim) -> None:
        """A new episode starts on ``sim`` (a :class:`~swarmforage.engine.Simulation` at
        t = 0); by default nothing to forget."""

    @abstractmethod
    def step(self, sim, events: ItemEvents, ending: np.ndarray) -> np.ndarray:
        """``(B, N)`` each robot's reward for the step ``sim`` just took: ``events`` are
        that step's item events, ``ending`` ``(B,)`` marks the trials whose last step it
        was (terminated or truncated)."""

    def rewards(self, sim, events: ItemEvents, ending: np.ndarray) -> np.ndarray:
        """:meth:`step` as float64 ``(B, N)``, summed over each trial's robots when
        ``shared``."""
        out = np.asarray(self.step(sim, events, ending), dtype=np.float64)
        shape = sim.state.poses.shape[:2]
        if out.shape != shape:
            raise ValueError(f"reward {self.name!r} gave values of shape {out.shape}, "
                             f"expected (trials, robots) = {shape}")
        if self.options.shared:
            out = np.repeat(out.sum(axis=1, keepdims=True), shape[1], axis=1)
        return out


class Collected(Reward):
    """+1 to the robot that touch-collected an item in this step."""

    name = "collected"

    def step(self, sim, events, ending):
        return events_by_robot(events, COLLECTED, sim.state.poses.shape[:2]).astype(float)


class Delivered(Reward):
    """+1 to the robot that delivered an item into a nest in this step."""

    name = "delivered"

    def step(self, sim, events, ending):
        return events_by_robot(events, DELIVERED, sim.state.poses.shape[:2]).astype(float)


class Aggregated(Reward):
    """1 for each robot in a group of at least metrics.min_group after this step (the
    aggregated metric's rule: body gaps of at most metrics.aggregation_gap), per step and
    not scaled by dt: a trial's return is robot-steps in a group (times dt: robot-seconds).
    Always 0 when the scenario has fewer robots than a group needs."""

    name = "aggregated"

    def step(self, sim, events, ending):
        m = self.scenario.metrics
        grouped = grouped_robots(sim.state.poses, self.scenario.robots.radius,
                                 m.aggregation_gap, m.min_group)
        return grouped.astype(float) * measures_aggregation(self.scenario)


@dataclasses.dataclass(frozen=True, kw_only=True)
class MetricOptions(RewardOptions):
    """The ``metric`` reward's options."""

    name: str = option(help="the metric: a built-in's name (swarmforage metrics), "
                       "FILE.py:Class or package.module:Class")
    options: dict = option({}, help="the metric's own options (as metrics.options.<name>)")
    values: str = option("robots", choices=("robots", "trial"),
                         help="robots: each robot gets its per-robot value; trial: every "
                         "robot gets the trial's value")


class MetricReward(Reward):
    """A metric plug-in as a terminal reward: 0 every step, and at a trial's last step the
    metric on sim.result(): each robot's value (values = "robots") or the trial's value to
    every robot (values = "trial"); NaN where the metric is undefined."""

    name = "metric"
    Options = MetricOptions

    def __init__(self, options: MetricOptions, scenario: Scenario) -> None:
        super().__init__(options, scenario)
        key = "reward.options.name"
        cls = metrics.get_metric(options.name, key)
        if options.values == "robots" and not metrics.has_robots(cls):
            raise ConfigError("reward.options.values", f"metric {options.name!r} has no "
                              "per-robot values", allowed='"trial"')
        self.metric = cls(from_mapping(cls.Options, options.options, "reward.options.options"),
                          scenario)

    def step(self, sim, events, ending):
        out = np.zeros(sim.state.poses.shape[:2])
        if ending.any():
            result = sim.result()
            values = (self.metric.robots(result) if self.options.values == "robots"
                      else np.asarray(self.metric.trial(result))[:, None])
            out[ending] = np.broadcast_to(np.asarray(values, np.float64), out.shape)[ending]
        return out


KIND = PluginKind("reward", Reward, "swarmforage.rewards", "docs/learning.md")
_REGISTRY: dict[str, type[Reward]] = {}


def register(cls: type[Reward]) -> type[Reward]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


for _cls in (Collected, Delivered, Aggregated, MetricReward):
    register(_cls)


def reward_names() -> list[str]:
    """The registered rewards' names (installed packages' too)."""
    return [*_REGISTRY, *sorted(set(plugins.entry_points(KIND)) - set(_REGISTRY))]


def get_reward(name: str, key: str = KIND.key) -> type[Reward]:
    """The reward class ``name`` names (a relative file route: from the working folder;
    ``key``: the argument naming it, for errors)."""
    allowed = ", ".join(reward_names()) + ", FILE.py:Class or package.module:Class"
    return plugins.find(name, KIND.at(key), _REGISTRY, "reward", allowed)


def build_reward(reward: str | Reward, options: dict | None, scenario: Scenario) -> Reward:
    """The reward an environment's ``reward`` and ``reward_options`` arguments name (a
    :class:`Reward` object is taken as it is, without options)."""
    if isinstance(reward, Reward):
        if options:
            raise ConfigError("reward_options", "given with a Reward object",
                              allowed="options only with a reward's name")
        return reward
    cls = get_reward(reward)
    return cls(from_mapping(cls.Options, options or {}, "reward.options"), scenario)
