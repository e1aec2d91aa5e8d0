"""Two checkouts against each other, pair by pair: ``python -m benchmarks.pairwise BASE
[--pairs 6] [--cases b1 b40 b1000 r100]``.

On a shared host the same code moves by tens of percent between runs minutes apart, so
a table measured before and one measured after cannot show a 5 % change. This runs each
case in a fresh process of the base checkout (``BASE``: a folder with ``src/``), then of
this one, alternately, and prints each pair's ratio (this / base) and their median: the
drift of the host cancels within a pair. A case's figure is the minimum of 3 timed
``Simulation.run`` calls after a warm-up, as ``benchmarks.suite`` times them.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
#: case -> (scene, batch, simulated seconds): the suite's paper-scene and one-trial cases.
CASES = {"b1": ("paper", 1, 120.0), "b40": ("paper", 40, 10.0),
         "b1000": ("paper", 1000, 1.0), "r100": ("scaled-100", 1, 10.0),
         "r1000": ("scaled-1000", 1, 2.0)}

TIMED = """
import sys, time
from swarmforage import Simulation, load_scenario
from benchmarks import scenes
scene, batch, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
sc = scenes.paper() if scene == "paper" else scenes.scaled(int(scene.split("-")[1]))
Simulation(sc, 1, list(range(batch))).run(1.0)
best = float("inf")
for _ in range(3):
    sim = Simulation(sc, 1, list(range(batch)))
    start = time.perf_counter()
    sim.run(duration)
    best = min(best, time.perf_counter() - start)
print(best)
"""


def timed(checkout: Path, case: str) -> float:
    """One fresh process of ``checkout`` running ``case``: its best of 3 [s]."""
    scene, batch, duration = CASES[case]
    done = subprocess.run([sys.executable, "-c", TIMED, scene, str(batch), str(duration)],
                          cwd=HERE, capture_output=True, text=True, check=True,
                          env={**os.environ, "PYTHONPATH": str(checkout / "src")})
    return float(done.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=Path, help="the other checkout (a folder with src/)")
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    args = ap.parse_args()
    print(f"{'case':<6} {'base ms':>8} {'this ms':>8} {'ratio':>6}")
    for case in args.cases:
        ratios = []
        for _ in range(args.pairs):
            base, this = timed(args.base.resolve(), case), timed(HERE, case)
            ratios.append(this / base)
            print(f"{case:<6} {base * 1e3:>8.1f} {this * 1e3:>8.1f} {this / base:>6.3f}")
        print(f"{case:<6} median ratio {statistics.median(ratios):.3f} "
              f"(range {min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    main()
