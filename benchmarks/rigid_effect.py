"""What rigid-body contacts change: ``python -m benchmarks.rigid_effect [--trials 50]
[--scenario NAME] [--round R]``.

Runs every round of both paper scenarios with ``physics.contacts`` kinematic and rigid
(the same trial seeds) and prints, per round, foraging (disks by 60 s) and, for 5 robots,
aggregation (robots grouped at 120 s) as mean +- std, Welch's p-value of the difference,
and the shares of robot-steps touching a wall, within IR range of one and touching
another robot; then the CPU cost (this process's CPU time, all its threads) per robot-
step of the whole simulation step by step (numba on), of its act stage alone,
and for kinematic of the run kernel (rigid never uses it), with the seconds and robot-
steps behind it so that runs split by scenario and round can be summed. The lone robot's
trials stop at the foraging time (aggregation needs two robots). Kinematic runs step by
step (contact shares, stage cost) only in ``DETAIL_ROUNDS``, elsewhere in the run kernel
only, which gives the same numbers. Numbers, not assertions: the machine may be shared.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.stats import ttest_ind

from swarmforage import Simulation, load_scenario
from swarmforage.task.metrics import trial_frame
from swarmforage.step import runs_compiled
from swarmforage.timing import StageTimer

SCENARIOS = ("paper-1robot", "paper-5robots")
#: Rounds in which kinematic trials also run step by step (scenario 1 round 4: the lone
#: robot that spends much of its time at walls).
DETAIL_ROUNDS = (4,)
#: A robot touches a wall when its body is this close [m] to it (Chipmunk's overlap and
#: the kinematic clamp both leave it within this).
TOUCHING = 0.002


def _with_contacts(scenario, contacts: str, trials: int):
    duration = (scenario.run.duration if scenario.robots.count >= scenario.metrics.min_group
                else scenario.run.foraging_time)
    return scenario.replace(physics=dataclasses.replace(scenario.physics, contacts=contacts),
                            run=dataclasses.replace(scenario.run, trials=trials,
                                                    duration=duration))


def _contact_shares(sim: Simulation) -> np.ndarray:
    """Shares of the robots touching a wall, within IR range of one (sensed), and
    touching another robot."""
    sc, xy = sim.scenario, sim.state.poses[..., :2]
    gap = sc.arena.half - sc.robots.radius - np.abs(xy).max(axis=-1)
    apart = np.linalg.norm(xy[:, :, None] - xy[:, None], axis=-1) - 2 * sc.robots.radius
    apart[:, np.arange(xy.shape[1]), np.arange(xy.shape[1])] = np.inf
    return np.array([(gap <= TOUCHING).mean(), (gap <= sc.proximity.range).mean(),
                     (apart.min(axis=-1) <= TOUCHING).mean()])


def _play(scenario, round_number: int, detail: bool
          ) -> tuple[object, np.ndarray | None, dict[str, float]]:
    """Trial frame, :func:`_contact_shares` over the robot-steps (None without ``detail``)
    and CPU seconds: step by step and its act stage (with ``detail``), the run kernel (when
    it applies)."""
    seconds: dict[str, float] = {}
    frame = shares = None
    if detail:
        sim = Simulation(scenario, round_number)
        # a timer keeps the run kernel off: every step in Python, on CPU time
        sim.timer = StageTimer(time.process_time)
        steps = int(round(scenario.run.duration / scenario.physics.dt))
        shares, start = np.zeros(3), time.process_time()
        for _ in range(steps):
            sim.step()
            shares += _contact_shares(sim)
        frame, shares = trial_frame(sim.run(), scenario), shares / steps
        seconds = {"step by step": time.process_time() - start,
                   "act": sim.timer.totals["act"]}  # both include the shares' arithmetic
    if runs_compiled(scenario):
        start = time.process_time()
        frame = trial_frame(Simulation(scenario, round_number).run(), scenario)
        seconds["run kernel"] = time.process_time() - start
    return frame, shares, seconds


def _shares(shares: dict, which: int) -> str:
    return " / ".join("–" if shares[c] is None else f"{shares[c][which]:.1%}"
                      for c in ("kinematic", "rigid"))


def _fmt(values: np.ndarray) -> str:
    return f"{values.mean():.2f} ± {values.std(ddof=1):.2f}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=50, help="trials per round")
    parser.add_argument("--scenario", choices=SCENARIOS, action="append",
                        help="only this scenario (repeatable; default: both)")
    parser.add_argument("--round", type=int, action="append", dest="rounds",
                        help="only this round (repeatable; default: all)")
    args = parser.parse_args(argv)
    print("| scenario | round | metric | kinematic | rigid | Welch p | touching wall "
          "kin / rigid | near wall kin / rigid | touching a robot kin / rigid |")
    print("|---|---|---|---|---|---|---|---|---|")
    cost: dict[str, list[float]] = {}
    for name in args.scenario or SCENARIOS:
        base = load_scenario(name)
        for round_number in args.rounds or base.round_numbers:
            frames, shares = {}, {}
            for contacts in ("kinematic", "rigid"):
                scenario = _with_contacts(base, contacts, args.trials)
                detail = contacts == "rigid" or round_number in DETAIL_ROUNDS
                frames[contacts], shares[contacts], seconds = _play(scenario, round_number,
                                                                    detail)
                robot_steps = (args.trials * scenario.robots.count
                               * round(scenario.run.duration / scenario.physics.dt))
                for part, value in seconds.items():
                    total = cost.setdefault(f"{contacts}: {part}", [0.0, 0])
                    total[0] += value
                    total[1] += robot_steps
            metrics = ["collected"] + (["aggregated"] if base.robots.count > 1 else [])
            for metric in metrics:
                kin = frames["kinematic"][metric].to_numpy(float)
                rig = frames["rigid"][metric].to_numpy(float)
                p = ttest_ind(kin, rig, equal_var=False).pvalue if kin.std() + rig.std() else 1.0
                print(f"| {name} | {round_number} | {metric} | {_fmt(kin)} | {_fmt(rig)} | "
                      f"{p:.3f} | {_shares(shares, 0)} | {_shares(shares, 1)} | "
                      f"{_shares(shares, 2)} |", flush=True)
    print()
    print("| contacts: path | CPU µs / robot-step | CPU seconds | robot-steps |")
    print("|---|---|---|---|")
    for key, (seconds, robot_steps) in cost.items():
        print(f"| {key} | {seconds / robot_steps * 1e6:.1f} | {seconds:.2f} | {robot_steps} |")


if __name__ == "__main__":
    main()
