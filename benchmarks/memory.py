"""Memory: what a 10,000-trial batch of the paper scene costs, in a fresh process.

Peak resident memory (``VmHWM``, Linux) of a process that imports the package, loads the
kernels on a one-trial run, then runs the batch (the peak is reset after loading, whose
code loading peaks transiently); the growth over the loaded process's resident memory,
divided by the batch's robots, is the memory a robot costs (state, sensing and camera
scratch, results)."""

from __future__ import annotations

import json
import subprocess
import sys

from .suite import Row

TRIALS, DURATION = 10_000, 1.0

_SCRIPT = """
import json, sys, time
from swarmforage import Simulation, load_scenario

def status(field):  # kB, from /proc/self/status (Linux)
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith(field))

scenario = load_scenario("paper-5robots")
Simulation(scenario, 1, [0]).run(0.1)  # loads the kernels
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # resets the peak (VmHWM): loading the kernels' code peaks transiently
base = status("VmRSS:")
start = time.perf_counter()
Simulation(scenario, 1, list(range(int(sys.argv[1])))).run(float(sys.argv[2]))
wall = time.perf_counter() - start
print(json.dumps({"base_kib": base, "peak_kib": status("VmHWM:"), "wall": wall}))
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
