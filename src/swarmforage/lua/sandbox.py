"""What the Lua sandbox refuses: one list for ``sandbox.lua``, which enforces it in every
robot's state, and for ``lua-check``, which reports a script's refused calls before a run.

A sandboxed script gets what a V-REP e-puck child script needs (``sim``, ``math``,
``string``, ``table``, ``coroutine``, ``os.time/clock/date``, ``print``, ``pcall``, ...) and
nothing that reaches files, processes, native code, the interpreter or Python.
"""

from __future__ import annotations

#: Globals of the full library a sandboxed script may not use.
REFUSED_GLOBALS: tuple[str, ...] = ("io", "require", "package", "dofile", "loadfile", "module",
                                    "getfenv", "setfenv", "newproxy", "gcinfo", "jit", "ffi")
#: The fields of ``os`` and ``debug`` a sandboxed script keeps (sim.lua provides the
#: simulated clocks and the ``os.exit`` error); every other field is refused.
OS_KEPT: tuple[str, ...] = ("time", "clock", "date", "exit")
DEBUG_KEPT: tuple[str, ...] = ("traceback",)
#: ``string`` functions refused (a binary chunk's bytecode is unchecked).
STRING_REFUSED: tuple[str, ...] = ("dump",)
#: The ``collectgarbage`` options a sandboxed script may pass (no argument is ``collect``).
GC_OPTIONS: tuple[str, ...] = ("collect", "count", "step")
#: How every refusal ends.
TRUSTED_HINT = ("set controller.options.trusted = true to run a script you trust with the "
                "full Lua library")


def lua_lists() -> dict[str, tuple[str, ...]]:
    """The lists under the names ``sandbox.lua`` reads from its config table."""
    return {"refused_globals": REFUSED_GLOBALS, "os_kept": OS_KEPT, "debug_kept": DEBUG_KEPT,
            "string_refused": STRING_REFUSED, "gc_options": GC_OPTIONS}
