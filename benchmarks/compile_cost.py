"""What compiling costs on first use: ``python -m benchmarks.compile_cost``.

Each row is a fresh process with numba's cache in a new, empty folder (the first row) or
the one the rows before it filled: the paper's controller from nothing (every stage's
kernels), then a user's compiled controller (``examples/controllers/homing.py``: the step's
kernels once more, specialised for it), then each again (nothing compiles). Wall seconds
of one 1-trial, 1 s run of 5 robots, imports included.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "controllers" / "homing.py"

PAPER = """
from swarmforage import Simulation, load_scenario
Simulation(load_scenario("paper-5robots"), 1, [1]).run(1.0)
"""
HOMING = f"""
import importlib.util, sys
spec = importlib.util.spec_from_file_location("homing_example", {str(EXAMPLE)!r})
module = importlib.util.module_from_spec(spec); sys.modules[spec.name] = module
spec.loader.exec_module(module)
from swarmforage import Simulation, load_scenario
factory = lambda context: module.Homing(module.HomingOptions(), context)
Simulation(load_scenario("paper-5robots"), 1, [1], controller_factory=factory).run(1.0)
"""


def timed(code: str, cache: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True,
                   env={**os.environ, "NUMBA_CACHE_DIR": cache})
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        rows = [("paper controller, empty cache", timed(PAPER, cache)),
                ("user compiled controller, first use", timed(HOMING, cache)),
                ("paper controller, cached", timed(PAPER, cache)),
                ("user compiled controller, cached", timed(HOMING, cache))]
    print(f"{'case':<40} {'wall s':>8}")
    for name, wall in rows:
        print(f"{name:<40} {wall:>8.1f}")
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
