"""FORAGE-5 on VMAS and IR-SIM beside swarmforage's paper scene, ratios printed.

``python -m benchmarks.peers [--quick] [--big] [--vmas-python P] [--irsim-python P]
[--json PATH]`` runs FORAGE-5 (``workload.py``) on VMAS and IR-SIM, each in its own
interpreter, and swarmforage's paper scene in this one, one after another (never at
once: the project's machine has 2 cores), at the cases: 1 trial x 5 robots x 60 s,
40 trials x 5 robots x 60 s (VMAS as one env of batch_dim 40, IR-SIM one trial after
another), and 1 trial of 50 and 500 robots x 10 s with the arena and the items grown at
constant density. VMAS at 500 robots takes about 5 minutes, so it runs only with
``--big``.

A robot-step is one robot advanced one 50 ms physics step: VMAS's substeps (4 per
``env.step`` of 0.2 s), IR-SIM's steps, swarmforage's steps. The work per robot-step is
not the same: swarmforage renders the e-puck's camera and runs the paper's controller on
every step, the peers cast 8 rays (VMAS every 0.2 s, IR-SIM every step) and run FORAGE-5's
controller every 0.2 s. The ratio column is swarmforage's robot-steps/s over the peer's.
Numbers, not assertions; never part of the test suite.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from benchmarks import scenes
from benchmarks.__main__ import environment
from benchmarks.suite import simulation_case

HERE = Path(__file__).resolve().parent

#: How to install each peer outside the repository (the versions measured in
#: docs/performance.md; torch 2.13.0 is the CPU wheel).
SETUP = {
    "VMAS": ["python3.11 -m venv $HOME/venvs/vmas",
             "$HOME/venvs/vmas/bin/pip install torch==2.13.0 numpy",
             "$HOME/venvs/vmas/bin/pip install vmas==1.5.2 --no-deps",
             '$HOME/venvs/vmas/bin/pip install gym gym-notices==0.0.8 six "pyglet<=1.5.27"',
             "export SWARMFORAGE_VMAS_PYTHON=$HOME/venvs/vmas/bin/python"],
    "IR-SIM": ["python3.11 -m venv $HOME/venvs/irsim",
               '$HOME/venvs/irsim/bin/pip install "ir-sim==2.12.*"',
               "export SWARMFORAGE_IRSIM_PYTHON=$HOME/venvs/irsim/bin/python"],
}


@dataclass(frozen=True)
class Peer:
    name: str
    module: str  # what its interpreter must import
    env_var: str
    script: str
    trials_option: str  # how the script is told the number of trials


    extra: tuple[str, ...] = ()


#: VMAS runs torch on 1 thread: at FORAGE-5's tensor sizes a second thread does not help
#: (2.57 s against 2.61 s for 40 trials on an idle host, /work/shared/peers/README.md),
#: and on a shared host torch's waiting threads made a step 4 times slower (measured here
#: at load 3.8: 5.8 s against 1.4 s for 4 trials x 10 s).
PEERS = (Peer("VMAS", "vmas", "SWARMFORAGE_VMAS_PYTHON", "vmas_forage.py", "--batch",
              ("--threads", "1")),
         Peer("IR-SIM", "irsim", "SWARMFORAGE_IRSIM_PYTHON", "irsim_forage.py", "--trials"))


@dataclass(frozen=True)
class Case:
    robots: int
    trials: int
    seconds: float
    big: bool = False  # VMAS only with --big

    @property
    def name(self) -> str:
        return f"{self.trials} x {self.robots} robots x {self.seconds:g} s"


CASES = (Case(5, 1, 60.0), Case(5, 40, 60.0), Case(50, 1, 10.0), Case(500, 1, 10.0, big=True))


@dataclass
class Row:
    case: str
    simulator: str
    trials: int
    robots: int
    seconds: float
    wall_s: float | None = None
    robot_steps: int = 0
    collected_mean: float | None = None
    note: str = ""
    walls: list[float] | None = None

    @property
    def realtime(self) -> float:
        return self.trials * self.seconds / self.wall_s

    @property
    def rate(self) -> float:
        return self.robot_steps / self.wall_s

    def as_dict(self) -> dict:
        out = asdict(self)
        if self.wall_s:
            out |= {"realtime": self.realtime, "robot_steps_per_s": self.rate}
        return out


def interpreter(peer: Peer, option: str | None) -> str | None:
    """The peer's Python: the option, else its environment variable, else this one if it
    imports the peer."""
    if option:
        return option
    if os.environ.get(peer.env_var):
        return os.environ[peer.env_var]
    return sys.executable if importlib.util.find_spec(peer.module) else None


def run_peer(peer: Peer, python: str, case: Case, repeats: int) -> Row:
    """One case in the peer's own process; its last stdout line is the JSON result."""
    row = Row(case.name, peer.name, case.trials, case.robots, case.seconds)
    cmd = [python, str(HERE / peer.script), "--robots", str(case.robots),
           peer.trials_option, str(case.trials), "--seconds", str(case.seconds),
           "--repeats", str(repeats), *peer.extra]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as error:  # a wrong --vmas-python / --irsim-python
        row.note = f"failed: {error}"
        return row
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode or not lines:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        row.note = f"failed (exit {done.returncode}): {tail[:100]}"
        return row
    result = json.loads(lines[-1])
    row.wall_s, row.robot_steps = result["wall_s"], result["robot_steps"]
    row.collected_mean, row.walls = result["collected_mean"], result["walls"]
    row.note = result["note"]
    return row


def run_ours(case: Case, repeats: int) -> Row:
    """swarmforage's paper scene (camera and the paper's controller) at the case's size:
    the 5-robot scene itself, or scaled at the paper's density (``scenes.scaled``: the
    same rule as FORAGE-5's, 8 disks per robot, from a 2.95 m arena). Timed as
    ``Simulation.run`` after one warm-up run, median of ``repeats``."""
    scenario = scenes.paper() if case.robots == scenes.PAPER_ROBOTS else scenes.scaled(case.robots)
    bench = simulation_case("peers", scenario, case.trials, case.seconds)
    bench.prepare()()  # compiles or loads the kernels
    walls = []
    for _ in range(repeats):
        work = bench.prepare()
        start = time.perf_counter()
        work()
        walls.append(time.perf_counter() - start)
    note = "paper scene, camera" + (f", batch {case.trials}" if case.trials > 1 else "")
    if case.robots != scenes.PAPER_ROBOTS:
        note = f"paper scene scaled, {scenario.arena.side:.1f} m, camera"
    return Row(case.name, "swarmforage", case.trials, case.robots, case.seconds,
               statistics.median(walls), bench.robot_steps, None, note, walls)


def print_table(rows: list[Row]) -> None:
    ours = {r.case: r for r in rows if r.simulator == "swarmforage" and r.wall_s}
    head = (f"{'case':<26}{'simulator':<13}{'wall s':>9}{'x real':>9}{'robot-steps/s':>15}"
            f"{'sf / peer':>11}{'items':>7}  note")
    print(head)
    print("-" * len(head))
    for r in rows:
        if r.wall_s is None:
            dashes = f"{'-':>9}{'-':>9}{'-':>15}{'-':>11}{'-':>7}"
            print(f"{r.case:<26}{r.simulator:<13}{dashes}  {r.note}")
            continue
        ratio = (f"{ours[r.case].rate / r.rate:,.0f}" if r.simulator != "swarmforage"
                 and r.case in ours else "-")
        items = "-" if r.collected_mean is None else f"{r.collected_mean:.1f}"
        print(f"{r.case:<26}{r.simulator:<13}{r.wall_s:>9.3f}{r.realtime:>9,.1f}"
              f"{r.rate:>15,.0f}{ratio:>11}{items:>7}  {r.note}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="one timed run per peer case, not 3 (swarmforage's are cheap: 3)")
    ap.add_argument("--big", action="store_true", help="also VMAS at 500 robots (~5 min)")
    ap.add_argument("--vmas-python", metavar="P", help="VMAS's interpreter "
                    "(else $SWARMFORAGE_VMAS_PYTHON, else this one if it imports vmas)")
    ap.add_argument("--irsim-python", metavar="P", help="IR-SIM's interpreter "
                    "(else $SWARMFORAGE_IRSIM_PYTHON, else this one if it imports irsim)")
    ap.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    args = ap.parse_args()
    repeats = 1 if args.quick else 3
    pythons = {"VMAS": interpreter(PEERS[0], args.vmas_python),
               "IR-SIM": interpreter(PEERS[1], args.irsim_python)}
    env = environment()
    print(f"FORAGE-5 side by side at {env['git'] or '?'}: {env['cpus']} CPUs, load average "
          f"{', '.join(f'{x:.2f}' for x in env['load_average'])}; peers: median of {repeats}"
          f", swarmforage: median of 3")
    for name, python in pythons.items():
        print(f"  {name}: {python or 'not installed'}")
    rows = []
    for case in CASES:
        print(f"  {case.name}: swarmforage", file=sys.stderr, flush=True)
        rows.append(run_ours(case, 3))
        for peer in PEERS:
            python = pythons[peer.name]
            if python is None:
                rows.append(Row(case.name, peer.name, case.trials, case.robots, case.seconds,
                                note="not installed (setup below)"))
            elif case.big and peer.name == "VMAS" and not args.big:
                rows.append(Row(case.name, peer.name, case.trials, case.robots, case.seconds,
                                note="skipped: ~5 min, run with --big"))
            else:
                print(f"  {case.name}: {peer.name}", file=sys.stderr, flush=True)
                rows.append(run_peer(peer, python, case, 1 if case.big else repeats))
    print_table(rows)
    for name, python in pythons.items():
        if python is None:
            print(f"\n{name} is not installed; to install it outside the repository:")
            print("\n".join(f"    {line}" for line in SETUP[name]))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"environment": env, "interpreters": pythons,
                       "rows": [r.as_dict() for r in rows]}, f, indent=1)


if __name__ == "__main__":
    main()
