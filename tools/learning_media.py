"""The learning example's pictures in docs/img, from a finished `swarmforage evolve`
folder: the evolved network and the paper's DFSM (the baseline) on the same held-out
layout (the evaluation's first trial), a replay GIF of each (30 s at x3), and the
evolution's fitness figure.

    python -m tools.learning_media [EVOLVE_OUT]     (default results/evolve/forage5)
"""

from __future__ import annotations

import csv
import shutil
import sys
from pathlib import Path

from swarmforage.scenario import load_scenario
from tools.world_media import IMG, ROOT, write_media

END, SPEED = 30.0, 3.0


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else ROOT / "results" / "evolve" / "forage5"
    with open(out / "evaluation.csv", newline="") as f:
        first = next(csv.DictReader(f))
    seeds = [int(first["seed"])]
    evolved = load_scenario(out / "best.toml")
    baseline = load_scenario(ROOT / "examples" / "learning" / "forage5.toml")
    paths = [*write_media(evolved, seeds, "forage5-evolved", None, END, SPEED),
             *write_media(baseline, seeds, "forage5-dfsm", None, END, SPEED)]
    paths.append(Path(shutil.copyfile(out / "fitness.png", IMG / "forage5-fitness.png")))
    print(f"held-out trial 0 (seed {seeds[0]}): evolved {first['best']}, DFSM "
          f"{first['baseline']} disks")
    for path in paths:
        print(f"{path.relative_to(ROOT)}: {path.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
