"""A small TOML writer for the files an evolution writes (``best.toml``,
``best-options.toml``): the project reads TOML with :mod:`tomllib` and has no writer.

It writes what :func:`swarmforage.schema.to_mapping` gives: tables, arrays of tables,
strings, booleans, finite numbers and (nested) lists of those. Floats are written with
``repr`` so they read back bit for bit.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any


def _scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML here holds finite numbers only, not {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def _value(value: Any) -> str:
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    return _scalar(value)


def _key(key: str) -> str:
    bare = key and all(c.isalnum() and c.isascii() or c in "-_" for c in key)
    return key if bare else json.dumps(key)


def _is_table_list(value: Any) -> bool:
    return (isinstance(value, (list, tuple)) and len(value) > 0
            and all(isinstance(v, Mapping) for v in value))


def dumps(data: Mapping[str, Any], header: str = "") -> str:
    """``data`` as TOML text, ``header`` (lines) as comments on top."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    _table(data, [], lines)
    return "\n".join(lines).strip("\n") + "\n"


def _table(data: Mapping[str, Any], path: list[str], lines: list[str]) -> None:
    plain = {k: v for k, v in data.items()
             if not isinstance(v, Mapping) and not _is_table_list(v)}
    for k, v in plain.items():
        lines.append(f"{_key(k)} = {_value(v)}")
    for k, v in data.items():
        if isinstance(v, Mapping):
            sub = [*path, k]
            lines += ["", f"[{'.'.join(map(_key, sub))}]"]
            _table(v, sub, lines)
        elif _is_table_list(v):
            sub = [*path, k]
            for item in v:
                lines += ["", f"[[{'.'.join(map(_key, sub))}]]"]
                _table(item, sub, lines)
