"""The built-in world scenes' speed: ``python -m benchmarks.worlds [--duration 10]``.

Runs each example scenario of docs/worlds.md (and the paper's 5-robot scene beside them)
at batch 1 and 40 with the compiled run kernel and prints the wall-clock time per step and
the robot-steps per second. Numbers, not assertions: the machine may be shared.
"""

from __future__ import annotations

import argparse

from swarmforage import load_scenario

from .obstacles import seconds_per_step

SCENES = ("paper-5robots", "nest-foraging", "obstacles", "open-foraging",
          "circle-aggregation")
BATCHES = (1, 40)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    args = parser.parse_args()
    print(f"{'scene':<20} {'batch':>5} {'ms/step':>9} {'robot-steps/s':>14}")
    for name in SCENES:
        scenario = load_scenario(name)
        for batch in BATCHES:
            seconds = seconds_per_step(scenario, batch, args.duration)
            rate = batch * scenario.robots.count / seconds
            print(f"{name:<20} {batch:>5} {1e3 * seconds:>9.3f} {rate:>14,.0f}")


if __name__ == "__main__":
    main()
