"""Robot-steps per second of the Lua path: the paper's DFSM as a V-REP script (vrep-lua)
against the same DFSM in Python (marconi2019), on the paper's 5-robot scene.

"controller" counts only the controller's act() (for vrep-lua: packing the observation and
one Lua call per robot); "whole step" adds sensing (camera, proximity) and physics.

Run: python -m benchmarks.bench_lua [--duration 10] [--batch 1 10]
"""

from __future__ import annotations

import argparse
import time

from swarmforage import Simulation, load_scenario
from swarmforage.lua import examples_folder
from swarmforage.scenario import ControllerSpec

LUA = ControllerSpec("vrep-lua", {"script": str(examples_folder() / "marconi2019.lua")})


def measure(scenario, batch: int, duration: float) -> tuple[float, float]:
    """(controller, whole step) robot-steps per second over ``duration`` simulated seconds."""
    sim = Simulation(scenario, 1, list(range(batch)))
    steps = round(duration / sim.dt)
    acting = 0.0
    start = time.perf_counter()
    for _ in range(steps):
        obs = sim.sense()
        before = time.perf_counter()
        action = sim.controller.act(obs)
        acting += time.perf_counter() - before
        sim.act(action.wheels)
        sim.state.step += 1
    whole = time.perf_counter() - start
    robot_steps = batch * scenario.robots.count * steps
    return robot_steps / acting, robot_steps / whole


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 10])
    ap.add_argument("--scenario", default="paper-5robots")
    args = ap.parse_args()
    python = load_scenario(args.scenario)
    lua = python.replace(controller=LUA)
    print(f"{'controller':<14}{'robots':>7}{'batch':>7}{'sim s':>7}"
          f"{'robot-steps/s (controller)':>29}{'robot-steps/s (whole step)':>29}")
    for batch in args.batch:
        for scenario in (python, lua):
            ctl, whole = measure(scenario, batch, args.duration)
            print(f"{scenario.controller.name:<14}{scenario.robots.count:>7}{batch:>7}"
                  f"{args.duration:>7.1f}{ctl:>29.0f}{whole:>29.0f}")


if __name__ == "__main__":
    main()
