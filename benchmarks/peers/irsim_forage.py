"""FORAGE-5 on IR-SIM 2.12, for ``python -m benchmarks.peers``; runs in IR-SIM's interpreter.

    python irsim_forage.py --robots 5 --trials 40 --seconds 60 --repeats 3

Prints one JSON line. Imports only IR-SIM (and its PyYAML) and numpy, plus ``workload.py``
beside it by path: the peer's interpreter has no swarmforage.

How FORAGE-5 maps onto IR-SIM:
- physics: ``step_time`` 0.05 s, so one ``env.step`` is one robot-step per robot; ``diff``
  kinematics; ``collision_mode: contact`` (push-apart; the default ``stop`` freezes a
  robot at its first touch, which ends foraging); the walls are 4 static linestrings;
- sensing: ``lidar2d`` with 8 beams, re-aimed after construction at the e-puck's sensor
  angles (IR-SIM spaces beams evenly; ``angle_list`` and the private cached beam geometry
  are overwritten), cast from the centre to BODY_RADIUS + 5 cm. IR-SIM steps every sensor
  every step, so it casts 4 times as often as the controller reads (every 0.2 s);
- items: ``workload.ItemGrid``, checked every step;
- no batching: trials run one after another on one env, ``env.reset()`` between them.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import statistics
import sys
import tempfile
import time

_start = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):  # matplotlib backend probing, even headless
    import irsim
IMPORT_S = time.perf_counter() - _start

import numpy as np
import yaml  # an IR-SIM dependency


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # run by path, elsewhere
import workload as W  # noqa: E402 (FORAGE-5's definition, beside this script)


def world(robots: int) -> dict:
    """The IR-SIM world file of FORAGE-5 with ``robots`` robots, as a dict."""
    half = W.arena_side(robots) / 2
    poses = [[float(c) for c in pose] for pose in W.start_poses(robots)]
    corners = [[-half, -half], [half, -half], [half, half], [-half, half]]
    return {
        "world": {"height": 2 * half, "width": 2 * half, "offset": [-half, -half],
                  "step_time": W.PHYSICS_DT, "sample_time": W.PHYSICS_DT,
                  "collision_mode": "contact"},
        "robot": [{
            "number": robots, "distribution": {"name": "manual"},
            "kinematics": {"name": "diff"},
            "shape": {"name": "circle", "radius": W.BODY_RADIUS},
            "state": poses, "goal": [[x, y, 0.0] for x, y, _ in poses],  # goals unused
            # wide bounds: the wheel limit is the controller's, as in every simulator here
            "vel_max": [1.0, 50.0], "vel_min": [-1.0, -50.0],
            "sensors": [{"name": "lidar2d", "range_min": 0.0, "range_max": W.RAY_LENGTH,
                         "angle_range": 6.28, "number": len(W.SENSOR_ANGLES)}],
        }],
        "obstacle": [{"shape": {"name": "linestring", "vertices": [a, b]},
                      "state": [0, 0, 0], "static": True}
                     for a, b in zip(corners, corners[1:] + corners[:1])],
    }


def make_env(robots: int):
    fd, path = tempfile.mkstemp(suffix=".yaml", prefix="forage5-")
    try:
        with os.fdopen(fd, "w") as f:
            yaml.safe_dump(world(robots), f)
        env = irsim.make(path, display=False, disable_all_plot=True, log_level="WARNING")
    finally:
        os.unlink(path)
    for robot in env.robot_list:
        lidar = robot.lidar
        lidar.angle_list = W.SENSOR_ANGLES.copy()
        lidar._cast_angles = lidar.angle_list
        lidar._original_geometry = lidar._beam_geometry(lidar.angle_list)
    env._objects_sensor_step()  # the first readings with the new beams
    return env


def trial(env, grid, steps: int, rng: np.random.Generator) -> int:
    """One trial (reset included): items collected."""
    env.reset()
    grid.reset()
    robots = env.robot_list
    actions = None
    for k in range(steps):
        if k % W.PHYSICS_PER_CONTROL == 0:
            readings = np.array([r.lidar.range_data for r in robots]) - W.BODY_RADIUS
            v, w = W.decide(np.clip(readings, 0.0, W.SENSOR_RANGE), rng)
            actions = [np.array([[vi], [wi]]) for vi, wi in zip(v, w)]
        env.step(actions, action_id=0)
        grid.visit(np.array([r.state[:2, 0] for r in robots]))
    return grid.collected


def main() -> None:
    ap = argparse.ArgumentParser(description="FORAGE-5 on IR-SIM: one JSON line")
    ap.add_argument("--robots", type=int, default=W.BASE_ROBOTS)
    ap.add_argument("--trials", type=int, default=1, help="trials, one after another")
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated s per trial")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs (median)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    start = time.perf_counter()
    env = make_env(a.robots)
    setup = time.perf_counter() - start
    grid = W.ItemGrid(W.items(a.robots))
    steps = round(a.seconds / W.PHYSICS_DT)
    walls, collected = [], []
    for repeat in range(a.repeats):
        start = time.perf_counter()
        collected = [trial(env, grid, steps, np.random.default_rng([a.seed, repeat, k]))
                     for k in range(a.trials)]
        walls.append(time.perf_counter() - start)
    print(json.dumps({
        "simulator": "IR-SIM", "version": irsim.__version__, "robots": a.robots,
        "trials": a.trials, "seconds": a.seconds, "robot_steps": a.robots * a.trials * steps,
        "walls": walls, "wall_s": statistics.median(walls), "setup_s": setup,
        "import_s": IMPORT_S, "collected_mean": float(np.mean(collected)),
        "note": "sequential trials" if a.trials > 1 else "",
    }))


if __name__ == "__main__":
    main()
