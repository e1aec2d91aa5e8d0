"""Simulated seconds per wall-clock second of the 5-robot paper scene, batch 1 and 40.

Run: python -m benchmarks.bench_core [--duration 20] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

from swarmforage import Simulation, load_scenario


def measure(batch: int, duration: float, repeat: int, scenario: str = "paper-5robots") -> dict:
    sc = load_scenario(scenario)
    Simulation(sc, 1, list(range(batch))).run(duration=1.0)  # warm-up
    walls = []
    for r in range(repeat):
        sim = Simulation(sc, 1, list(range(r * batch, (r + 1) * batch)))
        start = time.perf_counter()
        sim.run(duration=duration)
        walls.append(time.perf_counter() - start)
    wall = statistics.median(walls)
    steps = duration / sc.physics.dt
    return {"scenario": scenario, "robots": sc.robots.count, "batch": batch,
            "simulated_s": duration, "wall_s": wall, "realtime_per_trial": duration / wall,
            "realtime_aggregate": batch * duration / wall,
            "robot_steps_per_s": batch * sc.robots.count * steps / wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 40])
    args = ap.parse_args()
    print(f"{'scenario':<14}{'robots':>7}{'batch':>7}{'sim s':>8}{'wall s':>9}"
          f"{'x real (trial)':>16}{'x real (all)':>14}{'robot-steps/s':>15}")
    for batch in args.batch:
        m = measure(batch, args.duration, args.repeat)
        print(f"{m['scenario']:<14}{m['robots']:>7}{m['batch']:>7}{m['simulated_s']:>8.1f}"
              f"{m['wall_s']:>9.3f}{m['realtime_per_trial']:>16.1f}"
              f"{m['realtime_aggregate']:>14.1f}{m['robot_steps_per_s']:>15.0f}")


if __name__ == "__main__":
    main()
