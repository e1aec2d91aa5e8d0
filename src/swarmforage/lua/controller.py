"""The ``vrep-lua`` controller: every robot runs a V-REP e-puck child script, unchanged.

Each robot of each trial has its own Lua state (scripts keep globals), so the step loops over
trials and robots in Python; everything around that loop is vectorised: one pass packs the
whole batch's observation into per-robot rows, one call per robot runs its script for the
step, and the wheel targets are collected into a ``(B, N, 2)`` array that persists between
steps like V-REP's joint targets.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sense.camera.spec import BlobObservation
from ..controllers.base import Action, Controller, ControllerContext, Observation
from ..errors import ConfigError
from ..schema import option
from .api import RobotScript, compile_error
from .check import detect_style


@dataclass(frozen=True)
class VrepLuaOptions:
    script: str = option(help="the V-REP child script (.lua) every robot runs; a relative "
                              "path is relative to the scenario file",
                         source="V-REP 3.6 child script")
    script_type: str = option("auto", choices=("auto", "threaded", "non-threaded"),
                              help="auto: threaded unless the script defines sysCall_init/"
                                   "actuation/sensing/cleanup or uses sim_call_type (V-REP "
                                   "keeps this in the scene, not in the script)")
    max_instructions: int = option(100_000_000, low=1000, high=10**12,
                                   help="a script that runs this many Lua instructions in "
                                        "one step without yielding stops with an error "
                                        "(V-REP would hang); the default stops a runaway "
                                        "loop in about a second")
    max_memory_mb: int = option(64, low=1, high=65536,
                                help="memory each robot's Lua state may use [MB]; an "
                                     "allocation beyond it is a Lua 'not enough memory' "
                                     "error")
    trusted: bool = option(False,
                           help="run the script with the full Lua library (files, processes, "
                                "native code, debug) instead of the sandbox: only for a "
                                "script you trust; it can then lift the limits itself")
    log_lines: int = option(1000, low=0, high=10**7,
                            help="last lines of print / sim.addStatusbarMessage kept per "
                                 "robot (VrepLua.logs, and in a LuaScriptError)")

    def check(self, key: str) -> None:
        """The script exists and compiles, so a broken script fails before any run."""
        if not Path(self.script).is_file():
            raise ConfigError(f"{key}.script", f"{self.script} is not a file",
                              allowed="a Lua file (relative to the scenario file)")
        try:
            problem = compile_error(Path(self.script).read_text(), Path(self.script).name)
        except UnicodeDecodeError:
            problem = "not a text file"
        if problem is not None:
            raise ConfigError(f"{key}.script", f"{self.script} does not compile: {problem}",
                              allowed="a Lua 5.1 text script that compiles; "
                                      "swarmforage lua-check SCRIPT checks one")


def pack_observation(obs: Observation) -> list[list[list[float]]]:
    """Per trial and robot, the flat row a script's step receives: the 8 proximity readings
    (-1 where nothing is detected), then size, orientation, x, y, width, height and colour
    code of each valid blob, largest first."""
    prox = np.where(obs.proximity == obs.no_detection, -1.0, obs.proximity)
    blobs: BlobObservation = obs.blobs
    order = np.argsort(~blobs.valid, axis=-1, kind="stable")  # valid slots first
    fields = np.stack([blobs.size, blobs.orientation, blobs.x, blobs.y, blobs.width,
                       blobs.height, blobs.colour.astype(np.float64)], axis=-1)
    fields = np.take_along_axis(fields, order[..., None], axis=-2)
    batch, robots = prox.shape[:2]
    rows = np.concatenate([prox, fields.reshape(batch, robots, -1)], axis=-1).tolist()
    lengths = (prox.shape[-1] + fields.shape[-1] * blobs.valid.sum(axis=-1)).tolist()
    return [[row[:size] for row, size in zip(trial_rows, trial_sizes)]
            for trial_rows, trial_sizes in zip(rows, lengths)]


class VrepLua(Controller):
    """Runs a V-REP 3.6 e-puck child script (Lua 5.1) per robot through a sim.* API backed
    by swarmforage's sensors and wheels, sandboxed unless trusted (docs/lua.md; check a
    script with lua-check)."""

    name = "vrep-lua"
    Options = VrepLuaOptions
    state_names = ("running", "ended")
    path_options = ("script",)

    def __init__(self, options: VrepLuaOptions, context: ControllerContext) -> None:
        super().__init__(options, context)
        source = Path(options.script).read_text()  # compiles: checked with the options
        style = detect_style(source)
        if options.script_type == "threaded":
            style = "threaded"
        elif options.script_type == "non-threaded" and style == "threaded":
            style = "callbacks"
        batch, robots = context.batch, context.robots
        self.wheels = np.zeros((batch, robots, 2))
        self.ended = np.zeros((batch, robots), dtype=bool)
        self._rows: list[list[list[float]]] = []
        self._time = 0.0
        self._finished = False
        self.scripts = [[RobotScript(
            source, options.script, style, trial=b, robot=n, robots=robots,
            trial_seed=int(context.rng.seeds[b]), resolution=context.camera.resolution,
            dt=context.dt, max_instructions=options.max_instructions,
            max_memory=options.max_memory_mb * 2**20, trusted=options.trusted,
            log_lines=options.log_lines,
            foreign=lambda other, b=b: self._rows[b][other],
            foreign_wheel=lambda other, side, v, b=b: self._set_wheel(b, other, side, v))
            for n in range(robots)] for b in range(batch)]

    @property
    def logs(self) -> list[list[list[str]]]:
        """Per trial and robot, the last printed lines (``print``, status bar messages)."""
        return [[list(s.log) for s in trial] for trial in self.scripts]

    def _set_wheel(self, trial: int, robot: int, side: int, value: float) -> None:
        self.wheels[trial, robot, side - 1] = value

    def act(self, obs: Observation) -> Action:
        if self._finished:
            raise RuntimeError("the vrep-lua scripts have been cleaned up; reset the "
                               "simulation to run again")
        self._rows, self._time = pack_observation(obs), obs.time
        for b, trial in enumerate(self.scripts):
            for n, script in enumerate(trial):
                if self.ended[b, n]:
                    continue
                left, right, ended = script.step(obs.time, self._rows[b][n])
                if left is not None:
                    self.wheels[b, n, 0] = left
                if right is not None:
                    self.wheels[b, n, 1] = right
                self.ended[b, n] = ended
        return Action(wheels=self.wheels.copy(), state=self.ended.astype(np.int8))

    def finish(self) -> None:
        """The simulation stops: threaded scripts see ``abouttostop``, then cleanup runs."""
        if self._finished:
            return
        self._finished = True
        for trial in self.scripts:
            for script in trial:
                script.finish(self._time)
