"""Camera benchmark: steps per second of both cameras (prints numbers, asserts nothing).

One *step* is one ``observe`` call: every robot of every trial looks once (the simulator
calls it every 50 ms of simulated time). Scenes mimic the study: N = 5 robots and D = 40
disks spread over the 2.95 m arena (``camera.scenes.random_scene``).

    python benchmarks/bench_camera.py            # B = 1 and B = 40
    python benchmarks/bench_camera.py --batch 1 40 100 --repeat 50
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmforage.camera import CameraSpec, FastCamera, ReferenceCamera
from swarmforage.camera.scenes import random_scene


def steps_per_second(camera, scenes, min_seconds: float) -> tuple[float, float, int]:
    """Observe ``scenes`` in turn until ``min_seconds`` have passed (at least once each).

    Returns steps per second of wall-clock time and of this process's CPU time (the
    machine may be shared: CPU time is the steadier figure), and the number of steps.
    """
    camera.observe(scenes[0])  # warm-up
    done, start, cpu = 0, time.perf_counter(), time.process_time()
    while True:
        camera.observe(scenes[done % len(scenes)])
        done += 1
        elapsed = time.perf_counter() - start
        if elapsed >= min_seconds and done >= len(scenes):
            return done / elapsed, done / (time.process_time() - cpu), done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, nargs="+", default=[1, 40])
    parser.add_argument("--robots", type=int, default=5)
    parser.add_argument("--disks", type=int, default=40)
    parser.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    parser.add_argument("--no-reference", action="store_true")
    args = parser.parse_args()
    spec = CameraSpec()
    print(f"N={args.robots} robots, D={args.disks} disks, resolution {spec.resolution}, "
          f"appearance {spec.robot_appearance}")
    for batch in args.batch:
        scenes = [random_scene(seed, batch=batch, robots=args.robots, disks=args.disks,
                               robot_spread=1.0, disk_spread=1.45) for seed in range(8)]
        views = batch * args.robots
        cameras = [("fast", FastCamera(spec), scenes)]
        if not args.no_reference:
            cameras.append(("reference", ReferenceCamera(spec), scenes[:1]))
        for name, camera, used in cameras:
            wall, cpu, n = steps_per_second(camera, used, args.seconds)
            print(f"{name:9s} B={batch:4d}: {wall:9.2f} steps/s wall, {cpu:9.2f} steps/s CPU "
                  f"({cpu * views:8.0f} views/s, {1e3 / cpu:8.2f} ms CPU/step, {n} steps)")
    blobs = FastCamera(spec).observe(scenes[0]).count
    print(f"(mean blobs per view in the last scene: {np.mean(blobs):.2f})")


if __name__ == "__main__":
    main()
