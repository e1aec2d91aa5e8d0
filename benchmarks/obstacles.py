"""What obstacles cost: ``python -m benchmarks.obstacles [--duration 10] [--batch 40]``.

Runs the paper's 5-robot scene (round 1, a batch of 40 trials, the compiled run kernel)
with 0, 10 and 100 boxes (10 x 10 cm, random free positions and angles away from the
robots' starts and the disks) and prints the wall-clock time per step and per robot-step, and the cost
per obstacle against the bare arena. Numbers, not assertions: the machine may be shared.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmforage import Simulation, load_scenario
from swarmforage.arena import ObstacleSpec
from swarmforage.layout import Floor

COUNTS = (0, 10, 100)


def with_boxes(scenario, count: int, seed: int = 0):
    """``scenario`` with ``count`` boxes at least 15 cm from every robot's start pose and
    every disk."""
    starts = np.concatenate([scenario.robot_poses(r)[:, :2]
                             for r in range(1, scenario.robots.n_rounds + 1)]
                            + [scenario.item_positions()])
    floor = Floor(scenario.arena)
    rng = np.random.default_rng(seed)
    boxes: list[ObstacleSpec] = []
    while len(boxes) < count:
        (x, y), = floor.sample(1, 0.08, 0.0, rng, "obstacles")
        if np.hypot(*(starts - (x, y)).T).min() < 0.15:
            continue
        boxes.append(ObstacleSpec(kind="box", centre=(float(x), float(y)), size=(0.1, 0.1),
                                  angle_deg=float(rng.uniform(-180, 180))))
    return scenario.replace(obstacles=tuple(boxes))


def seconds_per_step(scenario, batch: int, duration: float) -> float:
    """Wall-clock seconds per step of a batch of ``batch`` trials (compiled once first)."""
    sim = Simulation(scenario, 1, seeds=np.arange(batch))
    sim.run(duration=scenario.physics.dt * 2)  # compile and warm up
    sim.reset()
    steps = int(round(duration / scenario.physics.dt))
    start = time.perf_counter()
    sim.run(duration=duration)
    return (time.perf_counter() - start) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--batch", type=int, default=40, help="trials in the batch")
    args = parser.parse_args()
    base = load_scenario("paper-5robots")
    robots = base.robots.count
    bare = None
    print(f"paper-5robots, {args.batch} trials, {args.duration:g} s simulated")
    print(f"{'boxes':>6} {'ms/step':>9} {'us/robot-step':>14} {'us/robot-step/box':>18}")
    for count in COUNTS:
        s = seconds_per_step(with_boxes(base, count), args.batch, args.duration)
        per_robot = s / (args.batch * robots) * 1e6
        bare = per_robot if bare is None else bare
        extra = f"{(per_robot - bare) / count:18.4f}" if count else f"{'-':>18}"
        print(f"{count:6d} {s * 1e3:9.3f} {per_robot:14.3f} {extra}")


if __name__ == "__main__":
    main()
