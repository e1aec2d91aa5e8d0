"""One robot's child script in its own Lua state, with the ``sim`` API of ``sim.lua``.

V-REP 3.6 runs child scripts in Lua 5.1 and runs threaded ones on their own OS threads, so
``sim.switchThread()`` works anywhere, even inside ``xpcall`` (the paper's script wraps its
whole loop in one). A PUC Lua 5.1 coroutine cannot yield across ``pcall``; LuaJIT 2.1 (the
Lua 5.1 language) can, so each state is a lupa LuaJIT runtime. Its JIT compiler is switched
off: compiled traces skip the count hook that bounds a runaway step, and the interpreter
computes bit for bit the same on every platform (no fused multiply-add). The runtime is
imported only when a script is built, so swarmforage imports without lupa.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import LuaScriptError
from .objects import FIRST_HANDLE, HANDLE_STRIDE, OBJECT_NAMES, resolve

#: V-REP's numeric constants the API provides (simConst.h); the call types are V-REP
#: 3.1-3.3's ``sim_childscriptcall_*`` values.
CONSTANTS: dict[str, int] = {
    "simulation_stopped": 0x00, "simulation_paused": 0x08, "simulation_advancing": 0x10,
    "simulation_advancing_firstafterstop": 0x10, "simulation_advancing_running": 0x11,
    "simulation_advancing_lastbeforepause": 0x13, "simulation_advancing_firstafterpause": 0x14,
    "simulation_advancing_abouttostop": 0x15, "simulation_advancing_lastbeforestop": 0x16,
    "childscriptcall_initialization": 0, "childscriptcall_cleanup": 1,
    "childscriptcall_actuation": 2, "childscriptcall_sensing": 3,
}
SIM_SOURCE = resources.files(__package__).joinpath("sim.lua").read_text()
#: Every ``sim.*`` name the API provides: its functions (read from sim.lua) and constants.
SUPPORTED: frozenset[str] = frozenset(
    [f"sim.{name}" for name in re.findall(r"^function sim\.(\w+)\(", SIM_SOURCE, re.MULTILINE)]
    + [f"sim.{name}" for name in CONSTANTS])
#: What each object of OBJECT_NAMES is to the API, and its argument (wheel side, sensor).
_KINDS = {"ePuck_leftJoint": ("joint", 1), "ePuck_rightJoint": ("joint", 2),
          "ePuck_camera": ("vision", 0),
          **{f"ePuck_proxSensor{i}": ("proximity", i) for i in range(1, 9)}}
#: The count hook runs every this many Lua instructions (cheap; bounds a runaway step).
_HOOK_EVERY = 10_000


def lua_runtime():
    """A fresh LuaJIT state, JIT off, without lupa's ``python`` module (scripts see Lua)."""
    try:
        from lupa import luajit21
    except ImportError as err:  # pragma: no cover - lupa is a dependency
        raise ImportError("the vrep-lua controller needs lupa with LuaJIT 2.1 "
                          "(pip install 'lupa>=2.0')") from err
    runtime = luajit21.LuaRuntime(unpack_returned_tuples=True, register_eval=False,
                                  register_builtins=False)
    runtime.execute("jit.off()")
    return runtime


def compile_error(source: str, name: str) -> str | None:
    """Lua's message (``"name:line: problem"``) if ``source`` does not compile, else None."""
    result = lua_runtime().globals().loadstring(source, "@" + name)
    return result[1] if isinstance(result, tuple) else None


def check_compiles(source: str, script: str) -> None:
    """Raise :class:`LuaScriptError` (no robot, no trial) if the script does not compile."""
    problem = compile_error(source, Path(script).name)
    if problem is not None:
        raise LuaScriptError.from_lua(problem, chunkname=Path(script).name, script=script,
                                      robot=None, trial=None, time=None)


def seed_state(trial_seed: int, robot: int, reseed: float | None = None) -> tuple[int, ...]:
    """The six MRG32k3a state words of one robot's ``math.random``: a function of the trial's
    seed, the robot and the script's ``math.randomseed`` argument only (never of the clock
    or of the batch), so a trial replays exactly."""
    entropy = [int(trial_seed), robot] + ([] if reseed is None else [int(reseed) % 2**64, 1])
    words = np.random.SeedSequence(entropy).generate_state(6, np.uint32).tolist()
    # MRG32k3a needs 0 < s < m1 (first three) and 0 < s < m2 (last three).
    return tuple(w % (m - 1) + 1 for w, m in zip(words, [4294967087] * 3 + [4294944443] * 3))


class RobotScript:
    """The script of robot ``robot`` in trial ``trial`` of a batch, in its own Lua state.

    ``foreign(robot)`` returns another robot's flat sensor row of this step and
    ``foreign_wheel(robot, side, value)`` sets another robot's wheel (1 left, 2 right): the
    controller's hooks for handles of other robots.
    """

    def __init__(self, source: str, script: str, style: str, *, trial: int, robot: int,
                 robots: int, trial_seed: int, resolution: int, dt: float,
                 max_instructions: int, log_lines: int,
                 foreign: Callable[[int], Sequence[float]],
                 foreign_wheel: Callable[[int, int, float], None]) -> None:
        self.script, self.trial, self.robot = script, trial, robot
        self.chunkname = Path(script).name
        self.log: deque[str] = deque(maxlen=log_lines)
        self.lua = lua_runtime()
        table = self.lua.table_from
        callbacks = table({
            "handle": lambda name: resolve(name, robot, robots),
            "foreign": lambda other: table(foreign(int(other))),
            "foreign_wheel": lambda other, side, v: foreign_wheel(int(other), int(side), v),
            "log": self.log.append,
            "seed": lambda x: seed_state(trial_seed, robot, x),
        })
        kinds = {i: _KINDS.get(name, ("object", 0)) for i, name in enumerate(OBJECT_NAMES)}
        config = table({
            "py": callbacks, "robot": robot, "robots": robots, "resolution": resolution,
            "dt": dt, "first_handle": FIRST_HANDLE, "stride": HANDLE_STRIDE,
            "kinds": table({i: k for i, (k, _) in kinds.items()}),
            "args": table({i: a for i, (_, a) in kinds.items()}),
            "names": table(dict(enumerate(OBJECT_NAMES))), "names_text": ", ".join(OBJECT_NAMES),
            "constants": table(CONSTANTS), "seed": table(list(seed_state(trial_seed, robot))),
            "max_instructions": max_instructions, "hook_every": _HOOK_EVERY,
        })
        driver = self.lua.execute(SIM_SOURCE, config, name="=swarmforage/sim.lua")
        self._step, self._finish = driver.step, driver.finish
        driver.load(source, "@" + self.chunkname, style)

    def step(self, time: float, row: Sequence[float]) -> tuple[float | None, float | None,
                                                                bool]:
        """Run the script for one simulation step on this robot's sensor ``row`` (8 proximity
        readings, -1 for none, then 7 values per blob). Returns the (left, right) wheel
        targets set in this step (``None`` if not set) and whether the script has ended."""
        status, left, right, message, traceback = self._step(time, *row)
        if status == 2:
            raise self._error(message, traceback, time)
        return left, right, status == 1

    def finish(self, time: float) -> None:
        """End the script as V-REP does when the simulation stops."""
        status, _, _, message, traceback = self._finish()
        if status == 2:
            raise self._error(message, traceback, time)

    def _error(self, message: str, traceback: str, time: float | None) -> LuaScriptError:
        return LuaScriptError.from_lua(message, chunkname=self.chunkname, script=self.script,
                                       robot=self.robot, trial=self.trial, time=time,
                                       traceback=traceback, log=self.log)
