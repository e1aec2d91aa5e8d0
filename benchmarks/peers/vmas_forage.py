"""FORAGE-5 on VMAS 1.5.2, for ``python -m benchmarks.peers``; runs in VMAS's interpreter.

    python vmas_forage.py --robots 5 --batch 40 --seconds 60 --repeats 3

Prints one JSON line. Imports only VMAS, torch and numpy (plus ``workload.py`` beside it,
by path): the peer's interpreter has no swarmforage.

How FORAGE-5 maps onto VMAS:
- physics: ``World(dt=0.2, substeps=4)``, so it integrates in 50 ms substeps, each of
  which counts as one robot-step; ``DiffDrive`` (rk4) turns (V, w) into force, drag 0,
  VMAS's default soft collisions; the walls are 4 ``Line`` landmarks;
- sensing: one ``Lidar`` per robot whose private ``_angles`` are set to the e-puck's 8
  sensor angles (VMAS spaces rays evenly), cast from the centre to BODY_RADIUS + 5 cm and
  read as distance beyond the body; VMAS computes observations once per ``env.step``
  (0.2 s), which is when the controller needs them;
- items: a tensor, checked in ``post_step`` (VMAS has no per-substep hook), every 0.2 s;
- 40 trials are one env of ``batch_dim`` 40, the way VMAS is meant to be used.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

_start = time.perf_counter()
import torch
import vmas
from vmas.simulator.core import Agent, Landmark, Line, Sphere, World
from vmas.simulator.dynamics.diff_drive import DiffDrive
from vmas.simulator.scenario import BaseScenario
from vmas.simulator.sensors import Lidar

IMPORT_S = time.perf_counter() - _start


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # run by path, elsewhere
import workload as W  # noqa: E402 (FORAGE-5's definition, beside this script)


class Forage(BaseScenario):
    """FORAGE-5's arena, robots and items as a VMAS scenario (``robots`` via kwargs)."""

    def make_world(self, batch_dim: int, device, **kwargs) -> World:
        self.robots = kwargs.pop("robots", W.BASE_ROBOTS)
        self.side = W.arena_side(self.robots)
        world = World(batch_dim, device, dt=W.CONTROL_DT, substeps=W.PHYSICS_PER_CONTROL,
                      drag=0.0)
        angles = torch.tensor(W.SENSOR_ANGLES, dtype=torch.float32, device=device)
        for i in range(self.robots):
            lidar = Lidar(world, n_rays=len(angles), max_range=W.RAY_LENGTH, render=False)
            lidar._angles = angles.repeat(batch_dim, 1)
            world.add_agent(Agent(
                name=f"epuck_{i}", shape=Sphere(W.BODY_RADIUS), collide=True, rotatable=True,
                u_range=[W.MAX_V * 1.001, W.MAX_W * 1.001],  # the clamp is the controller's
                dynamics=DiffDrive(world, integration="rk4"), sensors=[lidar],
                render_action=False))
        for j in range(4):
            world.add_landmark(Landmark(name=f"wall_{j}", collide=True, movable=False,
                                        rotatable=False, shape=Line(length=self.side)))
        self.items = torch.tensor(W.items(self.robots), dtype=torch.float32, device=device)
        self.left = torch.ones(batch_dim, len(self.items), dtype=torch.bool, device=device)
        self._no_reward = torch.zeros(batch_dim, device=device)
        self._not_done = torch.zeros(batch_dim, dtype=torch.bool, device=device)
        return world

    def reset_world_at(self, env_index=None) -> None:
        device, batch = self.world.device, self.world.batch_dim
        poses = torch.tensor(W.start_poses(self.robots), dtype=torch.float32, device=device)
        half = self.side / 2
        walls = (((-half, 0.0), math.pi / 2), ((half, 0.0), math.pi / 2),
                 ((0.0, -half), 0.0), ((0.0, half), 0.0))
        placed = [(a, poses[i, :2], poses[i, 2:]) for i, a in enumerate(self.world.agents)]
        placed += [(wall, torch.tensor(xy, device=device), torch.tensor([rot], device=device))
                   for wall, (xy, rot) in zip(self.world.landmarks, walls)]
        for entity, pos, rot in placed:
            if env_index is None:
                pos, rot = pos.expand(batch, 2), rot.expand(batch, 1)
            entity.set_pos(pos, batch_index=env_index)
            entity.set_rot(rot, batch_index=env_index)
        if env_index is None:
            self.left[:] = True
        else:
            self.left[env_index] = True

    def observation(self, agent: Agent) -> torch.Tensor:
        return (agent.sensors[0].measure() - W.BODY_RADIUS).clamp(min=0.0)

    def reward(self, agent: Agent) -> torch.Tensor:
        return self._no_reward

    def done(self) -> torch.Tensor:
        return self._not_done

    def post_step(self) -> None:
        centres = torch.stack([a.state.pos for a in self.world.agents], dim=1)  # B, N, 2
        gap2 = (centres[:, :, None, :] - self.items[None, None]).square().sum(-1)  # B, N, M
        self.left &= ~(gap2 < W.COLLECT_RADIUS ** 2).any(dim=1)


def decide(d: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """workload.decide in torch, over (batch, robots, 8) readings: (batch, robots, 2)."""
    blocked = (d[..., W.FRONT] < W.STOP_DISTANCE).any(-1)
    left_nearer = d[..., 1:3].amin(-1) < d[..., 3:5].amin(-1)
    side = d[..., 0:6]
    weights = torch.tensor(W.AVOID_WEIGHTS, dtype=d.dtype)
    steer = (side * weights).sum(-1) / side.sum(-1).clamp(min=1e-9) / W.CONTROL_DT
    clear = (d >= W.SENSOR_RANGE - 1e-6).all(-1)
    u = torch.rand(d.shape[:-1], generator=generator)
    wander = torch.where(u < 1 / 3, W.RANDOM_TURN, torch.where(u < 2 / 3, -W.RANDOM_TURN, 0.0))
    escape = torch.where(left_nearer, -W.ESCAPE_TURN, W.ESCAPE_TURN)
    w = torch.where(blocked, escape, steer + torch.where(clear, wander, 0.0))
    v = torch.where(blocked, 0.0, W.CRUISE_SPEED)
    limit = W.MAX_WHEEL_SPEED
    left = ((2 * v - w * W.WHEEL_DISTANCE) / (2 * W.WHEEL_RADIUS)).clamp(-limit, limit)
    right = ((2 * v + w * W.WHEEL_DISTANCE) / (2 * W.WHEEL_RADIUS)).clamp(-limit, limit)
    return torch.stack([W.WHEEL_RADIUS * (left + right) / 2,
                        W.WHEEL_RADIUS * (right - left) / W.WHEEL_DISTANCE], dim=-1)


def trial(env, scenario: Forage, decisions: int, generator: torch.Generator) -> float:
    """One trial in every env of the batch (reset included); mean items collected."""
    observations = env.reset()
    for _ in range(decisions):
        act = decide(torch.stack(observations, dim=1), generator)
        observations, _, _, _ = env.step([act[:, i] for i in range(scenario.robots)])
    return (~scenario.left).sum(-1).float().mean().item()


def main() -> None:
    ap = argparse.ArgumentParser(description="FORAGE-5 on VMAS: one JSON line")
    ap.add_argument("--robots", type=int, default=W.BASE_ROBOTS)
    ap.add_argument("--batch", type=int, default=1, help="trials in one env (batch_dim)")
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated s per trial")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs (median)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's own)")
    a = ap.parse_args()
    if a.threads:
        torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    generator = torch.Generator().manual_seed(a.seed)
    start = time.perf_counter()
    scenario = Forage()
    env = vmas.make_env(scenario=scenario, num_envs=a.batch, device="cpu",
                        continuous_actions=True, seed=a.seed, robots=a.robots)
    setup = time.perf_counter() - start
    decisions = round(a.seconds / W.CONTROL_DT)
    walls, collected = [], 0.0
    for _ in range(a.repeats):
        start = time.perf_counter()
        collected = trial(env, scenario, decisions, generator)
        walls.append(time.perf_counter() - start)
    print(json.dumps({
        "simulator": "VMAS", "version": vmas.__version__, "torch": torch.__version__,
        "threads": torch.get_num_threads(), "robots": a.robots, "trials": a.batch,
        "seconds": a.seconds,
        "robot_steps": a.robots * a.batch * decisions * W.PHYSICS_PER_CONTROL,
        "walls": walls, "wall_s": statistics.median(walls), "setup_s": setup,
        "import_s": IMPORT_S, "collected_mean": collected,
        "note": f"batch_dim={a.batch}" if a.batch > 1 else "",
    }))


if __name__ == "__main__":
    main()
