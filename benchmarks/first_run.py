"""The first run on a machine: ``python -m benchmarks.first_run [--keep-cache]``.

What a user waits for after ``pip install``: ``swarmforage run paper-5robots --trials 1``
(its 4 rounds x 1 trial in one batch, 120 s each) in a fresh process with numba's cache in
a new, empty folder, then again with that cache filled. Prints, per case, wall and CPU
seconds from the process start (imports included) to the end of the first compiled call
(the first :data:`~swarmforage.step.CHUNK_STEPS` simulated steps) and to the end of the
simulation, and the seconds numba spent compiling (its ``numba:compile`` events, the
outermost only). No results folder, metrics or figures: the simulation only.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = """
import json, time
start, cpu = time.perf_counter(), time.process_time()
from numba.core import event
spans = []
class Outer(event.Listener):
    depth = 0
    def on_start(self, ev):
        Outer.depth += 1
        if Outer.depth == 1:
            spans.append(time.perf_counter())
    def on_end(self, ev):
        Outer.depth -= 1
        if Outer.depth == 0:
            spans[-1] = time.perf_counter() - spans[-1]
event.register("numba:compile", Outer())
from swarmforage import experiment
batches = experiment.plan([experiment.resolve("paper-5robots", trials=1)])
(group,) = experiment.group_batches(batches, 1)
marks = {}
def progress(steps):
    marks.setdefault("first", (time.perf_counter() - start, time.process_time() - cpu))
experiment.simulate_group(group, progress)
marks["end"] = (time.perf_counter() - start, time.process_time() - cpu)
print(json.dumps({**marks, "compile": sum(spans), "trials": len(batches)}))
"""


def timed(cache: str) -> dict:
    """One fresh process's marks (see :data:`CHILD`) with numba's cache in ``cache``."""
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True,
                         text=True, env={**os.environ, "NUMBA_CACHE_DIR": cache})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep-cache", metavar="DIR",
                        help="Use (and keep) this cache folder instead of a temporary one.")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.keep_cache or tmp
        rows = [("empty cache", timed(cache)), ("cached", timed(cache))]
    print(f"{'case':<12} {'first wall':>10} {'first CPU':>10} {'end wall':>9} "
          f"{'end CPU':>8} {'compile s':>10}")
    for name, m in rows:
        print(f"{name:<12} {m['first'][0]:>10.1f} {m['first'][1]:>10.1f} "
              f"{m['end'][0]:>9.1f} {m['end'][1]:>8.1f} {m['compile']:>10.1f}")
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
