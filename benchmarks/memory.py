"""Memory: what a 10,000-trial batch of the paper scene costs, in a fresh process.

Peak resident memory (``ru_maxrss``) of a process that imports the package, loads the
kernels on a one-trial run, then runs the batch; the growth over the loaded baseline,
divided by the batch's robots, is the memory a robot costs (state, sensing and camera
scratch, results)."""

from __future__ import annotations

import json
import subprocess
import sys

from .suite import Row

TRIALS, DURATION = 10_000, 1.0

_SCRIPT = """
import json, resource, sys, time
from swarmforage import Simulation, load_scenario
scenario = load_scenario("paper-5robots")
Simulation(scenario, 1, [0]).run(0.1)  # loads the kernels
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
Simulation(scenario, 1, list(range(int(sys.argv[1])))).run(float(sys.argv[2]))
wall = time.perf_counter() - start
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"base_kib": base, "peak_kib": peak, "wall": wall}))
"""


def memory_rows() -> list[Row]:
    """One row: the 10,000-trial batch; its note gives the bytes per robot."""
    out = subprocess.run([sys.executable, "-c", _SCRIPT, str(TRIALS), str(DURATION)],
                         capture_output=True, text=True, check=True).stdout
    m = json.loads(out.strip().splitlines()[-1])
    robots = TRIALS * 5
    per_robot = (m["peak_kib"] - m["base_kib"]) * 1024 / robots
    steps = round(DURATION / 0.05)
    return [Row("memory", "paper-5robots", 5, TRIALS, DURATION, m["wall"], float("nan"),
                DURATION / m["wall"], robots * steps / m["wall"], m["peak_kib"] / 1024,
                f"peak RSS of the process; {per_robot:,.0f} B per robot over the loaded "
                f"baseline ({m['base_kib'] / 1024:.0f} MB)")]
