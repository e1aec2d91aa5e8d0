"""One small schema mechanism for every configuration object (scenario, options, sweeps).

Configuration objects are frozen dataclasses whose fields carry their help text, unit, allowed
range or choices and source in ``field(metadata=...)`` (built with :func:`option`). The same
declaration validates TOML input (:func:`from_mapping`), writes it back (:func:`to_mapping`) and
documents it (:func:`describe`), so the schema cannot drift from its documentation.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from .errors import ConfigError

T = TypeVar("T")


def option(default: Any = dataclasses.MISSING, *, help: str, unit: str = "",
           low: float | None = None, high: float | None = None, low_open: bool = False,
           choices: tuple[str, ...] | None = None, source: str = "") -> Any:
    """A dataclass field with its documentation and allowed values attached.

    A container or dataclass default is copied for every object, so that no two objects
    share (and mutate) one default."""
    meta = {"help": help, "unit": unit, "low": low, "high": high, "low_open": low_open,
            "choices": choices, "source": source}
    if isinstance(default, (list, dict, tuple)) or dataclasses.is_dataclass(default):
        return dataclasses.field(default_factory=lambda: copy.deepcopy(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def allowed_text(meta: Mapping[str, Any]) -> str:
    """Human text for a field's allowed values, e.g. ``0 < value <= 10`` or ``one of a, b``."""
    if meta.get("choices"):
        return "one of " + ", ".join(meta["choices"])
    low, high = meta.get("low"), meta.get("high")
    parts = []
    if low is not None:
        parts.append(f"{low} {'<' if meta.get('low_open') else '<='} value")
    if high is not None:
        parts.append(f"value <= {high}")
    return " and ".join(parts)


def _check_range(value: float, meta: Mapping[str, Any], key: str) -> None:
    low, high = meta.get("low"), meta.get("high")
    too_low = low is not None and (value <= low if meta.get("low_open") else value < low)
    too_high = high is not None and value > high
    if too_low or too_high:
        raise ConfigError(key, f"{value!r} is out of range", allowed=allowed_text(meta),
                          value=value)


def _coerce(tp: Any, value: Any, meta: Mapping[str, Any], key: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        arms = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _coerce(arms[0], value, meta, key)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(key, f"expected a table, got {type(value).__name__}")
        return from_mapping(tp, value, key)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(key, f"expected true or false, got {value!r}", value=value)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, f"expected a whole number, got {value!r}", value=value,
                              allowed=allowed_text(meta))
        _check_range(value, meta, key)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, f"expected a number, got {value!r}", value=value,
                              allowed=allowed_text(meta))
        try:
            value = float(value)
        except OverflowError:  # an int beyond every float
            value = math.inf
        if not math.isfinite(value):  # NaN and +-inf: every float key is a finite number
            raise ConfigError(key, "is not a finite number", value=value,
                              allowed=allowed_text(meta) or "a finite number")
        _check_range(value, meta, key)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(key, f"expected text, got {value!r}", value=value)
        if meta.get("choices") and value not in meta["choices"]:
            raise ConfigError(key, f"{value!r} is not a known value", value=value,
                              allowed=allowed_text(meta))
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(key, f"expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, meta, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(key, f"expected {len(args)} values, got {len(value)}",
                              value=value)
        return tuple(_coerce(a, v, meta, f"{key}[{i}]") for i, (a, v) in
                     enumerate(zip(args, value)))
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(key, f"expected a table, got {type(value).__name__}")
        return dict(value)
    raise TypeError(f"schema: unsupported field type {tp!r} at {key}")  # programming error


def from_mapping(cls: type[T], data: Mapping[str, Any], prefix: str = "") -> T:
    """Build the dataclass ``cls`` from a mapping, rejecting unknown keys and bad values.

    ``prefix`` is the dotted path of ``data`` inside the file, used in error messages.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    dotted = (lambda name: f"{prefix}.{name}" if prefix else name)
    for name in data:
        if name not in fields:
            raise ConfigError(dotted(name), "unknown key",
                              allowed=", ".join(sorted(fields)) or "no keys")
    values = {}
    for name, f in fields.items():
        if name in data:
            values[name] = _coerce(hints[name], data[name], f.metadata, dotted(name))
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(dotted(name), "is required", allowed=allowed_text(f.metadata))
    obj = cls(**values)
    check = getattr(obj, "check", None)
    if check is not None:
        check(prefix)
    return obj


def to_mapping(obj: Any) -> Any:
    """The inverse of :func:`from_mapping`: plain dicts, lists and scalars (TOML/JSON ready).

    ``None`` values are left out, since TOML has no null.
    """
    if dataclasses.is_dataclass(obj):
        out = {}
        for f in dataclasses.fields(obj):
            value = to_mapping(getattr(obj, f.name))
            if value is not None:
                out[f.name] = value
        return out
    if isinstance(obj, (tuple, list)):
        return [to_mapping(v) for v in obj]
    if isinstance(obj, Mapping):
        return {k: to_mapping(v) for k, v in obj.items() if v is not None}
    return obj


def _listed_table(tp: Any) -> type | None:
    """The dataclass ``X`` of a ``tuple[X, ...]`` field (a TOML array of tables), else None."""
    args = typing.get_args(tp)
    if (typing.get_origin(tp) is tuple and len(args) == 2 and args[1] is Ellipsis
            and dataclasses.is_dataclass(args[0])):
        return args[0]
    return None


def describe(cls: type, prefix: str = "") -> list[tuple[str, str, str, str, str]]:
    """Rows (key, default, unit/allowed, help, source) documenting every field of ``cls``."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        key = f"{prefix}.{f.name}" if prefix else f.name
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            rows.extend(describe(tp, key))
            continue
        element = _listed_table(tp)
        if element is not None:  # [[key]] tables: one row for the list, then its keys
            rows.append((key, "[]", "list of tables", f.metadata.get("help", ""), ""))
            rows.extend(describe(element, f"{key}[]"))
            continue
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else "required")
        allowed = " ".join(x for x in (f.metadata.get("unit", ""), allowed_text(f.metadata)) if x)
        rows.append((key, repr(default) if not isinstance(default, tuple) or len(default) < 4
                     else f"({len(default)} items)", allowed, f.metadata.get("help", ""),
                     f.metadata.get("source", "")))
    return rows
