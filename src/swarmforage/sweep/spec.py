"""Sweep files: a base scenario, the scenario keys to vary, and how their values combine.

A sweep file is TOML, validated like a scenario file (unknown keys and bad values name the
file, the key and what is allowed)::

    name = "swarm-size"
    base = "paper-5robots"        # a built-in scenario, or a scenario file (relative to this)
    mode = "grid"                 # grid: every combination; zip: the i-th values together
    trials = 10                   # trials per round of every cell (default: the base's)
    seed = 2019                   # master seed (default: the base's run.seed)
    [set]                         # scenario keys given the same value in every cell
    run.duration = 120.0
    [axes]                        # scenario keys and the values they take
    robots.count = [1, 2, 5, 10, 20, 50]

Expanding a sweep gives its *cells*, one fully validated :class:`Scenario` per combination
of axis values, before anything runs. Rules that keep every cell a plain scenario:

- ``robots.count`` in ``set`` or ``axes`` drops the base's explicit ``robots.rounds`` (poses
  listed for one swarm size fit no other), so every cell starts from the seeded random
  non-overlapping layout (``robots.seed``, ``robots.random_rounds``); likewise
  ``disks.count`` drops the base's ``disks.positions``. Giving the explicit key in the sweep
  too keeps it (and it must then fit every cell).
- A cell's scenario is named ``"<base name>|<cell id>"``, the cell id being the canonical
  encoding of its axis values (:func:`cell_id`). Trial seeds derive from that name
  (:func:`~swarmforage.rng.trial_seeds`), so a trial's seed depends only on the master
  seed, the cell's parameters, the round and the trial index: never on how the sweep is cut
  into tasks or where they run, and ``swarmforage run`` on the cell's scenario reproduces
  the cell's trials bit for bit. (A base's ``run.seed_name`` is dropped: cells of one base
  must not share seeds.)
- ``name``, ``description``, ``run.trials``, ``run.seed`` and ``run.seed_name`` belong to
  the sweep (its name and top-level ``trials`` and ``seed``; cells seed from their own
  names), so ``set`` and ``axes`` cannot give them.
- A key is given in ``set`` or in ``axes``, not both (nor a table in one and a key inside
  it in the other): which would win is not for the file to leave unsaid.
- Controller file options (a Lua script) in ``set`` or ``axes`` are relative to the sweep
  file, as those of a scenario file are relative to it; the cell id keeps them as written.
"""

from __future__ import annotations

import copy
import itertools
import json
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..builtin import builtin_names, builtin_path
from ..controllers import controller_options, get_controller
from ..errors import ConfigError, read_user_text
from ..scenario import Scenario, resolve_file_options, load_scenario, scenario_from_dict
from ..schema import from_mapping, option, to_mapping

#: Scenario keys the sweep itself owns, and where to give them instead.
RESERVED = {"name": "the sweep's name", "description": "the sweep's description",
            "run.trials": "the sweep's top-level trials", "run.seed": "the sweep's seed",
            "run.seed_name": "nothing: a cell's trials seed from the cell's own name"}
#: A sweep that sets the count key drops the base's explicit layout key (module docstring).
_LAYOUTS = {"robots.count": "robots.rounds", "disks.count": "disks.positions"}


@dataclass(frozen=True)
class SweepSpec:
    """The keys of a sweep file."""

    base: str = option(help="the base scenario: a built-in name or a scenario file "
                            "(relative to the sweep file)")
    axes: dict = option(help="the scenario keys to vary, each with its list of values, e.g. "
                             "robots.count = [1, 2, 5]")
    name: str = option("sweep", help="short name of the sweep (default: the file name)")
    description: str = option("", help="what the sweep shows")
    mode: str = option("grid", choices=("grid", "zip"),
                       help="grid: every combination of the axes' values; zip: the axes "
                            "have equally many values and the i-th go together")
    trials: int | None = option(None, low=1, high=10_000_000,
                                help="trials per round of every cell (default: the base's "
                                     "run.trials)")
    seed: int | None = option(None, low=0, help="master seed every trial seed derives from "
                                                "(default: the base's run.seed)")
    set: dict = option({}, help="scenario keys given the same value in every cell, e.g. "
                                "run.duration = 60.0")

    def check(self, key: str) -> None:
        if not self.axes:
            raise ConfigError("axes", "needs at least one key to vary",
                              allowed="scenario keys with lists of values")


@dataclass(frozen=True)
class Cell:
    """One combination of axis values: ``params`` (axis key -> canonical value, in the
    sweep's axis order) and the validated ``scenario`` it gives."""

    index: int
    params: dict[str, Any]
    scenario: Scenario

    @property
    def id(self) -> str:
        return cell_id(self.params)

    @property
    def label(self) -> str:
        """The axis values for people, in axis order: ``robots.count=5, ...``."""
        return ", ".join(f"{k}={_encode(v)}" for k, v in self.params.items())


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its ``spec``, the file it came from, ``base`` scenario, ``axes``
    (flattened keys, in file order), ``fixed`` (the flattened ``set``) and every cell."""

    spec: SweepSpec
    source: str
    base: Scenario
    axes: dict[str, list]
    fixed: dict[str, Any]
    cells: tuple[Cell, ...]

    @property
    def name(self) -> str:
        return self.spec.name

    def to_plan(self) -> dict:
        """JSON form of what the sweep runs (the manifest's ``plan.sweep``; a rerun with a
        different one is refused rather than mixed with old results)."""
        return {"name": self.name, "description": self.spec.description,
                "base": self.base.name, "mode": self.spec.mode,
                "trials": self.cells[0].scenario.run.trials,
                "seed": self.cells[0].scenario.run.seed, "set": self.fixed,
                "axes": self.axes,
                "cells": [{"cell": c.index, "id": c.id, "params": c.params,
                           "scenario": c.scenario.name} for c in self.cells]}


def _encode(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def cell_id(params: Mapping[str, Any]) -> str:
    """Canonical text of a cell's parameters: ``key=json`` sorted by key, so the order of
    the axes in the file changes no seed.

    >>> cell_id({"robots.count": 5, "controller.options.random_turn": "code"})
    'controller.options.random_turn="code",robots.count=5'
    """
    return ",".join(f"{k}={_encode(params[k])}" for k in sorted(params))


def flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of a TOML table: ``robots.count = ...`` (nested tables) and
    ``"robots.count" = ...`` (one quoted key) both give ``robots.count``."""
    out: dict[str, Any] = {}
    for name, value in table.items():
        key = f"{prefix}.{name}" if prefix else name
        items = flatten(value, key) if isinstance(value, Mapping) else {key: value}
        for k, v in items.items():
            if k in out:
                raise ConfigError(k, "is given twice", allowed="each key once")
            out[k] = v
    return out


def _put(data: dict, key: str, value: Any) -> None:
    """Set dotted ``key`` in nested ``data``, making the tables on the way."""
    *path, last = key.split(".")
    for part in path:
        if not isinstance(data.get(part), dict):
            data[part] = {}
        data = data[part]
    data[last] = copy.deepcopy(value)


def _get(data: Mapping, key: str) -> Any:
    for part in key.split("."):
        data = data.get(part) if isinstance(data, Mapping) else None
    return data


def load_sweep(spec: str | Path, *, trials: int | None = None,
               seed: int | None = None) -> Sweep:
    """A sweep from a TOML file or a built-in name (``swarmforage/sweeps``), every cell
    validated. ``trials`` and ``seed`` replace the file's (a bad one names ``--trials`` or
    ``--seed``)."""
    path = Path(spec)
    if not path.exists():
        if str(spec) not in builtin_names("sweeps"):
            raise ConfigError("sweep", f"{spec!s} is neither a file nor a built-in sweep",
                              allowed=", ".join(builtin_names("sweeps")))
        path = builtin_path(str(spec), "sweeps")
    try:
        data = tomllib.loads(read_user_text(path, "sweep"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("toml", f"not valid TOML: {err}", source=str(path)) from None
    given = {k: v for k, v in {"trials": trials, "seed": seed}.items() if v is not None}
    try:
        return sweep_from_dict({"name": path.stem, **data, **given}, path.resolve().parent,
                               str(path))
    except ConfigError as err:
        if err.key in given:
            raise err.with_source(f"--{err.key}") from None
        raise


def sweep_from_dict(data: Mapping[str, Any], folder: Path, source: str = "<python>") -> Sweep:
    """Validate a sweep mapping (e.g. parsed TOML) and expand it into its cells; ``folder``
    (absolute) is where its relative paths (the base, controller files) start."""
    try:
        spec = from_mapping(SweepSpec, data)
        axes = _axes(spec)
        fixed = _keys(spec.set, "set")
        _check_disjoint(fixed, axes)
    except ConfigError as err:
        raise err.with_source(source) from None
    base = _load_base(spec.base, folder, source)
    combos = (itertools.product(*axes.values()) if spec.mode == "grid"
              else zip(*axes.values()))
    cells = tuple(_cell(i, dict(zip(axes, values)), base, spec, fixed, folder, source)
                  for i, values in enumerate(combos))
    seen: dict[str, int] = {}
    for cell in cells:
        if cell.id in seen:
            raise ConfigError("axes", f"cells {seen[cell.id]} and {cell.index} are the same "
                              f"scenario ({cell.label})", allowed="distinct values on each "
                              "axis", source=source)
        seen[cell.id] = cell.index
    return Sweep(spec, source, base, axes, fixed, cells)


def _keys(table: Mapping[str, Any], part: str) -> dict[str, Any]:
    """The flattened scenario keys of the sweep's ``part`` table (``set`` or ``axes``)."""
    keys = {k.removeprefix(f"{part}."): v for k, v in flatten(table, part).items()}
    for key in keys:
        if key in RESERVED:
            raise ConfigError(f"{part}.{key}", "is set by the sweep itself",
                              allowed=f"give it as {RESERVED[key]}")
    return keys


def _check_disjoint(fixed: Mapping[str, Any], axes: Mapping[str, Any]) -> None:
    """A key (or a table holding it) in both ``set`` and ``axes``: which one a cell gets
    would be a silent choice, so it is an error."""
    for key in axes:
        for other in fixed:
            if key == other or key.startswith(f"{other}.") or other.startswith(f"{key}."):
                raise ConfigError(f"axes.{key}", f"is also given in [set] (as set.{other})",
                                  allowed="each scenario key in one of [set] and [axes]")


def _axes(spec: SweepSpec) -> dict[str, list]:
    axes = _keys(spec.axes, "axes")
    for key, values in axes.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"axes.{key}", f"expected a list of values, got {values!r}",
                              allowed="a non-empty list, e.g. [1, 2, 5]")
    if spec.mode == "zip":
        first, n = next(iter(axes)), len(next(iter(axes.values())))
        for key, values in axes.items():
            if len(values) != n:
                raise ConfigError(f"axes.{key}", f"has {len(values)} values but axes.{first} "
                                  f"has {n}", allowed="equally many values on every axis of a "
                                  "zip sweep (or mode = \"grid\")")
    return axes


def _load_base(base: str, folder: Path, source: str) -> Scenario:
    """The base scenario: a file relative to the sweep's folder, else a built-in name."""
    candidate = folder / base
    try:
        return load_scenario(candidate if candidate.exists() else base)
    except ConfigError as err:
        if err.source is not None:
            raise  # a mistake inside the base scenario file: it names that file
        raise ConfigError("base", err.problem, allowed=err.allowed, source=source) from None


def _cell(index: int, values: dict[str, Any], base: Scenario, spec: SweepSpec,
          fixed: dict[str, Any], folder: Path, source: str) -> Cell:
    """Cell ``index``: the base with ``fixed`` then ``values`` applied, validated."""
    overrides = {**fixed, **values}
    data = base.to_dict()
    for count, layout in _LAYOUTS.items():
        if count in overrides and layout not in overrides:
            section, _, field = layout.partition(".")
            data[section].pop(field, None)
    for key, value in overrides.items():
        _put(data, key, value)
    data = resolve_file_options(data, folder)  # the base's own paths are absolute already
    data["run"] = {**{k: v for k, v in data["run"].items() if k != "seed_name"},
                   "trials": spec.trials or base.run.trials,
                   "seed": base.run.seed if spec.seed is None else spec.seed}
    try:
        scenario = scenario_from_dict(data)
        for r in scenario.round_numbers:  # a random layout that cannot be placed fails now
            scenario.robot_poses(r, trial_seed=0)
        canonical = scenario.to_dict()
        canonical["controller"]["options"] = to_mapping(controller_options(scenario.controller))
    except ConfigError as err:
        label = ", ".join(f"{k}={_encode(v)}" for k, v in values.items())
        raise ConfigError(_where(err.key, values, fixed), f"{err.problem} (cell {index}: "
                          f"{label})", allowed=err.allowed, value=err.value,
                          source=source) from None
    # Values as the schema reads them (2 and 2.0 are one arena side), but file options and
    # a controller file's name as written, so that where the sweep's folder is does not
    # change the seeds.
    files = {"controller.name", *(f"controller.options.{name}"
                                  for name in get_controller(scenario.controller.name)
                                  .path_options)}
    params = {k: v if k in files else _get(canonical, k) for k, v in values.items()}
    return Cell(index, params, scenario.replace(name=f"{base.name}|{cell_id(params)}"))


def _where(key: str, values: Mapping[str, Any], fixed: Mapping[str, Any]) -> str:
    """The sweep-file key behind a scenario error at ``key``: ``axes.K`` or ``set.K`` if
    the sweep gave it (or a part of it), else ``key`` itself (a value of the base)."""
    for part, given in (("axes", values), ("set", fixed)):
        for k in given:
            if key == k or key.startswith((f"{k}.", f"{k}[")):
                return f"{part}.{key}"
    return key
