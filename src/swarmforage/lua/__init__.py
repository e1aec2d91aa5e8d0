"""Run V-REP 3.6 e-puck child scripts (Lua) unchanged: the ``vrep-lua`` controller.

``api`` builds one robot's Lua state with the ``sim`` API (``sim.lua``), ``controller`` runs
one per robot and trial, ``check`` scans a script for the calls it makes before any run.
Nothing here imports lupa until a script is built.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import LuaScriptError

__all__ = ["LuaScriptError", "examples_folder"]


def examples_folder() -> Path:
    """The shipped example scripts and scenarios (``marconi2019.lua``, ``forager.lua``,
    ``forager.toml``)."""
    return Path(str(resources.files(__package__) / "examples"))
