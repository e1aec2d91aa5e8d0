"""Metric registry: every metric by name (``swarmforage metrics``), the metrics a scenario
reports, and the tidy tables of a batch.

A scenario's ``metrics.report`` lists its metrics by the routes controllers take
(:mod:`swarmforage.controllers.plugins`): a built-in's name, ``FILE.py:Class``,
``package.module:Class`` or an installed package's entry point in the group
``swarmforage.metrics``; ``metrics.options.<name>`` holds each one's options. Omitted, a
scenario reports :func:`default_names`: the paper's columns, and ``delivered`` when an
item group carries.

Tables of one batch (:func:`batch_tables`), the same for ``run`` and ``sweep``:

- ``trials``: scenario, round, trial, seed, one column per reported metric;
- ``robots``: scenario, round, trial, seed, robot, group (its ``robots.groups`` name, or
  "robots"), a column per metric with per-robot values;
- ``events``: scenario, round, trial, seed, item, group, robot, time [s], kind;
- ``counts``: scenario, round, trial, time [s], a column per metric with a time series.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..controllers import plugins
from ..controllers.plugins import PluginKind
from ..errors import ConfigError
from ..results import BatchResult
from ..scenario import Scenario
from ..schema import from_mapping
from .base import Metric, NoOptions, has_robots, has_series, help_text
from .builtin import BUILTIN

KIND = PluginKind("metrics.report", Metric, "swarmforage.metrics", "docs/worlds.md")
#: Columns the tables name their rows by: a metric cannot take these names.
ID_COLUMNS = ("scenario", "round", "trial", "seed", "robot", "time", "cell", "item",
              "group", "kind")
TABLES = ("trials", "robots", "events", "counts")

_REGISTRY: dict[str, type[Metric]] = {}


def register(cls: type[Metric]) -> type[Metric]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


for _cls in BUILTIN:
    register(_cls)


def metric_names() -> list[str]:
    """The built-in metrics' names (those of installed packages: :func:`installed`)."""
    return list(_REGISTRY)


def installed() -> list[str]:
    """Metrics installed packages declare (entry points), built-in names excepted."""
    return sorted(set(plugins.entry_points(KIND)) - set(_REGISTRY))


def get_metric(name: str, key: str = KIND.key) -> type[Metric]:
    """The metric class ``name`` names (``key``: the scenario key naming it, for errors)."""
    return plugins.find(name, KIND.at(key), _REGISTRY, "metric", _allowed())


def _allowed() -> str:
    return ", ".join([*metric_names(), *installed()]) + ", FILE.py:Class or " \
        "package.module:Class"


def default_names(scenario: Scenario) -> list[str]:
    """What a scenario without ``metrics.report`` reports: the paper's columns, and
    ``delivered`` when an item group carries."""
    names = ["collected", "collected_final", "aggregated"]
    if any(g.mode == "carry" for g in scenario.item_groups):
        names.append("delivered")
    return names


def reported_names(scenario: Scenario) -> list[str]:
    return list(scenario.metrics.report) if scenario.metrics.report is not None \
        else default_names(scenario)


def metric_classes(scenario: Scenario) -> list[type[Metric]]:
    """The classes of the metrics ``scenario`` reports, checked: known, one column each,
    not an id column's name."""
    classes: list[type[Metric]] = []
    for i, name in enumerate(reported_names(scenario)):
        key = f"metrics.report[{i}]"
        cls = get_metric(name, key)
        column = getattr(cls, "name", None)
        if not (isinstance(column, str) and column.isidentifier()) or column in ID_COLUMNS:
            raise ConfigError(key, f"{name!r} has the column name {column!r}",
                              allowed="a metric class whose name is an identifier other "
                              f"than {', '.join(ID_COLUMNS)}")
        if column in (c.name for c in classes):
            raise ConfigError(key, f"{name!r} reports the column {column!r} a second time",
                              allowed="each metric once")
        classes.append(cls)
    return classes


def build_metrics(scenario: Scenario) -> list[Metric]:
    """The metrics ``scenario`` reports, built with their ``metrics.options``; a name or
    option that is not acceptable is a :class:`ConfigError` naming its key."""
    classes = metric_classes(scenario)
    options = scenario.metrics.options
    columns = [c.name for c in classes]
    for name, table in options.items():
        if name not in columns:
            raise ConfigError(f"metrics.options.{name}", "is not a reported metric",
                              allowed=", ".join(columns) or "no metric")
        if not isinstance(table, dict):
            raise ConfigError(f"metrics.options.{name}", "is not a table",
                              allowed="a table of the metric's options "
                              f"(swarmforage metrics {name})")
    return [cls(from_mapping(cls.Options, options.get(cls.name, {}),
                             f"metrics.options.{cls.name}"), scenario) for cls in classes]


def metric_origins(scenario: Scenario) -> list[dict]:
    """Where each reported metric comes from (route, file, SHA-256), for the manifest."""
    out = []
    for i, name in enumerate(reported_names(scenario)):
        get_metric(name, f"metrics.report[{i}]")
        out.append(plugins.origin(name, builtin=name in _REGISTRY, kind=KIND).as_dict())
    return out


def sources(scenario: Scenario) -> tuple[plugins.PluginSource, ...]:
    """The texts of the metric files ``scenario`` names, for a Dask worker."""
    return tuple(s for i, name in enumerate(reported_names(scenario))
                 if (s := plugins.source_of(name, f"metrics.report[{i}]")) is not None)


def _values(metric: Metric, what: str, values, shape: tuple[int, ...]) -> np.ndarray:
    values = np.asarray(values)
    if values.shape != shape or values.dtype.kind not in "biuf":
        raise ValueError(f"metric {metric.name!r}: {what} gave {values.dtype} values of "
                         f"shape {values.shape}, not numbers of shape {shape}")
    return values


def batch_tables(result: BatchResult, scenario: Scenario,
                 metrics: list[Metric] | None = None) -> dict[str, pd.DataFrame]:
    """The four tables (:data:`TABLES`) of one batch's result."""
    metrics = build_metrics(scenario) if metrics is None else metrics
    b, n = result.final_poses.shape[:2]
    t = result.counts.shape[1]
    trials = pd.DataFrame({
        "scenario": result.scenario, "round": result.round_number,
        "trial": result.trial_ids, "seed": result.seeds,
        **{m.name: _values(m, "trial", m.trial(result), (b,)) for m in metrics}})
    robots = pd.DataFrame({
        "scenario": result.scenario, "round": result.round_number,
        "trial": np.repeat(result.trial_ids, n), "seed": np.repeat(result.seeds, n),
        "robot": np.tile(np.arange(n, dtype=np.int64), b),
        "group": pd.Series(np.tile(np.asarray(result.robot_group_names, dtype=object)
                                   [result.robot_group], b), dtype=object),
        **{m.name: _values(m, "robots", v, (b, n)).reshape(-1) for m in metrics
           if (v := m.robots(result)) is not None}})
    counts = pd.DataFrame({
        "scenario": result.scenario, "round": result.round_number,
        "trial": np.repeat(result.trial_ids, t), "time": np.tile(result.times, b),
        **{m.name: _values(m, "series", v, (b, t)).reshape(-1) for m in metrics
           if (v := m.series(result)) is not None}})
    events = result.events_frame()
    return {"trials": trials, "robots": robots, "events": events, "counts": counts}


__all__ = ["Metric", "NoOptions", "register", "metric_names", "installed", "get_metric",
           "default_names", "reported_names", "metric_classes", "build_metrics",
           "metric_origins", "sources", "batch_tables", "has_robots", "has_series",
           "help_text", "KIND", "TABLES"]
