"""The built-in scenarios shipped as package data (``swarmforage scenarios``)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def builtin_names() -> list[str]:
    """Names of the shipped scenarios (TOML files in ``swarmforage/scenarios``)."""
    folder = resources.files("swarmforage") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str) -> Path:
    """Path of a shipped scenario file."""
    return Path(str(resources.files("swarmforage") / "scenarios" / f"{name}.toml"))
