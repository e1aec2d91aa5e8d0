"""The benchmark suite: ``python -m benchmarks [--quick] [--json PATH] [--profile] [--only G]``.

Prints one table (scenario, robots, batch, simulated s, wall s, real-time factor, robot-
steps/s, peak memory) over the groups: the paper's study (simulation on 2 workers, and
``swarmforage reproduce`` end to end), the 5-robot paper scene at batch 1, 40 and 1,000,
robots 5 -> 10,000 and disks 40 -> 4,000 at constant density, the camera (compiled,
reference), the Lua controller and the memory of a 10,000-trial batch. ``--profile`` adds
where a step's time goes, per stage (on the step-by-step path, which times each stage).
Numbers, not assertions: the machine may be shared (the load average is printed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import time

import numba

from swarmforage import Simulation
from swarmforage.timing import STAGES, StageTimer

from . import bench_camera, scenes, study
from .memory import memory_rows
from .suite import Case, Row, cases, measure, simulation_case

GROUPS = ("study", "batch", "robots", "disks", "camera", "lua", "memory")
COLUMNS = (("group", "<7", "{}"), ("scenario", "<22", "{}"), ("robots", ">7", "{}"),
           ("batch", ">6", "{}"), ("sim s", ">7", "{:.1f}"), ("wall s", ">8", "{:.3f}"),
           ("CPU s", ">8", "{:.3f}"), ("x real", ">9", "{:.0f}"),
           ("robot-steps/s", ">14", "{:,.0f}"), ("peak MB", ">8", "{:.1f}"))


def lua_cases(quick: bool) -> list[Case]:
    """The paper's DFSM as a V-REP Lua script against marconi2019 (``bench_lua``)."""
    from .bench_lua import LUA
    paper = scenes.paper()
    duration = 0.5 if quick else 2.0
    return [simulation_case("lua", paper.replace(controller=LUA), batch, duration,
                            "vrep-lua") for batch in (1, 10)]


def study_rows(quick: bool) -> list[Row]:
    """The study's two targets; the simulation is timed as the median of 3 (1 if quick)."""
    steps = study.robot_steps()
    simulated = study.simulated_trial_seconds()
    rows = []
    for workers, name, note in ((2, "paper study (2 workers)", "simulation only"),
                                (1, "paper study (threads)", "simulation only, 1 process")):
        walls = [study.simulate(workers) for _ in range(1 if quick else 3)]
        wall = sorted(walls)[len(walls) // 2]
        rows.append(Row("study", name, 0, 80, simulated, wall, float("nan"),
                        simulated / wall, steps / wall, float("nan"), note, walls))
    end_to_end = study.reproduce_end_to_end()
    rows.append(Row("study", "swarmforage reproduce", 0, 80, simulated, end_to_end,
                    float("nan"), simulated / end_to_end, steps / end_to_end, float("nan"),
                    "fresh process, figures included", [end_to_end]))
    return rows


def profile(quick: bool) -> list[dict]:
    """Per-stage time of a step (ms) for a few representative scenes."""
    out = []
    targets = [(scenes.paper(), 1), (scenes.paper(), 40), (scenes.paper(), 1000),
               (scenes.scaled(1000), 1)]
    for scenario, batch in targets:
        sim = Simulation(scenario, 1, list(range(batch)))
        sim.timer = StageTimer()  # the per-step path's kernels, warmed up below
        for _ in range(3):
            sim.step()
        sim.timer = StageTimer()
        steps = 10 if quick else (200 if batch * scenario.robots.count <= 200 else 40)
        start = time.perf_counter()
        for _ in range(steps):
            sim.step()
        total = (time.perf_counter() - start) / steps
        stages = sim.timer.per_step()
        out.append({"scenario": scenario.name, "robots": scenario.robots.count,
                    "batch": batch, "step_ms": total * 1e3,
                    "stages_ms": {k: v * 1e3 for k, v in stages.items()}})
    return out


def print_table(rows: list[Row]) -> None:
    head = "".join(f"{name:{fmt}} " for name, fmt, _ in COLUMNS)
    print(head)
    print("-" * len(head))
    for r in rows:
        values = (r.group, r.scenario, r.robots or "-", r.batch, r.simulated_s, r.wall_s,
                  r.cpu_s, r.realtime, r.robot_steps_per_s, r.peak_mb)
        print("".join(f"{text(v, conv):{fmt}} " for (_, fmt, conv), v in zip(COLUMNS, values))
              + (f" {r.note}" if r.note else ""))


def text(value, conv: str) -> str:
    if isinstance(value, float) and math.isnan(value):  # not measured
        return "-"
    return conv.format(value)


def print_profile(entries: list[dict]) -> None:
    print("\nwhere a step's time goes (ms per step; share of the step)")
    print(f"{'scenario':<22}{'robots':>7}{'batch':>6}{'step':>9}"
          + "".join(f"{s:>20}" for s in STAGES))
    for e in entries:
        cells = "".join(f"{v:>11.3f} ({v / e['step_ms']:>4.0%})"
                        for v in e["stages_ms"].values())
        print(f"{e['scenario']:<22}{e['robots']:>7}{e['batch']:>6}{e['step_ms']:>9.3f}{cells}")


def environment() -> dict:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=False).stdout.strip()
    except OSError:
        rev = ""
    return {"git": rev, "python": platform.python_version(), "cpus": os.cpu_count(),
            "load_average": os.getloadavg(), "numba": numba.__version__,
            "time": time.strftime("%Y-%m-%dT%H:%M:%S")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter runs, fewer sizes")
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    ap.add_argument("--profile", action="store_true", help="per-stage time of a step")
    ap.add_argument("--only", nargs="+", choices=GROUPS, default=list(GROUPS),
                    help="groups to run (default: all)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case (median)")
    args = ap.parse_args()
    env = environment()
    print(f"swarmforage benchmarks at {env['git'] or '?'}: numba {env['numba']}"
          f", {env['cpus']} CPUs, load average {', '.join(f'{x:.2f}' for x in env['load_average'])}")
    todo = [c for c in cases(args.quick) if c.group in args.only]
    if "camera" in args.only:
        todo += bench_camera.cases(args.quick)
    if "lua" in args.only:
        todo += lua_cases(args.quick)
    rows = study_rows(args.quick) if "study" in args.only else []
    rows += [measure(case, args.repeat) for case in todo]
    if "memory" in args.only:
        rows += memory_rows()
    print_table(rows)
    entries = profile(args.quick) if args.profile else []
    if entries:
        print_profile(entries)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"environment": env, "rows": [r.as_dict() for r in rows],
                       "profile": entries}, f, indent=1)


if __name__ == "__main__":
    main()
