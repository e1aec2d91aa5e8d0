"""One robot's child script in its own Lua state, with the ``sim`` API of ``sim.lua``.

V-REP 3.6 runs child scripts in Lua 5.1 and runs threaded ones on their own OS threads, so
``sim.switchThread()`` works anywhere, even inside ``xpcall`` (the paper's script wraps its
whole loop in one). A PUC Lua 5.1 coroutine cannot yield across ``pcall``; LuaJIT 2.1 (the
Lua 5.1 language) can, so each state is a lupa LuaJIT runtime. Its JIT compiler is switched
off: compiled traces skip the count hook that bounds a runaway step, and the interpreter
computes bit for bit the same on every platform (no fused multiply-add). The runtime is
imported only when a script is built, so swarmforage imports without lupa.

Each state runs ``sandbox.lua`` first: the instruction budget, Ctrl-C and the script's
environment (sandboxed unless the scenario trusts the script), then ``sim.lua``. The memory
limit is lupa's allocator limit, which no Lua code can change.
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from . import sandbox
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
SANDBOX_SOURCE = resources.files(__package__).joinpath("sandbox.lua").read_text()
#: Every ``sim.*`` name the API provides: its functions (read from sim.lua) and constants.
SUPPORTED: frozenset[str] = frozenset(
    [f"sim.{name}" for name in re.findall(r"^function sim\.(\w+)\(", SIM_SOURCE, re.MULTILINE)]
    + [f"sim.{name}" for name in CONSTANTS])
#: What each object of OBJECT_NAMES is to the API, and its argument (wheel side, sensor).
_KINDS = {"ePuck_leftJoint": ("joint", 1), "ePuck_rightJoint": ("joint", 2),
          "ePuck_camera": ("vision", 0),
          **{f"ePuck_proxSensor{i}": ("proximity", i) for i in range(1, 9)}}
#: The count hook runs every this many Lua instructions (cheap; bounds a runaway step and
#: lets Ctrl-C through).
_HOOK_EVERY = 10_000
#: Lines of ``print`` / ``sim.addStatusbarMessage`` are cut to this many bytes, so the log
#: Python keeps (outside the state's memory limit) stays small.
LOG_CHARS = 10_000
#: Memory a compile check may use [bytes].
_COMPILE_MEMORY = 256 * 2**20


def _luajit():
    try:
        from lupa import luajit21
    except ImportError as err:  # pragma: no cover - lupa is a dependency
        raise ImportError("the vrep-lua controller needs lupa with LuaJIT 2.1 "
                          "(pip install 'lupa>=2.0')") from err
    return luajit21


def lua_runtime(max_memory: int):
    """A fresh LuaJIT state that can allocate at most ``max_memory`` bytes, without lupa's
    ``python`` table (the sandbox removes ``python`` too; lupa registers it regardless)."""
    runtime = _luajit().LuaRuntime(unpack_returned_tuples=True, register_eval=False,
                                   register_builtins=False, max_memory=max_memory)
    runtime.execute("jit.off(); python = nil; package.loaded.python = nil")
    return runtime


def compile_error(source: str, name: str) -> str | None:
    """Lua's message (``"name:line: problem"``) if ``source`` does not compile as a text
    chunk, else None. Nothing of the script runs."""
    result = lua_runtime(_COMPILE_MEMORY).globals().load(source, "@" + name, "t")
    return result[1] if isinstance(result, tuple) else None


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
    controller's hooks for handles of other robots. ``max_memory`` [bytes] bounds the
    state; ``trusted`` gives the script the full Lua library instead of the sandbox.
    """

    def __init__(self, source: str, script: str, style: str, *, trial: int, robot: int,
                 robots: int, trial_seed: int, resolution: int, dt: float,
                 max_instructions: int, max_memory: int, trusted: bool, log_lines: int,
                 foreign: Callable[[int], Sequence[float]],
                 foreign_wheel: Callable[[int, int, float], None]) -> None:
        self.script, self.trial, self.robot = script, trial, robot
        self.chunkname = Path(script).name
        self.log: deque[str] = deque(maxlen=log_lines)
        self.max_memory = max_memory
        self._failure: Exception | None = None
        self.lua = lua_runtime(max_memory)
        table = self.lua.table_from
        callbacks = table({name: self._shielded(f) for name, f in {
            "handle": lambda name: resolve(name, robot, robots),
            "foreign": lambda other: table(foreign(int(other))),
            "foreign_wheel": lambda other, side, v: foreign_wheel(int(other), int(side), v),
            "log": self.log.append,
            "seed": lambda x: seed_state(trial_seed, robot, x),
        }.items()})
        box = self.lua.execute(SANDBOX_SOURCE, table({
            "trusted": trusted, "max_instructions": max_instructions,
            "hook_every": _HOOK_EVERY, "tick": _tick,
            **{name: table(list(v)) for name, v in sandbox.lua_lists().items()},
            "trusted_hint": sandbox.TRUSTED_HINT}), name="=swarmforage/sandbox.lua")
        kinds = {i: _KINDS.get(name, ("object", 0)) for i, name in enumerate(OBJECT_NAMES)}
        config = table({
            "py": callbacks, "robot": robot, "robots": robots, "resolution": resolution,
            "dt": dt, "first_handle": FIRST_HANDLE, "stride": HANDLE_STRIDE,
            "kinds": table({i: k for i, (k, _) in kinds.items()}),
            "args": table({i: a for i, (_, a) in kinds.items()}),
            "names": table(dict(enumerate(OBJECT_NAMES))), "names_text": ", ".join(OBJECT_NAMES),
            "constants": table(CONSTANTS), "seed": table(list(seed_state(trial_seed, robot))),
            "box": box, "trusted": trusted, "log_chars": LOG_CHARS,
        })
        driver = self.lua.execute(SIM_SOURCE, config, name="=swarmforage/sim.lua")
        self._step, self._finish = driver.step, driver.finish
        driver.load(source, "@" + self.chunkname, style)

    def step(self, time: float, row: Sequence[float]) -> tuple[float | None, float | None,
                                                                bool]:
        """Run the script for one simulation step on this robot's sensor ``row`` (8 proximity
        readings, -1 for none, then 7 values per blob). Returns the (left, right) wheel
        targets set in this step (``None`` if not set) and whether the script has ended."""
        status, left, right, message, traceback = self._call(time, self._step, time, *row)
        return left, right, status == 1

    def finish(self, time: float) -> None:
        """End the script as V-REP does when the simulation stops."""
        self._call(time, self._finish)

    def _call(self, time: float, function, *args) -> tuple:
        """Call the driver; raise its error, Ctrl-C, or a failed Python callback's exception."""
        try:
            result = function(*args)
        except _luajit().LuaMemoryError:  # outside any pcall of the driver
            result = (2, None, None, "not enough memory", "")
        status, message, traceback = result[0], result[3], result[4]
        if status == 3:
            if self._failure is not None:
                raise self._failure
            raise KeyboardInterrupt
        if status == 2:
            if message.startswith("not enough memory"):
                message += (f" (the robot's Lua state may use {self.max_memory // 2**20} MB: "
                            "controller.options.max_memory_mb)")
            raise self._error(message, traceback, time)
        return result

    def _shielded(self, callback: Callable) -> Callable:
        """``callback``, keeping its exception for :meth:`_call` (the script sees none)."""
        def call(*args):
            try:
                return callback(*args)
            except Exception as err:
                self._failure = err
                raise
        return call

    def _error(self, message: str, traceback: str, time: float | None) -> LuaScriptError:
        return LuaScriptError.from_lua(message, chunkname=self.chunkname, script=self.script,
                                       robot=self.robot, trial=self.trial, time=time,
                                       traceback=traceback, log=self.log)


def _tick() -> None:
    """Called from the count hook: Python runs its pending signal handlers here, so Ctrl-C
    raises KeyboardInterrupt, which the hook turns into a stopped step."""
