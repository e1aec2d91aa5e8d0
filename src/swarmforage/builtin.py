"""The built-in scenarios and sweeps shipped as package data (``swarmforage scenarios``,
``swarmforage sweep NAME``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def builtin_names(kind: str = "scenarios") -> list[str]:
    """Names of the shipped TOML files of ``kind`` (the package folder: ``scenarios`` or
    ``sweeps``)."""
    folder = resources.files("swarmforage") / kind
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str, kind: str = "scenarios") -> Path:
    """Path of a shipped TOML file of ``kind``."""
    return Path(str(resources.files("swarmforage") / kind / f"{name}.toml"))
