"""The exception a failing child script raises, carrying where it failed.

A Lua error stops the whole batch at the step where it happens (the controller cannot give
one trial's robots back to a Python controller mid-run), so the error names the trial by its
index in the batch: the experiment layer maps it to the trial's id and seed, reports that
trial as failed with ``str(error)``, and reruns the other trials, which give the same results
without it since trials never depend on their batch (see docs/lua.md).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from ..errors import ControllerError
from .objects import robot_suffix

#: "file:line: message", the form of a Lua error raised with a location.
_LOCATED = re.compile(r"^(?P<file>[^\n]+?):(?P<line>\d+): (?P<message>.*)$", re.DOTALL)
#: Frames of swarmforage's own API and sandbox files, which say nothing about the script.
_API_FILES = ("swarmforage/sim.lua:", "swarmforage/sandbox.lua:")


def clean_traceback(raw: str, traceback: str) -> str:
    """Lua's traceback without the repeated message and without swarmforage's own frames
    (the script's top level is called 'chunk' there; Lua calls it 'main chunk')."""
    if traceback.startswith(raw):
        traceback = traceback[len(raw):].lstrip("\n")
    lines = [line.replace("in function 'chunk'", "in main chunk")
             for line in traceback.splitlines()
             if not any(api in line for api in _API_FILES)]
    return "\n".join(lines)


class LuaScriptError(ControllerError):
    """A robot's Lua script raised an error (one that does not compile is a ``ConfigError``
    when the scenario is loaded: ``controller.VrepLuaOptions.check``).

    - ``script``: path of the script file; ``line``: the line in it, ``None`` if unknown
    - ``message``: the Lua error message without its location; ``traceback``: Lua's traceback
    - ``robot``: 0-based robot index (``None``: not known), named ``ePuck``,
      ``ePuck#0``, ... as in V-REP; ``trial``: index of the trial in the batch
    - ``time``: simulation time [s] of the failing step; ``log``: the robot's last printed lines
    """

    def __init__(self, message: str, *, script: str, line: int | None, robot: int | None,
                 trial: int | None, time: float | None, traceback: str = "",
                 log: Sequence[str] = ()) -> None:
        self.message = message
        self.script = script
        self.line = line
        self.robot = robot
        self.trial = trial
        self.time = time
        self.traceback = traceback
        self.log = tuple(log)
        super().__init__(self._text(), trial)

    def __reduce__(self):
        """Picklable, so the error crosses from a worker process to the experiment runner."""
        return _restore, (dict(self.__dict__),)

    @classmethod
    def from_lua(cls, raw: str, *, chunkname: str, **where) -> LuaScriptError:
        """Split Lua's ``"name:line: message"``; the location counts only when it is the
        script itself (``chunkname``), not swarmforage's own API file."""
        where["traceback"] = clean_traceback(raw, where.get("traceback", ""))
        match = _LOCATED.match(raw)
        if match is None or match["file"] != chunkname:
            return cls(raw, line=None, **where)
        return cls(match["message"], line=int(match["line"]), **where)

    def _text(self) -> str:
        where = self.script if self.line is None else f"{self.script}:{self.line}"
        context = []
        if self.robot is not None:
            context.append(f"robot {self.robot} 'ePuck{robot_suffix(self.robot)}'")
        if self.trial is not None:
            context.append(f"trial {self.trial} of the batch")
        if self.time is not None:
            context.append(f"t = {self.time:.3f} s")
        text = f"{where}: {self.message}"
        if context:
            text += f" ({', '.join(context)})"
        return f"{text}\n{self.traceback}" if self.traceback else text


def _restore(state: dict) -> LuaScriptError:
    return LuaScriptError(**state)
