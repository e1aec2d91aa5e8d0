"""Measure the built-in world scenarios' documented numbers and rewrite their table in
docs/worlds.md.

    python -m tools.world_numbers

Runs every scenario of :data:`EXAMPLES` as shipped (its rounds, trials and master seed),
reads its documented metric from the trials table (``metrics.batch_tables``), and rewrites
the block between :data:`BEGIN` and :data:`END` with the mean, the sample standard
deviation and a 95 % t interval of the mean, stamped with the commit it was measured at.
``tests/test_world_scenarios.py`` checks every number against a fresh run on other seeds.
"""

from __future__ import annotations

import importlib.util
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from swarmforage.engine import simulate
from swarmforage.metrics import batch_tables
from swarmforage.rng import trial_seeds
from swarmforage.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "worlds.md"
BEGIN = "<!-- world-numbers:begin (python -m tools.world_numbers writes this block) -->"
END = "<!-- world-numbers:end -->"
#: Each example scenario's documented metric (a trials-table column) and what it means.
EXAMPLES = {
    "nest-foraging": ("delivered", "items delivered into the nest by 120 s (of 20)"),
    "obstacles": ("collected", "disks collected by 60 s (of 40)"),
    "open-foraging": ("collected", "collections by 120 s (20 disks, back after 10 s)"),
    "circle-aggregation": ("aggregated", "robots in groups at 120 s (of 10)"),
}


@dataclass(frozen=True)
class Number:
    """A documented number: the mean of ``n`` trials, their standard deviation and the 95 %
    t interval of the mean."""

    mean: float
    std: float
    low: float
    high: float
    n: int

    @classmethod
    def of(cls, values: np.ndarray) -> "Number":
        values = np.asarray(values, dtype=np.float64)
        n = values.size
        mean, std = float(values.mean()), float(values.std(ddof=1))
        half = float(stats.t.ppf(0.975, n - 1)) * std / np.sqrt(n)
        return cls(mean, std, mean - half, mean + half, n)


def measure(name: str, seed: int | None = None, trials: int | None = None) -> np.ndarray:
    """The documented metric of every trial of scenario ``name`` (all its rounds), from its
    own master seed and trial count unless ``seed`` / ``trials`` say otherwise."""
    scenario = load_scenario(name)
    seed = scenario.run.seed if seed is None else seed
    trials = scenario.run.trials if trials is None else trials
    column = EXAMPLES[name][0]
    values = []
    for r in scenario.round_numbers:
        result = simulate(scenario, r, trial_seeds(seed, scenario.seed_name, r, trials))
        values.append(batch_tables(result, scenario)["trials"][column].to_numpy())
    return np.concatenate(values)


def table(numbers: dict[str, Number]) -> str:
    """The markdown table of the documented numbers."""
    rows = ["| scenario | metric | mean | sd | 95 % interval of the mean | trials |",
            "|---|---|---|---|---|---|"]
    for name, x in numbers.items():
        rows.append(f"| `{name}` | {EXAMPLES[name][1]} | {x.mean:.2f} | {x.std:.2f} | "
                    f"[{x.low:.2f}, {x.high:.2f}] | {x.n} |")
    return "\n".join(rows)


def parse(text: str) -> dict[str, Number]:
    """The numbers a block written by :func:`table` documents."""
    inside = text.split(BEGIN, 1)[1].split(END, 1)[0]
    out = {}
    for line in inside.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].startswith("`"):
            low, high = (float(v) for v in cells[4].strip("[]").split(","))
            out[cells[0].strip("`")] = Number(float(cells[2]), float(cells[3]), low, high,
                                              int(cells[5]))
    return out


def _readme_tables():
    """tools/readme_tables.py (its commit stamp and block replacement)."""
    spec = importlib.util.spec_from_file_location("readme_tables",
                                                  ROOT / "tools" / "readme_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> int:
    started = time.perf_counter()
    numbers = {name: Number.of(measure(name)) for name in EXAMPLES}
    seconds = time.perf_counter() - started
    tools = _readme_tables()
    block = (f"{BEGIN}\nMeasured at commit `{tools.commit_stamp()}` in {seconds:.0f} s "
             f"(each scenario as shipped: its rounds, trials and master seed).\n\n"
             f"{table(numbers)}\n{END}")
    text = DOCS.read_text()
    start, stop = text.index(BEGIN), text.index(END) + len(END)
    DOCS.write_text(text[:start] + block + text[stop:])
    print(table(numbers))
    return 0


if __name__ == "__main__":
    sys.exit(main())
