"""Run V-REP 3.6 e-puck child scripts (Lua) unchanged: the ``vrep-lua`` controller.

``api`` builds one robot's Lua state with the ``sim`` API (``sim.lua``), ``controller`` runs
one per robot and trial, ``check`` scans a script for the calls it makes before any run.
Nothing here imports lupa until a script is built.
"""

from __future__ import annotations

from .errors import LuaScriptError

__all__ = ["LuaScriptError"]
